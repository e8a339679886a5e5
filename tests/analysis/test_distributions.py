"""Weight distributions: normalisation, the q-model Gamma law, tails, load concentration."""

import math

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from hypothesis import given, settings
from hypothesis import strategies as st

import granet as gn
import granet.analysis as ga
from granet import InputError


def qmodel_lattice(width, depth, n, seed, w0_top=None):
    """q-model on a periodic lattice: site (r, x) passes uniform-simplex fractions to
    n sites of row r+1; returns (transmission, row index)."""
    g = np.random.default_rng(seed)
    idx = np.arange(width * depth).reshape(depth, width)
    x = np.arange(width)
    offs = np.arange(n) - (n - 1) // 2
    src = np.repeat(idx[:-1].ravel(), n)
    dst = np.concatenate([idx[r + 1][(x[:, None] + offs) % width].ravel() for r in range(depth - 1)])
    q = g.dirichlet(np.ones(n), size=(depth - 1) * width).ravel()
    w0 = np.zeros(width * depth)
    w0[idx[0]] = g.gamma(n, 1.0 / n, width) if w0_top is None else w0_top
    on_floor = np.zeros(width * depth, bool)
    on_floor[idx[-1]] = True
    T = gn.Transmission.from_arrays(width * depth, src, dst, q, w0=w0, on_floor=on_floor)
    return T, np.repeat(np.arange(depth), width)


def solve(T):
    """Independent solution w = (I - Q^T)^-1 w0 by a sparse direct solve."""
    A = sp.identity(T.n_grains, format="csc") - T.matrix.T.tocsc()
    return spla.spsolve(A, T.w0)


@pytest.mark.parametrize("n", [2, 3])
def test_qmodel_gamma_law_is_stationary(n):
    # Gamma(N, 1/N) i.i.d. on the top row is an exact stationary law (beta-gamma algebra)
    T, row = qmodel_lattice(4000, 30, n, seed=n)
    w = solve(T)
    v = ga.normalised_weights(w, row)
    pooled = v[row >= 1]
    fit = ga.fit_gamma(pooled, n_boot=0, n_gof=0).iloc[0]
    assert abs(fit.k - n) / n < 0.05
    assert abs(pooled.var() - 1 / n) < 0.05 / n
    h = ga.weight_histogram(w[row >= 1], row[row >= 1], bins=30, range=(0, 3))
    assert np.max(np.abs(h.pdf - ga.qmodel_pdf(h.v, n))) < 0.05
    # ... and the comparison is sharp enough to reject the neighbouring law
    assert np.max(np.abs(h.pdf - ga.qmodel_pdf(h.v, n + 1))) > 0.1


def test_fit_layers_counts_and_means_per_layer():
    # (the q-model's <w> = depth is checked once, in tests/generate/test_qmodel.py)
    T, row = qmodel_lattice(50, 20, 2, seed=0)
    w = solve(T)
    t = ga.fit_layers(w, row, n_boot=0, n_gof=0)
    assert t.layer.tolist() == list(range(20))
    assert t.n_grains.tolist() == [50] * 20
    np.testing.assert_allclose(t.mean_w, [w[row == a].mean() for a in range(20)], rtol=1e-12)


def test_qmodel_pdf_is_gamma_density():
    v = np.linspace(0.01, 5, 500)
    for n in (1, 2, 3, 5):
        exact = n**n / math.factorial(n - 1) * v ** (n - 1) * np.exp(-n * v)
        assert np.allclose(ga.qmodel_pdf(v, n), exact, rtol=1e-12)
    with pytest.raises(InputError):
        ga.qmodel_pdf(v, 0)


def test_normalised_weights_unreached_are_nan():
    v = ga.normalised_weights([2.0, 4.0, 7.0, 0.0, 0.0], [0, 0, -1, 1, 1])
    assert v[:2].tolist() == [2 / 3, 4 / 3]
    assert np.isnan(v[2:]).all()
    with pytest.raises(InputError, match="differ"):
        ga.normalised_weights([1.0, 2.0], [0])


def test_histogram_normalised_per_layer():
    g = np.random.default_rng(1)
    w = g.exponential(1.0, 3000)
    lay = np.repeat([0, 1, 2], 1000)
    h = ga.weight_histogram(w, lay, bins=25, per_layer=True)
    edges = np.linspace(0.0, max((w[lay == a] / w[lay == a].mean()).max() for a in range(3)), 26)
    for a, grp in h.groupby("layer"):
        # counts of v = w / <w>_layer in the common bins, by numpy on the layer's own grains
        v = w[lay == a] / w[lay == a].mean()
        np.testing.assert_allclose(grp.v_lo, edges[:-1], rtol=1e-12)
        np.testing.assert_array_equal(grp["count"], np.histogram(v, edges)[0])
        np.testing.assert_allclose(grp.pdf, np.histogram(v, edges, density=True)[0], rtol=1e-12)
    hl = ga.weight_histogram(w, bins=10, log=True, range=(0.01, 10))
    assert np.allclose(np.diff(np.log(hl.v_lo)), np.log(10) * 3 / 10)


def test_exponential_tail_recovers_decay():
    x = 1 + np.random.default_rng(2).exponential(0.7, 5000)
    r = ga.fit_exponential_tail(np.r_[np.full(100, 0.5), x], v_min=1.0, seed=0).iloc[0]
    assert r.n_tail == 5000
    assert r.decay_lo < 0.7 < r.decay_hi and r.ks_pvalue > 0.01
    short = ga.fit_exponential_tail([0.1, 0.2, 1.5], v_min=1.0).iloc[0]
    assert short.n_tail == 1 and np.isnan(short.decay) and "above v_min" in short.note


def test_lorenz_and_concentration_known_values():
    # one carrier of all load among 10 grains
    w = np.r_[10.0, np.zeros(9)]
    c = ga.load_concentration(w, top=(0.1, 0.5)).iloc[0]
    assert c.participation == pytest.approx(0.1) and c.n_eff == pytest.approx(1.0)
    assert c["top_0.1"] == 1.0 and c.gini == pytest.approx(0.9)
    lc = ga.lorenz_curve(w)
    assert lc.load_fraction.iloc[1] == 1.0 and lc.load_fraction.iloc[0] == 0.0
    t = ga.load_concentration(np.r_[np.ones(4), 1.0, 3.0], [0, 0, 0, 0, 1, 1], top=(0.5,))
    assert t.layer.tolist() == [0, 1]
    assert t.participation.tolist() == pytest.approx([1.0, 16 / 20])
    assert t["top_0.5"].tolist() == pytest.approx([0.5, 0.75])


@settings(max_examples=40, deadline=None)
@given(st.lists(st.floats(0.0, 1e3), min_size=2, max_size=60).filter(lambda w: sum(w) > 1e-6))
def test_concentration_invariants(w):
    c = ga.load_concentration(w, top=(0.2,)).iloc[0]
    n = len(w)
    assert 1 / n - 1e-9 <= c.participation <= 1 + 1e-9
    assert -1e-9 <= c.gini <= 1 - 1 / n + 1e-9
    assert c["top_0.2"] >= 0.2 * math.ceil(0.2 * n) / math.ceil(0.2 * n) * (math.ceil(0.2 * n) / n) - 1e-9
    lc = ga.lorenz_curve(w).load_fraction.to_numpy()
    assert np.all(np.diff(lc) >= -1e-12) and np.all(np.diff(lc, 2) <= 1e-9)
    # scale invariance
    c2 = ga.load_concentration(np.asarray(w) * 7.5, top=(0.2,)).iloc[0]
    assert c2.participation == pytest.approx(c.participation)


def test_fit_layers_columns_and_small_layers():
    g = np.random.default_rng(0)
    w = np.r_[g.gamma(2.0, 1.0, 400), [1.0, 2.0]]
    lay = np.r_[np.zeros(400, int), [1, 1]]
    t = ga.fit_layers(w, lay, n_boot=20, seed=0, n_gof=0)
    assert list(t.layer) == [0, 1]
    assert np.isnan(t.gamma.iloc[1]) and np.isfinite(t.gamma.iloc[0])
    assert {"gamma_lo", "gamma_hi", "beta", "scale", "loc", "var_v", "mean_w"} <= set(t.columns)
    # Gamma(2, 1) normalised to mean 1 is Gamma(2, 1/2): tail beyond 1 decays over ~ 0.5-0.6
    assert 0.4 < t.tail_decay.iloc[0] < 0.8 and np.isnan(t.tail_decay.iloc[1])


@pytest.mark.parametrize("dim,n,width", [(2, 2, 4000), (3, 3, 64), (3, 4, 64)])
def test_qmodel_generator_pipeline_pooled_fit(dim, n, width):
    # the generators' q-model, granet's propagation and layers: pooled P(v) is Gamma(N, 1/N)
    depth = 25
    m = width ** (dim - 1)
    g = np.random.default_rng(dim * 10 + n)
    w0 = np.zeros(m * depth)
    w0[:m] = g.gamma(n, 1.0 / n, m)
    pk, T = gn.generate.qmodel(width, depth, supports=n, dim=dim, seed=n, w0=w0)
    lay = gn.layers(T.contacts, T, load_set=np.arange(m))
    assert lay.n_layers == depth
    w = gn.propagate(T).weights
    v = ga.normalised_weights(w, lay)
    fit = ga.fit_gamma(v[lay.layer >= 1], n_boot=0, n_gof=0).iloc[0]
    assert abs(fit.k - n) / n < 0.05
    h = ga.weight_histogram(w[lay.layer >= 1], lay.layer[lay.layer >= 1], bins=30, range=(0, 3))
    assert np.max(np.abs(h.pdf - ga.qmodel_pdf(h.v, n))) < 0.06
