"""Time series of an analysed sequence of frames, and the survival of contact lifetimes."""

import numpy as np

from .._errors import InputError
from ._common import axes, labelled

__all__ = ["frame_series", "lifetime_survival"]

#: Columns :func:`frame_series` draws by default (those present), with their labels.
SERIES = {"mean_coordination": "mean coordination z", "rattler_fraction": "rattler fraction",
          "strong_stress_fraction": "stress share of the strong network",
          "broken_fraction": "broken fraction", "strong_persistence": "strong-network persistence"}


def _x(frames):
    lab = frames["frame"].to_numpy()
    if lab.dtype.kind in "iuf":
        return lab.astype(float), "frame"
    return np.arange(len(frames), dtype=float), "frame (position)"


def frame_series(frames, columns=None, ax=None, normalise=False):
    """Per-frame columns of an analysed sequence against the frame label.

    Parameters
    ----------
    frames : DataFrame
        One row per frame with a ``frame`` column (``frames.csv`` of ``granet analyze
        --frames``, :attr:`granet.frames.Tracking.frames`). The x axis is the label when the
        labels are numbers (timesteps), else the frame's position.
    columns : list of str, optional
        Default: those of :data:`SERIES` the table has with a finite value.
    ax : matplotlib Axes, optional
    normalise : bool
        Divide each column by its mean absolute value (to share one axis).

    Returns
    -------
    Axes

    Examples
    --------
    >>> import matplotlib; matplotlib.use("Agg")
    >>> import pandas as pd, granet as gn
    >>> f = pd.DataFrame({"frame": [0, 100, 200], "mean_coordination": [4.0, 3.9, 3.7]})
    >>> [line.get_label() for line in gn.plot.frame_series(f).get_lines()]
    ['mean coordination z']
    """
    if "frame" not in frames.columns:
        raise InputError("frame_series needs a table with a 'frame' column (one row per frame)")
    if columns is None:
        columns = [c for c in SERIES if c in frames.columns
                   and np.isfinite(frames[c].to_numpy(float, na_value=np.nan)).any()]
    missing = [c for c in columns if c not in frames.columns]
    if missing:
        raise InputError(f"frame_series: no column(s) {missing}; the table has {list(frames.columns)}")
    ax = axes(ax)
    x, xlabel = _x(frames)
    for c in columns:
        y = frames[c].to_numpy(float, na_value=np.nan)
        if normalise:
            fin = np.abs(y[np.isfinite(y)])
            scale = fin.mean() if fin.size and fin.mean() > 0 else 1.0
            y = y / scale
        ax.plot(x, y, marker=".", label=SERIES.get(c, c))
    return labelled(ax, xlabel, "value / its mean" if normalise else None, fontsize="small")


def lifetime_survival(survival, ax=None, unit="frames"):
    """The Kaplan–Meier survival function of contact lifetimes, as a step curve.

    Parameters
    ----------
    survival : DataFrame
        ``lifetime`` and ``survival`` columns (:meth:`granet.frames.Tracking.survival`,
        ``contact_survival.csv``).
    ax : matplotlib Axes, optional
    unit : str
        Label of the lifetime axis.

    Returns
    -------
    Axes

    Examples
    --------
    >>> import matplotlib; matplotlib.use("Agg")
    >>> import pandas as pd, granet as gn
    >>> s = pd.DataFrame({"lifetime": [1, 2, 5], "survival": [0.5, 0.25, 0.0]})
    >>> gn.plot.lifetime_survival(s).get_ylabel()
    'S(ℓ): fraction lasting more than ℓ'
    """
    miss = [c for c in ("lifetime", "survival") if c not in survival.columns]
    if miss:
        raise InputError(f"lifetime_survival needs the column(s) {miss} (Tracking.survival())")
    ax = axes(ax)
    x = np.r_[0.0, survival["lifetime"].to_numpy(float)]
    y = np.r_[1.0, survival["survival"].to_numpy(float)]
    ax.step(x, y, where="post", label="Kaplan–Meier")
    positive = y > 0
    if positive.sum() > 2:
        ax.set_yscale("log")
    return labelled(ax, f"lifetime ℓ ({unit})", "S(ℓ): fraction lasting more than ℓ",
                    fontsize="small")
