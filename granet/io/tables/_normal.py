"""The normal form of imported data (grains and contacts tables) and its conversion to core types."""

import warnings

import numpy as np
import pandas as pd

from ..._errors import GranetWarning, InputError
from ..._validate import as_bool_array, number
from ...network import Contacts
from ...network._contacts import warn_overlaps
from ...packing import Packing
from .._common import fail, line_of, to_numeric

__all__ = ["check_grains", "check_contacts", "from_tables", "to_tables", "FLOOR_WALLS"]

#: Wall names that ``from_tables(floor="auto")`` takes as the floor (the base), whatever ``down``.
FLOOR_WALLS = ("floor", "bottom", "base")


def floor_walls(down, dim):
    """Names of the walls under a packing: FLOOR_WALLS and the axis wall on the side
    ``down`` points to (``ymin`` for the default 2D gravity, ``ymax`` for image coordinates)."""
    g = -np.eye(dim)[-1] if down is None else np.asarray(down, float).ravel()
    if g.shape != (dim,) or not np.all(np.isfinite(g)) or not np.any(g):
        return FLOOR_WALLS  # Packing reports the bad down
    k = dim - 1 - int(np.argmax(np.abs(g)[::-1]))
    return FLOOR_WALLS + (_AXES[k] + ("max" if g[k] > 0 else "min"),)

_AXES = "xyz"


def _dim(grains):
    return 3 if "z" in grains.columns else 2


def _src(df):
    return df.attrs.get("source")


def check_grains(grains):
    """Validate a grains table in normal form; returns it with canonical dtypes.

    Raises :class:`FormatError` naming the file and line when the table came
    from a file (``attrs["source"]``), :class:`InputError` otherwise.
    """
    if not isinstance(grains, pd.DataFrame):
        raise InputError(f"grains must be a pandas DataFrame, got {type(grains).__name__}")
    src = _src(grains)
    need = ["id", "x", "y", "r"]
    miss = [c for c in need if c not in grains.columns]
    if miss:
        fail(f"grains table lacks column(s) {miss} (has {list(grains.columns)}){_numeric_header(grains)}",
             src)
    out = {c: grains[c] for c in grains.columns}
    out["id"] = to_numeric(grains, "id", "grain id", integer=True)
    for c in ["x", "y", "z", "r", "mass"]:
        if c in grains.columns:
            what = {"r": "radius", "mass": "mass"}.get(c, f"coordinate {c}")
            out[c] = v = to_numeric(grains, c, what)
            if not np.all(np.isfinite(v)):
                k = int(np.flatnonzero(~np.isfinite(v))[0])
                fail(f"{what} is not finite ({v[k]})", src, line_of(grains, grains.index[k]), grains.index[k])
    r = out["r"]
    ids = out["id"]
    if np.any(r <= 0):
        k = int(np.flatnonzero(r <= 0)[0])
        fail(f"radius of grain {ids[k]} must be > 0, got {r[k]}", src,
             line_of(grains, grains.index[k]), grains.index[k])
    if "mass" in out and np.any(out["mass"] < 0):
        k = int(np.flatnonzero(out["mass"] < 0)[0])
        fail(f"mass of grain {ids[k]} is negative", src, line_of(grains, grains.index[k]),
             grains.index[k])
    dup = pd.Index(ids).duplicated(keep="first")
    if dup.any():
        k = int(np.flatnonzero(dup)[0])
        first = int(np.flatnonzero(ids == ids[k])[0])
        l0, l1 = line_of(grains, grains.index[first]), line_of(grains, grains.index[k])
        also = f" (first at line {l0})" if l0 is not None else f" (first at row {grains.index[first]})"
        fail(f"grain id {ids[k]} is duplicated{also}", src, l1, grains.index[k])
    if "on_floor" in out:
        def where(k):
            line = line_of(grains, grains.index[k])
            return f"grain {ids[k]}" + (f" at line {line}" if line is not None else "")
        try:
            out["on_floor"] = as_bool_array(grains["on_floor"].to_numpy(), "on_floor", where)
        except InputError as e:
            fail(str(e), src)
    return _frame(out, grains)


def _numeric_header(df):
    """A hint when the 'header' of a file is mostly numbers: a data line with a non-number in it."""
    off = df.attrs.get("line_offset")
    names = [str(c) for c in df.columns]
    nums = [c for c in names if _is_number(c)]
    if off is None or not names or len(nums) * 2 < len(names):
        return ""
    text = [c for c in names if not _is_number(c)]
    return (f"; line {int(off) - 1} was taken as a header because {text[0]!r} is not a number: "
            "if it is data, fix that value (or pass header=False)")


def _is_number(text):
    try:
        float(text)
        return True
    except ValueError:
        return False


def _wall_mask(contacts):
    if "wall" not in contacts.columns:
        return np.zeros(len(contacts), dtype=bool)
    w = contacts["wall"]
    return (w.notna() & (w.astype(str) != "")).to_numpy()


def check_contacts(contacts):
    """Validate a contacts table in normal form; returns it with canonical dtypes."""
    if not isinstance(contacts, pd.DataFrame):
        raise InputError(f"contacts must be a pandas DataFrame, got {type(contacts).__name__}")
    src = _src(contacts)
    miss = [c for c in ("i", "j") if c not in contacts.columns]
    if miss:
        fail(f"contacts table lacks column(s) {miss} (has {list(contacts.columns)}){_numeric_header(contacts)}",
             src)
    out = {c: contacts[c] for c in contacts.columns}
    wall = _wall_mask(contacts)
    out["i"] = to_numeric(contacts, "i", "grain id i", integer=True)
    j = contacts["j"]
    if wall.any():
        j = j.where(~wall, -1)
    jf = j.to_frame("j")
    jf.attrs = dict(contacts.attrs)
    out["j"] = to_numeric(jf, "j", "grain id j", integer=True)
    if "wall" in contacts.columns:
        out["wall"] = contacts["wall"].where(wall, "").astype(str)
    for c in _FLOAT_COLS:
        if c in contacts.columns:
            out[c] = v = to_numeric(contacts, c, c, required=False)
            bad = np.isnan(v) & ~wall if c in _GRAIN_ONLY else np.zeros(v.shape, bool)
            if np.isinf(v).any() or bad.any():
                k = int(np.flatnonzero(np.isinf(v) | bad)[0])
                fail(f"contact value {c!r} is not finite ({v[k]})", src,
                     line_of(contacts, contacts.index[k]), contacts.index[k])
    self_ = (out["i"] == out["j"]) & ~wall
    if self_.any():
        k = int(np.flatnonzero(self_)[0])
        fail(f"contact joins grain {out['i'][k]} to itself", src,
             line_of(contacts, contacts.index[k]), contacts.index[k])
    return _frame(out, contacts)


def _frame(columns, like):
    """A DataFrame of ``columns`` with the index and attrs of ``like`` (no extra copies)."""
    cols = {k: (v.to_numpy() if isinstance(v, pd.Series) and v.index is not like.index else v)
            for k, v in columns.items()}
    out = pd.DataFrame(cols, index=like.index, copy=False)
    out.attrs = dict(like.attrs)
    return out


_VEC = ("n", "f", "c", "b")
_FLOAT_COLS = ("fn", "ft", "nx", "ny", "nz", "fx", "fy", "fz", "cx", "cy", "cz", "bx", "by", "bz")
_GRAIN_ONLY = ("nx", "ny", "nz")


def _vec(df, prefix, dim):
    cols = [prefix + a for a in _AXES[:dim]]
    if all(c in df.columns for c in cols):
        return df[cols].to_numpy(dtype=np.float64)
    if any(c in df.columns for c in cols):
        present = [c for c in cols if c in df.columns]
        fail(f"contacts table has {present} but not all of {cols} (a {dim}D vector)", _src(df))
    return None


#: Inward normal (from the wall into the grain) of the axis walls a reader may name.
_WALL_NORMALS = {f"{a}{side}": (k, 1.0 if side == "min" else -1.0)
                 for k, a in enumerate(_AXES) for side in ("min", "max")}


def wall_forces_from_rows(cw, ids, dim, tangential=True):
    """(N, D) total force that the walls exert on each grain, from wall-contact rows,
    or None when the rows carry no force.

    A row's force is ``fx fy [fz]`` (exerted by grain ``i`` on the wall, the normal
    form's convention) or ``fn`` [``ft``] along the row's normal ``nx ny [nz]`` (from the
    grain to the wall) or, without one, the normal of an axis wall named ``xmin``,
    ``ymax``, … (the wall on that side of the box). The wall pushes back with the
    opposite force.
    """
    if len(cw) == 0:
        return None
    f = _vec(cw, "f", dim)
    if f is None:
        if "fn" not in cw.columns:
            return None
        nvec = _vec(cw, "n", dim)
        if nvec is None:
            names = cw["wall"].astype(str).str.lower().to_numpy()
            known = np.isin(names, list(_WALL_NORMALS))
            if not known.all():
                k = int(np.flatnonzero(~known)[0])
                warnings.warn(f"wall forces are not used: wall {names[k]!r} has no normal (give nx, ny"
                              f"{', nz' if dim == 3 else ''} or fx, fy{', fz' if dim == 3 else ''} on its "
                              "rows, or name axis walls xmin/xmax/...)", GranetWarning, stacklevel=3)
                return None
            nvec = np.zeros((len(cw), dim))
            ax = np.array([_WALL_NORMALS[v][0] for v in names], np.int64)
            sgn = np.array([_WALL_NORMALS[v][1] for v in names])
            bad = ax >= dim
            if bad.any():
                fail(f"wall {names[int(np.flatnonzero(bad)[0])]!r} names an axis a {dim}D packing has not",
                     _src(cw))
            nvec[np.arange(len(cw)), ax] = -sgn  # from the grain to the wall
        nvec = nvec / np.linalg.norm(nvec, axis=1)[:, None]
        f = cw["fn"].to_numpy(np.float64)[:, None] * nvec
        if tangential and dim == 2 and "ft" in cw.columns:
            f = f + cw["ft"].to_numpy(np.float64)[:, None] * np.column_stack([-nvec[:, 1], nvec[:, 0]])
    if not np.all(np.isfinite(f)):
        return None
    at = pd.Index(ids).get_indexer(cw["i"].to_numpy())
    ok = at >= 0
    wf = np.zeros((len(ids), dim))
    np.add.at(wf, at[ok], -f[ok])
    return wf


def from_tables(grains, contacts=None, *, down=None, box="auto", floor="auto", gravity=1.0,
                images="drop", tangential=True, image_cos=0.5, load_wall=None):
    r"""Core types from normal-form tables: a Packing, its Contacts K and per-contact forces.

    Parameters
    ----------
    grains : DataFrame
        Normal-form grains table (see :mod:`granet.io`): columns ``id``,
        ``x``, ``y`` [, ``z``], ``r``; optional ``mass``, ``on_floor``.
    contacts : DataFrame, optional
        Normal-form contacts table: ``i``, ``j`` (external grain ids);
        optional ``fn``, ``ft``, ``nx ny [nz]``, ``fx fy [fz]``,
        ``bx by [bz]``, ``cx cy [cz]``, ``wall``. Each undirected pair must
        appear once (the readers merge two-direction lists).
        Without contacts, K is empty.
    down : array_like, optional
        Direction of gravity; default :math:`-e_D`.
    box : "auto", sequence or None
        Periods of the horizontal axes (``np.inf`` = open). ``"auto"`` takes
        ``grains.attrs["periods"]`` when a reader stored it, else none.
    floor : "auto", "lowest", float or None
        ``"auto"``: the ``on_floor`` column if present; else the grains with
        a wall contact to the wall under the packing: named
        ``floor``/``bottom``/``base``, or the wall of the axis closest to
        ``down`` on its side (``ymin`` for the default 2D gravity, ``zmin``
        in 3D, ``ymax`` for image coordinates with ``down=(0, 1)``); else
        :class:`granet.Packing`'s ``"auto"`` (a flat wall under overlapping
        grains). ``"wall:NAME[,NAME…]"``: the grains with a wall contact to
        those walls (e.g. ``"wall:ymax"``, or a LAMMPS wall fix ID). Other
        values go to :class:`granet.Packing`.
    gravity : float, default 1
        Proper weights are ``mass * gravity`` when the table has ``mass``;
        otherwise the grain volume (area in 2D).
    images : {"drop", "keep", "error"}
        Contacts whose stored normal (or branch vector) disagrees with the
        minimum-image branch vector between the two centres (cosine below
        ``image_cos``) join periodic *images* across a boundary the packing
        does not wrap (e.g. the sheared Lees-Edwards boundary of a DEM box,
        or the vertical one). A weight-transmission DAG cannot cross them:
        ``"drop"`` removes them with a :class:`GranetWarning` naming how many
        (default); ``"keep"`` keeps them (their force direction comes from
        the stored normal); ``"error"`` raises.
        Without normals, contacts longer than 1.5 (r_i + r_j) count as images.
    tangential : bool, default True
        Add the tangential force ``ft`` (2D: along
        :math:`t = (-n_y, n_x)`) to the force vectors. In 3D a scalar
        ``ft`` has no direction and is ignored; give ``fx fy fz``.
    image_cos : float, default 0.5
        See ``images``.
    load_wall : str, optional
        For a packing loaded by a boundary instead of its weight (photoelastic
        disks lying flat and compressed or sheared, a DEM cell compressed by a
        wall): the wall of this name (a ``wall`` value of the contacts table,
        e.g. ``"ymax"``) loads the packing, and its load stands in for gravity,
        so that the paper's weight model applies along the load (granet's
        option, see ``docs/model.md``). ``down`` defaults to the wall's inward
        normal for axis walls (``ymax``: -y, ``xmin``: +x, ...; give ``down``
        for other names); each grain's proper weight is the normal force of
        that wall on it, projected on ``down`` (zero for the grains it does not
        touch; the grains' own weight is not added); its rows leave the
        contacts (they are the load, not a support: not in ``K.wall_forces``);
        with ``floor="auto"`` the floor is the opposite axis wall when the
        table has it (``ymin`` for ``ymax``). The other walls' measured forces
        stay, so :func:`granet.analysis.model_vs_measured` checks the model
        against the load that reaches the floor wall.

    Returns
    -------
    pk : Packing
        Grain order is the table's row order; ``pk.ids`` are the ``id`` column.
    K : Contacts
        Grain-grain contacts (wall contacts are not pairs of K; when their
        rows carry forces, ``K.wall_forces`` holds the total force the walls
        exert on each grain, which ``orientation="force"`` sends to the floor).
        ``K.attrs``: ``"normal"`` (unit vector from ``pairs[:,0]`` to
        ``pairs[:,1]``), ``"fn"``, ``"ft"`` when given, ``"force"`` when
        forces are known, ``"row"`` (index label of the table row), and every
        other numeric column of the table under its own name. A ``sender``
        column (the grain of the pair that rests on the other, by id, -1 for
        none, as :func:`write_contacts` writes it) becomes ``"sender"`` as grain
        indices, what ``gn.transmission(..., orientation="supports")`` reads.
    forces : ndarray, shape (M, D), or None
        Force exerted by ``K.pairs[:, 0]`` on ``K.pairs[:, 1]`` per contact,
        aligned to ``K.pairs``; None when the table has no force columns.
        Pass it to ``gn.transmission(pk, K, rule="measured", forces=forces)``.

    Examples
    --------
    >>> import pandas as pd, granet as gn
    >>> grains = pd.DataFrame({"id": [1, 2, 3], "x": [0.0, 2.0, 1.0],
    ...                        "y": [1.0, 1.0, 1.0 + 3 ** 0.5], "r": 1.0})
    >>> contacts = pd.DataFrame({"i": [3, 3], "j": [1, 2], "fn": [1.0, 3.0]})
    >>> pk, K, forces = gn.io.from_tables(grains, contacts)
    >>> K.pairs.tolist()
    [[0, 2], [1, 2]]
    >>> T = gn.transmission(pk, K, rule="measured", forces=forces)
    >>> T.matrix.toarray()[2].round(3).tolist()
    [0.25, 0.75, 0.0]
    """
    g = check_grains(grains)
    src_g = _src(g)
    gravity = number(gravity, "gravity", lo=0)
    image_cos = number(image_cos, "image_cos", lo=-1, hi=1)
    dim = _dim(g)
    ids = g["id"].to_numpy()
    x = g[list(_AXES[:dim])].to_numpy(dtype=np.float64)
    r = g["r"].to_numpy(dtype=np.float64)
    w0 = g["mass"].to_numpy() * gravity if "mass" in g.columns else None
    if w0 is None and gravity != 1.0:
        warnings.warn(f"gravity={gravity:g} is not used: the grains table has no 'mass' column, so the "
                      "proper weights are the grain volumes (areas in 2D)", GranetWarning, stacklevel=2)
    if isinstance(box, str):
        if box != "auto":
            raise InputError(f"box must be 'auto', a sequence of periods or None, got {box!r}")
        box = g.attrs.get("periods")
    if images not in ("drop", "keep", "error"):
        raise InputError(f"images must be 'drop', 'keep' or 'error', got {images!r}")
    c = None
    wall = np.zeros(0, bool)
    if contacts is not None:
        c = check_contacts(contacts)
        wall = _wall_mask(c)
    if load_wall is not None:
        c, wall, down, floor, w0 = _wall_load(c, wall, load_wall, ids, dim, down, floor, tangential)
    on_floor = None
    pk_floor = floor
    if isinstance(floor, str) and floor == "auto":
        if "on_floor" in g.columns:
            on_floor = g["on_floor"].to_numpy(dtype=bool)
        elif c is not None and wall.any():
            names = c["wall"].str.lower().to_numpy()
            fl = wall & np.isin(names, floor_walls(down, dim))
            if fl.any():
                on_floor = np.isin(ids, c["i"].to_numpy()[fl])
    elif isinstance(floor, str) and floor.startswith("wall:"):
        want = [w.strip().lower() for w in floor[5:].split(",") if w.strip()]
        names = c["wall"].str.lower().to_numpy() if c is not None and wall.any() else np.zeros(0, str)
        if not want or not np.isin(want, names).all():
            have = sorted(set(names[wall])) if names.size else []
            raise InputError(f"floor={floor!r}: the contacts table has no wall rows named "
                             f"{[w for w in want if w not in have] or want}; its walls are {have}")
        on_floor = np.isin(ids, c["i"].to_numpy()[wall & np.isin(names, want)])
        pk_floor = "auto"
    recorded = down is None and "down" in g.attrs
    if recorded:
        down = g.attrs["down"]
        if np.size(down) != dim:
            fail(f"the recorded direction of gravity {down} has not {dim} components", src_g)
    pk = Packing(x, r, weights=w0, ids=ids, box=box, down=down, floor=pk_floor, on_floor=on_floor)
    if on_floor is not None and pk_floor == "auto" and (recorded or down is None):
        _restore_floor(pk, g.attrs, gravity)
    if c is None:
        return pk, Contacts(pk.n, np.zeros((0, 2), np.int64), packing=pk), None
    cg = c[~wall]
    src = _src(c)
    index = pd.Index(ids)
    a = index.get_indexer(cg["i"].to_numpy())
    b = index.get_indexer(cg["j"].to_numpy())
    for col, arr in (("i", a), ("j", b)):
        if (arr < 0).any():
            k = int(np.flatnonzero(arr < 0)[0])
            lab = cg.index[k]
            fail(f"contact refers to grain id {cg[col].iloc[k]} ({col}), which is not in the grains table",
                 src, line_of(c, lab), lab)
    n = pk.n
    key = np.minimum(a, b).astype(np.int64) * n + np.maximum(a, b)
    dup = pd.Index(key).duplicated(keep="first")
    if dup.any():
        k = int(np.flatnonzero(dup)[0])
        first = int(np.flatnonzero(key == key[k])[0])
        l0 = line_of(c, cg.index[first])
        also = f"first at line {l0}" if l0 is not None else f"first at row {cg.index[first]}"
        fail(f"contact between grains {cg['i'].iloc[k]} and {cg['j'].iloc[k]} is listed twice ({also}); "
             "merge both directions first (the PeGS reader does, see merge=)", src,
             line_of(c, cg.index[k]), cg.index[k])
    d = pk.displacement(a, b)
    dist = np.linalg.norm(d, axis=1)
    if np.any(dist == 0):
        k = int(np.flatnonzero(dist == 0)[0])
        fail(f"grains {cg['i'].iloc[k]} and {cg['j'].iloc[k]} have the same centre", src,
             line_of(c, cg.index[k]), cg.index[k])
    warn_overlaps(pk, a, b, dist)
    u = d / dist[:, None]
    nvec = _vec(cg, "n", dim)
    fvec, bvec, cvec = (_unless_empty(_vec(cg, pre, dim)) for pre in "fbc")
    if nvec is None and bvec is not None:
        nvec = bvec
    if nvec is None and cvec is not None:
        nvec = cvec - x[a]
    if nvec is not None:
        norm = np.linalg.norm(nvec, axis=1)
        if np.any(norm == 0):
            k = int(np.flatnonzero(norm == 0)[0])
            fail("contact normal (or branch vector) is zero", src, line_of(c, cg.index[k]), cg.index[k])
        unit = np.abs(norm - 1.0) <= 4 * np.finfo(float).eps  # stored unit normals stay as they are
        nvec = np.where(unit[:, None], nvec, nvec / norm[:, None])
        image = np.einsum("ij,ij->i", nvec, u) < image_cos
    else:
        image = dist > 1.5 * (r[a] + r[b])
        nvec = u
    keep = np.ones(len(cg), dtype=bool)
    if image.any() and not np.any(np.isfinite(pk.box if pk.box is not None else [np.inf])):
        # no periodic axis: no images to join; the listed pair does not touch (a mistyped id?)
        k = int(np.flatnonzero(image)[0])
        why = ("centre distance {:.4g} > 1.5 (r_i + r_j) = {:.4g}".format(dist[k], 1.5 * (r[a[k]] + r[b[k]]))
               if "nx" not in cg.columns and bvec is None and cvec is None
               else "its stored normal points away from the other grain")
        per = infer_periods(x, r, a[image], b[image])
        hint = ("pass box= if they join periodic images across periodic sides" if per is None else
                "they look like contacts between periodic images across periodic sides: each is about "
                + " and ".join(f"{v:.10g} apart along {_AXES[k]}" for k, v in enumerate(per) if v)
                + f" (the period); pass box={[v if v else np.inf for v in per]} (granet analyze: --box "
                + ",".join(f"{v:.10g}" if v else "inf" for v in per) + ")")
        msg = (f"{int(image.sum())} listed contact(s) between grains that do not touch (e.g. grains "
               f"{cg['i'].iloc[k]}-{cg['j'].iloc[k]}: {why}); the packing has no periodic box: check "
               f"the contacts file (a mistyped id?), or {hint}")
        if images == "error":
            fail(msg, src, line_of(c, cg.index[k]), cg.index[k])
        if images == "drop":
            warnings.warn(f"dropped {msg}; images='keep' keeps them", GranetWarning, stacklevel=2)
            keep = ~image
    elif image.any():
        k = int(np.flatnonzero(image)[0])
        first = f"e.g. grains {cg['i'].iloc[k]}-{cg['j'].iloc[k]}"
        if images == "error":
            fail(f"{int(image.sum())} contacts join periodic images the packing does not wrap ({first}); "
                 "pass box= for periodic axes or images='drop'", src, line_of(c, cg.index[k]), cg.index[k])
        if images == "drop":
            warnings.warn(f"dropped {int(image.sum())} contacts that join periodic images across an "
                          f"unwrapped boundary ({first}); images='keep' keeps them", GranetWarning,
                          stacklevel=2)
            keep = ~image
    attrs = {"normal": nvec, "row": cg.index.to_numpy()}
    vec_cols = {p + a for p in _VEC for a in _AXES}
    for col in cg.columns:  # other numeric per-contact columns travel as K attributes
        if col not in ("i", "j", "wall", "fn", "ft") and col not in vec_cols and cg[col].dtype.kind in "biuf":
            attrs[str(col)] = _as_recorded(cg[col].to_numpy(), col in c.attrs.get("int_columns", ()))
    fn = cg["fn"].to_numpy(np.float64) if "fn" in cg.columns else None
    ft = cg["ft"].to_numpy(np.float64) if "ft" in cg.columns else None
    if fn is not None:
        attrs["fn"] = fn
    if ft is not None:
        attrs["ft"] = ft
    force = None
    if fvec is not None:
        force = fvec
    elif fn is not None:
        force = fn[:, None] * nvec
        if tangential and ft is not None and dim == 2:
            t = np.column_stack([-nvec[:, 1], nvec[:, 0]])
            force = force + ft[:, None] * t
    if force is not None:
        if not np.all(np.isfinite(force)):
            k = int(np.flatnonzero(~np.isfinite(force).all(axis=1))[0])
            fail("contact force is missing or not finite", src, line_of(c, cg.index[k]), cg.index[k])
        attrs["force"] = force
        pull = np.einsum("ij,ij->i", force, nvec) < 0
        if keep.sum() >= 10 and pull[keep].mean() > 0.5:
            warnings.warn(f"{pull[keep].mean():.0%} of the contact forces pull grain j towards i; the "
                          "normal form wants the force exerted BY i ON j (check the reader's force_on=)",
                          GranetWarning, stacklevel=2)
    pairs = np.column_stack([a, b])[keep]
    attrs = {k2: attrs[k2][keep] for k2 in _column_order(attrs, cg.columns)}
    for name in GRAIN_REFS:   # tables name grains by id; Contacts attributes by index
        if name in attrs:
            attrs[name] = _ids_as_indices(index, attrs[name], pairs, name, src, c, cg.index[keep])
    wf = wall_forces_from_rows(c[wall], ids, dim, tangential) if wall.any() else None
    if wf is None and c.attrs.get("wall_forces"):  # written by granet: K had wall forces, all zero
        wf = np.zeros((n, dim))
    K = Contacts(n, pairs, attrs=attrs, packing=pk, wall_forces=wf)
    return pk, K, (np.array(K.attrs["force"]) if "force" in K.attrs else None)


def _wall_load(c, wall, name, ids, dim, down, floor, tangential):
    """``from_tables(load_wall=name)``: the contacts without that wall, down, floor and the weights."""
    if not isinstance(name, str) or not name.strip():
        raise InputError(f"load_wall must be the name of a wall of the contacts table, got {name!r}")
    name = name.strip().lower()
    names = c["wall"].astype(str).str.lower().to_numpy() if c is not None and wall.any() else np.zeros(0, str)
    mine = wall & (names == name) if names.size else np.zeros(len(wall), bool)
    if not mine.any():
        have = sorted(set(names[wall])) if names.size else []
        raise InputError(f"load_wall={name!r}: the contacts table has no wall rows of that name; its walls "
                         f"are {have}" + ("" if c is not None else " (no contacts table)"))
    if down is None:
        if name not in _WALL_NORMALS or _WALL_NORMALS[name][0] >= dim:
            raise InputError(f"load_wall={name!r} is not an axis wall (xmin, xmax, ymin, ...) of a {dim}D "
                             "packing: give down= (the direction the wall pushes the packing)")
        k, sgn = _WALL_NORMALS[name]
        down = np.eye(dim)[k] * sgn + 0.0   # no -0.0
    g = np.asarray(down, float).ravel()
    if g.shape != (dim,) or not np.all(np.isfinite(g)) or not np.any(g):
        raise InputError(f"down must be a non-zero vector of {dim} finite components, got {down!r}")
    g = g / np.linalg.norm(g)
    wf = wall_forces_from_rows(c[mine], ids, dim, tangential)
    if wf is None:
        raise InputError(f"load_wall={name!r}: the rows of that wall carry no force (fx, fy[, fz], or fn "
                         "along a normal or an axis wall's name)")
    load = wf @ g
    if (load < -1e-12 * max(np.abs(load).max(), 1e-300)).any():
        k = int(np.argmin(load))
        warnings.warn(f"load_wall={name!r}: the wall pulls grain {ids[k]} against down ({load[k]:.4g}); "
                      "such pulls count as no load", GranetWarning, stacklevel=3)
    if isinstance(floor, str) and floor == "auto" and name in _WALL_NORMALS:
        other = name[:1] + ("max" if name.endswith("min") else "min")
        if (wall & (names == other)).any():
            floor = "wall:" + other
    rest = c[~mine]
    rest.attrs = dict(c.attrs)
    return rest, _wall_mask(rest), g, floor, np.maximum(load, 0.0)


def infer_periods(x, r, a, b):
    """The horizontal periods that explain the long contacts ``a[k]``-``b[k]``, or None.

    A contact across a periodic side of period L along axis k joins grains whose offset along k
    is L minus the offset of the touching images: about L - sqrt((r_a + r_b)^2 - s^2), with s
    the distance along the other axes. Each long contact (offset > r_a + r_b along one horizontal
    axis) gives such an estimate; the median per axis is the period when every long contact,
    wrapped with it, joins grains within 1.5 (r_a + r_b) of each other. Returns a list with one
    entry per horizontal axis (0.0 for an axis no contact crosses).
    """
    if len(a) == 0:
        return None
    d = x[b] - x[a]
    s = r[a] + r[b]
    dim = x.shape[1]
    big = np.abs(d[:, :-1]) > s[:, None]
    if not big.any(axis=1).all():
        return None  # a long contact along the vertical: not a horizontal period
    per = []
    for k in range(dim - 1):
        one = big[:, k] & (big.sum(axis=1) == 1)
        if not one.any():
            per.append(0.0)
            continue
        other = np.delete(d[one], k, axis=1)
        side = np.sqrt(np.maximum(s[one] ** 2 - np.einsum("ij,ij->i", other, other), 0.0))
        per.append(float(np.median(np.abs(d[one, k]) + side)))
    if not any(per):
        return None
    w = d.copy()
    for k, v in enumerate(per):
        if v:
            w[:, k] -= v * np.round(w[:, k] / v)
    if np.all(np.linalg.norm(w, axis=1) <= 1.5 * s):
        return per
    return None


def _column_order(attrs, columns):
    """The attribute names in the order of their columns in the table (a vector at its first
    component), then the others: K read back lists its attributes as the K that was written."""
    vec = {p + a: name for p, name in (("n", "normal"), ("f", "force"), ("b", "branch")) for a in _AXES}
    order = list(dict.fromkeys(vec.get(str(c), str(c)) for c in columns))
    return [k for k in order if k in attrs] + [k for k in attrs if k not in order]


def _unless_empty(v):
    """A vector column with no value on any grain row (only wall rows have it) is absent."""
    return None if v is None or (v.size and np.isnan(v).all()) else v


def _as_recorded(v, integer):
    """A column recorded as integer (``attrs["int_columns"]``), read as floats because of the
    empty cells of wall rows, back as int64 (unchanged if not every value is integral)."""
    if integer and v.dtype.kind == "f" and np.all(np.isfinite(v)) and np.all(v == np.round(v)):
        return v.astype(np.int64)
    return v


def _restore_floor(pk, attrs, gravity):
    """The floor height, floor policy and given fields recorded with a packing written by granet
    (its floor flags are the ``on_floor`` column), so that the re-read packing equals it."""
    if "floor_policy" in attrs:
        pk._floor = None if attrs.get("floor") is None else float(attrs["floor"])
        pk._floor_policy = str(attrs["floor_policy"])
    if "given" in attrs:
        pk._given = frozenset(attrs["given"]) | (frozenset({"weights"}) if gravity != 1.0 else frozenset())


def to_tables(pk, K=None):
    """Normal-form tables of a packing and its contacts (the inverse of :func:`from_tables`).

    Parameters
    ----------
    pk : Packing
    K : GrainGraph, optional
        Its ``attrs`` ``"normal"`` and ``"force"`` become ``nx ny [nz]`` and
        ``fx fy [fz]``; ``"fn"``, ``"ft"`` and other scalar attributes are kept
        under their own names.

    Returns
    -------
    grains : DataFrame
        ``id, x, y[, z], r, mass, on_floor`` (``mass`` = proper weight ``w0``).
    contacts : DataFrame or None
        ``i, j`` (external ids) and the attributes.

    Examples
    --------
    >>> import granet as gn
    >>> pk = gn.Packing([[0.0, 1.0], [2.0, 1.0]], 1.0)
    >>> grains, contacts = gn.io.to_tables(pk, gn.contacts(pk))
    >>> list(grains.columns), contacts[["i", "j"]].values.tolist()
    (['id', 'x', 'y', 'r', 'mass', 'on_floor'], [[0, 1]])
    """
    from ._meta import packing_meta

    dim = pk.dim
    g = pd.DataFrame({"id": np.asarray(pk.ids)})
    for k in range(dim):
        g[_AXES[k]] = pk.centres[:, k]
    g["r"] = pk.radii
    g["mass"] = pk.weights
    g["on_floor"] = np.asarray(pk.on_floor)
    g.attrs = packing_meta(pk)
    if K is None:
        return g, None
    ids = np.asarray(pk.ids)
    return g, with_wall_rows(pd.DataFrame(contact_columns(K, ids, dim)), K, ids, dim)


def wall_rows(pk, walls):
    """The wall rows of a contacts table (``wall`` named, else ``j == -1``) and their grains as
    indices of ``pk``: ``(rows, grains)``, or ``(None, None)`` when the table has none."""
    w = walls
    if "wall" in w.columns:
        w = w[w["wall"].fillna("").astype(str).to_numpy() != ""]
    elif "j" in w.columns:
        w = w[w["j"].to_numpy() == -1]
    if len(w) == 0:
        return None, None
    if "i" not in w.columns:
        raise InputError("walls table needs a column 'i' (the grain id of each wall contact)")
    g = pk.index(w["i"].to_numpy()) if pk.ids is not None else np.asarray(w["i"], np.int64)
    return w, g


#: Per-contact attributes that hold grain indices (tables hold external ids; -1 stays -1).
GRAIN_REFS = ("sender",)


def _ids_as_indices(index, values, pairs, name, src, table, labels):
    """The grain ids of column ``name`` as grain indices (-1 stays -1); each must be one of the
    contact's two grains (``FormatError``/``InputError`` naming the row otherwise)."""
    v = np.asarray(values)
    if v.dtype.kind == "f":
        bad = ~np.isfinite(v) | (v != np.round(v))
        if bad.any():
            k = int(np.flatnonzero(bad)[0])
            fail(f"{name} {v[k]!r} is not a grain id", src, line_of(table, labels[k]), labels[k])
        v = v.astype(np.int64)
    none = v == -1
    idx = index.get_indexer(v)
    idx = np.where(none, -1, idx).astype(np.int64)
    for k in np.flatnonzero((idx < 0) & ~none)[:1]:
        fail(f"{name} {v[k]} is not a grain id", src, line_of(table, labels[k]), labels[k])
    ok = none | (idx == pairs[:, 0]) | (idx == pairs[:, 1])
    for k in np.flatnonzero(~ok)[:1]:
        fail(f"{name} {v[k]} is not one of the contact's grains {index[pairs[k, 0]]}, "
             f"{index[pairs[k, 1]]}", src, line_of(table, labels[k]), labels[k])
    return idx


def contact_columns(K, ids, dim):
    """``{column: array}`` of the pairs of K: ``i, j`` (external ids) and its attributes (vectors
    ``normal``/``force``/``branch`` as ``nx ny [nz]`` …, grain references as external ids)."""
    p = K.pairs
    out = {"i": ids[p[:, 0]], "j": ids[p[:, 1]]}
    for name, val in K.attrs.items():
        v = np.asarray(val)
        if name == "row":
            continue
        if v.ndim == 2 and v.shape[1] == dim and name in ("normal", "force", "branch"):
            pre = {"normal": "n", "force": "f", "branch": "b"}[name]
            for k in range(dim):
                out[pre + _AXES[k]] = v[:, k]
        elif v.ndim == 1:
            if name in GRAIN_REFS and v.dtype.kind in "iu" and len(ids):
                at = ids[np.clip(v, 0, len(ids) - 1)]
                v = np.where(v >= 0, at, -1) if ids.dtype.kind in "iu" else \
                    np.where(v >= 0, at.astype(object), None)
            out[name] = v
    return out


def with_wall_rows(c, K, ids, dim):
    """The contacts table ``c`` with one wall row (``j = -1``, ``wall = "wall"``, ``fx fy [fz]``
    the force by the grain on the walls) per grain on which ``K.wall_forces`` is not zero; its
    ``attrs`` record the integer columns (the wall rows' empty cells make them floats in a file)."""
    wf = getattr(K, "wall_forces", None)
    if wf is None:
        return c
    wf = np.asarray(wf)
    at = np.flatnonzero(np.any(wf != 0, axis=1))
    ints = [str(k) for k in c.columns if k not in ("i", "j") and c[k].dtype.kind in "iub"]
    rows = pd.DataFrame({"i": ids[at], "j": np.full(at.size, -1, np.int64),
                         **{"f" + _AXES[k]: -wf[at, k] for k in range(dim)}})
    rows["wall"] = "wall"
    c = c.copy()
    c["wall"] = ""
    out = pd.concat([c, rows], ignore_index=True) if at.size else c
    for k in ints:  # a bool column with empty wall cells: keep it numeric (0/1), not object
        if out[k].dtype == object:
            out[k] = out[k].astype(np.float64)
    out.attrs = {"int_columns": ints, "wall_forces": True}
    return out
