r"""Lévy-stable CF fits of many samples at once: the per-layer fits of :func:`fit_layers`.

Provenance: the estimators and the goodness of fit are those of :mod:`granet.analysis._stable`
(Koutrouvelis 1980 from McCulloch's 1986 start; parametric-bootstrap KS test, Stute et al.
1993); batching them over layers, the reuse of the pooled null distribution and the
Monte-Carlo tail quantiles are granet's own.

What is batched, and what it changes against :func:`fit_stable` called layer by layer:

- point estimates (McCulloch start and the two CF regressions) of all layers in one pass over
  the concatenated values: equal to the one-layer estimates to rounding (~1e-13);
- bootstrap intervals: the same CF bootstrap per layer, a different random stream (equal within
  their Monte-Carlo error);
- KS p-values: the null distribution of :math:`\sqrt n\,D^*` of the parametric bootstrap depends
  only on the shape (γ, β) and, weakly, on n (the CF estimator is location-scale equivariant).
  A layer whose bootstrap intervals contain the pooled (γ₀, β₀) cannot tell its shape from the
  pooled one, so it is tested against the null drawn once at (γ₀, β₀) for layers of about its
  size (sizes grouped within a factor :data:`SIZE_BIN`, D* scaled by √n; ``gof_null`` =
  "pooled"); any other layer gets its own parametric bootstrap at its own fit (``"own"``);
- fitted tail quantiles ``q_fit_*``: read off each layer's Monte-Carlo reference sample (the
  one its KS distance uses, m = max(10⁴, 2n) values, at most 10⁵), not from scipy's CDF: the
  quantile at probability p is exact for a probability known to ±√((1 − p)/(p m)) (one
  standard deviation: ±32 % of p at 0.1 % and 99.9 %, ±10 % at 1 % and 99 % with m = 10⁴).
  In scale units that is ≈ 0.1–0.4 c at 1 %/99 % but several c at 0.1 %/99.9 % for γ ≈ 1.6–1.8
  (measured against scipy, tests/analysis/test_stable_batch.py): read the extreme per-layer
  ``q_fit`` as indicative; the pooled fit (:func:`fit_stable`) keeps scipy's exact quantiles.
"""

import numpy as np

from ._gof import TAIL_P, _ks
from ._stable import (_CF_T, _cf_bootstrap, _cf_regress, _cms, _loc0, _mcculloch, _stable_cdf,
                      _stable_draw, _uniforms, cf_fit_rows)

#: layer sizes within this factor share one pooled null distribution
SIZE_BIN = 1.25


def _ref_size(n):
    return int(min(max(10000, 2 * n), 100000))


def cf_points(samples, beta=None):
    """CF point estimates (γ, β, c, δ), shape (L, 4), of a list of 1D samples, in one pass."""
    L = len(samples)
    sizes = np.array([x.size for x in samples])
    q = np.array([np.percentile(x, [5, 25, 50, 75, 95]) for x in samples]).reshape(L, 5)
    a, b, c, d = _mcculloch(q, beta)
    cat = np.concatenate(samples) if L else np.zeros(0)
    lay = np.repeat(np.arange(L), sizes)
    starts = np.r_[0, np.cumsum(sizes)[:-1]]
    for _ in range(2):
        z = (cat - d[lay]) / c[lay]
        phi = np.add.reduceat(np.exp(1j * np.outer(z, _CF_T)), starts, axis=0) / sizes[:, None]
        a1, b1, c1, d1 = _cf_regress(phi, beta)
        a, b, d, c = a1, b1, d + c * d1, c * c1
    return np.column_stack([a, b, c, d])


def null_ks(a, b, n, n_gof, beta, g):
    """KS distances D* of ``n_gof`` samples of size n from the standard stable law (a, b),
    each to its own CF refit (the parametric-bootstrap null, as in ``ks_bootstrap``)."""
    th = np.array([[a, b, 1.0, 0.0]])
    X = np.sort(_stable_draw(th, *_uniforms(g, (int(n_gof), int(n)))), axis=1)
    cdf = _stable_cdf(_ref_size(n), g)
    return _ks(X, cdf(X, cf_fit_rows(X, beta)))


def _size_bins(sizes):
    """Group sizes within a factor SIZE_BIN: (bin label per size, representative size per bin)."""
    order = np.argsort(sizes, kind="stable")
    label = np.empty(sizes.size, np.int64)
    reps, k, i = [], 0, 0
    while i < order.size:
        j = i
        while j < order.size and sizes[order[j]] <= SIZE_BIN * sizes[order[i]]:
            j += 1
        label[order[i:j]] = k
        reps.append(int(np.median(sizes[order[i:j]])))
        k, i = k + 1, j
    return label, reps


def fit_many(samples, beta=None, n_boot=200, ci=0.95, n_gof=100, g=None):
    """Batched :func:`fit_stable` (method "cf") of a list of non-degenerate samples.

    Returns a list of dicts with the point estimates, bounds and goodness-of-fit columns of
    :func:`fit_stable` plus ``gof_null`` ("pooled", "own" or "" when no p-value).
    """
    L = len(samples)
    if L == 0:
        return []
    P = cf_points(samples, beta)
    bounds = np.full((L, 5, 2), np.nan)
    if n_boot > 0:
        lo = 100 * (1 - ci) / 2
        for k, x in enumerate(samples):
            reps = _cf_bootstrap(x, tuple(P[k]), beta, int(n_boot), g)
            reps = np.column_stack([reps, _loc0(*reps.T)])
            bounds[k] = np.percentile(reps, [lo, 100 - lo], axis=0).T
    a0, b0 = cf_points([np.concatenate(samples)], beta)[0, :2]
    sizes = np.array([x.size for x in samples])
    m_max = _ref_size(int(sizes.max()))
    V, W = _uniforms(g, m_max)
    lc, lw = np.log(np.cos(V)), np.log(W)
    d_obs = np.empty(L)
    z_fit = np.empty((L, len(TAIL_P)))
    for k, x in enumerate(samples):
        m = _ref_size(x.size)
        a, b, c, d = P[k]
        ref = np.sort(_cms(np.array([[a]]), np.array([[b]]), V[:m], W[:m], (lc[:m], lw[:m]))[0])
        xs = np.sort(x)[None, :]
        shift = d + ((2 / np.pi) * b * c * np.log(c) if abs(a - 1) < 1e-9 else 0.0)
        F = np.searchsorted(ref, (xs - shift) / c, side="right") / m
        d_obs[k] = _ks(xs, F)[0]
        z_fit[k] = np.quantile(ref, TAIL_P)
    q_fit = P[:, 3:4] + P[:, 2:3] * z_fit
    pval = np.full(L, np.nan)
    null = np.full(L, "", dtype=object)
    if n_gof > 0:
        pooled = np.zeros(L, bool)
        if n_boot > 0:
            g_in = (bounds[:, 0, 0] <= a0) & (a0 <= bounds[:, 0, 1])
            b_in = True if beta is not None else (bounds[:, 1, 0] <= b0) & (b0 <= bounds[:, 1, 1])
            pooled = g_in & b_in
        if pooled.any():
            label, reps = _size_bins(sizes[pooled])
            for j, n_rep in enumerate(reps):
                dstar = null_ks(a0, b0, n_rep, n_gof, beta, g) * np.sqrt(n_rep)
                for k in np.flatnonzero(pooled)[label == j]:
                    stat = d_obs[k] * np.sqrt(sizes[k])
                    pval[k] = (1 + np.sum(dstar >= stat - 1e-12)) / (1 + int(n_gof))
                    null[k] = "pooled"
        for k in np.flatnonzero(~pooled):
            dstar = null_ks(P[k, 0], P[k, 1], sizes[k], n_gof, beta, g)
            pval[k] = (1 + np.sum(dstar >= d_obs[k] - 1e-12)) / (1 + int(n_gof))
            null[k] = "own"
    out = []
    for k in range(L):
        row = {"d_obs": float(d_obs[k]), "pvalue": float(pval[k]), "gof_null": null[k],
               "q_fit": q_fit[k], "point": (*P[k], float(_loc0(*P[k]))), "bounds": bounds[k]}
        out.append(row)
    return out
