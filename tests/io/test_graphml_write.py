"""GraphML (safe parsing, round trips) and the atomic result writers."""

import os
import warnings

import numpy as np
import pandas as pd
import pytest

import granet as gn
from granet.io import (contact_results, grain_results, read_contacts, read_grains, read_graphml,
                       to_tables, write_contacts, write_grains, write_graphml, write_table)


@pytest.fixture
def pile():
    rng = np.random.default_rng(7)
    pk = gn.Packing(rng.random((60, 2)) * [10, 6], rng.uniform(0.4, 0.6, 60), ids=np.arange(60) * 3 + 1)
    with warnings.catch_warnings():  # random disks overlap deeply: the contacts say so
        warnings.filterwarnings("ignore", r"\d+ pairs of grains overlap", gn.GranetWarning)
        K = gn.contacts(pk, atol=0.3)
    return pk, K


@pytest.mark.filterwarnings(r"ignore:\d+ pairs of grains overlap:granet.GranetWarning")
def test_graphml_round_trip_keeps_node_and_edge_attributes(tmp_path, pile):
    pk, K = pile
    grains, contacts = to_tables(pk, K)
    grains["colour"] = np.where(pk.on_floor, "red", "blue")
    contacts["wall"] = ""
    write_graphml(tmp_path / "k.graphml", grains, contacts)
    g2 = read_grains(tmp_path / "k.graphml")
    c2 = read_contacts(tmp_path / "k.graphml")
    pd.testing.assert_frame_equal(g2, grains)
    pd.testing.assert_frame_equal(c2, contacts)
    g = read_graphml(tmp_path / "k.graphml")
    assert g.number_of_nodes() == pk.n and g.number_of_edges() == K.n_pairs
    assert g.nodes[1]["colour"] in ("red", "blue")
    # core objects convert directly
    write_graphml(tmp_path / "k2.graphml", pk, K)
    pk3, K3, _ = gn.io.from_tables(read_grains(tmp_path / "k2.graphml"), read_contacts(tmp_path / "k2.graphml"))
    np.testing.assert_array_equal(K3.pairs, K.pairs)


BOMB = """<?xml version="1.0"?>
<!DOCTYPE lolz [
 <!ENTITY lol "lol">
 <!ENTITY lol1 "&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;">
 <!ENTITY lol2 "&lol1;&lol1;&lol1;&lol1;&lol1;&lol1;&lol1;&lol1;&lol1;&lol1;">
 <!ENTITY lol3 "&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;">
 <!ENTITY lol4 "&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;">
 <!ENTITY lol5 "&lol4;&lol4;&lol4;&lol4;&lol4;&lol4;&lol4;&lol4;&lol4;&lol4;">
 <!ENTITY lol6 "&lol5;&lol5;&lol5;&lol5;&lol5;&lol5;&lol5;&lol5;&lol5;&lol5;">
 <!ENTITY lol7 "&lol6;&lol6;&lol6;&lol6;&lol6;&lol6;&lol6;&lol6;&lol6;&lol6;">
 <!ENTITY lol8 "&lol7;&lol7;&lol7;&lol7;&lol7;&lol7;&lol7;&lol7;&lol7;&lol7;">
 <!ENTITY lol9 "&lol8;&lol8;&lol8;&lol8;&lol8;&lol8;&lol8;&lol8;&lol8;&lol8;">
]>
<graphml xmlns="http://graphml.graphdrawing.org/xmlns">
 <key id="d0" for="node" attr.name="label" attr.type="string"/>
 <graph edgedefault="undirected"><node id="1"><data key="d0">&lol9;</data></node></graph>
</graphml>
"""

EXTERNAL = """<?xml version="1.0"?>
<!DOCTYPE g [<!ENTITY xxe SYSTEM "file:///etc/passwd">]>
<graphml xmlns="http://graphml.graphdrawing.org/xmlns"><graph><node id="&xxe;"/></graph></graphml>
"""


@pytest.mark.parametrize("text, message", [
    (BOMB, "refused unsafe XML"),
    (EXTERNAL, "refused unsafe XML"),
    ("<graphml><graph><node id='1'></graph></graphml>", r"line 1: not well-formed"),
    ("<?xml version='1.0'?><root/>", "no <graph> element"),
])
def test_unsafe_or_invalid_graphml_is_refused(tmp_path, text, message):
    p = tmp_path / "bad.graphml"
    p.write_text(text)
    with pytest.raises(gn.FormatError, match=message):
        read_graphml(p)
    with pytest.raises(gn.FormatError, match=message):
        read_grains(p)


def test_graphml_size_bound(tmp_path, pile):
    pk, K = pile
    write_graphml(tmp_path / "k.graphml", pk, K)
    with pytest.raises(gn.FormatError, match="max_bytes=1000"):
        read_graphml(tmp_path / "k.graphml", max_bytes=1000)


@pytest.mark.filterwarnings("ignore:[0-9.]+% of the applied weight ends unsupported:granet.GranetWarning")
def test_results_tables_and_round_trip(tmp_path, pile):
    pk, K = pile
    T = gn.transmission(pk, K)
    res = gn.propagate(T)
    chain = res.weights > np.median(res.weights)
    g = grain_results(pk, res, chain=chain)
    assert g.columns.tolist() == ["id", "x", "y", "r", "w0", "on_floor", "weight", "floor",
                                  "unsupported", "chain"]
    c = contact_results(K, T, res)
    # every transmitted force appears once, at its contact, with its sender
    assert np.isclose(c["transmitted"].sum(), res.forces.sum())
    carried = c["sender"] >= 0
    assert int(carried.sum()) == T.n_edges
    src_ids = pk.ids[T.senders]
    assert sorted(c.loc[carried, "sender"]) == sorted(src_ids)
    np.testing.assert_allclose(np.sort(c.loc[carried, "q"]), np.sort(T.fractions))
    for ext in (".csv", ".parquet"):
        write_grains(tmp_path / ("g" + ext), pk, res, chain=chain)
        write_contacts(tmp_path / ("c" + ext), K, T, res)
        g2 = pd.read_parquet(tmp_path / ("g" + ext)) if ext == ".parquet" else pd.read_csv(tmp_path / ("g" + ext), comment="#")
        c2 = pd.read_parquet(tmp_path / ("c" + ext)) if ext == ".parquet" else pd.read_csv(tmp_path / ("c" + ext), comment="#")
        pd.testing.assert_frame_equal(g2, g)
        pd.testing.assert_frame_equal(c2, c)
        # and they read back through granet's own readers in normal form
        assert read_grains(tmp_path / ("g" + ext))["id"].tolist() == pk.ids.tolist()


def test_writes_are_atomic(tmp_path, monkeypatch):
    p = tmp_path / "t.csv"
    write_table(p, pd.DataFrame({"a": [1]}))
    before = p.read_text()

    def broken(self, target, *a, **k):  # a path or an open file, half written
        if hasattr(target, "write"):
            target.write("partial")
        else:
            open(target, "w").write("partial")
        raise RuntimeError("disk full")

    monkeypatch.setattr(pd.DataFrame, "to_csv", broken)
    with pytest.raises(RuntimeError, match="disk full"):
        write_table(p, pd.DataFrame({"a": [2]}))
    assert p.read_text() == before
    assert os.listdir(tmp_path) == ["t.csv"]  # no temporary file left behind
    with pytest.raises(gn.InputError, match="does not exist"):
        write_table(tmp_path / "nofolder" / "x.csv", pd.DataFrame({"a": [1]}))
    with pytest.raises(gn.InputError, match="cannot tell the format"):
        write_table(tmp_path / "x.xlsx", pd.DataFrame({"a": [1]}))


@pytest.mark.filterwarnings("ignore:[0-9.]+% of the applied weight ends unsupported:granet.GranetWarning")
def test_directed_transmission_network_round_trip(tmp_path, pile):
    pk, K = pile
    T = gn.transmission(pk, K)
    res = gn.propagate(T)
    nodes = grain_results(pk, res)
    edges = gn.io.transmission_table(T, res)
    write_graphml(tmp_path / "t.graphml", nodes, edges, directed=True)
    g = read_graphml(tmp_path / "t.graphml")
    assert g.is_directed() and g.number_of_edges() == T.n_edges
    pd.testing.assert_frame_equal(read_contacts(tmp_path / "t.graphml"), edges)
    T2 = gn.Transmission.from_networkx(
        __import__("networkx").relabel_nodes(g, {v: k for k, v in enumerate(pk.ids)}), packing=pk)
    np.testing.assert_allclose(T2.matrix.toarray(), T.matrix.toarray())


@pytest.mark.parametrize("fmt", ["csv", "lammps", "liggghts", "pegs", "rigidlibrary", "graphml"])
def test_binary_garbage_gives_a_format_error(tmp_path, fmt):
    p = tmp_path / "garbage.bin"
    p.write_bytes(np.random.default_rng(1).integers(0, 256, 3000, dtype=np.uint8).tobytes())
    with pytest.raises(gn.FormatError, match="garbage.bin"):
        (read_contacts if fmt == "liggghts" else read_grains)(p, format=fmt)


NODES = "".join(f'<node id="{i}"><data key="x">{x}</data><data key="y">1</data><data key="r">1</data></node>'
                for i, x in ((30, 0), (10, 2)))
KEYS = "".join(f'<key id="{c}" for="node" attr.name="{c}" attr.type="double"/>' for c in "xyr")


@pytest.mark.parametrize("edges, message", [
    ('<edge source="30" target="10"/><edge source="30" target="99"/>',
     r"edge 2 \('30' -> '99'\) has target node '99', which the graph does not declare"),
    ('<edge id="e7" source="77" target="10"/>',
     r"edge 1 id='e7' \('77' -> '10'\) has source node '77', which the graph does not declare"),
])
def test_an_edge_to_an_undeclared_node_names_the_edge_and_the_node(tmp_path, edges, message):
    p = tmp_path / "g.graphml"
    p.write_text("<?xml version='1.0'?><graphml xmlns=\"http://graphml.graphdrawing.org/xmlns\">" + KEYS +
                 '<graph edgedefault="undirected">' + NODES + edges + "</graph></graphml>")
    for reader in (read_grains, read_contacts, read_graphml):
        with pytest.raises(gn.FormatError, match="g.graphml': " + message):
            reader(p)


def test_a_node_without_a_coordinate_names_the_node(tmp_path):
    p = tmp_path / "g.graphml"
    p.write_text("<?xml version='1.0'?><graphml xmlns=\"http://graphml.graphdrawing.org/xmlns\">" + KEYS +
                 '<graph edgedefault="undirected">' + NODES +
                 '<node id="40"><data key="y">1</data><data key="r">1</data></node></graph></graphml>')
    with pytest.raises(gn.FormatError, match="g.graphml': node '40' has no 'x' value"):
        read_grains(p)
