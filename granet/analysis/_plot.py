"""Plot helpers: each takes ``ax=None`` (a new figure) and returns the Axes."""

import numpy as np

from .._errors import InputError
from ._chains import _threshold
from ._distributions import qmodel_pdf, weight_histogram

__all__ = ["plot_weight_distribution", "plot_layer_profiles", "plot_force_network"]


def _axes(ax):
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots()
    return ax


def plot_weight_distribution(weights, layer=None, bins=40, n_supports=None, log=True, ax=None):
    """Pooled P(v), v = w / layer mean, with the q-model Gamma(N, 1/N) law for reference.

    Examples
    --------
    >>> import numpy as np
    >>> ax = plot_weight_distribution(np.random.default_rng(0).gamma(2, 1, 500), n_supports=2)
    >>> ax.get_xlabel()
    '$v = w / \\\\langle w \\\\rangle$'
    """
    ax = _axes(ax)
    h = weight_histogram(weights, layer, bins=bins)
    ax.plot(h.v, h.pdf, "o", ms=3, label="granet")
    if n_supports is not None:
        v = np.linspace(max(h.v.min(), 1e-3), h.v_hi.max(), 200)
        ax.plot(v, qmodel_pdf(v, n_supports), "-", label=f"Gamma({n_supports}, 1/{n_supports})")
        ax.legend()
    if log:
        ax.set_yscale("log")
    ax.set_xlabel(r"$v = w / \langle w \rangle$")
    ax.set_ylabel("P(v)")
    return ax


def plot_layer_profiles(lay, every=1, ax=None, bin_width=None):
    """Height profile h(x) of every ``every``-th layer (2D packings)."""
    from ._roughness import layer_profiles

    if lay.transmission.packing is None or lay.transmission.packing.dim != 2:
        raise InputError("plot_layer_profiles draws 2D packings; use layer_profiles() in 3D")
    ax = _axes(ax)
    prof = layer_profiles(lay, bin_width)
    for a, grp in prof.groupby("layer"):
        if a % every == 0:
            ax.plot(grp.x0, grp.height, "-", lw=0.8)
    ax.set_xlabel("x")
    ax.set_ylabel("layer height")
    return ax


def plot_force_network(result, threshold="mean", ax=None, max_width=4.0):
    """Transmissions of a 2D packing as segments, width ∝ force, strong ones dark."""
    from matplotlib.collections import LineCollection

    T = result.transmission
    pk = T.packing
    if pk is None or pk.dim != 2:
        raise InputError("plot_force_network draws 2D packings")
    ax = _axes(ax)
    f = np.asarray(result.forces, float)
    s, d = np.asarray(T.senders), np.asarray(T.supporters)
    p0 = pk.centres[s]
    p1 = p0 + pk.displacement(s, d)
    strong = f > _threshold(f, threshold)
    w = max_width * f / f.max() if f.size and f.max() > 0 else np.ones(f.size)
    segs = np.stack([p0, p1], axis=1)
    ax.add_collection(LineCollection(segs[~strong], linewidths=w[~strong], colors="0.75"))
    ax.add_collection(LineCollection(segs[strong], linewidths=w[strong], colors="k"))
    ax.autoscale()
    ax.set_aspect("equal")
    return ax
