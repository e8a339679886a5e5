"""Writers keep the periodic box; format detection is public."""

import numpy as np
import pytest

import granet as gn
from granet import io as gio


@pytest.mark.parametrize("ext", [".csv", ".tsv", ".parquet"])
@pytest.mark.parametrize("box", [[12.5], [12.5, np.inf]])
def test_periodic_box_round_trips_through_grains_tables(tmp_path, ext, box):
    dim = len(box) + 1
    g = np.random.default_rng(1)
    pk = gn.Packing(g.random((20, dim)) * 10, 0.5, box=box)
    grains, _ = gio.to_tables(pk)
    path = tmp_path / f"grains{ext}"
    gio.write_table(path, grains)
    back = gio.read_grains(path)
    assert back.attrs["periods"] == [float(b) for b in box]
    pk2, _, _ = gio.from_tables(back)
    assert pk2.box.tolist() == pk.box.tolist()
    assert np.array_equal(pk2.centres, pk.centres)  # 17 digits: the same numbers


def test_open_packing_writes_no_periods(tmp_path):
    grains, _ = gio.to_tables(gn.Packing([[0.0, 1.0], [2.0, 1.0]], 1.0))
    gio.write_table(tmp_path / "g.csv", grains)
    assert "# granet periods" not in (tmp_path / "g.csv").read_text()  # only the metadata line
    assert "periods" not in gio.read_grains(tmp_path / "g.csv").attrs


def test_bad_periods_comment_names_the_file_and_line(tmp_path):
    path = tmp_path / "g.csv"
    path.write_text("# granet periods: ten\nid,x,y,r\n0,1,1,1\n")
    with pytest.raises(gn.FormatError, match=r"g\.csv' line 1: periods must be positive"):
        gio.read_grains(path)
    path.write_text("# granet periods: -3\nid,x,y,r\n0,1,1,1\n")
    with pytest.raises(gn.FormatError, match="positive"):
        gio.read_grains(path)


def test_detect_format(tmp_path):
    cases = {"a.graphml": "<graphml/>", "dump.x": "ITEM: TIMESTEP\n0\n", "posvel3.dat": "1 2\n",
             "particle_positions.txt": "1 2\n", "plain.txt": "x y r\n1 1 1\n"}
    want = {"a.graphml": "graphml", "dump.x": "lammps", "posvel3.dat": "rigidlibrary",
            "particle_positions.txt": "pegs", "plain.txt": "csv"}
    for name, text in cases.items():
        (tmp_path / name).write_text(text)
        assert gio.detect_format(tmp_path / name) == want[name], name
    with pytest.raises(gn.FormatError, match="no such file"):
        gio.detect_format(tmp_path / "missing.csv")
