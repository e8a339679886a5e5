"""Contacts K from geometry: grains whose surfaces touch within a tolerance."""

import numpy as np

from .._errors import InputError
from ._graph import Contacts

__all__ = ["contacts"]


def _tree(pk, x=None):
    """A KD-tree over the centres, periodic along the periodic horizontal axes."""
    from scipy.spatial import cKDTree  # scipy.spatial loads on first use (import time)

    x = pk.centres if x is None else x
    if pk.box is None:
        return cKDTree(x), x
    box = np.zeros(pk.dim)
    per = np.isfinite(pk.box)
    box[:-1][per] = pk.box[per]
    # cKDTree wants periodic coordinates inside [0, L); Packing already wraps.
    return cKDTree(x, boxsize=box), x


def contacts(pk, tol=1e-6, atol=0.0):
    r"""The contact matrix K: pairs with :math:`|x_i - x_j| \le r_i + r_j + \epsilon_{ij}`.

    Parameters
    ----------
    pk : Packing
    tol : float, default 1e-6
        Tolerance relative to the mean radius of the pair,
        :math:`\epsilon_{ij} = tol\,(r_i + r_j)/2 + atol`.
    atol : float, default 0
        Absolute tolerance, in length units.

    Returns
    -------
    Contacts
        ``attrs["gap"]`` holds the surface gap :math:`|x_i-x_j| - r_i - r_j`
        (negative for overlaps) and ``attrs["normal"]`` the unit vector from
        ``pairs[:, 0]`` to ``pairs[:, 1]`` (minimum image if periodic).

    Examples
    --------
    >>> import granet as gn
    >>> pk = gn.Packing([[0.0, 1.0], [2.0, 1.0], [1.0, 1.0 + 3 ** 0.5]], 1.0)
    >>> gn.contacts(pk).pairs.tolist()
    [[0, 1], [0, 2], [1, 2]]
    """
    if not (tol >= 0 and atol >= 0):
        raise InputError(f"tol and atol must be >= 0, got {tol}, {atol}")
    n = pk.n
    if n < 2:
        return Contacts(n, np.zeros((0, 2), dtype=np.int64), packing=pk)
    r = pk.radii
    tree, _ = _tree(pk)
    cut = 2.0 * float(r.max()) * (1.0 + tol / 2.0) + atol
    if pk.box is not None:
        small = pk.box[np.isfinite(pk.box)]
        if small.size and cut > small.min() / 2:
            raise InputError(
                f"the periodic box ({small.min():g}) is too narrow for grains of radius {r.max():g}"
            )
    cand = tree.query_pairs(cut, output_type="ndarray")
    i, j = cand[:, 0], cand[:, 1]
    d = pk.displacement(i, j)
    dist = np.sqrt((d * d).sum(axis=1))
    rs = r[i] + r[j]
    keep = dist <= rs + tol * rs / 2.0 + atol
    i, j, d, dist, rs = i[keep], j[keep], d[keep], dist[keep], rs[keep]
    if np.any(dist == 0):
        k = int(np.flatnonzero(dist == 0)[0])
        raise InputError(
            f"grains {pk.ids[i[k]].item()!r} and {pk.ids[j[k]].item()!r} have the same centre"
        )
    return Contacts(n, np.column_stack([i, j]),
                    attrs={"gap": dist - rs, "normal": d / dist[:, None]}, packing=pk)
