"""Triangulations behind the navigation map: point Delaunay and regular (power).

The points of a tessellation are grain centres, their periodic images or
surface samples; :func:`cross_edges` maps the edges back to grains. Far ghost corners are added so
that qhull never sees a degenerate input (fewer than D+1 grains, collinear
or coplanar centres) when qhull refuses the input; edges to ghosts are
dropped. Otherwise the triangulation is exactly qhull's (so convex-hull edges
are those of ``scipy.spatial.Voronoi``).
"""

import numpy as np

from .._errors import InputError
from ._nav_bw import bw_simplices
from ._nav_images import ghost_corners

COMPILED_3D = True  # 3D regular triangulations by _nav_bw (False: qhull always; tests)

__all__ = ["delaunay_simplices", "regular_simplices", "simplex_edges", "cross_edges",
           "unique_keys", "union_keys", "minus_keys", "row_order"]


def unique_keys(k):
    """Sorted unique int64 keys (a plain sort: numpy's hash-based ``unique`` is slow here)."""
    k = np.sort(np.asarray(k, dtype=np.int64), kind="stable")
    if k.size:
        k = k[np.concatenate([[True], k[1:] != k[:-1]])]
    return k


def union_keys(*arrays):
    """Sorted union of key arrays."""
    return unique_keys(np.concatenate(arrays))


def minus_keys(a, b):
    """Sorted keys of ``a`` that are not in ``b``."""
    a, b = unique_keys(a), unique_keys(b)
    if not b.size:
        return a
    pos = np.minimum(np.searchsorted(b, a), b.size - 1)
    return a[b[pos] != a]


def row_order(rows, bound):
    """The permutation sorting the rows of a small int array lexicographically.

    ``np.lexsort`` of the columns, but as one int64 key (a plain argsort,
    several times faster) when the entries lie in ``[0, bound)`` and the key fits.
    """
    rows = np.asarray(rows)
    k = rows.shape[1]
    if rows.shape[0] == 0 or bound ** k >= 2**62:
        return np.lexsort(rows.T[::-1])
    key = np.zeros(rows.shape[0], dtype=np.int64)
    for c in range(k):
        key = key * np.int64(bound) + rows[:, c]
    return np.argsort(key, kind="stable")


def _frame(points):
    """The centroid and the extent that map the points to unit extent (qhull precision)."""
    c = points.mean(axis=0)
    return c, float(np.abs(points - c).max()) or 1.0


def _facet_spheres(eq, a, b, centroid, scale):
    r"""Spheres of lower facets of a lifted hull, in the original coordinates.

    A facet :math:`n_x\cdot q + n_h h + o = 0` of the hull of the lifted points
    :math:`h = a(|q|^2 - w) + b` meets the paraboloid on the (power) sphere
    :math:`|q - c|^2 - w = R^2` with :math:`c = -n_x / (2 a n_h)` and
    :math:`R^2 = |c|^2 - (n_h b + o)/(a n_h)`. Taken from the facet equation
    (not from the vertices), so flat simplices of a triangulated degenerate
    facet get the facet's sphere.
    """
    nx, nh, off = eq[:, :-2], eq[:, -2], eq[:, -1]
    c = nx / (-2.0 * a * nh)[:, None]
    r2 = (c * c).sum(axis=1) - (nh * b + off) / (a * nh)
    return c * scale + centroid, r2 * scale * scale


def _qhull(build, p, ghost_options):
    """``build(points, options)``; on a degenerate input retry with ghosts, then joggled."""
    from scipy.spatial import QhullError  # scipy.spatial loads on first use (import time)

    if p.shape[0] >= p.shape[1] + 2:
        try:
            return build(p, None)
        except QhullError:
            pass
    q = np.vstack([p, ghost_corners(p, pad=10.0)])
    try:
        return build(q, ghost_options)
    except QhullError:
        try:
            return build(q, "QJ")
        except QhullError as exc:
            raise InputError(f"triangulation failed: {exc}") from None


def delaunay_simplices(points, full=False, spheres=False):
    """Simplices (rows of point indices) of the Delaunay triangulation of ``points``.

    Indices ``>= len(points)`` are ghost corners. With ``full=True`` return
    ``(tri, scale)``: the scipy ``Delaunay`` object on the normalised points
    and the length scale that maps them back. With ``spheres=True`` also
    return ``(centre, r2)``: the circumsphere of every simplex (original
    coordinates).
    """
    from scipy.spatial import Delaunay

    centroid, scale = _frame(points)
    p = (points - centroid) / scale
    tri = _qhull(lambda q, opt: Delaunay(q, qhull_options=opt), p, "Qbb Qc Qz Q12")
    out = (tri, scale) if full else (tri.simplices,)
    if spheres:
        out += (_facet_spheres(tri.equations, tri.paraboloid_scale, tri.paraboloid_shift,
                               centroid, scale),)
    return out if len(out) > 1 else out[0]


def regular_simplices(points, radii, spheres=False):
    r"""Simplices of the regular (weighted Delaunay) triangulation, dual of the power diagram.

    In 3D the compiled Bowyer-Watson construction of :mod:`._nav_bw` (qhull
    when it declines a degenerate input). Otherwise the points are lifted to
    :math:`(x, |x|^2 - r^2)`; the lower facets of the convex hull of the lifted
    set are the regular triangulation. Grains
    whose power cell is empty are vertices of no simplex. With
    ``spheres=True`` return ``(simplices, (centre, r2))``, the orthogonal
    (power) sphere of every simplex: :math:`|x_j - c|^2 - r_j^2 = R^2` on its
    vertices, larger for every other point.
    """
    from scipy.spatial import ConvexHull

    centroid, scale = _frame(points)
    p = (points - centroid) / scale
    rr = np.asarray(radii, dtype=float) / scale

    def build(q, opt):
        w = np.zeros(q.shape[0])
        w[: rr.size] = rr * rr  # ghosts have weight 0
        return ConvexHull(np.column_stack([q, (q * q).sum(axis=1) - w]), qhull_options=opt)

    if p.shape[1] == 3 and COMPILED_3D:
        out = bw_simplices(p, rr * rr, spheres=spheres)
        if out is not None:
            if not spheres:
                return out
            simp, (c, r2) = out
            return simp, (c * scale + centroid, r2 * scale * scale)
    hull = _qhull(build, p, "Qbb Qc")
    # outward unit normals: lower facets point down along the lifted axis
    lower = hull.equations[:, -2] < -1e-12
    if not spheres:
        return hull.simplices[lower]
    return hull.simplices[lower], _facet_spheres(hull.equations[lower], 1.0, 0.0, centroid, scale)


def simplex_edges(simplices):
    """(E, 2) vertex pairs of all edges of the simplices (with repeats)."""
    k = simplices.shape[1]
    a, b = np.triu_indices(k, 1)
    return np.column_stack([simplices[:, a].ravel(), simplices[:, b].ravel()])


def cross_edges(simplices, point_row, owner, n_grains, originals_only=True, which=False):
    """Edges of the triangulation that join points of different grains.

    Parameters
    ----------
    simplices : ndarray, shape (T, D+1)
        Point indices; indices ``>= len(point_row)`` are ghosts and dropped.
    point_row : ndarray, shape (S,)
        Row (grain or periodic image) of each point.
    owner : ndarray, shape (M,)
        Original grain of each row; rows ``< n_grains`` are the originals.

    originals_only : bool, default True
        Keep only edges with at least one end an original (so an image-image
        edge, seen elsewhere from the original side, is not repeated). A
        one-sided band needs the image-image edges too.

    which : bool, default False
        Also return the simplex (row of ``simplices``) of each kept edge.

    Returns
    -------
    ra, rb : ndarray
        Rows of the two ends of each kept edge (different grains).
    """
    m = point_row.shape[0]
    t = np.arange(simplices.shape[0])
    if originals_only and m == point_row[-1] + 1:  # points are the rows themselves
        t = t[(simplices < n_grains).any(axis=1)]  # touching an original
    e = simplex_edges(simplices[t])
    t = np.repeat(t, e.shape[0] // max(t.size, 1))
    inside = (e < m).all(axis=1)
    e, t = e[inside], t[inside]
    ra, rb = point_row[e[:, 0]], point_row[e[:, 1]]
    keep = owner[ra] != owner[rb]
    if originals_only:
        keep &= (ra < n_grains) | (rb < n_grains)
    return (ra[keep], rb[keep], t[keep]) if which else (ra[keep], rb[keep])
