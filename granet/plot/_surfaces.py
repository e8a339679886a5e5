"""Layers as rough surfaces: height profiles and the persistence of roughness (paper Section 7)."""

import numpy as np

from .. import analysis
from .._errors import InputError
from ._common import axes

__all__ = ["roughness_profiles", "persistence"]


def roughness_profiles(profiles, ax=None, layers=None, max_layers=8, centred=False):
    """Height profiles h_α(x) of the layers, the rough surfaces of the paper's Fig. 4.

    Parameters
    ----------
    profiles : Layering or DataFrame
        A Layering, or :func:`granet.analysis.layer_profiles` output
        (columns ``layer``, ``x0``, ``height``; in 3D ``x1`` too, and the
        profile drawn is the mean over ``x1``).
    ax : matplotlib Axes, optional
    layers : sequence of int, optional
        Layers to draw; default ``max_layers`` evenly spread ones.
    centred : bool
        Subtract each layer's mean height (compare roughness, not depth).

    Returns
    -------
    Axes

    Examples
    --------
    >>> import matplotlib; matplotlib.use("Agg")
    >>> import pandas as pd, granet as gn
    >>> p = pd.DataFrame({"layer": [0, 0, 1, 1], "x0": [0.5, 1.5, 0.5, 1.5],
    ...                   "height": [3.0, 2.8, 2.0, 2.1]})
    >>> len(gn.plot.roughness_profiles(p).lines)
    2
    """
    df = profiles if hasattr(profiles, "columns") else analysis.layer_profiles(profiles)
    for c in ("layer", "x0", "height"):
        if c not in df:
            raise InputError(f"profiles need a {c!r} column (see granet.analysis.layer_profiles)")
    ax = axes(ax)
    present = np.unique(df["layer"].to_numpy())
    if layers is None:
        pick = np.unique(np.linspace(0, present.size - 1, min(max_layers, present.size)).round())
        layers = present[pick.astype(int)] if present.size else []
    import matplotlib as mpl

    cm = mpl.colormaps["viridis"]
    for k, a in enumerate(layers):
        d = df[df["layer"] == a]
        g = d.groupby("x0", sort=True)["height"].mean()
        h = g.to_numpy(float)
        if centred:
            h = h - h.mean()
        ax.plot(g.index.to_numpy(float), h, "-", lw=1.2, color=cm(k / max(len(layers) - 1, 1)),
                label=fr"$\alpha$ = {int(a)}")
    ax.set_xlabel("horizontal position")
    ax.set_ylabel("height − mean" if centred else "layer height")
    ax.legend(fontsize="x-small", ncol=2)
    return ax


def persistence(curves, ax=None, fit=True):
    r"""Correlation of the roughness of layers α and α + k against k, with its decay length.

    Parameters
    ----------
    curves : DataFrame or sequence of DataFrames
        :func:`granet.analysis.layer_persistence` output (columns ``k``,
        ``corr``, optional ``corr_se``; ``attrs["quantity"]`` and
        ``attrs["persistence_length"]`` are used for the label and the fit).
    ax : matplotlib Axes, optional
    fit : bool
        Draw :math:`e^{-k/\xi}` with the persistence length ξ.

    Returns
    -------
    Axes

    Examples
    --------
    >>> import matplotlib; matplotlib.use("Agg")
    >>> import numpy as np, pandas as pd, granet as gn
    >>> c = pd.DataFrame({"k": [1, 2, 3], "corr": np.exp(-np.arange(1, 4) / 2.0)})
    >>> c.attrs["persistence_length"] = 2.0
    >>> ax = gn.plot.persistence(c)
    >>> [ln.get_label() for ln in ax.lines if ln.get_label().startswith("$e")]
    ['$e^{-k/\\xi}$, $\\xi$ = 2.00']
    """
    if hasattr(curves, "columns"):
        curves = [curves]
    ax = axes(ax)
    for df in curves:
        k, c = df["k"].to_numpy(float), df["corr"].to_numpy(float)
        name = df.attrs.get("quantity", "roughness")
        se = df["corr_se"].to_numpy(float) if "corr_se" in df else None
        line = ax.errorbar(k, c, yerr=se, fmt="o", ms=4, capsize=2, label=name)
        xi = df.attrs.get("persistence_length", analysis.persistence_length(k, c))
        if fit and np.isfinite(xi) and xi > 0:
            kk = np.linspace(0, k.max(), 100)
            ax.plot(kk, np.exp(-kk / xi), "--", color=line[0].get_color(),
                    label=fr"$e^{{-k/\xi}}$, $\xi$ = {xi:.2f}")
    ax.axhline(0, color="0.6", lw=0.8)
    ax.set_xlabel("layer separation k")
    ax.set_ylabel(r"correlation of layers $\alpha$ and $\alpha+k$")
    ax.legend(fontsize="small")
    return ax
