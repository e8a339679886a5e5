"""The gravity frame of a packing, and where its floor is (private).

Every stage that needs "horizontal" and "up" goes through :func:`gravity_frame`:
a signed permutation of the axes (exact in floating point, an isometry)
that puts the axis closest to gravity last, pointing up. For the default
``down = -e_D`` it is the identity, so a tilted gravity keeps the ray grid
and horizontal coordinates of the untilted packing (docs/model.md); for image
coordinates (``down = (0, 1)``: y grows downward) it mirrors y, exactly.
"""

from types import SimpleNamespace

import numpy as np

from .._errors import InputError
from .._validate import number

__all__ = ["gravity_frame", "find_floor", "framed_packing", "upright_packing"]


def framed_packing(pk):
    """``pk`` itself when its gravity frame is the identity, else the same packing in its
    gravity frame (an exact isometry: signed permutation of the axes), floor flags kept."""
    fr = gravity_frame(pk)
    if fr.centres is pk.centres:
        return pk
    from ._packing import Packing

    return Packing(fr.centres, pk.radii, weights=pk.weights, ids=pk.ids, box=fr.box, down=fr.down,
                   on_floor=pk.on_floor)


def upright_packing(pk):
    """The packing turned so that ``down`` is exactly ``-e_D`` (an isometry), floor flags kept.

    A signed-axis ``down`` (or a periodic box, whose axes cannot turn) gives
    :func:`framed_packing`, exact. A tilted ``down`` of a packing without
    periodic axes is turned by a rotation that maps ``-down`` onto ``e_D``
    (a Householder reflection, composed with a mirror so that the determinant
    is +1; the reflection's vector has length at least sqrt(2), so it is
    accurate for any tilt): "up" is then ``-down`` itself, not the axis
    closest to it. In 2D that rotation is unique, so a packing rotated
    together with its ``down`` lands on the same coordinates (to round-off).
    """
    g = np.asarray(pk.down, float)
    periodic = pk.box is not None and bool(np.isfinite(pk.box).any())
    if np.count_nonzero(g) == 1 or periodic:
        return framed_packing(pk)
    from ._packing import Packing

    d = pk.dim
    w = -g / np.linalg.norm(g)  # up
    flip = w[-1] >= 0  # reflect up onto -e_D, then flip the vertical axis
    w[-1] += 1.0 if flip else -1.0
    q = np.eye(d) - 2.0 * np.outer(w, w) / (w @ w)  # the reflection (x -> q x)
    q[-1 if flip else 0] *= -1.0  # up -> +e_D; det +1
    down = np.zeros(d)
    down[-1] = -1.0
    return Packing(pk.centres @ q.T, pk.radii, weights=pk.weights, ids=pk.ids, down=down,
                   on_floor=pk.on_floor)


def gravity_frame(pk):
    """The packing seen in its gravity frame.

    Returns a namespace with ``centres`` (N, D), ``radii``, ``down`` (unit,
    with ``down[-1] < 0``), ``box`` (periods of the frame's horizontal
    axes or None), ``dim``, ``n``, ``axes`` (original axis of each frame
    axis) and ``signs`` (+1/-1 per frame axis): frame coordinate ``a`` is
    ``signs[a] * centres[:, axes[a]]``.

    Raises
    ------
    InputError
        When gravity points along a periodic axis.
    """
    d = pk.dim
    g = np.asarray(pk.down, float)
    mag = np.abs(g)
    k = d - 1 - int(np.argmax(mag[::-1]))  # the axis closest to gravity; ties go to the last
    axes = [a for a in range(d) if a != k] + [k]
    signs = np.ones(d)
    signs[-1] = -1.0 if g[k] > 0 else 1.0
    box = None if pk.box is None else np.r_[np.asarray(pk.box, float), np.inf]
    if box is not None and np.isfinite(box[k]):
        raise InputError(f"gravity down={g.round(6).tolist()} points along periodic axis {k}; "
                         "the vertical axis cannot be periodic")
    fbox = None if box is None else box[axes[:-1]]
    if k == d - 1 and signs[-1] == 1.0:
        x, gg = pk.centres, g
    else:
        x = pk.centres[:, axes] * signs
        gg = g[axes] * signs
    return SimpleNamespace(centres=np.ascontiguousarray(x), radii=pk.radii, down=gg, box=fbox,
                           dim=d, n=pk.n, axes=np.array(axes), signs=signs)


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
        delta = _overlap_scale(x, r, bottom, base, box)
        delta = min(delta, 0.25 * float(r.min()))
        on = bottom <= base + 1.5 * delta + floor_tol * r
        return on, base, (f"auto (bottoms within 1.5 x the overlap scale {delta:.3g} of the "
                           f"lowest, {int(on.sum())} grains)")
    try:
        base = number(floor, "floor")
    except (TypeError, ValueError):
        raise InputError(f"floor must be 'auto', 'lowest', a number or None, got {floor!r}") from None
    if not np.isfinite(base):
        raise InputError(f"floor height must be finite, got {floor!r}")
    return bottom <= base + floor_tol * r, base, f"height {base:g}"
