"""The batched per-layer stable fits (fit_layers, method "cf") against fit_stable layer by layer."""

import numpy as np
import pytest

import granet as gn
import granet.analysis as ga
from granet.analysis._distributions import _fit_layers_each
from granet.analysis._gof import TAIL_P
from granet.analysis._stable import _cf_fit, _cms, _uniforms, stable_ppf
from granet.analysis._stable_batch import cf_fit_rows, cf_points


@pytest.fixture(scope="module")
def field():
    pk, K = gn.generate.deposition(6000, width=480, seed=3, progress=False)
    p = np.random.default_rng(5).permutation(pk.n)     # ids randomly permuted
    pk = gn.Packing(pk.centres[p], pk.radii[p], box=pk.box, on_floor=pk.on_floor[p])
    a = ga.fragility_state(pk, gn.contacts(pk), seed=0)
    return np.asarray(a.propagation.weights), a.layering


def test_point_estimates_equal_the_one_sample_estimator():
    g = np.random.default_rng(0)
    xs = [g.standard_cauchy(n) * 0.3 + g.normal(size=n) for n in (50, 200, 333)]
    P = cf_points(xs)
    for x, row in zip(xs, P):
        np.testing.assert_allclose(row, _cf_fit(x), rtol=1e-12, atol=1e-12)
    X = np.sort(g.standard_cauchy((7, 300)), axis=1)
    ref = np.array([_cf_fit(r) for r in X])
    np.testing.assert_allclose(cf_fit_rows(X), ref, rtol=1e-9, atol=1e-10)


def test_fit_layers_agrees_with_fit_stable_per_layer(field):
    w, lay = field
    kw = dict(n_boot=60, n_gof=60, min_grains=200)
    f = ga.fit_layers(w, lay, seed=1, **kw)
    e = _fit_layers_each(w, lay, seed=2, **kw)
    e2 = _fit_layers_each(w, lay, seed=3, **kw)      # the present path's own Monte-Carlo noise
    ok = np.isfinite(e.gamma.to_numpy(float))
    assert ok.sum() >= 15 and np.array_equal(ok, np.isfinite(f.gamma.to_numpy(float)))
    assert set(f.gof_null[ok]) <= {"pooled", "own"} and (f.gof_null[ok] == "pooled").any()
    for c in ("gamma", "beta", "scale", "loc", "loc0", "q_obs_1", "q_obs_99", "hill"):
        np.testing.assert_allclose(f[c][ok], e[c][ok], rtol=1e-10, atol=1e-10)
    for c in ("gamma", "scale", "loc0"):   # interval ends: within the bootstrap's own noise
        for end in ("_lo", "_hi"):
            d_fast = np.abs(f[c + end] - e[c + end])[ok].mean()
            d_noise = np.abs(e2[c + end] - e[c + end])[ok].mean()
            assert d_fast <= 2 * d_noise + 1e-12, (c, end, d_fast, d_noise)
    dp_fast = np.abs(f.ks_pvalue - e.ks_pvalue)[ok].mean()
    dp_noise = np.abs(e2.ks_pvalue - e.ks_pvalue)[ok].mean()
    assert dp_fast <= 1.5 * dp_noise + 0.05, (dp_fast, dp_noise)
    assert np.abs(f.ks_stat - e.ks_stat)[ok].max() < 0.03   # reference-sample noise ~1/sqrt(m)
    for c in ("q_fit_1", "q_fit_99"):   # Monte-Carlo quantiles: within ~0.5 scale of scipy's
        assert (np.abs(f[c] - e[c]) / e.scale)[ok].median() < 0.5


def test_monte_carlo_tail_quantiles_against_scipy():
    """The documented accuracy of the per-layer fitted quantiles (reference of m = 10^4)."""
    V, W = _uniforms(np.random.default_rng(0), 10000)
    for a, b in [(1.6, 0.2), (1.8, 0.6), (1.5, -0.3)]:
        mc = np.quantile(_cms(np.array([[a]]), np.array([[b]]), V, W)[0], TAIL_P)
        ex = stable_ppf(TAIL_P, a, b)
        F = np.array([np.mean(_cms(np.array([[a]]), np.array([[b]]), *_uniforms(
            np.random.default_rng(9), 400000))[0] <= q) for q in mc])
        # the probability at the Monte-Carlo quantile is p within 3 sd of sqrt(p(1-p)/m)
        p = np.asarray(TAIL_P)
        assert np.all(np.abs(F - p) < 3 * np.sqrt(p * (1 - p) / 1e4) + 3 * np.sqrt(p / 4e5))
        assert np.all(np.abs(mc[1:3] - ex[1:3]) < 0.8)


def test_auto_bootstrap_size_and_bad_value(field):
    w, lay = field
    t = ga.fit_layers(w, lay, n_boot="auto", n_gof=0, seed=0)
    assert np.isfinite(t.gamma_lo).any()
    with pytest.raises(gn.InputError, match="n_boot"):
        ga.fit_layers(w, lay, n_boot="many")
