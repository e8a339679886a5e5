"""Well-formed files that hold no rows: an empty, typed normal-form table and a GranetWarning naming
the file (a valid but degenerate packing), never an error and never a numpy RuntimeWarning."""

import warnings

import numpy as np
import pandas as pd
import pytest

import granet as gn
from granet.io import read_contacts, read_grains

BOX = "ITEM: BOX BOUNDS ff ff ff\n-10 10\n-10 10\n-0.5 0.5\n"
ATOMS0 = "ITEM: TIMESTEP\n40\nITEM: NUMBER OF ATOMS\n0\n" + BOX + "ITEM: ATOMS id x y z radius\n"
ENTRIES0 = ("ITEM: TIMESTEP\n40\nITEM: NUMBER OF ENTRIES\n0\n" + BOX +
            "ITEM: ENTRIES c_A[1] c_A[2] c_B[1] c_B[2] c_B[3]\n")
GRAPH0 = ("<?xml version='1.0' encoding='utf-8'?>\n<graphml xmlns=\"http://graphml.graphdrawing.org/xmlns\">"
          '<graph edgedefault="undirected"></graph></graphml>\n')


def _parquet(path, columns):
    pd.DataFrame({c: np.zeros(0, np.int64 if c in ("id", "i", "j") else float) for c in columns}).to_parquet(path)


GRAINS = {  # file name: writer
    "g.csv": lambda p: p.write_text("id,x,y,r\n"),
    "g.tsv": lambda p: p.write_text("id\tx\ty\tr\n"),
    "g3.csv": lambda p: p.write_text("# a comment\nid,x,y,z,r\n"),
    "g.parquet": lambda p: _parquet(p, ["id", "x", "y", "r"]),
    "g.dump": lambda p: p.write_text(ATOMS0),
    "g.graphml": lambda p: p.write_text(GRAPH0),
}
CONTACTS = {
    "c.csv": lambda p: p.write_text("i,j,fn\n"),
    "c.parquet": lambda p: _parquet(p, ["i", "j", "fn"]),
    "c.dump": lambda p: p.write_text(ENTRIES0),
}


def _read(reader, path):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        df = reader(path)
    assert not [w for w in caught if issubclass(w.category, RuntimeWarning)], caught
    ours = [str(w.message) for w in caught if issubclass(w.category, gn.GranetWarning)]
    return df, ours


@pytest.mark.parametrize("name", GRAINS)
def test_a_grains_file_without_rows_gives_an_empty_typed_table_and_a_warning(tmp_path, name):
    p = tmp_path / name
    GRAINS[name](p)
    g, ours = _read(read_grains, p)
    assert len(g) == 0 and list(g.columns[:3]) == ["id", "x", "y"] and "r" in g.columns
    assert g["id"].dtype == np.int64 and g["x"].dtype == np.float64 and g["r"].dtype == np.float64
    assert len(ours) == 1 and f"{name}'" in ours[0] and "no grain rows" in ours[0], ours
    if name.endswith(".dump"):
        assert "timestep 40" in ours[0]
    pk, K, forces = gn.io.from_tables(g)  # an empty packing, usable downstream
    assert pk.n == 0 and K.n_pairs == 0


@pytest.mark.parametrize("name", CONTACTS)
def test_a_contacts_file_without_rows_gives_an_empty_table_and_a_warning(tmp_path, name):
    p = tmp_path / name
    CONTACTS[name](p)
    c, ours = _read(read_contacts, p)
    assert len(c) == 0 and list(c.columns[:2]) == ["i", "j"]
    assert len(ours) == 1 and f"{name}'" in ours[0] and "no contact rows" in ours[0], ours
    grains = pd.DataFrame({"id": [4, 9], "x": [0.0, 2.0], "y": [1.0, 1.0], "r": 1.0})
    pk, K, forces = gn.io.from_tables(grains, c)
    assert pk.n == 2 and K.n_pairs == 0


def test_the_warning_blames_the_caller(tmp_path):
    from builders import blames_the_caller

    p = tmp_path / "g.csv"
    p.write_text("id,x,y,r\n")
    with pytest.warns(gn.GranetWarning) as rec:
        read_grains(p)
    assert blames_the_caller(rec[0])


def test_an_empty_file_is_still_an_error_and_rows_give_no_warning(tmp_path):
    p = tmp_path / "e.csv"
    p.write_text("")
    with pytest.raises(gn.FormatError, match="empty"):
        read_grains(p)
    p.write_text("id,x,y,r\n5,0,1,1\n")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert read_grains(p)["id"].tolist() == [5]
