"""Which wall a photoelastic edge flag denotes, read from the geometry of the flagged grains.

PeGS-style positions tables flag grains touching the cell boundary (``edge``
= -2 … 2, undocumented upstream). In a rectangular cell the flags of one
sign pair mark opposite straight walls; in an annular (Couette) cell they
mark the inner and outer rings. granet does not assume which: each non-zero
flag's grains are compared with every candidate wall of both cell shapes
(granet's own rule, below) and the shape whose walls the groups touch best
is taken.

Rule. Let :math:`r_k` be the radii and :math:`\\bar r` their mean. For a
rectangle the candidate walls are the extreme lines ``x - r = min``, ``x + r
= max``, ``y - r = min``, ``y + r = max`` over all grains; for an annulus
(centre fitted by least squares to the flagged centres) the rings
``rho - r = min`` (inner) and ``rho + r = max`` (outer), rho the distance
to the centre. A group's misfit to a wall is the mean distance of its
grains' touching points from it, in units of :math:`\\bar r`; each flag goes
to its best wall, and the shape with the smaller largest misfit wins. A
shape whose best misfit exceeds 1 (a grain radius) fits nowhere: granet
then asks for ``cell=``.
"""

import numpy as np

from ..._errors import InputError

__all__ = ["edge_walls", "RECTANGLE_WALLS", "ANNULUS_WALLS"]

RECTANGLE_WALLS = ("xmin", "xmax", "ymin", "ymax")
ANNULUS_WALLS = ("inner", "outer")
_MAX_MISFIT = 1.0


def _circle_centre(x, y):
    """Least-squares (Kasa) circle centre of points (vectorised)."""
    a = np.column_stack([2 * x, 2 * y, np.ones_like(x)])
    sol, *_ = np.linalg.lstsq(a, x * x + y * y, rcond=None)
    return sol[:2]


def _assign(groups, touch, walls, rbar):
    """Best wall per flag and the misfits ``{flag: misfit}``; touch[w] = (values, target)."""
    names, misfit = {}, {}
    for flag, idx in groups.items():
        scores = {w: np.mean(np.abs(touch[w][0][idx] - touch[w][1])) / rbar for w in walls}
        best = min(scores, key=scores.get)
        names[flag], misfit[flag] = best, scores[best]
    return names, misfit


def edge_walls(x, y, r, edge, cell="auto"):
    """``({flag: wall name}, shape)`` for the non-zero edge flags of a positions table.

    Parameters
    ----------
    x, y, r, edge : array_like
        Centres, radii and edge flags of the grains.
    cell : {"auto", "rectangle", "annulus"} or dict
        ``"auto"`` (default) decides from the geometry (module notes);
        ``"rectangle"`` names the flags ``xmin/xmax/ymin/ymax`` and
        ``"annulus"`` ``inner/outer``, each flag after the wall its grains
        touch; a dict ``{flag: name}`` is taken as given.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0, 2 * np.pi, 24, endpoint=False)
    >>> x = np.r_[10 * np.cos(t), 20 * np.cos(t)]; y = np.r_[10 * np.sin(t), 20 * np.sin(t)]
    >>> edge_walls(x, y, np.ones(48), np.r_[np.ones(24), -np.ones(24)])
    ({-1: 'outer', 1: 'inner'}, 'annulus')
    """
    x, y, r = (np.asarray(v, dtype=np.float64) for v in (x, y, r))
    edge = np.asarray(edge).astype(np.int64)
    flags = [int(f) for f in np.unique(edge) if f != 0]
    if isinstance(cell, dict):
        missing = sorted(set(flags) - set(int(k) for k in cell))
        if missing:
            raise InputError(f"cell= names flags {sorted(cell)}, but the grains also carry {missing}")
        return {int(k): str(v) for k, v in cell.items()}, "given"
    if cell not in ("auto", "rectangle", "annulus"):
        raise InputError(f"cell must be 'auto', 'rectangle', 'annulus' or a {{flag: wall}} dict, got {cell!r}")
    if not flags:
        return {}, "none"
    groups = {f: np.flatnonzero(edge == f) for f in flags}
    rbar = float(np.mean(r))
    fits = {}
    if cell in ("auto", "rectangle"):
        touch = {"xmin": (x - r, np.min(x - r)), "xmax": (x + r, np.max(x + r)),
                 "ymin": (y - r, np.min(y - r)), "ymax": (y + r, np.max(y + r))}
        fits["rectangle"] = _assign(groups, touch, RECTANGLE_WALLS, rbar)
    if cell in ("auto", "annulus"):
        on = edge != 0
        cx, cy = _circle_centre(x[on], y[on]) if on.sum() >= 3 else (np.mean(x), np.mean(y))
        rho = np.hypot(x - cx, y - cy)
        touch = {"inner": (rho - r, np.min(rho - r)), "outer": (rho + r, np.max(rho + r))}
        fits["annulus"] = _assign(groups, touch, ANNULUS_WALLS, rbar)
    worst = {shape: max(m.values()) for shape, (_, m) in fits.items()}
    shape = min(worst, key=worst.get)
    names = fits[shape][0]
    if worst[shape] > _MAX_MISFIT:
        raise InputError(f"the edge-flagged grains touch no {' or '.join(fits)} wall (misfit "
                         f"{worst[shape]:.2g} grain radii); pass cell={{flag: wall name}}")
    taken = list(names.values())
    dup = sorted({w for w in taken if taken.count(w) > 1})
    if dup:
        raise InputError(f"edge flags {sorted(f for f in names if names[f] in dup)} all touch the {dup[0]} "
                         f"wall of a {shape} cell; pass cell={{flag: wall name}}")
    return names, shape
