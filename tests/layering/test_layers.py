import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import granet as gn
from builders import random_packing


def undirected(T, extra=()):
    pairs = np.column_stack([T.senders, T.supporters])
    if len(extra):
        pairs = np.vstack([pairs, extra])
    return gn.Neighbours(T.n_grains, pairs)


def test_pyramid_from_the_top_grain(pyramid):
    K = gn.contacts(pyramid)
    T = gn.transmission(pyramid, K)
    lay = gn.layers(gn.navigation_map(pyramid, contacts=K), T, load_set=[2])
    assert lay.layer.tolist() == [1, 1, 0]
    assert lay.n_layers == 2 and lay.n_elements == 3
    assert lay.element.tolist() == [1, 2, 0]
    assert lay.n_plus.tolist() == [2, 0, 0] and lay.n_minus.tolist() == [0, 1, 1]


def test_closure_pulls_transmitting_grains_into_the_layer():
    # 3 -> 1 -> 0, 2 -> 0; C adds 2-3. S = {0}: every T-ancestor of 0 is in L0.
    T = gn.Transmission.from_arrays(5, [3, 1, 2], [1, 0, 0], [1.0, 1.0, 1.0])
    lay = gn.layers(undirected(T, [[2, 3], [3, 4]]), T, load_set=[0])
    assert lay.layer.tolist() == [0, 0, 0, 0, 1]
    # the intra-layer transmissions join 0, 1, 2, 3 into one element
    assert lay.element.tolist() == [0, 0, 0, 0, 1]


def test_elements_and_n_plus_minus_by_hand():
    # layer 0: a(0), b(1); layer 1: c(2), d(3), e(4) with c -> d inside the layer
    # a -> c, a -> e, b -> d, b -> e
    T = gn.Transmission.from_arrays(5, [0, 0, 1, 1, 2], [2, 4, 3, 4, 3], [0.5, 0.5, 0.5, 0.5, 1.0])
    lay = gn.layers(undirected(T, [[0, 1]]), T, load_set=[0, 1])
    assert lay.layer.tolist() == [0, 0, 1, 1, 1]
    # elements: {a}, {b}, {c, d}, {e}
    assert lay.element.tolist() == [0, 1, 2, 2, 3]
    assert lay.n_plus.tolist() == [2, 2, 0, 0]
    assert lay.n_minus.tolist() == [0, 0, 2, 2]
    res = gn.propagate(T, method="layers", layering=lay)
    np.testing.assert_allclose(res.weights, [1, 1, 1.5, 3.0, 2.0])
    np.testing.assert_allclose(lay.element_weights(res), [1, 1, 3.0, 2.0])


def test_unreached_grains_are_reported():
    T = gn.Transmission.from_arrays(4, [1, 3], [0, 2], [1.0, 1.0])
    lay = gn.layers(undirected(T), T, load_set=[1])
    assert lay.layer.tolist() == [1, 0, -1, -1]
    assert lay.unreached.tolist() == [2, 3]
    assert lay.element.tolist() == [1, 0, -1, -1]


def test_missing_contact_in_C_is_detected():
    T = gn.Transmission.from_arrays(3, [2, 1], [1, 0], [1.0, 1.0])
    with pytest.raises(gn.LayeringError, match="must contain"):
        gn.layers(gn.Neighbours(3, [[0, 1]]), T, load_set=[2])


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.filterwarnings(r"ignore:\d+ pairs of grains overlap:granet.GranetWarning")
@pytest.mark.filterwarnings("ignore:degenerate layering:granet.GranetWarning")
def test_theorem_on_random_packings(dim, seed):
    pk = random_packing(400, dim=dim, seed=seed)
    K = gn.contacts(pk)
    T = gn.transmission(pk, K, rule="random", seed=seed)
    C = gn.navigation_map(pk, contacts=K)
    lay = gn.layers(C, T)  # checks the theorem, raises otherwise
    ls, ld = lay.layer[T.senders], lay.layer[T.supporters]
    ok = ls >= 0
    assert set(np.unique(ld[ok] - ls[ok])) <= {0, 1}
    # element edges only join consecutive layers
    el = lay.element_edges
    assert np.all(lay.element_layer[el[:, 1]] == lay.element_layer[el[:, 0]] + 1)
    # (which grains are unreached is checked against C's components in test_table_values.py)


@settings(max_examples=60, deadline=None)
@given(st.integers(2, 30), st.integers(0, 10**6))
def test_theorem_on_random_dags(n, seed):
    g = np.random.default_rng(seed)
    rank = g.permutation(n)
    a, b = g.integers(0, n, 3 * n), g.integers(0, n, 3 * n)
    keep = rank[a] > rank[b]
    key = np.unique(a[keep] * n + b[keep])
    src, dst = key // n, key % n
    T = gn.Transmission.from_arrays(n, src, dst, 1.0 / np.bincount(src, minlength=n)[src])
    extra = g.integers(0, n, (n, 2))
    extra = extra[extra[:, 0] != extra[:, 1]]
    seeds = g.choice(n, size=max(1, n // 5), replace=False)
    lay = gn.layers(undirected(T, extra), T, load_set=seeds)
    ls, ld = lay.layer[T.senders], lay.layer[T.supporters]
    ok = ls >= 0
    assert np.all((ld[ok] - ls[ok] >= 0) & (ld[ok] - ls[ok] <= 1))
    assert np.all(ld[~ok] < 0)
    # layer-recursion solver agrees with the topological one on this layering
    w_t = gn.propagate(T).weights
    w_l = gn.propagate(T, method="layers", layering=lay).weights
    np.testing.assert_allclose(w_l, w_t, rtol=1e-10)


def regular_layered(widths, n_plus, g):
    """A regular layered DAG built here by hand: every grain of layer ν-1 sends to
    n_plus[ν-1] consecutive grains of layer ν (periodic), so each grain of layer ν
    receives from exactly n_minus = width_{ν-1} n_plus / width_ν grains."""
    offs = np.r_[0, np.cumsum(widths)]
    src, dst = [], []
    for v in range(1, len(widths)):
        a, b = widths[v - 1], widths[v]
        step = b // a if b >= a else None
        for k in range(a):
            start = k * b // a
            for t in range(n_plus[v - 1]):
                src.append(offs[v - 1] + k)
                dst.append(offs[v] + (start + t) % b)
    src, dst = np.array(src), np.array(dst)
    n = offs[-1]
    return n, src, dst, offs


@pytest.mark.parametrize("widths, n_plus", [
    ([8, 8, 8, 8, 8], [2, 2, 2, 2]),
    ([4, 12, 12, 6, 6], [3, 2, 1, 2]),
    ([6, 6, 12, 24], [3, 4, 2]),
])
def test_location_formula_exact_on_regular_layered_network(widths, n_plus):
    g = np.random.default_rng(0)
    n, src, dst, offs = regular_layered(widths, n_plus, g)
    q = 1.0 / np.bincount(src, minlength=n)[src]
    layer_of = np.repeat(np.arange(len(widths)), widths)
    w0_layer = g.uniform(0.5, 2.0, len(widths))
    T = gn.Transmission.from_arrays(n, src, dst, q, w0=w0_layer[layer_of])
    lay = gn.layers(undirected(T), T, load_set=np.arange(widths[0]))
    assert lay.layer.tolist() == layer_of.tolist()
    res = gn.propagate(T)
    tab = lay.table(res, gamma=1.5)
    # n_minus per layer is exactly width_{v-1} n_plus / width_v
    for v in range(1, len(widths)):
        assert tab.n_minus_mean[v] == pytest.approx(widths[v - 1] * n_plus[v - 1] / widths[v])
        assert tab.n_minus_var[v] == pytest.approx(0)
    # location formula: exact for every element (here: every grain)
    for v in range(len(widths)):
        np.testing.assert_allclose(res.weights[layer_of == v], tab.location[v], rtol=1e-12)
    # hand recursion of the mean: <W_v> = w0_v + n-_v / n+_{v-1} <W_{v-1}>
    W = w0_layer[0]
    for v in range(1, len(widths)):
        W = w0_layer[v] + tab.n_minus_mean[v] / tab.n_plus_mean[v - 1] * W
        assert tab.location[v] == pytest.approx(W, rel=1e-12)
    # σ_α = Π n-_ν (n+_{ν-1})^-γ
    s = np.cumprod(np.r_[1.0, tab.n_minus_mean[1:].to_numpy() * tab.n_plus_mean[:-1].to_numpy() ** -1.5])
    np.testing.assert_allclose(tab.sigma, s)


def test_location_is_layer_mean_with_random_proper_weights():
    g = np.random.default_rng(3)
    n, src, dst, offs = regular_layered([10, 20, 10, 10], [4, 1, 3], g)
    q = g.random(src.size) + 0.2
    q = q / np.bincount(src, q, minlength=n)[src]
    T = gn.Transmission.from_arrays(n, src, dst, q, w0=g.exponential(1.0, n))
    lay = gn.layers(undirected(T), T, load_set=np.arange(10))
    tab = lay.table(gn.propagate(T))
    # no weight leaves above the last layer: the mean element weight is the location
    np.testing.assert_allclose(tab.W_mean, tab.location, rtol=1e-12)


def test_table_columns(pyramid):
    K = gn.contacts(pyramid)
    T = gn.transmission(pyramid, K)
    lay = gn.layers(gn.navigation_map(pyramid, contacts=K), T, load_set=[2])
    cols = lay.table(gn.propagate(T)).columns.tolist()
    assert cols == ["layer", "grains", "elements", "n_plus_mean", "n_plus_var", "n_minus_mean",
                    "n_minus_var", "c", "sigma", "w0_mean", "location", "W_mean", "W_std",
                    "w_mean", "w_std"]
    assert lay.elements().columns.tolist()[:5] == ["element", "layer", "grains", "n_plus", "n_minus"]


def test_load_set_forms(pyramid):
    K = gn.contacts(pyramid)
    T = gn.transmission(pyramid, K)
    C = gn.navigation_map(pyramid, contacts=K)
    assert gn.layers(C, T, load_set=np.array([False, False, True])).layer.tolist() == [1, 1, 0]
    assert gn.layers(C, T, load_set=(0.9, 1.1)).load_set.tolist() == [2]
    assert gn.layers(C, T, load_set=lambda pk: pk.height > 2).layer.tolist() == [1, 1, 0]
    with pytest.raises(gn.InputError):
        gn.layers(C, T, load_set=[7])


# -- degeneracy of the layer/element reduction: warned, listed in Layering.report --

def _layering(name):
    pk, K = gn.datasets.load(name)
    C = gn.navigation_map(pk, contacts=K, progress=False)
    return pk, K, C, gn.transmission(pk, K)


def test_degeneracy_warning_fires_on_a_3d_deposition_not_on_a_2d_one():
    import warnings

    pk, K, C, T = _layering("deposition-2d")
    with warnings.catch_warnings():
        warnings.simplefilter("error", gn.GranetWarning)
        lay2 = gn.layers(C, T)                      # no warning
    assert not lay2.report.warn.any()
    pk, K, C, T = _layering("deposition-3d")
    with pytest.warns(gn.GranetWarning, match="degenerate layering") as rec:
        lay3 = gn.layers(C, T)
    msg = str(rec[0].message)
    assert "gn.layers(K, T)" in msg and "orientation='supports'" in msg
    rep = lay3.report.set_index("check")
    el = np.bincount(np.asarray(lay3.element_layer), minlength=lay3.n_layers)
    assert rep.loc["single_element_layers", "layers"] == np.flatnonzero(el == 1).tolist()
    assert rep.loc["single_element_layers", "value"] >= 0.5 * lay3.n_layers
    lyr = np.asarray(lay3.layer)
    intra = np.mean(lyr[np.asarray(T.senders)] == lyr[np.asarray(T.supporters)])
    assert rep.loc["intra_layer_transmissions", "value"] == pytest.approx(intra) and intra > 0.5
    assert rep.warn.all()
    # the documented alternative: layers on K are thinner, fewer transmissions inside layers
    with pytest.warns(gn.GranetWarning):
        layK = gn.layers(K, T)
    repK = layK.report.set_index("check")
    assert layK.n_layers > lay3.n_layers
    assert repK.loc["intra_layer_transmissions", "value"] < intra
