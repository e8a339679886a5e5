"""The paper's recursion (Eqs. 17-19): location is conservation; scale and shape are tested
against exact stable scales (path weights) and against fitted per-layer laws."""

import numpy as np
import pytest
from scipy.sparse import csr_matrix, identity
from scipy.sparse.linalg import spsolve
from scipy.stats import levy_stable

import granet as gn
import granet.analysis as ga
from granet import InputError

GAMMA = 0.8   # totally skewed stable laws with gamma < 1 are positive: valid proper weights


def network(n_plus, n_minus, width, depth, seed=0):
    T, layer = gn.generate.layered(n_plus, n_minus, width, depth, seed=seed)
    lay = gn.layers(T.contacts, T, load_set=np.flatnonzero(layer == 0))
    return T, layer, lay


def exact_scale_power(T, layer, gamma):
    """c_E^gamma / c_0^gamma for i.i.d. S1(gamma, beta, c_0) inputs on layer 0: W_E = sum_k a_Ek X_k
    with a = the weight of E per unit input at k (linear algebra, not the recursion), and a sum
    of independent stable variables with positive coefficients has scale^gamma = sum a^gamma."""
    n = T.n_grains
    Q = csr_matrix((np.asarray(T.fractions), (np.asarray(T.senders), np.asarray(T.supporters))),
                   shape=(n, n))
    top = np.flatnonzero(layer == 0)
    E = np.zeros((n, top.size))
    E[top, np.arange(top.size)] = 1.0
    A = spsolve((identity(n) - Q.T).tocsc(), E)       # column k: weights from a unit input at k
    A = np.asarray(A.todense() if hasattr(A, "todense") else A)
    return (A ** gamma).sum(axis=1)


def test_sigma_recursion_is_exact_on_a_merging_tree():
    # n+ = 1, n- = 2: every element's ancestors are reached by disjoint paths
    T, layer, lay = network(1, 2, 64, 5)
    exact = exact_scale_power(T, layer, GAMMA)
    sigma = lay.table(gamma=GAMMA).sigma.to_numpy()
    el = np.asarray(lay.element)
    assert np.allclose(exact, sigma[layer], rtol=1e-12)
    assert np.allclose(sigma, 2.0 ** np.arange(5))           # growth n- (n+)^-gamma = 2


def test_sigma_recursion_provably_fails_with_shared_ancestors():
    # complete bipartite layers of width 4 (n+ = n- = 4): every element of layer >= 1 is the mean
    # of layer 0, so its scale^gamma is 4^(1 - gamma) at every depth; the recursion compounds it
    T, layer, lay = network(4, 4, 4, 4)
    exact = exact_scale_power(T, layer, GAMMA)
    sigma = lay.table(gamma=GAMMA).sigma.to_numpy()
    f = 4.0 ** (1 - GAMMA)
    assert np.allclose(exact[layer >= 1], f, rtol=1e-12)
    assert np.allclose(sigma, f ** np.arange(4))
    assert sigma[3] / exact[layer == 3][0] == pytest.approx(f ** 2)   # off by 1.74


def realisations(T, layer, r, seed):
    top = layer == 0
    out = []
    for s in range(r):
        w0 = np.zeros(layer.size)
        w0[top] = levy_stable.rvs(GAMMA, 1.0, size=int(top.sum()), random_state=seed + s)
        out.append(gn.propagate(T, w0=w0))
    return out


def test_fitted_laws_follow_the_recursion_on_a_tree():
    T, layer, lay = network(1, 2, 512, 4)
    for seed in (100, 300):
        t = ga.scale_recursion(lay, realisations(T, layer, 6, seed), gamma=GAMMA, n_boot=100,
                               seed=1)
        assert t.attrs["holds"] == [0, 1, 2, 3] and t.attrs["fails"] == []
        assert t.sigma_grows.iloc[1:].all() and "n⁻_α > (n⁺_(α-1))^γ" in t.attrs["condition"]
        # fitted scales grow like the exact 2^(alpha/gamma)
        assert np.allclose(t.scale_fit / t.scale_fit[0], 2 ** (np.arange(4) / GAMMA), rtol=0.2)


def test_fitted_laws_reject_the_recursion_with_shared_ancestors():
    T, layer, lay = network(4, 4, 4, 4)
    t = ga.scale_recursion(lay, realisations(T, layer, 150, 200), gamma=GAMMA, n_boot=100, seed=2)
    # layer 1 sums independent inputs (exact); deeper layers repeat layer 1's law, while the
    # recursion multiplies the scale by f^(1/gamma) = 1.41 per layer
    assert t.attrs["holds"] == [0, 1] and t.attrs["fails"] == [2, 3]
    assert t.scale_fit[3] / t.scale_fit[1] == pytest.approx(1.0, rel=0.1)
    assert t.scale_recursion[3] / t.scale_recursion[1] == pytest.approx(2.0, rel=1e-9)


def test_growth_needs_n_minus_above_n_plus_to_the_gamma():
    # n+ = 2, n- = 3 (focalising by the paper's n- > n+) with gamma = 1.8: sigma shrinks
    T, layer, lay = network(2, 3, 27, 3)
    g = 2 ** -1.8 * 3
    t = lay.table(gamma=1.8)
    assert t.sigma.tolist() == pytest.approx([1, g, g * g]) and g == pytest.approx(0.8615, abs=1e-4)
    w0 = np.where(layer == 0, 1.0, 0.0)
    r = ga.scale_recursion(lay, gn.propagate(T, w0=w0 + 1e-3 * np.arange(layer.size)),
                           gamma=1.8, min_samples=10, n_boot=0)
    assert not r.sigma_grows.iloc[1:].any()


def test_conservation_on_a_packing_holds_to_rounding_and_location_differs_below_the_floor():
    pk, K = gn.datasets.load("deposition-2d")
    C = gn.navigation_map(pk, contacts=K, progress=False)
    T = gn.transmission(pk, K)
    res = gn.propagate(T)
    c = ga.conservation_check(gn.layers(C, T), res)
    assert np.abs(c.balance).max() < 1e-9 * res.total
    same = c.location_equals_mean.to_numpy()
    assert np.allclose(c.location[same], c.W_mean[same], rtol=1e-12)
    assert not same.all() and (c.location[~same] > c.W_mean[~same]).all()


def test_input_checks():
    T, layer, lay = network(1, 2, 16, 3)
    with pytest.raises(InputError, match="ref_layer"):
        ga.scale_recursion(lay, gn.propagate(T), ref_layer=7)
    with pytest.raises(InputError, match="no stable fit"):
        ga.scale_recursion(lay, gn.propagate(T))
    with pytest.raises(InputError, match="Propagation"):
        ga.conservation_check(lay, gn.propagate(T).weights)
