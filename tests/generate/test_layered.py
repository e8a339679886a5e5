"""Layered networks: exact location formula, layer-1 stable scale, degrees and layers."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.stats import levy_stable

import granet as gn
from granet.generate import layered


def location(n_plus, n_minus, w0_layer):
    """MODEL.md: loc_a = sum_{l<=a} c_l w0_l / c_a with c_a = prod_{v=1..a} n+_{v-1} / n-_v."""
    c = np.r_[1.0, np.cumprod(np.asarray(n_plus, float) / np.asarray(n_minus, float))]
    return np.cumsum(c * np.asarray(w0_layer, float)) / c


@pytest.mark.parametrize("n_plus, n_minus, width", [
    ([2, 3, 1, 2], [3, 2, 2, 1], 12),       # focalising and defocalising transitions
    ([1, 1, 1], [1, 1, 1], 5),               # chains
    ([4, 2], [1, 4], 3),
])
def test_regular_location_formula_is_exact(n_plus, n_minus, width):
    depth = len(n_plus) + 1
    w0_layer = np.array([1.0, 0.5, 2.0, 0.0, 1.5][:depth])
    T, layer = layered(n_plus, n_minus, width, depth, seed=0, w0=0.0)
    w = gn.propagate(T, w0=w0_layer[layer]).weights
    assert np.allclose(w, location(n_plus, n_minus, w0_layer)[layer], rtol=1e-12, atol=0)


@settings(max_examples=30, deadline=None)
@given(data=st.data())
def test_property_location_formula(data):
    depth = data.draw(st.integers(2, 5))
    n_plus = data.draw(st.lists(st.integers(1, 3), min_size=depth - 1, max_size=depth - 1))
    n_minus = data.draw(st.lists(st.integers(1, 3), min_size=depth - 1, max_size=depth - 1))
    width = 36
    widths = [width]
    for a, b in zip(n_plus, n_minus):
        widths.append(widths[-1] * a / b)
    ok = all(w == int(w) for w in widths) and all(
        a <= widths[k + 1] and b <= widths[k] for k, (a, b) in enumerate(zip(n_plus, n_minus)))
    if not ok:
        with pytest.raises(gn.InputError):
            layered(n_plus, n_minus, width, depth)
        return
    w0_layer = data.draw(st.lists(st.floats(0, 10), min_size=depth, max_size=depth))
    T, layer = layered(n_plus, n_minus, width, depth, seed=data.draw(st.integers(0, 99)))
    assert np.bincount(layer).tolist() == [int(w) for w in widths]
    res = gn.propagate(T, w0=np.asarray(w0_layer)[layer])
    assert np.allclose(res.weights, location(n_plus, n_minus, w0_layer)[layer], rtol=1e-10, atol=1e-12)


def test_regular_degrees_and_layers():
    T, layer = layered([2, 3], [3, 1], 9, 3, seed=1)
    assert np.bincount(layer).tolist() == [9, 6, 18]
    out, inn = T.supports, T.carried
    assert np.all(out[layer == 0] == 2) and np.all(out[layer == 1] == 3) and np.all(out[layer == 2] == 0)
    assert np.all(inn[layer == 1] == 3) and np.all(inn[layer == 2] == 1) and np.all(inn[layer == 0] == 0)
    assert np.all(np.diff(layer[T.senders].astype(int) - layer[T.supporters]) == 0)
    assert np.all(layer[T.supporters] == layer[T.senders] + 1)
    assert np.array_equal(T.on_floor, layer == 2)
    # granet.layers on C = the undirected transmissions finds the same layers and n+, n-
    lay = gn.layers(T.contacts, T, load_set=np.flatnonzero(layer == 0))
    assert np.array_equal(lay.layer, layer)
    assert np.array_equal(lay.n_plus[lay.element], out) and np.array_equal(lay.n_minus[lay.element], inn)
    # seeded
    T2, _ = layered([2, 3], [3, 1], 9, 3, seed=1)
    assert np.array_equal(T.supporters, T2.supporters)


def test_complete_bipartite_transition():
    T, layer = layered(4, 3, 3, 2, seed=0)   # 3 -> 4 elements, every pair linked
    assert T.n_edges == 12


def test_random_wide_network():
    T, layer = layered(2.5, 2.0, 4000, 4, regular=False, seed=3)
    assert np.bincount(layer).tolist() == [4000, 5000, 6250, 7812]
    out, inn = T.supports, T.carried
    up = layer < 3
    assert set(np.unique(out[up])) == {2, 3} and abs(out[up].mean() - 2.5) < 0.03
    assert np.all(inn[layer > 0] >= 1)
    for k in (1, 2, 3):   # mean in-degree W_{k-1} n+ / W_k
        assert inn[layer == k].mean() == pytest.approx(out[layer == k - 1].sum() / np.sum(layer == k))
        assert abs(inn[layer == k].mean() - 2.0) < 0.05
    assert inn[layer == 2].var() > 0.5   # genuinely random in-degrees
    res = gn.propagate(T)
    assert res.floor.sum() == pytest.approx(T.n_grains, rel=1e-12)
    # the location formula holds exactly for the layer means, with c_a = W_a / W_0
    widths = np.bincount(layer)
    w0_layer = np.array([1.0, 0.0, 2.0, 0.5])
    w = gn.propagate(T, w0=w0_layer[layer]).weights
    mean = np.bincount(layer, weights=w) / widths
    ratio_plus_minus = widths[1:] / widths[:-1]        # realised n+ / n- per transition
    assert np.allclose(mean, location(ratio_plus_minus, np.ones(3), w0_layer), rtol=1e-12)


# ---- Lévy-stable scale ---------------------------------------------------------------------
GAMMA = 0.7


def laplace_scale(w, s=0.5):
    """sigma = c^gamma of totally skewed S1(gamma, beta=1, c, 0) from E exp(-s w) =
    exp(-(c s)^gamma / cos(pi gamma / 2))."""
    return -np.log(np.mean(np.exp(-s * w))) * np.cos(np.pi * GAMMA / 2) / s**GAMMA


def stable_layers(n_plus, n_minus, width, depth, seed):
    T, layer = layered(n_plus, n_minus, width, depth, seed=seed)
    w0 = np.zeros(T.n_grains)
    top = layer == 0
    w0[top] = levy_stable.rvs(GAMMA, 1.0, size=int(top.sum()), random_state=seed)
    w = gn.propagate(T, w0=w0).weights
    return w, layer


def test_layer1_stable_scale_matches_sigma1():
    # sigma_1 = n-_1 (n+_0)^-gamma exactly for i.i.d. stable inputs on L0 (unit scale).
    n_plus, n_minus = 2, 3
    sigma1 = n_minus * n_plus ** -GAMMA
    est = np.array([laplace_scale(stable_layers(n_plus, n_minus, 3000, 2, seed)[0][3000:])
                    for seed in range(30)])
    se = est.std(ddof=1) / np.sqrt(est.size)     # replicates are independent
    assert abs(est.mean() - sigma1) < 4 * se, (est.mean(), sigma1, se)
    # sharp: the Gaussian-like guess n- / n+ (gamma = 1) is many errors away
    assert abs(est.mean() - n_minus / n_plus) > 20 * se
    # and the inputs themselves have unit scale
    w, layer = stable_layers(n_plus, n_minus, 30000, 2, 99)
    assert laplace_scale(w[layer == 0]) == pytest.approx(1.0, rel=0.03)


def test_deeper_scale_on_wide_random_regular_network():
    # deeper layers: approximately sigma_a = prod n-_v (n+_{v-1})^-gamma (shared ancestors
    # are rare on a wide random network)
    n_plus, n_minus = [3, 2], [2, 3]
    w, layer = stable_layers(n_plus, n_minus, 40000, 3, 7)
    sigma2 = n_minus[0] * n_plus[0] ** -GAMMA * n_minus[1] * n_plus[1] ** -GAMMA
    assert laplace_scale(w[layer == 2]) == pytest.approx(sigma2, rel=0.05)


@pytest.mark.parametrize("args, kwargs, match", [
    ((2, 3, 10, 2), {}, "not divisible"),
    ((2.5, 1, 10, 2), {}, "integer"),
    (([2, 2], 1, 10, 2), {}, "one value per transition"),
    ((0, 1, 10, 2), {}, ">= 1"),
    ((3, 3, 2, 2), {}, "n_plus must be <="),
    ((2, 1, 0, 2), {}, "width"),
    ((2, 1, 4, 2), {"w0": [1.0, 2.0]}, "w0 must be"),
])
def test_bad_input(args, kwargs, match):
    with pytest.raises(gn.InputError, match=match):
        layered(*args, **kwargs)
