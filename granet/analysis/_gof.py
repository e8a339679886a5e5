r"""Goodness of fit and tail indices for the distribution fits.

- :func:`hill_estimator`: the Hill (1975) estimator of the upper tail index
  α of :math:`P(X > x) \sim x^{-\alpha}` (literature: B. M. Hill, Ann. Statist.
  3, 1163 (1975)). A Lévy-stable law with exponent γ < 2 has α = γ; a law
  with exponential or Gaussian tails gives a Hill estimate that grows with
  the sample (no finite α). The choice of k (the number of upper order
  statistics) is the usual :math:`k = \lfloor\sqrt n\rfloor` rule (e.g.
  Resnick, *Heavy-Tail Phenomena*, 2007, §4.4), which balances the bias of a
  large k against the variance :math:`\alpha^2/k` of a small one.
- :func:`ks_bootstrap`: the Kolmogorov–Smirnov distance between a sample and
  its fitted law with a *parametric-bootstrap* p-value: samples of the same
  size are drawn from the fitted law, refitted with the same estimator, and
  their KS distances to their own fits form the null distribution (the
  classical KS p-value is far too optimistic when the parameters come from
  the data; Stute, Manteiga & Quindimil, Metrika 40, 243 (1993)).
  For a large sample the bootstrap samples may be smaller than the data
  (``size`` = m < n): the statistic is then compared on the scale
  :math:`\sqrt n\,D_n` with :math:`\sqrt m\,D^*_m`. This is valid because, for a
  fit by a regular (asymptotically linear) estimator, :math:`\sqrt n\,D_n`
  converges in law to the supremum of a Gaussian process that depends on the
  family and the true parameters but not on n (Durbin, Ann. Statist. 1, 279
  (1973)), and the parametric bootstrap estimates that limit consistently
  (Stute et al. 1993; Babu & Rao, Sankhyā 66, 63 (2004)); its error in the
  law is of order :math:`m^{-1/2}` instead of :math:`n^{-1/2}`, small next to
  the Monte-Carlo error of the p-value (±0.05 with 100 samples) for
  m ≥ 10⁴ (:data:`GOF_SIZE`, the size granet's ``n_boot="auto"`` uses; granet's
  choice, checked against full-size bootstraps in tests/analysis/test_gof.py).

The verdicts (:func:`tail_verdict`) are granet's own wording of these
numbers.
"""

import numpy as np
import pandas as pd
from scipy import stats

from .._errors import InputError
from .._validate import as_float_array

__all__ = ["hill_estimator", "ks_bootstrap", "tail_verdict"]

#: bootstrap sample size of the goodness-of-fit tests of large samples with ``n_boot="auto"``
GOF_SIZE = 10_000

#: probabilities of the tail quantiles reported with every fit
TAIL_P = (0.001, 0.01, 0.99, 0.999)


def _qname(p):
    return f"{100 * p:g}".replace(".", "_")


TAIL_COLUMNS = [f"{kind}_{_qname(p)}" for p in TAIL_P for kind in ("q_obs", "q_fit")]
GOF_COLUMNS = ["ks_stat", "ks_pvalue", "n_gof", *TAIL_COLUMNS, "hill", "hill_lo", "hill_hi",
               "hill_k", "tail_evidence"]


def hill_estimator(x, k=None, ci=0.95):
    r"""Hill estimate of the upper tail index α, :math:`P(X > x) \sim x^{-\alpha}`.

    Provenance: literature (Hill, Ann. Statist. 3, 1163 (1975)); the choice k = ⌊√n⌋ is the
    usual rule of thumb.

    :math:`\hat\alpha = \bigl(\frac1k\sum_{i=1}^{k}\ln X_{(i)} - \ln X_{(k+1)}\bigr)^{-1}`
    over the k largest values :math:`X_{(1)} \ge \dots \ge X_{(k+1)} > 0`
    (Hill 1975). Interval: the asymptotic normal law
    :math:`\hat\alpha\,(1 \pm z/\sqrt k)`.

    Parameters
    ----------
    x : array_like
        Sample; only the positive upper tail is used (NaN ignored).
    k : int, optional
        Number of upper order statistics; default :math:`\lfloor\sqrt n\rfloor`
        with n the number of positive values.
    ci : float
        Level of the interval.

    Returns
    -------
    DataFrame, one row
        ``n``, ``k``, ``x_k`` (the threshold :math:`X_{(k+1)}`), ``alpha``,
        ``alpha_lo``, ``alpha_hi``, ``note``. NaN with fewer than 10 positive
        values, α = inf when the k + 1 largest values are equal (no tail),
        each with ``note`` saying so; ``alpha_lo`` is 0 when the normal
        interval reaches below 0 (small k).

    Examples
    --------
    >>> import numpy as np
    >>> x = np.random.default_rng(0).pareto(1.5, 100_000) + 1   # P(X > x) = x^-1.5
    >>> r = hill_estimator(x).iloc[0]
    >>> int(r.k), bool(r.alpha_lo < 1.5 < r.alpha_hi)
    (316, True)
    """
    v = as_float_array(x, "x", finite=False).ravel()
    return pd.DataFrame([_hill(v[np.isfinite(v) & (v > 0)], k, ci)])


def _hill(v, k=None, ci=0.95):
    """The row of :func:`hill_estimator` for the positive finite values ``v``, as a dict."""
    n = v.size
    row = {"n": n, "k": 0, "x_k": np.nan, "alpha": np.nan, "alpha_lo": np.nan, "alpha_hi": np.nan,
           "note": f"{n} positive values (< 10): no tail index"}
    if not 0 < ci < 1:
        raise InputError(f"ci must lie in (0, 1), got {ci}")
    if n < 10:
        return row
    k = int(np.floor(np.sqrt(n))) if k is None else int(k)
    if not 1 <= k < n:
        raise InputError(f"k must lie in [1, {n - 1}] for {n} positive values, got {k}")
    top = -np.partition(-v, k)[: k + 1]
    top = np.sort(top)[::-1]
    lg = np.log(top[:k]).mean() - np.log(top[k])
    a = 1 / lg if lg > 0 else np.inf
    z = stats.norm.ppf(0.5 + ci / 2)
    lo = max(1 - z / np.sqrt(k), 0.0)
    row.update(k=k, x_k=float(top[k]), alpha=float(a), alpha_lo=float(a * lo) if lo > 0 else 0.0,
               alpha_hi=float(a * (1 + z / np.sqrt(k))),
               note="" if lg > 0 else f"the {k + 1} largest values are equal: no tail (α = inf)")
    return row


def _ks(xs, F):
    """KS distance of sorted samples ``xs`` (B, n) with model CDF values ``F`` (B, n)."""
    n = xs.shape[-1]
    i = np.arange(1, n + 1)
    return np.maximum((i / n - F).max(axis=-1), (F - (i - 1) / n).max(axis=-1))


def ks_bootstrap(x, fit, cdf, sample, n_gof=100, seed=None, size=None, null_cdf=None):
    """KS distance of ``x`` to its fitted law and its parametric-bootstrap p-value.

    Parameters
    ----------
    x : ndarray (n,)
    fit : callable
        ``fit(X) -> params`` for a (B, n) array of samples, returning a
        (B, p) array (the same estimator that produced the fit of ``x``).
    cdf : callable
        ``cdf(sorted X (B, n), params (B, p)) -> (B, n)`` model CDF values.
    sample : callable
        ``sample(params (p,), size (B, n), generator) -> (B, n)`` draws from the fit.
    n_gof : int
        Bootstrap samples (0: statistic only, p-value NaN).
    seed : int or Generator
    size : int, optional
        Size m of the bootstrap samples (default and at most n, the sample's):
        with m < n, p = (1 + #{√m D*ₘ ≥ √n D}) / (1 + n_gof) (the asymptotic
        law of √n D, see the module docstring).
    null_cdf : callable, optional
        The model CDF of the bootstrap samples (default ``cdf``), e.g. one
        whose Monte-Carlo error is matched to the smaller samples.

    Returns
    -------
    stat, pvalue : float
        p = (1 + #{D* ≥ D}) / (1 + n_gof).

    Examples
    --------
    >>> import numpy as np
    >>> from scipy import stats
    >>> x = np.random.default_rng(0).exponential(2.0, 50_000)
    >>> args = (lambda X: X.mean(axis=1, keepdims=True),
    ...         lambda X, th: stats.expon.cdf(X, scale=th),
    ...         lambda th, size, g: g.exponential(th[0], size))
    >>> d, p = ks_bootstrap(x, *args, n_gof=50, seed=1, size=5000)
    >>> bool(d < 0.01), bool(0.05 < p <= 1)
    (True, True)
    """
    g = np.random.default_rng(seed) if not isinstance(seed, np.random.Generator) else seed
    xs = np.sort(np.asarray(x, float))[None, :]
    theta = np.asarray(fit(xs), float)
    d = float(_ks(xs, cdf(xs, theta))[0])
    if n_gof <= 0:
        return d, np.nan
    n = xs.shape[1]
    m = n if size is None else int(min(max(int(size), 1), n))
    X = np.sort(sample(theta[0], (int(n_gof), m), g), axis=1)
    th = np.asarray(fit(X), float)
    dstar = _ks(X, (null_cdf or cdf)(X, th))
    if m < n:   # on the scale of the asymptotic law: sqrt(m) D*_m against sqrt(n) D_n
        dstar = dstar * np.sqrt(m / n)
    return d, float((1 + np.sum(dstar >= d - 1e-12)) / (1 + int(n_gof)))


def tail_quantiles(x, ppf):
    """Observed and fitted quantiles at :data:`TAIL_P` as a dict of the TAIL_COLUMNS."""
    obs = np.quantile(x, TAIL_P)
    fit = ppf(np.asarray(TAIL_P))
    out = {}
    for p, o, f in zip(TAIL_P, obs, fit):
        out[f"q_obs_{_qname(p)}"] = float(o)
        out[f"q_fit_{_qname(p)}"] = float(f)
    return out


def tail_verdict(hill_hi, ks_pvalue, level=0.05):
    """Granet's wording of the tail evidence.

    "heavy tail (Hill α < 2)" when the upper Hill bound is below 2 (infinite
    variance, the Lévy-stable domain γ < 2); otherwise "no evidence for a
    heavy tail"; with ", fit rejected (KS p < level)" appended when the
    fitted law is rejected.

    Examples
    --------
    >>> tail_verdict(1.6, 0.4)
    'heavy tail (Hill α < 2)'
    >>> tail_verdict(7.5, 0.001)
    'no evidence for a heavy tail; fit rejected (KS p < 0.05)'
    """
    s = "heavy tail (Hill α < 2)" if np.isfinite(hill_hi) and hill_hi < 2 else \
        "no evidence for a heavy tail"
    if np.isfinite(ks_pvalue) and ks_pvalue < level:
        s += f"; fit rejected (KS p < {level:g})"
    return s


def gof_columns(x, fit, cdf, sample, ppf, n_gof, g, size=None, null_cdf=None):
    """The GOF_COLUMNS of one fit (KS + bootstrap p, tail quantiles, Hill, verdict)."""
    d, p = ks_bootstrap(x, fit, cdf, sample, n_gof, g, size=size, null_cdf=null_cdf)
    h = hill_estimator(x).iloc[0]
    row = {"ks_stat": d, "ks_pvalue": p, "n_gof": int(n_gof)}
    row.update(tail_quantiles(x, ppf))
    row.update(hill=h.alpha, hill_lo=h.alpha_lo, hill_hi=h.alpha_hi, hill_k=int(h.k),
               tail_evidence=tail_verdict(h.alpha_hi, p))
    return row


def empty_gof(note=""):
    """GOF columns of a fit that was not made."""
    row = {c: np.nan for c in GOF_COLUMNS}
    row.update(n_gof=0, hill_k=0, tail_evidence=note)
    return row
