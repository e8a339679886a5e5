"""VTK XML (.vtp/.vtu) through the vtk package: a committed appended-encoded file, files written by
vtk itself in the test (raw appended + zlib, UnstructuredGrid), and granet's .vtp writer."""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import granet as gn
from granet.io import detect_format, read_contacts, read_grains, write_vtp

vtk = pytest.importorskip("vtkmodules.vtkIOXML", reason="the vtk extra is not installed")
from vtkmodules import vtkCommonCore as core, vtkCommonDataModel as dm  # noqa: E402
from vtkmodules.util import numpy_support as ns  # noqa: E402

FIXTURE = Path(__file__).resolve().parents[1] / "data" / "vtk" / "tomography_contacts.vtp"


def test_committed_appended_base64_zlib_polydata():
    head = FIXTURE.read_bytes()
    assert b'compressor="vtkZLibDataCompressor"' in head and b'<AppendedData encoding="base64"' in head
    assert detect_format(FIXTURE) == "vtk"
    g = read_grains(FIXTURE)
    assert g.columns.tolist() == ["id", "x", "y", "z", "r", "Label", "Volume"]
    assert g["id"].tolist() == [0, 1, 2, 3] and g["Label"].tolist() == [11, 12, 13, 14]
    np.testing.assert_allclose(g["z"], [1.0, 1.0, 1.0, 2.6329932])
    assert g.attrs["report"]["dim"] == 3 and g.attrs["report"]["radius"] == "Radius"
    c = read_contacts(FIXTURE)
    assert c[["i", "j"]].values.tolist() == [[3, 0], [3, 1], [3, 2], [0, 1]]
    np.testing.assert_allclose(c["ContactArea"], [0.1, 0.2, 0.3, 0.05])
    assert read_grains(FIXTURE, id_base=1)["id"].tolist() == [1, 2, 3, 4]
    with pytest.raises(gn.FormatError, match=r"no one-component point array 'size'.*'Radius'"):
        read_grains(FIXTURE, radius="size")
    # the tetrahedron's top grain rests on three: equal shares by symmetry
    pk, K, _ = gn.io.from_tables(g, c[["i", "j"]])
    T = gn.transmission(pk, K, rule="uniform")
    np.testing.assert_allclose(T.matrix.toarray()[3, :3], [1 / 3] * 3)


def unstructured(path, raw=True):
    """A .vtu with 3 grains (points with 'diameter' and 'id'), one vertex cell per grain and two
    line cells carrying a 'force' vector and 'fn', written by vtk with appended raw + zlib data."""
    ug = dm.vtkUnstructuredGrid()
    pts = core.vtkPoints()
    pts.SetData(ns.numpy_to_vtk(np.array([[0.0, 1.0, 0.0], [2.0, 1.0, 0.0], [1.0, 2.7320508, 0.0]]), deep=True))
    ug.SetPoints(pts)
    for k in range(3):
        ug.InsertNextCell(1, 1, [k])            # VTK_VERTEX
    ug.InsertNextCell(3, 2, [2, 0])             # VTK_LINE
    ug.InsertNextCell(3, 2, [2, 1])
    for name, v in (("id", np.array([10, 20, 30])), ("diameter", np.array([2.0, 2.0, 2.0]))):
        a = ns.numpy_to_vtk(v, deep=True)
        a.SetName(name)
        ug.GetPointData().AddArray(a)
    f = ns.numpy_to_vtk(np.array([[0, 0, 0], [0, 0, 0], [0, 0, 0], [-0.5, -0.866, 0], [1.5, -2.598, 0]], float),
                        deep=True)
    f.SetName("force")
    fn = ns.numpy_to_vtk(np.array([0, 0, 0, 1.0, 3.0]), deep=True)
    fn.SetName("fn")
    ug.GetCellData().AddArray(f)
    ug.GetCellData().AddArray(fn)
    w = vtk.vtkXMLUnstructuredGridWriter()
    w.SetFileName(str(path))
    w.SetInputData(ug)
    w.SetDataModeToAppended()
    w.SetEncodeAppendedData(not raw)
    w.SetCompressorTypeToZLib()
    assert w.Write() == 1
    return path


@pytest.mark.parametrize("raw", [True, False])
def test_unstructured_grid_written_by_vtk_reads_back(tmp_path, raw):
    p = unstructured(tmp_path / "grains.vtu", raw)
    g = read_grains(p)
    assert g[["id", "x", "y", "r"]].values.tolist() == [[10, 0.0, 1.0, 1.0], [20, 2.0, 1.0, 1.0],
                                                          [30, 1.0, 2.7320508, 1.0]]
    assert "z" not in g.columns and g.attrs["report"]["dim"] == 2   # every z is 0
    c = read_contacts(p)
    assert c.columns.tolist() == ["i", "j", "fx", "fy", "fn"]
    assert c[["i", "j"]].values.tolist() == [[30, 10], [30, 20]]
    np.testing.assert_allclose(c[["fx", "fy"]], [[-0.5, -0.866], [1.5, -2.598]])


def test_write_vtp_round_trip_and_wall_rows(tmp_path):
    g = pd.DataFrame({"id": [5, 7, 9], "x": [0.0, 2.0, 1.0], "y": [1.0, 1.0, 2.7320508], "r": 1.0,
                      "on_floor": [True, True, False], "load": [0.5, 0.25, 1.0]})
    c = pd.DataFrame({"i": [9, 9, 5], "j": [5, 7, -1], "fn": [1.0, 3.0, 2.0], "fx": [1.0, 2.0, 0.0],
                      "fy": [3.0, 4.0, 1.0], "wall": ["", "", "floor"]})
    p = write_vtp(tmp_path / "pk.vtp", g, c)
    assert b'<AppendedData encoding="base64"' in p.read_bytes()
    pd.testing.assert_frame_equal(read_grains(p), g.assign(r=1.0), check_like=False)
    back = read_contacts(p)
    # the wall row is no line; it comes back from the field data
    pd.testing.assert_frame_equal(back, c)  # in its column order
    with pytest.raises(gn.InputError, match="refers to grain 9 or 11"):
        write_vtp(tmp_path / "bad.vtp", g, c.assign(j=[11, 7, -1]))
    assert not (tmp_path / "bad.vtp").exists()


def test_results_and_transmission_edges_as_lines(tmp_path):
    pk = gn.Packing([[0.0, 1.0], [2.0, 1.0], [1.0, 2.7320508]], 1.0, ids=[1, 2, 3])
    K = gn.contacts(pk)
    T = gn.transmission(pk, K, rule="uniform")
    res = gn.propagate(T)
    grains = gn.io.grain_results(pk, res)
    edges = gn.io.transmission_table(T, res)
    p = write_vtp(tmp_path / "result.vtp", grains, edges)
    g2 = read_grains(p)
    e2 = read_contacts(p)
    np.testing.assert_allclose(g2["x"], grains["x"])
    assert e2[["i", "j"]].values.tolist() == edges[["i", "j"]].astype(int).values.tolist()
    np.testing.assert_allclose(e2["q"], [0.5, 0.5])


def test_corrupt_and_foreign_files(tmp_path):
    bad = tmp_path / "bad.vtp"
    bad.write_bytes(FIXTURE.read_bytes()[:1500])
    with pytest.raises(gn.FormatError, match="VTK could not read"):
        read_grains(bad)
    img = tmp_path / "image.vti"
    img.write_text('<?xml version="1.0"?>\n<VTKFile type="ImageData"></VTKFile>\n')
    assert detect_format(img) == "vtk"
    with pytest.raises(gn.FormatError, match="not a VTK XML PolyData"):
        read_grains(img)
