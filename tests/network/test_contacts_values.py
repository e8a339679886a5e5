"""Contacts K and the pair graphs by value: gn.contacts against an O(N²) loop, the
tolerance at its boundary, the overlap warning's numbers, stored pairs, attributes
and interop round trips (mutation testing, issue 19, found these unchecked)."""

import itertools
import warnings

import numpy as np
import pytest

import granet as gn
from granet.network._graph import GrainGraph, missing_pairs


def _brute_contacts(c, r, box, tol, atol):
    """Every pair within r_i + r_j + tol (r_i + r_j)/2 + atol, minimum image along periodic axes."""
    out = {}
    for i, j in itertools.combinations(range(len(r)), 2):
        d = c[j] - c[i]
        if box is not None:
            for a, L in enumerate(box):
                if np.isfinite(L):
                    d[a] -= L * np.round(d[a] / L)
        dist = float(np.sqrt(d @ d))
        rs = r[i] + r[j]
        if dist <= rs + tol * rs / 2 + atol:
            out[(i, j)] = (dist - rs, d / dist)
    return out


@pytest.mark.parametrize("periodic", [False, True])
@pytest.mark.parametrize("tol, atol", [(1e-6, 0.0), (0.2, 0.0), (0.0, 0.15)])
def test_contacts_equal_a_loop_over_all_pairs(periodic, tol, atol):
    rng = np.random.default_rng(3)
    n, L = 90, 12.0
    c = rng.uniform(0, L, (n, 2))
    r = rng.uniform(0.3, 0.9, n)
    box = (L,) if periodic else None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", gn.GranetWarning)
        pk = gn.Packing(c, r, box=box, floor=None)
        K = gn.contacts(pk, tol=tol, atol=atol)
    ref = _brute_contacts(c, r, box, tol, atol)
    assert [tuple(p) for p in K.pairs.tolist()] == sorted(ref)
    gap = np.array([ref[k][0] for k in sorted(ref)])
    nrm = np.array([ref[k][1] for k in sorted(ref)])
    np.testing.assert_allclose(K.attrs["gap"], gap, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(K.attrs["normal"], nrm, rtol=1e-12, atol=1e-12)
    if periodic:  # some contacts only exist through the periodic image
        direct = np.abs(c[K.pairs[:, 1], 0] - c[K.pairs[:, 0], 0]) > L / 2
        assert direct.any()


def test_contacts_in_3d_with_one_periodic_axis_equal_the_loop():
    rng = np.random.default_rng(4)
    n, L = 150, 8.0
    c = rng.uniform(0, L, (n, 3))
    r = rng.uniform(0.4, 0.8, n)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", gn.GranetWarning)
        pk = gn.Packing(c, r, box=(L, np.inf), floor=None)
        K = gn.contacts(pk)
    ref = _brute_contacts(c, r, (L, np.inf), 1e-6, 0.0)
    assert [tuple(p) for p in K.pairs.tolist()] == sorted(ref)
    wraps = np.abs(c[K.pairs[:, 1]] - c[K.pairs[:, 0]]) > L / 2
    assert wraps[:, 0].any() and not wraps[:, 1].any()


def test_default_tolerance_and_bad_tolerances():
    # default tol = 1e-6 of the mean radius: a gap of 1e-3 is not a contact, 1e-7 is
    for gap, kept in [(1e-3, 0), (1e-7, 1)]:
        pk = gn.Packing([[0.0, 5.0], [2.0 + gap, 5.0]], 1.0, floor=None)
        assert gn.contacts(pk).n_pairs == kept
    pk = gn.Packing([[0.0, 5.0], [2.0, 5.0]], 1.0, floor=None)
    for kw in ("tol", "atol"):
        with pytest.raises(gn.InputError, match=kw):
            gn.contacts(pk, **{kw: -0.1})


def test_the_periodic_box_must_hold_twice_the_contact_range():
    # range of a contact: 2 r_max (1 + tol/2) + atol; a box exactly twice that is accepted
    r, tol, atol = 1.0, 1e-6, 0.01
    reach = 2 * r * (1 + tol / 2) + atol
    c = [[0.5, 1.0], [0.5 + 2 * r, 1.0]]
    gn.contacts(gn.Packing(c, r, box=(2 * reach,)), tol=tol, atol=atol)
    with pytest.raises(gn.InputError, match="too narrow"):
        gn.contacts(gn.Packing(c, r, box=(2 * reach * (1 - 1e-9),)), tol=tol, atol=atol)


def test_tolerance_boundary_is_inclusive_and_relative_to_the_mean_radius():
    # gap exactly tol (r_i + r_j)/2 + atol: kept; a little more: not a contact
    r0, r1, tol, atol = 1.0, 3.0, 0.1, 0.05
    eps = tol * (r0 + r1) / 2 + atol
    for extra, kept in [(0.0, True), (1e-9, False)]:
        x = r0 + r1 + eps + extra
        pk = gn.Packing([[0.0, 5.0], [x, 5.0]], [r0, r1], floor=None)
        assert gn.contacts(pk, tol=tol, atol=atol).n_pairs == int(kept)


def test_contacts_of_fewer_than_two_grains_and_bad_boxes():
    one = gn.Packing([[0.0, 1.0]], 1.0)
    K = gn.contacts(one)
    assert K.n_grains == 1 and K.pairs.shape == (0, 2) and K.packing is one
    narrow = gn.Packing([[0.5, 1.0], [2.5, 1.0]], 1.0, box=(3.0,))
    with pytest.raises(gn.InputError, match=r"periodic box \(3\) is too narrow for grains of radius 1"):
        gn.contacts(narrow)
    same = gn.Packing([[0.0, 1.0], [0.0, 1.0], [2.0, 1.0], [4.0, 1.0]], 1.0, ids=[7, 8, 9, 6])
    with pytest.raises(gn.InputError, match="grains 7 and 8 have the same centre"):
        gn.contacts(same)


def test_overlap_warning_counts_pairs_and_names_the_deepest():
    # overlaps relative to the smaller radius: 0.5 exactly (no warning), 0.6 and 0.8
    pk = gn.Packing([[0.0, 2.0], [3.0, 2.0], [20.0, 2.0], [22.8, 2.0], [40.0, 2.0], [42.4, 2.0]],
                    2.0, ids=[1, 2, 3, 4, 5, 6])
    with pytest.warns(gn.GranetWarning) as rec:
        K = gn.contacts(pk)
    msg = str(rec[0].message)
    assert K.n_pairs == 3
    assert msg.startswith("2 pairs of grains overlap by more than 0.5 of the smaller radius")
    assert "deepest: grains 5 and 6, 80%" in msg
    ok = gn.Packing([[0.0, 2.0], [3.0, 2.0]], 2.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error", gn.GranetWarning)
        assert gn.contacts(ok).n_pairs == 1


def test_pairs_are_stored_sorted_unique_and_oriented_attributes_flip():
    pairs = [[3, 1], [0, 2], [1, 3], [2, 1]]
    force = np.array([[1.0, 2.0], [3.0, 4.0], [5.0, 6.0], [7.0, 8.0]])
    K = gn.Contacts(4, pairs, attrs={"force": force, "normal": force * 2, "branch": force * 3,
                                     "gap": np.array([0.1, 0.2, 0.3, 0.4]),
                                     "label": np.array([1.0, 2.0, 3.0, 4.0])})
    assert K.pairs.tolist() == [[0, 2], [1, 2], [1, 3]]
    # (3, 1) came first and was reversed; (2, 1) reversed; the repeat (1, 3) is dropped
    want = np.array([[3.0, 4.0], [-7.0, -8.0], [-1.0, -2.0]])
    for key, s in [("force", 1), ("normal", 2), ("branch", 3)]:
        np.testing.assert_array_equal(K.attrs[key], want * s)
    np.testing.assert_array_equal(K.attrs["gap"], [0.2, 0.4, 0.1])
    np.testing.assert_array_equal(K.attrs["label"], [2.0, 4.0, 1.0])  # not oriented: no flip
    for a in K.attrs.values():
        assert not a.flags.writeable
    np.testing.assert_array_equal(K.degree, [1, 2, 2, 1])
    np.testing.assert_array_equal(K.matrix.toarray(), [[0, 0, 1, 0], [0, 0, 1, 1], [1, 1, 0, 0], [0, 1, 0, 0]])


def test_bad_pairs_and_attributes_are_named():
    with pytest.raises(gn.InputError, match=r"Contacts pairs row 1 joins grain 2 to itself"):
        gn.Contacts(3, [[0, 1], [2, 2]])
    with pytest.raises(gn.InputError, match=r"Contacts attribute 'gap' has shape \(3,\) for 2 pairs"):
        gn.Contacts(3, [[0, 1], [1, 2]], attrs={"gap": [1.0, 2.0, 3.0]})
    with pytest.raises(gn.InputError, match="n_grains must be >= 0"):
        GrainGraph(-1, [])
    pk = gn.Packing([[0.0, 1.0], [2.0, 1.0]], 1.0)
    with pytest.raises(gn.InputError, match=r"wall_forces must have shape \(2, 2\), got \(2, 3\)"):
        gn.Contacts(2, [[0, 1]], packing=pk, wall_forces=np.zeros((2, 3)))
    wf = np.array([[0.0, -1.0], [0.5, -2.0]])
    K = gn.Contacts(2, [[0, 1]], packing=pk, wall_forces=wf)
    np.testing.assert_array_equal(K.wall_forces, wf)
    assert not K.wall_forces.flags.writeable
    assert gn.Contacts(2, [[0, 1]]).wall_forces is None


def test_union_contains_and_missing_pairs():
    a = GrainGraph(5, [[0, 1], [1, 2], [3, 4]])
    b = GrainGraph(5, [[2, 1], [0, 4]])
    assert missing_pairs(a, b).tolist() == [[0, 4]]
    assert missing_pairs(b, a).tolist() == [[0, 1], [3, 4]]
    assert missing_pairs(GrainGraph(5, []), b).tolist() == [[0, 4], [1, 2]]
    u = a.union(b)
    assert type(u) is GrainGraph and u.pairs.tolist() == [[0, 1], [0, 4], [1, 2], [3, 4]]
    assert u.contains(a) and u.contains(b) and not a.contains(b)
    with pytest.raises(gn.InputError, match="cannot join graphs on 5 and 4 grains"):
        a.union(GrainGraph(4, []))


@pytest.mark.parametrize("via", ["networkx", "igraph"])
def test_interop_round_trip_keeps_pairs_attributes_and_nodes(via):
    pk = gn.Packing([[0.0, 1.0], [2.0, 1.0], [1.0, 1.0 + 3 ** 0.5]], [1.0, 1.0, 1.0], ids=[30, 10, 20])
    K = gn.Contacts(3, [[2, 1], [0, 1], [0, 2]], attrs={"gap": [0.3, 0.1, 0.2],
                                                     "normal": [[0.0, 1.0], [1.0, 0.0], [0.5, 0.5]]},
                    packing=pk)
    g = getattr(K, f"to_{via}")()
    back = getattr(gn.Contacts, f"from_{via}")(g, packing=pk)
    assert back.pairs.tolist() == K.pairs.tolist() == [[0, 1], [0, 2], [1, 2]]
    np.testing.assert_array_equal(back.attrs["gap"], [0.1, 0.2, 0.3])
    np.testing.assert_array_equal(back.attrs["normal"], K.attrs["normal"])
    np.testing.assert_array_equal(K.attrs["normal"], [[1.0, 0.0], [0.5, 0.5], [-0.0, -1.0]])
    if via == "networkx":
        assert g.nodes[0]["id"] == 30 and g.nodes[2]["x1"] == pytest.approx(1 + 3 ** 0.5)
        assert g.edges[1, 2]["gap"] == 0.3
    else:
        assert g.vs["id"] == [30, 10, 20] and g.vcount() == 3
        assert g.es[g.get_eid(1, 2)]["gap"] == 0.3


def test_canonical_order_when_the_input_looks_sorted():
    # inputs whose naive keys increase but which are not in canonical order, and a repeat
    assert gn.Contacts(4, [[1, 2], [0, 3]]).pairs.tolist() == [[0, 3], [1, 2]]
    assert gn.Contacts(3, [[0, 2], [0, 1]]).pairs.tolist() == [[0, 1], [0, 2]]
    assert gn.Contacts(2, [[0, 1], [0, 1]]).pairs.tolist() == [[0, 1]]
    assert GrainGraph(0, []).n_grains == 0
    with pytest.raises(gn.InputError, match="Contacts pairs"):
        gn.Contacts(3, [[0, 5]])
    with pytest.raises(gn.InputError, match="wall_forces"):
        gn.Contacts(2, [[0, 1]], wall_forces=np.zeros((3, 2)))


def test_missing_pairs_between_graphs_on_different_numbers_of_grains():
    # keys must not collide: (0, 5) on 6 grains and (1, 2) on 3 grains
    big, small = GrainGraph(6, [[0, 5]]), GrainGraph(3, [[1, 2]])
    assert missing_pairs(big, small).tolist() == [[1, 2]]
    assert missing_pairs(small, big).tolist() == [[0, 5]]


def test_interop_keeps_the_packing_isolated_grains_and_empty_graphs():
    import networkx as nx

    pk = gn.Packing([[0.0, 1.0], [2.0, 1.0], [9.0, 1.0]], 1.0)
    K = gn.Contacts(3, [[0, 1]], packing=pk)
    g = K.to_igraph()
    assert g.vcount() == 3 and not g.is_directed()
    assert gn.Contacts.from_igraph(g, packing=pk).packing is pk
    assert gn.Contacts.from_networkx(K.to_networkx(), packing=pk).packing is pk
    assert K.union(K).packing is pk
    empty = gn.Contacts.from_networkx(nx.empty_graph(2))
    assert empty.n_grains == 2 and empty.n_pairs == 0 and empty.attrs == {}
    with pytest.raises(gn.InputError, match="relabel first"):
        gn.Contacts.from_networkx(nx.relabel_nodes(nx.path_graph(2), {0: "a", 1: "b"}))
