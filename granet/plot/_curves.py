"""Curves of the analyses: P(v) with its fits, n⁺/n⁻, c_α and σ_α per layer."""

import numpy as np

from .. import analysis
from .._errors import InputError
from ._common import axes, labelled

__all__ = ["weight_distribution", "n_plus_minus", "layer_scaling", "location"]


def _weights(weights):
    return np.asarray(getattr(weights, "weights", weights), float)


def weight_distribution(weights, layering=None, ax=None, bins=40, fits=("gamma", "exponential",
                        "stable"), n_supports=None, logy=True, label=None, color="k"):
    r"""P(v), v = w/⟨w⟩ of the layer, with the fitted laws.

    Parameters
    ----------
    weights : ndarray (N,) or Propagation
    layering : Layering or ndarray of int, optional
        Normalise per layer (unreached grains are left out); default one mean.
    ax : matplotlib Axes, optional
    bins : int
    fits : sequence of {"gamma", "exponential", "stable"}
        Laws fitted (:func:`granet.analysis.fit_gamma`,
        :func:`~granet.analysis.fit_exponential_tail` above v = 1,
        :func:`~granet.analysis.fit_stable`) and drawn over the histogram.
    n_supports : int, optional
        Also draw the q-model law Gamma(N, 1/N) for N supports
        (:func:`granet.analysis.qmodel_pdf`).
    logy : bool
        Logarithmic density axis (shows the tails).
    label, color
        Legend label (default ``"data (N=…)"``) and colour of the histogram
        markers, to overlay several distributions on one Axes.

    Returns
    -------
    Axes
        ``ax.fits`` holds the fitted parameters as a dict of one-row DataFrames.

    Examples
    --------
    >>> import matplotlib; matplotlib.use("Agg")
    >>> import numpy as np, granet as gn
    >>> w = np.random.default_rng(0).gamma(2.0, 0.5, 3000)
    >>> ax = gn.plot.weight_distribution(w, fits=("gamma",))
    >>> round(float(ax.fits["gamma"]["k"].iloc[0]), 1)
    2.0
    """
    from scipy import stats

    unknown = set(fits) - {"gamma", "exponential", "stable"}
    if unknown:
        raise InputError(f"unknown fits {sorted(unknown)}; use 'gamma', 'exponential', 'stable'")
    ax = axes(ax)
    v = analysis.normalised_weights(_weights(weights), layering)
    v = v[np.isfinite(v)]
    if v.size == 0:
        raise InputError("no finite normalised weights to plot")
    h = analysis.weight_histogram(v, bins=bins)
    nz = h["count"] > 0
    ax.plot(h["v"][nz], h["pdf"][nz], "o", ms=4, color=color,
            label=f"data (N={v.size})" if label is None else label)
    x = np.linspace(max(float(v.min()), 1e-3), float(v.max()), 300)
    fitted = {}
    if "gamma" in fits and (v > 0).sum() >= 10 and np.ptp(v) > 1e-9 * np.abs(v).max():
        g = analysis.fit_gamma(v, n_boot=0, n_gof=0)
        k = float(g["k"].iloc[0])
        fitted["gamma"] = g
        ax.plot(x, stats.gamma.pdf(x, a=k, scale=1 / k), "-", label=f"Gamma, k = {k:.2f}")
    if "exponential" in fits and (v > 1).sum() >= 5 and np.ptp(v) > 1e-9 * np.abs(v).max():
        e = analysis.fit_exponential_tail(v, v_min=1.0, n_boot=0, n_gof=0)
        v0 = float(e["decay"].iloc[0])
        frac = (v > 1).mean()
        xt = x[x > 1]
        ax.plot(xt, frac / v0 * np.exp(-(xt - 1) / v0), "--",
                label=fr"exp. tail, $v_0$ = {v0:.2f}")
        fitted["exponential"] = e
    if "stable" in fits and v.size >= 10 and np.ptp(v) > 1e-9 * np.abs(v).max():
        s = analysis.fit_stable(v, n_boot=0, n_gof=0)
        a, b, c, d = (float(s[k].iloc[0]) for k in ("gamma", "beta", "scale", "loc"))
        fitted["stable"] = s
        xs = np.linspace(x[0], x[-1], 80)
        pdf = stats.levy_stable.pdf(xs, a, b, loc=d, scale=c)
        ax.plot(xs, pdf, ":", lw=2, label=fr"Lévy-stable, $\gamma$ = {a:.2f}, $\beta$ = {b:.2f}")
    if n_supports is not None:
        ax.plot(x, analysis.qmodel_pdf(x, n_supports), "-.", color="0.4",
                label=f"q-model, N = {n_supports}")
    if logy:
        ax.set_yscale("log")
        ax.set_ylim(bottom=0.5 * float(h["pdf"][nz].min()))
    labelled(ax, r"$v = w / \langle w \rangle_\alpha$", "P(v)", fontsize="small")
    ax.fits = fitted
    return ax


def _table(obj, weights=None):
    if hasattr(obj, "table"):
        return obj.table(weights)
    return obj


def n_plus_minus(layering, ax=None):
    r"""Mean n⁺ and n⁻ of the elements of each layer α (focalisation where n⁻_α > n⁺_{α-1}).

    Parameters
    ----------
    layering : Layering or DataFrame
        A Layering or its :meth:`~granet.Layering.table` (columns ``layer``,
        ``n_plus_mean``, ``n_minus_mean``, ``n_plus_var``, ``n_minus_var``).
    ax : matplotlib Axes, optional

    Returns
    -------
    Axes

    Examples
    --------
    >>> import matplotlib; matplotlib.use("Agg")
    >>> import pandas as pd, granet as gn
    >>> t = pd.DataFrame({"layer": [0, 1], "n_plus_mean": [2.0, 0.0], "n_minus_mean": [0.0, 2.0],
    ...                   "n_plus_var": [0.0, 0.0], "n_minus_var": [0.0, 0.0]})
    >>> len(gn.plot.n_plus_minus(t).lines)
    2
    """
    t = _table(layering)
    ax = axes(ax)
    a = t["layer"].to_numpy()
    for col, lab, mk in (("n_plus", r"$\langle n^+\rangle_\alpha$", "v"),
                         ("n_minus", r"$\langle n^-\rangle_\alpha$", "^")):
        m = t[col + "_mean"].to_numpy(float)
        ax.plot(a, m, mk + "-", ms=4, label=lab)
        if col + "_var" in t:
            sd = np.sqrt(np.maximum(t[col + "_var"].to_numpy(float), 0))
            ax.fill_between(a, m - sd, m + sd, alpha=0.15)
    return labelled(ax, r"layer $\alpha$", "elements linked per element")


def layer_scaling(layering, ax=None, gamma=1.0):
    r"""The coefficients :math:`c_\alpha` and :math:`\sigma_\alpha` of the recursive solution per layer.

    :math:`c_\alpha = \prod_{\nu\le\alpha} n^+_{\nu-1}/n^-_\nu` (location) and
    :math:`\sigma_\alpha = \prod_{\nu\le\alpha} n^-_\nu (n^+_{\nu-1})^{-\gamma}`
    (stable scale), on a logarithmic axis.

    Parameters
    ----------
    layering : Layering or DataFrame
        A Layering (its table is computed with ``gamma``) or a table with
        columns ``layer``, ``c``, ``sigma``.
    ax : matplotlib Axes, optional
    gamma : float
        Stable exponent used for σ_α when a Layering is given.

    Returns
    -------
    Axes

    Examples
    --------
    >>> import matplotlib; matplotlib.use("Agg")
    >>> import pandas as pd, granet as gn
    >>> t = pd.DataFrame({"layer": [0, 1, 2], "c": [1.0, 0.5, 0.25], "sigma": [1.0, 2.0, 4.0]})
    >>> gn.plot.layer_scaling(t).get_yscale()
    'log'
    """
    t = layering.table(gamma=gamma) if hasattr(layering, "table") else layering
    ax = axes(ax)
    a = t["layer"].to_numpy()
    for col, lab, mk in (("c", r"$c_\alpha$", "o"), ("sigma", r"$\sigma_\alpha$", "s")):
        y = t[col].to_numpy(float)
        ok = np.isfinite(y) & (y > 0)
        ax.plot(a[ok], y[ok], mk + "-", ms=4, label=lab)
    ax.set_yscale("log")
    return labelled(ax, r"layer $\alpha$")


def location(layering, weights=None, ax=None):
    r"""Measured mean element weight per layer against the recursive solution's location.

    The location :math:`\sum_{\lambda\le\alpha} c_\lambda w^0_\lambda / c_\alpha`
    (paper Eq. 17-19 with uniform sharing) equals the mean element weight
    ⟨W⟩_α by weight conservation whenever no weight leaves the layers above
    α: a check of the bookkeeping, not a test of the paper
    (:func:`granet.analysis.conservation_check`).

    Parameters
    ----------
    layering : Layering or DataFrame
        A Layering (with ``weights``) or a :meth:`~granet.Layering.table`
        computed with weights (columns ``layer``, ``location``, ``W_mean``,
        optional ``W_std``).
    weights : Propagation or ndarray, optional
        Needed with a Layering.
    ax : matplotlib Axes, optional

    Returns
    -------
    Axes

    Examples
    --------
    >>> import matplotlib; matplotlib.use("Agg")
    >>> import pandas as pd, granet as gn
    >>> t = pd.DataFrame({"layer": [0, 1], "location": [1.0, 2.5], "W_mean": [1.0, 2.5]})
    >>> [ln.get_label() for ln in gn.plot.location(t).lines]
    ['measured ⟨W⟩', 'location formula (= ⟨W⟩ by conservation)']
    """
    if hasattr(layering, "table"):
        if weights is None:
            raise InputError("location() of a Layering needs the weights (a Propagation)")
        t = layering.table(weights)
    else:
        t = layering
    for c in ("layer", "location", "W_mean"):
        if c not in t:
            raise InputError(f"the layer table needs a {c!r} column (compute it with weights)")
    ax = axes(ax)
    a = t["layer"].to_numpy()
    W = t["W_mean"].to_numpy(float)
    line, = ax.plot(a, W, "o", ms=4, label="measured ⟨W⟩")
    if "W_std" in t:
        sd = t["W_std"].to_numpy(float)
        ax.fill_between(a, W - sd, W + sd, alpha=0.15, color=line.get_color())
    ax.plot(a, t["location"].to_numpy(float), "-", color="C3",
            label="location formula (= ⟨W⟩ by conservation)")
    return labelled(ax, r"layer $\alpha$", "element weight W")
