"""propagate on small DAGs solved by hand: non-linear rules, stuck grains, the unsupported
warning's threshold and message, signed and zero weights, empty transmissions, and layer
recursions with unreached grains."""

import warnings

import numpy as np
import pytest

import granet as gn

# 0 -> 1, 0 -> 2, 1 -> 2, 1 -> 3, 2 -> 3 (grain 3 on the floor): levels 0, 1, 2, 3
SRC, DST = [0, 0, 1, 1, 2], [1, 2, 2, 3, 3]


def nonlinear(rule, w0=(3.0, 1.0, 1.0, 1.0)):
    return gn.Transmission(4, SRC, DST, None, w0=list(w0), on_floor=[False, False, False, True],
                           rule_fn=rule, nonlinear=True)


def test_nonlinear_rule_on_a_dag_solved_by_hand():
    # value 1 to the next grain (i = j + 1), the sender's weight w_j to any other:
    #   grain 0 (w 3): to 1 and 2 in the ratio 1 : 3        -> q = 1/4, 3/4
    #   grain 1 (w 1 + 3/4 = 7/4): to 2 and 3 as 1 : 7/4     -> q = 4/11, 7/11
    #   grain 2 (w 1 + 9/4 + 7/4 · 4/11 = 171/44): all to 3
    #   grain 3: 1 + 7/4 · 7/11 + 171/44 = 6, the whole applied weight
    T = nonlinear(lambda j, i, wj, pk: np.where(i == j + 1, 1.0, wj))
    res = gn.propagate(T)
    np.testing.assert_allclose(res.weights, [3.0, 1.75, 171 / 44, 6.0], rtol=1e-14)
    R = res.transmission
    assert R.senders.tolist() == SRC and R.supporters.tolist() == DST
    np.testing.assert_allclose(R.fractions, [0.25, 0.75, 4 / 11, 7 / 11, 1.0], rtol=1e-14)
    assert res.floor.tolist() == [0.0, 0.0, 0.0, 6.0] and res.unsupported_total == 0.0
    np.testing.assert_allclose(res.forces, [0.75, 2.25, 7 / 11, 49 / 44, 171 / 44], rtol=1e-14)


def test_a_rule_may_return_booleans_or_integers():
    # True for every edge is the uniform rule: each sender splits its weight evenly
    for rule in (lambda j, i, wj, pk: i > j, lambda j, i, wj, pk: np.full(j.size, 3)):
        res = gn.propagate(nonlinear(rule))
        np.testing.assert_allclose(res.transmission.fractions, [0.5, 0.5, 0.5, 0.5, 1.0], rtol=1e-15)
        # w1 = 1 + 3/2, w2 = 1 + 3/2 + 5/4, w3 = 1 + 5/4 + 15/4
        np.testing.assert_allclose(res.weights, [3.0, 2.5, 3.75, 6.0], rtol=1e-15)


def test_a_grain_whose_rule_gives_nothing_is_stuck_and_reported_unsupported():
    # grain 1's values are 0: it passes nothing on and keeps 1 + 3/2
    T = nonlinear(lambda j, i, wj, pk: np.where(j == 1, 0.0, 1.0))
    with pytest.warns(gn.GranetWarning, match=r"41\.7% of the applied weight ends unsupported, at 1 grains"):
        res = gn.propagate(T)
    np.testing.assert_allclose(res.weights, [3.0, 2.5, 2.5, 3.5], rtol=1e-15)
    assert res.unsupported.tolist() == [0.0, 2.5, 0.0, 0.0]
    assert res.floor.tolist() == [0.0, 0.0, 0.0, 3.5]
    np.testing.assert_allclose(res.transmission.fractions, [0.5, 0.5, 0.0, 0.0, 1.0])


def test_a_rules_float32_values_are_shared_in_float64():
    # 1 and 2^-24 sum to 1 in float32: each sender's total must be taken in float64, or the
    # fractions would sum to 1 + 2^-24 and create weight
    tiny = 2.0**-24
    T = nonlinear(lambda j, i, wj, pk: np.where(i == j + 1, 1.0, tiny).astype(np.float32))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        res = gn.propagate(T)
    np.testing.assert_allclose(res.transmission.fractions,
                               [1 / (1 + tiny), tiny / (1 + tiny), 1 / (1 + tiny), tiny / (1 + tiny), 1.0],
                               rtol=1e-15)
    assert res.floor_total == pytest.approx(6.0, rel=1e-15)


@pytest.mark.parametrize("bad", [
    lambda j, i, wj, pk: np.ones(j.size + 1),        # one value too many
    lambda j, i, wj, pk: np.ones(j.size)[:-1] if j[0] == 2 else np.ones(j.size),  # too few
    lambda j, i, wj, pk: np.where(j == 1, np.nan, 1.0),
    lambda j, i, wj, pk: np.where(j == 1, np.inf, 1.0),
    lambda j, i, wj, pk: np.where(j == 1, -1e-300, 1.0),
], ids=["long", "short", "nan", "inf", "negative"])
def test_a_rule_returning_bad_values_is_named(bad):
    with pytest.raises(gn.InputError, match="^the non-linear rule must return one finite value >= 0 per edge$"):
        gn.propagate(nonlinear(bad))


def test_negative_weights_and_loads_are_refused_on_a_packing_by_grain_id():
    pk = gn.Packing([[0.0, 1.0], [0.0, 3.0], [0.0, 5.0]], 1.0, ids=[7, 8, 9])
    T = gn.transmission(pk, gn.contacts(pk))
    # the first negative grain is named (not the first zero, nor the second negative)
    with pytest.raises(gn.InputError, match=r"^w0 of grain 8 must be >= 0, got -2\.0$"):
        gn.propagate(T, w0=[0.0, -2.0, -3.0])
    with pytest.raises(gn.InputError, match=r"^load of grain 9 must be >= 0, got -0\.5$"):
        gn.propagate(T, load=[0.0, 0.0, -0.5])
    # zero is a weight like any other: the column 9 -> 8 -> 7 -> floor carries the load only
    res = gn.propagate(T, w0=[0.0, 0.0, 0.0], load=[0.0, 0.0, 2.0])
    assert res.weights.tolist() == [2.0, 2.0, 2.0] and res.floor_total == 2.0


def test_signed_weights_on_an_abstract_network_are_solved():
    # 0 -> 1 -> 2 (2 a sink, nothing on the floor): every grain unsupported but 2 sums all
    T = gn.Transmission.from_arrays(3, [0, 1], [1, 2], [1.0, 1.0], on_floor=[False, False, False])
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a negative total does not warn: no fraction to report
        res = gn.propagate(T, w0=[1.0, -3.0, 0.5])
    assert res.weights.tolist() == [1.0, -2.0, -1.5]
    assert res.unsupported.tolist() == [0.0, 0.0, -1.5] and res.total == -1.5
    assert res.conservation_error == 0.0


def test_zero_weights_propagate_to_zeros_silently():
    T = gn.Transmission.from_arrays(3, [0, 1], [1, 2], [1.0, 1.0], on_floor=[False, False, False])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for method in ("topological", "sparse", "layers"):
            res = gn.propagate(T, w0=np.zeros(3), method=method)
            assert res.weights.tolist() == [0.0, 0.0, 0.0] and res.conservation_error == 0.0


def points_at_the_caller(warning):
    """The warning names the line that called propagate (its stack level). Under mutmut
    (tools/mutation.py) every granet function is wrapped in a trampoline that adds frames, so
    there the check cannot hold and is skipped; the plain test run makes it."""
    return warning.filename == __file__ or "mutmut" in warning.filename


def sink_and_floor(w_floor, w_sink, **kw):
    """Grain 0 on the floor, grain 1 a sink that is not: no edges."""
    return gn.Transmission.from_arrays(2, [], [], [], w0=[w_floor, w_sink],
                                       on_floor=[True, False], **kw)


def test_unsupported_warning_starts_above_five_percent():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        gn.propagate(sink_and_floor(19.0, 1.0))   # exactly 5 %: no warning
    with pytest.warns(gn.GranetWarning, match=r"^5\.1% of the applied weight ends unsupported") as rec:
        gn.propagate(sink_and_floor(18.98, 1.02))
    assert points_at_the_caller(rec[0])
    # the fraction, not the amount: a small total warns as much as a large one
    with pytest.warns(gn.GranetWarning, match=r"^10\.0% of the applied weight"):
        gn.propagate(sink_and_floor(0.09, 0.01))


def test_unsupported_warning_names_the_floor_policy_and_down():
    # down = (1, -3) / sqrt(10), named to 6 decimals
    pk = gn.Packing([[0.0, 1.0], [5.0, 1.0], [9.0, 1.0]], 1.0, weights=[1.0, 1.0, 2.0],
                    on_floor=[True, False, True], down=[1.0, -3.0])
    T = gn.transmission(pk, gn.contacts(pk))
    with pytest.warns(gn.GranetWarning) as rec:
        gn.propagate(T)
    msg = str(rec[0].message)
    assert msg.startswith("25.0% of the applied weight ends unsupported, at 1 grains that neither "
                          "rest on the floor nor pass weight on (floor: given flags, 2 grains; "
                          "down=[0.316228, -0.948683]). The usual causes are a wrong floor")
    # without a packing there is no floor policy to name
    with pytest.warns(gn.GranetWarning) as rec:
        gn.propagate(sink_and_floor(1.0, 1.0))
    assert "grains that neither rest on the floor nor pass weight on. The usual" in str(rec[0].message)


def test_bad_rows_warning_points_at_the_caller():
    T = gn.Transmission.from_arrays(2, [0], [1], [0.5])
    with pytest.warns(gn.GranetWarning, match=r"^weight is not conserved: floor 1\.5 \+ unsupported 0 "
                      r"!= applied 2 \(relative error 2\.50e-01\); 1 rows of Q do not sum to 1") as rec:
        gn.propagate(T)
    assert points_at_the_caller(rec[0])


def test_the_conservation_tolerance_is_relative_1e_9_inclusive():
    # grain 1 passes nothing to the floor grain 0 (a bad row): it loses its weight
    def lossy(w0):
        return gn.Transmission.from_arrays(2, [1], [0], [0.0], w0=w0, on_floor=[True, False])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        res = gn.propagate(lossy([1e9 - 1, 1.0]))  # relative error 1 / 1e9: within tolerance
    assert res.conservation_error == 1e-9
    with pytest.warns(gn.GranetWarning, match=r"relative error 2\.00e-09"):
        gn.propagate(lossy([1e9 - 2, 2.0]))
    # a total of 1 is checked like any other
    with pytest.warns(gn.GranetWarning, match=r"floor 0\.75 \+ unsupported 0 != applied 1 "):
        gn.propagate(lossy([0.75, 0.25]))


@pytest.mark.parametrize("method", ["topological", "sparse", "layers"])
def test_an_empty_transmission_has_no_weights(method):
    T = gn.Transmission.from_arrays(0, [], [], [])
    res = gn.propagate(T, method=method)
    assert res.weights.shape == (0,) and res.total == 0.0 and res.floor.shape == (0,)


def test_layer_recursion_solves_grains_the_layering_did_not_reach():
    # 0 -> 1 -> 2 reached from the load set {0}; 3 -> 4 -> 5 and 3 -> 5 are a separate piece
    # the layering never reaches (layer -1): they are solved together as the last block
    T = gn.Transmission.from_arrays(6, [0, 1, 3, 3, 4], [1, 2, 4, 5, 5], [1.0, 1.0, 0.5, 0.5, 1.0],
                                    w0=[1.0, 2.0, 3.0, 4.0, 5.0, 6.0])
    C = gn.Neighbours(6, [[0, 1], [1, 2], [3, 4], [4, 5], [3, 5]])
    lay = gn.layers(C, T, load_set=[0])  # no warning: the unreached grains are layer -1
    assert lay.layer.tolist()[3:] == [-1, -1, -1]
    res = gn.propagate(T, method="layers", layering=lay)
    # w3 = 4, w4 = 5 + 2, w5 = 6 + 2 + 7
    np.testing.assert_allclose(res.weights, [1.0, 3.0, 6.0, 4.0, 7.0, 15.0], rtol=1e-15)


def test_layer_recursion_with_transmissions_inside_a_layer():
    # a layering that puts 1 and 2 (1 -> 2) in one layer: the intra-layer solve carries 1 to 2
    T = gn.Transmission.from_arrays(4, [0, 0, 1, 2], [1, 2, 2, 3], [0.5, 0.5, 1.0, 1.0])
    C = gn.Neighbours(4, [[0, 1], [0, 2], [1, 2], [2, 3]])
    lay = gn.layers(C, T, load_set=[0])
    assert lay.layer[1] == lay.layer[2]
    res = gn.propagate(T, method="layers", layering=lay)
    # w1 = 1 + 1/2, w2 = 1 + 1/2 + 3/2, w3 = 1 + 3
    np.testing.assert_allclose(res.weights, [1.0, 1.5, 3.0, 4.0], rtol=1e-15)
