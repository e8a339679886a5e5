"""Network statistics against exact counts, igraph/networkx and constructed communities."""

import itertools

import igraph as ig
import networkx as nx
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import granet as gn
import granet.analysis as ga
from granet import InputError


def lattice(kind, L):
    """Periodic square or triangular lattice on L x L sites as a Contacts graph."""
    idx = np.arange(L * L).reshape(L, L)
    shifts = [(1, 0), (0, 1)] + ([(1, -1)] if kind == "triangular" else [])
    pairs = np.vstack([np.column_stack([idx.ravel(), np.roll(idx, (-a, -b), (0, 1)).ravel()])
                       for a, b in shifts])
    return gn.Contacts(L * L, pairs)


@pytest.mark.parametrize("kind,z,tri,expect_sq,clus", [("square", 4, 0, 4, 0.0),
                                                       ("triangular", 6, 6, 12, 0.4)])
def test_lattice_counts(kind, z, tri, expect_sq, clus):
    # square lattice: each site is a corner of 4 plaquettes. Triangular lattice: the only
    # 4-cycles are rhombi (two triangles sharing an edge), one per edge (3N), 4 corners
    # each, so 12 per site; clustering = 6 triangles / C(6, 2) pairs = 0.4
    K = lattice(kind, 8)
    g = ga.grain_statistics(K)
    assert (g.degree == z).all() and (g.triangles == tri).all()
    assert (g.squares == expect_sq).all()
    assert np.allclose(g.clustering, clus)
    s = ga.network_summary(K).iloc[0]
    assert s.triangles == tri * 64 / 3 and s.squares == expect_sq * 64 / 4
    assert s.max_core == z and s.components == 1 and s.rattler_fraction == 0


def _brute_squares(n, pairs):
    adj = set(map(tuple, pairs)) | {(b, a) for a, b in pairs}
    per = np.zeros(n)
    for a, b, c, d in itertools.combinations(range(n), 4):
        # the three distinct 4-cycles on four vertices
        for cyc in ((a, b, c, d), (a, b, d, c), (a, c, b, d)):
            if all((cyc[k], cyc[(k + 1) % 4]) in adj for k in range(4)):
                per[list(cyc)] += 1
    return per


@settings(max_examples=30, deadline=None)
@given(st.integers(4, 9).flatmap(lambda n: st.tuples(
    st.just(n), st.sets(st.tuples(st.integers(0, n - 1), st.integers(0, n - 1))
                        .filter(lambda e: e[0] < e[1]), max_size=n * (n - 1) // 2))))
def test_triangles_squares_match_brute_force(data):
    n, edges = data
    pairs = np.array(sorted(edges), dtype=np.int64).reshape(-1, 2)
    K = gn.Contacts(n, pairs)
    g = ga.grain_statistics(K)
    nxg = nx.Graph()
    nxg.add_nodes_from(range(n))
    nxg.add_edges_from(pairs.tolist())
    assert g.triangles.tolist() == [nx.triangles(nxg)[i] for i in range(n)]
    assert g.squares.tolist() == _brute_squares(n, pairs.tolist()).tolist()
    ref = nx.betweenness_centrality(nxg, normalized=False)
    assert np.allclose(g.betweenness, [ref[i] for i in range(n)])
    assert g.coreness.tolist() == [nx.core_number(nxg)[i] for i in range(n)]


def test_sampled_betweenness_is_unbiased():
    K = lattice("triangular", 12)
    rs = np.random.default_rng(0)
    pairs = K.pairs[rs.random(K.n_pairs) < 0.8]  # break the symmetry
    K = gn.Contacts(144, pairs)
    exact = ga.sampled_betweenness(K)
    est = np.mean([ga.sampled_betweenness(K, n_pivots=30, seed=s) for s in range(40)], axis=0)
    nxg = nx.Graph()
    nxg.add_nodes_from(range(144))
    nxg.add_edges_from(pairs.tolist())
    ref = nx.betweenness_centrality(nxg, normalized=False)
    assert np.allclose(exact, [ref[i] for i in range(144)])
    assert abs(est.sum() / exact.sum() - 1) < 0.03
    assert np.corrcoef(est, exact)[0, 1] > 0.95


def test_degree_distribution_rattlers_and_strength():
    T = gn.Transmission.from_arrays(4, [0, 0, 1], [1, 2, 2], [0.5, 0.5, 1.0])
    K = gn.Contacts(4, [[0, 1], [0, 2], [1, 2]])
    res = gn.propagate(T)
    f = ga.edge_forces(K, res)
    assert f.tolist() == [0.5, 0.5, 1.5]
    g = ga.grain_statistics(K, weights=res)
    assert g.strength.tolist() == [1.0, 2.0, 2.0, 0.0]
    dd = ga.degree_distribution(K, min_contacts=1)
    assert dd.degree.tolist() == [0, 2] and dd.rattler.tolist() == [True, False]
    assert dd.fraction_no_rattlers.iloc[1] == 1.0
    with pytest.raises(InputError, match="not a pair"):
        ga.edge_forces(gn.Contacts(4, [[0, 1]]), res)


def _blocks(L=16, b=8, strong=10.0, weak=1.0, seed=0):
    """Square lattice split into b x b blocks; intra-block forces strong."""
    K = lattice("square", L)
    # open (non periodic) quadrants: drop wrap-around edges so quadrants are compact
    y, x = np.divmod(np.arange(L * L), L)
    p = K.pairs
    keep = (np.abs(x[p[:, 0]] - x[p[:, 1]]) + np.abs(y[p[:, 0]] - y[p[:, 1]])) == 1
    K = gn.Contacts(L * L, p[keep])
    lab = x // b + (L // b) * (y // b)
    g = np.random.default_rng(seed)
    same = lab[K.pairs[:, 0]] == lab[K.pairs[:, 1]]
    w = np.where(same, strong, weak) * g.uniform(0.8, 1.2, K.n_pairs)
    return K, w, lab


def _ari(a, b):
    from scipy.special import comb

    cont = np.zeros((a.max() + 1, b.max() + 1))
    np.add.at(cont, (a, b), 1)
    sij = comb(cont, 2).sum()
    sa, sb = comb(cont.sum(1), 2).sum(), comb(cont.sum(0), 2).sum()
    exp = sa * sb / comb(a.size, 2)
    return (sij - exp) / (0.5 * (sa + sb) - exp)


@pytest.mark.parametrize("null,gamma,b", [("geographical", 0.5, 8), ("geographical", 0.5, 4),
                                          ("newman", 1.0, 4)])
def test_communities_recover_constructed_blocks(null, gamma, b):
    # geographical null: B = W - gamma*rho on edges; with gamma = 0.5 every intra-block
    # edge has B > 0 and every inter-block edge B < 0, so the blocks are the optimum.
    # Newman-Girvan splits blocks larger than its resolution limit, so use 4 x 4 blocks.
    K, w, lab = _blocks(b=b)
    df = ga.force_communities(K, w, null=null, gamma=gamma, seed=3)
    assert _ari(df.community.to_numpy(), lab) == pytest.approx(1.0)
    assert df.attrs["n_communities"] == (16 // b) ** 2
    assert df.attrs["modularity"] == pytest.approx(ga.modularity(K, w, lab, gamma, null))


def test_geographical_gamma_one_splits_below_mean_forces():
    # at gamma = 1 only above-mean forces bind: a chain of strong edges in a weak lattice
    # is one community and the weak background falls apart into singletons
    K = lattice("square", 10)
    y, x = np.divmod(np.arange(100), 10)
    p = K.pairs
    chain = (x[p[:, 0]] == 4) & (x[p[:, 1]] == 4)
    w = np.where(chain, 10.0, 1.0)
    df = ga.force_communities(K, w, seed=0)
    c = df.community.to_numpy()
    assert len(set(c[x == 4])) == 1 and (np.bincount(c)[c[x != 4]] == 1).all()


def test_geographical_modularity_known_values():
    K, w, lab = _blocks()
    # uniform forces: B = W - rho A vanishes, Q = 0 for every partition
    u = np.full(K.n_pairs, 3.0)
    for part in (lab, np.zeros(256, int), np.arange(256)):
        assert ga.modularity(K, u, part) == pytest.approx(0.0, abs=1e-12)
    # single community: Q = sum(W - rho)/sum W = 0 exactly for any forces (gamma = 1)
    assert ga.modularity(K, w, np.zeros(256, int)) == pytest.approx(0.0, abs=1e-12)
    # singletons: Q = 0 - 0 (no intra edges)
    assert ga.modularity(K, w, np.arange(256)) == 0.0
    # Newman-Girvan: igraph's own modularity agrees
    g = ig.Graph(n=256, edges=K.pairs.tolist())
    assert ga.modularity(K, w, lab, null="newman") == pytest.approx(g.modularity(lab.tolist(), weights=w.tolist()))
    with pytest.raises(InputError, match="null"):
        ga.modularity(K, w, lab, null="other")


def test_transmission_and_element_network_views():
    T = gn.Transmission.from_arrays(5, [0, 0, 1, 2, 3], [2, 3, 3, 4, 4], [0.5, 0.5, 1, 1, 1])
    s = ga.network_summary(T).iloc[0]
    assert s.nodes == 5 and s.edges == 5
    C = gn.Neighbours(5, [[0, 1], [0, 2], [0, 3], [1, 3], [2, 3], [2, 4], [3, 4]])
    lay = gn.layers(C, T, load_set=[0, 1])
    e = ga.network_summary(lay).iloc[0]
    assert e.nodes == lay.n_elements and e.edges == len(lay.element_edges)
    with pytest.raises(InputError, match="expected"):
        ga.network_summary(np.zeros(3))
