"""Layering's smaller outputs by hand: load-set forms, shells, per-grain and per-element tables, errors."""

import numpy as np
import pytest

import granet as gn


@pytest.fixture
def two_layers():
    # layer 0: a(0), b(1); layer 1: c(2), d(3), e(4) with c -> d inside the layer;
    # a -> c, a -> e, b -> d, b -> e (ids in arbitrary order)
    T = gn.Transmission.from_arrays(5, [0, 0, 1, 1, 2], [2, 4, 3, 4, 3], [0.5, 0.5, 0.5, 0.5, 1.0],
                                    w0=[1.0, 2.0, 0.5, 0.25, 1.0])
    C = gn.Neighbours(5, [[0, 1], [0, 2], [0, 4], [1, 3], [1, 4], [2, 3]])
    return T, C, gn.layers(C, T, load_set=[0, 1])


def test_elements_table_by_hand(two_layers):
    T, C, lay = two_layers
    res = gn.propagate(T)
    # w: a 1, b 2, c 0.5 + 0.5, d 0.25 + 1 + 1, e 1 + 0.5 + 1
    np.testing.assert_allclose(res.weights, [1.0, 2.0, 1.0, 2.25, 2.5])
    el = lay.elements(res)
    assert el.columns.tolist() == ["element", "layer", "grains", "n_plus", "n_minus",
                                   "focalisation", "weight"]
    assert el.element.tolist() == [0, 1, 2, 3]
    assert el.layer.tolist() == [0, 0, 1, 1]
    assert el.grains.tolist() == [1, 1, 2, 1]
    assert el.n_plus.tolist() == [2, 2, 0, 0] and el.n_minus.tolist() == [0, 0, 2, 2]
    # W_E: proper weight of E plus what it receives from the layer above
    np.testing.assert_allclose(el.weight, [1.0, 2.0, 0.5 + 0.25 + 0.5 + 1.0, 1.0 + 0.5 + 1.0])
    f = el.focalisation.to_numpy()
    assert f[0] == 0 and f[1] == 0 and np.isinf(f[2]) and np.isinf(f[3])
    assert "weight" not in lay.elements().columns


def test_per_grain_table_and_repr(two_layers):
    T, C, lay = two_layers
    g = lay.grains()
    assert g.columns.tolist() == ["grain", "id", "layer", "element"]
    assert g.grain.tolist() == [0, 1, 2, 3, 4]
    assert g.id.tolist() == [0, 1, 2, 3, 4]
    assert g.layer.tolist() == [0, 0, 1, 1, 1]
    assert g.element.tolist() == [0, 1, 2, 2, 3]
    assert repr(lay) == "<Layering layers=2 elements=4 unreached=0>"
    pk = gn.Packing([[0.0, 3.0], [2.0, 3.0], [0.0, 1.0], [1.0, 1.5], [2.0, 1.0]], 0.5,
                    ids=[50, 40, 30, 20, 10])
    T2 = gn.Transmission.from_arrays(5, T.senders, T.supporters, T.fractions, packing=pk,
                                     on_floor=[False, False, False, True, True])
    assert gn.layers(C, T2, load_set=[0, 1]).grains().id.tolist() == [50, 40, 30, 20, 10]


def test_table_without_weights_has_the_network_columns_only(two_layers):
    _, _, lay = two_layers
    t = lay.table(gamma=2.0)
    assert t.columns.tolist() == ["layer", "grains", "elements", "n_plus_mean", "n_plus_var",
                                  "n_minus_mean", "n_minus_var", "c", "sigma"]
    assert t.grains.tolist() == [2, 3] and t.elements.tolist() == [2, 2]
    assert t.n_plus_mean.tolist() == [2.0, 0.0] and t.n_minus_mean.tolist() == [0.0, 2.0]
    # c_1 = n+_0 / n-_1 = 1, σ_1 = n-_1 (n+_0)^-γ = 2 · 2^-2
    assert t.c.tolist() == [1.0, 1.0] and t.sigma.tolist() == [1.0, 0.5]


def test_table_from_a_weight_array(two_layers):
    T, _, lay = two_layers
    w = gn.propagate(T).weights
    t = lay.table(w)
    assert t.w_mean.tolist() == pytest.approx([1.5, (1.0 + 2.25 + 2.5) / 3])
    assert t.w0_mean.tolist() == pytest.approx([1.5, 0.875])
    # location: Σ c_λ w0_λ / c_α with c = 1, 1
    assert t.location.tolist() == pytest.approx([1.5, 1.5 + 0.875])
    assert t.W_mean.tolist() == pytest.approx([1.5, (2.25 + 2.5) / 2])


def test_load_set_forms_and_errors(two_layers):
    T, C, _ = two_layers
    ls = gn.layering.load_set
    assert ls(T).tolist() == [0, 1]  # without a packing: the grains that carry nobody
    assert ls(T, [1, 0, 1]).tolist() == [0, 1]
    assert ls(T, np.array([True, False, False, False, True])).tolist() == [0, 4]
    with pytest.raises(gn.InputError, match=r"mask must have shape \(5,\), got \(2,\)"):
        ls(T, np.array([True, False]))
    with pytest.raises(gn.InputError, match="the load set is empty"):
        ls(T, [])
    with pytest.raises(gn.InputError, match="predicate needs a transmission with a packing"):
        ls(T, lambda pk: pk.height > 1)
    with pytest.raises(gn.InputError, match="interval needs a transmission with a packing"):
        ls(T, (0.0, 1.0))
    with pytest.raises(gn.InputError, match="C is on 3 grains, the transmission on 5"):
        gn.layers(gn.Neighbours(3, [[0, 1]]), T)


def test_load_set_interval_is_the_strip_under_it():
    # disks at x = 0, 2, 4 (r 1, one row): the interval (1.5, 2.5) lies over the middle one only
    pk = gn.Packing([[0.0, 1.0], [2.0, 1.0], [4.0, 1.0]], 1.0)
    T = gn.transmission(pk, gn.contacts(pk))
    assert gn.layering.load_set(T, (1.5, 2.5)).tolist() == [1]
    assert gn.layering.load_set(T, (0.5, 2.5)).tolist() == [0, 1]
    assert gn.layering.load_set(T, lambda p: p.centres[:, 0] > 1).tolist() == [1, 2]


def test_theorem_violation_names_the_edge_and_layers():
    # 2 -> 1 -> 0 with C missing 1-0: from S = {1}, L0 = {1, 2}, L1 = {3}, L2 = {0}
    pk = gn.Packing([[0.0, 0.0], [0.0, 2.0], [0.0, 4.0], [3.0, 0.0]], 1.0, ids=[7, 8, 9, 6])
    T = gn.Transmission.from_arrays(4, [2, 1], [1, 0], [1.0, 1.0], packing=pk)
    C = gn.Neighbours(4, [[2, 1], [2, 3], [3, 0]])
    with pytest.raises(gn.LayeringError, match=r"transmission 8 -> 7 goes from layer 0 to layer 2 "
                                               r"\(1 such edges\)"):
        gn.layers(C, T, load_set=[1])
    lay = gn.layers(C, T, load_set=[1], check=False)
    assert lay.layer.tolist() == [2, 0, 0, 1]


def test_shells_are_bfs_distances():
    C = gn.Neighbours(6, [[0, 1], [1, 2], [2, 3], [0, 4], [4, 3]])
    assert gn.shells(C, [0]).tolist() == [0, 1, 2, 2, 1, -1]
    assert gn.shells(C, [2, 4]).tolist() == [1, 1, 0, 1, 0, -1]
    assert gn.shells(C, [0, 0]).tolist() == [0, 1, 2, 2, 1, -1]
    with pytest.raises(gn.InputError, match="at least one seed"):
        gn.shells(C, [])


def test_a_last_element_without_links_and_a_loaded_propagation(two_layers):
    # grain 5 is a C-neighbour of e only, with no transmission: a third layer whose one
    # element neither receives nor transmits (the last element has n- = n+ = 0)
    T0, C0, _ = two_layers
    T = gn.Transmission.from_arrays(6, T0.senders, T0.supporters, T0.fractions,
                                    w0=[1.0, 2.0, 0.5, 0.25, 1.0, 3.0])
    C = gn.Neighbours(6, np.vstack([C0.pairs, [[4, 5]]]))
    lay = gn.layers(C, T, load_set=[0, 1])
    assert lay.layer.tolist() == [0, 0, 1, 1, 1, 2] and lay.n_layers == 3
    assert lay.n_minus.tolist() == [0, 0, 2, 2, 0] and lay.n_plus.tolist() == [2, 2, 0, 0, 0]
    res = gn.propagate(T, load=[4.0, 0, 0, 0, 0, 0])
    # a carries 5 now: W = a 5, b 2, {c, d} 0.75 + 2.5 + 1, e 1 + 2.5 + 1, f 3
    np.testing.assert_allclose(lay.element_weights(res), [5.0, 2.0, 4.25, 4.5, 3.0])
    np.testing.assert_allclose(lay.elements(res).weight, [5.0, 2.0, 4.25, 4.5, 3.0])
    t = lay.table(res)
    assert t.W_mean.tolist() == pytest.approx([3.5, 4.375, 3.0])
    assert t.w0_mean.tolist() == pytest.approx([3.5, 0.875, 3.0])  # the load counts as proper weight


def test_a_single_layer_and_bad_load_set_indices():
    T = gn.Transmission.from_arrays(3, [2, 2], [0, 1], [0.5, 0.5])
    lay = gn.layers(gn.Neighbours(3, [[0, 2], [1, 2]]), T, load_set=[0, 1])
    assert lay.n_layers == 1 and lay.layer.tolist() == [0, 0, 0] and lay.n_elements == 1
    assert lay.table().layer.tolist() == [0]
    with pytest.raises(gn.InputError, match="load_set"):
        gn.layers(gn.Neighbours(3, [[0, 2], [1, 2]]), T, load_set=[5])


def test_theorem_violation_into_an_unreached_grain():
    # 1 -> 0 but C does not join 0 to anything: 0 is unreached while its sender is in L0
    T = gn.Transmission.from_arrays(3, [1], [0], [1.0])
    with pytest.raises(gn.LayeringError, match="goes from layer 0 to layer -1"):
        gn.layers(gn.Neighbours(3, [[1, 2]]), T, load_set=[1])


def test_empty_transmission_has_no_layers():
    T = gn.Transmission.from_arrays(0, [], [], [])
    lay = gn.layers(gn.Neighbours(0, np.zeros((0, 2), int)), T)
    assert (lay.n_layers, lay.n_elements, lay.element_size.size) == (0, 0, 0)
    assert len(lay.table()) == 0 and len(lay.elements()) == 0


def test_defaults_and_dtypes(two_layers):
    T, C, lay = two_layers
    t = lay.table()
    assert t.sigma.tolist() == [1.0, 1.0]  # γ = 1 by default: σ_1 = n-_1 / n+_0 = 1
    assert t["elements"].dtype == np.int64 and t["grains"].dtype == np.int64
    # without w0 the element weights use the transmission's proper weights
    w = gn.propagate(T).weights
    np.testing.assert_allclose(lay.element_weights(w), [1.0, 2.0, 2.25, 2.5])
    assert gn.shells(C, [0]).dtype == np.int64


def test_shells_name_bad_seeds():
    C = gn.Neighbours(3, [[0, 1]])
    with pytest.raises(gn.InputError, match=r"seeds refers to grain 9, outside 0..2"):
        gn.shells(C, [9])


def test_a_tuple_of_index_lists_is_an_index_array(two_layers):
    T, _, _ = two_layers
    assert gn.layering.load_set(T, ([0], [3])).tolist() == [0, 3]
