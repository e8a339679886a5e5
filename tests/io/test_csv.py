"""CSV/TSV/whitespace/Parquet tables: round trips, column mapping and malformed files."""

import warnings

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, strategies as st

import granet as gn
from granet.io import read_contacts, read_grains, to_tables, write_table



def write(path, text):
    path.write_text(text)
    return path


@pytest.fixture
def tables():
    rng = np.random.default_rng(3)
    pk = gn.Packing(rng.random((40, 2)) * 8, rng.uniform(0.3, 0.6, 40), ids=np.arange(40) + 100)
    with warnings.catch_warnings():  # random disks overlap deeply: the contacts say so
        warnings.filterwarnings("ignore", r"\d+ pairs of grains overlap", gn.GranetWarning)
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


def test_ids_as_text_beside_a_float_id_are_read_exactly_or_refused_as_written(tmp_path):
    # "1.0" makes pandas read the column as float64, which cannot hold 2**53 + 1 (or 64-bit limits)
    p = write(tmp_path / "g.csv", "id,x,y,r\n1.0,0,1,1\n9007199254740993,2,1,1\n-9223372036854775808,4,1,1\n")
    assert read_grains(p)["id"].tolist() == [1, 2 ** 53 + 1, -2 ** 63]
    write(p, "id,x,y,r\n30.0,0,1,1\n-9223372036854775809,2,1,1\n")
    with pytest.raises(gn.FormatError, match=r"g.csv' line 3: grain id \('id'\) -9223372036854775809 does not fit"):
        read_grains(p)
    write(p, "id,x,y,r\n30,0,1,1\n9007199254740993.0,2,1,1\n")
    with pytest.raises(gn.FormatError, match=r"line 3: grain id \('id'\) is too large to be an exact id: "
                                             r"'9007199254740993.0'"):
        read_grains(p)



@given(st.lists(st.tuples(st.integers(-2 ** 63, 2 ** 63 - 1), st.sampled_from(["", "+", "0", "00"]),
                          st.booleans()), min_size=1, max_size=30),
       st.one_of(st.none(), st.integers(2 ** 63, 2 ** 70), st.integers(-2 ** 70, -2 ** 63 - 1)))
def test_integer_text_is_exact_and_refuses_what_int64_cannot_hold(items, outside):
    """Against Python's own int(): ids in any spelling (sign, leading zeros, '.0' below 2**53)."""
    from granet.io._common import integer_text

    text, want = [], []
    for v, lead, dot in items:
        sign = "-" if v < 0 else ("+" if lead == "+" else "")
        body = ("" if lead == "+" else lead) + str(abs(v)) + (".0" if dot and abs(v) < 2 ** 53 else "")
        text.append(sign + body)
        want.append(v)
    if outside is not None:
        text.append(str(outside))
    values, bad, why = integer_text(pd.Series(text, dtype=object))
    if outside is None:
        assert (bad, why) == (-1, "") and values.tolist() == want
    else:
        assert (bad, why) == (len(text) - 1, "range")
