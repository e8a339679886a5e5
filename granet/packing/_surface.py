"""The grains exposed at the top surface of a packing (default load set)."""

import numpy as np

from .._errors import InputError
from .._sorting import present

__all__ = ["top_surface"]


def _frame(down):
    """Orthonormal horizontal basis (rows) perpendicular to ``down``."""
    d = down.shape[0]
    q, _ = np.linalg.qr(np.column_stack([down, np.eye(d)]))
    return q[:, 1:d].T


def top_surface(pk, resolution=0.5):
    """Grains visible from above: the default load set :math:`S`.

    Vertical rays (parallel to ``down``) are cast on a regular grid of
    spacing ``resolution · min(r)``; the first grain each ray hits is exposed.

    Parameters
    ----------
    pk : Packing
    resolution : float, default 0.5
        Ray spacing in units of the smallest radius. Smaller is finer.

    Returns
    -------
    ndarray of int
        Sorted indices of the exposed grains.

    Notes
    -----
    Periodic horizontal axes are honoured when ``down`` is vertical; with a
    tilted ``down`` the rays cover the projected extent of the packing.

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
    exposed = present(pk.n, grains)
    # a grain narrower than the ray grid may fall between rays: it is exposed
    # when nothing lies above it within its own column.
    x, r = pk.centres, pk.radii
    u, periods = _horizontal(pk)
    small = np.flatnonzero(2 * r < 2 * resolution * float(r.min()))
    cand = np.setdiff1d(small, exposed)
    if cand.size:
        exposed = np.union1d(exposed, _column_check(u, r, pk.height, periods, cand))
    return exposed


def _horizontal(pk):
    d = pk.dim
    if np.allclose(pk.down, -np.eye(d)[-1]):
        periods = pk.box if pk.box is not None else np.full(d - 1, np.inf)
        return pk.centres[:, :-1], periods
    return pk.centres @ _frame(pk.down).T, np.full(d - 1, np.inf)


def surface_hits(pk, resolution=0.5):
    """Cast vertical rays on a grid; return the first grain each ray hits.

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
    r = pk.radii
    d = pk.dim
    u, periods = _horizontal(pk)
    h = pk.height
    step = resolution * float(r.min())
    lo, sp, cnt = [], [], []
    for a in range(d - 1):
        if np.isfinite(periods[a]):
            m = max(1, int(np.ceil(periods[a] / step)))
            # rays at cell centres, so that no ray grazes two tangent grains
            lo.append(0.5 * periods[a] / m), sp.append(periods[a] / m), cnt.append(m)
        else:
            a0 = float((u[:, a] - r).min()) + 0.5 * step
            m = int(np.ceil((float((u[:, a] + r).max()) - a0) / step)) + 1
            lo.append(a0), sp.append(step), cnt.append(m)
    first = [np.ceil((u[:, a] - r - lo[a]) / sp[a]).astype(np.int64) for a in range(d - 1)]
    last = [np.floor((u[:, a] + r - lo[a]) / sp[a]).astype(np.int64) for a in range(d - 1)]
    span = [np.maximum(last[a] - first[a] + 1, 0) for a in range(d - 1)]
    total = np.prod(span, axis=0)
    g = np.repeat(np.arange(pk.n), total)
    off = np.arange(g.size) - np.repeat(np.cumsum(total) - total, total)
    ray = np.zeros(g.size, dtype=np.int64)
    dist2 = np.zeros(g.size)
    rem = off
    for a in range(d - 1):
        s = span[a][g]
        k = first[a][g] + rem % s
        rem = rem // s
        du = lo[a] + k * sp[a] - u[g, a]
        if np.isfinite(periods[a]):
            du -= periods[a] * np.round(du / periods[a])
            k = np.mod(k, cnt[a])
        dist2 += du * du
        ray = ray * cnt[a] + k
    inside = dist2 <= r[g] ** 2
    g, ray = g[inside], ray[inside]
    top = h[g] + np.sqrt(np.maximum(r[g] ** 2 - dist2[inside], 0.0))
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
    return g[order[head]], coords, float(np.prod(sp))


def _column_check(u, r, h, periods, cand):
    """Candidates with no grain overlapping their vertical column above them."""
    keep = []
    for i in cand:  # only grains narrower than the ray grid: few
        du = u - u[i]
        for a in range(u.shape[1]):
            if np.isfinite(periods[a]):
                du[:, a] -= periods[a] * np.round(du[:, a] / periods[a])
        over = (np.sqrt((du**2).sum(axis=1)) < r + r[i]) & (h > h[i])
        if not over.any():
            keep.append(i)
    return np.asarray(keep, dtype=np.int64)
