"""Layering.table's per-layer columns against numpy on the same grains and elements.

Every expected value here is recomputed from the raw edges (senders, supporters,
fractions) and the grain weights, not from the Layering's own element weights.
"""

import warnings

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

import granet as gn
from builders import random_packing


@pytest.fixture(scope="module", params=[(2, 0), (3, 1)], ids=["2d", "3d"])
def layered(request):
    dim, seed = request.param
    pk = random_packing(250, dim=dim, seed=seed)
    with warnings.catch_warnings():  # loose random disks: deep overlaps, thick layers, sinks
        warnings.filterwarnings("ignore", r"\d+ pairs of grains overlap", gn.GranetWarning)
        warnings.filterwarnings("ignore", "degenerate layering", gn.GranetWarning)
        warnings.filterwarnings("ignore", r"[0-9.]+% of the applied weight ends unsupported",
                                gn.GranetWarning)
        K = gn.contacts(pk)
        T = gn.transmission(pk, K, rule="random", seed=seed)
        C = gn.navigation_map(pk, contacts=K)
        lay = gn.layers(C, T)
        load = np.random.default_rng(seed).exponential(2.0, pk.n)
        res = gn.propagate(T, load=load)
    return pk, T, C, lay, res


def element_weights_by_hand(T, lay, w, w0):
    """W_E = Σ_{i∈E} w0_i + Σ_{j∈L_{α-1}, i∈E} w_j Q_ji, one edge at a time."""
    W = np.zeros(lay.n_elements)
    for i in range(T.n_grains):
        if lay.element[i] >= 0:
            W[lay.element[i]] += w0[i]
    for j, i, q in zip(T.senders, T.supporters, T.fractions):
        if lay.layer[j] >= 0 and lay.layer[i] == lay.layer[j] + 1:
            W[lay.element[i]] += w[j] * q
    return W


def n_plus_minus_by_hand(T, lay):
    links = {(lay.element[j], lay.element[i]) for j, i in zip(T.senders, T.supporters)
             if lay.layer[j] >= 0 and lay.layer[i] == lay.layer[j] + 1}
    n_plus = np.zeros(lay.n_elements)
    n_minus = np.zeros(lay.n_elements)
    for a, b in links:
        n_plus[a] += 1
        n_minus[b] += 1
    return n_plus, n_minus


def test_dispersion_columns_equal_numpy_std_and_var(layered):
    pk, T, C, lay, res = layered
    tab = lay.table(res)
    w, w0 = res.weights, res.w0 + res.load
    W = element_weights_by_hand(T, lay, w, w0)
    n_plus, n_minus = n_plus_minus_by_hand(T, lay)
    assert lay.n_layers >= 3
    for a in range(lay.n_layers):
        g = lay.layer == a
        e = lay.element_layer == a
        row = tab.iloc[a]
        assert row.grains == g.sum() and row.elements == e.sum()
        assert row.w_mean == pytest.approx(np.mean(w[g]), rel=1e-12)
        assert row.w_std == pytest.approx(np.std(w[g]), rel=1e-9, abs=1e-12)
        assert row.W_mean == pytest.approx(np.mean(W[e]), rel=1e-12)
        assert row.W_std == pytest.approx(np.std(W[e]), rel=1e-9, abs=1e-12)
        assert row.n_plus_mean == pytest.approx(np.mean(n_plus[e]))
        assert row.n_plus_var == pytest.approx(np.var(n_plus[e]), abs=1e-12)
        assert row.n_minus_mean == pytest.approx(np.mean(n_minus[e]))
        assert row.n_minus_var == pytest.approx(np.var(n_minus[e]), abs=1e-12)
    # the spreads are not degenerate (std > 1), so std and variance would differ
    assert (tab.w_std > 1).sum() >= 2 and (tab.W_std > 1).sum() >= 2


def test_dispersion_of_a_layer_by_hand():
    # layer 0: grains 0, 1 (weights 1, 3); layer 1: grain 2 receiving half of each
    T = gn.Transmission.from_arrays(3, [0, 1], [2, 2], [1.0, 1.0], w0=[1.0, 3.0, 2.0])
    lay = gn.layers(gn.Neighbours(3, [[0, 1], [0, 2], [1, 2]]), T, load_set=[0, 1])
    tab = lay.table(gn.propagate(T))
    assert tab.w_mean.tolist() == [2.0, 6.0]
    assert tab.w_std.tolist() == [1.0, 0.0]   # std of {1, 3} is 1, its variance 1 too ...
    tab = lay.table(gn.propagate(T, w0=[1.0, 5.0, 2.0]))
    assert tab.w_std.tolist() == [2.0, 0.0]   # ... but std of {1, 5} is 2, variance 4
    assert tab.W_std.tolist() == [2.0, 0.0]


def test_unreached_grains_are_those_not_connected_to_the_load_set(layered):
    pk, T, C, lay, res = layered
    p = np.asarray(C.pairs)
    A = sp.coo_matrix((np.ones(len(p)), (p[:, 0], p[:, 1])), shape=(pk.n, pk.n))
    _, comp = connected_components(A, directed=False)
    reached = np.isin(comp, comp[lay.load_set])
    assert lay.unreached.tolist() == np.flatnonzero(~reached).tolist()
    assert np.all(lay.layer[reached] >= 0)


def test_unreached_island_is_reported():
    # grains 3, 4 form an island not C-connected to the load set {0}
    T = gn.Transmission.from_arrays(5, [1, 2, 4], [0, 0, 3], [1.0, 1.0, 1.0])
    lay = gn.layers(gn.Neighbours(5, [[0, 1], [0, 2], [3, 4]]), T, load_set=[1])
    assert lay.unreached.tolist() == [3, 4]
    assert lay.layer.tolist() == [1, 0, 1, -1, -1]
