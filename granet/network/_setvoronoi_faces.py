r"""Points on the set-Voronoi faces of far pairs, for the outer-boundary test.

The outer-boundary treatment of :func:`granet.navigation_map` keeps a pair
whose gap exceeds ``max_gap`` when a vertex of its face is under the packing.
The vertices of a set-Voronoi face are the centres of the empty balls tangent
to D+1 grains that hold the pair: the certified vertices of
:mod:`._setvoronoi_exact` (exact, to round-off). For equal radii the sampled
triangulation *is* the Delaunay triangulation of the centres, and its
circumcentres are the exact vertices (those of ``method="delaunay"``). A pair
with no certified vertex (a face without vertex, or a degenerate proposal left
unrepaired) falls back on the vertices of the sampled diagram on its face: the
circumcentres of the sample simplices with an edge between the two grains.
"""

import numpy as np

from .._jit import njit
from ._setvoronoi import _circumcentres

__all__ = ["far_face_points"]


@njit(cache=True)
def _find(sorted_keys, key):
    """Index of ``key`` in ``sorted_keys``, or -1."""
    i = np.searchsorted(sorted_keys, key)
    if i < sorted_keys.size and sorted_keys[i] == key:
        return i
    return -1


@njit(cache=True)
def _tuple_hits(tuples, far, m):
    """``(vertex, far index)`` for every row pair of a vertex tuple whose key is in ``far``."""
    t_count, k = tuples.shape
    vert = np.empty(t_count * (k * (k - 1) // 2), np.int64)
    hit = np.empty(vert.size, np.int64)
    c = 0
    for t in range(t_count):
        for a in range(k):
            for b in range(a + 1, k):
                ra, rb = tuples[t, a], tuples[t, b]
                j = _find(far, min(ra, rb) * m + max(ra, rb))
                if j >= 0:
                    vert[c] = t
                    hit[c] = j
                    c += 1
    return vert[:c], hit[:c]


@njit(cache=True)
def _simplex_hits(simp, prow, far, m):
    """``(simplex, far index)`` for every edge of a sample simplex (ghost-free) joining two
    rows whose key is in ``far`` (once per simplex and pair)."""
    t_count, k = simp.shape
    s = prow.shape[0]
    vert = np.empty(t_count * (k * (k - 1) // 2), np.int64)
    hit = np.empty(vert.size, np.int64)
    c = 0
    for t in range(t_count):
        ghost = False
        for a in range(k):
            ghost = ghost or simp[t, a] >= s
        if ghost:  # its sphere passes through a far ghost point
            continue
        first = c
        for a in range(k):
            ra = prow[simp[t, a]]
            for b in range(a + 1, k):
                rb = prow[simp[t, b]]
                if ra == rb:
                    continue
                j = _find(far, min(ra, rb) * m + max(ra, rb))
                if j < 0:
                    continue
                seen = False
                for q in range(first, c):
                    seen = seen or hit[q] == j
                if not seen:
                    vert[c] = t
                    hit[c] = j
                    c += 1
    return vert[:c], hit[:c]


def far_face_points(fa, fb, vertices, m):
    """The face vertices of far row pairs.

    Parameters
    ----------
    fa, fb : ndarray of int, shape (F,)
        Rows of the far pairs (with repeats).
    vertices : tuple
        ``(tuples, points, simp, pts, prow)`` from
        :func:`._setvoronoi.set_edges` (``vertices=True``): the certified
        vertices (row tuples, ball centres) and the sampled triangulation.
    m : int
        Number of rows.

    Returns
    -------
    which : ndarray of int, shape (P,)
        Position in ``fa`` of the pair of each point.
    points : ndarray, shape (P, D)
    """
    tuples, points, simp, pts, prow = vertices
    dim = pts.shape[1]
    row_key = np.minimum(fa, fb).astype(np.int64) * m + np.maximum(fa, fb)
    far, first = np.unique(row_key, return_index=True)
    vert, hit = _tuple_hits(np.ascontiguousarray(tuples, dtype=np.int64), far, m)
    open_ = np.ones(far.size, bool)
    open_[hit] = False  # pairs with a certified vertex
    out_hit, out_p = [hit], [points[vert].reshape(-1, dim)]
    if open_.any():
        rest = far[open_]
        t, j = _simplex_hits(np.ascontiguousarray(simp, dtype=np.int64), prow, rest, m)
        out_hit.append(np.flatnonzero(open_)[j])
        out_p.append(_circumcentres(pts[simp[t]]).reshape(-1, dim))
    return first[np.concatenate(out_hit)], np.vstack(out_p)
