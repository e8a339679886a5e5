"""Perturbations of a deposited packing for fragility studies.

Re-settling uses the deposition dynamics (:mod:`granet.generate._engine`,
interpreted while the work is small, see :func:`~granet.generate._engine.settle_auto`):
the grains that must move are taken out together with everything that rests
on them, directly or through other grains; then they are put back one by one,
lowest first, from where they are (lifted vertically out of any overlap) and
fall and roll by steepest descent until they rest on D grains or on the
floor. Every other grain, and every support it uses, is unchanged.
"""

import math
import numbers

import numpy as np
import scipy.sparse as sp

from .._errors import GranetError, InputError
from .._validate import as_index_array, rng
from ..network import contacts as geometric_contacts
from ..packing import Packing
from ._deposition import _MAXEV, support_contacts
from ._engine import settle_auto
from .._sorting import unique

__all__ = ["displace", "remove", "insert", "tilt", "supports_of"]


def supports_of(pk, K):
    """(N, D) supports of every grain from K, -1 padded.

    With ``K.attrs["sender"]`` (from :func:`deposition`) the recorded
    orientation is used; otherwise the higher grain of each contact (against
    ``pk.down``) rests on the lower one, and floor grains rest on nothing.
    Grains with more than D such supports keep the D lowest.
    """
    if K.n_grains != pk.n:
        raise InputError(f"K is on {K.n_grains} grains, the packing has {pk.n}")
    a, b = K.pairs[:, 0], K.pairs[:, 1]
    if "sender" in K.attrs:
        s = np.asarray(K.attrs["sender"], dtype=np.int64)
        t = np.where(a == s, b, a)
    else:
        dz = pk.displacement(a, b) @ pk.down  # > 0: b lies below a
        thr = 1e-9 * (pk.radii[a] + pk.radii[b])
        keep = np.abs(dz) > thr
        s = np.where(dz > 0, a, b)[keep]
        t = np.where(dz > 0, b, a)[keep]
        onf = pk.on_floor[s]
        s, t = s[~onf], t[~onf]
    order = np.lexsort((-pk.height[t], s))
    s, t = s[order], t[order]
    start = np.searchsorted(s, s, side="left")
    rank = np.arange(s.size) - start
    out = np.full((pk.n, 3), -1, dtype=np.int64)
    keep = rank < pk.dim
    out[s[keep], rank[keep]] = t[keep]
    return out


def _state(pk, K):
    """Engine arrays (centres as 3-vectors with the floor at z = 0) for a packing."""
    if pk.box is None or not np.all(np.isfinite(pk.box)):
        raise InputError("re-settling needs a packing periodic in every horizontal axis "
                         "(box=(L,) or (L, L)), as made by deposition()")
    d = pk.dim
    if not np.allclose(pk.down, np.eye(d)[-1] * -1.0, atol=1e-12):
        raise InputError("re-settling works under vertical gravity only; tilt after perturbing")
    r = np.asarray(pk.radii, dtype=float)
    if pk.box.min() < 10.0 * r.max():
        raise InputError(f"the box ({pk.box.min():g}) must be at least 5 largest diameters wide")
    x = np.asarray(pk.centres, dtype=float)
    base = (x[pk.on_floor, -1] - r[pk.on_floor]).min() if pk.on_floor.any() else (x[:, -1] - r).min()
    X = np.zeros((pk.n, 3))
    X[:, 0] = x[:, 0]
    if d == 3:
        X[:, 1] = x[:, 1]
    X[:, 2] = x[:, -1] - base
    sup = supports_of(pk, geometric_contacts(pk) if K is None else K)
    W = float(pk.box[0])
    Wy = float(pk.box[1]) if d == 3 else 1.0
    return X, r, sup, np.asarray(pk.on_floor, dtype=bool).copy(), W, Wy, base


def _dependents(sup, seeds, n):
    """Seeds plus every grain resting on them, directly or through others."""
    j, k = np.nonzero(sup >= 0)
    up = sp.csr_matrix((np.ones(j.size, np.int8), (sup[j, k], j)), shape=(n, n))
    reached = np.zeros(n, dtype=bool)
    front = unique(np.asarray(seeds, dtype=np.int64))
    reached[front] = True
    while front.size:
        nxt = unique(up[front].indices)
        nxt = nxt[~reached[nxt]]
        reached[nxt] = True
        front = nxt
    return np.flatnonzero(reached)


def _resettle(pk, X, r, sup, onfl, W, Wy, base, movers, start, g, keep=None):
    """Re-settle ``movers`` (starting at ``start``) among the others; a new Packing and K."""
    n = X.shape[0]
    present = np.ones(n, dtype=bool) if keep is None else keep.copy()
    present[movers] = False
    order = np.argsort(start[:, 2], kind="stable")
    queue, st = movers[order].astype(np.int64), np.ascontiguousarray(start[order])
    extra = g.random((len(queue) + 100, 2))
    onfl = onfl.copy()
    _, ok = settle_auto(X, r, present, queue, st, np.zeros(len(queue), dtype=bool), pk.dim, W, Wy,
                   sup, onfl, extra, _MAXEV)
    if not ok:
        raise GranetError("re-settling: too many degenerate descents (please report)")
    sel = np.flatnonzero(present)
    remap = np.full(n, -1, dtype=np.int64)
    remap[sel] = np.arange(sel.size)
    centres = X[sel][:, [0, 2]] if pk.dim == 2 else X[sel].copy()
    centres[:, -1] += base
    s2 = sup[sel]
    s2 = np.where(s2 >= 0, remap[np.maximum(s2, 0)], -1)
    new = Packing(centres, r[sel], weights=np.asarray(pk.weights)[sel], ids=np.asarray(pk.ids)[sel],
                  box=pk.box, down=pk.down, on_floor=onfl[sel])
    return new, support_contacts(new, s2)


def displace(pk, k, delta, seed=None, resettle=True, K=None, grains=None):
    r"""Displace k grains by a distance δ in random directions.

    Parameters
    ----------
    pk : Packing
    k : int
        Number of grains, chosen uniformly among those not on the floor
        (ignored when ``grains`` is given).
    delta : float
        Length of every displacement; directions are uniform on the circle
        (2D) or sphere (3D). A grain pushed below the floor is put on it.
    seed : int or Generator, optional
    resettle : bool, default True
        True: the displaced grains and everything resting on them re-settle
        by the deposition dynamics (lowest first, each from where it is,
        lifted out of overlaps, then falling and rolling until stable); all
        other grains and their supports are unchanged. False: only the k centres
        change, overlaps and unstable grains are kept as they are, and
        ``K`` of the result is the geometric contact set
        ``granet.contacts(new)``.
    K : Contacts, optional
        Supports of ``pk`` (from :func:`deposition`), used with
        ``resettle=True``; default as in :func:`remove`.
    grains : array_like of int, optional
        Grains to displace instead of a random choice.

    Returns
    -------
    new : Packing
        Same grains, indices and ids.
    K : Contacts
        The supports of ``new`` (``resettle=True``) or its geometric contacts.
    moved : ndarray of int
        The displaced grains.

    Examples
    --------
    >>> import granet as gn
    >>> pk, K = gn.generate.deposition(400, seed=2)
    >>> new, K2, moved = gn.generate.displace(pk, 3, 0.5, seed=0, K=K)
    >>> new.n == pk.n, len(moved)
    (True, 3)
    """
    g = rng(seed)
    if grains is not None:
        moved = unique(as_index_array(grains, "grains", n=pk.n).ravel())
    else:
        if not isinstance(k, numbers.Integral) or k < 0:
            raise InputError(f"k must be a non-negative integer, got {k!r}")
        pool = np.flatnonzero(~pk.on_floor)
        if k > pool.size:
            raise InputError(f"k = {k} but only {pool.size} grains are not on the floor")
        moved = np.sort(g.choice(pool, size=k, replace=False))
    if not (np.isfinite(delta) and delta >= 0):
        raise InputError(f"delta must be a finite number >= 0, got {delta}")
    d = pk.dim
    u = g.standard_normal((moved.size, d))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    x = np.array(pk.centres, dtype=float)
    x[moved] += delta * u
    if resettle:
        X, r, sup, onfl, W, Wy, base = _state(pk, K)
        start = np.zeros((moved.size, 3))
        start[:, 0] = x[moved, 0]
        if d == 3:
            start[:, 1] = x[moved, 1]
        start[:, 2] = np.maximum(x[moved, -1] - base, r[moved])
        group = _dependents(sup, moved, pk.n)
        rest = np.setdiff1d(group, moved)
        allstart = np.vstack([start, X[rest]])
        movers = np.r_[moved, rest]
        new, K2 = _resettle(pk, X, r, sup, onfl, W, Wy, base, movers, allstart, g)
        return new, K2, moved
    base = pk.floor if pk.floor is not None else float((pk.centres[:, -1] - pk.radii).min())
    low = x[moved, -1] - pk.radii[moved] < base
    x[moved[low], -1] = base + pk.radii[moved[low]]
    onfl = np.array(pk.on_floor)
    onfl[moved] = x[moved, -1] - pk.radii[moved] <= base + 1e-9 * pk.radii[moved]
    new = Packing(x, pk.radii, weights=pk.weights, ids=pk.ids, box=pk.box, down=pk.down,
                  on_floor=onfl)
    return new, geometric_contacts(new), moved


def remove(pk, grain, K=None, seed=None):
    """Remove one grain; what rested on it (directly or not) re-settles.

    Parameters
    ----------
    pk : Packing
    grain : int
        Index of the grain to remove.
    K : Contacts, optional
        Supports of ``pk`` (from :func:`deposition`). Default: the geometric
        contacts, oriented by height (see :func:`supports_of`), which misses
        the rare supports higher than the grain they carry.
    seed : int or Generator, optional
        Only used for re-drops after a degenerate descent (measure zero).

    Returns
    -------
    new : Packing
        N - 1 grains: indices above ``grain`` shift down by one; ids are kept.
    K : Contacts
        Supports of ``new``.

    Examples
    --------
    >>> import granet as gn
    >>> pk, K = gn.generate.deposition(400, seed=2)
    >>> new, K2 = gn.generate.remove(pk, 10, K)
    >>> new.n, 10 in new.ids.tolist()
    (399, False)
    """
    i = int(as_index_array(grain, "grain", n=pk.n))
    X, r, sup, onfl, W, Wy, base = _state(pk, K)
    group = _dependents(sup, [i], pk.n)
    rest = group[group != i]
    keep = np.ones(pk.n, dtype=bool)
    keep[i] = False
    sup[i] = -1
    return _resettle(pk, X, r, sup, onfl, W, Wy, base, rest, X[rest].copy(), rng(seed), keep=keep)


def insert(pk, radius, K=None, x=None, seed=None, weight=None):
    """Drop one more grain from above the pile, as in the deposition.

    Parameters
    ----------
    pk : Packing
    radius : float
    K : Contacts, optional
        Supports of ``pk`` (from :func:`deposition`); default as in :func:`remove`.
    x : float or (float, float), optional
        Horizontal drop position; default uniform in the box.
    seed : int or Generator, optional
    weight : float, optional
        Proper weight of the new grain; default its area (2D) or volume (3D).

    Returns
    -------
    new : Packing
        N + 1 grains; the new one is last, with id ``max(ids) + 1`` (integer
        ids) or ``"inserted"``.
    K : Contacts
        Supports of ``new`` (unchanged for the other grains).

    Examples
    --------
    >>> import granet as gn
    >>> pk, K = gn.generate.deposition(400, seed=2)
    >>> new, K2 = gn.generate.insert(pk, 1.0, K, seed=0)
    >>> new.n, int((K2.attrs["sender"] == 400).sum()) in (0, 2)
    (401, True)
    """
    if not (np.isfinite(radius) and radius > 0):
        raise InputError(f"radius must be > 0, got {radius}")
    g = rng(seed)
    d = pk.dim
    if x is None:
        x = g.random(d - 1) * np.asarray(pk.box if pk.box is not None else [1.0] * (d - 1))
    x = np.broadcast_to(np.asarray(x, dtype=float), (d - 1,))
    X, r, sup, onfl, W, Wy, base = _state(pk, K)
    X = np.vstack([X, np.zeros((1, 3))])
    r = np.r_[r, radius]
    sup = np.vstack([sup, np.full((1, 3), -1, np.int64)])
    onfl = np.r_[onfl, False]
    start = np.zeros((1, 3))
    start[0, 0] = x[0]
    if d == 3:
        start[0, 1] = x[1]
    present = np.ones(pk.n + 1, dtype=bool)
    present[-1] = False
    extra = g.random((100, 2))
    _, ok = settle_auto(X, r, present, np.array([pk.n], dtype=np.int64), start, np.ones(1, dtype=bool),
                   d, W, Wy, sup, onfl, extra, _MAXEV)
    if not ok:
        raise GranetError("insert: too many degenerate descents (please report)")
    centres = X[:, [0, 2]] if d == 2 else X.copy()
    centres[:, -1] += base
    ids = np.asarray(pk.ids)
    if np.issubdtype(ids.dtype, np.integer) and ids.size:
        ids = np.r_[ids, ids.max() + 1]
    else:
        ids = np.r_[ids.astype(object), "inserted"]
    w = math.pi * radius**2 if d == 2 else 4.0 / 3.0 * math.pi * radius**3
    new = Packing(centres, r, weights=np.r_[pk.weights, w if weight is None else float(weight)],
                  ids=ids, box=pk.box, down=pk.down, on_floor=onfl)
    return new, support_contacts(new, sup)


def tilt(pk, angle, axis=0):
    """The same packing under gravity tilted by ``angle`` radians.

    Keeps every centre, radius, weight and contact; changes only ``down``
    (rotated in the plane of the vertical and horizontal axis ``axis``,
    towards +``axis``). Nothing re-settles: :func:`granet.transmission`
    re-orients the same contacts along the new ``down`` (a contact whose
    height difference changes sign now transmits the other way; the
    ``"sender"`` attribute of deposition contacts keeps the original
    orientation). The floor flags are kept.

    Examples
    --------
    >>> import granet as gn
    >>> pk, K = gn.generate.deposition(100, seed=2)
    >>> gn.generate.tilt(pk, 0.1).down.round(4).tolist()
    [0.0998, -0.995]
    """
    if not np.isfinite(angle):
        raise InputError(f"angle must be finite, got {angle}")
    if not 0 <= axis < pk.dim - 1:
        raise InputError(f"axis must be a horizontal axis (0..{pk.dim - 2}), got {axis}")
    return pk.tilted(angle, axis=axis)
