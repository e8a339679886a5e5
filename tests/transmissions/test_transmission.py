import numpy as np
import pytest

import granet as gn
from builders import random_packing


def test_pyramid_uniform(pyramid):
    T = gn.transmission(pyramid, gn.contacts(pyramid))
    np.testing.assert_allclose(T.matrix.toarray(), [[0, 0, 0], [0, 0, 0], [0.5, 0.5, 0]])
    assert T.supports.tolist() == [0, 0, 2] and T.carried.tolist() == [1, 1, 0]
    assert T.report.ok


def test_horizontal_contacts_carry_nothing():
    # two grains side by side on top of a third: the horizontal pair is ignored
    pk = gn.Packing([[0.0, 3.0], [2.0, 3.0], [1.0, 3.0 - np.sqrt(3)]], 1.0, floor=None)
    T = gn.transmission(pk, gn.contacts(pk))
    assert sorted(zip(T.senders.tolist(), T.supporters.tolist())) == [(0, 2), (1, 2)]


def test_floor_grain_passes_everything_to_floor():
    # grain 1 touches the floor and a lower neighbour (grain 0 sits in a dip): row stays empty
    pk = gn.Packing([[0.0, 0.9], [1.9, 1.0]], [0.9, 1.0], floor=0.0)
    assert pk.on_floor.tolist() == [True, True]
    T = gn.transmission(pk, gn.Contacts(2, [[0, 1]]))
    assert T.n_edges == 0


def test_lever_rule_balance():
    # top grain at x=1 on supports at x=0 and x=3: central forces give the lever rule
    pk = gn.Packing([[0.0, 0.0], [3.0, 0.0], [1.0, 1.0]], 0.1, on_floor=[True, True, False])
    K = gn.Contacts(3, [[0, 2], [1, 2]])
    T = gn.transmission(pk, K, rule="balance")
    np.testing.assert_allclose(T.matrix.toarray()[2], [2 / 3, 1 / 3, 0])
    assert len(T.report.balance_failures) == 0


def test_balance_reports_unstable_grain():
    # centre outside the support segment: no non-negative central forces balance it
    pk = gn.Packing([[0.0, 0.0], [1.0, 0.0], [2.0, 1.0]], 0.1, on_floor=[True, True, False])
    T = gn.transmission(pk, gn.Contacts(3, [[0, 2], [1, 2]]), rule="balance")
    assert T.report.balance_failures["grain"].tolist() == [2]
    assert T.matrix[2].sum() == pytest.approx(1.0)


def test_balance_3d_tripod():
    # sphere on three supports at the vertices of a triangle: each carries 1/3 when centred
    ang = np.radians([90, 210, 330])
    base = np.column_stack([np.cos(ang), np.sin(ang), np.zeros(3)])
    pk = gn.Packing(np.vstack([base, [0, 0, 1.0]]), 0.2, on_floor=[1, 1, 1, 0])
    T = gn.transmission(pk, gn.Contacts(4, [[0, 3], [1, 3], [2, 3]]), rule="balance")
    np.testing.assert_allclose(T.matrix.toarray()[3, :3], 1 / 3)


def test_balance_over_supported_is_least_norm():
    # four symmetric supports under a sphere: least-norm forces are equal
    ang = np.radians([0, 90, 180, 270])
    base = np.column_stack([np.cos(ang), np.sin(ang), np.zeros(4)])
    pk = gn.Packing(np.vstack([base, [0, 0, 1.0]]), 0.2, on_floor=[1, 1, 1, 1, 0])
    T = gn.transmission(pk, gn.Contacts(5, [[k, 4] for k in range(4)]), rule="balance")
    np.testing.assert_allclose(T.matrix.toarray()[4, :4], 0.25)


@pytest.mark.filterwarnings(r"ignore:\d+ pairs of grains overlap:granet.GranetWarning")
def test_random_rule_is_seeded_dirichlet():
    pk = random_packing(400, seed=4)
    K = gn.contacts(pk)
    T1 = gn.transmission(pk, K, rule="random", seed=7)
    T2 = gn.transmission(pk, K, rule="random", seed=7)
    np.testing.assert_array_equal(T1.fractions, T2.fractions)
    rows = np.asarray(T1.matrix.sum(axis=1)).ravel()
    s = T1.supports
    np.testing.assert_allclose(rows[s > 0], 1.0, rtol=1e-12)
    # two-support grains: the first fraction is uniform on [0, 1] (Dirichlet(1, 1))
    two = np.flatnonzero(s == 2)
    q = np.concatenate([gn.transmission(pk, K, rule="random", seed=k).fractions[
        gn.transmission(pk, K, rule="random", seed=k).indptr[two]] for k in range(20)])
    from scipy.stats import kstest
    assert kstest(q, "uniform").pvalue > 1e-3


def test_measured_forces_vector_and_scalar(pyramid):
    K = gn.contacts(pyramid)  # pairs (0,1), (0,2), (1,2)
    # forces exerted by pairs[:,0] on pairs[:,1]; grain 2 pushes 0 and 1 with
    # vertical parts 3 and 1 -> fractions 0.75 / 0.25
    F = np.array([[0.0, 0.0], [-np.sqrt(3), -3.0], [-1 / np.sqrt(3), 1.0]])
    F[1] *= -1  # pair (0, 2): force by 0 on 2 is minus the force by 2 on 0
    T = gn.transmission(pyramid, K, rule="measured", forces=F)
    np.testing.assert_allclose(T.matrix.toarray()[2], [0.75, 0.25, 0])
    T2 = gn.transmission(pyramid, K, rule="measured", forces=[0.0, 3.0, 1.0])
    np.testing.assert_allclose(T2.matrix.toarray()[2], [0.75, 0.25, 0])


def test_measured_scalar_forces_act_along_the_given_contact_normal(pyramid):
    # pair (1, 2) gets a vertical contact normal (as a non-central contact would):
    # its downward part is f, the branch-normal pair (0, 2) gives f*sqrt(3)/2
    p = np.array([[0, 1], [0, 2], [1, 2]])
    n = np.array([[1.0, 0.0], [0.5, np.sqrt(3) / 2], [0.0, 1.0]])
    K = gn.Contacts(3, p, attrs={"normal": n}, packing=pyramid)
    share = np.array([np.sqrt(3) / 2, 1.0]) / (1.0 + np.sqrt(3) / 2)
    for orientation in ("down", "force"):
        T = gn.transmission(pyramid, K, rule="measured", forces=[0.0, 1.0, 1.0],
                            orientation=orientation)
        np.testing.assert_allclose(T.matrix.toarray()[2, :2], share, rtol=1e-12)


@pytest.mark.parametrize("orientation", ["down", "force"])
def test_measured_forces_bad_shape_or_not_finite_name_the_contact(orientation):
    pk = gn.Packing([[0.0, 1.0], [2.0, 1.0], [1.0, 1.0 + np.sqrt(3)]], 1.0, ids=[10, 20, 30])
    K = gn.contacts(pk)
    with pytest.raises(gn.InputError, match=r"shape \(3, 2\)"):
        gn.transmission(pk, K, rule="measured", forces=1.0, orientation=orientation)
    with pytest.raises(gn.InputError, match=r"\[10, 30\] is not finite"):
        gn.transmission(pk, K, rule="measured", forces=[0.0, np.nan, 1.0], orientation=orientation)


def test_measured_negative_force_reported(pyramid):
    K = gn.contacts(pyramid)
    T = gn.transmission(pyramid, K, rule="measured", forces=[0.0, 2.0, -1.0])
    assert len(T.report.negative_forces) == 1
    np.testing.assert_allclose(T.matrix.toarray()[2], [1, 0, 0])


def test_callable_rule(pyramid):
    T = gn.transmission(pyramid, gn.contacts(pyramid), rule=lambda j, i, pk: pk.centres[i, 0] + 1)
    np.testing.assert_allclose(T.matrix.toarray()[2], [1 / 4, 3 / 4, 0])
    with pytest.raises(gn.InputError, match="accept"):
        gn.transmission(pyramid, gn.contacts(pyramid), rule=lambda j: j)


def test_cycle_is_named():
    with pytest.raises(gn.CycleError) as err:
        gn.Transmission.from_arrays(5, [0, 1, 2, 3, 4], [1, 2, 3, 1, 0], [1.0] * 5)
    cyc = err.value.cycle
    assert sorted(cyc) == [1, 2, 3]
    # consecutive grains of the cycle are edges j -> i
    edges = {(0, 1), (1, 2), (2, 3), (3, 1), (4, 0)}
    assert all((cyc[k], cyc[(k + 1) % 3]) in edges for k in range(3))


def test_tilted_periodic_gravity_can_make_a_cycle():
    # a ring of touching grains around a periodic box, tilted gravity: each
    # grain is 'above' its right neighbour -> an oriented cycle, reported
    n = 10
    x = np.column_stack([np.arange(n) * 2.0, np.ones(n)])
    pk = gn.Packing(x, 1.0, box=[2.0 * n], floor=None, down=[1.0, -0.2])
    with pytest.raises(gn.CycleError, match="cycle"):
        gn.transmission(pk, gn.contacts(pk))


def test_reports_and_strict():
    T = gn.Transmission.from_arrays(4, [0, 0, 1], [1, 2, 3], [0.5, 0.3, 1.0],
                                    on_floor=[False, False, True, False])
    assert T.report.bad_rows["grain"].tolist() == [0]
    np.testing.assert_allclose(T.report.bad_rows["row_sum"], [0.8])
    assert T.report.undersupported["grain"].tolist() == [3]
    with pytest.raises(gn.SupportError, match="fewer supports"):
        gn.Transmission.from_arrays(4, [0, 0, 1], [1, 2, 3], [0.5, 0.3, 1.0],
                                    on_floor=[False, False, True, False], strict=True)


def test_undersupported_in_packing_and_strict():
    # a 2D grain resting on one grain only (not on the floor) is under-supported
    pk = gn.Packing([[0.0, 1.0], [0.5, 1 + np.sqrt(4 - 0.25)]], 1.0)
    K = gn.contacts(pk)
    T = gn.transmission(pk, K)
    assert T.report.undersupported["grain"].tolist() == [1]
    with pytest.raises(gn.SupportError):
        gn.transmission(pk, K, strict=True)


@pytest.mark.parametrize("args, err", [
    ((3, [0, 0], [1, 1], [0.5, 0.5]), "more than once"),
    ((3, [0], [3], [1.0]), "outside"),
    ((3, [0], [1], [-1.0]), "negative"),
    ((3, [0], [1, 2], [1.0]), "differ"),
])
def test_from_arrays_errors(args, err):
    with pytest.raises(gn.InputError, match=err):
        gn.Transmission.from_arrays(*args)


def test_floor_grain_with_supports_refused():
    with pytest.raises(gn.InputError, match="floor"):
        gn.Transmission.from_arrays(2, [0], [1], [1.0], on_floor=[True, True])


@pytest.mark.filterwarnings(r"ignore:\d+ pairs of grains overlap:granet.GranetWarning")
def test_interop_roundtrip():
    pk = random_packing(80, seed=5)
    T = gn.transmission(pk, gn.contacts(pk), rule="random", seed=1)
    g = T.to_networkx()
    T2 = gn.Transmission.from_networkx(g)
    np.testing.assert_array_equal(T2.senders, T.senders)
    np.testing.assert_allclose(T2.fractions, T.fractions)
    np.testing.assert_array_equal(T2.on_floor, T.on_floor)
    T3 = gn.Transmission.from_igraph(T.to_igraph())
    np.testing.assert_allclose(T3.matrix.toarray(), T.matrix.toarray())
    np.testing.assert_allclose(T3.w0, T.w0)


def test_balance_uses_side_contact_without_passing_weight():
    # grain 2 rests on floor grain 0 (below-left) and is wedged against grain 1
    # at exactly its height: stable, all its weight goes to grain 0.
    h = 1 + np.sqrt(3)
    pk = gn.Packing([[0.0, 1.0], [3.0, h], [1.0, h]], 1.0, on_floor=[True, True, False])
    K = gn.Contacts(3, [[0, 2], [1, 2]])
    T = gn.transmission(pk, K, rule="balance")
    assert len(T.report.balance_failures) == 0
    np.testing.assert_allclose(T.matrix.toarray()[2], [1.0, 0, 0])
    # the scalar model still reports it: one support along gravity, D = 2
    assert T.report.undersupported["grain"].tolist() == [2]


def test_orientation_from_recorded_supports():
    # grain 2 rests stably on 0 and on 1, whose centre is higher than its own
    pk = gn.Packing([[0.0, 1.0], [2.0, 2.2], [1.0, 2.0]], 0.7, on_floor=[True, False, False])
    K = gn.Contacts(3, [[0, 2], [1, 2]], attrs={"sender": [2, 2]})
    by_height = gn.transmission(pk, K)
    assert sorted(zip(by_height.senders.tolist(), by_height.supporters.tolist())) == [(1, 2), (2, 0)]
    T = gn.transmission(pk, K, orientation="supports")
    assert sorted(zip(T.senders.tolist(), T.supporters.tolist())) == [(2, 0), (2, 1)]
    with pytest.raises(gn.InputError, match="sender"):
        gn.transmission(pk, gn.Contacts(3, [[0, 2]]), orientation="supports")


def test_supports_orientation_on_3d_deposition_conserves_and_has_D_supports():
    pk, K = gn.generate.deposition(600, dim=3, seed=5)
    T = gn.transmission(pk, K, orientation="supports")
    assert len(T.report.undersupported) == 0
    assert set(T.supports[~pk.on_floor].tolist()) == {3}
    res = gn.propagate(T)
    assert res.floor.sum() == pytest.approx(pk.weights.sum(), rel=1e-12)
