"""Contacts K from geometry: grains whose surfaces touch within a tolerance."""

import warnings

import numpy as np

from .._errors import GranetWarning, InputError
from .._validate import number
from ._graph import Contacts

__all__ = ["contacts", "warn_overlaps"]


def _tree(pk):
    """A KD-tree over the centres, periodic along the periodic horizontal axes."""
    from scipy.spatial import cKDTree  # scipy.spatial loads on first use (import time)

    x = pk.centres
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
    tol = number(tol, "tol", lo=0)
    atol = number(atol, "atol", lo=0)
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
    warn_overlaps(pk, i, j, dist)
    return Contacts(n, np.column_stack([i, j]),
                    attrs={"gap": dist - rs, "normal": d / dist[:, None]}, packing=pk)


#: Overlap (r_i + r_j - |x_i - x_j|), relative to the smaller radius, above which granet warns.
OVERLAP_WARN = 0.5


def warn_overlaps(pk, i, j, dist, stacklevel=3):
    """Warn (:class:`GranetWarning`) when grains overlap by more than half the smaller radius.

    Such overlaps are far beyond the elastic overlaps of DEM and usually mean
    diameters were read as radii or units differ between columns.
    """
    r = pk.radii
    over = (r[i] + r[j] - dist) / np.minimum(r[i], r[j])
    deep = over > OVERLAP_WARN
    if deep.any():
        k = int(np.argmax(over))
        a, b = pk.ids[i[k]].item(), pk.ids[j[k]].item()
        warnings.warn(f"{int(deep.sum())} pairs of grains overlap by more than {OVERLAP_WARN:g} of the "
                      f"smaller radius (deepest: grains {a!r} and {b!r}, {over[k]:.0%}); are the radii "
                      "diameters, or the units mixed?", GranetWarning, stacklevel=stacklevel)
