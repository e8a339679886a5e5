"""The condensation, the cycle search and the id-locality test by value, against networkx and
plain-Python references (these tests kill the mutants of transmissions/_order.py and _csr.py)."""

import networkx as nx
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import granet as gn
from granet.transmissions._csr import ids_local
from granet.transmissions._order import condensation, find_cycle


def csr(n, src, dst):
    """Rows by sender, each sorted by supporter (a Transmission's indptr and supporters)."""
    key = np.lexsort((dst, src))
    return np.r_[0, np.cumsum(np.bincount(src, minlength=n))], np.asarray(dst)[key]


graphs = st.integers(1, 9).flatmap(lambda n: st.tuples(
    st.just(n), st.sets(st.tuples(st.integers(0, n - 1), st.integers(0, n - 1))
                        .filter(lambda e: e[0] != e[1]), max_size=3 * n)))


@settings(max_examples=150, deadline=None)
@given(graphs)
def test_condensation_matches_networkx(case):
    n, es = case
    src = np.array([e[0] for e in es], np.int64)
    dst = np.array([e[1] for e in es], np.int64)
    indptr, indices = csr(n, src, dst)
    comp, level, order, start = condensation(n, indptr, indices)
    g = nx.DiGraph()
    g.add_nodes_from(range(n))
    g.add_edges_from(es)
    sccs = {frozenset(c) for c in nx.strongly_connected_components(g)}
    assert {frozenset(np.flatnonzero(comp == c).tolist()) for c in range(len(sccs))} == sccs
    assert comp.dtype == np.int64 and sorted(set(comp.tolist())) == list(range(len(sccs)))
    assert all(comp[j] < comp[i] for j, i in es if comp[j] != comp[i])  # topological numbering
    # longest path (in sets) into each grain's set, from the condensed DAG
    cg = nx.condensation(g)
    depth = {}
    for c in nx.topological_sort(cg):
        depth[c] = max((depth[p] + 1 for p in cg.predecessors(c)), default=0)
    assert level.tolist() == [depth[cg.graph["mapping"][v]] for v in range(n)]
    assert order.tolist() == np.argsort(comp, kind="stable").tolist()
    assert start.tolist() == np.searchsorted(comp[order], np.arange(len(sccs) + 1)).tolist()


def test_condensation_by_hand():
    # 0 -> {1, 2} -> 3 <- 4, and 4 -> 0: sets {4}, {0}, {1, 2}, {3} in that topological order
    src, dst = np.array([0, 1, 2, 2, 4, 4]), np.array([1, 2, 1, 3, 3, 0])
    comp, level, order, start = condensation(5, *csr(5, src, dst))
    assert comp.tolist() == [1, 2, 2, 3, 0]
    assert level.tolist() == [1, 2, 2, 3, 0]
    assert order.tolist() == [4, 0, 1, 2, 3] and start.tolist() == [0, 1, 2, 4, 5]


def remaining_after_kahn(n, es):
    """Grains Kahn's sort cannot order: on a cycle or below one (plain Python)."""
    indeg = [0] * n
    for _, i in es:
        indeg[i] += 1
    left = set(range(n))
    ready = [v for v in range(n) if indeg[v] == 0]
    while ready:
        v = ready.pop()
        left.discard(v)
        for j, i in es:
            if j == v:
                indeg[i] -= 1
                if indeg[i] == 0:
                    ready.append(i)
    return np.array([v in left for v in range(n)])


@settings(max_examples=150, deadline=None)
@given(graphs)
def test_find_cycle_returns_a_cycle_of_edges_among_the_unordered_grains(case):
    n, es = case
    remaining = remaining_after_kahn(n, es)
    if not remaining.any():
        return
    src = np.array([e[0] for e in es], np.int64)
    dst = np.array([e[1] for e in es], np.int64)
    cyc = find_cycle(n, *csr(n, src, dst), remaining)
    assert len(cyc) >= 2 and len(set(cyc)) == len(cyc)
    assert all(isinstance(v, int) for v in cyc) and all(remaining[v] for v in cyc)
    assert all((cyc[k], cyc[(k + 1) % len(cyc)]) in es for k in range(len(cyc)))


def test_find_cycle_walks_back_from_the_first_unordered_grain():
    # two cycles 0 <-> 1 and 2 -> 3 -> 4 -> 2, grain 5 below the second: the walk starts at
    # grain 0 (the first unordered grain), so the cycle named is 0's, listed as edges j -> i
    src, dst = np.array([0, 1, 2, 3, 4, 4]), np.array([1, 0, 3, 4, 2, 5])
    remaining = np.ones(6, bool)
    assert find_cycle(6, *csr(6, src, dst), remaining) == [1, 0]
    remaining[:2] = False  # from 2 back through 4 and 3 to 2: listed forward, 3 -> 4 -> 2 -> 3
    assert find_cycle(6, *csr(6, src, dst), remaining) == [3, 4, 2]
    # only edges between unordered grains count: 3's sender 2 is ordered, but 5 -> 3
    # closes 3 -> 4 -> 5 -> 3
    remaining = np.array([False, False, False, True, True, True])
    src2, dst2 = np.r_[src, 5], np.r_[dst, 3]
    assert find_cycle(6, *csr(6, src2, dst2), remaining) == [4, 5, 3]


def test_a_cycle_below_an_earlier_grain_is_named_with_ids():
    # grain 0 rests on the cycle 1 -> 2 -> 3 -> 1: Transmission names the cycle's ids only
    pk = gn.Packing([[0.0, 0.0], [3.0, 0.0], [6.0, 0.0], [9.0, 0.0]], 1.0, ids=[40, 30, 20, 10],
                    on_floor=[False] * 4)
    ids = r"\[(30, 20, 10|20, 10, 30|10, 30, 20)\]"  # the cycle 1 -> 2 -> 3 from any start
    with pytest.raises(gn.CycleError, match=r"oriented cycle through grains \(ids\) " + ids):
        gn.Transmission.from_arrays(4, [0, 1, 2, 3], [1, 2, 3, 1], [1.0] * 4, packing=pk)


def test_ids_local_threshold_is_the_median_gap_against_max_64_and_n_over_32():
    # 6400 grains: threshold 200; gaps of exactly 200 are local, 201 not
    src = np.arange(5)
    assert ids_local(6400, src, src + 200)
    assert not ids_local(6400, src, src + 201)
    # 100 grains: threshold 64
    assert ids_local(100, src, src + 64) and not ids_local(100, src, src + 65)
    # the median, not the mean or the largest: 3 gaps of 1, 2 of 1000
    assert ids_local(100, src, src + np.array([1, 1000, 1, 1000, 1]))
    assert not ids_local(100, src, src + np.array([1000, 1, 1000, 1, 1000]))
    assert ids_local(100, src + 64, src)  # the gap's size, whichever end is larger
    assert not ids_local(100, src + 65, src)
    # no edges, or fewer than two grains: local
    assert ids_local(100, np.zeros(0, int), np.zeros(0, int))
    assert ids_local(1, [0], [0]) and ids_local(0, [], [])
    assert ids_local(2, [0], [1]) and not ids_local(2000, [0], [1999])


def test_ids_local_samples_evenly_spaced_edges():
    # 10 edges, 3 samples: edges 0, 4 and 9 (linspace 0, 4.5, 9 truncated)
    gap = np.ones(10, int)
    gap[[0, 4, 9]] = 1000
    src = np.arange(10)
    assert not ids_local(100, src, src + gap, sample=3)
    assert ids_local(100, src, src + gap)  # all edges: median gap 1
    gap = np.full(10, 1000)
    gap[[0, 4, 9]] = 1
    assert ids_local(100, src, src + gap, sample=3)
    gap = np.ones(10, int)  # the last edge is sampled, not the one before it
    gap[[4, 9]] = 1000
    assert not ids_local(100, src, src + gap, sample=3)
    # the default sample is 4096 edges: with 4097 edges one (number 4095) is skipped
    at = np.linspace(0, 4096, 4096).astype(np.int64)
    assert sorted(set(range(4097)) - set(at.tolist())) == [4095]
    gap = np.zeros(4097, int)
    gap[2048:] = 200  # 2049 long gaps: their median over all edges is 200 > 5000/32 (not
    src = np.arange(4097)  # local), over the sample 2048 of each kind: (0 + 200)/2 = 100 (local)
    assert ids_local(5000, src, src + gap)
    assert not ids_local(5000, src, src + gap, sample=4097)
