"""Layers as rough surfaces: height profiles and the persistence of roughness (paper Section 7)."""

import numpy as np

from .. import analysis
from .._errors import InputError
from ._common import axes, labelled

__all__ = ["roughness_profiles", "persistence", "fragility"]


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
    return labelled(ax, "horizontal position", "height − mean" if centred else "layer height",
                    fontsize="x-small", ncol=2)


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
        Draw :math:`e^{-k/\xi}` with the persistence length ξ, over the
        fitted range k ≤ ``attrs["fit_k_max"]`` only.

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
        kmax = df.attrs.get("fit_k_max", k.max())   # the fitted range only: no extrapolation
        if fit and np.isfinite(xi) and xi > 0 and kmax >= 1:
            kk = np.linspace(0, kmax, 100)
            ax.plot(kk, np.exp(-kk / xi), "--", color=line[0].get_color(),
                    label=fr"$e^{{-k/\xi}}$, $\xi$ = {xi:.2f}")
    ax.axhline(0, color="0.6", lw=0.8)
    return labelled(ax, "layer separation k", r"correlation of layers $\alpha$ and $\alpha+k$",
                    fontsize="small")


def fragility(response, ax=None):
    """Fragility response (paper Section 8): what a perturbation changes, near and far.

    Parameters
    ----------
    response : DataFrame
        Either :func:`granet.analysis.fragility_profile` output (columns
        ``distance_lo``, ``distance_hi``, ``layer_change``, ``weight_change``),
        drawn against the distance from the perturbation, or the summary of
        :func:`granet.analysis.fragility_experiment` (columns ``measure``,
        ``mean``, ``ci_lo``, ``ci_hi``), drawn as bars with their intervals.
    ax : matplotlib Axes, optional

    Returns
    -------
    Axes

    Examples
    --------
    >>> import matplotlib; matplotlib.use("Agg")
    >>> import pandas as pd, granet as gn
    >>> p = pd.DataFrame({"distance_lo": [0.0, 2.0], "distance_hi": [2.0, 4.0],
    ...                   "layer_change": [0.5, 0.1], "weight_change": [0.3, 0.05]})
    >>> ax = gn.plot.fragility(p)
    >>> ax.lines[0].get_xdata().tolist()
    [1.0, 3.0]
    """
    ax = axes(ax)
    if "measure" in response:
        m = response["mean"].to_numpy(float)
        lo = m - response["ci_lo"].to_numpy(float)
        hi = response["ci_hi"].to_numpy(float) - m
        x = np.arange(len(m))
        ax.bar(x, m, yerr=np.nan_to_num(np.vstack([lo, hi])), capsize=4, color="0.6")
        ax.set_xticks(x, response["measure"].tolist())
        ax.set_ylabel("mean over seeds")
        return ax
    for c in ("distance_lo", "distance_hi", "layer_change", "weight_change"):
        if c not in response:
            raise InputError(f"a fragility profile needs a {c!r} column "
                             "(see granet.analysis.fragility_profile)")
    d = 0.5 * (response["distance_lo"].to_numpy(float) + response["distance_hi"].to_numpy(float))
    ax.plot(d, response["layer_change"].to_numpy(float), "o-", ms=4,
            label="grains that change layer")
    ax.plot(d, response["weight_change"].to_numpy(float), "s-", ms=4,
            label=r"relative weight change $\langle|\Delta w|\rangle / \langle w\rangle$")
    ax.set_ylim(bottom=0)
    return labelled(ax, "distance from the perturbation", "fraction", fontsize="small")
