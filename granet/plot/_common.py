"""Shared helpers of the plot functions: axes, the 2D view of a packing, edge segments."""

import numpy as np

from .._errors import InputError
from ..packing._frame import framed_packing

__all__ = ["axes", "labelled", "view", "segments"]


def axes(ax=None, **subplot_kw):
    """The Axes to draw on: ``ax``, or a new figure's single Axes."""
    if ax is not None:
        return ax
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=subplot_kw.pop("figsize", (6.4, 4.8)))
    return fig.add_subplot(1, 1, 1, **subplot_kw)


def labelled(ax, x, y=None, **legend):
    """Label the x axis (and the y axis unless ``y`` is None) and draw the legend with the
    keywords ``legend``; returns ``ax``."""
    ax.set_xlabel(x)
    if y is not None:
        ax.set_ylabel(y)
    ax.legend(**legend)
    return ax


def view(pk, mode="slice", axis=0, position=None):
    """The 2D picture of a packing: which grains are drawn, where, and how big.

    Pictures are drawn in the gravity frame, "up" (against ``down``) up on
    the screen: image coordinates (``down=(0, 1)``) appear upright; call
    ``ax.invert_yaxis()`` on a 2D picture of such data to see it as in
    the image. A 2D packing is otherwise drawn as it is. A 3D packing is shown in the vertical plane
    spanned by horizontal axis ``axis`` and the vertical axis:

    - ``"slice"``: the grains cut by the plane through ``position`` (default the
      middle of the other horizontal axis), drawn as their cross-sections;
    - ``"projection"``: every grain, projected with its full radius.

    Returns
    -------
    shown : ndarray of int
        Indices of the grains drawn.
    xy : ndarray, shape (n_shown, 2)
        Their drawn centres (horizontal, vertical).
    r : ndarray, shape (n_shown,)
        Their drawn radii.
    """
    pk = framed_packing(pk)
    x, r = np.asarray(pk.centres), np.asarray(pk.radii)
    if pk.dim == 2:
        return np.arange(pk.n), x, r
    if axis not in (0, 1):
        raise InputError(f"axis must be 0 or 1 (a horizontal axis), got {axis!r}")
    other = 1 - axis
    xy = x[:, [axis, 2]]
    if mode == "projection":
        return np.arange(pk.n), xy, r
    if mode != "slice":
        raise InputError(f"mode must be 'slice' or 'projection', got {mode!r}")
    c = x[:, other]
    if position is None:
        period = None if pk.box is None else pk.box[other]
        position = (0.5 * period if period is not None and np.isfinite(period)
                    else 0.5 * (c.min() + c.max()))
    d = c - float(position)
    if pk.box is not None and np.isfinite(pk.box[other]):
        L = pk.box[other]
        d -= L * np.round(d / L)
    cut = np.abs(d) < r
    shown = np.flatnonzero(cut)
    return shown, xy[shown], np.sqrt(r[shown] ** 2 - d[shown] ** 2)


def segments(pk, a, b, shown=None, axis=0):
    """Segments (k, 2, 2) from grain ``a`` to grain ``b`` in the drawn plane.

    The end point is ``x_a`` plus the minimum-image displacement, so a bond
    across a periodic side is drawn as a short stub leaving the picture,
    not as a line across the whole packing. With ``shown`` (from
    :func:`view`) only bonds between two drawn grains are kept; the second
    return value is the mask of kept bonds.
    """
    pk = framed_packing(pk)
    a, b = np.asarray(a, np.int64), np.asarray(b, np.int64)
    keep = np.ones(a.size, bool)
    if shown is not None and pk.dim == 3:
        drawn = np.zeros(pk.n, bool)
        drawn[shown] = True
        keep = drawn[a] & drawn[b]
    a, b = a[keep], b[keep]
    cols = [0, 1] if pk.dim == 2 else [axis, 2]
    p = np.asarray(pk.centres)[a][:, cols]
    q = p + pk.displacement(a, b)[:, cols]
    return np.stack([p, q], axis=1), keep
