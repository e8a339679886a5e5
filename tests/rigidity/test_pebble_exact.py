"""The pebble game against the exact rank and motions of the rigidity matrix.

Every framework here has random integer (generic) positions; the reference
(tests/rigidity/exact.py) computes the rank and the infinitesimal motions in
exact integer arithmetic and reads the rigid components off them: the clusters
(as sets of contacts), each grain's clusters, the floppy modes and the
redundant bonds must all be equal. Each case is also run on randomly permuted
grain ids.
"""

import numpy as np
import pandas as pd
import pytest

import granet as gn
from granet.rigidity import rigid_clusters

from rigidity.exact import Framework, components, rank_and_flexes


def _positions(g, n):
    return g.integers(0, 10_000, size=(n, 2))


def reference(x, pairs, walls=(), frictional=False, sliding=None, g=None):
    """Exact clusters (frozensets of contact rows), floppy modes, redundant bonds.

    pairs: (M, 2) grain pairs; walls: list of (grain, wall index); every wall is a body
    at a random point. Frictional: every grain a body, sticking contacts pinned at a
    random point, sliding ones (``sliding[k]``) constrained along a random normal."""
    g = np.random.default_rng(0) if g is None else g
    n = len(x)
    n_w = 1 + max((w for _, w in walls), default=-1)
    pos = [tuple(v) for v in x] + [tuple(v) for v in g.integers(0, 10_000, (n_w, 2))]
    kind = ["body" if frictional else "point"] * n + ["body"] * n_w
    fw = Framework(pos, kind)
    bonds = [(int(a), int(b)) for a, b in pairs] + [(int(a), n + int(w)) for a, w in walls]
    slide = np.zeros(len(bonds), bool) if sliding is None else np.asarray(sliding, bool)
    for k, (a, b) in enumerate(bonds):
        p = tuple(int(v) for v in g.integers(0, 10_000, 2))
        if frictional:
            if slide[k]:
                fw.slide(a, b, p, tuple(int(v) for v in g.integers(-50, 50, 2)))
            else:
                fw.pin(a, b, p)
        elif kind[b] == "body":
            fw.bar(a, b, pb=p)
        else:
            fw.bar(a, b)
    rank, N = rank_and_flexes(fw.matrix())
    comp = components(fw, N, bonds)
    groups = {}
    for k, S in enumerate(comp):
        if S is not None:
            groups.setdefault(S, []).append(k)
    clusters = {frozenset(v) for v in groups.values() if len(v) >= 2}
    floppy = fw.n_dof - rank - 3
    return clusters, floppy, len(fw.rows) - rank


def granet_clusters(r):
    c = r.contacts.cluster.to_numpy()
    return {frozenset(np.flatnonzero(c == k).tolist()) for k in np.unique(c[c >= 0])}


def run(x, pairs, walls=(), fn=None, ft=None, mu=None, perm_seed=None, wall_ft=None):
    """granet on the framework: contacts reordered to the canonical K order; returns the
    result with clusters mapped back to the caller's contact rows, grains to caller ids."""
    n = len(x)
    pairs = np.asarray(pairs, np.int64).reshape(-1, 2)
    perm = np.arange(n) if perm_seed is None else np.random.default_rng(perm_seed).permutation(n)
    inv = np.argsort(perm)                      # caller grain a sits at row inv[a]
    ids = np.arange(n) * 7 + 100                # external ids of caller grains
    pk = gn.Packing(np.asarray(x, float)[perm], 0.01, ids=ids[perm])
    attrs = {} if fn is None else {"fn": np.asarray(fn, float), "ft": np.asarray(ft, float)}
    K = gn.Contacts(n, inv[pairs], attrs=attrs, packing=pk)
    wt = None
    if len(walls):
        wt = pd.DataFrame({"i": [ids[a] for a, _ in walls], "wall": [f"w{w}" for _, w in walls],
                           **({} if fn is None else {"fn": [1.0] * len(walls), "ft": list(wall_ft)})})
    r = rigid_clusters(pk, K, mu=mu, walls=wt)
    # map K's canonical rows back to caller rows
    lo, hi = np.minimum(inv[pairs[:, 0]], inv[pairs[:, 1]]), np.maximum(inv[pairs[:, 0]], inv[pairs[:, 1]])
    key = {(int(a), int(b)): k for k, (a, b) in enumerate(zip(lo, hi))}
    rows = np.array([key[(int(a), int(b))] for a, b in K.pairs] + list(range(len(pairs), len(pairs) + len(walls))))
    c = r.contacts.cluster.to_numpy()
    mapped = {frozenset(rows[np.flatnonzero(c == k)].tolist()) for k in np.unique(c[c >= 0])}
    # each grain's clusters, as sets of caller contact rows, against the contacts it touches
    memb = {}
    for g_, cl in zip(r.grains.id, r.grains.cluster):
        memb.setdefault(int(g_), set()).add(frozenset(rows[np.flatnonzero(c == cl)].tolist()))
    return r, mapped, memb


def expected_membership(clusters, pairs, walls, n):
    bonds = [tuple(p) for p in np.asarray(pairs).tolist()] + [(a, -1) for a, _ in walls]
    memb = {}
    for S in clusters:
        for k in S:
            for v in bonds[k]:
                if 0 <= v < n:
                    memb.setdefault(int(v) * 7 + 100, set()).add(S)
    return memb


def check(x, pairs, walls=(), frictional=False, sliding=None, seed=0):
    n = len(x)
    pairs = np.asarray(pairs, np.int64).reshape(-1, 2)
    clusters, floppy, redundant = reference(x, pairs, walls, frictional, sliding,
                                            np.random.default_rng(seed))
    if frictional:
        m = len(pairs) + len(walls)
        slide = np.zeros(m, bool) if sliding is None else np.asarray(sliding, bool)
        fn = np.ones(len(pairs))
        ft = np.where(slide[: len(pairs)], 0.5, 0.2)          # mu = 0.5: at the limit or below
        extra = dict(fn=fn, ft=ft, mu=0.5, wall_ft=np.where(slide[len(pairs):], 0.5, 0.2))
    else:
        extra = {}
    for perm_seed in (None, seed + 11):
        r, got, memb = run(x, pairs, walls, perm_seed=perm_seed, **extra)
        assert got == clusters
        assert r.floppy_modes == floppy and r.redundant == redundant
        assert memb == expected_membership(clusters, pairs, walls, n)
        s = r.summary.iloc[0]
        sizes = sorted((len({v for k in S for v in (list(pairs[k]) if k < len(pairs) else [walls[k - len(pairs)][0]])})
                        for S in clusters), reverse=True)
        assert s.clusters == len(clusters) and s.largest_grains == (sizes[0] if sizes else 0)
        assert s.game == ("(3,3)" if frictional else "(2,3)")
    return clusters, floppy


def random_graph(g, n, m):
    pairs = set()
    while len(pairs) < m:
        a, b = g.integers(0, n, 2)
        if a != b:
            pairs.add((min(a, b), max(a, b)))
    return np.array(sorted(pairs))


@pytest.mark.parametrize("seed", range(8))
def test_random_networks_equal_the_exact_rank(seed):
    g = np.random.default_rng(seed)
    n = int(g.integers(10, 61))
    m = int(g.integers(n, int(2.3 * n)))
    check(_positions(g, n), random_graph(g, n, m), seed=seed)


def laman(g, n):
    """A minimally rigid graph by Henneberg moves: type I (a vertex on 2 edges) and
    type II (a vertex on 3 edges replacing one)."""
    edges = [(0, 1)]
    for v in range(2, n):
        if g.random() < 0.5 or len(edges) < 2:
            a, b = g.choice(v, 2, replace=False)
            edges += [(a, v), (b, v)]
        else:
            k = int(g.integers(len(edges)))
            a, b = edges.pop(k)
            c = int(g.choice([u for u in range(v) if u not in (a, b)]))
            edges += [(a, v), (b, v), (c, v)]
    return np.array(edges)


@pytest.mark.parametrize("seed", range(4))
def test_laman_graphs_are_one_isostatic_cluster(seed):
    g = np.random.default_rng(100 + seed)
    n = int(g.integers(10, 40))
    e = laman(g, n)
    clusters, floppy = check(_positions(g, n), e, seed=seed)
    assert clusters == {frozenset(range(len(e)))} and floppy == 0
    extra = np.vstack([e, [[0, n - 1]]]) if not ((e == [0, n - 1]).all(1)).any() else e
    if len(extra) > len(e):           # one bond more: still one cluster, one redundant
        r, got, _ = run(_positions(g, n), extra)
        assert got == {frozenset(range(len(extra)))} and r.redundant == 1


def strip(length):
    """A triangulated strip of 2 x length points: rows, rungs and one diagonal per square."""
    idx = lambda r, c: 2 * c + r  # noqa: E731
    e = [(idx(0, c), idx(1, c)) for c in range(length)]
    e += [(idx(r, c), idx(r, c + 1)) for c in range(length - 1) for r in (0, 1)]
    e += [(idx(0, c), idx(1, c + 1)) for c in range(length - 1)]
    return np.array(e)


def test_triangulated_strip_with_one_bond_removed():
    g = np.random.default_rng(7)
    e = strip(8)
    x = _positions(g, 16)
    clusters, floppy = check(x, e)
    assert clusters == {frozenset(range(len(e)))} and floppy == 0
    cut = len(e) - 4                      # a diagonal in the middle
    e2 = np.delete(e, cut, axis=0)
    clusters, floppy = check(x, e2)
    assert floppy == 1 and len(clusters) == 2


def test_walls_are_rigid_bodies():
    """Points on two walls: a triangle pinned to one wall by two bars is one cluster with it;
    a grain on two walls joins them."""
    g = np.random.default_rng(3)
    x = _positions(g, 6)
    pairs = [(0, 1), (1, 2), (0, 2), (3, 4), (4, 5)]
    walls = [(0, 0), (1, 0), (3, 1), (5, 1), (2, 1)]
    check(x, pairs, walls)
    check(x, pairs[:3], [(0, 0), (1, 0), (2, 1)])


@pytest.mark.parametrize("seed", range(5))
def test_frictional_frames_with_sliding_contacts(seed):
    g = np.random.default_rng(200 + seed)
    n = int(g.integers(10, 30))
    e = random_graph(g, n, int(g.integers(int(1.3 * n), 2 * n)))
    sliding = g.random(len(e)) < 0.3
    check(_positions(g, n), e, frictional=True, sliding=sliding, seed=seed)


def test_frame_with_one_sliding_contact():
    """Three disks pairwise stuck form a rigid triangle; one contact sliding leaves a
    floppy mode (the triangle rolls) and no cluster."""
    x = np.array([[0, 0], [20, 1], [9, 17]])
    e = np.array([[0, 1], [1, 2], [0, 2]])
    clusters, floppy = check(x, e, frictional=True, sliding=[False, False, False])
    assert clusters == {frozenset({0, 1, 2})} and floppy == 0
    clusters, floppy = check(x, e, frictional=True, sliding=[False, True, False])
    assert clusters == set() and floppy == 1
    # four disks: a stuck triangle and a fourth disk on two contacts, one sliding: redundancy 0
    x4 = np.array([[0, 0], [20, 1], [9, 17], [30, 15]])
    e4 = np.array([[0, 1], [1, 2], [0, 2], [1, 3], [2, 3]])
    check(x4, e4, frictional=True, sliding=[False, False, False, True, False])
    check(x4, e4, frictional=True, sliding=[False, False, False, False, False])
    check(x4, e4, frictional=True, sliding=[False, False, False, True, True], seed=1)


def test_frictional_frames_on_walls():
    g = np.random.default_rng(9)
    x = _positions(g, 5)
    pairs = [(0, 1), (1, 2), (2, 3), (3, 4)]
    check(x, pairs, [(0, 0), (4, 0)], frictional=True, sliding=[False, True, False, False, False, True])
    check(x, pairs, [(0, 0), (4, 1)], frictional=True)
