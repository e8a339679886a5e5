"""3D rigidity by the rank of the rigidity matrix: small frameworks with known answers and
the rank against exact integer arithmetic (tests/rigidity/exact.py's elimination)."""

import numpy as np
import pytest

import granet as gn
from granet.rigidity import rigid_clusters

from rigidity.exact import rank_and_flexes


def framework(x, pairs, perm_seed=None):
    n = len(x)
    perm = np.arange(n) if perm_seed is None else np.random.default_rng(perm_seed).permutation(n)
    inv = np.argsort(perm)
    pk = gn.Packing(np.asarray(x, float)[perm], 0.01, ids=(np.arange(n) + 50)[perm])
    return pk, gn.Contacts(n, inv[np.asarray(pairs)], packing=pk)


def id_clusters(r, pk):
    ids = np.asarray(pk.ids)
    return {frozenset(ids[g.grain].tolist()) for _, g in r.grains.groupby("cluster")}


def exact_rank(x, pairs):
    n = len(x)
    M = np.zeros((len(pairs), 3 * n), dtype=object)
    M[:] = 0
    for k, (a, b) in enumerate(pairs):
        for c in range(3):
            d = int(x[a][c]) - int(x[b][c])
            M[k, 3 * a + c] += d
            M[k, 3 * b + c] -= d
    return rank_and_flexes(M)[0]


G = np.random.default_rng(1)
TET = [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)]


@pytest.mark.parametrize("perm_seed", [None, 3])
def test_tetrahedra_sharing_an_edge_or_a_vertex(perm_seed):
    x = G.integers(0, 1000, (7, 3))
    # tetrahedra 0123 and 2345 share the edge 2-3: a hinge, two clusters, 1 floppy mode
    edge = TET + [(2, 4), (2, 5), (3, 4), (3, 5), (4, 5)]
    pk, K = framework(x[:6], edge, perm_seed)
    r = rigid_clusters(pk, K)
    assert r.game == "rank" and r.floppy_modes == 1 and r.redundant == 0
    assert id_clusters(r, pk) == {frozenset(range(50, 54)), frozenset(range(52, 56))}
    # a bar across the hinge makes it one cluster
    pk, K = framework(x[:6], edge + [(1, 4)], perm_seed)
    r = rigid_clusters(pk, K)
    assert r.floppy_modes == 0 and id_clusters(r, pk) == {frozenset(range(50, 56))}
    # 0123 and 3456 share the vertex 3: two clusters, a hinge grain in both, 1 floppy mode
    vert = TET + [(3, 4), (3, 5), (3, 6), (4, 5), (4, 6), (5, 6)]
    pk, K = framework(x, vert, perm_seed)
    r = rigid_clusters(pk, K)
    assert r.floppy_modes == 3 - 0 and id_clusters(r, pk) == {frozenset(range(50, 54)), frozenset(range(53, 57))}
    assert (r.grains.id == 53).sum() == 2


@pytest.mark.parametrize("seed", range(3))
def test_random_3d_rank_equals_exact(seed):
    g = np.random.default_rng(seed)
    n = int(g.integers(8, 20))
    pairs = set()
    while len(pairs) < int(2.8 * n):
        a, b = g.integers(0, n, 2)
        if a != b:
            pairs.add((min(a, b), max(a, b)))
    pairs = sorted(pairs)
    x = g.integers(0, 1000, (n, 3))
    rank = exact_rank(x, pairs)
    pk, K = framework(x, pairs)
    r = rigid_clusters(pk, K)
    assert r.floppy_modes == 3 * n - rank - 6 and r.redundant == len(pairs) - rank
