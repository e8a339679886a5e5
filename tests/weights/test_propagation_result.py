"""The Propagation result's tables, totals and repr on a small DAG solved by hand."""

import numpy as np
import pytest

import granet as gn

# grain 3 is a rattler by construction: every propagation here says how much weight it holds
# (asserted in the fixture; the tests check the amounts)
pytestmark = pytest.mark.filterwarnings(
    r"ignore:[0-9.]+% of the applied weight ends unsupported, at 1 grains:granet.GranetWarning")


@pytest.fixture
def solved():
    # 0 -> 1 (0.25), 0 -> 2 (0.75), 1 -> 2; grain 2 on the floor; grain 3 a rattler (a sink);
    # ids in arbitrary order
    pk = gn.Packing([[0.0, 3.0], [1.0, 2.0], [0.0, 1.0], [5.0, 4.0]], 0.5, ids=[40, 30, 20, 10],
                    on_floor=[False, False, True, False])
    T = gn.Transmission.from_arrays(4, [0, 0, 1], [1, 2, 2], [0.25, 0.75, 1.0],
                                    w0=[1.0, 2.0, 3.0, 4.0], packing=pk)
    with pytest.warns(gn.GranetWarning, match=r"24\.3% of the applied weight ends unsupported, at 1 "):
        return T, gn.propagate(T, load=[8.0, 0.0, 0.0, 0.5])  # 4.5 of 18.5 stuck on the rattler


def test_weights_floor_sinks_and_totals(solved):
    T, res = solved
    # w0 = 9, 1: 2 + 9/4, 2: 3 + 27/4 + 17/4, 3: 4.5 (stuck)
    np.testing.assert_allclose(res.weights, [9.0, 4.25, 14.0, 4.5])
    assert res.floor.tolist() == [0.0, 0.0, 14.0, 0.0]
    assert res.unsupported.tolist() == [0.0, 0.0, 0.0, 4.5]
    assert res.floor_total == 14.0 and res.unsupported_total == 4.5
    assert res.total == 18.5
    assert res.load.tolist() == [8.0, 0.0, 0.0, 0.5]
    np.testing.assert_allclose(res.forces, [9 * 0.25, 9 * 0.75, 4.25])
    assert res.conservation_error == 0.0
    assert repr(res) == "<Propagation N=4 total=18.5 floor=14 unsupported=4.5 method=topological>"


def test_no_load_means_zeros(solved):
    T, _ = solved
    res = gn.propagate(T)
    assert res.load.tolist() == [0.0] * 4 and res.total == 10.0


def test_grains_and_edges_tables_row_by_row(solved):
    T, res = solved
    g = res.grains()
    assert g.columns.tolist() == ["grain", "id", "w0", "load", "weight", "floor", "unsupported"]
    assert g.grain.tolist() == [0, 1, 2, 3] and g.id.tolist() == [40, 30, 20, 10]
    assert g.w0.tolist() == [1.0, 2.0, 3.0, 4.0] and g.load.tolist() == [8.0, 0.0, 0.0, 0.5]
    np.testing.assert_allclose(g.weight, [9.0, 4.25, 14.0, 4.5])
    assert g.floor.tolist() == [0, 0, 14.0, 0] and g.unsupported.tolist() == [0, 0, 0, 4.5]
    e = res.edges()
    assert e.columns.tolist() == ["sender", "supporter", "fraction", "force"]
    assert e.sender.tolist() == [0, 0, 1] and e.supporter.tolist() == [1, 2, 2]
    assert e.fraction.tolist() == [0.25, 0.75, 1.0]
    np.testing.assert_allclose(e.force, [2.25, 6.75, 4.25])
    # without a packing the ids are the indices
    T2 = gn.Transmission.from_arrays(2, [0], [1], [1.0])
    assert gn.propagate(T2).grains().id.tolist() == [0, 1]


@pytest.mark.parametrize("method", ["topological", "sparse", "layers"])
def test_every_method_reports_the_same_result(solved, method):
    T, ref = solved
    res = gn.propagate(T, load=[8.0, 0.0, 0.0, 0.5], method=method)
    assert res.method == method
    np.testing.assert_allclose(res.weights, ref.weights, rtol=1e-13)
    assert res.unsupported.tolist() == [0.0, 0.0, 0.0, 4.5]


def test_bad_method_and_layering_are_named(solved):
    T, _ = solved
    with pytest.raises(gn.InputError, match="unknown propagation method 'fast'"):
        gn.propagate(T, method="fast")
    other = gn.layers(gn.Neighbours(2, [[0, 1]]), gn.Transmission.from_arrays(2, [0], [1], [1.0]),
                      load_set=[0])
    with pytest.raises(gn.InputError, match="the layering belongs to another packing"):
        gn.propagate(T, method="layers", layering=other)


def test_floor_shares_split_a_grains_weight_between_the_floor_and_its_supports():
    # grain 0 passes half its weight to grain 1 and half to the floor; grain 1 all to the floor
    T = gn.Transmission.from_arrays(3, [0], [1], [0.5], w0=[1.0, 1.0, 2.0], floor_share=[0.5, 1.0, 0.0],
                                    on_floor=[True, True, False])
    with pytest.warns(gn.GranetWarning, match="50.0% of the applied weight ends unsupported"):
        res = gn.propagate(T)
    assert res.weights.tolist() == [1.0, 1.5, 2.0]
    assert res.floor.tolist() == [0.5, 1.5, 0.0] and res.floor_total == 2.0
    assert res.unsupported.tolist() == [0.0, 0.0, 2.0]


def test_conservation_error_is_nan_when_not_checked(solved):
    T, _ = solved
    res = gn.propagate(T, check=False)
    assert np.isnan(res.conservation_error)
    assert gn.propagate(T).conservation_error == 0.0
