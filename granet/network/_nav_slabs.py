r"""Triangulate the rows of a periodic band in tiles, in parallel, and certify them.

qhull's cost per point grows with the number of points (on 3D depositions,
lifted for the regular triangulation: about 13 µs per point at 3 000
points, 22 µs at 12 000, 40 µs at 80 000; cache misses), and scipy releases
the GIL while qhull runs. The rows of a one-sided periodic band (``[0, L +
m)`` along each periodic axis, see :mod:`._nav_images`) are therefore cut
into tiles ``[s_k, s_{k+1} + m)`` along *every* periodic axis (slabs in 2D,
columns in 3D) of about :data:`SLAB_ROWS` rows each, triangulated on a pool
of threads (many small tiles keep every thread busy to the end). Every
simplex of a tile whose sphere is empty of all model points is a simplex of
the model (:func:`._nav_verify.model_simplices`), and every model simplex
whose extent along each periodic axis is below ``m`` has all its vertices in
the tile holding its smallest coordinate along each axis: tiles lose nothing
the band keeps, and add nothing false. Each tile certifies only the
simplices it holds whole.
"""

from concurrent.futures import ThreadPoolExecutor

import numpy as np

from .._jit import njit
from .._validate import threads
from . import _nav_tess
from ._nav_tess import regular_simplices, union_keys, unique_keys
from ._nav_verify import model_simplices

__all__ = ["slab_pair_keys", "tile_counts", "SLAB_ROWS", "COMPILED_SLAB_ROWS", "MIN_SLAB_ROWS"]

# rows per tile, overlap included. Below ~40 000 rows the total cost hardly changes
# (qhull's cost per point falls, the overlap and the simplices to certify against the
# whole model grow); small tiles balance the threads: 3 slabs on 2 threads took twice
# the time of one, so the map grew faster than N
SLAB_ROWS = 8_000
# the compiled 3D triangulation (._nav_bw) costs the same per point at any size: bigger
# tiles, less overlap; two tiles at least still keep two threads busy
COMPILED_SLAB_ROWS = 40_000
MIN_SLAB_ROWS = 5_000  # below this the band is not worth a thread


@njit(cache=True, nogil=True)
def _pair_keys(simplices, keep, owner, x, grain_r, limit, n_grains, centre):
    """Keys ``lo * n + hi`` of the grain pairs joined by an edge of a kept simplex.

    Returns ``(near, far, mid)``: the keys of the edges whose own surface gap
    (between these two rows, not the minimum image of the pair: in a narrow
    periodic box two grains can be neighbours through one image and not through
    another) is at most ``limit``; the keys of the others, each with the
    sphere centre of the simplex (a vertex of their face) for the
    outer-boundary test.
    """
    t_count, k = simplices.shape
    n_rows, dim = x.shape
    out = np.empty(t_count * (k * (k - 1) // 2), np.int64)
    far = np.empty(out.size, np.int64)
    mid = np.empty((out.size, dim))
    m = 0
    f = 0
    for t in range(t_count):
        if not keep[t]:
            continue
        for a in range(k):
            pa = simplices[t, a]
            if pa >= n_rows:
                continue
            ga = owner[pa]
            if ga >= n_grains:
                continue
            for b in range(a + 1, k):
                pb = simplices[t, b]
                if pb >= n_rows:
                    continue
                gb = owner[pb]
                if gb >= n_grains or gb == ga:
                    continue
                d2 = 0.0
                for e in range(dim):
                    d2 += (x[pa, e] - x[pb, e]) ** 2
                gap = np.sqrt(d2) - grain_r[pa] - grain_r[pb]
                key = min(ga, gb) * n_grains + max(ga, gb)
                if gap > limit:
                    for e in range(dim):
                        mid[f, e] = centre[t, e]
                    far[f] = key
                    f += 1
                    continue
                out[m] = key
                m += 1
    return out[:m], far[:f], mid[:f]


def _merge(parts):
    """One ``(near, far, mid)`` from several: sorted unique near keys, far edges stacked."""
    near = union_keys(*[p[0] for p in parts])
    far = np.concatenate([p[1] for p in parts])
    mid = np.vstack([p[2] for p in parts])
    return near, far, mid


def _slab_keys(x, rad, grain_r, owner, n_grains, limit, check, home=None):
    """``(near, far, mid)`` of one tile (see :func:`_pair_keys`; near keys sorted and
    unique); None when a checked tile needed ghost points.

    ``home = (axes, lo, hi)``: keep only the simplices whose smallest vertex
    coordinate along each axis lies in ``[lo, hi)`` (the tile that holds them
    whole); the others belong to another tile and are not certified twice.
    """
    simplices, (centre, r2) = regular_simplices(x, rad, spheres=True)
    if check is None:  # a complete point set: ghost vertices are skipped
        keep = np.ones(simplices.shape[0], dtype=np.bool_)
    elif (simplices >= x.shape[0]).any():
        return None
    else:
        tree, weight, lo, hi, length = check
        if home is not None:
            mine = np.ones(simplices.shape[0], dtype=np.bool_)
            for a, h_lo, h_hi in zip(*home):
                first = x[simplices, a].min(axis=1)
                mine &= (first >= h_lo) & (first < h_hi)
            simplices, centre, r2 = simplices[mine], centre[mine], r2[mine]
        keep = model_simplices(simplices, centre, r2, tree, weight, lo, hi, x.shape[0],
                               length=length)
    near, far, mid = _pair_keys(simplices, keep, owner, x, grain_r, limit, n_grains,
                                np.ascontiguousarray(centre))
    return unique_keys(near), far, mid


def tile_counts(n_rows, periods, margin, target, at_least=1):
    """Tiles per periodic axis: about ``target`` rows per tile, at least ``at_least`` tiles.

    The band holds ``n_rows`` rows over ``[0, P_a + margin)`` along each axis; a
    tile of width ``w_a = P_a / c_a`` holds about ``n_rows * prod((w_a + margin) /
    (P_a + margin))`` rows. Tiles are never narrower than ``margin``. The widest
    tile axis is split first, so tiles stay about square.
    """
    periods = np.asarray(periods, dtype=float)
    counts = np.ones(periods.size, dtype=np.int64)

    def rows():
        return n_rows * np.prod((periods / counts + margin) / (periods + margin))

    while rows() > target or counts.prod() < at_least:
        width = periods / counts
        can = periods / (counts + 1) >= margin
        if not can.any():
            break
        counts[np.flatnonzero(can)[np.argmax(width[can])]] += 1
    return counts


def _tiles(c, period, count, margin):
    """``(row, tile)`` memberships along one axis: tile k holds ``[s_k, s_{k+1} + margin)``,
    the first has no lower and the last no upper bound; a row is in its home tile and
    in the one below when it lies within ``margin`` above the home tile's start."""
    width = period / count
    home = np.clip(np.floor(c / width).astype(np.int64), 0, count - 1)
    below = (home > 0) & (c < home * width + margin)
    rows = np.arange(c.size)
    return np.r_[rows, rows[below]], np.r_[home, home[below] - 1]


def slab_pair_keys(x, rad, grain_r, owner, n_grains, limit=np.inf, check=None, axes=(0,),
                   periods=None, margin=0.0, workers=None):
    """Grain-pair keys of the (certified) triangulation of the rows.

    Parameters
    ----------
    x, rad : ndarray
        Rows (grains, images, mirrors) and their power radii (zeros: Delaunay).
    grain_r : ndarray
        Radius of the grain of each row.
    owner : ndarray
        Grain of each row (``>= n_grains``: a mirror, not a grain).
    limit : float
        Largest surface gap of an edge (``max_gap``).
    check : tuple or None
        ``(tree, weight, lo, hi, length)`` for :func:`model_simplices`, or None
        to keep every simplex (a complete, non-periodic point set).
    axes, periods, margin : sequence of int, sequence of float, float
        Tiles along ``axes`` (the periodic axes): the rows form a one-sided band
        ``[0, period + margin)`` along each. ``periods=None``: one tile.
    workers : int, optional
        Threads (default: the available cores).

    Returns
    -------
    near, far, mid : ndarray or None
        Sorted unique keys of the pairs with an edge of gap at most ``limit``;
        keys (with repeats) of the other edges and a vertex of their face (the
        sphere centre of the simplex), for the outer boundary. None when qhull
        needed ghost points (degenerate input).
    """
    workers = threads(workers)
    n_rows = x.shape[0]
    if periods is None or check is None:
        return _slab_keys(x, rad, grain_r, owner, n_grains, limit, check)
    at_least = workers if n_rows >= 2 * MIN_SLAB_ROWS else 1  # a tile per thread at least
    target = COMPILED_SLAB_ROWS if x.shape[1] == 3 and _nav_tess.COMPILED_3D else SLAB_ROWS
    counts = tile_counts(n_rows, periods, margin, target, at_least)
    if counts.prod() == 1:
        return _slab_keys(x, rad, grain_r, owner, n_grains, limit, check)
    tree, weight, lo, hi, length = check
    rows, tile = np.arange(n_rows), np.zeros(n_rows, np.int64)
    for a, period, count in zip(axes, periods, counts):
        r_a, t_a = _tiles(x[rows, a], float(period), int(count), margin)
        rows, tile = rows[r_a], tile[r_a] * count + t_a
    order = np.argsort(tile, kind="stable")
    rows, bounds = rows[order], np.searchsorted(tile[order], np.arange(counts.prod() + 1))
    jobs = []
    for flat in range(int(counts.prod())):
        idx = rows[bounds[flat]:bounds[flat + 1]]
        lo_k, hi_k = lo.copy(), hi.copy()
        home_lo, home_hi = np.full(len(axes), -np.inf), np.full(len(axes), np.inf)
        for t, (a, period, count, k) in enumerate(zip(axes, periods, counts,
                                                       np.unravel_index(flat, counts))):
            width = period / count
            if k > 0:
                lo_k[a] = max(lo[a], k * width)
                home_lo[t] = k * width
            if k < count - 1:
                hi_k[a] = min(hi[a], (k + 1) * width + margin)
                home_hi[t] = (k + 1) * width
        jobs.append((x[idx], rad[idx], grain_r[idx], owner[idx], n_grains, limit,
                     (tree, weight, lo_k, hi_k, length), (axes, home_lo, home_hi)))
    with ThreadPoolExecutor(max_workers=min(workers, len(jobs))) as pool:
        parts = list(pool.map(lambda job: _slab_keys(*job), jobs))
    if any(p is None for p in parts):
        return None
    return _merge(parts)
