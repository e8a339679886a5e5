"""The gravity frame of a packing (private; where its floor is: :mod:`._floor`).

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
from ._packing import Packing

__all__ = ["gravity_frame", "framed_packing", "upright_packing"]


def framed_packing(pk):
    """``pk`` itself when its gravity frame is the identity, else the same packing in its
    gravity frame (an exact isometry: signed permutation of the axes), floor flags kept."""
    fr = gravity_frame(pk)
    if fr.centres is pk.centres:
        return pk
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
