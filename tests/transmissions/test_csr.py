"""The compiled CSR construction and topological sort behind Transmission (grain ids in any order)."""

from collections import deque

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given, settings, strategies as st
from scipy.sparse.linalg import spsolve

import granet as gn
from granet.transmissions._csr import ids_local, kahn_rows, sender_csr
from granet.weights._plan import sweep_push


def scattered_dag(n=3000, seed=0):
    """A random DAG whose grain ids are randomly permuted (as in users' files): grain of
    height rank r rests on 1-3 grains of lower rank; rows sum to 1; bottom third on the floor."""
    g = np.random.default_rng(seed)
    src, dst = [], []
    for r in range(n // 3, n):
        below = g.choice(r, size=min(r, int(g.integers(1, 4))), replace=False)
        src += [r] * below.size
        dst += below.tolist()
    src, dst = np.array(src), np.array(dst)
    perm = g.permutation(n)
    src, dst = perm[src], perm[dst]
    shuffle = g.permutation(src.size)  # edges in no particular order either
    src, dst = src[shuffle], dst[shuffle]
    q = g.random(src.size) + 0.1
    q /= np.bincount(src, q, minlength=n)[src]
    floor = np.zeros(n, bool)
    floor[perm[: n // 3]] = True
    return n, src, dst, q, floor


def fifo_kahn(n, src, dst):
    """Reference: Kahn's FIFO queue, edges of each grain by increasing supporter."""
    out = [[] for _ in range(n)]
    indeg = np.zeros(n, int)
    for j, i in sorted(zip(src.tolist(), dst.tolist())):
        out[j].append(i)
        indeg[i] += 1
    level = np.zeros(n, int)
    queue = deque(v for v in range(n) if indeg[v] == 0)
    order = []
    while queue:
        v = queue.popleft()
        order.append(v)
        for u in out[v]:
            level[u] = max(level[u], level[v] + 1)
            indeg[u] -= 1
            if indeg[u] == 0:
                queue.append(u)
    return np.array(order), level


def assert_canonical_and_fifo(T, n, src, dst, q):
    """T's edges in canonical order (by sender, then supporter) and its topological order and
    levels those of the reference FIFO Kahn sort; returns that order."""
    key = np.lexsort((dst, src))
    np.testing.assert_array_equal(T.senders, src[key])
    np.testing.assert_array_equal(T.supporters, dst[key])
    np.testing.assert_array_equal(T.fractions, q[key])
    order, level = fifo_kahn(n, src, dst)
    np.testing.assert_array_equal(T.topological_order, order)
    np.testing.assert_array_equal(T.levels, level)
    return order


def test_scattered_ids_sweep_inside_the_sort_and_match_independent_solvers():
    n, src, dst, q, floor = scattered_dag()
    assert not ids_local(n, src, dst)
    w0 = np.random.default_rng(1).exponential(1.0, n)
    T = gn.Transmission.from_arrays(n, src, dst, q, w0=w0, on_floor=floor)
    assert T._first is not None and T._first[0] is T.w0  # Kahn's sort swept with T.w0
    order = assert_canonical_and_fifo(T, n, src, dst, q)
    first = gn.propagate(T).weights
    assert T._first is None and T._plan._first is None  # taken over by the plan, used once
    assert T._plan._ranked is None  # no relabelling for the first sweep
    # bit for bit the push sweep over the canonical CSR in the same order ...
    ref_push = sweep_push(np.asarray(order, np.int64), np.asarray(T.indptr), np.asarray(T.supporters),
                          np.asarray(T.fractions), w0)
    np.testing.assert_array_equal(first, ref_push)
    # ... and the relabelled sweeps that follow, with T.w0 or an equal copy of it
    np.testing.assert_array_equal(gn.propagate(T).weights, first)
    assert T._plan._ranked is not None
    np.testing.assert_array_equal(gn.propagate(T, w0=w0).weights, first)
    Qt = sp.csr_matrix((q, (dst, src)), shape=(n, n))
    exact = spsolve((sp.identity(n) - Qt).tocsc(), w0)
    np.testing.assert_allclose(first, exact, rtol=1e-11)
    w1 = np.random.default_rng(2).exponential(1.0, n)
    np.testing.assert_allclose(gn.propagate(T, w0=w1).weights, spsolve((sp.identity(n) - Qt).tocsc(), w1),
                               rtol=1e-11)


def test_a_first_sweep_with_other_weights_ignores_the_sorts_sweep():
    # the sort swept with T.w0; a first propagation with another w0 (or a load) must not use it
    n, src, dst, q, floor = scattered_dag(seed=2)
    T = gn.Transmission.from_arrays(n, src, dst, q, on_floor=floor)
    Qt = sp.csr_matrix((q, (dst, src)), shape=(n, n))
    w1 = np.random.default_rng(3).exponential(1.0, n)
    got = gn.propagate(T, w0=w1).weights
    np.testing.assert_allclose(got, spsolve((sp.identity(n) - Qt).tocsc(), w1), rtol=1e-11)
    ref = sweep_push(np.asarray(T.topological_order), np.asarray(T.indptr), np.asarray(T.supporters),
                     np.asarray(T.fractions), w1)
    np.testing.assert_array_equal(got, ref)
    assert T._plan._first is None  # dropped: not kept for a later default sweep
    np.testing.assert_allclose(gn.propagate(T).weights, spsolve((sp.identity(n) - Qt).tocsc(), np.ones(n)),
                               rtol=1e-11)
    U = gn.Transmission.from_arrays(n, src, dst, q, on_floor=floor)
    load = np.random.default_rng(4).random(n)
    np.testing.assert_allclose(gn.propagate(U, load=load).weights,
                               spsolve((sp.identity(n) - Qt).tocsc(), 1.0 + load), rtol=1e-11)


def test_ids_in_order_take_the_plain_path_with_the_same_answer():
    # a ladder: grain r rests on r - 1 and r - 2 (ids follow the geometry)
    n = 3000
    r = np.arange(2, n)
    src, dst = np.r_[r, r], np.r_[r - 1, r - 2]
    q = np.r_[np.full(r.size, 0.3), np.full(r.size, 0.7)]
    floor = np.arange(n) < 2
    assert ids_local(n, src, dst)
    T = gn.Transmission.from_arrays(n, src[::-1], dst[::-1], q[::-1], on_floor=floor)
    assert T._first is None  # no sweep inside the sort: the plain FIFO sort, then the push sweep
    order, level = fifo_kahn(n, src, dst)
    np.testing.assert_array_equal(T.topological_order, order)
    np.testing.assert_array_equal(T.levels, level)
    Qt = sp.csr_matrix((q, (dst, src)), shape=(n, n))
    np.testing.assert_allclose(gn.propagate(T).weights, spsolve((sp.identity(n) - Qt).tocsc(), np.ones(n)),
                               rtol=1e-11)


def test_clones_before_the_first_sweep_do_not_share_consumed_buffers():
    n, src, dst, q, floor = scattered_dag(seed=3)
    T = gn.Transmission.from_arrays(n, src, dst, q, on_floor=floor)
    other = T.with_w0(2.0)
    half = T.with_fractions(np.asarray(T.fractions) / 2)
    w = gn.propagate(T).weights
    gn.propagate(T)  # relabels T's rows in place
    np.testing.assert_allclose(gn.propagate(other).weights, 2 * w, rtol=1e-13)
    Qt = sp.csr_matrix((np.asarray(half.fractions), (half.supporters, half.senders)), shape=(n, n))
    ref = spsolve((sp.identity(n) - Qt).tocsc(), np.ones(n))
    with pytest.warns(gn.GranetWarning):  # rows now sum to 1/2: weight is not conserved
        np.testing.assert_allclose(gn.propagate(half).weights, ref, rtol=1e-11)


def test_check_false_sorts_later_with_the_same_answer():
    n, src, dst, q, floor = scattered_dag(seed=4)
    T = gn.Transmission(n, src, dst, q, on_floor=floor, check=False)
    assert T._levels is None
    order, level = fifo_kahn(n, src, dst)
    np.testing.assert_array_equal(T.topological_order, order)
    np.testing.assert_array_equal(T.levels, level)
    ref = gn.propagate(gn.Transmission.from_arrays(n, src, dst, q, on_floor=floor)).weights
    np.testing.assert_array_equal(gn.propagate(T).weights, ref)


def test_cycle_among_scattered_ids_is_named():
    n, src, dst, q, floor = scattered_dag(seed=5)
    j, i = int(src[0]), int(dst[0])  # j rests on i: let i rest on j too
    s2, d2, q2 = np.r_[src, i], np.r_[dst, j], np.r_[q, 1.0]
    with pytest.raises(gn.CycleError) as err:
        gn.Transmission.from_arrays(n, s2, d2, q2)
    cyc = err.value.cycle
    assert i in cyc and j in cyc
    edges = set(zip(s2.tolist(), d2.tolist()))
    assert all((a, b) in edges for a, b in zip(cyc, cyc[1:] + cyc[:1]))


def test_repeated_edge_names_the_grain_ids():
    x = np.column_stack([np.arange(3.0), np.zeros(3)])
    pk = gn.Packing(x, 0.4, ids=[30, 10, 20])
    with pytest.raises(gn.InputError, match=r"grain 10 -> grain 20 is given more than once"):
        gn.Transmission.from_arrays(3, [1, 1, 0], [2, 2, 2], [0.5, 0.5, 1.0], packing=pk)


def test_repeated_edge_among_scattered_ids_is_named():
    n, src, dst, q, floor = scattered_dag(seed=8)
    j, i = int(src[5]), int(dst[5])
    s2, d2, q2 = np.r_[src, j], np.r_[dst, i], np.r_[q, 0.5]
    assert not ids_local(n, s2, d2)
    with pytest.raises(gn.InputError, match=rf"edge grain {j} -> grain {i} is given more than once"):
        gn.Transmission.from_arrays(n, s2, d2, q2, on_floor=floor)


@settings(max_examples=100, deadline=None)
@given(st.integers(1, 40), st.lists(st.tuples(st.integers(0, 39), st.integers(0, 39)), max_size=120),
       st.booleans(), st.sampled_from([None, 0, 1, 3]))
def test_sender_csr_is_a_stable_lexicographic_sort(n, pairs, with_q, shift):
    # shift None: one direct scatter (small N); else the two-pass bucketed scatter with buckets
    # of 2**shift senders (used from _BUCKET_MIN grains on), forced here on small inputs
    pairs = [(a % n, b % n) for a, b in pairs]
    src = np.array([a for a, _ in pairs], np.int64)
    dst = np.array([b for _, b in pairs], np.int64)
    q = np.arange(src.size, dtype=float) if with_q else np.zeros(0)
    if shift is None:
        ptr, ss, sd, sq, indeg, dup = sender_csr(n, src, dst, q)
    else:
        ptr, ss, sd, sq, indeg, dup = sender_csr(n, src, dst, q, bucket_min=0, shift=shift)
    key = np.lexsort((dst, src))  # stable
    np.testing.assert_array_equal(ss, src[key])
    np.testing.assert_array_equal(sd, dst[key])
    np.testing.assert_array_equal(ptr, np.r_[0, np.cumsum(np.bincount(src, minlength=n))])
    np.testing.assert_array_equal(indeg, np.bincount(dst, minlength=n))
    if with_q:
        np.testing.assert_array_equal(sq, q[key])
    else:
        assert sq.size == 0
    repeated = len(set(pairs)) < len(pairs)
    assert (dup >= 0) == repeated
    kw = {} if shift is None else {"bucket_min": 0, "shift": shift}
    got = sender_csr(n, src, dst, q, senders=False, **kw)  # the same without the senders
    assert got[1].size == 0 and got[5] == dup and np.array_equal(got[2], sd) and np.array_equal(got[0], ptr)
    if repeated:
        assert (ss[dup], sd[dup]) == (ss[dup - 1], sd[dup - 1])


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 30), st.lists(st.tuples(st.integers(0, 29), st.integers(0, 29)), max_size=80),
       st.booleans(), st.booleans())
def test_kahn_rows_is_the_fifo_kahn_order_and_sweeps_exactly(n, pairs, with_b, wide):
    # wide: the int64 records used from 2**31 grains on
    pairs = sorted({(a % n, b % n) for a, b in pairs if a % n > b % n})  # a DAG (edges go down)
    perm = np.random.default_rng(len(pairs)).permutation(n)
    src = perm[np.array([a for a, _ in pairs], np.int64)] if pairs else np.zeros(0, np.int64)
    dst = perm[np.array([b for _, b in pairs], np.int64)] if pairs else np.zeros(0, np.int64)
    q = np.linspace(0.1, 1.0, src.size)
    ptr, ss, sd, sq, indeg, dup = sender_csr(n, src, dst, q)
    b = np.random.default_rng(n).exponential(1.0, n)
    level, order, done, w = kahn_rows(ptr, sd, sq, indeg, b if with_b else None, wide=wide)
    ref_order, ref_level = fifo_kahn(n, src, dst)
    assert done == n
    np.testing.assert_array_equal(order, ref_order)
    np.testing.assert_array_equal(level, ref_level)
    if with_b and src.size:
        # the push sweep in the same order, bit for bit, and the exact solution
        np.testing.assert_array_equal(w, sweep_push(order, ptr, sd, sq, b))
        A = np.eye(n)
        A[dst, src] -= q
        np.testing.assert_allclose(w, np.linalg.solve(A, b), rtol=1e-12)
    else:
        assert w.size == 0


def test_a_large_scattered_dag_takes_the_compiled_bucketed_and_prefetching_kernels():
    # above _BUCKET_MIN grains: the bucketed CSR and Kahn's prefetching sweep, compiled
    # (the hypothesis tests above run mostly as plain Python, where prefetch does nothing)
    from granet.transmissions import _csr

    n, src, dst, q, floor = scattered_dag(n=_csr._BUCKET_MIN + 5000, seed=6)
    T = gn.Transmission.from_arrays(n, src, dst, q, on_floor=floor)
    assert _csr._sender_csr.ready and _csr._kahn_rows.ready  # compiled, not interpreted
    order = assert_canonical_and_fifo(T, n, src, dst, q)
    w0 = np.random.default_rng(2).exponential(1.0, n)
    first = gn.propagate(T, w0=w0).weights  # relabelled (prefetching), then swept
    ref = sweep_push(np.asarray(order, np.int64), np.asarray(T.indptr), np.asarray(T.supporters),
                     np.asarray(T.fractions), w0)
    np.testing.assert_array_equal(first, ref)
    Qt = sp.csr_matrix((q, (dst, src)), shape=(n, n))
    np.testing.assert_allclose(first, spsolve((sp.identity(n) - Qt).tocsc(), w0), rtol=1e-12)
    # the sweep inside the compiled sort, with T's own w0 (int32 records, and int64 ones)
    T2 = gn.Transmission.from_arrays(n, src, dst, q, w0=w0, on_floor=floor)
    np.testing.assert_array_equal(gn.propagate(T2).weights, first)
    ptr, _, sd, sq, indeg, _ = sender_csr(n, src, dst, q, senders=False)
    got = kahn_rows(ptr, sd, sq, indeg.astype(np.int64), w0, wide=True)
    assert got[2] == n and np.array_equal(got[1], order) and np.array_equal(got[3], first)
    np.testing.assert_array_equal(got[0], T.levels)
    np.testing.assert_array_equal(gn.propagate(T2).weights, first)  # relabelled


def test_prefetch_changes_nothing_in_plain_python():
    from granet._prefetch import prefetch

    a = np.arange(4.0)
    assert prefetch(a, 2) is None and a.tolist() == [0.0, 1.0, 2.0, 3.0]


@pytest.mark.parametrize("with_q", [True, False])
@pytest.mark.parametrize("with_b", [True, False])
def test_the_csr_kernels_return_arrays_of_exact_shape_and_dtype(with_q, with_b):
    # the wrappers allocate every array the compiled kernels fill: a returned array one
    # slot too long, or float where indices are expected, is a silent change for callers
    from granet.transmissions._order import kahn_levels

    n, src, dst, q, floor = scattered_dag(n=200, seed=4)
    m = src.size
    ptr, ss, sd, sq, indeg, dup = sender_csr(n, src, dst, q if with_q else np.zeros(0))
    for a, size in ((ptr, n + 1), (ss, m), (sd, m)):
        assert a.dtype == np.int64 and a.shape == (size,)
    assert indeg.dtype == np.int32 and indeg.shape == (n,)
    # without the senders: an empty array in their place, the rest the same
    got = sender_csr(n, src, dst, q if with_q else np.zeros(0), senders=False)
    assert got[1].dtype == np.int64 and got[1].shape == (0,)
    assert all(np.array_equal(a, b) for a, b in zip(got[2:5], (sd, sq, indeg))) and got[5] == dup
    np.testing.assert_array_equal(got[0], ptr)
    assert sq.dtype == np.float64 and sq.shape == ((m,) if with_q else (0,))
    assert dup == -1 and ptr[-1] == m
    b = np.ones(n) if with_b else None
    level, order, done, w = kahn_rows(ptr, sd, sq, indeg.copy(), b)
    assert done == n
    for a, size in ((level, n), (order, n)):
        assert a.dtype == np.int64 and a.shape == (size,)
    assert w.dtype == np.float64 and w.shape == ((n,) if with_b and with_q else (0,))
    lev2, done2, order2 = kahn_levels(n, ptr, sd)
    assert lev2.dtype == np.int64 and order2.dtype == np.int64 and lev2.shape == order2.shape == (n,)
    np.testing.assert_array_equal(lev2, level)
    assert done2 == n
    # with the in-degrees sender_csr counted: the same sort
    lev3, done3, order3 = kahn_levels(n, ptr, sd, indeg.copy())
    assert np.array_equal(lev3, lev2) and np.array_equal(order3, order2) and done3 == n


def test_edge_arrays_takes_only_what_the_compiled_check_can_read():
    from granet.transmissions._csr import edge_arrays

    s, d, q = np.array([2, 1]), np.array([0, 0]), np.array([1.0, 1.0])
    got = edge_arrays(s, d, q, at_least=0)
    # no copies of int64 / float64 arrays
    assert np.shares_memory(got[0], s) and np.shares_memory(got[1], d) and np.shares_memory(got[2], q)
    got = edge_arrays(s.astype(np.int32), d.astype(np.uint16).reshape(2, 1).ravel(), None, at_least=0)
    assert got[0].dtype == got[1].dtype == np.int64 and got[2] is None
    assert got[0].tolist() == [2, 1] and got[1].tolist() == [0, 0]
    assert edge_arrays(s, d, q, at_least=3) is None  # too few edges: numpy's checks
    assert edge_arrays(s, d, q, at_least=2) is not None
    assert edge_arrays(s.astype(float), d, q, at_least=0) is None
    assert edge_arrays(s, d.astype(float), q, at_least=0) is None
    assert edge_arrays(s, d[:1], q[:1], at_least=0) is None
    assert edge_arrays(s, d, q[:1], at_least=0) is None
    assert edge_arrays(s, d, q.astype(np.float32), at_least=0) is None
    assert edge_arrays(s, d, [1.0, 1.0], at_least=0)[2].tolist() == [1.0, 1.0]
    assert edge_arrays(s, d, [1, 1], at_least=0) is None  # integer fractions: the full conversion
    assert edge_arrays([], [], None, at_least=0) is None


@pytest.mark.parametrize("count", [True, False])
def test_valid_edges_refuses_each_kind_of_bad_edge_and_counts(count):
    from granet.transmissions._csr import valid_edges

    n = 5
    s, d = np.array([4, 4, 3, 2, 1]), np.array([3, 2, 2, 1, 0])
    q = np.array([0.5, 0.5, 1.0, 0.0, 1.0])
    got = valid_edges(n, s, d, q, count=count)
    if count:
        c, deg = got
        assert c.dtype == deg.dtype == np.int32
        # five grains: each sender its own bucket (count[j + 1] edges of sender j, one spare)
        assert c.tolist() == [0, 0, 1, 1, 1, 2, 0] and deg.tolist() == [1, 1, 2, 1, 0]
        big = valid_edges(n, s, d, q, count=True, shift=1)[0]  # buckets {0, 1}, {2, 3}, {4}
        assert big.tolist() == [0, 1, 2, 2]  # count[b + 1]: sender 1; senders 2, 3; sender 4
    else:
        assert got is True
    assert valid_edges(n, s, d, None, count=count) is not False
    assert valid_edges(n, s, d, -0.0 * q, count=count) is not False  # -0.0 is not negative
    for k in range(s.size):  # a bad edge in each place, the others valid
        for what, bad in (("src", n), ("src", -1), ("dst", n), ("dst", -1), ("loop", None),
                          ("q", -1e-300), ("q", np.nan), ("q", np.inf), ("q", -np.inf)):
            s2, d2, q2 = s.copy(), d.copy(), q.copy()
            if what == "src":
                s2[k] = bad
            elif what == "dst":
                d2[k] = bad
            elif what == "loop":
                d2[k] = s2[k]
            else:
                q2[k] = bad
            assert valid_edges(n, s2, d2, q2, count=count) is False, (k, what, bad)
    assert valid_edges(n, s, d, np.r_[q[:4], np.nan], count=count) is False
    assert valid_edges(4, s, d, q, count=count) is False  # grain 4 is outside 0..3


def test_sender_csr_with_the_counts_of_valid_edges_is_the_same_csr():
    from granet.transmissions._csr import valid_edges

    n, src, dst, q, floor = scattered_dag(n=500, seed=9)
    ref = sender_csr(n, src, dst, q, bucket_min=0, shift=3)
    for counts in (valid_edges(n, src, dst, q, shift=3), None):
        got = sender_csr(n, src, dst, q, bucket_min=0, shift=3, counts=counts)
        assert all(np.array_equal(a, b) for a, b in zip(got[:5], ref[:5])) and got[5] == ref[5]
    direct = sender_csr(n, src, dst, q, counts=valid_edges(n, src, dst, q))  # 500 grains: shift 0
    assert all(np.array_equal(a, b) for a, b in zip(direct[:5], ref[:5])) and direct[5] == ref[5]
    # direct=True: one direct scatter even where buckets would be used (counts with shift 0)
    forced = sender_csr(n, src, dst, q, bucket_min=0, shift=3, direct=True,
                        counts=valid_edges(n, src, dst, q, shift=0))
    assert all(np.array_equal(a, b) for a, b in zip(forced[:5], ref[:5])) and forced[5] == ref[5]
    with pytest.raises(ValueError, match="another bucket shift"):
        sender_csr(n, src, dst, q, bucket_min=0, shift=3, counts=valid_edges(n, src, dst, q))


@pytest.mark.parametrize("scattered", [True, False])
def test_large_bad_edge_arrays_get_the_same_errors_as_small_ones(scattered):
    # from 2**16 edges the arrays are checked by one compiled pass; whatever it refuses is
    # named by the same checks as for small arrays
    from granet.transmissions import _csr

    m = _csr._VALID_MIN + 10
    n = m + 1
    src = np.arange(1, n)
    dst = src - 1  # a chain: grain j rests on j - 1
    if scattered:
        p = np.random.default_rng(0).permutation(n)
        src, dst = p[src], p[dst]
    assert ids_local(n, src, dst) != scattered
    q = np.ones(m)
    k = 777
    cases = [
        (lambda s, d, f: s.__setitem__(k, n), gn.InputError, rf"senders refers to grain {n}, outside 0..{n - 1} \(entry {k}\)"),
        (lambda s, d, f: d.__setitem__(k, -1), gn.InputError, rf"supporters refers to grain -1, outside 0..{n - 1} \(entry {k}\)"),
        (lambda s, d, f: f.__setitem__(k, np.nan), gn.InputError, rf"fractions has a non-finite value at row {k}"),
        (lambda s, d, f: f.__setitem__(k, -0.5), gn.InputError, r"fractions must be >= 0; edge grain \d+ -> grain \d+ is negative \(-0.5\)"),
        (lambda s, d, f: d.__setitem__(k, s[k]), gn.CycleError, rf"grain {src[k]} transmits to itself"),
        # a repeated edge: valid for the compiled check, found while the rows are sorted
        (lambda s, d, f: (s.__setitem__(k, s[k + 1]), d.__setitem__(k, d[k + 1])), gn.InputError,
         rf"edge grain {src[k + 1]} -> grain {dst[k + 1]} is given more than once"),
    ]
    for spoil, err, msg in cases:
        s2, d2, q2 = src.copy(), dst.copy(), q.copy()
        spoil(s2, d2, q2)
        with pytest.raises(err, match=msg):
            gn.Transmission.from_arrays(n, s2, d2, q2)
    T = gn.Transmission.from_arrays(n, src, dst, q)  # the valid arrays: a chain of n grains
    w = gn.propagate(T).weights
    np.testing.assert_array_equal(w[src], np.arange(m, 0, -1, dtype=float))
    assert w[dst[0]] == n  # the bottom grain carries them all


def _large_scattered_chain(n=40_000, seed=0):
    """A DAG of 2n - 3 > 2**16 edges (each grain on the next two) with random ids."""
    p = np.random.default_rng(seed).permutation(n)
    src = np.r_[np.arange(n - 1), np.arange(n - 2)]
    dst = np.r_[np.arange(1, n), np.arange(2, n)]
    return n, p[src], p[dst]


@pytest.mark.parametrize("scattered", [True, False])
def test_large_edge_arrays_without_fractions_need_a_non_linear_rule(scattered):
    # the compiled edge check reads fractions when given; without them a linear transmission is
    # refused as for small arrays, and a non-linear one (fractions made while propagating) is built
    n, s, d = _large_scattered_chain()
    if not scattered:  # ids in order: the plain canonical sort after the same compiled check
        s, d = np.r_[np.arange(n - 1), np.arange(n - 2)], np.r_[np.arange(1, n), np.arange(2, n)]
    assert s.size >= 2 ** 16
    with pytest.raises(gn.InputError, match="fractions are required unless the rule is non-linear"):
        gn.Transmission.from_arrays(n, s, d, None)
    T = gn.Transmission(n, s, d, None, nonlinear=True, rule="test", rule_fn=lambda *a: None)
    assert T.fractions is None
    key = np.sort(s.astype(np.int64) * n + d)
    np.testing.assert_array_equal(T.senders * np.int64(n) + T.supporters, key)


def test_exactly_the_bucket_threshold_of_grains_builds_the_same_csr():
    # at n == 2**16 grains the edge check must count per bucket, as sender_csr then scatters by
    # bucket (a mismatch would refuse the counts); the CSR equals the one built without buckets
    from granet.transmissions import _csr

    n = _csr._BUCKET_MIN
    p = np.random.default_rng(2).permutation(n)
    src = np.r_[np.arange(1, n), np.arange(2, n)]
    dst = np.r_[np.arange(n - 1), np.arange(n - 2)]  # each grain on the two below
    src, dst = p[src], p[dst]
    q = np.full(src.size, 0.5)
    q[np.bincount(src, minlength=n)[src] == 1] = 1.0
    assert src.size >= _csr._VALID_MIN and not ids_local(n, src, dst)
    T = gn.Transmission.from_arrays(n, src, dst, q)
    ref = sender_csr(n, src, dst, q, bucket_min=n + 1)  # one direct scatter
    np.testing.assert_array_equal(T.indptr, ref[0])
    np.testing.assert_array_equal(T.supporters, ref[2])
    np.testing.assert_array_equal(T.fractions, ref[3])
    np.testing.assert_allclose(gn.propagate(T).weights, gn.propagate(T, method="sparse").weights, rtol=1e-12)
