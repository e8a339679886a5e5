"""Weight distributions P(w) per layer: normalisation, histograms, tail and stable fits,
the q-model reference law, and load concentration (Lorenz curve, participation).

Provenance: the q-model law is Coppersmith et al., PRE 53, 4673 (1996); the
stable law is the paper's Eq. (17); the exponential tail, Gamma fit, Lorenz
curve, Gini coefficient and participation number are standard statistics
(the participation number of force networks: Radjai et al., PRL 77, 274
(1996)). Every fit reports its goodness of fit (:mod:`granet.analysis._gof`).
"""

import numpy as np
import pandas as pd
from scipy import stats
from scipy.special import digamma, polygamma

from .._errors import InputError
from .._sorting import groups as layer_groups
from .._validate import as_float_array, as_index_array, rng
from ._gof import TAIL_P, _hill, _qname, empty_gof, gof_columns, tail_verdict
from ._stable import _COLUMNS as _STABLE_COLUMNS
from ._stable import MIN_STABLE, _degenerate, _fit_note, fit_stable
from ._stable_batch import fit_many

__all__ = ["normalised_weights", "weight_histogram", "fit_exponential_tail", "qmodel_pdf",
           "fit_gamma", "fit_layers", "lorenz_curve", "load_concentration"]


def _weights_layers(weights, layer):
    w = as_float_array(weights, "weights").ravel()
    if layer is None:
        return w, np.zeros(w.size, np.int64)
    lay = as_index_array(layer, "layer").ravel()
    if lay.shape != w.shape:
        raise InputError(f"weights ({w.size}) and layer ({lay.size}) differ in length")
    return w, lay


def _layer_of(obj):
    """Accept a layer array or a Layers object (anything with ``.layer``)."""
    return getattr(obj, "layer", obj)


def normalised_weights(weights, layer=None):
    r"""Weights divided by the mean weight of their layer, :math:`v_i = w_i/\langle w\rangle_{\alpha(i)}`.

    Provenance: standard normalisation of force distributions (e.g. Coppersmith et al., PRE 53,
    4673 (1996)); per layer, granet's choice.

    Parameters
    ----------
    weights : array_like, shape (N,)
    layer : array_like of int or Layers, optional
        Layer index per grain (``-1`` = unreached: returned as NaN). Without
        it, the whole field is normalised by its mean.

    Returns
    -------
    ndarray, shape (N,)
        NaN for unreached grains and for layers with zero mean weight.

    Examples
    --------
    >>> normalised_weights([1.0, 3.0, 5.0, 5.0], [0, 0, 1, 1]).tolist()
    [0.5, 1.5, 1.0, 1.0]
    """
    w, lay = _weights_layers(weights, _layer_of(layer))
    v = np.full(w.size, np.nan)
    ok = lay >= 0
    if not ok.any():
        return v
    nl = int(lay[ok].max()) + 1
    s = np.bincount(lay[ok], weights=w[ok], minlength=nl)
    c = np.bincount(lay[ok], minlength=nl)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = s / c
        v[ok] = np.where(mean[lay[ok]] > 0, w[ok] / mean[lay[ok]], np.nan)
    return v


def weight_histogram(weights, layer=None, bins=40, range=None, per_layer=False, log=False):
    """Histogram estimate of P(v), v = w / ⟨w⟩ of the layer.

    Provenance: a plain histogram of the normalised weights (granet's own helper).

    Parameters
    ----------
    weights : array_like, shape (N,)
    layer : array_like of int or Layers, optional
    bins : int or array_like
        Number of bins or bin edges (common to all layers).
    range : (float, float), optional
        Range of v; default (0, max v).
    per_layer : bool
        One histogram per layer (default: pooled over layers).
    log : bool
        Logarithmically spaced bins (for tails); needs a positive range.

    Returns
    -------
    DataFrame
        ``layer`` (-1 when pooled), ``v_lo``, ``v_hi``, ``v`` (bin centre),
        ``count``, ``pdf`` (normalised density: Σ pdf·Δv = 1 per histogram).

    Examples
    --------
    >>> h = weight_histogram([1.0, 1.0, 2.0, 0.0], bins=2)
    >>> h[["v_lo", "v_hi", "count"]].to_numpy().tolist()
    [[0.0, 1.0, 1.0], [1.0, 2.0, 3.0]]
    """
    w, lay = _weights_layers(weights, _layer_of(layer))
    v = normalised_weights(w, lay)
    ok = np.isfinite(v)
    v, lay = v[ok], lay[ok]
    if v.size == 0:
        raise InputError("no finite normalised weights to histogram")
    if np.ndim(bins) == 0:
        lo, hi = (0.0, float(v.max())) if range is None else map(float, range)
        if log:
            lo = lo if lo > 0 else float(v[v > 0].min())
            edges = np.geomspace(lo, hi, int(bins) + 1)
        else:
            edges = np.linspace(lo, hi, int(bins) + 1)
    else:
        edges = np.asarray(bins, float)
    groups = [(-1, v)] if not per_layer else [(a, v[i]) for a, i in layer_groups(lay)]
    rows = []
    for a, x in groups:
        cnt, _ = np.histogram(x, edges)
        dens = cnt / max(x.size, 1) / np.diff(edges)
        rows.append(pd.DataFrame({"layer": a, "v_lo": edges[:-1], "v_hi": edges[1:],
                                  "v": 0.5 * (edges[:-1] + edges[1:]), "count": cnt.astype(float),
                                  "pdf": dens}))
    return pd.concat(rows, ignore_index=True)


def fit_exponential_tail(v, v_min=1.0, n_boot=200, ci=0.95, seed=None, n_gof=100,
                         gof_size=None):
    r"""Maximum-likelihood exponential tail :math:`P(v) \propto e^{-v/v_0}` for :math:`v > v_{min}`.

    Provenance: the exponential tail of force distributions is the literature's description (Liu
    et al., Science 269, 513 (1995); Coppersmith et al. 1996); maximum likelihood, with a
    parametric-bootstrap KS test.

    Parameters
    ----------
    v : array_like
        Normalised weights (NaN are ignored).
    v_min : float
        Start of the tail (default 1: above the mean).
    n_boot, ci, seed
        Percentile bootstrap of the decay length.
    n_gof : int
        Parametric-bootstrap samples of the KS p-value (0: none).
    gof_size : int, optional
        Size of the parametric-bootstrap samples (default: the sample's own); a smaller
        size m tests √n D against √m D* (the KS statistic's asymptotic law, see
        :mod:`granet.analysis._gof`), for large samples.

    Returns
    -------
    DataFrame, one row
        ``n_tail`` (points above v_min), ``v_min``, ``decay`` (:math:`v_0 =
        \langle v - v_{min}\rangle`, the MLE), ``decay_lo``, ``decay_hi``,
        and the goodness of fit of the excesses :math:`v - v_{min}`:
        ``ks_stat``, ``ks_pvalue`` (parametric bootstrap, v_0 refitted on
        every sample), ``n_gof``, observed and fitted tail quantiles
        (``q_obs_99``, ``q_fit_99``, …, see :func:`fit_stable`), the Hill
        index ``hill`` (``hill_lo``, ``hill_hi``, ``hill_k``), ``tail_evidence``
        and ``note``: with fewer than 5 values above ``v_min`` the row is NaN
        and ``note`` says so (never an exception).

    Examples
    --------
    >>> import numpy as np
    >>> fit_exponential_tail([0.2, 0.5, 1.5]).note[0]
    'only 1 values above v_min = 1 (< 5): no tail fitted'
    >>> x = 1 + np.random.default_rng(0).exponential(0.5, 20000)
    >>> round(float(fit_exponential_tail(x, v_min=1.0, n_boot=0).decay[0]), 2)
    0.5
    """
    x = as_float_array(v, "v", finite=False).ravel()
    x = x[np.isfinite(x)]
    t = x[x > v_min] - v_min
    if t.size < 5:
        note = f"only {t.size} values above v_min = {v_min:g} (< 5): no tail fitted"
        row = {"n_tail": t.size, "v_min": float(v_min), "decay": np.nan, "decay_lo": np.nan,
               "decay_hi": np.nan, **empty_gof(note), "note": note}
        return pd.DataFrame([row])
    v0 = float(t.mean())
    lo = hi = np.nan
    if n_boot > 0:
        idx = rng(seed).integers(0, t.size, size=(int(n_boot), t.size))
        reps = t[idx].mean(axis=1)
        p = 100 * (1 - ci) / 2
        lo, hi = np.percentile(reps, [p, 100 - p])
    gof = gof_columns(t, lambda X: X.mean(axis=1, keepdims=True),
                      lambda X, th: 1 - np.exp(-X / th), lambda th, size, gen: gen.exponential(th[0], size),
                      lambda p: stats.expon.ppf(p, scale=v0), int(n_gof), rng(seed),
                      size=gof_size)
    row = {"n_tail": t.size, "v_min": float(v_min), "decay": v0, "decay_lo": lo, "decay_hi": hi}
    row.update(gof, note="")
    return pd.DataFrame([row])


def qmodel_pdf(v, n_supports):
    r"""The q-model mean-field law of v = w/⟨w⟩ (Coppersmith et al. 1996).

    Provenance: literature (Coppersmith et al., PRE 53, 4673 (1996)).

    :math:`P(v) = \frac{N^N}{(N-1)!} v^{N-1} e^{-Nv}`, i.e. Gamma(shape N,
    scale 1/N): mean 1, variance 1/N, for N supports with fractions uniform on
    the simplex.

    Examples
    --------
    >>> float(qmodel_pdf(1.0, 1)) == float(np.exp(-1.0))
    True
    """
    n = float(n_supports)
    if not n > 0:
        raise InputError(f"n_supports must be > 0, got {n_supports}")
    return stats.gamma.pdf(np.asarray(v, float), a=n, scale=1.0 / n)


def fit_gamma(v, n_boot=200, ci=0.95, seed=None, n_gof=100, gof_size=None):
    """Maximum-likelihood Gamma law of normalised weights, with its goodness of fit.

    Provenance: the Gamma law is the q-model's mean-field law (Coppersmith et al. 1996); maximum
    likelihood (Minka's Newton iteration), parametric-bootstrap KS test.

    The fitted law is Gamma(shape k, scale ⟨v⟩/k) (k the MLE with the mean
    free); with v normalised to mean 1 the scale is 1/k, and the q-model with
    N supports predicts k = N (:func:`qmodel_pdf`).

    Parameters
    ----------
    v : array_like
        Normalised weights (NaN and values <= 0 are ignored).
    n_boot, ci, seed
        Percentile bootstrap of k.
    n_gof : int
        Parametric-bootstrap samples of the KS p-value (0: none).
    gof_size : int, optional
        Size of the parametric-bootstrap samples (default: the sample's own); a smaller
        size m tests √n D against √m D* (the KS statistic's asymptotic law, see
        :mod:`granet.analysis._gof`), for large samples.

    Returns
    -------
    DataFrame, one row
        ``n``, ``k`` (shape), ``k_lo``, ``k_hi`` (bootstrap over
        values, which assumes independent values), ``mean``, ``var``, and
        the goodness-of-fit columns of :func:`fit_stable` (``ks_stat``,
        ``ks_pvalue`` from ``n_gof`` parametric-bootstrap samples refitted
        by maximum likelihood, tail quantiles, Hill index, ``tail_evidence``)
        and ``note``: fewer than 10 positive values or a constant sample give
        a NaN row with ``note`` saying so (never an exception).

    Examples
    --------
    >>> import numpy as np
    >>> x = np.random.default_rng(0).gamma(3.0, 1 / 3.0, 50000)
    >>> round(float(fit_gamma(x, n_boot=0)["k"].iloc[0]), 1)
    3.0
    """
    x = as_float_array(v, "v", finite=False).ravel()
    x = x[np.isfinite(x) & (x > 0)]
    note = (f"{x.size} positive values (< 10): no Gamma law fitted" if x.size < 10 else
            f"constant sample (every positive value is {x[0]:g}): the Gamma shape is unbounded"
            if np.ptp(x) <= 1e-12 * x.max() else "")
    if note:
        row = {"n": x.size, "k": np.nan, "k_lo": np.nan, "k_hi": np.nan,
               "mean": float(x.mean()) if x.size else np.nan,
               "var": float(x.var()) if x.size else np.nan, **empty_gof(note), "note": note}
        return pd.DataFrame([row])

    def shape(s):
        # MLE of k with the mean free: log k - digamma k = log mean - mean log
        # (a constant bootstrap replicate has s_ = 0: k = inf, kept as an unbounded bound)
        with np.errstate(divide="ignore", invalid="ignore"):
            s_ = np.maximum(np.log(s.mean(axis=-1)) - np.log(s).mean(axis=-1), 0.0)
            k = (3 - s_ + np.sqrt((s_ - 3) ** 2 + 24 * s_)) / (12 * s_)  # Minka's start
            for _ in range(6):  # Newton on log k - psi(k) = s_
                k = k - (np.log(k) - digamma(k) - s_) / (1 / k - polygamma(1, k))
        return np.where(s_ > 0, k, np.inf)

    k = float(shape(x))
    lo = hi = np.nan
    g = rng(seed)
    if n_boot > 0:
        idx = g.integers(0, x.size, size=(int(n_boot), x.size))
        reps = shape(x[idx])
        p = 100 * (1 - ci) / 2
        lo, hi = np.percentile(reps, [p, 100 - p])
    m = float(x.mean())
    gof = gof_columns(
        x, lambda X: np.column_stack([shape(X), X.mean(axis=1)]),
        lambda X, th: stats.gamma.cdf(X, th[:, :1], scale=th[:, 1:] / th[:, :1]),
        lambda th, size, gen: gen.gamma(th[0], th[1] / th[0], size),
        lambda p: stats.gamma.ppf(p, k, scale=m / k), int(n_gof), g, size=gof_size)
    row = {"n": x.size, "k": k, "k_lo": lo, "k_hi": hi, "mean": m, "var": float(x.var())}
    row.update(gof, note="")
    return pd.DataFrame([row])


def fit_layers(weights, layer, method="cf", beta=None, n_boot=200, ci=0.95,
               min_grains=MIN_STABLE, tail_min=1.0, seed=None, n_gof=100):
    """A Lévy-stable fit of P(v) in every layer (v = w / layer mean).

    Provenance: the paper's per-layer law (Section 9, Eq. 17) fitted with :func:`fit_stable`;
    for ``method="cf"`` all layers are fitted together (granet's batching, see below).

    Parameters
    ----------
    weights : array_like, shape (N,)
    layer : array_like of int or Layers
    method, beta, ci, n_gof
        As in :func:`fit_stable`.
    n_boot : int or "auto"
        Bootstrap replicates of each layer's intervals, as in :func:`fit_stable`. ``"auto"``:
        sized to the data, ⌈10⁷ / N⌉ clipped to [50, 200] for N fitted values in all (the
        percentile intervals' Monte-Carlo error, ≈ √(0.025/B) in coverage, stays below 2.2 %
        while the work stays below ~10⁷ resampled values).
    min_grains : int
        Layers with fewer grains are listed with NaN fits and a ``note``
        saying so (default 200, :func:`fit_stable`'s ``min_n``).
    tail_min : float
        Start of the exponential-tail fit (:func:`fit_exponential_tail`'s decay length, no
        bootstrap) in units of the layer mean.
    seed : int or Generator, optional

    With ``method="cf"`` the layers are fitted together (``granet.analysis._stable_batch``):
    the point estimates equal :func:`fit_stable`'s to rounding, the intervals are the same
    bootstrap with another random stream; a layer whose intervals contain the pooled shape
    (γ₀, β₀) of all fitted layers is tested against one null distribution drawn at that
    shape for layers of about its size (``gof_null`` = "pooled"), the others against their
    own parametric bootstrap (``"own"``); the fitted tail quantiles ``q_fit_*`` come from the
    Monte-Carlo reference sample of the KS test, corrected at the pooled shape by scipy's
    exact quantiles (accurate to ~1 % of the scale at 1 %/99 %, a few % at 0.1 %/99.9 %).
    Other methods fit layer by layer with :func:`fit_stable`.

    Returns
    -------
    DataFrame, one row per layer
        ``layer``, ``n_grains``, ``mean_w`` (layer mean weight), ``var_v``,
        ``tail_decay`` (exponential decay length of P(v) above ``tail_min``;
        NaN with fewer than 5 tail values), then the columns of
        :func:`fit_stable` (``gamma``, ``beta``, ``scale``, ``loc``, ``loc0``
        and their bounds, the goodness of fit, ``tail_evidence`` and ``note``) for v,
        and ``gof_null`` (where the KS p-value's null distribution comes from: "pooled",
        "own", or "" without a p-value).

    Examples
    --------
    >>> import numpy as np
    >>> w = np.random.default_rng(0).gamma(2.0, 1.0, 600)
    >>> t = fit_layers(w, np.repeat([0, 1, 2], 200), n_boot=20, n_gof=0, seed=0)
    >>> t.layer.tolist(), t.n_grains.tolist()
    ([0, 1, 2], [200, 200, 200])
    >>> fit_layers(w, np.repeat([0, 1, 2], 200), min_grains=300, n_boot=0).note[0]
    'too few samples (n = 200 < 300): γ is not reported'

    """
    w, lay = _weights_layers(weights, _layer_of(layer))
    v = normalised_weights(w, lay)
    g = rng(seed)
    groups = [(a, sel, v[sel][np.isfinite(v[sel])]) for a, sel in layer_groups(lay, lay >= 0)]
    fitted = [k for k, (_, _, x) in enumerate(groups) if not _degenerate(x, min_grains)]
    if isinstance(n_boot, str):
        if n_boot != "auto":
            raise InputError(f"n_boot must be an integer >= 0 or 'auto', got {n_boot!r}")
        total = sum(groups[k][2].size for k in fitted)
        n_boot = int(np.clip(np.ceil(1e7 / max(total, 1)), 50, 200))
    n_boot = int(n_boot)
    batch = {}
    if method == "cf" and fitted:
        res = fit_many([groups[k][2] for k in fitted], beta, n_boot, ci, int(n_gof), g)
        batch = dict(zip(fitted, res))
    rows = []
    for k, (a, sel, x) in enumerate(groups):
        t = x[x > tail_min] - tail_min
        base = {"layer": int(a), "n_grains": int(sel.size), "mean_w": float(w[sel].mean()),
                "var_v": float(x.var()) if x.size else np.nan,
                "tail_decay": float(t.mean()) if t.size >= 5 else np.nan, "gof_null": ""}
        if k in batch:
            base.update(_batch_row(x, batch[k], int(n_gof)))
        elif x.size >= 10 and np.ptp(x) > 0:
            fit = fit_stable(x, method=method, beta=beta, n_boot=n_boot, ci=ci, seed=g,
                             n_gof=n_gof, min_n=min_grains).iloc[0]
            base.update(fit.drop("n").to_dict())
            base["gof_null"] = "own" if n_gof > 0 and k in fitted else ""
        else:
            base.update({c: np.nan for c in _STABLE_COLUMNS if c != "n"})
            base.update(method=method, tail_evidence="", note=f"{x.size} values (constant or < 10): no fit")
        rows.append(base)
    cols = ["layer", "n_grains", "mean_w", "var_v", "tail_decay"] + [c for c in _STABLE_COLUMNS
                                                                      if c != "n"] + ["gof_null"]
    return pd.DataFrame(rows, columns=cols)


def _batch_row(x, r, n_gof):
    """The fit_stable columns of one layer from its batched fit ``r`` (``fit_many``)."""
    row = {"method": "cf"}
    for k, name in enumerate(("gamma", "beta", "scale", "loc", "loc0")):
        row[name] = float(r["point"][k])
        row[name + "_lo"], row[name + "_hi"] = (float(b) for b in r["bounds"][k])
    gof = {"ks_stat": r["d_obs"], "ks_pvalue": r["pvalue"], "n_gof": n_gof}
    for p, o, f in zip(TAIL_P, np.quantile(x, TAIL_P), r["q_fit"]):
        gof[f"q_obs_{_qname(p)}"], gof[f"q_fit_{_qname(p)}"] = float(o), float(f)
    h = _hill(x[np.isfinite(x) & (x > 0)])
    gof.update(hill=h["alpha"], hill_lo=h["alpha_lo"], hill_hi=h["alpha_hi"], hill_k=int(h["k"]),
               tail_evidence=tail_verdict(h["alpha_hi"], r["pvalue"]))
    row.update(gof, note=_fit_note(x, gof, "the Monte-Carlo reference does not resolve them"),
               gof_null=r["gof_null"])
    return row


def _fit_layers_each(weights, layer, method="cf", beta=None, n_boot=200, ci=0.95,
                     min_grains=MIN_STABLE, tail_min=1.0, seed=None, n_gof=100):
    """:func:`fit_layers` layer by layer with :func:`fit_stable` (the reference of the batched
    path in the tests)."""
    w, lay = _weights_layers(weights, _layer_of(layer))
    v = normalised_weights(w, lay)
    g = rng(seed)
    rows = []
    for a, sel in layer_groups(lay, lay >= 0):
        x = v[sel]
        x = x[np.isfinite(x)]
        base = {"layer": int(a), "n_grains": int(sel.size)}
        if x.size >= 10 and np.ptp(x) > 0:
            fit = fit_stable(x, method=method, beta=beta, n_boot=n_boot, ci=ci, seed=g,
                             n_gof=n_gof, min_n=min_grains).iloc[0]
            base.update(fit.drop("n").to_dict())
        rows.append(base)
    return pd.DataFrame(rows)


def lorenz_curve(weights):
    """The fraction of the total load carried by the most loaded fraction of grains.

    Provenance: standard (Lorenz 1905), applied to grain weights by granet.

    Returns
    -------
    DataFrame
        ``grain_fraction`` p (0 … 1) and ``load_fraction`` (share of Σw carried
        by the ⌈pN⌉ most loaded grains); starts at (0, 0), ends at (1, 1).

    Examples
    --------
    >>> lorenz_curve([1.0, 1.0, 2.0]).to_numpy().round(3).tolist()
    [[0.0, 0.0], [0.333, 0.5], [0.667, 0.75], [1.0, 1.0]]
    """
    w = as_float_array(weights, "weights").ravel()
    if w.size == 0 or w.sum() <= 0:
        raise InputError("lorenz_curve needs weights with a positive sum")
    s = np.sort(w)[::-1]
    return pd.DataFrame({"grain_fraction": np.arange(w.size + 1) / w.size,
                         "load_fraction": np.r_[0.0, np.cumsum(s) / s.sum()]})


def load_concentration(weights, layer=None, top=(0.01, 0.05, 0.1, 0.2, 0.5)):
    r"""Load concentration per layer: participation number, Gini and top-p shares.

    Provenance: standard measures: participation number (Radjai et al., PRL 77, 274 (1996)),
    Gini coefficient, top-p shares.

    Parameters
    ----------
    weights : array_like, shape (N,)
    layer : array_like of int or Layers, optional
        Without it, one row for the whole field (``layer`` = -1).
    top : sequence of float
        Grain fractions p for the columns ``top_<p>``.

    Returns
    -------
    DataFrame, one row per layer
        ``layer``, ``n_grains``, ``participation`` :math:`\Pi = (\sum w)^2 / (n
        \sum w^2)` (1 for equal weights, 1/n for a single carrier), ``n_eff`` =
        Π·n, ``gini``, and ``top_<p>``: the share of the layer's load carried
        by its ⌈p·n⌉ most loaded grains.

    Examples
    --------
    >>> t = load_concentration([1.0, 1.0, 1.0, 1.0], top=(0.25,))
    >>> t[["participation", "gini", "top_0.25"]].to_numpy().tolist()
    [[1.0, 0.0, 0.25]]
    """
    w, lay = _weights_layers(weights, _layer_of(layer))
    if layer is None:
        lay = np.full(w.size, -1)
    rows = []
    for a, sel in layer_groups(lay, (lay >= 0) | (layer is None)):
        x = np.sort(w[sel])[::-1]
        n, tot = x.size, x.sum()
        row = {"layer": int(a), "n_grains": n}
        if tot > 0:
            pi = tot**2 / (n * np.dot(x, x))
            asc = x[::-1]
            gini = float(1 + 1 / n - 2 * np.sum(np.cumsum(asc)) / (n * tot))
            cs = np.cumsum(x) / tot
            row.update(participation=pi, n_eff=pi * n, gini=gini)
            for p in top:
                row[f"top_{p:g}"] = float(cs[max(int(np.ceil(p * n)), 1) - 1])
        else:
            row.update(participation=np.nan, n_eff=np.nan, gini=np.nan)
            row.update({f"top_{p:g}": np.nan for p in top})
        rows.append(row)
    cols = ["layer", "n_grains", "participation", "n_eff", "gini"] + [f"top_{p:g}" for p in top]
    return pd.DataFrame(rows, columns=cols)
