"""The grains exposed at the top surface of a packing (default load set)."""

import math

from .. import _jit as nb
import numpy as np

from .._errors import InputError
from .._sorting import present
from ._frame import gravity_frame

__all__ = ["top_surface", "surface_hits"]


def top_surface(pk, resolution=0.5):
    """Grains visible from above: the default load set :math:`S`.

    Rays parallel to ``down`` are cast from a regular horizontal grid of
    spacing ``resolution · min(r)``; the first grain each ray hits is exposed.

    Parameters
    ----------
    pk : Packing
    resolution : float, default 0.5
        Ray spacing in units of the smallest radius. Smaller is finer; a grain
        exposed only through a gap narrower than the spacing may be missed.

    Returns
    -------
    ndarray of int
        Sorted indices of the exposed grains.

    Notes
    -----
    The rays run along ``down``, whatever its direction (``down=(0, 1)``
    for image coordinates gives the grains exposed at the smallest y). The
    ray grid lies in the horizontal plane of the gravity frame (the axes
    with the one closest to gravity last; periodic axes honoured), so the
    surface changes continuously when gravity is tilted.

    Examples
    --------
    >>> import granet as gn
    >>> pk = gn.Packing([[0.0, 1.0], [2.0, 1.0], [1.0, 1.0 + 3 ** 0.5]], 1.0)
    >>> gn.top_surface(pk).tolist()
    [0, 1, 2]
    """
    if pk.n == 0:
        return np.zeros(0, dtype=np.int64)
    grains, _, _ = surface_hits(pk, resolution)
    return present(pk.n, grains)


def surface_hits(pk, resolution=0.5):
    r"""Cast rays along ``down`` from a horizontal grid; the first grain each ray hits.

    A ray through the horizontal point *p* (on the plane of the last
    coordinate 0) with direction :math:`\hat g` meets grain *i* when the
    distance from its centre to the ray is below :math:`r_i`; the first grain
    met coming from above is the one whose far intersection lies highest
    against gravity.

    Returns
    -------
    grains : ndarray of int (k,)
        Grain hit by each ray that hits one.
    rays : ndarray (k, D-1)
        Horizontal coordinates of those rays.
    cell : float
        Horizontal length (2D) or area (3D) that one ray stands for.

    The horizontal coordinates are those of the gravity frame
    (:func:`granet.packing._frame.gravity_frame`): the original axes but
    the one closest to ``down``, mirrored where that axis points up.
    """
    if not resolution > 0:
        raise InputError(f"resolution must be > 0, got {resolution}")
    pk = gravity_frame(pk)
    g = np.asarray(pk.down)
    gz, gh = float(g[-1]), g[:-1]
    x, r = pk.centres, pk.radii
    d = pk.dim
    cz = x[:, -1]
    u = x[:, :-1] - cz[:, None] * (gh / gz)[None, :]  # where the ray through each centre meets z = 0
    periods = pk.box if pk.box is not None else np.full(d - 1, np.inf)
    reach = r / abs(gz)  # half-extent of each grain's shadow on z = 0
    step = resolution * float(r.min())
    lo, sp, cnt = [], [], []
    for a in range(d - 1):
        if np.isfinite(periods[a]):
            m = max(1, int(np.ceil(periods[a] / step)))
            # rays at cell centres, so that no ray grazes two tangent grains
            lo.append(0.5 * periods[a] / m), sp.append(periods[a] / m), cnt.append(m)
        else:
            # a grid centred on the packing's shadow, so that a mirrored packing meets
            # the mirrored rays
            left, right = float((u[:, a] - reach).min()), float((u[:, a] + reach).max())
            m = max(1, int(np.ceil((right - left) / step)))
            lo.append(0.5 * (left + right) - 0.5 * (m - 1) * step), sp.append(step), cnt.append(m)
    per = np.isfinite(periods)
    best, who = _cast(np.ascontiguousarray(u), cz, r, np.ascontiguousarray(gh, np.float64), gz,
                      np.array(lo), np.array(sp), np.array(cnt, np.int64), per,
                      np.where(per, periods, 1.0))
    hit_ray = np.flatnonzero(who >= 0)
    coords = np.empty((hit_ray.size, d - 1))
    rem = hit_ray
    for a in reversed(range(d - 1)):
        coords[:, a] = lo[a] + (rem % cnt[a]) * sp[a]
        rem = rem // cnt[a]
    return who[hit_ray], coords, float(np.prod(sp))


@nb.njit(cache=True)
def _cast(u, cz, r, gh, gz, lo, sp, cnt, per, periods):
    """For every ray of the grid: the highest far intersection and its grain (-1: none)."""
    n, d1 = u.shape
    total = 1
    for a in range(d1):
        total *= cnt[a]
    best = np.full(total, -np.inf)
    who = np.full(total, -1, np.int64)
    dh = np.empty(d1, np.float64)
    for i in range(n):
        reach = r[i] / abs(gz)
        k0 = np.empty(d1, np.int64)
        k1 = np.empty(d1, np.int64)
        for a in range(d1):
            k0[a] = math.ceil((u[i, a] - reach - lo[a]) / sp[a])
            k1[a] = math.floor((u[i, a] + reach - lo[a]) / sp[a])
        span1 = k1[d1 - 1] - k0[d1 - 1] + 1 if d1 == 2 else 1
        span0 = k1[0] - k0[0] + 1
        for t in range(max(span0, 0) * max(span1, 0)):
            flat = 0
            for a in range(d1):
                k = k0[a] + (t % span0 if a == 0 else t // span0)
                du = lo[a] + k * sp[a] - u[i, a]
                if per[a]:
                    du -= periods[a] * np.rint(du / periods[a])
                    k = k % cnt[a]
                dh[a] = cz[i] * gh[a] / gz - du
                flat = flat * cnt[a] + k
            along = cz[i] * gz
            d2 = cz[i] * cz[i]
            for a in range(d1):
                along += dh[a] * gh[a]
                d2 += dh[a] * dh[a]
            dist2 = d2 - along * along
            if dist2 <= r[i] * r[i]:
                top = -along + math.sqrt(max(r[i] * r[i] - dist2, 0.0))
                if top > best[flat]:
                    best[flat] = top
                    who[flat] = i
    return best, who
