"""Propagation plans: the sweep variants agree bit for bit, which sweep runs when, and the
plans are cached on the transmission."""

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given, settings, strategies as st
from scipy.sparse.linalg import spsolve

import granet as gn
from granet.weights import _plan


def chain(n, labels, w0=None):
    """Grain labels[k] passes everything to labels[k + 1]; the last one is on the floor."""
    labels = np.asarray(labels)
    floor = np.zeros(n, bool)
    floor[labels[-1]] = True
    return gn.Transmission.from_arrays(n, labels[:-1], labels[1:], np.ones(n - 1), w0=w0, on_floor=floor)


def random_dag(n=400, seed=0):
    g = np.random.default_rng(seed)
    rank = g.permutation(n)  # scattered ids
    a, b = g.integers(0, n, 4 * n), g.integers(0, n, 4 * n)
    keep = rank[a] < rank[b]
    key = np.unique(a[keep] * n + b[keep])
    src, dst = key // n, key % n
    raw = g.random(src.size) + 0.1
    q = raw / np.bincount(src, raw, minlength=n)[src]
    sinks = np.bincount(src, minlength=n) == 0
    return gn.Transmission.from_arrays(n, src, dst, q, w0=g.random(n), on_floor=sinks)


def test_push_relabelled_and_block_sweeps_are_bit_identical():
    # the plan picks one of them for speed only: the same additions in the same order
    T = random_dag()
    p = _plan.Plan(T)
    b = np.random.default_rng(1).random(T.n_grains)
    push = _plan.sweep_push(p.order, p.indptr, p.dst, p.q, b)
    ptr, rd, rq = _plan.relabel(p.order, p.indptr, p.dst, p.q)
    ranked = _plan.sweep_ranked(p.order, ptr, rd, rq, b)
    # the relabelled CSR by hand: row p is grain order[p]'s, supporters as ranks
    rank = np.argsort(p.order)
    rows = [(rank[p.dst[p.indptr[j]:p.indptr[j + 1]]], p.q[p.indptr[j]:p.indptr[j + 1]]) for j in p.order]
    assert np.array_equal(ptr, np.r_[0, np.cumsum([r.size for r, _ in rows])])
    assert np.array_equal(rd, np.concatenate([r for r, _ in rows]))
    assert np.array_equal(rq, np.concatenate([f for _, f in rows]))
    for x, y in zip(_plan.relabel(p.order, p.indptr, p.dst, p.q, scattered=True), (ptr, rd, rq)):
        assert x.dtype == y.dtype and np.array_equal(x, y)  # prefetching changes nothing
    # the rows in topological order with the supporters kept as grain ids (ids that follow
    # the geometry): the same rows, the same fractions
    iptr, ird, irq = _plan.relabel(p.order, p.indptr, p.dst, p.q, ranks=False)
    assert np.array_equal(iptr, ptr) and np.array_equal(irq, rq)
    assert np.array_equal(ird, p.order[rd])
    in_order = _plan.sweep_push(p.order, iptr, ird, irq, b, in_order=True)
    singletons = np.arange(T.n_grains + 1)  # every grain its own set
    blocks = _plan.sweep_blocks(p.order, ptr, rd, rq, singletons, b)
    assert np.array_equal(push, ranked) and np.array_equal(push, blocks)
    assert np.array_equal(push, in_order)
    np.testing.assert_allclose(push, gn.propagate(T, w0=b, method="sparse").weights, rtol=1e-10)


def test_ids_in_topological_order_get_their_rows_in_order_from_the_second_sweep_on():
    # Kahn's order interleaves the rows of generated packings level by level: rows in that
    # order are the faster ones for them too (supporters kept as ids), with the same
    # additions in the same order
    n = 1000
    T = chain(n, np.arange(n))
    w = gn.propagate(T).weights
    assert w.tolist() == list(range(1, n + 1))
    assert T._plan.local and T._plan._ranked is None  # one sweep: the plain push sweep
    for _ in range(2):
        assert gn.propagate(T).weights.tolist() == w.tolist()
        assert T._plan._ranked is not None


def lattice_dag(width=30, depth=40, seed=5):
    """Rows of ``width`` grains numbered row by row (ids that follow the geometry), each grain
    resting on two grains of the row below with random fractions; row 0 on the floor."""
    g = np.random.default_rng(seed)
    n = width * depth
    up = np.arange(width, n)
    left = up - width
    right = (up // width - 1) * width + (up % width + 1) % width
    src, dst = np.r_[up, up], np.r_[left, right]
    raw = g.random(src.size) + 0.1
    q = raw / np.bincount(src, raw, minlength=n)[src]
    return gn.Transmission.from_arrays(n, src, dst, q, w0=g.random(n), on_floor=np.arange(n) < width)


def test_ids_that_follow_the_geometry_keep_ids_as_targets_and_the_same_weights():
    T = lattice_dag()
    b = np.random.default_rng(2).random(T.n_grains)
    first = gn.propagate(T, w0=b).weights  # the push sweep over T's own CSR
    p = T._plan
    assert p.local and p._ranked is None
    second = gn.propagate(T, w0=b).weights  # rows in topological order, supporters as ids
    ptr, rd, rq = p._ranked
    rows = np.concatenate([np.arange(p.indptr[j], p.indptr[j + 1]) for j in p.order])
    assert np.array_equal(rd, p.dst[rows]) and np.array_equal(rq, p.q[rows])
    assert np.array_equal(first, second)  # bit for bit
    np.testing.assert_allclose(second, gn.propagate(T, w0=b, method="sparse").weights, rtol=1e-12)


def test_scattered_ids_are_relabelled_from_the_second_sweep_on():
    n = 1000
    labels = np.random.default_rng(4).permutation(n)
    T = chain(n, labels)
    want = np.empty(n)
    want[labels] = np.arange(1, n + 1)
    assert gn.propagate(T).weights.tolist() == want.tolist()
    assert not T._plan.local and T._plan._ranked is None  # one sweep: relabelling would not pay
    assert gn.propagate(T).weights.tolist() == want.tolist()
    ranked = T._plan._ranked
    assert ranked is not None
    assert gn.propagate(T).weights.tolist() == want.tolist()
    assert T._plan._ranked is ranked  # built once


def test_a_condensed_dag_of_singletons_sweeps_without_blocks():
    T = gn.Transmission.from_arrays(3, [0, 1], [1, 2], [1.0, 1.0], cycles="condense")
    assert _plan.Plan(T).blocks is None
    C = gn.Transmission.from_arrays(3, [0, 1, 1], [1, 0, 2], [1.0, 0.5, 0.5], cycles="condense")
    np.testing.assert_array_equal(_plan.Plan(C).blocks, [0, 2, 3])  # {0, 1}, then {2}
    # w0 = 1 + w1 / 2, w1 = 1 + w0  ->  w0 = 3, w1 = 4, w2 = 1 + 4 / 2
    np.testing.assert_allclose(gn.propagate(C).weights, [3.0, 4.0, 3.0], rtol=1e-15)


def test_the_level_plan_of_a_nonlinear_rule_is_built_once():
    T = gn.Transmission(3, [0, 1], [1, 2], None, rule_fn=lambda j, i, wj, pk: wj, nonlinear=True,
                        on_floor=[False, False, True])
    assert gn.propagate(T).weights.tolist() == [1.0, 2.0, 3.0]
    p = T._level_plan
    assert isinstance(p, _plan.LevelPlan)
    assert gn.propagate(T, w0=[2.0, 0.0, 0.0]).weights.tolist() == [2.0, 2.0, 2.0]
    assert T._level_plan is p


def test_a_nonlinear_rule_on_no_grains():
    T = gn.Transmission(0, [], [], None, rule_fn=lambda j, i, wj, pk: wj, nonlinear=True)
    res = gn.propagate(T)
    assert res.weights.shape == (0,) and T._level_plan.depth == 0


@pytest.mark.parametrize("levels", [1, 2, 5])
def test_level_plan_slices_grains_by_level(levels):
    # a chain of `levels` grains, labelled backwards: level k is grain levels - 1 - k
    n = levels
    T = gn.Transmission(n, np.arange(n - 1, 0, -1), np.arange(n - 2, -1, -1), None,
                        rule_fn=lambda j, i, wj, pk: wj, nonlinear=True,
                        on_floor=np.arange(n) == 0)
    p = _plan.LevelPlan(T)
    assert p.depth == n and p.level_start.tolist() == list(range(n + 1))
    assert p.order.tolist() == list(range(n - 1, -1, -1))


@settings(max_examples=40, deadline=None)
@given(st.integers(2, 60), st.integers(0, 2**32 - 1), st.booleans())
def test_ordered_and_permuted_ids_give_the_same_weights_on_every_sweep(n, seed, with_cycles):
    # a random DAG with ids in topological order and the same DAG with ids permuted: every
    # sweep (first: push or copied rows; then relabelled) against scipy's sparse solve
    g = np.random.default_rng(seed)
    a, b = g.integers(0, n, 3 * n), g.integers(0, n, 3 * n)
    keep = a > b  # grain a rests on the lower-numbered b
    key = np.unique(a[keep] * n + b[keep])
    src, dst = key // n, key % n
    raw = g.random(src.size) + 0.1
    q = raw / np.bincount(src, raw, minlength=n)[src]
    w0 = g.exponential(1.0, n)
    Qt = sp.csr_matrix((q, (dst, src)), shape=(n, n))
    exact = spsolve((sp.identity(n) - Qt).tocsc(), w0) if n else w0
    p = g.permutation(n)  # new grain k is old grain p[k]
    inv = np.empty(n, np.int64)
    inv[p] = np.arange(n)
    mode = "condense" if with_cycles else "raise"
    Ts = [gn.Transmission.from_arrays(n, src, dst, q, w0=w0, cycles=mode),
          gn.Transmission.from_arrays(n, inv[src], inv[dst], q, w0=w0[p], cycles=mode)]
    for T, back in zip(Ts, (np.arange(n), inv)):
        got = [gn.propagate(T).weights for _ in range(3)]
        assert np.array_equal(got[0], got[1]) and np.array_equal(got[1], got[2])
        np.testing.assert_allclose(got[0][back], exact, rtol=1e-12)


@pytest.mark.parametrize("make", [lattice_dag, random_dag], ids=["ordered ids", "scattered ids"])
def test_sweeps_overwrite_only_their_own_copies(make):
    # propagate hands the sweep a second copy of w0 (or w0 + load) to overwrite: neither the
    # caller's arrays nor the result's w0 and load may change or be shared with the weights
    T = make()
    g = np.random.default_rng(8)
    w0, load = g.random(T.n_grains), g.random(T.n_grains)
    keep_w0, keep_load = w0.copy(), load.copy()
    want = gn.propagate(T, w0=w0, method="sparse").weights
    want_load = gn.propagate(T, w0=w0, load=load, method="sparse").weights
    for _ in range(3):  # the first sweep and the later ones (other paths)
        r = gn.propagate(T, w0=w0)
        s = gn.propagate(T, w0=w0, load=load)
        for res in (r, s):
            assert not np.shares_memory(res.weights, res.w0) and not np.shares_memory(res.weights, w0)
            assert np.array_equal(res.w0, keep_w0)
        assert not np.shares_memory(s.weights, s.load) and np.array_equal(s.load, keep_load)
        np.testing.assert_allclose(r.weights, want, rtol=1e-12)
        np.testing.assert_allclose(s.weights, want_load, rtol=1e-12)
        assert np.array_equal(w0, keep_w0) and np.array_equal(load, keep_load)
    # the same additions as the sweep that copies: bit for bit
    p = _plan.plan_for(T)
    assert np.array_equal(p.sweep(keep_w0), gn.propagate(T, w0=w0).weights)


def test_per_grain_twice_gives_two_new_equal_copies():
    from granet._validate import per_grain

    a = np.array([1.0, 2.0, 3.0])
    x, y = per_grain(a, "w0", 3, twice=True)
    assert np.array_equal(x, a) and np.array_equal(y, a)
    assert not np.shares_memory(x, y) and not np.shares_memory(x, a) and not np.shares_memory(y, a)
    x, y = per_grain(2.5, "w0", 3, twice=True)  # a scalar, broadcast
    assert x.tolist() == y.tolist() == [2.5] * 3 and not np.shares_memory(x, y)
    with pytest.raises(gn.InputError, match="w0"):
        per_grain(np.array([1.0, np.inf, 3.0]), "w0", 3, twice=True)
