"""The neighbour matrix C: the navigation map of a packing."""

import numpy as np
from scipy.spatial import Delaunay

from .._errors import InputError
from ._graph import Contacts, Neighbours

__all__ = ["navigation_map", "delaunay_pairs"]


def _periodic_images(pk):
    """Centres with periodic images appended; returns (points, owner index)."""
    x = pk.centres
    owner = np.arange(pk.n)
    if pk.box is None:
        return x, owner
    pts, own = [x], [owner]
    for a, L in enumerate(pk.box):
        if not np.isfinite(L):
            continue
        base_p, base_o = np.vstack(pts), np.concatenate(own)
        for s in (-1.0, 1.0):
            y = base_p.copy()
            y[:, a] += s * L
            pts.append(y), own.append(base_o)
    return np.vstack(pts), np.concatenate(own)


def delaunay_pairs(pk):
    """Pairs of grains joined by an edge of the Delaunay triangulation of the centres.

    Periodic axes are handled with image copies. Returns an (M, 2) array
    (not yet sorted or unique).
    """
    pts, owner = _periodic_images(pk)
    if pk.n < pk.dim + 1:
        i, j = np.triu_indices(pk.n, 1)
        return np.column_stack([i, j])
    try:
        tri = Delaunay(pts)
    except Exception as exc:  # qhull reports degenerate input (e.g. all collinear)
        raise InputError(f"Delaunay triangulation failed: {exc}") from None
    s = tri.simplices
    k = s.shape[1]
    a, b = np.triu_indices(k, 1)
    e = np.column_stack([s[:, a].ravel(), s[:, b].ravel()])
    # keep edges touching an original grain, mapped to owners
    orig = (e < pk.n).any(axis=1)
    e = owner[e[orig]]
    return e[e[:, 0] != e[:, 1]]


def navigation_map(pk, contacts=None, method="delaunay", max_gap=None):
    r"""The neighbour matrix C (first neighbours of every grain).

    Parameters
    ----------
    pk : Packing
    contacts : Contacts, optional
        The contact matrix K. C always contains K; with ``method="contacts"``
        C equals K.
    method : {"delaunay", "contacts"}
        ``"delaunay"``: the Voronoi neighbours of the centres (the exact
        navigation map for equal radii). ``"contacts"``: C = K.
    max_gap : float, optional
        Outer-boundary treatment: Delaunay edges whose surface gap
        :math:`|x_i-x_j|-r_i-r_j` exceeds ``max_gap`` are dropped, so that
        grains far apart across the free surface or the convex hull are not
        neighbours. Default: the mean grain diameter.

    Returns
    -------
    Neighbours

    Examples
    --------
    >>> import granet as gn
    >>> pk = gn.Packing([[0.0, 1.0], [2.0, 1.0], [1.0, 1.0 + 3 ** 0.5]], 1.0)
    >>> gn.navigation_map(pk).pairs.tolist()
    [[0, 1], [0, 2], [1, 2]]
    """
    if contacts is not None and contacts.n_grains != pk.n:
        raise InputError(f"contacts are on {contacts.n_grains} grains, the packing has {pk.n}")
    if method == "contacts":
        if contacts is None:
            raise InputError('method="contacts" needs the contacts K')
        return Neighbours(pk.n, contacts.pairs, packing=pk)
    if method != "delaunay":
        raise InputError(f"unknown navigation-map method {method!r}")
    e = delaunay_pairs(pk)
    if e.size:
        d = pk.displacement(e[:, 0], e[:, 1])
        gap = np.sqrt((d * d).sum(axis=1)) - pk.radii[e[:, 0]] - pk.radii[e[:, 1]]
        limit = 2.0 * float(pk.radii.mean()) if max_gap is None else float(max_gap)
        e = e[gap <= limit]
    if contacts is not None:
        e = np.vstack([e, contacts.pairs])
    return Neighbours(pk.n, e, packing=pk)
