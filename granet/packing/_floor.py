"""Where the floor of a packing is: the grains resting on its base (private).

The base is a plane perpendicular to gravity; :func:`find_floor` turns the
``floor`` argument of :class:`~granet.Packing` into floor flags.
"""

import numpy as np

from .._errors import InputError
from .._validate import number

__all__ = ["find_floor"]


def _overlap_scale(x, r, bottom, base, box):
    """The largest overlap between touching grains near the base: the scale by which
    DEM grains (and image measurements) sink into a wall."""
    from scipy.spatial import cKDTree

    near = np.flatnonzero(bottom <= base + 2.0 * float(r.max()))
    if near.size < 2:
        return 0.0
    pts = x[near]
    if box is not None and np.any(np.isfinite(box)):
        # periodic horizontal axes: a KD-tree box; open axes get a period no pair can span
        span = np.ptp(pts, axis=0) + 4.0 * float(r.max()) + 1.0
        lo = pts.min(axis=0)
        size = np.where(np.r_[np.isfinite(box), False], np.r_[box, 0.0], span * 3.0)
        pts = np.where(np.r_[np.isfinite(box), False], np.mod(pts, size), pts - lo)
        tree = cKDTree(pts, boxsize=size)
    else:
        tree = cKDTree(pts)
    pairs = tree.query_pairs(2.0 * float(r[near].max()), output_type="ndarray")
    if pairs.size == 0:
        return 0.0
    a, b = near[pairs[:, 0]], near[pairs[:, 1]]
    dvec = tree.data[pairs[:, 1]] - tree.data[pairs[:, 0]]
    if box is not None and np.any(np.isfinite(box)):
        per = np.r_[np.isfinite(box), False]
        dvec[:, per] -= size[per] * np.round(dvec[:, per] / size[per])
    ov = r[a] + r[b] - np.linalg.norm(dvec, axis=1)
    ov = ov[ov > 0]
    return float(ov.max()) if ov.size else 0.0


#: A break between the floor's bottoms and the next ones up: at least this fraction of the median
#: radius (and twice the spread of the bottoms below it).
BREAK = 0.05


def _first_break(h, r_med, cap):
    """The spread of the lowest bottoms when a break separates them from the next ones up.

    ``h``: bottoms above the lowest. Sorted, the first gap ``h[k+1] - h[k]``
    of at least ``BREAK * r_med`` and at least ``2 h[k]`` (after the highest
    bottom, the gap is infinite) ends the floor, if ``h[k] <= cap``; else None.
    Grains on a flat floor sink into it by different amounts (DEM, image
    noise), but the next grains up rest on them, about a radius higher:
    whatever the overlap scale, the floor ends at that break.
    """
    hs = np.sort(h)
    gap = np.r_[np.diff(hs), np.inf]
    ok = (gap >= BREAK * r_med) & (gap >= 2.0 * hs)
    k = int(np.argmax(ok))           # ok[-1] is True: the gap after the highest bottom
    return float(hs[k]) if hs[k] <= cap else None


def find_floor(x, r, down, box, floor, floor_tol):
    """Floor flags, the base height (along -down) and a description of the policy.

    ``floor``: "auto", "lowest", a number (height of the base along -down) or None.
    The base is a plane perpendicular to ``down``.
    """
    n = x.shape[0]
    if floor is None or n == 0:
        return np.zeros(n, dtype=bool), None, "none"
    bottom = -(x @ down) - r
    if isinstance(floor, str):
        if floor not in ("auto", "lowest"):
            raise InputError(f"floor must be 'auto', 'lowest', a number or None, got {floor!r}")
        base = float(bottom.min())
        if floor == "lowest":
            return bottom <= base + floor_tol * r, base, f"lowest (within {floor_tol:g} r of the lowest bottom)"
        cap = 0.25 * float(r.min())
        delta = min(_overlap_scale(x, r, bottom, base, box), cap)
        on = bottom <= base + 1.5 * delta + floor_tol * r
        top = _first_break(bottom - base, float(np.median(r)), cap)
        how = f"bottoms within 1.5 x the overlap scale {delta:.3g} of the lowest"
        below = None if top is None else bottom <= base + top + floor_tol * r
        if below is not None and below.sum() > on.sum():  # nested sets: the larger one
            on = below
            how = f"bottoms within {top:.3g} of the lowest, then a gap (the break above a flat floor)"
        return on, base, f"auto ({how}, {int(on.sum())} grains)"
    try:
        base = number(floor, "floor")
    except (TypeError, ValueError):
        raise InputError(f"floor must be 'auto', 'lowest', a number or None, got {floor!r}") from None
    if not np.isfinite(base):
        raise InputError(f"floor height must be finite, got {floor!r}")
    return bottom <= base + floor_tol * r, base, f"height {base:g}"
