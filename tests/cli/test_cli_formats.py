"""The CLI reads PeGS matrices, VTK files and commented/multi-block tables into the same tables as
the Python API (granet convert writes what it read; compared with read_grains/read_contacts)."""

import shutil
import warnings
from pathlib import Path

import pandas as pd
import pytest

import granet as gn
from granet.cli import main

DATA = Path(__file__).resolve().parents[1] / "data"
PEGS = DATA / "pegs" / "Step09_0001_solved_"
VTP = DATA / "vtk" / "tomography_contacts.vtp"
BLOCKS = "# two tables\n3 grains\n1 0.0 1.0 1.0\n2 2.0 1.0 1.0\n3 1.0 2.7320508 1.0\n2 contacts\n3 1 0.5\n3 2 1.5\n"
DEM = ("# DEM export\nN\t3\tL\t10.0\n" "id\tx\ty\tr\tvx\n" "1\t0.0\t1.0\t1.0\t0\n2\t2.0\t1.0\t1.0\t0\n"
       "3\t1.0\t2.7320508\t1.0\t0\n")


def api(path, contacts_path=None, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", gn.GranetWarning)
        g = gn.io.read_grains(path, **kw.get("grains", {}))
        c = gn.io.read_contacts(contacts_path or path, **kw.get("contacts", {}))
    return g, c


def converted(tmp_path, capsys, *args):
    out = tmp_path / "out.parquet"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", gn.GranetWarning)
        assert main(["convert", *map(str, args), "-o", str(out), "-q"]) == 0
    capsys.readouterr()
    c = tmp_path / "out_contacts.parquet"
    return pd.read_parquet(out), (pd.read_parquet(c) if c.exists() else None)


def same(a, b):
    pd.testing.assert_frame_equal(a.reset_index(drop=True), b.reset_index(drop=True), check_dtype=True)


@pytest.mark.parametrize("files", [
    [PEGS.with_name(PEGS.name + "NormWeightedAdjacencyMatrix.dlm")],
    [PEGS.with_name(PEGS.name + "ParticleData.dlm"), PEGS.with_name(PEGS.name + "TanWeightedAdjacencyMatrix.dlm")],
    [VTP],
])
def test_convert_gives_the_api_tables(tmp_path, capsys, files):
    g, c = converted(tmp_path, capsys, *files)
    g0, c0 = api(files[0], files[-1])
    same(g, g0)
    same(c, c0)


def test_text_options_on_the_command_line(tmp_path, capsys):
    net = tmp_path / "net.txt"
    net.write_text(BLOCKS)
    g, c = converted(tmp_path, capsys, net, "--blocks")
    g0, c0 = api(net, grains={"block": 0}, contacts={"block": 1})
    same(g, g0)
    same(c, c0)
    dem = tmp_path / "dem.txt"
    dem.write_text(DEM)
    g, _ = converted(tmp_path, capsys, dem, "--header", "3")
    same(g, gn.io.read_grains(dem, header=3))
    g, _ = converted(tmp_path, capsys, dem, "--skiprows", "2")
    same(g, gn.io.read_grains(dem, skiprows=2))


def test_analyze_a_multi_block_file(tmp_path, capsys):
    net = tmp_path / "net.txt"
    net.write_text(BLOCKS)
    rc = main(["analyze", str(net), "--blocks", "-q", "--no-fragility", "--n-boot", "2", "-o",
               str(tmp_path / "rep")])
    assert rc == 0 and (tmp_path / "rep" / "report.html").is_file()


def test_info_names_what_it_read_and_what_it_needs(tmp_path, capsys):
    assert main(["info", str(VTP)]) == 0
    out = capsys.readouterr().out
    assert "format: vtk" in out and "grains radius: Radius" in out and "contacts: 4" in out
    copy = tmp_path / "net.txt"
    copy.write_text(BLOCKS)
    assert main(["info", str(copy)]) == 1
    err = capsys.readouterr().err
    assert "looks like the row count of a block" in err
    shutil.copy(PEGS.with_name(PEGS.name + "BinaryAdjacencyMatrix.dlm"), tmp_path / "adjacency.csv")
    assert main(["info", str(tmp_path / "adjacency.csv")]) == 1
    assert "files={'norm': path}" in capsys.readouterr().err


def test_convert_to_vtp_for_paraview(tmp_path, capsys):
    pytest.importorskip("vtkmodules")
    norm = PEGS.with_name(PEGS.name + "NormWeightedAdjacencyMatrix.dlm")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", gn.GranetWarning)
        assert main(["convert", str(norm), "-o", str(tmp_path / "pk.vtp"), "-q"]) == 0
    g0, c0 = api(norm)
    same(gn.io.read_grains(tmp_path / "pk.vtp"), g0)
    back = gn.io.read_contacts(tmp_path / "pk.vtp")
    same(back, c0.drop(columns="wall")[back.columns])


def test_info_on_a_graphml_whose_grains_cannot_be_read_says_why(tmp_path, capsys):
    """It used to print only 'contacts: 0', hiding the grains error."""
    keys = "".join(f'<key id="{c}" for="node" attr.name="{c}" attr.type="double"/>' for c in "xyr")
    p = tmp_path / "g.graphml"
    p.write_text("<?xml version='1.0'?><graphml xmlns=\"http://graphml.graphdrawing.org/xmlns\">" + keys +
                 '<graph edgedefault="undirected"><node id="30"><data key="x">0</data><data key="y">1</data>'
                 '<data key="r">1</data></node><node id="10"><data key="y">1</data><data key="r">1</data></node>'
                 "</graph></graphml>")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", gn.GranetWarning)
        assert main(["info", str(p)]) == 0
    out = capsys.readouterr().out
    assert "grains: none read ('" in out and "node '10' has no 'x' value" in out
