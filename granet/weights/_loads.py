"""External loads on the top of a packing: uniform pressure, point and strip loads."""

import numpy as np

from .._errors import InputError
from ..packing._surface import surface_hits

__all__ = ["pressure", "point_load", "strip_load"]


def pressure(pk, total=1.0, resolution=0.5):
    """Uniform pressure on the top surface: a load per grain ∝ its exposed projected area.

    Parameters
    ----------
    pk : Packing
    total : float, default 1.0
        Total force applied (pressure × projected area of the packing).
    resolution : float
        Ray spacing in units of the smallest radius (see :func:`granet.top_surface`).

    Returns
    -------
    ndarray (N,)
        Load per grain; sums to ``total``.

    Examples
    --------
    >>> import granet as gn
    >>> pk = gn.Packing([[0.0, 1.0], [2.0, 1.0]], 1.0)
    >>> gn.weights.pressure(pk, total=2.0).tolist()
    [1.0, 1.0]
    """
    grains, rays, cell = surface_hits(pk, resolution)
    load = np.bincount(grains, minlength=pk.n).astype(float)
    if load.sum() == 0:
        raise InputError("no grain is exposed at the top surface")
    return load * (total / load.sum())


def strip_load(pk, interval, total=1.0, resolution=0.5, axis=0):
    """Uniform pressure over a horizontal strip ``interval = (lo, hi)`` along ``axis``.

    Returns the load per grain (N,), summing to ``total``.
    """
    lo, hi = map(float, interval)
    if not hi >= lo:
        raise InputError(f"strip interval must have lo <= hi, got {interval}")
    grains, rays, _ = surface_hits(pk, resolution)
    pos = rays[:, axis]
    if pk.box is not None and np.isfinite(pk.box[axis]):
        L = pk.box[axis]
        inside = np.mod(pos - lo, L) <= (hi - lo)
    else:
        inside = (pos >= lo) & (pos <= hi)
    if not inside.any():
        return point_load(pk, [(lo + hi) / 2.0] * (pk.dim - 1), total)
    load = np.bincount(grains[inside], minlength=pk.n).astype(float)
    return load * (total / load.sum())


def point_load(pk, position, total=1.0):
    """A point force ``total`` on the top grain under the horizontal ``position``.

    ``position`` has D-1 coordinates (a float in 2D). Returns the load per grain (N,).
    """
    p = np.atleast_1d(np.asarray(position, dtype=float))
    if p.shape != (pk.dim - 1,):
        raise InputError(f"position needs {pk.dim - 1} horizontal coordinates, got {p.tolist()}")
    u = pk.centres[:, :-1] - p
    if pk.box is not None:
        per = np.isfinite(pk.box)
        u[:, per] -= pk.box[per] * np.round(u[:, per] / pk.box[per])
    d2 = (u * u).sum(axis=1)
    under = d2 <= pk.radii**2
    if not under.any():
        raise InputError(f"no grain lies under the point {p.tolist()}")
    top = pk.centres[:, -1] + np.sqrt(np.maximum(pk.radii**2 - d2, 0.0))
    i = int(np.argmax(np.where(under, top, -np.inf)))
    load = np.zeros(pk.n)
    load[i] = total
    return load
