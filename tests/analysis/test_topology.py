"""Persistent homology of force networks against independent references: networkx
components at every threshold, a flag complex built by hand in a gudhi SimplexTree,
the cycle rank of triangle-free networks, and invariance under permuted grain ids."""

import itertools

import networkx as nx
import numpy as np
import pandas as pd
import pytest

import granet as gn
from granet.analysis import diagram_distance, force_topology

gudhi = pytest.importorskip("gudhi")


def network(seed, n=120, ties=False):
    pk, K = gn.generate.deposition(n, dim=2, radii=(0.7, 1.0), seed=seed)
    f = np.random.default_rng(seed).exponential(1.0, K.n_pairs)
    if ties:
        f = np.round(f, 1)          # many equal forces
    return pk, gn.Contacts(pk.n, K.pairs, attrs={"fn": f}, packing=pk), f


def hand_diagram(pairs, f):
    """The flag complex filtered by -force, inserted simplex by simplex."""
    st = gudhi.SimplexTree()
    G = nx.Graph()
    for (a, b), v in zip(pairs.tolist(), f):
        G.add_edge(a, b, f=v)
    for v in G.nodes:
        st.insert([v], -max(d["f"] for _, _, d in G.edges(v, data=True)))
    for a, b, d in G.edges(data=True):
        st.insert([a, b], -d["f"])
    for a, b, c in (t for t in itertools.combinations(sorted(G.nodes), 3)
                    if G.has_edge(t[0], t[1]) and G.has_edge(t[1], t[2]) and G.has_edge(t[0], t[2])):
        st.insert([a, b, c], -min(G[a][b]["f"], G[b][c]["f"], G[a][c]["f"]))
    st.compute_persistence(persistence_dim_max=True)
    out = {}
    for dim in (0, 1):
        iv = np.asarray(st.persistence_intervals_in_dimension(dim), float).reshape(-1, 2)
        b, d = -iv[:, 0], np.where(np.isfinite(iv[:, 1]), -iv[:, 1], 0.0)
        out[dim] = sorted(zip(b.tolist(), d.tolist()))
    return out


def as_pairs(t, dim):
    s = t.diagram[t.diagram.dim == dim]
    return sorted(zip(s.birth.tolist(), s.death.tolist()))


@pytest.mark.parametrize("seed,ties", [(0, False), (1, True), (2, False)])
def test_b0_is_the_number_of_components_above_each_threshold(seed, ties):
    _, K, f = network(seed, ties=ties)
    t = force_topology(K)
    p = K.pairs
    for row in t.betti.itertuples():
        G = nx.Graph()
        G.add_edges_from(p[f >= row.threshold].tolist())
        assert row.b0 == nx.number_connected_components(G), row.threshold
    assert t.betti.threshold.tolist() == sorted(set(f.tolist()), reverse=True)


@pytest.mark.parametrize("seed,ties", [(3, False), (4, True)])
def test_diagrams_equal_a_flag_complex_built_by_hand(seed, ties):
    _, K, f = network(seed, n=60, ties=ties)
    t = force_topology(K)
    ref = hand_diagram(K.pairs, f)
    for dim in (0, 1):
        np.testing.assert_allclose(np.array(as_pairs(t, dim)).reshape(-1, 2),
                                   np.array(ref[dim]).reshape(-1, 2), rtol=0, atol=0)
    tp = {d: sum(b - e for b, e in ref[d]) for d in (0, 1)}
    assert t.total_persistence == pytest.approx(tp, rel=1e-12)
    assert (t.diagram.birth >= t.diagram.death).all()
    ess = t.diagram[t.diagram.essential]
    assert (ess.death == 0).all() and (ess.dim == 0).sum() == 1    # one connected network


def test_triangle_free_loops_are_the_cycle_rank():
    """A square lattice has no triangles: b1 = E - V + C at every threshold."""
    L = 7
    idx = np.arange(L * L).reshape(L, L)
    pairs = np.vstack([np.c_[idx[:, :-1].ravel(), idx[:, 1:].ravel()],
                       np.c_[idx[:-1, :].ravel(), idx[1:, :].ravel()]])
    f = np.random.default_rng(5).uniform(0.1, 2.0, len(pairs))
    K = gn.Contacts(L * L, pairs, attrs={"fn": f})
    t = force_topology(K)
    for row in t.betti.itertuples():
        G = nx.Graph()
        G.add_edges_from(K.pairs[K.attrs["fn"] >= row.threshold].tolist())
        assert row.b1 == G.number_of_edges() - G.number_of_nodes() + nx.number_connected_components(G)


@pytest.mark.parametrize("seed", [6, 7])
def test_permuted_grain_ids_leave_the_diagrams_unchanged(seed):
    pk, K, f = network(seed, n=80)
    t = force_topology(K)
    perm = np.random.default_rng(seed).permutation(pk.n)
    inv = np.argsort(perm)
    K2 = gn.Contacts(pk.n, inv[K.pairs], attrs={"fn": f})
    t2 = force_topology(K2)
    pd.testing.assert_frame_equal(t.diagram, t2.diagram)
    pd.testing.assert_frame_equal(t.betti, t2.betti)
    assert diagram_distance(t, t2).tolist() == [0.0, 0.0]


def test_vector_forces_and_measured_data():
    """Default forces: |f| of the stored vectors (a committed LAMMPS frame)."""
    from pathlib import Path

    d = Path(__file__).resolve().parents[1] / "data" / "lammps" / "friction2d"
    g = gn.io.read_grains(d / "grains.dump.gz")
    c = gn.io.read_contacts(d / "contacts.dump.gz")
    pk, K, _ = gn.io.from_tables(g, c)
    t = force_topology(K)
    f = np.linalg.norm(K.attrs["force"], axis=1)
    assert t.betti.threshold.iloc[0] == f.max()
    G = nx.Graph()
    G.add_edges_from(K.pairs.tolist())
    last = t.betti.iloc[-1]
    assert last.b0 == nx.number_connected_components(G)


def test_distances():
    a = pd.DataFrame({"dim": [0, 0, 1], "birth": [5.0, 2.0, 1.5], "death": [0.0, 1.0, 1.0]})
    b = pd.DataFrame({"dim": [0, 1], "birth": [5.5, 3.0], "death": [0.0, 1.0]})
    # dim 0: match (5,0)-(5.5,0) costs 0.5, (2,1) to the diagonal costs 0.5
    assert diagram_distance(a, b, dim=0) == pytest.approx(0.5)
    assert diagram_distance(a, b, "wasserstein", dim=0) == pytest.approx(1.0)
    # dim 1: (1.5,1) vs (3,1): matched 1.5, or both to the diagonal: 0.25 and 1
    assert diagram_distance(a, b, dim=1) == pytest.approx(1.0)
    assert diagram_distance(a, b, "wasserstein", dim=1) == pytest.approx(1.25)
    assert diagram_distance(a, b, "wasserstein", dim=1, order=2) == pytest.approx(np.hypot(0.25, 1.0))
    assert diagram_distance(b, a).tolist() == diagram_distance(a, b).tolist()
    with pytest.raises(gn.InputError, match="metric"):
        diagram_distance(a, b, "l2")
    with pytest.raises(gn.InputError, match="dim"):
        diagram_distance(a, b, dim=2)


def test_bad_forces_are_refused():
    K = gn.Contacts(3, [[0, 1], [1, 2]], attrs={"fn": [1.0, -2.0]})
    assert force_topology(K).betti.threshold.tolist() == [2.0, 1.0]     # magnitudes |fn|
    with pytest.raises(gn.InputError, match="contact 1"):
        force_topology(K, forces=[1.0, -2.0])
    with pytest.raises(gn.InputError, match="one value per contact"):
        force_topology(K, forces=[1.0])
    with pytest.raises(gn.InputError, match="no forces"):
        force_topology(gn.Contacts(2, [[0, 1]]))
    empty = force_topology(gn.Contacts(3, np.zeros((0, 2), int)), forces=[])
    assert len(empty.diagram) == 0 and len(empty.betti) == 0
