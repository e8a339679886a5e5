"""Chain diagnostics (multi-chain Geyer ESS, split R-hat) against exact values, and the compiled
walks against their plain-Python runs."""

import numpy as np
import pytest
from scipy import stats

from granet import _jit
from granet.forces import _chains
from granet.forces._walks import billiard_block, har_block


def ar1(phi, chains, n, p, seed):
    """Stationary AR(1) chains x_t = φ x_{t-1} + √(1-φ²) ε_t: autocorrelation φ^t, so the
    integrated autocorrelation time is exactly (1 + φ) / (1 − φ)."""
    gen = np.random.default_rng(seed)
    e = gen.standard_normal((chains, n, p))
    x = np.empty_like(e)
    x[:, 0] = e[:, 0]
    s = np.sqrt(1 - phi**2)
    for t in range(1, n):
        x[:, t] = phi * x[:, t - 1] + s * e[:, t]
    return x


@pytest.mark.parametrize("phi", [0.0, 0.8, 0.95, -0.5])
def test_ess_of_ar1_chains(phi):
    x = ar1(phi, 4, 20000, 16, seed=int(100 * abs(phi)))
    exact = 4 * 20000 * (1 - phi) / (1 + phi)
    e = _chains.ess(x)
    assert abs(e.mean() / exact - 1) < 0.05
    assert np.all(np.abs(e / exact - 1) < 0.3)  # the estimator's own spread: ~8 % at φ = 0.95


def test_ess_sees_chains_that_disagree():
    """Four iid chains, one shifted by two standard deviations: the pooled variance counts the
    shift, so the ESS collapses and R-hat exceeds 1.01; without the shift both are fine."""
    gen = np.random.default_rng(3)
    x = gen.standard_normal((4, 2000, 3))
    assert _chains.rhat(x).max() < 1.01 and _chains.ess(x).min() > 0.8 * 8000
    x[0] += 2.0
    assert _chains.rhat(x).min() > 1.1 and _chains.ess(x).max() < 0.2 * 8000


def test_split_rhat_against_its_definition():
    """Split R-hat by the textbook formula (Gelman et al. 2013, BDA3 eq. 11.4), one loop."""
    gen = np.random.default_rng(5)
    x = gen.standard_normal((3, 41, 2)) + np.array([0.0, 0.3, -0.2])[:, None, None]
    for c in range(2):
        halves = [x[j, :20, c] for j in range(3)] + [x[j, 21:, c] for j in range(3)]
        n = 20
        means = np.array([h.mean() for h in halves])
        W = np.mean([h.var(ddof=1) for h in halves])
        B = n * means.var(ddof=1)
        ref = np.sqrt(((n - 1) / n * W + B / n) / W)
        assert _chains.rhat(x)[c] == pytest.approx(ref, rel=1e-12)


def test_constant_and_short_chains():
    x = np.ones((4, 50, 2))
    assert np.array_equal(_chains.ess(x), [200.0, 200.0]) and np.array_equal(_chains.rhat(x), [1.0, 1.0])
    assert np.isnan(_chains.rhat(np.zeros((4, 3, 1)))).all()


def _box(k):
    """G w + h ≥ 0 for the box [-1, 1]^k (2k facets), rotated so that no facet is axis-aligned."""
    q, _ = np.linalg.qr(np.random.default_rng(0).standard_normal((k, k)))
    G = np.vstack([q, -q])
    return np.ascontiguousarray(G), np.ones(2 * k), q


@pytest.mark.parametrize("kernel", ["har", "billiard"])
def test_walks_identical_interpreted_and_uniform_on_a_box(kernel):
    """Bit for bit the same chain compiled and as plain Python; on the box [-1, 1]³ every
    coordinate of the (unrotated) samples is uniform (KS) and every sample is inside."""
    k = 3
    G, h, q = _box(k)
    gen = np.random.default_rng(1)
    n = 3000
    U = gen.standard_normal((n, k))
    R = gen.random(n) * (3.0 if kernel == "billiard" else 1.0)
    runs = []
    for fn in (kernel_fn := {"har": har_block, "billiard": billiard_block}[kernel], _jit.interpreted(kernel_fn)):
        w = np.zeros(k)
        g = h.copy()
        out = np.empty((n // 2, k))
        if kernel == "har":
            got = fn(w, g, G, U, R, 2, out)
        else:
            stats_ = np.zeros(2)
            got = fn(w, g, G, G @ G.T, U, R, 1000, 2, out, stats_)
            assert stats_[0] > n and stats_[1] == 0  # reflections happened, none rejected
        assert got == n // 2
        runs.append((out, w, g))
    assert np.array_equal(runs[0][0], runs[1][0]) and np.array_equal(runs[0][2], runs[1][2])
    out, w, g = runs[0]
    assert np.allclose(g, G @ w + h, atol=1e-9) and (out @ G.T + h >= -1e-12).all()
    y = out @ q.T                                   # box coordinates
    for c in range(k):
        assert stats.kstest(y[:, c], stats.uniform(-1, 2).cdf).pvalue > 1e-3


def test_billiard_without_the_gram_matrix():
    """Above 4000 facets the kernel computes each reflection's column of GW GWᵀ on the fly
    (M empty): the same flights up to rounding (a short run: billiards amplify rounding)."""
    G, h, _ = _box(4)
    gen = np.random.default_rng(2)
    P = gen.standard_normal((40, 4))
    T = gen.random(40) * 3.0
    outs = []
    for M in (G @ G.T, np.zeros((0, 0))):
        out = np.empty((40, 4))
        st = np.zeros(2)
        billiard_block(np.zeros(4), h.copy(), G, M, P, T, 1000, 1, out, st)
        assert st[0] > 40
        outs.append(out)
    assert np.allclose(outs[0], outs[1], atol=1e-9)
