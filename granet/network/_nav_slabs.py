r"""Triangulate the rows of a periodic band in slabs, in parallel, and certify them.

qhull's cost per point grows with the number of points (about 22 µs per
point at 12 500 lifted 3D points, 38 µs at 100 000, cache misses), and
scipy releases the GIL while qhull runs. The rows of a one-sided periodic
band (``[0, L + m)`` along a periodic axis, see :mod:`._nav_images`) are
therefore cut into slabs ``[s_k, s_{k+1} + m)`` along that axis, each
triangulated on its own thread. Every simplex of a slab whose sphere is
empty of all model points is a simplex of the model
(:func:`._nav_verify.model_simplices`), and every model simplex whose extent
along the axis is below ``m`` has all its vertices in the slab of its first
vertex: slabs lose nothing the band keeps, and add nothing false.
"""

from concurrent.futures import ThreadPoolExecutor

import numpy as np
from .._jit import njit

from .._validate import threads
from ._nav_tess import regular_simplices, union_keys, unique_keys
from ._nav_verify import model_simplices

__all__ = ["slab_pair_keys", "SLAB_ROWS", "MIN_SLAB_ROWS"]

SLAB_ROWS = 40_000  # rows per slab (qhull is fastest per point on small inputs)
MIN_SLAB_ROWS = 5_000  # below this a slab is not worth a thread


@njit(cache=True, nogil=True)
def _pair_keys(simplices, keep, owner, x, grain_r, limit, n_grains):
    """Keys ``lo * n + hi`` of the grain pairs joined by an edge of a kept simplex.

    An edge counts when its own surface gap (between these two rows, not the
    minimum image of the pair) is at most ``limit``: in a narrow periodic box
    two grains can be neighbours through one image and not through another.
    """
    t_count, k = simplices.shape
    n_rows, dim = x.shape
    out = np.empty(t_count * (k * (k - 1) // 2), np.int64)
    m = 0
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
                if np.sqrt(d2) - grain_r[pa] - grain_r[pb] > limit:
                    continue
                out[m] = min(ga, gb) * n_grains + max(ga, gb)
                m += 1
    return out[:m]


def _slab_keys(x, rad, grain_r, owner, n_grains, limit, check):
    """Sorted pair keys of one slab; None when a checked slab needed ghost points."""
    simplices, (centre, r2) = regular_simplices(x, rad, spheres=True)
    if check is None:  # a complete point set: ghost vertices are skipped
        keep = np.ones(simplices.shape[0], dtype=np.bool_)
    elif (simplices >= x.shape[0]).any():
        return None
    else:
        tree, weight, lo, hi, length = check
        keep = model_simplices(simplices, centre, r2, tree, weight, lo, hi, x.shape[0],
                               length=length)
    return unique_keys(_pair_keys(simplices, keep, owner, x, grain_r, limit, n_grains))


def slab_pair_keys(x, rad, grain_r, owner, n_grains, limit=np.inf, check=None, axis=0,
                   period=None, margin=0.0, workers=None):
    """Sorted unique grain-pair keys of the (certified) triangulation of the rows.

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
    axis, period, margin : int, float, float
        Slabs along ``axis``: the rows form a one-sided band ``[0, period +
        margin)`` there. ``period=None``: one slab.
    workers : int, optional
        Threads (default: the available cores).

    Returns
    -------
    keys : ndarray of int64 or None
        None when qhull needed ghost points (degenerate input).
    """
    workers = threads(workers)
    count = 1
    if period is not None and check is not None:
        count = int(np.ceil(x.shape[0] / SLAB_ROWS))
        if x.shape[0] >= 2 * MIN_SLAB_ROWS:
            count = max(count, min(workers, x.shape[0] // MIN_SLAB_ROWS))  # a slab per thread
        count = max(1, min(count, int(period // max(margin, 1e-300))))
    if count == 1:
        return _slab_keys(x, rad, grain_r, owner, n_grains, limit, check)
    tree, weight, lo, hi, length = check
    edges = np.arange(count + 1) * (period / count)
    c = x[:, axis]
    jobs = []
    for k in range(count):
        sel = None
        lo_k, hi_k = lo.copy(), hi.copy()
        if k > 0:
            sel = c >= edges[k]
            lo_k[axis] = max(lo[axis], edges[k])
        if k < count - 1:
            up = c < edges[k + 1] + margin
            sel = up if sel is None else sel & up
            hi_k[axis] = min(hi[axis], edges[k + 1] + margin)
        idx = np.flatnonzero(sel)
        jobs.append((x[idx], rad[idx], grain_r[idx], owner[idx], n_grains, limit,
                     (tree, weight, lo_k, hi_k, length)))
    with ThreadPoolExecutor(max_workers=min(workers, count)) as pool:
        parts = list(pool.map(lambda job: _slab_keys(*job), jobs))
    if any(p is None for p in parts):
        return None
    return union_keys(*parts)
