import networkx as nx
import numpy as np
import pytest
from scipy.spatial.distance import pdist, squareform

import granet as gn
from builders import lattice, random_packing


def brute_contacts(pk, tol):
    n = pk.n
    d = pk.displacement(np.arange(n)[:, None], np.arange(n)[None, :])
    dist = np.sqrt((d**2).sum(-1))
    rs = pk.radii[:, None] + pk.radii[None, :]
    c = (dist <= rs * (1 + tol / 2)) & ~np.eye(n, dtype=bool)
    i, j = np.nonzero(np.triu(c))
    return np.column_stack([i, j])


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("periodic", [False, True])
@pytest.mark.filterwarnings(r"ignore:\d+ pairs of grains overlap:granet.GranetWarning")
def test_contacts_match_brute_force(dim, periodic):
    pk = random_packing(200, dim=dim, seed=3, periodic=periodic)
    K = gn.contacts(pk, tol=1e-3)
    np.testing.assert_array_equal(K.pairs, brute_contacts(pk, 1e-3))
    # normals point from pairs[:,0] to pairs[:,1] and gap is consistent
    d = pk.displacement(K.pairs[:, 0], K.pairs[:, 1])
    np.testing.assert_allclose(K.attrs["normal"], d / np.linalg.norm(d, axis=1)[:, None])
    np.testing.assert_allclose(K.attrs["gap"], np.linalg.norm(d, axis=1) - pk.radii[K.pairs].sum(1))


def test_tolerance():
    pk = gn.Packing([[0.0, 1.0], [2.0 + 1e-4, 1.0]], 1.0)
    assert gn.contacts(pk, tol=1e-6).n_pairs == 0
    assert gn.contacts(pk, tol=1e-4).n_pairs == 1
    assert gn.contacts(pk, tol=0, atol=2e-4).n_pairs == 1


def test_periodic_contact_across_boundary():
    pk = gn.Packing([[0.5, 1.0], [9.5, 1.0]], 0.5, box=[10.0])
    assert gn.contacts(pk).pairs.tolist() == [[0, 1]]


def test_same_centre_is_an_error():
    pk = gn.Packing([[0.0, 1.0], [0.0, 1.0]], 1.0)
    with pytest.raises(gn.InputError, match="same centre"):
        gn.contacts(pk)


@pytest.mark.parametrize("kind, shape, centre, law", [
    ("triangular", (21, 21), None, lambda j: 6 * j),
    ("square", (21, 21), None, lambda j: 4 * j),
    ("fcc", (8, 8, 8), None, lambda j: 10 * j * j + 2),
])
def test_crystal_shells(kind, shape, centre, law):
    x = lattice(kind, shape)
    pk = gn.Packing(x, 1.0)
    K = gn.contacts(pk, tol=1e-6)
    mid = np.argmin(((x - x.mean(0)) ** 2).sum(1))
    sh = gn.shells(K, [mid])
    counts = np.bincount(sh[sh >= 0])
    for j in range(1, 5):
        assert counts[j] == law(j), (kind, j, counts[:6])


@pytest.mark.filterwarnings(r"ignore:\d+ pairs of grains overlap:granet.GranetWarning")
def test_navigation_map_contains_contacts():
    pk = random_packing(300, seed=1)
    K = gn.contacts(pk)
    C = gn.navigation_map(pk, contacts=K)
    assert C.contains(K)
    assert gn.navigation_map(pk, contacts=K, method="contacts").pairs.tolist() == K.pairs.tolist()


def test_delaunay_equals_voronoi_ridges_equal_radii():
    from scipy.spatial import Voronoi

    g = np.random.default_rng(0)
    x = lattice("triangular", (12, 12)) + g.normal(0, 0.05, (144, 2))
    pk = gn.Packing(x, 1.0)
    C = gn.navigation_map(pk, max_gap=np.inf)
    vor = Voronoi(x)
    ridges = np.sort(vor.ridge_points, axis=1)
    ridges = ridges[np.lexsort((ridges[:, 1], ridges[:, 0]))]
    np.testing.assert_array_equal(C.pairs, ridges)


@pytest.mark.filterwarnings(r"ignore:\d+ pairs of grains overlap:granet.GranetWarning")
def test_interop_roundtrip():
    pk = random_packing(60, seed=2)
    K = gn.contacts(pk)
    g = K.to_networkx()
    assert g.number_of_edges() == K.n_pairs
    assert g.nodes[5]["radius"] == pytest.approx(pk.radii[5])
    K2 = gn.Contacts.from_networkx(g, packing=pk)
    np.testing.assert_array_equal(K2.pairs, K.pairs)
    np.testing.assert_allclose(K2.attrs["gap"], K.attrs["gap"])
    ig = K.to_igraph()
    assert ig.ecount() == K.n_pairs and ig.vs[3]["radius"] == pytest.approx(pk.radii[3])
    K3 = gn.Contacts.from_igraph(ig)
    np.testing.assert_array_equal(K3.pairs, K.pairs)


def test_pairs_are_canonical_and_attributes_follow():
    K = gn.Contacts(3, [[2, 0], [0, 1], [0, 2]], attrs={"force": [[1.0, 0.0], [0, 2.0], [1.0, 0]]})
    assert K.pairs.tolist() == [[0, 1], [0, 2]]
    # the (2, 0) row was stored reversed: its vector attribute flips sign
    np.testing.assert_allclose(K.attrs["force"], [[0, 2.0], [-1.0, 0]])


@pytest.mark.parametrize("pairs, msg", [([[0, 0]], "itself"), ([[0, 5]], "outside"), ([[0.5, 1]], "integer")])
def test_bad_pairs(pairs, msg):
    with pytest.raises(gn.InputError, match=msg):
        gn.Contacts(3, pairs)
