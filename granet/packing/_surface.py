"""The grains exposed at the top surface of a packing (default load set)."""

import numpy as np

from .._errors import InputError
from .._sorting import present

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
    The ray grid lies in the horizontal plane (periodic axes honoured) for
    every ``down``, so the surface changes continuously when gravity is
    tilted.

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
    """
    if not resolution > 0:
        raise InputError(f"resolution must be > 0, got {resolution}")
    g = np.asarray(pk.down)
    gz, gh = float(g[-1]), g[:-1]
    if gz > -1e-6:
        raise InputError(f"the top surface needs gravity pointing down the last axis, got down={g.tolist()}")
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
            a0 = float((u[:, a] - reach).min()) + 0.5 * step
            m = int(np.ceil((float((u[:, a] + reach).max()) - a0) / step)) + 1
            lo.append(a0), sp.append(step), cnt.append(m)
    first = [np.ceil((u[:, a] - reach - lo[a]) / sp[a]).astype(np.int64) for a in range(d - 1)]
    last = [np.floor((u[:, a] + reach - lo[a]) / sp[a]).astype(np.int64) for a in range(d - 1)]
    span = [np.maximum(last[a] - first[a] + 1, 0) for a in range(d - 1)]
    total = np.prod(span, axis=0)
    gi = np.repeat(np.arange(pk.n), total)
    rem = np.arange(gi.size) - np.repeat(np.cumsum(total) - total, total)
    ray = np.zeros(gi.size, dtype=np.int64)
    dh = np.empty((gi.size, d - 1))
    for a in range(d - 1):
        s = span[a][gi]
        k = first[a][gi] + rem % s
        rem = rem // s
        du = lo[a] + k * sp[a] - u[gi, a]  # ray position relative to the shadow centre
        if np.isfinite(periods[a]):
            du -= periods[a] * np.round(du / periods[a])
            k = np.mod(k, cnt[a])
        dh[:, a] = (cz[gi] * gh[a] / gz) - du  # horizontal part of centre - ray point
        ray = ray * cnt[a] + k
    along = dh @ gh + cz[gi] * gz             # (centre - p) . g
    dist2 = (dh * dh).sum(axis=1) + cz[gi] ** 2 - along**2
    inside = dist2 <= r[gi] ** 2
    gi, ray = gi[inside], ray[inside]
    top = -along[inside] + np.sqrt(np.maximum(r[gi] ** 2 - dist2[inside], 0.0))
    order = np.lexsort((-top, ray))
    ray_sorted = ray[order]
    head = np.ones(order.size, dtype=bool)
    head[1:] = ray_sorted[1:] != ray_sorted[:-1]
    hit_ray = ray_sorted[head]
    coords = np.empty((hit_ray.size, d - 1))
    rem = hit_ray
    for a in reversed(range(d - 1)):
        coords[:, a] = lo[a] + (rem % cnt[a]) * sp[a]
        rem = rem // cnt[a]
    return gi[order[head]], coords, float(np.prod(sp))
