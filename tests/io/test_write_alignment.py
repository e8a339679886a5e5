"""Every writer row by row against the in-memory objects it writes.

Sorted columns and sums cannot see a column shifted by one row, so each row is
checked against the grain, contact or edge it stands for: ids in arbitrary
order, expected values from the transmission's edge arrays and the weights.
"""

import warnings

import numpy as np
import pandas as pd
import pytest

import granet as gn
from granet import io as gio
from builders import random_packing


@pytest.fixture(scope="module")
def solved():
    base = random_packing(150, seed=5)
    ids = 1000 + 7 * np.random.default_rng(5).permutation(base.n)  # arbitrary external ids
    pk = gn.Packing(base.centres, base.radii, ids=ids)
    with warnings.catch_warnings():  # loose random disks: deep overlaps, sinks, thick layers
        warnings.filterwarnings("ignore", r"\d+ pairs of grains overlap", gn.GranetWarning)
        warnings.filterwarnings("ignore", r"[0-9.]+% of the applied weight ends unsupported",
                                gn.GranetWarning)
        warnings.filterwarnings("ignore", "degenerate layering", gn.GranetWarning)
        K = gn.contacts(pk)
        T = gn.transmission(pk, K, rule="random", seed=5)
        res = gn.propagate(T)
        lay = gn.layers(gn.navigation_map(pk, contacts=K), T)
    return pk, K, T, res, lay


def edges_by_pair(T, res):
    """{(sender, supporter) internal index: (q, w_sender * q)} from the raw arrays."""
    w = res.weights
    return {(int(j), int(i)): (float(q), float(w[j] * q))
            for j, i, q in zip(T.senders, T.supporters, T.fractions)}


def check_contact_rows(table, pk, K, T, res):
    index = {int(v): k for k, v in enumerate(pk.ids)}
    edges = edges_by_pair(T, res)
    assert len(table) == K.n_pairs
    carrying = 0
    for row, (a, b) in zip(table.itertuples(index=False), K.pairs):
        assert (row.i, row.j) == (pk.ids[a], pk.ids[b])
        ia, ib = index[int(row.i)], index[int(row.j)]
        if (ia, ib) in edges or (ib, ia) in edges:
            s, t = (ia, ib) if (ia, ib) in edges else (ib, ia)
            q, f = edges[(s, t)]
            assert row.sender == pk.ids[s]
            assert row.q == pytest.approx(q, rel=1e-15)
            assert row.transmitted == pytest.approx(f, rel=1e-12)
            carrying += 1
        else:
            assert (row.sender, row.q, row.transmitted) == (-1, 0.0, 0.0)
    assert carrying == T.n_edges
    return carrying


def test_contact_results_rows_match_their_contacts(solved):
    pk, K, T, res, _ = solved
    table = gio.contact_results(K, T, res)
    check_contact_rows(table, pk, K, T, res)
    # K's own per-contact attributes stay on their rows
    for name, val in K.attrs.items():
        if np.ndim(val) == 1 and name != "row":
            np.testing.assert_array_equal(table[name].to_numpy(), np.asarray(val))


def test_transmission_table_rows_match_the_edges(solved):
    pk, _, T, res, _ = solved
    table = gio.transmission_table(T, res)
    w = res.weights
    for row, j, i, q in zip(table.itertuples(index=False), T.senders, T.supporters, T.fractions):
        assert (row.i, row.j) == (pk.ids[j], pk.ids[i])
        assert row.q == q
        assert row.transmitted == pytest.approx(w[j] * q, rel=1e-12)


def test_grain_results_rows_match_the_grains(solved):
    pk, _, _, res, lay = solved
    extra = np.arange(pk.n) * 0.5
    table = gio.grain_results(pk, res, lay, mark=extra)
    np.testing.assert_array_equal(table["id"], pk.ids)
    np.testing.assert_array_equal(table[["x", "y"]].to_numpy(), pk.centres)
    np.testing.assert_array_equal(table["r"], pk.radii)
    np.testing.assert_array_equal(table["w0"], pk.weights)
    np.testing.assert_array_equal(table["weight"], res.weights)
    np.testing.assert_array_equal(table["layer"], lay.layer)
    np.testing.assert_array_equal(table["element"], lay.element)
    np.testing.assert_array_equal(table["mark"], extra)
    # floor: a grain on the floor passes its whole weight there, every other grain none
    np.testing.assert_allclose(table["floor"], np.where(pk.on_floor, res.weights, 0.0), rtol=1e-12)


def read_back(path):
    return pd.read_parquet(path) if path.suffix == ".parquet" else \
        pd.read_csv(path, sep="\t" if path.suffix == ".tsv" else ",", comment="#")  # granet's header lines


@pytest.mark.parametrize("ext", [".csv", ".tsv", ".parquet"])
def test_written_files_keep_every_row_in_place(tmp_path, solved, ext):
    pk, K, T, res, lay = solved
    contacts = gio.write_contacts(tmp_path / f"c{ext}", K, T, res)
    grains = gio.write_grains(tmp_path / f"g{ext}", pk, res, lay)
    edges = gio.transmission_table(T, res)
    gio.write_table(tmp_path / f"e{ext}", edges)
    back_c = read_back(tmp_path / f"c{ext}")
    check_contact_rows(back_c, pk, K, T, res)
    pd.testing.assert_frame_equal(back_c, contacts, check_dtype=False)
    pd.testing.assert_frame_equal(read_back(tmp_path / f"g{ext}"), grains, check_dtype=False)
    pd.testing.assert_frame_equal(read_back(tmp_path / f"e{ext}"), edges, check_dtype=False)


def test_graphml_keeps_each_edge_with_its_attributes(tmp_path, solved):
    pk, _, T, res, _ = solved
    grains, _ = gio.to_tables(pk)
    path = tmp_path / "t.graphml"
    gio.write_graphml(path, grains, gio.transmission_table(T, res), directed=True)
    back = gio.read_contacts(path)
    edges = edges_by_pair(T, res)
    index = {int(v): k for k, v in enumerate(pk.ids)}
    assert len(back) == T.n_edges
    for row in back.itertuples(index=False):
        q, f = edges[(index[int(row.i)], index[int(row.j)])]
        assert row.q == q and row.transmitted == pytest.approx(f, rel=1e-12)
    nodes = gio.read_grains(path).set_index("id").loc[pk.ids]
    np.testing.assert_array_equal(nodes[["x", "y"]].to_numpy(), pk.centres)


@pytest.mark.filterwarnings(r"ignore:\d+ pairs of grains overlap:granet.GranetWarning")
def test_to_tables_round_trip_keeps_grains_and_pairs_in_place(solved):
    pk, K, _, _, _ = solved
    grains, contacts = gio.to_tables(pk, K)
    np.testing.assert_array_equal(contacts[["i", "j"]].to_numpy(), np.asarray(pk.ids)[K.pairs])
    pk2, K2, _ = gio.from_tables(grains, contacts)
    index2 = {int(v): k for k, v in enumerate(pk2.ids)}
    for k, gid in enumerate(pk.ids):
        k2 = index2[int(gid)]
        np.testing.assert_array_equal(pk2.centres[k2], pk.centres[k])
        assert pk2.radii[k2] == pk.radii[k]
    pairs2 = {(int(pk2.ids[a]), int(pk2.ids[b])) for a, b in K2.pairs}
    pairs = {(int(pk.ids[a]), int(pk.ids[b])) for a, b in K.pairs}
    assert {tuple(sorted(p)) for p in pairs2} == {tuple(sorted(p)) for p in pairs}
