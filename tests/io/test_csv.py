"""CSV/TSV/whitespace/Parquet tables: round trips, column mapping and malformed files."""

import numpy as np
import pandas as pd
import pytest

import granet as gn
from granet.io import read_contacts, read_grains, to_tables, write_table



def write(path, text):
    path.write_text(text)
    return path


@pytest.fixture
def tables():
    rng = np.random.default_rng(3)
    pk = gn.Packing(rng.random((40, 2)) * 8, rng.uniform(0.3, 0.6, 40), ids=np.arange(40) + 100)
    K = gn.contacts(pk, atol=0.4)
    K = gn.Contacts(pk.n, K.pairs, attrs={"normal": K.attrs["normal"], "fn": rng.random(K.n_pairs),
                                          "ft": rng.normal(size=K.n_pairs)}, packing=pk)
    return to_tables(pk, K)


@pytest.mark.parametrize("ext", [".csv", ".tsv", ".parquet"])
def test_round_trip_is_identical(tmp_path, tables, ext):
    grains, contacts = tables
    write_table(tmp_path / ("g" + ext), grains)
    write_table(tmp_path / ("c" + ext), contacts)
    g2 = read_grains(tmp_path / ("g" + ext))
    c2 = read_contacts(tmp_path / ("c" + ext))
    pd.testing.assert_frame_equal(g2, grains, check_dtype=True)
    pd.testing.assert_frame_equal(c2, contacts, check_dtype=True)


def test_whitespace_headerless_and_one_based(tmp_path):
    p = write(tmp_path / "g.dat", "# comment line\n\n1 0.0 1.0 1.0\n2 2.0 1.0 1.0\n3 1.0 2.7320508 1.0\n")
    g = read_grains(p)
    assert g["id"].tolist() == [1, 2, 3] and g["r"].tolist() == [1.0] * 3
    c = read_contacts(write(tmp_path / "c.dat", "3 1 0.5\n3 2 0.5\n"))
    assert c.columns.tolist() == ["i", "j", "fn"]
    pk, K, f = gn.io.from_tables(g, c)
    assert K.pairs.tolist() == [[0, 2], [1, 2]]
    # no id column: ids are row numbers + id_base
    p2 = write(tmp_path / "xy.csv", "x;y;diameter\n0;1;2\n2;1;2\n")
    g2 = read_grains(p2, id_base=1)
    assert g2["id"].tolist() == [1, 2] and g2["r"].tolist() == [1.0, 1.0]


def test_column_mapping_by_name_and_position(tmp_path):
    p = write(tmp_path / "g.csv", "particle,rad,px,py,colour\n5,1,0,1,red\n6,1,2,1,blue\n")
    g = read_grains(p, columns={"id": "particle", "r": "rad", "x": "px", "y": 3})
    assert g.columns.tolist()[:4] == ["id", "r", "x", "y"] and g["colour"].tolist() == ["red", "blue"]
    p = write(tmp_path / "c.txt", "0\t1\t9.5\t0\t1\n")
    c = read_contacts(p, columns={"i": 0, "j": 1, "fn": 2, "nx": 3, "ny": 4})
    assert c.iloc[0].tolist() == [0, 1, 9.5, 0.0, 1.0]
    with pytest.raises(gn.FormatError, match="column 7"):
        read_contacts(p, columns={"i": 0, "j": 7})
    with pytest.raises(gn.InputError, match="unknown contacts column"):
        read_contacts(p, columns={"i": 0, "k": 1})


@pytest.mark.parametrize("text, message", [
    ("id,x,y,r\n1,0,1,1\n2,2,1\n", r"line 3: radius .*missing"),                 # truncated
    ("id,x,y,r\n1,0,1,1\n2,2,1,1,5\n", r"line 3: expected 4 fields, found 5"),   # wrong count
    ("id,x,y,r\n1,0,1,1\n2,abc,1,1\n", r"line 3: coordinate x .*'abc'"),         # non-numeric
    ("id,x,y,r\n1,0,1,1\n1,2,1,1\n", r"line 3: grain id 1 is duplicated \(first at line 2\)"),
    ("id,x,y,r\n1,0,1,1\n2,nan,1,1\n", r"line 3: coordinate x .*NaN"),
    ("id,x,y,r\n1,0,1,1\n2.5,2,1,1\n", r"line 3: grain id .*integer"),
    ("id,x,y,r\n1,0,1,-1\n", r"line 2: radius of grain 1 must be > 0"),
    ("id,x,y\n1,0,1\n", r"lacks column\(s\) \['r'\]"),
    ("1,2,3\n", r"headerless grains file with 3 columns"),
    ("", r"empty"),
])
def test_malformed_grains_name_file_line_and_problem(tmp_path, text, message):
    p = write(tmp_path / "bad.csv", text)
    with pytest.raises(gn.FormatError, match=message) as err:
        read_grains(p)
    assert "bad.csv" in str(err.value)


def test_contacts_to_unknown_ids_name_the_line(tmp_path):
    g = read_grains(write(tmp_path / "g.csv", "id,x,y,r\n1,0,1,1\n2,2,1,1\n"))
    c = read_contacts(write(tmp_path / "c.csv", "i,j,fn\n1,2,1.0\n2,7,1.0\n"))
    with pytest.raises(gn.FormatError, match=r"c.csv' line 3: contact refers to grain id 7"):
        gn.io.from_tables(g, c)
    c = read_contacts(write(tmp_path / "c2.csv", "i,j,fn\n1,2,1.0\n2,1,1.0\n"))
    with pytest.raises(gn.FormatError, match=r"line 3: contact between grains 2 and 1 is listed twice"):
        gn.io.from_tables(g, c)
    with pytest.raises(gn.FormatError, match=r"line 2: .*'x'"):
        read_contacts(write(tmp_path / "c3.csv", "i,j,fn\n1,2,x\n"))


def test_missing_and_corrupt_files(tmp_path):
    with pytest.raises(gn.FormatError, match="no such file"):
        read_grains(tmp_path / "none.csv")
    p = tmp_path / "bad.parquet"
    p.write_bytes(b"PAR1 this is not parquet")
    with pytest.raises(gn.FormatError, match="Parquet"):
        read_grains(p)


from hypothesis import given, settings, strategies as st  # noqa: E402

finite = st.floats(allow_nan=False, allow_infinity=False, width=64)


@settings(max_examples=30, deadline=None)
@given(st.lists(st.tuples(finite, finite, st.floats(1e-300, 1e300)), min_size=1, max_size=20),
       st.sampled_from([".csv", ".tsv", ".parquet"]))
def test_any_float_survives_a_round_trip(tmp_path_factory, rows, ext):
    x, y, r = map(list, zip(*rows))
    g = pd.DataFrame({"id": np.arange(len(rows), dtype=np.int64) * 7 - 3, "x": x, "y": y, "r": r})
    p = tmp_path_factory.mktemp("rt") / ("g" + ext)
    write_table(p, g)
    pd.testing.assert_frame_equal(read_grains(p), g)
