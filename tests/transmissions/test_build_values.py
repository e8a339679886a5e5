"""Orienting contacts and applying the rules, by value: each case against hand-computed numbers
or a plain-Python reference, with the exact boundaries of every threshold and the messages of
every refusal (these tests kill the mutants of transmissions/_build.py and _rules.py)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import granet as gn
from granet.transmissions._build import horizontal_pairs, orient, orient_by_force, orient_by_supports
from granet.transmissions._rules import (balance_fractions, contact_force_vectors, normalise_rows,
                                         random_fractions, uniform_fractions)

S3 = math.sqrt(3.0)


def edges(T):
    """{(sender, supporter): fraction} of a transmission."""
    return {(int(j), int(i)): float(q) for j, i, q in zip(T.senders, T.supporters, T.fractions)}


def tower(**kw):
    """Grain 2 on grains 0 and 1 (floor), grain 3 on grain 2 only (not on the floor)."""
    x = [[0.0, 1.0], [2.0, 1.0], [1.0, 1.0 + S3], [1.0, 3.0 + S3]]
    return gn.Packing(x, 1.0, **kw)


# -- orient -----------------------------------------------------------------------------------

def test_orient_returns_the_edges_their_pairs_and_which_end_sends():
    # pairs (0, 2): 2 is higher, sends to 0 (the second of the pair sends); (2, 3): 3 sends
    # to 2 (second again); (0, 1) horizontal; add (1, 3) written with the higher grain first
    pk = gn.Packing([[0.0, 1.0], [2.0, 1.0], [1.0, 1.0 + S3], [3.0, 0.5]], 1.0, floor=None)
    K = gn.Contacts(4, [[0, 1], [0, 2], [1, 2], [1, 3]])
    src, dst, idx, first = orient(pk, K)
    assert src.tolist() == [2, 2, 1] and dst.tolist() == [0, 1, 3]
    assert idx.tolist() == [1, 2, 3] and first.tolist() == [False, False, True]


def test_orient_threshold_is_tol_times_the_mean_radius_inclusive():
    # radii 1 and 3: mean radius 2, tol 0.25 -> a height step of exactly 0.5 is horizontal,
    # a step just above it is oriented (either sign)
    for dz, want in [(0.5, []), (0.5 + 1e-9, [(1, 0)]), (-0.5, []), (-0.5 - 1e-9, [(0, 1)])]:
        pk = gn.Packing([[0.0, 0.0], [4.0, dz]], [1.0, 3.0], floor=None)
        src, dst, _, _ = orient(pk, gn.Contacts(2, [[0, 1]]), tol=0.25)
        assert list(zip(src.tolist(), dst.tolist())) == want, dz
        T = gn.transmission(pk, gn.Contacts(2, [[0, 1]]), tol=0.25)
        assert sorted(edges(T)) == want, dz


def test_orient_drops_floor_senders_only():
    # grain 1 on the floor rests on grain 0 (lower, also a sender's target): dropped;
    # grain 2 (not on the floor) higher than grain 1 keeps its edge onto the floor grain
    pk = gn.Packing([[0.0, 0.5], [1.5, 1.0], [1.5, 3.0]], 1.0, on_floor=[True, True, False])
    src, dst, idx, _ = orient(pk, gn.Contacts(3, [[0, 1], [1, 2]]))
    assert src.tolist() == [2] and dst.tolist() == [1] and idx.tolist() == [1]


def test_horizontal_pairs_both_ways_without_floor_senders():
    # (0, 1) level, (1, 2) level, (0, 3) vertical; grain 0 on the floor
    pk = gn.Packing([[0.0, 1.0], [2.0, 1.0], [4.0, 1.0], [0.0, 3.0]], 1.0,
                    on_floor=[True, False, False, False])
    hs, hd = horizontal_pairs(pk, gn.Contacts(4, [[0, 1], [1, 2], [0, 3]]))
    assert sorted(zip(hs.tolist(), hd.tolist())) == [(1, 0), (1, 2), (2, 1)]
    # the same inclusive threshold as orient: a step of exactly tol * mean radius is level
    pk = gn.Packing([[0.0, 0.0], [4.0, 0.5]], [1.0, 3.0], floor=None)
    for tol, want in [(0.25, [(0, 1), (1, 0)]), (0.2499, [])]:
        hs, hd = horizontal_pairs(pk, gn.Contacts(2, [[0, 1]]), tol=tol)
        assert sorted(zip(hs.tolist(), hd.tolist())) == want


# -- orientation="supports" ---------------------------------------------------------------------

def test_supports_orientation_takes_the_recorded_sender_at_either_end():
    # grain 3 rests on 2 (recorded as pairs[:, 1] = 3), grain 2 on 0 and 1; grain 0 on the
    # floor is recorded as resting on 1 (a floor sender: dropped)
    pk = tower(on_floor=[True, True, False, False])
    K = gn.Contacts(4, [[0, 1], [0, 2], [1, 2], [2, 3]], attrs={"sender": [0, 2, 2, 3]})
    src, dst, idx, first = orient_by_supports(pk, K)
    assert src.tolist() == [2, 2, 3] and dst.tolist() == [0, 1, 2]
    assert idx.tolist() == [1, 2, 3] and first.tolist() == [False, False, False]
    K = gn.Contacts(4, [[0, 2], [1, 2], [2, 3]], attrs={"sender": [0, 1, 2]})
    src, dst, idx, first = orient_by_supports(pk, K)  # against the heights: taken as recorded
    assert src.tolist() == [2] and dst.tolist() == [3] and first.tolist() == [True]


def test_supports_orientation_refusals_name_the_problem():
    pk = tower()
    with pytest.raises(gn.InputError, match=r'orientation="supports" needs contacts with a "sender"'):
        gn.transmission(pk, gn.Contacts(4, [[0, 2]]), orientation="supports")
    K = gn.Contacts(4, [[0, 2], [1, 2]], attrs={"sender": [2, 3]})
    with pytest.raises(gn.InputError, match=r"sender of contact \[1, 2\] is grain 3, not one of the pair"):
        gn.transmission(pk, K, orientation="supports")


def test_measured_rule_with_supports_orientation_signs_the_force_by_the_sender():
    # grain 2 rests on 0 and 1; the force by pairs[:, 0] = 0 on 2 points up (0 pushes 2 up),
    # so 2 pushes 0 down with 3; pair (1, 2): 1 pushes 2 up with 1
    pk = tower()
    K = gn.Contacts(4, [[0, 2], [1, 2]], attrs={"sender": [2, 2]})
    F = np.array([[0.0, 3.0], [0.0, 1.0]])
    T = gn.transmission(pk, K, rule="measured", forces=F, orientation="supports")
    assert edges(T) == pytest.approx({(2, 0): 0.75, (2, 1): 0.25}, rel=1e-15)


# -- transmission(): arguments ---------------------------------------------------------------

def test_transmission_argument_refusals_name_the_argument():
    pk = tower()
    K = gn.contacts(pk)
    with pytest.raises(gn.InputError, match="contacts are on 3 grains, the packing has 4"):
        gn.transmission(pk, gn.Contacts(3, [[0, 2]]))
    with pytest.raises(gn.InputError, match="tol"):
        gn.transmission(pk, K, tol=-1e-3)
    with pytest.raises(gn.InputError, match="seed"):
        gn.transmission(pk, K, seed="x")
    with pytest.raises(gn.InputError, match=r'orientation must be "down", "supports" or "force", got \'up\''):
        gn.transmission(pk, K, orientation="up")
    with pytest.raises(gn.InputError, match=r'orientation="force" goes with rule="measured"'):
        gn.transmission(pk, K, orientation="force")
    with pytest.raises(gn.InputError, match=r'orientation="force" goes with rule="measured"'):
        gn.transmission(pk, K, rule="measured", forces=np.ones((K.n_pairs, 2)), nonlinear=True,
                        orientation="force")
    with pytest.raises(gn.InputError, match=r'wall_forces= is used with orientation="force" only'):
        gn.transmission(pk, K, wall_forces=np.zeros((4, 2)))
    with pytest.raises(gn.InputError, match=r"unknown transmission rule 'even'; use 'uniform', 'random', "
                                            r"\('dirichlet', a\), 'balance', 'measured' or a callable"):
        gn.transmission(pk, K, rule="even")
    for orientation in ("down", "force", None):
        with pytest.raises(gn.InputError, match=r'rule="measured" needs forces \(or contacts.attrs\["force"\]\)'):
            gn.transmission(pk, K, rule="measured", orientation=orientation)
    with pytest.raises(gn.InputError, match=r"Dirichlet parameter a of rule=\('dirichlet', a\)"):
        gn.transmission(pk, K, rule=("dirichlet", 0.0))


def test_transmission_records_the_rule_name():
    pk = tower()
    K = gn.contacts(pk)

    def heavier_left(j, i, pk):
        return 2.0 - pk.centres[i, 0] / 2

    assert gn.transmission(pk, K).rule == "uniform"
    assert gn.transmission(pk, K, rule=("dirichlet", 2.0), seed=1).rule == ("dirichlet", 2.0)
    T = gn.transmission(pk, K, rule=heavier_left)
    assert T.rule == "heavier_left"
    # grain 2 on 0 (x = 0, value 2) and 1 (x = 2, value 1); grain 3 on 2 alone
    assert edges(T) == pytest.approx({(2, 0): 2 / 3, (2, 1): 1 / 3, (3, 2): 1.0}, rel=1e-15)


def test_callable_rule_values_are_checked_by_edge():
    pk = tower()
    K = gn.contacts(pk)
    with pytest.raises(gn.InputError, match=r"the rule returned shape \(2,\), expected \(3,\): one value per edge"):
        gn.transmission(pk, K, rule=lambda j, i, pk: np.ones(2))
    # edges in canonical order: (2, 0), (2, 1), (3, 2)
    with pytest.raises(gn.InputError, match=r"the rule returned -1.0 for edge 1; values must be finite and >= 0"):
        gn.transmission(pk, K, rule=lambda j, i, pk: np.array([1.0, -1.0, 1.0]))
    with pytest.raises(gn.InputError, match=r"the rule returned inf for edge 2"):
        gn.transmission(pk, K, rule=lambda j, i, pk: np.array([1.0, 0.0, np.inf]))
    with pytest.raises(gn.InputError, match=r"the rule returned nan for edge 0"):
        gn.transmission(pk, K, rule=lambda j, i, pk: np.array([np.nan, 1.0, 1.0]))
    # zero values are allowed: that edge carries nothing and is left out of T
    T = gn.transmission(pk, K, rule=lambda j, i, pk: np.array([0.0, 1.0, 1.0]))
    assert edges(T) == {(2, 1): 1.0, (3, 2): 1.0}


def test_callable_rule_signature_is_checked():
    pk = tower()
    K = gn.contacts(pk)
    with pytest.raises(gn.InputError, match=r"rule callable 'two' must accept \(senders, supporters, packing\)"):
        def two(j, i):
            return np.ones(j.size)
        gn.transmission(pk, K, rule=two)
    with pytest.raises(gn.InputError, match=r"must accept \(senders, supporters, w_senders, packing\)"):
        gn.transmission(pk, K, rule=lambda j, i, pk: np.ones(j.size), nonlinear=True)
    # *args takes any number; a callable without a signature is taken as it is
    T = gn.transmission(pk, K, rule=lambda *a: np.ones(a[0].size))
    assert edges(T) == {(2, 0): 0.5, (2, 1): 0.5, (3, 2): 1.0}

    class Rule:
        __signature__ = property(lambda self: (_ for _ in ()).throw(ValueError("no signature")))

        def __call__(self, j, i, pk):
            return np.ones(j.size)

    T = gn.transmission(pk, K, rule=Rule())
    assert T.rule == "callable" and edges(T) == {(2, 0): 0.5, (2, 1): 0.5, (3, 2): 1.0}


def test_nonlinear_rule_is_kept_unapplied():
    pk = tower()
    K = gn.contacts(pk)

    def by_weight(j, i, w, pk):
        return w + i

    T = gn.transmission(pk, K, rule=by_weight, nonlinear=True)
    assert T.nonlinear and T.rule == "by_weight" and T.fractions is None
    assert sorted(zip(T.senders.tolist(), T.supporters.tolist())) == [(2, 0), (2, 1), (3, 2)]


def test_uniform_and_random_rules_by_value():
    pk = tower()
    K = gn.contacts(pk)
    assert edges(gn.transmission(pk, K)) == {(2, 0): 0.5, (2, 1): 0.5, (3, 2): 1.0}
    # the seeded rule draws one exponential per edge in canonical order, normalised per sender
    x = np.random.default_rng(3).standard_exponential(3)
    want = {(2, 0): x[0] / (x[0] + x[1]), (2, 1): x[1] / (x[0] + x[1]), (3, 2): 1.0}
    assert edges(gn.transmission(pk, K, rule="random", seed=3)) == pytest.approx(want, rel=1e-15)
    x = np.random.default_rng(3).standard_gamma(2.5, 3)
    want = {(2, 0): x[0] / (x[0] + x[1]), (2, 1): x[1] / (x[0] + x[1]), (3, 2): 1.0}
    T = gn.transmission(pk, K, rule=("dirichlet", 2.5), seed=3)
    assert edges(T) == pytest.approx(want, rel=1e-15)


def test_rule_helpers_by_value():
    src = np.array([0, 0, 0, 2, 3, 3])
    assert uniform_fractions(src, 5).tolist() == [1 / 3] * 3 + [1.0, 0.5, 0.5]
    q = normalise_rows(src, np.array([1.0, 2.0, 1.0, 5.0, 0.0, 0.0]), 5)
    assert q.tolist() == [0.25, 0.5, 0.25, 1.0, 0.0, 0.0]  # an all-zero row stays zero
    g = np.random.default_rng(9).standard_exponential(6)
    np.testing.assert_allclose(random_fractions(src, 5, seed=9),
                               g / np.bincount(src, g, minlength=5)[src], rtol=1e-15)
    g = np.random.default_rng(9).standard_gamma(0.5, 6)
    np.testing.assert_allclose(random_fractions(src, 5, seed=9, alpha=0.5),
                               g / np.bincount(src, g, minlength=5)[src], rtol=1e-15)


# -- balance --------------------------------------------------------------------------------

def test_balance_failure_reports_grain_id_supports_and_the_cone_distance():
    # grain 2 at (2, 1) on supports at (0, 0) and (1, 0): both branch vectors point left,
    # so no non-negative pair of central forces balances the weight (0, -1). The nearest
    # balance is along the steeper branch u = (-1, -1)/sqrt2: residual |g - (g.u) u| = 1/sqrt2,
    # all the weight to grain 1
    pk = gn.Packing([[0.0, 0.0], [1.0, 0.0], [2.0, 1.0]], 0.1, on_floor=[True, True, False],
                    ids=[7, 8, 9])
    T = gn.transmission(pk, gn.Contacts(3, [[0, 2], [1, 2]]), rule="balance")
    fail = T.report.balance_failures
    assert fail.columns.tolist() == ["grain", "id", "supports", "residual"]
    assert fail["grain"].tolist() == [2] and fail["id"].tolist() == [9] and fail["supports"].tolist() == [2]
    assert fail["residual"].tolist() == pytest.approx([1 / math.sqrt(2)], rel=1e-12)
    assert edges(T) == pytest.approx({(2, 1): 1.0}, rel=1e-12)
    assert fail["grain"].dtype == np.int64 and fail["residual"].dtype == np.float64


def test_balance_failures_are_sorted_by_grain_across_support_counts():
    # grain 3 (two supports, both to its left) and grain 4 (one support, off to the side)
    # fail; the table lists them by grain
    pk = gn.Packing([[0.0, 0.0], [1.0, 0.0], [10.0, 0.0], [2.0, 1.0], [11.0, 1.0]], 0.1,
                    on_floor=[True, True, True, False, False])
    T = gn.transmission(pk, gn.Contacts(5, [[0, 3], [1, 3], [2, 4]]), rule="balance")
    fail = T.report.balance_failures
    assert fail["grain"].tolist() == [3, 4] and fail["supports"].tolist() == [2, 1]
    # one support at 45 degrees: the best central force leaves |g| sin 45 unbalanced
    assert fail["residual"].tolist() == pytest.approx([1 / math.sqrt(2)] * 2, rel=1e-12)


def test_balance_one_support_straight_below_is_exact():
    pk = gn.Packing([[0.0, 0.0], [0.0, 2.0]], 1.0, on_floor=[True, False])
    T = gn.transmission(pk, gn.Contacts(2, [[0, 1]]), rule="balance")
    assert len(T.report.balance_failures) == 0 and edges(T) == {(1, 0): 1.0}


def test_balance_lever_rule_with_unequal_arms_by_hand():
    # grain at (1, 1) on supports at (0, 0) and (3, 0): u1 = (-1, -1)/sqrt2, u2 = (2, -1)/sqrt5;
    # f1 u1 + f2 u2 = (0, -1): f1 = 2 sqrt2 / 3, f2 = sqrt5 / 3, vertical parts 2/3 and 1/3
    pk = gn.Packing([[0.0, 0.0], [3.0, 0.0], [1.0, 1.0]], 0.1, on_floor=[True, True, False])
    src, dst = np.array([2, 2]), np.array([0, 1])
    q, fail = balance_fractions(pk, src, dst, np.array([0, 0, 0, 2]))
    np.testing.assert_allclose(q, [2 / 3, 1 / 3], rtol=1e-12)
    assert len(fail) == 0


def test_balance_degenerate_supports_fall_back_to_nonnegative_forces():
    # two supports straight below along the same line (determinant 0): NNLS balances the
    # weight with either; the least-norm refinement on the active set keeps a balance
    pk = gn.Packing([[0.0, 0.0], [0.0, -2.0], [0.0, 2.0]], 1.0, on_floor=[True, True, False])
    q, fail = balance_fractions(pk, np.array([2, 2]), np.array([0, 1]), np.array([0, 0, 0, 2]))
    assert len(fail) == 0 and q.sum() == pytest.approx(1.0, rel=1e-12) and np.all(q >= 0)


def test_balance_over_supported_with_a_side_contact_above_takes_nonnegative_forces():
    # a disk at (0, 1) on supports at (-1, 0) and (1, 0), touching a grain at (1, 1.5) above
    # its side. The least-norm solution of U f = g pulls on that grain (negative force), so
    # NNLS is used: the symmetric pair alone balances it (f = 1/sqrt2 each, half the weight
    # each), the side grain carries nothing
    pk = gn.Packing([[-1.0, 0.0], [1.0, 0.0], [1.0, 1.5], [0.0, 1.0]], 0.1,
                    on_floor=[True, True, True, False])
    src, dst = np.array([3, 3, 3]), np.array([0, 1, 2])
    U = np.array([[-1.0, 1.0, 1.0], [-1.0, -1.0, 0.5]]) / np.sqrt([2.0, 2.0, 1.25])
    assert (np.linalg.pinv(U) @ np.array([0.0, -1.0]))[2] < 0  # the premise
    q, fail = balance_fractions(pk, src, dst, np.array([0, 0, 0, 0, 3]))
    np.testing.assert_allclose(q, [0.5, 0.5, 0.0], atol=1e-12)
    assert len(fail) == 0


# -- measured forces ------------------------------------------------------------------------

def test_contact_force_vectors_by_value_and_refusals():
    pk = gn.Packing([[0.0, 1.0], [2.0, 1.0], [1.0, 1.0 + S3]], 1.0, ids=[10, 20, 30])
    K = gn.contacts(pk)  # pairs (0, 1), (0, 2), (1, 2) with unit normals from 0 to 1
    F = contact_force_vectors(pk, K, [2.0, 1.0, 4.0])
    np.testing.assert_allclose(F, [[2.0, 0.0], [0.5, S3 / 2], [-2.0, 2 * S3]], atol=1e-15)
    # without stored normals: the unit branch vector from pairs[:, 0] to pairs[:, 1]
    bare = gn.Contacts(3, K.pairs)
    np.testing.assert_allclose(contact_force_vectors(pk, bare, [2.0, 1.0, 4.0]), F, atol=1e-12)
    V = np.arange(6.0).reshape(3, 2)
    assert contact_force_vectors(pk, K, V).tolist() == V.tolist()
    with pytest.raises(gn.InputError, match=r"forces must have shape \(3, 2\) \(vector force by pairs\[:, 0\] "
                                            r"on pairs\[:, 1\]\) or \(3,\) \(normal forces\), got \(3, 3\)"):
        contact_force_vectors(pk, K, np.ones((3, 3)))
    with pytest.raises(gn.InputError, match=r"force of the contact between grains \(ids\) \[20, 30\] is not finite"):
        contact_force_vectors(pk, K, [[0, 0], [1, 1], [np.inf, 0]])


def test_normals_of_the_wrong_width_are_refused_not_replaced():
    # 3-D normals on a 2-D packing: a bug upstream, not a reason to fall back to the branch
    pk = gn.Packing([[0.0, 1.0], [2.0, 1.0], [1.0, 1.0 + S3]], 1.0)
    p = [[0, 1], [0, 2], [1, 2]]
    K = gn.Contacts(3, p, attrs={"normal": np.tile([0.0, 0.0, 1.0], (3, 1))}, packing=pk)
    msg = r'contacts.attrs\["normal"\] has shape \(3, 3\), expected \(3, 2\)'
    with pytest.raises(gn.InputError, match=msg):
        contact_force_vectors(pk, K, [1.0, 1.0, 1.0])
    for orientation in ("down", "force"):
        with pytest.raises(gn.InputError, match=msg):
            gn.transmission(pk, K, rule="measured", forces=[1.0, 1.0, 1.0], orientation=orientation)
    K1 = gn.Contacts(3, p, attrs={"normal": np.ones(3)}, packing=pk)
    with pytest.raises(gn.InputError, match=r'has shape \(3,\), expected \(3, 2\)'):
        contact_force_vectors(pk, K1, [1.0, 1.0, 1.0])
    # vector forces need no normals, whatever is stored
    V = np.ones((3, 2))
    assert contact_force_vectors(pk, K, V).tolist() == V.tolist()


def test_measured_negative_forces_are_listed_with_sender_supporter_and_value():
    # grain 3 on 2 pulls (force by 2 on 3 pointing down -> 3 pushes 2 with -2 downward)
    pk = tower()
    K = gn.Contacts(4, [[0, 2], [1, 2], [2, 3]])
    F = np.array([[0.0, 3.0], [0.0, 1.0], [0.0, -2.0]])  # by pairs[:, 0] on pairs[:, 1]
    T = gn.transmission(pk, K, rule="measured", forces=F, orientation="down")
    assert T.rule == "measured"
    neg = T.report.negative_forces
    assert neg.columns.tolist() == ["sender", "supporter", "f_down"]
    assert neg["sender"].tolist() == [3] and neg["supporter"].tolist() == [2]
    assert neg["f_down"].tolist() == [-2.0]
    assert edges(T) == pytest.approx({(2, 0): 0.75, (2, 1): 0.25}, rel=1e-15)


def test_measured_forces_default_to_the_stored_attribute():
    pk = tower()
    F = np.array([[0.0, 3.0], [0.0, 1.0], [0.0, 2.0]])
    K = gn.Contacts(4, [[0, 2], [1, 2], [2, 3]], attrs={"force": F})
    want = {(2, 0): 0.75, (2, 1): 0.25, (3, 2): 1.0}
    # vector forces: orientation "force" by default; both orientations agree here
    for orientation in (None, "force", "down"):
        T = gn.transmission(pk, K, rule="measured", orientation=orientation)
        assert edges(T) == pytest.approx(want, rel=1e-15), orientation
    assert gn.transmission(pk, K, rule="measured").cycles == "condense"  # built by force
    # scalar stored forces: by height ("down")
    Ks = gn.Contacts(4, [[0, 2], [1, 2], [2, 3]], attrs={"force": [3.0, 1.0, 2.0]}, packing=pk)
    T = gn.transmission(pk, Ks, rule="measured")
    # normal of (0, 2) is the branch (1, sqrt3)/2: downward part 3 sqrt3/2; (1, 2): sqrt3/2
    assert edges(T) == pytest.approx(want, rel=1e-12)


# -- orientation="force" ----------------------------------------------------------------------

def test_orient_by_force_direction_value_and_wall_push():
    pk = tower()
    K = gn.Contacts(4, [[0, 1], [0, 2], [1, 2], [2, 3]])
    # by pairs[:, 0] on pairs[:, 1]: 0 and 1 push sideways (nothing), 0 pushes 2 up (2 -> 0,
    # 3), 1 pushes 2 down (1 -> 2, 1: a hanging grain), 2 pushes 3 up (3 -> 2, 2)
    F = np.array([[5.0, 0.0], [1.0, 3.0], [-1.0, -1.0], [0.5, 2.0]])
    wf = np.array([[0.0, 4.0], [7.0, -1.0], [0.0, 0.0], [0.0, 1.5]])  # walls on the grains
    src, dst, val, floor_val = orient_by_force(pk, K, F, wall_forces=wf)
    assert src.tolist() == [2, 1, 3] and dst.tolist() == [0, 2, 2] and val.tolist() == [3.0, 1.0, 2.0]
    assert floor_val.tolist() == [4.0, 0.0, 0.0, 1.5]  # a grain pulled down by a wall pushes nothing
    assert orient_by_force(pk, K, F)[3] is None
    with pytest.raises(gn.InputError, match=r"wall_forces must have shape \(4, 2\), got \(4, 3\)"):
        orient_by_force(pk, K, F, wall_forces=np.zeros((4, 3)))


def test_force_transmission_with_walls_shares_between_grains_and_floor():
    # grain 2 pushes 3 into grain 0, 1 into grain 1 and 4 into the wall: fractions 3/8, 1/8,
    # floor share 1/2; grain 3 pushes 2 into grain 2 and nothing into walls; grains 0 and 1
    # push only walls (share 1); grain 2's wall force may be given on the contacts
    pk = tower()
    F = np.array([[0.0, 3.0], [0.0, 1.0], [0.0, 2.0]])
    wf = np.array([[0.0, 5.0], [0.0, 3.0], [0.0, 4.0], [0.0, 0.0]])
    K = gn.Contacts(4, [[0, 2], [1, 2], [2, 3]], attrs={"force": F}, packing=pk, wall_forces=wf)
    for T in (gn.transmission(pk, K, rule="measured"),
              gn.transmission(pk, gn.Contacts(4, K.pairs, packing=pk), rule="measured",
                              forces=F, wall_forces=wf)):
        assert T.rule == "measured"
        assert edges(T) == pytest.approx({(2, 0): 3 / 8, (2, 1): 1 / 8, (3, 2): 1.0}, rel=1e-15)
        assert np.asarray(T.floor_share).tolist() == [1.0, 1.0, 0.5, 0.0]
        w = gn.propagate(T).floor
        np.testing.assert_allclose(w.sum(), pk.weights.sum(), rtol=1e-12)
    # a grain touching nothing and no wall: share 0, not nan
    wf0 = wf.copy()
    wf0[3] = 0.0
    Kc = gn.Contacts(4, [[0, 2], [1, 2]], packing=pk)
    T = gn.transmission(pk, Kc, rule="measured", forces=F[:2], wall_forces=wf0)
    assert np.asarray(T.floor_share).tolist() == [1.0, 1.0, 0.5, 0.0]


def test_force_transmission_without_walls_drops_floor_senders():
    # floor grain 0 pushes grain 1 down (a floor grain "hanging" on another): without wall
    # forces a floor grain passes everything to the floor, so that edge is dropped
    pk = tower(on_floor=[True, True, False, False])
    K = gn.Contacts(4, [[0, 1], [0, 2], [1, 2], [2, 3]])
    F = np.array([[0.0, -1.0], [0.0, 3.0], [0.0, 1.0], [0.0, 2.0]])
    T = gn.transmission(pk, K, rule="measured", forces=F)
    assert edges(T) == pytest.approx({(2, 0): 0.75, (2, 1): 0.25, (3, 2): 1.0}, rel=1e-15)
    assert T.cycles == "condense" and np.asarray(T.floor_share).tolist() == [1.0, 1.0, 0.0, 0.0]


# -- more boundaries and pass-throughs ---------------------------------------------------------

def test_default_tol_is_a_billionth_of_the_mean_radius():
    # a step of 1e-3 (unit radii) is oriented with the default tol, a step of 1e-10 is level
    pk = gn.Packing([[0.0, 0.0], [2.0, 1e-3], [4.0, 1e-3 + 1e-10]], 1.0, floor=None)
    K = gn.Contacts(3, [[0, 1], [1, 2]])
    src, dst, _, _ = orient(pk, K)
    assert src.tolist() == [1] and dst.tolist() == [0]
    hs, hd = horizontal_pairs(pk, K)
    assert sorted(zip(hs.tolist(), hd.tolist())) == [(1, 2), (2, 1)]


def test_balance_side_contacts_use_the_given_tol():
    # grain 2 rests on floor grain 0 (below left) and touches grain 1 on its right, 0.1
    # lower: with tol = 0.2 (threshold 0.2 for unit radii) that contact is level, so it
    # pushes sideways and grain 2 is stable with all its weight on grain 0; with the default
    # tol it is a second support
    h = 1 + S3
    pk = gn.Packing([[0.0, 1.0], [3.0, h - 0.1], [1.0, h]], 1.0, on_floor=[True, True, False])
    K = gn.Contacts(3, [[0, 2], [1, 2]])
    T = gn.transmission(pk, K, rule="balance", tol=0.2)
    assert len(T.report.balance_failures) == 0 and edges(T) == pytest.approx({(2, 0): 1.0})
    T = gn.transmission(pk, K, rule="balance")
    assert sorted(edges(T)) == [(2, 0), (2, 1)] and len(T.report.balance_failures) == 0


def test_nameless_callable_with_too_few_arguments_is_named_by_its_repr():
    class One:
        def __call__(self, j):
            return j

        def __repr__(self):
            return "<One rule>"

    pk = tower()
    with pytest.raises(gn.InputError, match=r"rule callable <One rule> must accept \(senders, supporters, packing\)"):
        gn.transmission(pk, gn.contacts(pk), rule=One())


def test_callable_rule_gets_senders_supporters_and_packing():
    pk = tower()
    K = gn.contacts(pk)
    # value j + 2 i + x_i: edges (2, 0): 2, (2, 1): 6, (3, 2): 8 + 1
    T = gn.transmission(pk, K, rule=lambda j, i, p: j + 2 * i + p.centres[i, 0])
    assert edges(T) == pytest.approx({(2, 0): 0.25, (2, 1): 0.75, (3, 2): 1.0}, rel=1e-15)
    # values that are not numbers (None) become nan and are refused, naming the edge
    with pytest.raises(gn.InputError, match=r"the rule returned nan for edge 1"):
        gn.transmission(pk, K, rule=lambda j, i, p: [1.0, None, 1.0])
    # integer values are fractions like floats
    T = gn.transmission(pk, K, rule=lambda j, i, p: [1, 3, 2])
    assert edges(T) == {(2, 0): 0.25, (2, 1): 0.75, (3, 2): 1.0}


def test_w0_contacts_and_strict_reach_the_transmission():
    pk = tower()
    K = gn.Contacts(4, [[0, 2], [1, 2], [2, 3]])
    w0 = [1.0, 2.0, 3.0, 4.0]
    for kw in ({}, {"rule": "measured", "forces": np.array([[0.0, 3.0], [0.0, 1.0], [0.0, 2.0]])}):
        T = gn.transmission(pk, K, w0=w0, **kw)
        assert np.asarray(T.w0).tolist() == w0 and T.contacts is K and T.packing is pk
        assert np.asarray(gn.transmission(pk, K, **kw).w0).tolist() == pk.weights.tolist()
    # grain 3 rests on one grain: strict refuses it, by height and by force
    with pytest.raises(gn.SupportError):
        gn.transmission(pk, K, strict=True)
    with pytest.raises(gn.SupportError):
        gn.transmission(pk, K, rule="measured", forces=np.array([[0.0, 3.0], [0.0, 1.0], [0.0, 2.0]]),
                        strict=True)


def test_force_orientation_works_on_a_plain_grain_graph():
    # a GrainGraph has no wall_forces attribute: without wall forces the floor grains pass
    # everything to the floor
    from granet.network._graph import GrainGraph
    pk = tower()
    G = GrainGraph(4, [[0, 2], [1, 2], [2, 3]])
    T = gn.transmission(pk, G, rule="measured", forces=np.array([[0.0, 3.0], [0.0, 1.0], [0.0, 2.0]]))
    assert edges(T) == pytest.approx({(2, 0): 0.75, (2, 1): 0.25, (3, 2): 1.0}, rel=1e-15)


def test_default_orientation_follows_the_given_forces_over_the_stored_ones():
    # stored scalar forces, given vector forces: the given ones decide ("force", which
    # condenses cycles)
    pk = tower()
    F = np.array([[0.0, 3.0], [0.0, 1.0], [0.0, 2.0]])
    K = gn.Contacts(4, [[0, 2], [1, 2], [2, 3]], attrs={"force": [1.0, 1.0, 1.0]}, packing=pk)
    T = gn.transmission(pk, K, rule="measured", forces=F)
    assert T.cycles == "condense"
    assert edges(T) == pytest.approx({(2, 0): 0.75, (2, 1): 0.25, (3, 2): 1.0}, rel=1e-15)
    # stored vector forces, given scalar forces: by height, along the normals (branch vectors)
    Kv = gn.Contacts(4, K.pairs, attrs={"force": F}, packing=pk)
    T = gn.transmission(pk, Kv, rule="measured", forces=[1.0, 3.0, 1.0])
    assert T.cycles == "raise"
    assert edges(T) == pytest.approx({(2, 0): 0.25, (2, 1): 0.75, (3, 2): 1.0}, rel=1e-12)


def test_measured_rule_by_height_when_the_sender_is_the_first_of_the_pair():
    # grain 0 on top of grains 1 and 2: it is pairs[:, 0] of both contacts and pushes them
    # down with 3 and 1 (forces by pairs[:, 0] on pairs[:, 1])
    pk = gn.Packing([[1.0, 1.0 + S3], [0.0, 1.0], [2.0, 1.0]], 1.0)
    K = gn.Contacts(3, [[0, 1], [0, 2]])
    F = np.array([[-1.0, -3.0], [1.0, -1.0]])
    T = gn.transmission(pk, K, rule="measured", forces=F, orientation="down")
    assert edges(T) == pytest.approx({(0, 1): 0.75, (0, 2): 0.25}, rel=1e-15)
    assert len(T.report.negative_forces) == 0


def test_a_zero_downward_force_is_not_negative():
    pk = tower()
    K = gn.Contacts(4, [[0, 2], [1, 2], [2, 3]])
    F = np.array([[0.0, 3.0], [0.0, 0.0], [0.0, 2.0]])
    T = gn.transmission(pk, K, rule="measured", forces=F, orientation="down")
    assert len(T.report.negative_forces) == 0
    assert edges(T) == {(2, 0): 1.0, (3, 2): 1.0}


def test_forces_or_normals_that_are_not_numbers_are_named():
    pk = gn.Packing([[0.0, 1.0], [2.0, 1.0], [1.0, 1.0 + S3]], 1.0, ids=[10, 20, 30])
    K = gn.contacts(pk)
    with pytest.raises(gn.InputError, match=r"\[10, 30\] is not finite"):
        contact_force_vectors(pk, K, [1.0, None, 1.0])
    n = np.array([[1.0, 0.0], [None, 1.0], [0.0, 1.0]], dtype=object)
    Kn = gn.Contacts(3, K.pairs, attrs={"normal": n}, packing=pk)
    with pytest.raises(gn.InputError, match=r"\[10, 30\] is not finite"):
        contact_force_vectors(pk, Kn, [1.0, 1.0, 1.0])
    # integer normals and forces are numbers like floats
    Ki = gn.Contacts(3, K.pairs, attrs={"normal": np.array([[1, 0], [0, 1], [0, 1]])}, packing=pk)
    assert contact_force_vectors(pk, Ki, [2, 1, 4]).tolist() == [[2.0, 0.0], [0.0, 1.0], [0.0, 4.0]]


def test_dirichlet_two_draws_gamma_two():
    pk = tower()
    K = gn.contacts(pk)
    x = np.random.default_rng(5).standard_gamma(2.0, 3)
    T = gn.transmission(pk, K, rule=("dirichlet", 2.0), seed=5)
    assert edges(T) == pytest.approx({(2, 0): x[0] / (x[0] + x[1]), (2, 1): x[1] / (x[0] + x[1]),
                                      (3, 2): 1.0}, rel=1e-15)


def test_balance_mild_negative_force_is_a_failure():
    # grain at (1.25, 1) just right of its supports at (0, 0) and (1, 0): the exact balance
    # pulls on the first with f = -0.4 (so no clipping tolerance of order 1 may accept it);
    # the nearest balance is along u = (-0.25, -1)/|.|: residual 0.25/sqrt(1.0625) = 1/sqrt17
    pk = gn.Packing([[0.0, 0.0], [1.0, 0.0], [1.25, 1.0]], 0.1, on_floor=[True, True, False])
    T = gn.transmission(pk, gn.Contacts(3, [[0, 2], [1, 2]]), rule="balance")
    fail = T.report.balance_failures
    assert fail["grain"].tolist() == [2]
    assert fail["residual"].tolist() == pytest.approx([1 / math.sqrt(17)], rel=1e-12)
    assert edges(T) == pytest.approx({(2, 1): 1.0}, rel=1e-12)


def test_balance_failure_table_has_a_fresh_index():
    # failures found in the one-support group (grain 4) before the two-support one (grain 3)
    pk = gn.Packing([[0.0, 0.0], [1.0, 0.0], [10.0, 0.0], [2.0, 1.0], [11.0, 1.0]], 0.1,
                    on_floor=[True, True, True, False, False])
    q, fail = balance_fractions(pk, np.array([3, 3, 4]), np.array([0, 1, 2]), np.array([0, 0, 0, 0, 2, 3]))
    assert fail["grain"].tolist() == [3, 4] and fail.index.tolist() == [0, 1]


def test_balance_force_on_a_contact_above_the_centre_carries_no_weight():
    # supports below left, u1 = (-1, -1)/sqrt2, and right and slightly above, u2 ~ (1, 0.2):
    # the balance pushes both (a = b = 1/(1 - 0.2) = 1.25 in units of the unit vectors'
    # components); the upper contact's vertical part is negative (-0.25): it carries nothing,
    # all the weight goes to the lower support
    pk = gn.Packing([[-1.0, -1.0], [1.0, 0.2], [0.0, 0.0]], 0.1, on_floor=[True, True, False])
    q, fail = balance_fractions(pk, np.array([2, 2]), np.array([0, 1]), np.array([0, 0, 0, 2]))
    assert q.tolist() == pytest.approx([1.0, 0.0], abs=1e-15) and len(fail) == 0


def test_balance_least_norm_grain_beside_a_failing_grain_with_as_many_supports():
    # two disks with three supports each (k > D): grain 6 on directions (-1, -1), (0, -1),
    # (1, -1): its least-norm forces give vertical parts 1/4, 1/2, 1/4 (a basic NNLS
    # solution would not); grain 7 has all its supports on one side and fails. Each grain is
    # solved on its own
    x = [[-1.0, -1.0], [0.0, -1.0], [1.0, -1.0], [9.0, -1.0], [8.0, -1.0], [7.0, -1.0],
         [0.0, 0.0], [10.0, 0.0]]
    pk = gn.Packing(x, 0.1, on_floor=[True] * 6 + [False, False])
    src, dst = np.array([6, 6, 6, 7, 7, 7]), np.array([0, 1, 2, 3, 4, 5])
    q, fail = balance_fractions(pk, src, dst, np.array([0, 0, 0, 0, 0, 0, 0, 3, 6]))
    np.testing.assert_allclose(q[:3], [0.25, 0.5, 0.25], rtol=1e-12)
    assert fail["grain"].tolist() == [7]
    # grain 7's nearest balance is along its steepest support, (-1, -1): residual 1/sqrt2
    assert fail["residual"].tolist() == pytest.approx([1 / math.sqrt(2)], rel=1e-12)


def least_norm_by_enumeration(U, g):
    """Reference: the non-negative f of least norm with U f = g, or None. The optimum restricted
    to its support is the least-norm solution on that support, so it is the smallest of the
    exact, non-negative least-norm solutions over all subsets of the columns."""
    k = U.shape[1]
    best = None
    for mask in range(1, 2 ** k):
        A = [c for c in range(k) if mask >> c & 1]
        fa = np.linalg.pinv(U[:, A]) @ g
        if np.all(fa >= -1e-12) and np.linalg.norm(U[:, A] @ fa - g) <= 1e-10:
            f = np.zeros(k)
            f[A] = np.clip(fa, 0, None)
            if best is None or f @ f < best @ best - 1e-15:
                best = f
    return best


@settings(max_examples=200, deadline=None)
@given(st.integers(2, 3), st.integers(1, 6), st.integers(0, 2 ** 32 - 1))
def test_nonneg_balance_is_the_nonnegative_least_norm_solution(dim, k, seed):
    from granet.transmissions._rules import _nonneg_balance
    U = np.random.default_rng(seed).normal(size=(dim, k))
    U /= np.linalg.norm(U, axis=0)
    g = np.zeros(dim)
    g[-1] = -1.0
    f, r = _nonneg_balance(U, g)
    want = least_norm_by_enumeration(U, g)
    assert np.all(f >= 0)
    if want is None:
        assert r > 1e-9
    else:
        assert r == 0.0
        np.testing.assert_allclose(f, want, atol=1e-9 * max(1.0, np.abs(want).max()))


@pytest.mark.parametrize("dim", [2, 3])
def test_nonneg_balance_without_supports_leaves_the_whole_weight_unbalanced(dim):
    # no supports, no forces: the residual is |g| (scipy's nnls itself aborts on zero columns)
    from granet.transmissions._rules import _nonneg_balance
    g = np.zeros(dim)
    g[-1] = -2.5
    f, r = _nonneg_balance(np.zeros((dim, 0)), g)
    assert f.shape == (0,)
    assert r == 2.5


def test_balance_reports_no_failure_for_grains_without_supports():
    # the floor grains (no supporters) are not balance failures: only grains with supports are
    # solved; the top grain rests on two floor grains symmetrically, 1/2 each
    pk = gn.Packing([[-1.0, 0.0], [1.0, 0.0], [0.0, 1.0]], 0.1, on_floor=[True, True, False])
    q, fail = balance_fractions(pk, np.array([2, 2]), np.array([0, 1]), np.array([0, 0, 0, 2]))
    np.testing.assert_allclose(q, [0.5, 0.5], atol=1e-12)
    assert len(fail) == 0


def test_balance_an_unloaded_contact_above_does_not_change_the_least_norm_shares():
    # three supports under a disk at directions (-1, -1), (0, -1), (1, -1) share 1/4, 1/2, 1/4
    # (least norm); a fourth contact above its side, at (1, 0.5), carries nothing in the
    # non-negative least-norm balance, so the shares stay the same (NNLS alone gave 0, 1, 0)
    x = [[-1.0, -1.0], [0.0, -1.0], [1.0, -1.0], [1.0, 0.5], [0.0, 0.0]]
    pk = gn.Packing(x, 0.1, on_floor=[True] * 4 + [False])
    q, fail = balance_fractions(pk, np.full(4, 4), np.arange(4), np.array([0, 0, 0, 0, 0, 4]))
    np.testing.assert_allclose(q, [0.25, 0.5, 0.25, 0.0], atol=1e-12)
    assert len(fail) == 0


def test_balance_within_the_residual_tolerance_counts_as_balanced():
    # three supports 1e-10, 2e-10 and 3e-10 rad right of straight below: no non-negative
    # balance exists exactly, but the nearest (all on the steepest support) misses by
    # sin(1e-10) < 1e-9: balanced, all the weight on the first support, no failure
    ang = 1e-10 * np.array([1.0, 2.0, 3.0])
    x = np.vstack([np.column_stack([2 * np.sin(ang), -2 * np.cos(ang)]), [0.0, 0.0]])
    pk = gn.Packing(x, 0.1, on_floor=[True, True, True, False])
    q, fail = balance_fractions(pk, np.full(3, 3), np.arange(3), np.array([0, 0, 0, 0, 3]))
    np.testing.assert_allclose(q, [1.0, 0.0, 0.0], atol=1e-12)
    assert len(fail) == 0


def test_balance_when_scipy_nnls_gives_up_reports_the_grain(monkeypatch):
    """scipy's NNLS raises RuntimeError at its iteration cap: the grain is a balance failure
    (its nearest non-negative forces, residual > 0), never a traceback."""
    import scipy.optimize

    def capped(*args, **kwargs):
        raise RuntimeError("Maximum number of iterations reached.")

    monkeypatch.setattr(scipy.optimize, "nnls", capped)
    # both supports to the left of the disk: no non-negative balance, the NNLS path
    pk = gn.Packing([[0.0, 0.0], [1.0, 0.0], [2.0, 1.0]], 0.1, on_floor=[True, True, False])
    T = gn.transmission(pk, gn.Contacts(3, [[0, 2], [1, 2]]), rule="balance")
    fail = T.report.balance_failures
    assert fail["grain"].tolist() == [2] and (fail["residual"] > 0).all()
    assert sum(edges(T).values()) == pytest.approx(1.0)
