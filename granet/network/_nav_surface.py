r"""Inside or outside the packing: where a grain dropped from above cannot reach.

The outer-boundary treatment of the navigation map (:func:`navigation_map`,
Notes) removes a far pair only where its face lies outside the packing. A
point :math:`p` is *under the packing* when a probe grain of radius
:math:`\rho` (default: the mean radius), centred on the vertical line through
:math:`p` and lowered from far above, is stopped by a grain before its centre
reaches :math:`p`: some grain :math:`i` with horizontal distance
:math:`h_i = |P(p - x_i)| < r_i + \rho` (:math:`P` drops the vertical
coordinate; minimum image along periodic axes) and
:math:`x_{i,D} + \sqrt{(r_i + \rho)^2 - h_i^2} > p_D`. Everything else is
outside: the air above the free surface and beside open sides, and pores open
to the sky through a channel wider than the probe. Holes and pores inside the
packing are under it. The floor needs no test: the floor mirror removes the
faces beneath it.

:class:`Shadows` answers the test exactly with a horizontal grid: each cell
lists the grains whose enlarged shadow meets it, from the highest reach down,
until a listed grain stops the probe over the whole cell above every height a
later grain can reach.
"""

import numpy as np

from .._jit import njit

__all__ = ["Shadows"]


@njit(cache=True)
def _cell_span(c, r, lo, cell, count, periodic):
    """First and last (unwrapped) cell index met by ``[c - r, c + r]`` along one axis."""
    a = int(np.floor((c - r - lo) / cell))
    b = int(np.floor((c + r - lo) / cell))
    if not periodic:
        a = max(a, 0)
        b = min(b, count - 1)
    return a, b


@njit(cache=True)
def _fill(xh, z, r, order, lo, cell, counts, periodic, store, indptr, out):
    """Count (``store=False``) or store the per-cell grain lists (see module docstring).

    ``r``: the stopping radii (grain radius plus probe radius). The grains come
    highest reach first (``z + r`` decreasing); a cell stops listing grains once
    a listed one stops the probe above every point of the cell higher than any
    later grain can reach.
    """
    nx, ny = counts[0], counts[1]
    floor = np.full(nx * ny, -np.inf)
    fill = np.zeros(nx * ny, np.int64)
    for t in range(order.shape[0]):
        i = order[t]
        ax, bx = _cell_span(xh[i, 0], r[i], lo[0], cell[0], nx, periodic[0])
        ay, by = _cell_span(xh[i, 1], r[i], lo[1], cell[1], ny, periodic[1])
        for u in range(ax, bx + 1):
            x0 = lo[0] + u * cell[0]
            # distance from the centre to the cell along x: nearest and farthest
            dn_x = max(x0 - xh[i, 0], 0.0, xh[i, 0] - x0 - cell[0])
            df_x = max(abs(xh[i, 0] - x0), abs(xh[i, 0] - x0 - cell[0]))
            for v in range(ay, by + 1):
                y0 = lo[1] + v * cell[1]
                dn_y = max(y0 - xh[i, 1], 0.0, xh[i, 1] - y0 - cell[1])
                if dn_x * dn_x + dn_y * dn_y >= r[i] * r[i]:
                    continue
                k = (u % nx) * ny + (v % ny)
                if z[i] + r[i] <= floor[k]:
                    continue
                if store:
                    out[indptr[k] + fill[k]] = i
                fill[k] += 1
                df_y = max(abs(xh[i, 1] - y0), abs(xh[i, 1] - y0 - cell[1]))
                far2 = df_x * df_x + df_y * df_y
                if far2 < r[i] * r[i]:  # the lowest stop of this grain over the cell
                    floor[k] = max(floor[k], z[i] + np.sqrt(r[i] * r[i] - far2))
    return fill


@njit(cache=True)
def _under(p, xh, z, r, lo, cell, counts, periodic, period, indptr, grains):
    """Mask of the points ``p`` (M, 3: two horizontal, height) where the probe is stopped."""
    m = p.shape[0]
    res = np.zeros(m, np.bool_)
    for q in range(m):
        k = 0
        inside = True
        for a in range(2):
            u = int(np.floor((p[q, a] - lo[a]) / cell[a]))
            if periodic[a]:
                u %= counts[a]
            elif u < 0 or u >= counts[a]:
                inside = False
            k = k * counts[a] + u
        if not inside:
            continue
        for s in range(indptr[k], indptr[k + 1]):
            i = grains[s]
            if z[i] + r[i] <= p[q, 2]:
                continue
            d2 = 0.0
            for a in range(2):
                d = p[q, a] - xh[i, a]
                if periodic[a]:
                    d -= np.floor(d / period[a] + 0.5) * period[a]
                d2 += d * d
            if d2 < r[i] * r[i] and z[i] + np.sqrt(r[i] * r[i] - d2) > p[q, 2]:
                res[q] = True
                break
    return res


class Shadows:
    """The vertical shadows of the grains of a packing upright (see ``upright_packing``).

    Parameters
    ----------
    centres : ndarray, shape (N, D)
        Upright: the last axis is up (-down).
    radii : ndarray, shape (N,)
    box : ndarray, shape (D-1,) or None
        Periods of the horizontal axes (inf = open).
    probe : float, optional
        Radius of the probe grain (default: the mean radius).
    """

    def __init__(self, centres, radii, box=None, probe=None):
        x = np.asarray(centres, float)
        r = np.asarray(radii, float)
        r = r + (float(r.mean()) if probe is None else float(probe))  # stopping radii
        d = x.shape[1]
        xh = np.zeros((x.shape[0], 2))
        xh[:, : d - 1] = x[:, :-1]  # a 2D packing has one horizontal axis: pad with 0
        period = np.full(2, np.inf)
        if box is not None:
            period[: d - 1] = np.asarray(box, float)
        periodic = np.isfinite(period)
        side = float(r.mean())
        lo, cell, counts = np.zeros(2), np.ones(2), np.ones(2, np.int64)
        for a in range(d - 1):
            if periodic[a]:
                counts[a] = max(1, int(period[a] // side))
                cell[a] = period[a] / counts[a]
            else:
                lo[a] = float((xh[:, a] - r).min())
                counts[a] = int(((xh[:, a] + r).max() - lo[a]) // side) + 1
                cell[a] = side
        if d == 2:  # one thin cell across: no second axis (its width only delays closing)
            cell[1] = 1e-6 * side
            lo[1] = -0.5 * cell[1]
        if periodic.any():  # positions wrapped into the period
            xh[:, periodic] = np.mod(xh[:, periodic], period[periodic])
        order = np.argsort(-(x[:, -1] + r), kind="stable")
        dummy = np.zeros(1, np.int64)
        fill = _fill(xh, x[:, -1], r, order, lo, cell, counts, periodic, False, dummy, dummy)
        indptr = np.zeros(fill.size + 1, np.int64)
        np.cumsum(fill, out=indptr[1:])
        grains = np.empty(indptr[-1], np.int64)
        _fill(xh, x[:, -1], r, order, lo, cell, counts, periodic, True, indptr, grains)
        self._args = (xh, np.ascontiguousarray(x[:, -1]), r, lo, cell, counts, periodic,
                      np.where(periodic, period, 1.0), indptr, grains)
        self.dim = d

    def under(self, points):
        """Mask of the points (M, D) under the packing (see the module docstring)."""
        points = np.asarray(points, float)
        p = np.zeros((points.shape[0], 3))
        p[:, : self.dim - 1] = points[:, :-1]
        p[:, 2] = points[:, -1]
        return _under(p, *self._args)
