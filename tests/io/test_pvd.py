"""write_pvd: a ParaView collection whose every .vtp reads back with the frame's points and lines."""

import xml.etree.ElementTree as ET

import numpy as np
import pandas as pd
import pytest

import granet as gn

vtk = pytest.importorskip("vtkmodules.vtkIOXML")
from vtkmodules.util.numpy_support import vtk_to_numpy  # noqa: E402


def _read(path):
    r = vtk.vtkXMLPolyDataReader()
    r.SetFileName(str(path))
    r.Update()
    return r.GetOutput()


def _frames(n_frames=4, seed=0):
    rng = np.random.default_rng(seed)
    pk, K = gn.generate.deposition(40, seed=seed)
    for t in range(n_frames):
        keep = rng.random(K.n_pairs) < 0.8
        perm = rng.permutation(pk.n)                      # rows in another order each frame
        ids = np.asarray(pk.ids)[perm] * 7 + 3
        q = gn.Packing(pk.centres[perm], pk.radii[perm], ids=ids)
        inv = np.argsort(perm)
        pairs = inv[np.asarray(K.pairs)[keep]]
        Kt = gn.Contacts(q.n, pairs, packing=q)
        forces = rng.random((Kt.n_pairs, 2))
        yield 500 * t, q, Kt, forces


def test_every_frame_is_listed_with_its_timestep_and_reads_back(tmp_path):
    frames = list(_frames())
    path = gn.io.write_pvd(tmp_path / "run.pvd", iter(frames))
    sets = ET.parse(path).getroot().find("Collection").findall("DataSet")
    assert [int(d.get("timestep")) for d in sets] == [f[0] for f in frames]
    for d, (label, pk, K, F) in zip(sets, frames):
        poly = _read(tmp_path / d.get("file"))
        ids = vtk_to_numpy(poly.GetPointData().GetArray("id"))
        assert sorted(ids.tolist()) == sorted(np.asarray(pk.ids).tolist())
        xyz = vtk_to_numpy(poly.GetPoints().GetData())
        row = {int(i): k for k, i in enumerate(pk.ids)}
        np.testing.assert_allclose(xyz[:, :2], pk.centres[[row[int(i)] for i in ids]], atol=1e-12)
        r = vtk_to_numpy(poly.GetPointData().GetArray("r"))
        np.testing.assert_allclose(r, pk.radii[[row[int(i)] for i in ids]])
        conn = vtk_to_numpy(poly.GetLines().GetConnectivityArray()).reshape(-1, 2)
        got = sorted(tuple(sorted((int(ids[a]), int(ids[b])))) for a, b in conn)
        want = sorted(tuple(sorted(map(int, np.asarray(pk.ids)[p]))) for p in K.pairs)
        assert got == want
        f = vtk_to_numpy(poly.GetCellData().GetArray("force"))
        assert f.shape == (K.n_pairs, 3)
        np.testing.assert_allclose(np.sort(np.linalg.norm(f, axis=1)),
                                   np.sort(np.linalg.norm(F, axis=1)))


def test_tables_with_results_and_labels_that_are_not_numbers(tmp_path):
    g = pd.DataFrame({"id": [4, 9], "x": [0.0, 2.0], "y": [1.0, 1.0], "r": 1.0, "chain": [0, -1]})
    c = pd.DataFrame({"i": [9], "j": [4], "fn": [2.5], "chain": [-1]})
    path = gn.io.write_pvd(tmp_path / "seq.pvd", [("a", g, c), ("b", g, c.iloc[:0])],
                           folder=tmp_path / "vtps")
    sets = ET.parse(path).getroot().find("Collection").findall("DataSet")
    assert [d.get("timestep") for d in sets] == ["0", "1"]
    assert [d.get("file") for d in sets] == ["vtps/frame=a.vtp", "vtps/frame=b.vtp"]
    a, b = _read(tmp_path / "vtps/frame=a.vtp"), _read(tmp_path / "vtps/frame=b.vtp")
    assert a.GetNumberOfLines() == 1 and b.GetNumberOfLines() == 0
    assert vtk_to_numpy(a.GetCellData().GetArray("fn")).tolist() == [2.5]
    assert vtk_to_numpy(a.GetPointData().GetArray("chain")).tolist() == [0, -1]


def test_bad_arguments_are_input_errors(tmp_path):
    g = pd.DataFrame({"id": [1], "x": [0.0], "y": [0.0], "r": 1.0})
    with pytest.raises(gn.InputError, match=r"should end in \.pvd"):
        gn.io.write_pvd(tmp_path / "x.vtp", [(0, g, None)])
    with pytest.raises(gn.InputError, match=r"label 0 is repeated"):
        gn.io.write_pvd(tmp_path / "x.pvd", [(0, g, None), (0, g, None)])
    with pytest.raises(gn.InputError, match=r"frame 0 must be"):
        gn.io.write_pvd(tmp_path / "x.pvd", [g])
    assert not (tmp_path / "x.pvd").exists()
