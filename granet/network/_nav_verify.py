r"""Certify the simplices of a triangulation of a band of periodic images.

A periodic packing is an infinite point set (the *model*: every periodic
image of every grain, and of its floor mirror). Its triangulation is computed
on a finite part of it, the originals and their images in a band. A simplex
of that finite triangulation belongs to the model's triangulation exactly when
its (power) sphere is empty of *all* model points; points outside the band
can only make a sphere non-empty, so the finite triangulation has every
model simplex whose vertices are all in the band, plus spurious simplices
along the edges of the band. :func:`model_simplices` keeps the first kind:
spheres inside the region where the band is complete are certified at once,
the others are tested against the nearest model points with a periodic
KD-tree.
"""

import numpy as np

__all__ = ["model_simplices", "model_points"]


def model_points(x, box):
    """A periodic KD-tree over points, wrapped into the periodic cell.

    Parameters
    ----------
    x : ndarray, shape (M, D)
        One representative of every model point up to periodic translation.
    box : ndarray, shape (D-1,)
        Periods of the horizontal axes (inf = open).
    """
    from scipy.spatial import cKDTree  # loads on first use (import time of granet)

    x = np.array(x, dtype=float)
    size = np.zeros(x.shape[1])
    for a, L in enumerate(box):
        if np.isfinite(L):
            x[:, a] = np.mod(x[:, a], L)
            x[x[:, a] >= L, a] = 0.0  # mod of a tiny negative number rounds to L
            size[a] = L
    return cKDTree(x, boxsize=size)


def model_simplices(simplices, centre, r2, tree, weight, lo, hi, n_points, length=1.0,
                    rel=1e-9):
    r"""Mask of the simplices whose (power) sphere is empty of every model point.

    Parameters
    ----------
    simplices : ndarray, shape (T, D+1)
        Vertex rows; rows ``>= n_points`` (ghosts) are not model points.
    centre, r2 : ndarray, shapes (T, D) and (T,)
        The sphere of each simplex: :math:`|x - c|^2 - w = R^2` on its
        vertices (``w = 0``: circumsphere; ``w = r^2``: orthogonal sphere of
        the power diagram).
    tree : cKDTree
        All model points (periodic, see :func:`model_points`).
    weight : ndarray or None
        ``w`` of each tree point (None: all zero).
    lo, hi : ndarray, shape (D,)
        The region inside which the band holds every model point; a sphere
        whose reach :math:`\sqrt{R^2 + w_{max}}` stays inside is certified
        without a query.
    length : float
        A length of the packing (the largest radius).
    rel : float
        A point is inside a sphere when its power is below
        :math:`R^2 - \text{rel}\,(|R^2| + w_{max} + \text{length}^2)`: qhull's
        roundoff is far below, a real violation far above.

    Returns
    -------
    ndarray of bool, shape (T,)
    """
    wmax = 0.0 if weight is None else float(weight.max())
    reach = np.sqrt(np.maximum(r2 + wmax, 0.0))
    inside = ((centre - reach[:, None] > lo) & (centre + reach[:, None] < hi)).all(axis=1)
    keep = inside & (simplices < n_points).all(axis=1)
    ask = np.flatnonzero(~inside & (simplices < n_points).all(axis=1))
    if not ask.size:
        return keep
    c, q2 = centre[ask], r2[ask]
    tol = rel * (np.abs(q2) + wmax + length * length)
    if weight is None:
        d, _ = tree.query(c, k=1)
        keep[ask] = d * d >= q2 - tol
        return keep
    k = min(16, tree.n)
    d, j = tree.query(c, k=k)
    d, j = d.reshape(ask.size, k), j.reshape(ask.size, k)
    empty = ((d * d - weight[j]) >= (q2 - tol)[:, None]).all(axis=1)
    # points beyond the k nearest can still be inside a power sphere: test the rest
    unsure = np.flatnonzero(empty & (d[:, -1] ** 2 - wmax < q2 - tol) & (k < tree.n))
    for t in unsure:  # rare: large spheres with a very unequal weight nearby
        near = tree.query_ball_point(c[t], np.sqrt(max(q2[t] + wmax, 0.0)))
        if near:
            near = np.asarray(near)
            dd = tree.data[near] - c[t]
            if tree.boxsize is not None:  # minimum image along the periodic axes
                size = np.asarray(tree.boxsize)
                per = size > 0
                dd[:, per] -= np.round(dd[:, per] / size[per]) * size[per]
            empty[t] = ((dd * dd).sum(axis=1) - weight[near] >= q2[t] - tol[t]).all()
    keep[ask] = empty
    return keep
