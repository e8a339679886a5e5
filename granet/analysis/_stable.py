r"""Lévy-stable fits of weight distributions (the law of paper Section 9, Eq. 17).

Provenance: the law is the paper's Eq. (17); the estimators are from the
literature (McCulloch 1986, Koutrouvelis 1980, scipy's MLE); the goodness of
fit (KS with a parametric bootstrap, tail quantiles, Hill index) is
:mod:`granet.analysis._gof`.

Parameterisation: Nolan's S1 (scipy's ``levy_stable`` default),

.. math:: \hat P(t) = \exp\bigl(i\delta t - |c t|^\gamma (1 - i\beta\,\mathrm{sign}(t)
          \tan\tfrac{\pi\gamma}{2})\bigr),

with exponent :math:`\gamma\in(0,2]` (the paper's γ), skewness β, scale *c*
and location δ. The paper's Eq. (17) writes the same law with
:math:`\mu\sigma_\alpha = c^\gamma` and its β equal to :math:`\beta\mu`; the
width is :math:`c \propto \sigma_\alpha^{1/\gamma}`.
"""

import numpy as np
import pandas as pd
from scipy.interpolate import RegularGridInterpolator

from .._errors import InputError
from .._validate import as_float_array, rng
from ._gof import GOF_COLUMNS, empty_gof, gof_columns

__all__ = ["fit_stable", "stable_quantile_estimate", "stable_cf_estimate", "stable_ppf"]

# McCulloch (1986) tables III, IV, V and VII, as transcribed in scipy
# (scipy/stats/_levy_stable, BSD-3-Clause).
_NU_ALPHA = np.array([2.439, 2.5, 2.6, 2.7, 2.8, 3, 3.2, 3.5, 4, 5, 6, 8, 10, 15, 25])
_NU_BETA = np.array([0, 0.1, 0.2, 0.3, 0.5, 0.7, 1])
_ALPHA_T = np.array([
    [2.000, 2.000, 2.000, 2.000, 2.000, 2.000, 2.000],
    [1.916, 1.924, 1.924, 1.924, 1.924, 1.924, 1.924],
    [1.808, 1.813, 1.829, 1.829, 1.829, 1.829, 1.829],
    [1.729, 1.730, 1.737, 1.745, 1.745, 1.745, 1.745],
    [1.664, 1.663, 1.663, 1.668, 1.676, 1.676, 1.676],
    [1.563, 1.560, 1.553, 1.548, 1.547, 1.547, 1.547],
    [1.484, 1.480, 1.471, 1.460, 1.448, 1.438, 1.438],
    [1.391, 1.386, 1.378, 1.364, 1.337, 1.318, 1.318],
    [1.279, 1.273, 1.266, 1.250, 1.210, 1.184, 1.150],
    [1.128, 1.121, 1.114, 1.101, 1.067, 1.027, 0.973],
    [1.029, 1.021, 1.014, 1.004, 0.974, 0.935, 0.874],
    [0.896, 0.892, 0.884, 0.883, 0.855, 0.823, 0.769],
    [0.818, 0.812, 0.806, 0.801, 0.780, 0.756, 0.691],
    [0.698, 0.695, 0.692, 0.689, 0.676, 0.656, 0.597],
    [0.593, 0.590, 0.588, 0.586, 0.579, 0.563, 0.513]])
_BETA_T = np.array([
    [0, 2.160, 1.000, 1.000, 1.000, 1.000, 1.000],
    [0, 1.592, 3.390, 1.000, 1.000, 1.000, 1.000],
    [0, 0.759, 1.800, 1.000, 1.000, 1.000, 1.000],
    [0, 0.482, 1.048, 1.694, 1.000, 1.000, 1.000],
    [0, 0.360, 0.760, 1.232, 2.229, 1.000, 1.000],
    [0, 0.253, 0.518, 0.823, 1.575, 1.000, 1.000],
    [0, 0.203, 0.410, 0.632, 1.244, 1.906, 1.000],
    [0, 0.165, 0.332, 0.499, 0.943, 1.560, 1.000],
    [0, 0.136, 0.271, 0.404, 0.689, 1.230, 2.195],
    [0, 0.109, 0.216, 0.323, 0.539, 0.827, 1.917],
    [0, 0.096, 0.190, 0.284, 0.472, 0.693, 1.759],
    [0, 0.082, 0.163, 0.243, 0.412, 0.601, 1.596],
    [0, 0.074, 0.147, 0.220, 0.377, 0.546, 1.482],
    [0, 0.064, 0.128, 0.191, 0.330, 0.478, 1.362],
    [0, 0.056, 0.112, 0.167, 0.285, 0.428, 1.274]])
_ALPHA = np.array([2, 1.9, 1.8, 1.7, 1.6, 1.5, 1.4, 1.3, 1.2, 1.1, 1, 0.9, 0.8, 0.7, 0.6, 0.5])[::-1]
_BETA = np.array([0, 0.25, 0.5, 0.75, 1])
_NU_C_T = np.array([
    [1.908, 1.908, 1.908, 1.908, 1.908],
    [1.914, 1.915, 1.916, 1.918, 1.921],
    [1.921, 1.922, 1.927, 1.936, 1.947],
    [1.927, 1.930, 1.943, 1.961, 1.987],
    [1.933, 1.940, 1.962, 1.997, 2.043],
    [1.939, 1.952, 1.988, 2.045, 2.116],
    [1.946, 1.967, 2.022, 2.106, 2.211],
    [1.955, 1.984, 2.067, 2.188, 2.333],
    [1.965, 2.007, 2.125, 2.294, 2.491],
    [1.980, 2.040, 2.205, 2.435, 2.696],
    [2.000, 2.085, 2.311, 2.624, 2.973],
    [2.040, 2.149, 2.461, 2.886, 3.356],
    [2.098, 2.244, 2.676, 3.265, 3.912],
    [2.189, 2.392, 3.004, 3.844, 4.775],
    [2.337, 2.634, 3.542, 4.808, 6.247],
    [2.588, 3.073, 4.534, 6.636, 9.144]])[::-1]
_NU_ZETA_T = np.array([
    [0, 0.000, 0.000, 0.000, 0.000],
    [0, -0.017, -0.032, -0.049, -0.064],
    [0, -0.030, -0.061, -0.092, -0.123],
    [0, -0.043, -0.088, -0.132, -0.179],
    [0, -0.056, -0.111, -0.170, -0.232],
    [0, -0.066, -0.134, -0.206, -0.283],
    [0, -0.075, -0.154, -0.241, -0.335],
    [0, -0.084, -0.173, -0.276, -0.390],
    [0, -0.090, -0.192, -0.310, -0.447],
    [0, -0.095, -0.208, -0.346, -0.508],
    [0, -0.098, -0.223, -0.380, -0.576],
    [0, -0.099, -0.237, -0.424, -0.652],
    [0, -0.096, -0.250, -0.469, -0.742],
    [0, -0.089, -0.262, -0.520, -0.853],
    [0, -0.078, -0.272, -0.581, -0.997],
    [0, -0.061, -0.279, -0.659, -1.198]])[::-1]

# bilinear interpolation (McCulloch's prescription), evaluated on many samples at once
_PSI1 = RegularGridInterpolator((_NU_ALPHA, _NU_BETA), _ALPHA_T)
_PSI2 = RegularGridInterpolator((_NU_ALPHA, _NU_BETA), _BETA_T)
_PHI3 = RegularGridInterpolator((_ALPHA, _BETA), _NU_C_T)
_PHI5 = RegularGridInterpolator((_ALPHA, _BETA), _NU_ZETA_T)

_COLUMNS = ["n", "method", "gamma", "gamma_lo", "gamma_hi", "beta", "beta_lo", "beta_hi",
            "scale", "scale_lo", "scale_hi", "loc", "loc_lo", "loc_hi", "loc0", "loc0_lo", "loc0_hi",
            *GOF_COLUMNS, "note"]

#: smallest sample for which fit_stable reports γ: below it the 5 % and 95 %
#: quantiles that fix γ in McCulloch's start rest on fewer than 10 values each
MIN_STABLE = 200


def _loc0(a, b, c, d):
    """Nolan's S0 location δ0 = δ1 + βc·tan(πγ/2), continuous through γ = 1 (S1 is not)."""
    a, b, c, d = map(np.asarray, (a, b, c, d))
    tan = np.where(np.abs(a - 1) < 1e-9, 0.0, np.tan(np.pi * np.where(a == 1, 0.5, a) / 2))
    return d + b * c * tan


def _check_sample(x, name="sample", min_n=10):
    x = as_float_array(x, name).ravel()
    if x.size < min_n:
        raise InputError(f"{name} has {x.size} values; a stable fit needs at least {min_n}")
    if np.ptp(x) == 0:
        raise InputError(f"{name} is constant ({x[0]}); a stable law cannot be fitted")
    return x


def _degenerate(x, min_n):
    """Why no stable law is fitted to ``x`` ("" when one is)."""
    if x.size < max(min_n, 10):
        return f"too few samples (n = {x.size} < {max(min_n, 10)}): γ is not reported"
    if np.ptp(x) == 0:
        return f"constant sample (every value is {x[0]:g}): no stable law is fitted"
    q05, q25, q75, q95 = np.percentile(x, [5, 25, 75, 95])
    if q75 == q25 or q95 == q05:
        return ("more than half of the values are equal (a quantile range of the estimators "
                "is 0): no stable law is fitted")
    return ""


def _mcculloch(q, beta=None):
    """McCulloch's estimator from quantile rows ``q`` = (p05, p25, p50, p75, p95), shape (B, 5)."""
    p05, p25, p50, p75, p95 = q.T
    iqr = np.maximum(p75 - p25, np.finfo(float).tiny)
    nu_a = (p95 - p05) / iqr
    nu_b = (p95 + p05 - 2 * p50) / np.maximum(p95 - p05, np.finfo(float).tiny)
    sb = np.where(nu_b < 0, -1.0, 1.0)
    pts = np.column_stack([np.clip(nu_a, _NU_ALPHA[0], _NU_ALPHA[-1]), np.clip(np.abs(nu_b), 0, 1)])
    gauss = nu_a < _NU_ALPHA[0]
    alpha = np.where(gauss, 2.0, np.clip(_PSI1(pts), 0.5, 2.0))
    if beta is None:
        b = np.where(gauss, 0.0, np.clip(sb * _PSI2(pts), -1.0, 1.0))
    else:
        b = np.full(alpha.shape, float(beta))
    ab = np.column_stack([alpha, np.abs(b)])
    c = iqr / _PHI3(ab)
    zeta = p50 + c * np.where(b < 0, -1.0, 1.0) * _PHI5(ab)
    tan = np.tan(np.pi * alpha / 2)
    delta = np.where(alpha == 1.0, zeta, zeta - b * c * np.where(alpha == 2.0, 0.0, tan))
    return alpha, b, c, delta


def stable_quantile_estimate(x, beta=None):
    """McCulloch's (1986) quantile estimate of a stable law (S1 parameters).

    Provenance: literature (McCulloch, Commun. Stat. Simul. 15, 1109 (1986)).

    Parameters
    ----------
    x : array_like
        Sample.
    beta : float, optional
        Fix the skewness (e.g. 1 for a totally skewed law); then only γ comes
        from the quantile table and scale/location use the fixed β.

    Returns
    -------
    gamma, beta, scale, loc : float
        Valid for 0.5 ≤ γ ≤ 2 (the range of McCulloch's tables).

    Examples
    --------
    >>> from scipy.stats import levy_stable
    >>> x = levy_stable.rvs(1.5, 0.0, size=20000, random_state=1)
    >>> g, b, c, d = stable_quantile_estimate(x)
    >>> abs(g - 1.5) < 0.05 and abs(c - 1) < 0.05
    True
    """
    x = _check_sample(x)
    q = np.percentile(x, [5, 25, 50, 75, 95])[None, :]
    return tuple(float(v[0]) for v in _mcculloch(q, beta))


_CF_T = np.linspace(0.1, 1.0, 10)


def _cf_regress(phi, beta=None):
    """Regressions on the empirical CF ``phi`` (B, K) of standardised samples at ``_CF_T``.

    Returns exponent, skewness, scale and location (standardised units), shape (B,).
    """
    t = _CF_T
    y = np.log(-np.log(np.clip(np.abs(phi) ** 2, 1e-300, 1 - 1e-12)))
    X = np.column_stack([np.ones_like(t), np.log(t)])
    icpt, slope = np.linalg.lstsq(X, y.T, rcond=None)[0]
    a = np.clip(slope, 0.1, 2.0)
    c1 = (np.exp(icpt) / 2) ** (1 / a)
    ang = np.unwrap(np.angle(phi), axis=1)
    tan = np.where(np.abs(a - 1) < 1e-9, 0.0, np.tan(np.pi * a / 2))
    k = (c1[:, None] * t) ** a[:, None] * tan[:, None]
    tt, tk, kk = t @ t, k @ t, np.sum(k * k, axis=1)
    ta, ka = ang @ t, np.sum(k * ang, axis=1)
    if beta is None:
        det = tt * kk - tk**2
        ok = det > 1e-12 * tt * np.maximum(kk, 1e-300)
        safe = np.where(ok, det, 1.0)
        b = np.where(ok, np.clip((tt * ka - tk * ta) / safe, -1, 1), 0.0)
    else:
        b = np.full(a.shape, float(beta))
    d = (ta - b * tk) / tt
    return a, b, c1, d


def _cf_fit(x, beta=None, n_iter=2):
    """Point estimate: McCulloch start, then ``n_iter`` re-standardised CF regressions."""
    a, b, c, d = stable_quantile_estimate(x, beta)
    for _ in range(n_iter):
        z = (x - d) / c
        phi = np.exp(1j * np.outer(z, _CF_T)).mean(axis=0)[None, :]
        a1, b1, c1, d1 = (float(v[0]) for v in _cf_regress(phi, beta))
        a, b, d, c = a1, b1, d + c * d1, c * c1
    return a, b, c, d


def _cf_bootstrap(x, point, beta, n_boot, g, chunk=25):
    """Bootstrap replicates of the CF estimate, vectorised: resampling counts times the
    CF terms of the sample standardised by the point estimate."""
    a, b, c, d = point
    E = np.exp(1j * np.outer((x - d) / c, _CF_T))  # (n, K)
    # two real products, not one integer-by-complex one: numpy sends that to a multithreaded
    # complex BLAS product whose thread start-up costs ~100x the arithmetic at these sizes
    Er, Ei = np.ascontiguousarray(E.real), np.ascontiguousarray(E.imag)
    out = []
    for s in range(0, n_boot, chunk):
        m = min(chunk, n_boot - s)
        idx = g.integers(0, x.size, size=(m, x.size)) + np.arange(m)[:, None] * x.size
        counts = np.bincount(idx.ravel(), minlength=m * x.size).reshape(m, x.size).astype(float)
        phi = (counts @ Er + 1j * (counts @ Ei)) / x.size
        a1, b1, c1, d1 = _cf_regress(phi, beta)
        out.append(np.column_stack([a1, b1, c * c1, d + c * d1]))
    return np.vstack(out)


def stable_cf_estimate(x, beta=None):
    """Characteristic-function regression estimate (Koutrouvelis 1980), S1 parameters.

    Provenance: literature (Koutrouvelis, JASA 75, 918 (1980)), in a simplified fixed-grid form
    of granet's own.

    Starts from :func:`stable_quantile_estimate` and regresses
    :math:`\\log(-\\log|\\hat\\phi(t)|^2)` on :math:`\\log t` (exponent, scale) and the
    phase of :math:`\\hat\\phi` (location, skewness) on a fixed grid of t for the
    standardised sample; two passes.

    Returns
    -------
    gamma, beta, scale, loc : float

    Examples
    --------
    >>> from scipy.stats import levy_stable
    >>> x = levy_stable.rvs(1.2, 0.5, size=20000, random_state=2)
    >>> g, b, c, d = stable_cf_estimate(x)
    >>> abs(g - 1.2) < 0.05
    True
    """
    x = _check_sample(x)
    return _cf_fit(x, beta)


def _mle(x, beta=None):
    """scipy's maximum-likelihood fit (γ, β, c, δ); NaN where its optimiser or integrals fail."""
    import warnings

    from scipy.stats import levy_stable

    kw = {} if beta is None else {"fbeta": float(beta)}
    try:
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore")   # scipy's integration and optimiser warnings
            a, b, d, c = levy_stable.fit(x, **kw)
    except (RuntimeError, ValueError, FloatingPointError, OverflowError):
        return (np.nan,) * 4
    return float(a), float(b), float(c), float(d)


def _cf_terms(Z):
    """exp(i Z t) on the grid t = 0.1, 0.2, …, 1 (``_CF_T``) as powers of exp(0.1 i Z)."""
    e1 = np.exp(1j * _CF_T[0] * Z)
    return np.cumprod(np.broadcast_to(e1[..., None], Z.shape + (_CF_T.size,)), axis=-1)


def cf_fit_rows(X, beta=None, chunk=2_000_000):
    """CF estimates of every row of a (B, n) array, vectorised -> (B, 4) (the refits of the
    parametric bootstrap; equal to ``_cf_fit`` per row to ~1e-10)."""
    X = np.asarray(X, float)
    out = np.empty((X.shape[0], 4))
    step = max(1, chunk // max(X.shape[1] * _CF_T.size, 1))
    for s in range(0, X.shape[0], step):
        R = X[s:s + step]
        q = np.percentile(R, [5, 25, 50, 75, 95], axis=1).T
        a, b, c, d = _mcculloch(q, beta)
        for _ in range(2):
            with np.errstate(over="ignore", invalid="ignore"):   # a degenerate replicate: c ~ 0
                phi = _cf_terms((R - d[:, None]) / c[:, None]).mean(axis=1)
            a1, b1, c1, d1 = _cf_regress(phi, beta)
            a, b, d, c = a1, b1, d + c * d1, c * c1
        out[s:s + step] = np.column_stack([a, b, c, d])
    return out


def _stable_refit(method, beta):
    """The estimator of ``method`` applied to every row of a (B, n) array -> (B, 4)."""
    if method == "quantile":
        def fit(X):
            q = np.percentile(X, [5, 25, 50, 75, 95], axis=1).T
            return np.column_stack(_mcculloch(q, beta))
    elif method == "cf":
        def fit(X):
            return cf_fit_rows(X, beta)
    else:
        def fit(X):
            return np.array([_mle(r, beta) for r in X])
    return fit


def _cms(a, b, V, W, logs=None):
    """Standard S1 stable variates (scale 1, location 0) by Chambers, Mallows & Stuck (1976),
    in Weron's (1996) form: ``a``, ``b`` of shape (B, 1), uniforms V ~ U(-π/2, π/2) and
    W ~ Exp(1) of shape (m,) or (B, m).

    ``logs``: ``(log cos V, log W)``, precomputed when the same uniforms serve many rows or
    calls; the two powers are then one exponential, ``exp(((1 - γ)/γ)(log cos(V - γ(V + B))
    - log W) - log cos(V)/γ)`` (the same variates to ~1e-15, a third less work)."""
    a = np.asarray(a, float)
    b = np.asarray(b, float)
    one = np.abs(a - 1) < 1e-9
    aa = np.where(one, 0.5, a)  # placeholder where γ = 1 (other branch used)
    t = np.tan(np.pi * aa / 2)
    B = np.arctan(b * t) / aa
    S = (1 + (b * t) ** 2) ** (1 / (2 * aa))
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        if one.all():   # each branch only where it is used (the same values, half the work)
            x = None
        elif logs is not None:
            u = aa * (V + B)
            x = S * np.sin(u) * np.exp(((1 - aa) / aa) * (np.log(np.cos(V - u)) - logs[1])
                                       - logs[0] / aa)
        else:
            x = (S * np.sin(aa * (V + B)) / np.cos(V) ** (1 / aa)
                 * (np.cos(V - aa * (V + B)) / W) ** ((1 - aa) / aa))
        if not one.any():
            return x
        h = np.pi / 2 + b * V
        x1 = (2 / np.pi) * (h * np.tan(V) - b * np.log((np.pi / 2) * W * np.cos(V) / h))
    return x1 if x is None else np.where(one, x1, x)


def _stable_draw(th, V, W):
    """S1 variates with parameters rows ``th`` (B, 4) = (γ, β, c, δ) from uniforms V, W."""
    a, b, c, d = (th[:, k, None] for k in range(4))
    z = _cms(a, b, V, W)
    one = np.abs(a - 1) < 1e-9
    return c * z + d + np.where(one, (2 / np.pi) * b * c * np.log(c), 0.0)


def _uniforms(g, size):
    return g.uniform(-np.pi / 2, np.pi / 2, size), g.standard_exponential(size)


def _stable_cdf(m, g):
    """Model CDF from a reference sample of the standardised law, drawn from one fixed set
    of uniforms (common random numbers: the statistic is a smooth function of the
    parameters, and the data and the bootstrap samples see the same reference noise)."""
    V, W = _uniforms(g, m)
    logs = np.log(np.cos(V)), np.log(W)   # shared by every row and call

    def cdf(X, th):
        ref = np.sort(_cms(th[:, 0, None], th[:, 1, None], V, W, logs), axis=1)
        return _reference_cdf(ref, X, th, m)
    return cdf


def _reference_cdf(ref, X, th, m):
    """Each row of ``X`` through the empirical CDF of its row of ``ref`` (sorted standard variates
    of size m), shifted and scaled by that row's ``th`` = (α, β, c, δ)."""
    c, d = th[:, 2, None], th[:, 3, None]
    one = np.abs(th[:, 0, None] - 1) < 1e-9
    shift = d + np.where(one, (2 / np.pi) * th[:, 1, None] * c * np.log(c), 0.0)
    Z = (X - shift) / c
    return np.stack([np.searchsorted(r, z, side="right") for r, z in zip(ref, Z)]) / m


def _fresh_cdf(m, g):
    """Model CDF from a new reference sample of size m for every row (the null of a
    subsampled bootstrap: its Monte-Carlo error is drawn afresh with each sample)."""
    def cdf(X, th):
        V, W = _uniforms(g, (X.shape[0], m))
        ref = np.sort(_cms(th[:, 0, None], th[:, 1, None], V, W), axis=1)
        return _reference_cdf(ref, X, th, m)
    return cdf


def _stable_gof(x, point, method, beta, n_gof, g, size=None):
    a, b, c, d = point
    m = int(min(max(10000, 2 * x.size), 100000))
    null_cdf = None
    if size is not None and size < x.size:
        # The data's KS distance is to a Monte-Carlo CDF of m values, whose error adds to the
        # sample's a term of relative size sqrt(n / m). The smaller bootstrap samples (size s)
        # get references of s m / n values, drawn afresh for each, so that sqrt(s) D* carries
        # the same term in law as sqrt(n) D (granet's own construction).
        null_cdf = _fresh_cdf(max(int(round(size * m / x.size)), 100), g)

    def sample(th, size, gen):
        return _stable_draw(np.asarray(th, float)[None, :], *_uniforms(gen, size))

    def ppf(p):
        return stable_ppf(p, a, b, loc=d, scale=c)

    fit = _stable_refit(method, beta)
    return gof_columns(x, fit, _stable_cdf(m, g), sample, ppf, n_gof, g, size=size,
                       null_cdf=null_cdf)


def _cdf_quiet(z, a, b):
    """scipy's S1 CDF of the standardised law, its integration warnings kept from the user."""
    import warnings

    from scipy.stats import levy_stable

    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore")
        return float(levy_stable.cdf(z, a, b))


def _invert_cdf(p, a, b, tol=1e-9, max_doublings=60):
    """The standardised quantile at ``p`` by bracketing and bisecting scipy's CDF (NaN if none)."""
    from scipy.optimize import brentq

    def f(z):
        return _cdf_quiet(z, a, b) - p

    lo, hi = -1.0, 1.0
    for _ in range(max_doublings):
        flo = f(lo)
        if not np.isfinite(flo) or flo <= 0:
            break
        lo *= 2
    for _ in range(max_doublings):
        fhi = f(hi)
        if not np.isfinite(fhi) or fhi >= 0:
            break
        hi *= 2
    if not (np.isfinite(flo) and np.isfinite(fhi)) or flo > 0 or fhi < 0:
        return np.nan
    try:
        z = brentq(f, lo, hi, xtol=tol * max(1.0, abs(lo), abs(hi)), rtol=4 * np.finfo(float).eps,
                   maxiter=500)
    except (RuntimeError, ValueError):
        return np.nan
    return z if abs(f(z)) <= 1e-6 * max(p, 1 - p) + 1e-12 else np.nan


def stable_ppf(p, gamma, beta, loc=0.0, scale=1.0):
    r"""Quantiles of the S1 stable law, NaN where scipy's CDF cannot give them.

    scipy's ``levy_stable.ppf`` brackets the root in a fixed interval and can
    fail to converge deep in the lighter tail of a skewed law (e.g. the
    0.1 % quantile at γ ≈ 1.15, β ≈ 0.66 raises ``RuntimeError``). Here each
    quantile is scipy's where it converges and checks against the CDF
    (:math:`|F(q) - p| \le 10^{-6}`); otherwise the CDF is inverted by doubling the
    bracket and bisecting (Brent); a quantile the CDF cannot bracket is NaN
    (never an exception). scipy's integration warnings do not reach the user.

    Parameters
    ----------
    p : array_like
        Probabilities in (0, 1).
    gamma, beta, loc, scale : float
        S1 parameters (γ, β, δ, c), as in :func:`fit_stable`.

    Returns
    -------
    ndarray
        Quantiles, NaN where none could be computed.

    Examples
    --------
    >>> q = stable_ppf([0.001, 0.5, 0.999], 1.154997608596303, 0.6633090100250184)
    >>> bool(q[0] < q[1] < q[2])
    True
    >>> bool(abs(stable_ppf(0.5, 2.0, 0.0)[0]) < 1e-9)
    True
    """
    import warnings

    from scipy.stats import levy_stable

    p = np.atleast_1d(np.asarray(p, float))
    z = np.full(p.shape, np.nan)
    for k, pk in enumerate(p):
        if not 0 < pk < 1:
            continue
        try:
            with warnings.catch_warnings(), np.errstate(all="ignore"):
                warnings.simplefilter("ignore")
                zk = float(levy_stable.ppf(pk, gamma, beta))
        except (RuntimeError, ValueError, OverflowError):
            zk = np.nan
        if not (np.isfinite(zk) and abs(_cdf_quiet(zk, gamma, beta) - pk)
                <= 1e-6 * max(pk, 1 - pk) + 1e-12):
            zk = _invert_cdf(pk, gamma, beta)
        z[k] = zk
    return loc + scale * z


def fit_stable(x, method="cf", beta=None, n_boot=200, ci=0.95, seed=None, n_gof=100,
               min_n=MIN_STABLE, gof_size=None):
    """Fit a Lévy-stable law, with bootstrap intervals and a goodness-of-fit test.

    Provenance: the law is the paper's Eq. (17); the estimators are McCulloch (1986),
    Koutrouvelis (1980) and scipy's MLE; the goodness of fit is a parametric-bootstrap KS test
    (Stute et al. 1993) and the Hill (1975) index.

    The law is the paper's Eq. (17) (see the module docstring for the
    parameterisation); the estimators are from the literature. The fit is
    only a description of the data if the goodness of fit says so: read
    ``ks_pvalue``, the tail quantiles and ``tail_evidence`` before quoting γ.

    Parameters
    ----------
    x : array_like
        Sample (e.g. the normalised weights of one layer).
    method : {"cf", "quantile", "mle"}
        ``"cf"`` (default: characteristic-function regression,
        :func:`stable_cf_estimate`), ``"quantile"`` (McCulloch 1986; fastest,
        but its tables bias β for strongly skewed laws, e.g. +0.08 at γ = 1.2,
        β = 0.8) or ``"mle"`` (scipy's ``levy_stable.fit``; about a minute
        for 300 values, use few replicates). Bootstrap replicates of the first
        two are vectorised.
    beta : float, optional
        Fix the skewness; ``beta=1`` gives the totally skewed laws natural for
        positive weights.
    n_boot : int
        Bootstrap replicates (0: no intervals, columns ``*_lo``/``*_hi`` NaN).
    ci : float
        Confidence level of the intervals.
    seed : int or Generator, optional
    n_gof : int
        Parametric-bootstrap samples of the KS test (0: statistic only,
        p-value NaN). Each is drawn from the fitted law and refitted with the
        same ``method``.
    gof_size : int, optional
        Size of the KS test's bootstrap samples (default: the sample's own). A smaller size
        s tests √n D against √s D* (the statistic's asymptotic law,
        :mod:`granet.analysis._gof`); the Monte-Carlo reference CDF of each
        bootstrap sample then has s·m/n values (m that of the data, 2n clipped to
        [10⁴, 10⁵]), drawn afresh per sample, so that its error enters both statistics alike.
    min_n : int
        Smallest sample for which γ is reported (default 200, and never
        below 10); a smaller sample, a constant one, or one whose central
        quantile ranges vanish (more than half of the values equal) gives a
        row of NaN with ``note`` saying why, never an exception.

    Returns
    -------
    DataFrame, one row
        ``n`` (sample size), ``method``, ``gamma`` (exponent γ), ``beta``,
        ``scale`` (c), ``loc`` (S1 location δ), ``loc0`` (S0 location
        δ + βc·tan(πγ/2), well defined near γ = 1 where δ is not), each with
        ``_lo``/``_hi`` bootstrap bounds; goodness of fit: ``ks_stat`` (KS
        distance to the fitted law), ``ks_pvalue`` (parametric bootstrap),
        ``n_gof``, observed and fitted quantiles ``q_obs_0_1``,
        ``q_fit_0_1``, ``q_obs_1``, ``q_fit_1``, ``q_obs_99``, ``q_fit_99``,
        ``q_obs_99_9``, ``q_fit_99_9`` (at 0.1 %, 1 %, 99 %, 99.9 %),
        ``hill``, ``hill_lo``, ``hill_hi``, ``hill_k`` (Hill tail index with
        k = ⌊√n⌋, :func:`hill_estimator`), ``tail_evidence`` (verdict, e.g. "no
        evidence for a heavy tail") and ``note`` (too few samples, a constant
        or degenerate sample; fitted law with mass on negative values of a
        positive sample; a fitted quantile that could not be computed, NaN).

    Examples
    --------
    >>> from scipy.stats import levy_stable
    >>> x = levy_stable.rvs(1.5, 0.5, size=5000, random_state=3)
    >>> row = fit_stable(x, seed=0, n_gof=20).iloc[0]
    >>> bool(row.gamma_lo < 1.5 < row.gamma_hi), bool(row.ks_pvalue > 0.05)
    (True, True)
    >>> fit_stable(x[:50], n_boot=0).note[0]
    'too few samples (n = 50 < 200): γ is not reported'
    """
    if method not in ("quantile", "cf", "mle"):
        raise InputError(f"method must be 'quantile', 'cf' or 'mle', got {method!r}")
    if beta is not None and not -1 <= beta <= 1:
        raise InputError(f"beta must lie in [-1, 1], got {beta}")
    if not 0 < ci < 1:
        raise InputError(f"ci must lie in (0, 1), got {ci}")
    x = as_float_array(x, "sample").ravel()
    note = _degenerate(x, min_n)
    if note:
        row = {c: np.nan for c in _COLUMNS}
        row.update(empty_gof(note), n=x.size, method=method, note=note)
        return pd.DataFrame([row], columns=_COLUMNS)
    est = {"quantile": stable_quantile_estimate, "cf": stable_cf_estimate, "mle": _mle}[method]
    point = est(x, beta=beta)
    if not np.isfinite(point).all():
        note = f"the {method} estimator did not converge on this sample: γ is not reported"
        row = {c: np.nan for c in _COLUMNS}
        row.update(empty_gof(note), n=x.size, method=method, note=note)
        return pd.DataFrame([row], columns=_COLUMNS)
    bounds = np.full((5, 2), np.nan)
    n_boot = int(n_boot)
    g = rng(seed)
    if n_boot > 0:
        idx = g.integers(0, x.size, size=(n_boot, x.size)) if method != "cf" else None
        if method == "quantile":
            q = np.percentile(x[idx], [5, 25, 50, 75, 95], axis=1).T
            reps = np.column_stack(_mcculloch(q, beta))
        elif method == "cf":
            reps = _cf_bootstrap(x, point, beta, n_boot, g)
        else:
            reps = np.array([est(x[i], beta=beta) for i in idx])
        reps = np.column_stack([reps, _loc0(*reps.T)])
        lo = 100 * (1 - ci) / 2
        ok = np.isfinite(reps).all(axis=1)   # replicates an estimator could not fit are left out
        bounds = (np.percentile(reps[ok], [lo, 100 - lo], axis=0).T if ok.sum() >= 2
                  else np.full((5, 2), np.nan))
    gof = _stable_gof(x, point, method, beta, int(n_gof), g, size=gof_size)
    point = tuple(point) + (float(_loc0(*point)),)
    row = {"n": x.size, "method": method}
    for k, name in enumerate(("gamma", "beta", "scale", "loc", "loc0")):
        row[name] = point[k]
        row[name + "_lo"], row[name + "_hi"] = bounds[k]
    row.update(gof)
    row["note"] = _fit_note(x, gof)
    return pd.DataFrame([row], columns=_COLUMNS)


def _fit_note(x, gof, why="scipy's stable CDF does not bracket them"):
    """The ``note`` of a stable fit of ``x`` with goodness-of-fit columns ``gof``."""
    notes = []
    if x.min() >= 0 and gof["q_fit_0_1"] < 0:
        notes.append("the fitted law puts mass on negative values of a non-negative sample")
    missing = [k[6:].replace("_", ".") + " %" for k in gof if k.startswith("q_fit_")
               and not np.isfinite(gof[k])]
    if missing:
        notes.append("fitted quantile(s) at " + ", ".join(missing) + f" could not be computed "
                     f"({why}): NaN")
    return "; ".join(notes)
