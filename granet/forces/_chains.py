"""Convergence diagnostics of several Markov chains: effective sample size and R-hat (private).

Both follow Vehtari, Gelman, Simpson, Carpenter & Bürkner, "Rank-normalization,
folding, and localization: an improved R-hat for assessing convergence of MCMC",
Bayesian Analysis 16, 667 (2021), on the raw values (no rank normalisation):

- :func:`ess`: the multi-chain effective sample size, with the autocorrelation
  combined over the chains and the sum truncated by Geyer's initial monotone
  sequence (Geyer, Statistical Science 7, 473, 1992);
- :func:`rhat`: the split potential scale reduction factor (Gelman et al.,
  Bayesian Data Analysis, 3rd ed., 2013): each chain cut into halves, then
  sqrt of the pooled over the within-chain variance.

Arrays are ``(chains, draws, observables)``; a constant observable has ESS
equal to the number of draws and R-hat 1.
"""

import numpy as np

__all__ = ["ess", "rhat"]


def _autocov(x):
    """(chains, n, p) → autocovariance of each chain at lags 0..n-1 (biased, FFT)."""
    n = x.shape[1]
    y = x - x.mean(axis=1, keepdims=True)
    f = np.fft.rfft(y, n=2 * n, axis=1)
    return np.fft.irfft(f * np.conj(f), n=2 * n, axis=1)[:, :n] / n


def ess(x):
    """Effective sample size of each observable of ``x`` (chains, draws, observables)."""
    x = np.asarray(x, float)
    m, n, p = x.shape
    total = float(m * n)
    if n < 4:
        return np.full(p, total)
    acov = _autocov(x)                                   # (m, n, p)
    w = acov[:, 0].mean(axis=0) * n / (n - 1.0)          # within-chain variance
    var_plus = w * (n - 1.0) / n
    if m > 1:
        var_plus = var_plus + x.mean(axis=1).var(axis=0, ddof=1)
    live = var_plus > 0
    safe = np.where(live, var_plus, 1.0)
    rho = 1.0 - (w - acov.mean(axis=0)) / safe           # (n, p), rho[0] = 1
    rho[0] = 1.0
    pairs = rho[: 2 * (n // 2)].reshape(n // 2, 2, p).sum(axis=1)   # Γ_k = ρ_2k + ρ_2k+1
    # initial positive sequence (stop at the first Γ_k ≤ 0), made monotone (Geyer 1992)
    positive = np.cumprod(pairs > 0, axis=0).astype(bool)
    mono = np.minimum.accumulate(np.where(positive, pairs, np.inf), axis=0)
    mono = np.where(positive, mono, 0.0)
    tau = np.maximum(-1.0 + 2.0 * mono.sum(axis=0), 1.0 / np.log10(total))  # Stan's floor
    out = total / tau
    return np.where(live, out, total)


def rhat(x):
    """Split R-hat of each observable of ``x`` (chains, draws, observables); 1 when constant."""
    x = np.asarray(x, float)
    m, n, p = x.shape
    half = n // 2
    if half < 2:
        return np.full(p, np.nan)
    halves = np.concatenate([x[:, :half], x[:, n - half:]], axis=0)  # (2m, half, p)
    w = halves.var(axis=1, ddof=1).mean(axis=0)
    b = half * halves.mean(axis=1).var(axis=0, ddof=1)
    var_plus = (half - 1.0) / half * w + b / half
    live = w > 0
    return np.where(live, np.sqrt(np.where(live, var_plus, 1.0) / np.where(live, w, 1.0)), 1.0)
