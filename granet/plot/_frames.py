"""Curves of a tracked sequence of frames: contacts made, broken and kept per frame."""

import numpy as np

from ._common import axes, labelled

__all__ = ["tracking"]


def tracking(tr, ax=None):
    """Contacts kept, made and broken per frame of a :class:`granet.frames.Tracking`, the frames
    marked as rearrangements shaded.

    The x axis is the frame label when the labels are numbers (timesteps), else the frame's
    position in the sequence.

    Parameters
    ----------
    tr : Tracking
        From :func:`granet.frames.track`.
    ax : matplotlib Axes, optional

    Returns
    -------
    Axes

    Examples
    --------
    >>> import matplotlib; matplotlib.use("Agg")
    >>> import granet as gn
    >>> pk = gn.Packing([[0.0, 0.0], [2.0, 0.0], [4.0, 0.0]], 1.0)
    >>> K = [gn.Contacts(3, p, packing=pk) for p in ([[0, 1]], [[1, 2]], [[0, 1], [1, 2]])]
    >>> tr = gn.frames.track([(t, pk, k, None) for t, k in enumerate(K)], rearrangement_k=None)
    >>> ax = gn.plot.tracking(tr)
    >>> [line.get_label() for line in ax.get_lines()]
    ['kept', 'made', 'broken']
    """
    ax = axes(ax)
    f = tr.frames
    lab = f["frame"].to_numpy()
    x = lab.astype(float) if lab.dtype.kind in "iuf" else np.arange(len(f), dtype=float)
    for col, name, colour in (("contacts_kept", "kept", "0.3"), ("contacts_made", "made", "C0"),
                              ("contacts_broken", "broken", "C3")):
        ax.plot(x, f[col].to_numpy(), marker=".", color=colour, label=name)
    step = float(np.median(np.diff(x))) if x.size > 1 else 1.0
    for xr in x[f["rearrangement"].to_numpy(bool)]:
        ax.axvspan(xr - step / 2, xr + step / 2, color="C1", alpha=0.25, lw=0)
    return labelled(ax, "frame" if lab.dtype.kind in "iuf" else "frame (position)", "contacts",
                    fontsize="small")
