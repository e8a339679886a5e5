"""Layering.report by hand: element counts per layer, the share of transmissions inside layers,
and when a warning is raised."""

import numpy as np
import pytest

from builders import blames_the_caller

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
                                              r"\(layers \[0, 1, 2, 3, 4, 5, 6, 7, 8, 9\]…\)") as w:
        lay = _layering(src, src + 1, n, [0], on_floor)
    assert blames_the_caller(w[0])           # the warning points at the caller of gn.layers
    rep = lay.report.set_index("check")
    assert rep.warn.tolist() == [True, True, False]
    # 99 grains: listed, not warned
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        small = _layering(np.arange(98), np.arange(1, 99), 99, [0], np.r_[np.zeros(98, bool), True])
    assert not small.report.warn.any() and small.report.value.iloc[0] == 99.0


@pytest.mark.parametrize("n, dots", [(10, ""), (11, "…")])
def test_report_lists_ten_single_element_layers(n, dots):
    src = np.arange(n - 1)
    lay = _layering(src, src + 1, n, [0], np.r_[np.zeros(n - 1, bool), True])
    assert lay.report.message.iloc[0] == (f"{n} of {n} layers are a single element (layers {list(range(10))}"
                                          f"{dots}): n⁺, n⁻, c_α, σ_α say nothing there")


def test_report_without_transmissions():
    T = gn.Transmission.from_arrays(3, [], [], [], on_floor=[1, 1, 1])
    lay = gn.layers(gn.Neighbours(3, [[0, 1], [1, 2]]), T, load_set=[0])
    assert lay.report.value.iloc[2] == 0.0


def test_warning_thresholds_at_exactly_100_grains_and_3_layers():
    # 97 load grains each transmitting to grain 97, then 97 -> 98 -> 99: 100 reached grains,
    # layers 1, 2, 3 single elements: 3 = max(3, 10 % of 4 layers), so both element checks warn
    src = np.r_[np.arange(97), 97, 98]
    dst = np.r_[np.full(97, 97), 98, 99]
    with pytest.warns(gn.GranetWarning, match=r"degenerate layering: 3 of 4 layers are a single element"):
        lay = _layering(src, dst, 100, np.arange(97), np.r_[np.zeros(99, bool), True])
    assert lay.report.warn.tolist() == [True, True, False]


def test_half_of_the_transmissions_inside_layers_does_not_warn():
    # 34 units a -> b (b loaded, a joins layer 0 by closure), b -> c: 102 grains, 68 transmissions,
    # 34 inside layer 0: exactly one half, not "most"
    k = np.arange(34)
    a, b, c = 3 * k, 3 * k + 1, 3 * k + 2
    on_floor = np.zeros(102, bool)
    on_floor[c] = True
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        lay = _layering(np.r_[a, b], np.r_[b, c], 102, b, on_floor)
    intra = lay.report.set_index("check").loc["intra_layer_transmissions"]
    assert intra.value == 0.5 and not intra.warn
