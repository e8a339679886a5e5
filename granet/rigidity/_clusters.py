"""Rigid clusters of a contact network: bodies, bonds and the result tables."""

import warnings
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from .._errors import GranetWarning, InputError
from ..io._api import wall_rows
from .._validate import number
from ._pebble import pebble_game

__all__ = ["Rigidity", "rigid_clusters", "SLIDING_TOL"]

#: relative tolerance of the Coulomb limit: a contact slides when |f_t| >= (1 - tol) mu f_n
SLIDING_TOL = 1e-3
GAMES = ("auto", "(2,3)", "(3,3)", "rank")
SUMMARY = ["clusters", "largest_grains", "largest_contacts", "floppy_modes", "redundant", "game",
           "bodies", "bonds", "sliding"]


@dataclass
class Rigidity:
    """The rigid clusters of a contact network (the result of :func:`rigid_clusters`).

    Attributes
    ----------
    contacts : DataFrame, one row per contact
        The grain-grain contacts in the order of ``K.pairs``, then the wall
        contacts: ``i``, ``j`` (grain indices; ``j = -1`` for a wall), ``wall``
        (``""`` or the wall's name), ``cluster`` (label of the rigid cluster
        holding the contact, -1 when in none), ``sliding`` (at the Coulomb
        limit: one constraint instead of two; False in a frictionless game),
        ``bonds`` (constraints of the contact: 1 or 2 in 2D, 1 or 3 in 3D).
    grains : DataFrame, one row per (grain, cluster) membership
        ``grain`` (index), ``id`` (external id), ``cluster``. A grain joining
        two rigid clusters (a hinge) has two rows; a grain in none has none.
    clusters : DataFrame, one row per rigid cluster
        ``cluster`` (0 is the largest: clusters are sorted by grains, then
        contacts, then smallest grain id), ``grains``, ``contacts``, ``walls``
        (walls in it).
    summary : DataFrame, one row
        ``clusters``, ``largest_grains``, ``largest_contacts``,
        ``floppy_modes``, ``redundant``, ``game``, ``bodies`` (grains and
        walls), ``bonds`` (constraints), ``sliding`` (sliding contacts).
    """

    contacts: pd.DataFrame
    grains: pd.DataFrame
    clusters: pd.DataFrame
    summary: pd.DataFrame
    attrs: dict = field(default_factory=dict)

    @property
    def game(self):
        """``"(2,3)"``, ``"(3,3)"`` or ``"rank"``."""
        return str(self.summary["game"].iloc[0])

    @property
    def floppy_modes(self):
        return int(self.summary["floppy_modes"].iloc[0])

    @property
    def redundant(self):
        return int(self.summary["redundant"].iloc[0])


def _forces(pk, K):
    """Normal (> 0 compressive) and |tangential| force per grain-grain contact, or None."""
    if "fn" in K.attrs and "ft" in K.attrs:
        return np.asarray(K.attrs["fn"], float), np.abs(np.asarray(K.attrs["ft"], float))
    if "force" not in K.attrs:
        return None
    F = np.asarray(K.attrs["force"], float).reshape(K.n_pairs, pk.dim)
    p = K.pairs
    n = pk.displacement(p[:, 0], p[:, 1]) if p.size else np.zeros((0, pk.dim))
    if "normal" in K.attrs:
        stored = np.asarray(K.attrs["normal"], float).reshape(-1, pk.dim)
        good = np.isfinite(stored).all(axis=1)
        n[good] = stored[good]
    norm = np.linalg.norm(n, axis=1)
    n = n / np.where(norm > 0, norm, 1.0)[:, None]
    fn = np.einsum("ij,ij->i", F, n)
    return fn, np.linalg.norm(F - fn[:, None] * n, axis=1)


def _walls(pk, K, walls):
    """Wall contacts: grain (W,), wall name (W,), fn (W,) and |ft| (W,) (NaN: unknown)."""
    none = (np.zeros(0, np.int64), np.zeros(0, object), np.zeros(0), np.zeros(0))
    if walls is None or walls is False:
        return none
    if isinstance(walls, str):
        if walls == "floor":
            g = np.flatnonzero(pk.on_floor)
            return g, np.full(g.size, "floor", object), np.full(g.size, np.nan), np.full(g.size, np.nan)
        if walls != "auto":
            raise InputError(f"walls must be 'auto', 'floor', None or a table of wall rows, got {walls!r}")
        wf = getattr(K, "wall_forces", None)
        if wf is None:
            return none
        g = np.flatnonzero(np.any(np.asarray(wf) != 0, axis=1))
        return g, np.full(g.size, "walls", object), np.full(g.size, np.nan), np.full(g.size, np.nan)
    if not isinstance(walls, pd.DataFrame):
        raise InputError(f"walls must be 'auto', 'floor', None or a DataFrame, got {type(walls).__name__}")
    w, g = wall_rows(pk, walls)
    if w is None:
        return none
    name = (w["wall"].astype(str).to_numpy().astype(object) if "wall" in w.columns
            else np.full(len(w), "wall", object))
    fn = w["fn"].to_numpy(float) if "fn" in w.columns else np.full(len(w), np.nan)
    ft = np.abs(w["ft"].to_numpy(float)) if "ft" in w.columns else np.full(len(w), np.nan)
    return np.asarray(g, np.int64), name, fn, ft


def _sliding(fn, ft, mu, tol):
    """|f_t| >= (1 - tol) mu f_n; a contact with f_n <= 0 holds no friction (sliding)."""
    with np.errstate(invalid="ignore"):
        s = (fn <= 0) | (ft >= (1.0 - tol) * mu * fn)
    return np.where(np.isfinite(fn) & np.isfinite(ft), s, False)


def _choose_game(game, d, mu, K, forces):
    if game not in GAMES:
        raise InputError(f"game must be one of {', '.join(GAMES)}, got {game!r}")
    if d == 3 or game == "rank":
        if d != 3:
            raise InputError("game='rank' is the 3D method; 2D packings play the pebble game")
        return "rank"
    if game != "auto":
        return game
    frictional = (mu is not None and mu > 0 and forces is not None) or "fullmobi" in K.attrs
    return "(3,3)" if frictional else "(2,3)"


def rigid_clusters(pk, K, mu=None, game="auto", sliding_tol=SLIDING_TOL, walls="auto",
                   rank_tol=None):
    r"""Rigid clusters, floppy modes and redundant bonds of a contact network.

    Provenance: the pebble game is the literature's (Jacobs & Thorpe, PRL 75,
    4051 (1995); Jacobs & Hendrickson, J. Comput. Phys. 137, 346 (1997)), with
    the frictional extension of Henkes, Quint, Fily & Schwarz, PRL 116, 028301
    (2016); the treatment of walls, the sliding tolerance, the minimum cluster
    size and the 3D rank method are granet's own.

    **2D** (exact for generic positions). Every grain and every wall is a
    body. ``game="(2,3)"`` (frictionless central forces): a grain is a point
    with 2 degrees of freedom, a wall a rigid body with 3, each contact a bar
    (one constraint). ``game="(3,3)"`` (frictional disks with rotations):
    every body has 3 degrees of freedom; a contact below the Coulomb limit
    constrains 2 (normal and tangential relative motion), a *sliding* one
    (:math:`|f_t| \ge (1 - \mathrm{tol})\,\mu f_n`, ``sliding_tol``; also a
    contact with :math:`f_n \le 0`) only 1. ``"auto"``: the (3,3) game when
    the contacts carry forces and ``mu > 0`` is given, or carry the data's own
    sliding flags (``K.attrs["fullmobi"]``, RigidLibrary files); else (2,3).
    The pebble game counts constraints combinatorially: its rigid clusters
    and counts are exact for *generic* positions (Laman's theorem and its
    body-bar analogue), which a real packing satisfies except for special
    alignments (a perfect lattice with collinear bars can be less rigid than
    the game says). Periodic images are not special: a periodic packing is
    played as the graph of its contacts, with the 3 motions of a free body.

    **3D**: no combinatorial count is exact, so granet computes the rank and
    null space of the sparse rigidity matrix of the actual positions
    (``game="rank"``, dense singular value decomposition, for networks of up
    to a few thousand grains): points with 3 degrees of freedom and bars
    (frictionless), or bodies with 6 and 3 (sliding: 1) constraints per
    contact (frictional). A singular value below ``rank_tol`` (default
    :math:`\sigma_{\max} \max(M, C)\,\varepsilon`, numpy's ``matrix_rank``
    rule) counts as zero; two grains belong to one cluster when every
    infinitesimal motion moves them as one rigid body to within
    :math:`10^{-8}` (the motions are orthonormal); clusters are grown over
    contacts. Exact up to these tolerances, for the actual (not generic)
    geometry. A 3D wall contact is a bar along ``pk.down`` at the grain's
    surface (the wall's normal is not known).

    A **rigid cluster** is a rigid component (maximal rigid set of bodies)
    holding at least two contacts: a single bar between two bodies is
    trivially rigid and not counted. Each contact belongs to at most one
    cluster; a grain can belong to several (clusters meeting at a hinge).
    ``floppy_modes`` is the number of independent motions that change no
    constrained distance, less the 3 (2D) or 6 (3D) motions of the whole:
    :math:`\sum_b \mathrm{dof}_b - \mathrm{rank} - 3`; grains without
    contacts add theirs. ``redundant`` counts over-constraining bonds:
    constraints minus rank.

    Parameters
    ----------
    pk : Packing
    K : Contacts
        The contacts; forces ``K.attrs["force"]`` (by ``i`` on ``j``) or
        ``K.attrs["fn"]`` and ``"ft"`` decide which contacts slide.
    mu : float, optional
        Friction coefficient (default ``K.attrs["mu"]`` when stored).
    game : {"auto", "(2,3)", "(3,3)", "rank"}
        ``"rank"`` is the 3D method (chosen automatically in 3D).
    sliding_tol : float
        Relative tolerance of the Coulomb limit (default :data:`SLIDING_TOL`
        = 1e-3).
    walls : "auto", "floor", DataFrame or None
        Wall contacts, each wall one rigid body: ``"auto"`` takes the grains
        with a wall force (``K.wall_forces``) as touching one body ``"walls"``
        (their sliding is unknown: counted as sticking); ``"floor"`` the
        grains ``pk.on_floor`` as touching one body ``"floor"``; a table of
        wall rows (``i`` grain id, ``wall`` name, optional ``fn``, ``ft``) one
        body per wall name; None no walls.
    rank_tol : float, optional
        Singular-value threshold of the 3D rank (see above).

    Returns
    -------
    Rigidity
        ``contacts``, ``grains``, ``clusters`` and ``summary`` tables (see
        :class:`Rigidity`).

    Examples
    --------
    A triangle is rigid; a square of bars is not (one floppy mode):

    >>> import granet as gn
    >>> pk = gn.Packing([[0.0, 0.0], [2.0, 0.0], [1.0, 1.7], [3.0, 1.7]], 1.0)
    >>> r = rigid_clusters(pk, gn.Contacts(4, [[0, 1], [1, 2], [0, 2], [1, 3]], packing=pk))
    >>> r.contacts.cluster.tolist(), r.floppy_modes, r.redundant
    ([0, 0, 0, -1], 1, 0)
    >>> sq = rigid_clusters(pk, gn.Contacts(4, [[0, 1], [1, 3], [3, 2], [2, 0]], packing=pk))
    >>> sq.summary[["clusters", "floppy_modes", "game"]].to_dict("records")
    [{'clusters': 0, 'floppy_modes': 1, 'game': '(2,3)'}]
    """
    from ..network import Contacts
    from ..packing import Packing

    if not isinstance(pk, Packing):
        raise InputError(f"pk must be a Packing, got {type(pk).__name__}")
    if not isinstance(K, Contacts):
        raise InputError(f"K must be Contacts, got {type(K).__name__}")
    if K.n_grains != pk.n:
        raise InputError(f"contacts are over {K.n_grains} grains, the packing has {pk.n}")
    if mu is None and "mu" in K.attrs:
        mu = float(np.asarray(K.attrs["mu"]).ravel()[0])
    if mu is not None:
        mu = number(mu, "mu", lo=0)
    tol = number(sliding_tol, "sliding_tol", lo=0, hi=1)
    n, d = pk.n, pk.dim
    forces = _forces(pk, K)
    if mu is not None and mu > 0 and forces is None and "fullmobi" not in K.attrs and game != "(3,3)":
        raise InputError("mu= needs measured contact forces (K.attrs['force'] or 'fn'/'ft') to tell "
                         "sliding contacts; without them pass game='(3,3)' (every contact sticks)")
    game = _choose_game(game, d, mu, K, forces)
    p = np.asarray(K.pairs, np.int64).reshape(-1, 2)
    gw, wname, wfn, wft = _walls(pk, K, walls)
    names, wbody = np.unique(wname.astype(str), return_inverse=True) if gw.size else (np.zeros(0, str), np.zeros(0, np.int64))
    ci = np.r_[p[:, 0], gw]
    cj = np.r_[p[:, 1], n + wbody.astype(np.int64)]
    frictional = game == "(3,3)" or (game == "rank" and mu is not None and mu > 0)
    sliding = np.zeros(ci.size, bool)
    if frictional:
        if mu is None and "fullmobi" in K.attrs:
            sliding[: p.shape[0]] = np.asarray(K.attrs["fullmobi"]) != 0
        elif mu is not None and forces is not None:
            fn = np.r_[forces[0], wfn]
            sliding = _sliding(fn, np.r_[forces[1], wft], mu, tol)
            pulls = int(np.sum(np.isfinite(fn) & (fn <= 0)))
            if pulls:
                warnings.warn(f"{pulls} contacts carry no compressive normal force (f_n <= 0): counted "
                              "as sliding (one constraint)", GranetWarning, stacklevel=2)
    if game == "rank":
        from ._rank import rank_game

        indep_count, n_bonds, comp_c, dof = rank_game(pk, ci, cj, gw.size, names.size, frictional,
                                                      sliding, rank_tol)
        per = np.where(sliding, 1, 3) if frictional else np.ones(ci.size, np.int64)
    else:
        nb = n + names.size
        cap = np.full(nb, 3 if game == "(3,3)" else 2, np.int64)
        cap[n:] = 3
        per = np.where(sliding, 1, 2) if game == "(3,3)" else np.ones(ci.size, np.int64)
        owner = np.repeat(np.arange(ci.size), per)
        indep, comp, _ = pebble_game(nb, cap, ci[owner], cj[owner], np.int64(3))
        indep_count, n_bonds, dof = int(indep.sum()), int(owner.size), int(cap.sum())
        comp_c = np.full(ci.size, -1, np.int64)
        if owner.size:
            np.maximum.at(comp_c, owner, comp)
    trivial = 6 if d == 3 else 3
    return _tables(pk, ci, cj, wname, n, comp_c, sliding, per, game,
                   floppy=max(dof - indep_count - trivial, 0) if dof else 0,
                   redundant=n_bonds - indep_count, n_bodies=n + names.size)


def _tables(pk, ci, cj, wname, n, comp, sliding, per, game, floppy, redundant, n_bodies):
    m = ci.size
    ids = np.asarray(pk.ids) if pk.ids is not None else np.arange(n)
    # a cluster holds at least two contacts; relabel by (grains desc, contacts desc, min id)
    labels, inv, cnt = np.unique(comp, return_inverse=True, return_counts=True)
    keep = (labels >= 0) & (cnt >= 2)
    comp = np.where(keep[inv], comp, -1)
    lab = np.unique(comp[comp >= 0])
    rows = []
    if lab.size:
        sel = comp >= 0
        c_of = np.searchsorted(lab, comp[sel])
        ends = np.r_[ci[sel], cj[sel]]
        cc = np.r_[c_of, c_of]
        isg = ends < n
        key = np.unique(np.c_[cc, ends], axis=0)
        g = key[:, 1] < n
        n_grains = np.bincount(key[g, 0], minlength=lab.size)
        n_walls = np.bincount(key[~g, 0], minlength=lab.size)
        n_cont = np.bincount(c_of, minlength=lab.size)
        order_ids = np.argsort(np.argsort(ids, kind="stable"), kind="stable")   # rank of each id
        big = np.iinfo(np.int64).max
        first = np.full(lab.size, big, np.int64)
        np.minimum.at(first, cc[isg], order_ids[ends[isg]])
        order = np.lexsort((first, -n_cont, -n_grains))
        new = np.empty(lab.size, np.int64)
        new[order] = np.arange(lab.size)
        comp = comp.copy()
        comp[sel] = new[c_of]
        rows = {"cluster": np.arange(lab.size), "grains": n_grains[order],
                "contacts": n_cont[order], "walls": n_walls[order]}
        memb = key[g]
        grains = pd.DataFrame({"grain": memb[:, 1], "id": ids[memb[:, 1]], "cluster": new[memb[:, 0]]})
        grains = grains.sort_values(["cluster", "grain"], kind="stable").reset_index(drop=True)
    else:
        rows = {"cluster": np.zeros(0, np.int64), "grains": np.zeros(0, np.int64),
                "contacts": np.zeros(0, np.int64), "walls": np.zeros(0, np.int64)}
        grains = pd.DataFrame({"grain": np.zeros(0, np.int64), "id": ids[:0],
                               "cluster": np.zeros(0, np.int64)})
    clusters = pd.DataFrame(rows)
    n_pairs = m - wname.size
    contacts = pd.DataFrame({"i": ci, "j": np.where(cj < n, cj, -1),
                             "wall": np.r_[np.full(n_pairs, "", object), wname],
                             "cluster": comp, "sliding": sliding, "bonds": per.astype(np.int64)})
    summary = pd.DataFrame({
        "clusters": [len(clusters)],
        "largest_grains": [int(clusters.grains.iloc[0]) if len(clusters) else 0],
        "largest_contacts": [int(clusters.contacts.iloc[0]) if len(clusters) else 0],
        "floppy_modes": [int(floppy)], "redundant": [int(redundant)], "game": [game],
        "bodies": [int(n_bodies)], "bonds": [int(per.sum())], "sliding": [int(sliding.sum())]})
    return Rigidity(contacts, grains, clusters, summary)
