"""Transmissions with directed cycles (force-oriented data): exact block solves on the
condensation, checked against a sparse direct solve and against hand-built equilibria."""

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given, settings, strategies as st
from scipy.sparse.linalg import spsolve

import granet as gn


def planted(n, seed, n_sets=5, set_size=4, extra=3):
    """A random DAG on grains in a random order, plus planted strongly connected sets
    (each a directed ring with chords), every set leaking weight downward."""
    g = np.random.default_rng(seed)
    pos = g.permutation(n)  # topological position of each grain: ids in arbitrary order
    src, dst = [], []
    for j in range(n):
        later = np.flatnonzero(pos > pos[j])
        k = min(later.size, g.integers(0, extra + 1))
        if k:
            src += [j] * k
            dst += list(g.choice(later, k, replace=False))
    members = g.choice(n, (n_sets, set_size), replace=False)
    for ring in members:
        for a, b in zip(ring, np.roll(ring, -1)):
            src.append(a), dst.append(b)
        if len(ring) > 2:
            src.append(ring[0]), dst.append(ring[2])
    e = np.unique(np.column_stack([src, dst]), axis=0)
    e = e[e[:, 0] != e[:, 1]]
    vals = g.random(e.shape[0]) + 0.05
    share = np.where(g.random(n) < 0.3, g.random(n), 0.0)
    share[[r[1] for r in members]] = 0.5  # each planted set passes weight out of itself
    tot = np.bincount(e[:, 0], weights=vals, minlength=n)
    share[tot == 0] = 1.0
    q = vals * (1 - share[e[:, 0]]) / tot[e[:, 0]]
    return e[:, 0], e[:, 1], q, share, g.random(n) + 0.1


def direct(n, src, dst, q, b):
    Q = sp.csr_matrix((q, (src, dst)), shape=(n, n))
    return spsolve((sp.identity(n, format="csc") - Q.T).tocsc(), b)


@settings(max_examples=30, deadline=None)
@given(n=st.integers(20, 400), seed=st.integers(0, 10**6), size=st.integers(2, 7))
def test_planted_cycles_solve_to_the_sparse_direct_solution(n, seed, size):
    src, dst, q, share, w0 = planted(n, seed, n_sets=max(1, n // 40), set_size=size)
    T = gn.Transmission.from_arrays(n, src, dst, q, w0=w0, cycles="condense", floor_share=share)
    assert len(T.report.cycles) >= size  # the planted sets are found
    res = gn.propagate(T)
    np.testing.assert_allclose(res.weights, direct(n, src, dst, q, w0), rtol=1e-10)
    np.testing.assert_allclose(gn.propagate(T, method="sparse").weights, res.weights, rtol=1e-10)
    # conservation: everything reaches the floor through the shares
    assert res.floor_total == pytest.approx(w0.sum(), rel=1e-12)
    np.testing.assert_allclose(res.floor, res.weights * share, rtol=1e-12)


def test_cycles_are_refused_unless_condensed_and_named_by_id():
    pk = gn.Packing([[0.0, 1.0], [2.0, 1.0], [1.0, 2.7]], 1.0, ids=[10, 20, 30],
                    on_floor=[False, False, False])
    with pytest.raises(gn.CycleError) as exc:
        gn.Transmission.from_arrays(3, [0, 1, 2], [1, 0, 0], [1.0, 0.5, 1.0], packing=pk)
    assert exc.value.cycle in ([10, 20], [20, 10]) and "10" in str(exc.value)
    assert sorted(exc.value.grains) == [0, 1]


def test_a_set_that_passes_nothing_on_is_an_error_naming_its_grains():
    pk = gn.Packing([[0.0, 1.0], [2.0, 1.0], [4.0, 1.0]], 1.0, ids=["a", "b", "c"],
                    on_floor=[False, False, True])
    with pytest.raises(gn.CycleError, match=r"pass no weight out.*'a', 'b'"):
        gn.Transmission.from_arrays(3, [0, 1], [1, 0], [1.0, 1.0], packing=pk, cycles="condense")


def test_levels_and_order_of_the_condensation():
    # 0 -> {1, 2} (a 2-cycle) -> 3
    T = gn.Transmission.from_arrays(4, [0, 1, 2, 2], [1, 2, 1, 3], [1.0, 1.0, 0.5, 0.5],
                                    cycles="condense")
    sets = np.asarray(T.strongly_connected)
    assert sets[1] == sets[2] and len({sets[0], sets[1], sets[3]}) == 3
    assert sets[0] < sets[1] < sets[3]  # numbered in topological order
    assert T.levels.tolist() == [0, 1, 1, 2]
    order = T.topological_order.tolist()
    assert order[0] == 0 and set(order[1:3]) == {1, 2} and order[3] == 3
    w = gn.propagate(T).weights
    # w1 = 1 + w0 + 0.5 w2, w2 = 1 + w1  ->  w1 = 5, w2 = 6, w3 = 1 + 3 = 4
    np.testing.assert_allclose(w, [1.0, 5.0, 6.0, 4.0])


def test_nonlinear_rules_need_a_dag():
    with pytest.raises(gn.InputError, match="non-linear"):
        gn.Transmission(2, [0], [1], None, nonlinear=True, cycles="condense")


def equilibrium(n=300, seed=0, dim=2):
    """A hand-built force network in exact vertical equilibrium: random contacts with
    random downward force components of either sign (so frictional 'hanging' grains and
    directed cycles occur), every grain pushing some weight into the walls."""
    g = np.random.default_rng(seed)
    x = g.random((n, dim)) * 20
    i = g.integers(0, n, 4 * n)
    j = g.integers(0, n, 4 * n)
    keep = i != j
    pairs = np.unique(np.sort(np.column_stack([i[keep], j[keep]]), axis=1), axis=0)
    down = np.zeros(dim)
    down[-1] = -1.0
    d = g.normal(size=len(pairs))  # downward part of the force by pairs[:,0] on pairs[:,1]
    horiz = g.normal(size=(len(pairs), dim - 1))
    F = np.column_stack([horiz, -d])  # F · down = d
    push_out = np.bincount(pairs[:, 0], weights=np.clip(d, 0, None), minlength=n) + \
        np.bincount(pairs[:, 1], weights=np.clip(-d, 0, None), minlength=n)
    push_in = np.bincount(pairs[:, 1], weights=np.clip(d, 0, None), minlength=n) + \
        np.bincount(pairs[:, 0], weights=np.clip(-d, 0, None), minlength=n)
    wall = np.clip(push_in - push_out, 0, None) + g.random(n) + 0.01  # downward push into walls
    w0 = push_out + wall - push_in  # > 0: the weight that closes each grain's balance
    wf = np.zeros((n, dim))
    wf[:, -1] = wall  # the wall pushes up with the same force
    wf[:, 0] = g.normal(size=n)  # and sideways (friction), which carries no weight
    pk = gn.Packing(x, 0.1, weights=w0, on_floor=np.zeros(n, bool))
    K = gn.Contacts(n, pairs, attrs={"force": F}, packing=pk, wall_forces=wf)
    return pk, K, wall, push_in


@pytest.mark.parametrize("dim", [2, 3])
def test_force_orientation_reproduces_every_grains_vertical_balance(dim):
    pk, K, wall, push_in = equilibrium(dim=dim, seed=dim)
    T = gn.transmission(pk, K, rule="measured")  # vector forces: orientation="force" by default
    assert T.cycles == "condense" and len(T.report.cycles) > 0  # the random network has cycles
    res = gn.propagate(T)
    np.testing.assert_allclose(res.floor, wall, rtol=1e-9)  # every grain's wall force
    np.testing.assert_allclose(res.weights, pk.weights + push_in, rtol=1e-9)
    assert res.floor_total == pytest.approx(pk.weights.sum(), rel=1e-12)
    # the geometric orientation of the same data is a different (approximate) model
    Tg = gn.transmission(pk, K, rule="measured", orientation="force", wall_forces=np.zeros((pk.n, dim)))
    assert Tg.floor_share.sum() == 0


def test_force_orientation_sends_weight_up_to_a_grain_a_frictional_grain_hangs_on():
    # grain 1 sits lower than grain 0 but hangs on it by friction (force of 0 on 1 points up)
    pk = gn.Packing([[0.0, 1.0], [1.9, 0.95], [4.0, 1.0]], 1.0, weights=[1.0, 1.0, 1.0],
                    on_floor=[True, False, True])
    K = gn.Contacts(3, [[0, 1], [1, 2]], attrs={"force": [[0.3, 0.6], [0.2, -0.4]]}, packing=pk)
    # contact 0-1: by 0 on 1 upward (d = -0.6): 1 pushes 0 down with 0.6
    # contact 1-2: by 1 on 2 downward (d = 0.4)
    T = gn.transmission(pk, K, rule="measured")
    edges = sorted(zip(T.senders.tolist(), T.supporters.tolist(), np.round(T.fractions, 12).tolist()))
    assert edges == [(1, 0, 0.6), (1, 2, 0.4)]
    res = gn.propagate(T)
    np.testing.assert_allclose(res.floor, [1.6, 0.0, 1.4])
    # by height, grain 1 lies below both neighbours: a sink holding its weight
    Td = gn.transmission(pk, K, rule="measured", orientation="down")
    assert Td.n_edges == 0
    with pytest.warns(gn.GranetWarning, match="unsupported"):
        assert gn.propagate(Td).unsupported.tolist() == [0.0, 1.0, 0.0]
    with pytest.raises(gn.InputError, match='goes with rule="measured"'):
        gn.transmission(pk, K, rule="uniform", orientation="force")


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.filterwarnings("ignore:degenerate layering:granet.GranetWarning")
def test_layers_put_each_strongly_connected_set_inside_one_element(seed):
    n = 300
    src, dst, q, share, w0 = planted(n, seed, n_sets=8, set_size=3, extra=2)
    T = gn.Transmission.from_arrays(n, src, dst, q, w0=w0, cycles="condense", floor_share=share)
    C = gn.Neighbours(n, np.column_stack([src, dst]))
    top = np.flatnonzero(np.bincount(dst, minlength=n) == 0)  # grains nobody loads
    lay = gn.layers(C, T, load_set=top)
    cyc = T.report.cycles
    assert cyc["set"].nunique() == 8
    for _, grp in cyc.groupby("set"):
        g = grp["grain"].to_numpy()
        assert np.unique(lay.layer[g]).size == 1 and np.unique(lay.element[g]).size == 1
    # the layer recursion (Eq. 14) solves the same weights with intra-layer blocks
    np.testing.assert_allclose(gn.propagate(T, method="layers", layering=lay).weights,
                               gn.propagate(T).weights, rtol=1e-10)
