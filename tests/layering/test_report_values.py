"""Layering.report by hand: element counts per layer, the share of transmissions inside layers,
and when a warning is raised."""

import numpy as np
import pytest

import granet as gn


def _layering(src, dst, n, load_set, on_floor):
    T = gn.Transmission.from_arrays(n, src, dst, np.ones(len(src)) / np.bincount(src, minlength=n)[src],
                                    on_floor=on_floor)
    return gn.layers(gn.Neighbours(n, np.column_stack([src, dst])), T, load_set=load_set)


def test_report_counts_single_and_few_element_layers():
    # layer 0: grains 0, 1, 2 (three elements); layer 1: 3, 4 (two); layer 2: 5 (one)
    lay = _layering([0, 0, 1, 1, 2, 2, 3, 4], [3, 4, 3, 4, 3, 4, 5, 5], 6, [0, 1, 2], [0, 0, 0, 0, 0, 1])
    assert np.asarray(lay.layer).tolist() == [0, 0, 0, 1, 1, 2]
    rep = lay.report
    assert rep.check.tolist() == ["single_element_layers", "few_element_layers", "intra_layer_transmissions"]
    assert rep.value.tolist() == [1.0, 2.0, 0.0] and rep.layers.tolist() == [[2], [1, 2], []]
    assert not rep.warn.any()                 # 6 grains: listed, not warned
    assert rep.message.tolist() == [
        "1 of 3 layers are a single element (layers [2]): n⁺, n⁻, c_α, σ_α say nothing there",
        "2 of 3 layers hold fewer than 3 elements",
        "0% of the transmissions stay inside a layer"]


def test_report_share_of_transmissions_inside_layers():
    # 0 -> 1 with 1 in the load set: 0 joins layer 0 (closure), a transmission inside it; 1 -> 2 down
    lay = _layering([0, 1], [1, 2], 3, [1], [0, 0, 1])
    assert np.asarray(lay.layer).tolist() == [0, 0, 1]
    intra = lay.report.set_index("check").loc["intra_layer_transmissions"]
    assert intra.value == 0.5 and intra.message == "50% of the transmissions stay inside a layer"
    # two of three inside: the closure message
    lay2 = _layering([0, 2, 1], [1, 1, 3], 4, [1], [0, 0, 0, 1])
    intra2 = lay2.report.set_index("check").loc["intra_layer_transmissions"]
    assert intra2.value == pytest.approx(2 / 3)
    assert intra2.message == "67% of the transmissions stay inside a layer: the closure merged most grains into few thick layers"


def test_a_long_column_warns():
    # 120 grains one above the other: 120 single-element layers, at least 100 reached grains
    n = 120
    src = np.arange(n - 1)
    on_floor = np.zeros(n, bool)
    on_floor[-1] = True
    with pytest.warns(gn.GranetWarning, match=r"degenerate layering: 120 of 120 layers are a single element "
                                              r"\(layers \[0, 1, 2, 3, 4, 5, 6, 7, 8, 9\]…\)"):
        lay = _layering(src, src + 1, n, [0], on_floor)
    rep = lay.report.set_index("check")
    assert rep.warn.tolist() == [True, True, False]
    # 99 grains: listed, not warned
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        small = _layering(np.arange(98), np.arange(1, 99), 99, [0], np.r_[np.zeros(98, bool), True])
    assert not small.report.warn.any() and small.report.value.iloc[0] == 99.0
