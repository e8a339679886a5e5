"""q-model lattices: exact mean, the Gamma(N, 1/N) fixed point, the Beta(2, 2) variance."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import stats

import granet as gn
from granet.generate import qmodel, qmodel_fractions

LATTICES = [(2, 2), (2, 3), (3, 3), (3, 4)]
LAWS = ["uniform", ("dirichlet", 0.5), ("q0", 0.3), "binary"]


def rows(x, depth):
    return np.asarray(x).reshape(depth, -1)


def row_by_row(T, depth, w0):
    """Independent reference: w_{k+1} = w0_{k+1} + sum over row k of w_j q_ji, row after row."""
    M = T.n_grains // depth
    src, dst, q = np.asarray(T.senders), np.asarray(T.supporters), np.asarray(T.fractions)
    w = np.array(w0, dtype=float).reshape(depth, M)
    for k in range(depth - 1):
        e = (src >= k * M) & (src < (k + 1) * M)
        assert np.all(dst[e] // M == k + 1)  # every transmission goes to the next row
        w[k + 1] += np.bincount(dst[e] - (k + 1) * M, weights=w[k, src[e] - k * M] * q[e],
                                minlength=M)
    return w


@pytest.mark.parametrize("dim, N", LATTICES)
@pytest.mark.parametrize("law", LAWS)
def test_mean_weight_at_depth_d_is_d(dim, N, law):
    width, depth = (12, 9) if dim == 2 else (6, 9)
    pk, T = qmodel(width, depth, supports=N, dim=dim, law=law, seed=4)
    res = gn.propagate(T)
    mean = rows(res.weights, depth).mean(axis=1)
    assert np.allclose(mean, np.arange(1, depth + 1), rtol=1e-12, atol=0)
    assert np.allclose(rows(res.weights, depth), row_by_row(T, depth, np.ones(T.n_grains)),
                       rtol=1e-12)
    assert res.floor.sum() == pytest.approx(T.n_grains, rel=1e-12)


@settings(max_examples=25, deadline=None)
@given(lattice=st.sampled_from(LATTICES), width=st.integers(4, 9), depth=st.integers(1, 8),
       law=st.sampled_from(LAWS + [("beta", 0.5, 3.0)]), seed=st.integers(0, 10**6))
def test_property_rows_conserve_weight(lattice, width, depth, law, seed):
    # any proper weights: row k carries exactly the proper weight of rows 0..k
    dim, N = lattice
    if law[0] == "beta" and N != 2:
        law = "uniform"
    M = width ** (dim - 1)
    w0 = np.random.default_rng(seed).exponential(1.0, M * depth)
    _, T = qmodel(width, depth, supports=N, dim=dim, law=law, seed=seed, w0=w0)
    w = rows(gn.propagate(T).weights, depth)
    assert np.allclose(w.sum(axis=1), np.cumsum(rows(w0, depth).sum(axis=1)), rtol=1e-12)
    assert np.allclose(w, row_by_row(T, depth, w0), rtol=1e-12)


@pytest.mark.parametrize("dim, N", LATTICES)
def test_lattice_geometry(dim, N):
    width, depth = 7, 4
    pk, T = qmodel(width, depth, supports=N, dim=dim, seed=0)
    M = width ** (dim - 1)
    assert np.array_equal(T.supports, np.r_[np.full(M * (depth - 1), N), np.zeros(M, int)])
    assert np.array_equal(T.carried[M:], np.full(M * (depth - 1), N))  # each receives from N
    assert np.array_equal(pk.on_floor, np.arange(pk.n) >= M * (depth - 1))
    # each site lies one unit above the centroid of its supports (minimum image)
    d = pk.displacement(T.senders, T.supporters)
    cen = np.add.reduceat(d, np.asarray(T.indptr[:-1][T.supports > 0])) / N
    assert np.allclose(cen[:, :-1], 0, atol=1e-12) and np.allclose(cen[:, -1], -1)
    assert np.allclose(pk.centres[-M:, -1], 0.5) and T.contacts.n_pairs == N * M * (depth - 1)


@pytest.mark.parametrize("dim, N", LATTICES)
def test_rows_are_the_layers(dim, N):
    width, depth = 6, 5
    pk, T = qmodel(width, depth, supports=N, dim=dim, law=("q0", 0.4), seed=1)
    M = width ** (dim - 1)
    lay = gn.layers(T.contacts, T, load_set=np.arange(M))
    assert np.array_equal(lay.layer, np.repeat(np.arange(depth), M))


# ---- the Gamma(N, 1/N) fixed point --------------------------------------------------------
# Uniform fractions on the simplex keep i.i.d. Gamma(N, 1/N) weights i.i.d. Gamma(N, 1/N)
# (Coppersmith et al. 1996: the product measure is exact). Each checked row is one KS test
# against the exact law, no fitted parameter; threshold p > 1e-3 per row (12 tests, a
# family-wise false-alarm rate below 1.2 %). Sharpness: the same samples reject
# Gamma(N+1, 1/(N+1)) and the unit-start q-model at p < 1e-6.
KS_P = 1e-3
SHARP_P = 1e-6


@pytest.mark.parametrize("dim, N", LATTICES)
def test_gamma_top_row_stays_gamma(dim, N):
    width, depth = (20000, 41) if dim == 2 else (142, 41)
    M = width ** (dim - 1)
    g = np.random.default_rng(100 + 10 * dim + N)
    w0 = np.zeros(M * depth)
    w0[:M] = g.gamma(N, 1.0 / N, M)
    pk, T = qmodel(width, depth, supports=N, dim=dim, law="uniform", seed=g, w0=w0)
    w = rows(gn.propagate(T).weights, depth)
    law = stats.gamma(N, scale=1.0 / N)
    for k in (1, 10, 40):
        assert stats.kstest(w[k], law.cdf).pvalue > KS_P, k
    # the test is sharp: the neighbouring shape and the unit-start state are rejected
    assert stats.kstest(w[40], stats.gamma(N + 1, scale=1.0 / (N + 1)).cdf).pvalue < SHARP_P
    _, T1 = qmodel(width, 11, supports=N, dim=dim, law="uniform", seed=g)
    v1 = rows(gn.propagate(T1).weights, 11)[10] / 11.0
    assert stats.kstest(v1, law.cdf).pvalue < SHARP_P


# ---- Beta(2, 2), N = 2: deep variance 0.25 (mean field, MODEL.md) -------------------------
def test_beta22_deep_variance_approaches_quarter():
    # Mean field: <v^2> = (1 - 1/N) / (1 - N <q^2>) = 0.5 / (1 - 2 * 0.3) = 1.25, var 0.25.
    # Correlations make the approach slow (~ 1/sqrt(depth)), so start once below (equal
    # weights, variance 0) and once above (exponential, variance 1), with no proper weight
    # underneath, and extrapolate var(d) = v_inf + a / sqrt(d) over d >= 50.
    width, depth = 5000, 400
    g = np.random.default_rng(2)
    est, last = [], []
    for top in (np.ones(width), g.standard_exponential(width)):
        w0 = np.zeros(width * depth)
        w0[:width] = top
        _, T = qmodel(width, depth, law=("beta", 2, 2), seed=g, w0=w0)
        w = rows(gn.propagate(T).weights, depth)
        var = (w / w.mean(axis=1, keepdims=True)).var(axis=1)
        d = np.arange(50, depth)
        A = np.column_stack([np.ones(d.size), 1 / np.sqrt(d)])
        est.append(np.linalg.lstsq(A, var[d], rcond=None)[0][0])
        last.append(var[-20:].mean())
    assert last[0] < 0.25 < last[1]           # bracketed from both sides
    assert last[1] - last[0] < 0.06            # and closing in
    for v in est:
        assert abs(v - 0.25) < 0.012, est      # the uniform law's 1/N = 0.5 is far away


# ---- fraction laws ------------------------------------------------------------------------
def test_fraction_laws_statistics():
    m = 200000
    q = qmodel_fractions(m, 3, "uniform", seed=0)
    assert np.allclose(q.sum(axis=1), 1)
    assert q[:, 0].var() == pytest.approx(2 / 36, rel=0.02)      # Dirichlet(1,1,1) marginal
    a = 0.5
    q = qmodel_fractions(m, 3, ("dirichlet", a), seed=0)
    assert q[:, 1].var() == pytest.approx(2 / (9 * (3 * a + 1)), rel=0.02)
    q = qmodel_fractions(m, 2, ("beta", 2, 5), seed=0)
    assert q[:, 0].mean() == pytest.approx(2 / 7, rel=0.01)
    assert np.allclose(q[:, 1], 1 - q[:, 0])
    p, N = 0.4, 3
    q = qmodel_fractions(m, N, ("q0", p), seed=0)
    zero = (q == 0).mean()
    expect = (p - p**N) / (1 - p**N)                            # conditioned on a kept bond
    assert abs(zero - expect) < 4 * np.sqrt(expect * (1 - expect) / (m * N))
    assert np.all((q > 0).any(axis=1)) and np.allclose(q.sum(axis=1), 1)
    q = qmodel_fractions(m, 4, "binary", seed=0)
    assert set(np.unique(q)) == {0.0, 1.0} and np.all(q.sum(axis=1) == 1)
    assert np.allclose(q.mean(axis=0), 0.25, atol=0.005)


def test_binary_model_has_one_support_per_site_and_is_seeded():
    pk, T = qmodel(10, 6, law="binary", seed=3)
    assert np.all(T.supports[:50] == 1)
    _, T2 = qmodel(10, 6, law="binary", seed=3)
    assert np.array_equal(T.supporters, T2.supporters)
    assert gn.propagate(T).floor.sum() == pytest.approx(60)


@pytest.mark.parametrize("kwargs, match", [
    (dict(width=5, depth=3, supports=4, dim=2), "supports must be"),
    (dict(width=5, depth=3, dim=1), "dim"),
    (dict(width=0, depth=3), "width"),
    (dict(width=2, depth=3, supports=3), "at least 3"),
    (dict(width=5, depth=3, law="nope"), "unknown q-model law"),
    (dict(width=5, depth=3, supports=3, law=("beta", 2, 2)), "supports=2"),
    (dict(width=5, depth=3, law=("q0", 1.0)), r"\[0, 1\)"),
    (dict(width=5, depth=3, w0=np.ones(3)), "shape"),
])
def test_bad_input(kwargs, match):
    with pytest.raises(gn.InputError, match=match):
        qmodel(**kwargs)
