"""Text tables as DEM codes export them: comments, a parameter line, header line numbers, blocks."""

import numpy as np
import pandas as pd
import pytest

import granet as gn
from granet.io import read_contacts, read_grains

ROWS = "".join(f"{k}\t{2.0 * k}\t1.0\t1.0\t0\t0\t0\t1\t1\t1\t0\t0\t0\t0\t0\n" for k in (1, 2, 3))
DEM = ("# DEM export v2\n# units: SI\nN\t3\tL\t10.0\tphi\t0.8\tmu\t0.5\tg\t9.8\n"
       "id\tx\ty\tr\tvx\tvy\tw\tm\tI\ttype\tfx\tfy\tt\tp\tq\n" + ROWS)


def write(path, text):
    path.write_text(text)
    return path


def test_parameter_line_is_named_and_skipped_on_request(tmp_path):
    p = write(tmp_path / "dem.txt", DEM)
    with pytest.raises(gn.FormatError, match=r"line 4: expected 10 fields \(as the header on line 3\), "
                                             r"found 15 .*skiprows=.*header="):
        read_grains(p)
    a = read_grains(p, skiprows=3)
    b = read_grains(p, header=4)
    pd.testing.assert_frame_equal(a, b)
    assert a["x"].tolist() == [2.0, 4.0, 6.0] and a.attrs["line_offset"] == 5
    bad = write(tmp_path / "bad.txt", DEM.replace("2\t4.0\t1.0", "2\tfour\t1.0"))
    with pytest.raises(gn.FormatError, match=r"line 6: coordinate x .*'four'"):
        read_grains(bad, header=4)
    with pytest.raises(gn.InputError, match="not both"):
        read_grains(p, header=4, skiprows=3)


def test_comment_and_blank_lines_among_rows_keep_file_line_numbers(tmp_path):
    p = write(tmp_path / "c.txt", "i j fn\n1 2 0.5   # first\n\n# removed\n2 3 x\n")
    with pytest.raises(gn.FormatError, match=r"line 2: expected 3 fields .*found 5"):
        read_contacts(p)                   # by default a '#' inside a row is data
    with pytest.raises(gn.FormatError, match=r"c.txt' line 5: fn \('fn'\) is not a number: 'x'"):
        read_contacts(p, comment="#")      # asked for: trailing comments dropped too
    p = write(tmp_path / "c.txt", "i j fn\n1 2 0.5\n# removed\n\n2 3 1 5\n")
    with pytest.raises(gn.FormatError, match=r"line 5: expected 3 fields, found 4"):
        read_contacts(p)
    p = write(tmp_path / "c.txt", "% made by code X\ni j fn\n1 2 0.5 % trailing\n%\n2 3 1\n")
    c = read_contacts(p, comment="%")
    assert c[["i", "j"]].values.tolist() == [[1, 2], [2, 3]] and c["fn"].tolist() == [0.5, 1.0]


BLOCKS = ("# packing exported by a DEM code\n3 grains\nid x y r\n1 0.0 1.0 1.0\n2 2.0 1.0 1.0\n\n"
          "3 1.0 2.7320508 1.0\n2 contacts\n3 1 0.5\n3 2 1.5\n")


def test_two_blocks_nodes_then_edges(tmp_path):
    p = write(tmp_path / "net.txt", BLOCKS)
    g = read_grains(p, block=0)
    c = read_contacts(p, block=1)
    assert g["id"].tolist() == [1, 2, 3] and g["y"].tolist()[2] == 2.7320508
    assert c.values.tolist() == [[3, 1, 0.5], [3, 2, 1.5]]
    assert c.attrs["report"]["columns"].startswith("headerless 3-column contacts file")
    pk, K, forces = gn.io.from_tables(g, c)
    T = gn.transmission(pk, K, rule="measured", forces=forces)
    np.testing.assert_allclose(T.matrix.toarray()[2], [0.25, 0.75, 0.0], atol=1e-7)
    with pytest.raises(gn.InputError, match=r"has 2 block\(s\) \(count lines at \[2, 8\]\); there is no block 2"):
        read_grains(p, block=2)
    short = write(tmp_path / "short.txt", BLOCKS.replace("2 contacts", "3 contacts"))
    with pytest.raises(gn.FormatError, match=r"line 8: block 1 announces 3 rows, the file ends after 2"):
        read_contacts(short, block=1)
    nocount = write(tmp_path / "nocount.txt", BLOCKS.replace("3 grains\n", ""))
    with pytest.raises(gn.FormatError, match=r"line 2: expected the row count of block 0"):
        read_grains(nocount, block=0)


@pytest.mark.parametrize("text, message", [
    ("1,2,3\n", r"3 columns matches no documented layout \(4: id x y r; 5: id x y z r\)"),
    ("1,10,100,10,31.2\n2,30,100,10,0\n",
     r"radius of grain 2 must be > 0.*read by the documented layout id x y z r.*granet needs id, x, y\[, z\], r"),
])
def test_unlabelled_file_never_gets_a_silent_meaning(tmp_path, text, message):
    with pytest.raises(gn.FormatError, match=message):
        read_grains(write(tmp_path / "t.dlm", text))


def test_headerless_layout_is_reported(tmp_path):
    g = read_grains(write(tmp_path / "g.dat", "1 0 1 1\n2 2 1 1\n"))
    assert g.attrs["report"]["columns"] == "headerless 4-column grains file read by the documented layout id x y r"


def test_a_hash_inside_a_row_is_data_unless_comments_are_asked_for(tmp_path):
    p = write(tmp_path / "g.csv", "id,x,y,r,colour\n# a comment line\n1,0,1,1,#ff0000\n2,2,1,1,#00ff00\n")
    g = read_grains(p)
    assert g["colour"].tolist() == ["#ff0000", "#00ff00"] and g.index.tolist() == [1, 2]
    with pytest.raises(gn.FormatError, match=r"h.csv' line 4: grain id 1 is duplicated \(first at line 2\)"):
        read_grains(write(tmp_path / "h.csv", "id,x,y,r,colour\n1,0,1,1,a\n# x\n1,2,1,1,#00ff00\n"))
    q = write(tmp_path / "q.csv", 'id,x,y,r,label\n1,0,1,1,"a, b"\n2,2,1,1,c\n')
    assert read_grains(q)["label"].tolist() == ["a, b", "c"]      # quoted commas are one field
