r"""The measured force network as data: per-contact forces, coordination and rattlers.

Imported contact forces (DEM dumps, photoelastic frames) are the data; the
scalar model is the hypothesis tested against them. This module turns the
vector forces a reader stored (``K.attrs["force"]``, the force exerted by
``K.pairs[:, 0]`` on ``K.pairs[:, 1]``; ``K.wall_forces``, the total force
of the walls on each grain; or the wall rows of a contacts table) into
tables.

Walls. Every function that counts or sums wall contacts takes ``walls``:

- ``"auto"`` (default): ``K.wall_forces`` when the contacts have them, as
  **one lumped wall contact per grain** with a non-zero wall force. Its
  normal is unknown, so granet takes the direction of the force (``ft`` is
  NaN) and the contact point on the grain's surface in that direction,
  :math:`\mathbf r_w = R_i\,\hat{\mathbf f}_w` (``f_w`` the force *by* the
  grain on the wall). A grain touching two walls (a corner) counts once.
- a DataFrame: the wall rows of a normal-form contacts table (the table
  :func:`granet.io.read_contacts` returns; rows whose ``wall`` is not empty,
  or with ``j == -1``): ``i`` (grain id), ``fx fy [fz]`` (force by the grain
  on the wall) or ``fn`` [``ft``, 2D] with a normal; optional ``nx ny [nz]``
  (normal from the grain to the wall; axis walls named ``xmin``, ``ymax``, …
  have theirs) and ``cx cy [cz]`` (contact point). The lever arm is
  ``c - x_i`` when the contact point is given, else :math:`R_i \mathbf n`,
  else as for ``"auto"``. Every row is one contact.
- ``None`` or ``False``: grain-grain contacts only.
"""

import warnings

import numpy as np
import pandas as pd

from .._errors import GranetWarning, InputError
from ..io._api import wall_rows

__all__ = ["contact_forces", "coordination"]

_AXES = "xyz"

#: default relative force tolerance: a contact carries force when |f| > FORCE_TOL * <|f|>
FORCE_TOL = 1e-6
#: tangential forces below this fraction of the largest |f| count as absent (a frictionless run)
TANGENTIAL_TOL = 1e-6


def _packing(K, packing):
    pk = packing if packing is not None else getattr(K, "packing", None)
    if pk is None:
        raise InputError("the packing (grain centres and radii) is needed: pass packing= or contacts "
                         "built with one")
    if K.n_grains != pk.n:
        raise InputError(f"contacts are over {K.n_grains} grains, the packing has {pk.n}")
    return pk


def _grain_contacts(K, pk):
    """pairs (M, 2), force by pairs[:,0] on pairs[:,1] (M, D), unit normal i->j (M, D), branch (M, D)."""
    p = np.asarray(K.pairs, np.int64).reshape(-1, 2)
    d = pk.dim
    branch = pk.displacement(p[:, 0], p[:, 1]) if p.size else np.zeros((0, d))
    dist = np.linalg.norm(branch, axis=1)
    n = branch / np.where(dist > 0, dist, 1.0)[:, None]
    if "normal" in K.attrs:   # stored normals win where they are finite (NaN: a reader's gap)
        stored = np.asarray(K.attrs["normal"], float).reshape(-1, d)
        good = np.isfinite(stored).all(axis=1)
        n[good] = stored[good]
    if "force" in K.attrs:
        F = np.asarray(K.attrs["force"], float)
    elif "fn" in K.attrs:
        F = np.asarray(K.attrs["fn"], float)[:, None] * n
    else:
        raise InputError("the contacts carry no measured forces (K.attrs['force'] or 'fn'); import them "
                         "with the contacts (gn.io.from_tables / read_contacts)")
    if F.shape != (p.shape[0], d):
        raise InputError(f"contact forces must have shape ({p.shape[0]}, {d}), got {F.shape}")
    if not np.all(np.isfinite(F)):
        k = int(np.flatnonzero(~np.isfinite(F).all(axis=1))[0])
        raise InputError(f"contact force {k} (grains {p[k, 0]}-{p[k, 1]}) is not finite")
    return p, F, n, branch


def _vec(df, prefix, d):
    cols = [prefix + a for a in _AXES[:d]]
    if all(c in df.columns for c in cols):
        v = df[cols].to_numpy(dtype=float)
        return v if np.all(np.isfinite(v)) else None
    return None


def _unit(v):
    norm = np.linalg.norm(v, axis=1)
    return v / np.where(norm > 0, norm, 1.0)[:, None], norm


#: normal from the grain to an axis wall named by a reader (``xmin`` lies at small x: -e_x)
_AXIS_WALLS = {f"{a}{side}": (k, -1.0 if side == "min" else 1.0) for k, a in enumerate(_AXES)
               for side in ("min", "max")}


def _wall_contacts(pk, K, walls="auto"):
    """Wall contacts: grain (W,), force by the grain on the wall (W, D), lever arm from the centre
    to the contact point (W, D), unit normal grain -> wall (W, D), wall name (W,), normal known (W,)."""
    d = pk.dim
    empty = (np.zeros(0, np.int64), np.zeros((0, d)), np.zeros((0, d)), np.zeros((0, d)),
             np.zeros(0, object), np.zeros(0, bool))
    if walls is None or walls is False:
        return empty
    R = pk.radii
    if isinstance(walls, str):
        if walls != "auto":
            raise InputError(f"walls must be 'auto', None/False or a table of wall rows, got {walls!r}")
        wf = getattr(K, "wall_forces", None)
        if wf is None:
            return empty
        wf = np.asarray(wf, float)
        g = np.flatnonzero(np.any(wf != 0, axis=1))
        f = -wf[g]                                   # by the grain on the wall
        n, _ = _unit(f)
        return g, f, R[g][:, None] * n, n, np.full(g.size, "walls", object), np.zeros(g.size, bool)
    if not isinstance(walls, pd.DataFrame):
        raise InputError(f"walls must be 'auto', None/False or a DataFrame of wall rows, got {type(walls).__name__}")
    w, g = wall_rows(pk, walls)
    if w is None:
        return empty
    n = _vec(w, "n", d)
    c = _vec(w, "c", d)
    f = _vec(w, "f", d)
    r = None
    if c is not None:
        r = c - pk.centres[g]
    if n is None and c is not None:
        n, norm = _unit(r)
        if np.any(norm == 0):
            n = None
    if n is None and "wall" in w.columns:   # axis walls named xmin, ymax, ...: their normals
        names = w["wall"].astype(str).str.lower().to_numpy()
        if np.isin(names, list(_AXIS_WALLS)).all() and all(_AXIS_WALLS[v][0] < d for v in set(names)):
            n = np.zeros((len(w), d))
            ax = np.array([_AXIS_WALLS[v][0] for v in names], np.int64)
            n[np.arange(len(w)), ax] = [_AXIS_WALLS[v][1] for v in names]
    if f is None:
        if "fn" not in w.columns or n is None:
            raise InputError("walls table needs fx, fy[, fz] (force by the grain on the wall), or fn with "
                             "a normal nx, ny[, nz] or a contact point cx, cy[, cz]")
        f = w["fn"].to_numpy(float)[:, None] * n
        if d == 2 and "ft" in w.columns:
            f = f + w["ft"].to_numpy(float)[:, None] * np.column_stack([-n[:, 1], n[:, 0]])
    known = np.full(len(w), n is not None)
    if n is None:
        n, _ = _unit(f)
    else:
        n, _ = _unit(n)
    if r is None:
        r = R[g][:, None] * n
    name = (w["wall"].astype(str).to_numpy().astype(object) if "wall" in w.columns
            else np.full(len(w), "wall", object))
    return g, f, r, n, name, known


def _split(F, n):
    """Normal component along n (> 0 compressive) and |tangential part|."""
    fn = np.einsum("ij,ij->i", F, n)
    ft = np.linalg.norm(F - fn[:, None] * n, axis=1)
    return fn, ft


def contact_forces(K, packing=None, walls="auto"):
    r"""The measured force of every contact, split into normal and tangential parts.

    Provenance: standard decomposition of contact forces (e.g. Radjai et al., PRL 77, 274 (1996)).

    Parameters
    ----------
    K : Contacts
        With vector forces ``K.attrs["force"]`` (by ``pairs[:, 0]`` on
        ``pairs[:, 1]``) or normal forces ``K.attrs["fn"]``; normals
        ``K.attrs["normal"]`` (from ``pairs[:, 0]`` to ``pairs[:, 1]``) when
        stored, else the branch vectors.
    packing : Packing, optional
        Default ``K.packing``.
    walls : "auto", DataFrame or None
        Wall contacts (module docstring): ``"auto"`` lumps ``K.wall_forces``
        into one wall row per grain, a table gives one row per wall contact,
        None leaves them out.

    Returns
    -------
    DataFrame, one row per contact
        The first ``K.n_pairs`` rows are K's contacts in order, then the wall
        contacts. ``i``, ``j`` (grain indices; ``j = -1`` for a wall), ``wall``
        (``""`` for grain-grain, else the wall's name; ``"walls"`` for a lumped
        wall force), ``fx fy [fz]`` (force by i on j, or by the grain on the
        wall), ``nx ny [nz]`` (unit normal from i to j / to the wall), ``fn``
        (:math:`\mathbf f\cdot\mathbf n`, > 0 compressive), ``ft``
        (:math:`|\mathbf f - f_n\mathbf n|`; NaN for a wall contact whose
        normal is unknown), ``f`` (:math:`|\mathbf f|`).

    Examples
    --------
    >>> import numpy as np, granet as gn
    >>> pk = gn.Packing([[0.0, 1.0], [2.0, 1.0]], 1.0)
    >>> K = gn.Contacts(2, [[0, 1]], attrs={"force": [[3.0, 4.0]]}, packing=pk)
    >>> contact_forces(K)[["i", "j", "fn", "ft", "f"]].to_numpy().tolist()
    [[0.0, 1.0, 3.0, 4.0, 5.0]]
    """
    pk = _packing(K, packing)
    d = pk.dim
    p, F, n, _ = _grain_contacts(K, pk)
    fn, ft = _split(F, n)
    g, fw, _, nw, name, known = _wall_contacts(pk, K, walls)
    fnw, ftw = _split(fw, nw)
    ftw = np.where(known, ftw, np.nan)
    out = {"i": np.r_[p[:, 0], g], "j": np.r_[p[:, 1], np.full(g.size, -1, np.int64)],
           "wall": np.r_[np.full(p.shape[0], "", object), name]}
    Fa, na = np.vstack([F, fw]), np.vstack([n, nw])
    for k, a in enumerate(_AXES[:d]):
        out["f" + a] = Fa[:, k]
    for k, a in enumerate(_AXES[:d]):
        out["n" + a] = na[:, k]
    out.update(fn=np.r_[fn, fnw], ft=np.r_[ft, ftw], f=np.linalg.norm(Fa, axis=1))
    return pd.DataFrame(out)


def _frictional(ft, f, mu, frictional):
    if frictional is not None:
        return bool(frictional)
    if mu is not None and float(mu) > 0:
        return True
    fmax = float(np.max(f)) if f.size else 0.0
    ft = ft[np.isfinite(ft)]
    return bool(ft.size and fmax > 0 and ft.max() > TANGENTIAL_TOL * fmax)


def _carrying(f, force_tol):
    if force_tol is None:
        force_tol = FORCE_TOL
    force_tol = float(force_tol)
    if not force_tol >= 0:
        raise InputError(f"force_tol must be >= 0, got {force_tol}")
    scale = float(f.mean()) if f.size else 0.0
    return f > force_tol * scale, force_tol * scale


def _remove_rattlers(n, a, b, gw, zmin):
    """Iterated removal: grains with fewer than zmin force-carrying contacts among the grains left
    (walls always count). Returns the rattler mask and the number of rounds."""
    rattler = np.zeros(n, bool)
    zw = np.bincount(gw, minlength=n)
    rounds = 0
    while True:
        live = ~rattler[a] & ~rattler[b]
        z = np.bincount(a[live], minlength=n) + np.bincount(b[live], minlength=n) + zw
        new = ~rattler & (z < zmin)
        if not new.any():
            return rattler, rounds, z
        rattler |= new
        rounds += 1


def coordination(pk, K, mu=None, frictional=None, force_tol=None, walls="auto", gravity=True):
    r"""Coordination numbers, rattlers and friction-wedged grains of a measured force network.

    Provenance: the rattler rule and the mechanical coordination number are the
    literature's (van Hecke, J. Phys.: Condens. Matter 22, 033101 (2010);
    Shundyak, van Hecke & van Saarloos, PRE 75, 010301 (2007)); the force
    tolerance, the treatment of walls and ``wedged`` are granet's own.

    A contact *carries force* when :math:`|\mathbf f| > \mathrm{tol}\cdot
    \langle|\mathbf f|\rangle` (mean over the grain-grain and wall contacts;
    ``force_tol``, default :data:`FORCE_TOL` = 1e-6). A grain is a
    *rattler* when it has fewer force-carrying contacts (walls included) than
    it needs to be held generically:

    - frictional: fewer than 2 (two frictional contacts can hold a grain);
    - frictionless, ``gravity=False`` (a jammed packing without body forces,
      the literature's rule): fewer than D + 1;
    - frictionless under gravity (``gravity=True``, the default; granet's
      adaptation): fewer than D, since D normal forces balance the weight (a
      disk in the groove between two lower disks is held by two contacts). The
      jammed rule would call such weight-carrying grains rattlers (a third of
      the grains of the frictionless deposition in ``tests/data/lammps``).

    The removal is iterated: a rattler's
    contacts no longer count for its neighbours, which may become rattlers in
    turn, until no grain is left below the threshold (the standard procedure).
    A wall never becomes a rattler.

    *Wedged* (granet's own definition): a frictional non-rattler all of whose
    force-carrying contacts (walls included) touch it strictly above its
    centre along ``pk.down`` (contact point ``r_c`` with :math:`\mathbf r_c
    \cdot\hat g < -10^{-9} R_i`). Its normal forces then all push it down, so
    only the tangential (friction) forces hold it against gravity. Always
    False in a frictionless packing.

    Parameters
    ----------
    pk : Packing
    K : Contacts
        With measured forces (see :func:`contact_forces`).
    mu : float, optional
        Friction coefficient; ``mu > 0`` makes the packing frictional.
    frictional : bool, optional
        Force the rule. Default: frictional when ``mu > 0`` or the data hold
        tangential forces (largest :math:`|f_t|` above 1e-6 of the largest :math:`|f|`).
    force_tol : float, optional
        Relative force tolerance (default 1e-6).
    walls : "auto", DataFrame or None
        Wall contacts (module docstring). With ``"auto"`` a grain touching
        two walls counts one wall contact; pass the wall rows to count each.
    gravity : bool
        The grains carry their weight (the frictionless rule is z < D, not
        z < D + 1); the frictional rule does not change.

    Returns
    -------
    DataFrame, one row per grain
        ``grain`` (index), ``id``, ``z`` (force-carrying contacts, walls
        included), ``z_walls`` (of them with walls), ``rattler``, ``z_m``
        (force-carrying contacts with non-rattlers and walls, 0 for rattlers),
        ``wedged``. ``df.attrs``: ``rule`` (``"frictional: z < 2"``,
        ``"frictionless: z < 3"`` (D + 1, 2D, ``gravity=False``) or
        ``"frictionless under gravity: z < 2"`` (D, 2D)), ``frictional``,
        ``force_tol`` (the absolute force threshold), ``z_mean`` (mean ``z``
        over all grains), ``z_m`` (mechanical coordination: mean of ``z_m``
        over the non-rattlers, i.e. (2 C + C_w) / N' with C the force-carrying
        grain-grain and C_w the wall contacts among the N' non-rattlers),
        ``z_m_bulk`` (2 C / N', walls left out), ``z_iso`` (isostatic value:
        D + 1 frictional, 2D frictionless), ``rattler_fraction``,
        ``rattlers``, ``rounds`` (removal rounds), ``wedged``, ``gravity``.

    Examples
    --------
    >>> import numpy as np, granet as gn
    >>> pk = gn.Packing([[0.0, 1.0], [2.0, 1.0], [1.0, 1.0 + 3 ** 0.5], [5.0, 1.0]], 1.0)
    >>> n = np.array([[0.5, 3 ** 0.5 / 2], [-0.5, 3 ** 0.5 / 2]])
    >>> floor = [[0.0, 0.5], [0.0, 0.5], [0.0, 0.0], [0.0, 0.0]]     # the floor holds 0 and 1
    >>> K = gn.Contacts(4, [[0, 2], [1, 2]], attrs={"force": n / 3 ** 0.5}, packing=pk,
    ...                 wall_forces=floor)                          # 2 rests on 0 and 1
    >>> c = coordination(pk, K, frictional=True)
    >>> c.z.tolist(), c.rattler.tolist(), c.attrs["rule"], c.attrs["z_m"]
    ([2, 2, 2, 0], [False, False, False, True], 'frictional: z < 2', 2.0)
    """
    from ..packing import Packing

    if not isinstance(pk, Packing):
        raise InputError(f"pk must be a Packing, got {type(pk).__name__}")
    pk = _packing(K, pk)
    n, d = pk.n, pk.dim
    p, F, nrm, branch = _grain_contacts(K, pk)
    fn, ft = _split(F, nrm)
    g, fw, rw, nw, _, known = _wall_contacts(pk, K, walls)
    fa = np.r_[np.linalg.norm(F, axis=1), np.linalg.norm(fw, axis=1)]
    carry, thr = _carrying(fa, force_tol)
    cg, cw = carry[: p.shape[0]], carry[p.shape[0]:]
    ftw = _split(fw, nw)[1][known]
    fric = _frictional(np.r_[ft, ftw], fa, mu, frictional)
    gravity = bool(gravity)
    zmin = 2 if fric else (d if gravity else d + 1)
    a, b = p[cg, 0], p[cg, 1]
    gw = g[cw]
    zw = np.bincount(gw, minlength=n)
    z = np.bincount(a, minlength=n) + np.bincount(b, minlength=n) + zw
    rattler, rounds, zm = _remove_rattlers(n, a, b, gw, zmin)
    zm = np.where(rattler, 0, zm)
    # wedged: every force-carrying contact point above the centre
    down = np.asarray(pk.down, float)
    R = pk.radii
    t = R[p[:, 0]] / (R[p[:, 0]] + R[p[:, 1]])
    hi_i = (t[:, None] * branch) @ down < -1e-9 * R[p[:, 0]]          # contact above centre i
    hi_j = (-(1 - t)[:, None] * branch) @ down < -1e-9 * R[p[:, 1]]   # contact above centre j
    below = (np.bincount(p[cg, 0], weights=~hi_i[cg], minlength=n)
             + np.bincount(p[cg, 1], weights=~hi_j[cg], minlength=n)
             + np.bincount(gw, weights=~(rw[cw] @ down < -1e-9 * R[gw]), minlength=n))
    wedged = fric & ~rattler & (z > 0) & (below == 0)
    keep = ~rattler
    nk = int(keep.sum())
    live = keep[p[:, 0]] & keep[p[:, 1]] & cg
    C, Cw = int(live.sum()), int(np.sum(keep[gw]))
    ids = np.asarray(pk.ids) if pk.ids is not None else np.arange(n)
    df = pd.DataFrame({"grain": np.arange(n), "id": ids, "z": z, "z_walls": zw, "rattler": rattler,
                       "z_m": zm, "wedged": wedged})
    if n and nk == 0:
        warnings.warn(f"every grain of the {n} is a rattler (rule {'frictional' if fric else 'frictionless'}"
                      f" z < {zmin}, force_tol {thr:.3g}): z_m is NaN", GranetWarning, stacklevel=2)
    df.attrs.update(
        rule=("frictional: z < 2" if fric else
              f"frictionless under gravity: z < {d}" if gravity else f"frictionless: z < {d + 1}"),
        frictional=fric, gravity=gravity,
        force_tol=thr, z_mean=float(z.mean()) if n else np.nan,
        z_m=(2 * C + Cw) / nk if nk else np.nan, z_m_bulk=2 * C / nk if nk else np.nan,
        z_iso=d + 1 if fric else 2 * d, rattler_fraction=float(rattler.mean()) if n else np.nan,
        rattlers=int(rattler.sum()), rounds=rounds, wedged=int(wedged.sum()))
    return df
