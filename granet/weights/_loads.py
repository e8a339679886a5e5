"""External loads on the top of a packing: uniform pressure, point and strip loads."""

import numpy as np

from .._errors import InputError
from .._validate import number
from ..packing._frame import gravity_frame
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
    total = number(total, "total (load)", lo=0)
    grains, rays, cell = surface_hits(pk, resolution)
    load = np.bincount(grains, minlength=pk.n).astype(float)
    if load.sum() == 0:
        raise InputError("no grain is exposed at the top surface")
    return load * (total / load.sum())


def strip_load(pk, interval, total=1.0, resolution=0.5, axis=0):
    """Uniform pressure over a horizontal strip ``interval = (lo, hi)`` along ``axis``.

    ``axis`` counts the horizontal axes of the gravity frame: the packing's
    axes without the one closest to ``down`` (for the default ``down`` the
    first D-1 axes; for image coordinates, ``down=(0, 1)``, axis 0 is x).
    Returns the load per grain (N,), summing to ``total``.

    A strip narrower than the ray spacing may hold no ray: in 2D it is then a
    point load at its middle, in 3D a line load along its middle line (the
    grain under each point of the line where the ray grid crosses it).
    """
    total = number(total, "total (load)", lo=0)
    lo, hi = map(float, interval)
    if not hi >= lo:
        raise InputError(f"strip interval must have lo <= hi, got {interval}")
    grains, rays, _ = surface_hits(pk, resolution)
    if not 0 <= int(axis) < pk.dim - 1:
        raise InputError(f"axis must be a horizontal axis (0..{pk.dim - 2}), got {axis}")
    pos = rays[:, axis]
    box = gravity_frame(pk).box
    if box is not None and np.isfinite(box[axis]):
        L = box[axis]
        inside = np.mod(pos - lo, L) <= (hi - lo)
    else:
        inside = (pos >= lo) & (pos <= hi)
    if inside.any():
        hit = grains[inside]
    elif pk.dim == 2:
        return point_load(pk, (lo + hi) / 2.0, total)
    else:
        # the middle line, at the positions along the other axis where rays hit grains
        cols = np.unique(rays[:, 1 - axis])
        line = np.empty((cols.size, 2))
        line[:, axis], line[:, 1 - axis] = (lo + hi) / 2.0, cols
        fr = gravity_frame(pk)
        step = max(1, _CHUNK // max(pk.n, 1))  # points per chunk
        found = [_first_grains(fr, line[k:k + step]) for k in range(0, len(line), step)]
        hit = np.concatenate([first[under] for first, under in found])
        if not hit.size:
            raise InputError(f"no grain lies under the strip {interval} (along axis {axis})")
    load = np.bincount(hit, minlength=pk.n).astype(float)
    return load * (total / load.sum())


def point_load(pk, position, total=1.0):
    """A point force ``total`` on the first grain a ray along ``down`` meets.

    The ray runs along ``down`` through the point of horizontal coordinates
    ``position`` (D-1 coordinates of the gravity frame, as for
    :func:`strip_load`; a float in 2D) and vertical coordinate 0; the grain it
    meets first coming from above is the one whose
    entry point is highest against gravity (not the one with the highest
    centre). Returns the load per grain (N,).
    """
    total = number(total, "total (load)", lo=0)
    p = np.atleast_1d(np.asarray(position, dtype=float))
    if p.shape != (pk.dim - 1,) or not np.all(np.isfinite(p)):
        raise InputError(f"position needs {pk.dim - 1} finite horizontal coordinates, got {p.tolist()}")
    first, under = _first_grains(gravity_frame(pk), p[None, :])
    if not under[0]:
        raise InputError(f"no grain lies under the point {p.tolist()}")
    load = np.zeros(pk.n)
    load[first[0]] = total
    return load


#: points × grains per chunk of the line load's search: (points, N, D) arrays of ~50 MB
_CHUNK = 2**21


def _first_grains(fr, points):
    """The grain a ray along ``fr.down`` through each horizontal point (rows of ``points``, at
    vertical coordinate 0; gravity frame ``fr``) meets first, and whether it meets one: the
    grain whose entry point is highest against gravity (not the one with the highest centre)."""
    g = fr.down
    # the ray through (p, 0) along g: c(t) = (p, 0) + t g; vector from it to each centre
    rel = fr.centres[None, :, :] - np.c_[points, np.zeros(len(points))][:, None, :]
    if fr.box is not None:
        per = np.isfinite(fr.box)
        h = rel[..., :-1]
        # wrap along the ray's own horizontal drift: shift centres to the image nearest the ray
        drift = rel[..., -1:] / g[-1] * g[:-1]
        h -= drift
        h[..., per] -= fr.box[per] * np.round(h[..., per] / fr.box[per])
        h += drift
    along = rel @ g
    d2 = np.einsum("mij,mij->mi", rel, rel) - along**2
    r2 = np.asarray(fr.radii) ** 2
    under = d2 <= r2
    top = -along + np.sqrt(np.maximum(r2 - d2, 0.0))  # entry point, height against gravity
    return np.argmax(np.where(under, top, -np.inf), axis=1), under.any(axis=1)
