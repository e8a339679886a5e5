"""granet analyze --frames on the LAMMPS-made shear fixture: tables against the raw dumps, the
ParaView collection read back with vtk, and the options that apply with and without --frames."""

import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from granet.cli import main

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "ensembles"))
from frames_helpers import SHEAR, lammps_raw, runs, shear_raw, transitions  # noqa: E402

G, C = str(SHEAR / "grains.dump.gz"), str(SHEAR / "contacts.dump.gz")


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("frames") / "run"
    args = ["analyze", G, C, "--frames", "1:26:4", "-o", str(out), "--scheduler", "serial", "-q"]
    try:
        import vtkmodules  # noqa: F401
        args.append("--vtk")
    except ImportError:
        pass
    assert main(args) == 0
    return out


def test_frames_csv_and_lifetimes_equal_the_raw_dumps(run):
    steps, grains, pairs = shear_raw()
    sel = steps[1:26:4]
    f = pd.read_csv(run / "frames.csv")
    assert list(f.columns[:6]) == ["frame", "grains", "contacts", "contacts_kept", "contacts_made",
                                   "contacts_broken"]
    assert list(f.iloc[:, [0, 2, 3, 4, 5]].itertuples(index=False, name=None)) == transitions(sel, pairs)
    assert f["grains"].tolist() == [grains[t] for t in sel]
    life = pd.read_csv(run / "contact_lifetimes.csv")
    assert sorted(life.iloc[:, :6].itertuples(index=False, name=None)) == runs(sel, pairs)
    assert "Frames in time" in (run / "report.html").read_text()


def test_the_pvd_lists_every_frame_and_each_vtp_reads_back(run):
    vtk = pytest.importorskip("vtkmodules.vtkIOXML")
    from vtkmodules.util.numpy_support import vtk_to_numpy

    steps, _, pairs = shear_raw()
    sel = steps[1:26:4]
    root = ET.parse(run / "frames.pvd").getroot()
    assert root.get("type") == "Collection"
    sets = root.find("Collection").findall("DataSet")
    assert [int(d.get("timestep")) for d in sets] == sel
    raw = {t: (rows, cols) for t, rows, cols in lammps_raw(SHEAR / "grains.dump.gz")}
    for d, t in zip(sets, sel):
        reader = vtk.vtkXMLPolyDataReader()
        reader.SetFileName(str(run / d.get("file")))
        reader.Update()
        poly = reader.GetOutput()
        rows, cols = raw[t]
        pd_, cd = poly.GetPointData(), poly.GetCellData()
        image_of = vtk_to_numpy(pd_.GetArray("granet_image_of"))   # -1: a grain, else its image
        n = int((image_of == -1).sum())
        assert n == len(rows) and (image_of[:n] == -1).all()
        ids = vtk_to_numpy(pd_.GetArray("id"))[:n]
        xyz = vtk_to_numpy(poly.GetPoints().GetData())[:n]
        want = {int(r[cols.index("id")]): (float(r[cols.index("x")]), float(r[cols.index("y")]))
                for r in rows}
        np.testing.assert_allclose(xyz[:, :2], [want[int(i)] for i in ids], rtol=0, atol=1e-9)
        assert pd_.GetArray("r") is not None and pd_.GetArray("chain") is not None
        grain = np.where(image_of == -1, np.arange(len(image_of)), image_of)
        conn = vtk_to_numpy(poly.GetLines().GetConnectivityArray()).reshape(-1, 2)
        seg = vtk_to_numpy(cd.GetArray("granet_segment"))   # 0 whole, 1 and 2 halves at a side
        got = [tuple(sorted((int(ids[grain[a]]), int(ids[grain[b]])))) for a, b in conn[seg != 2]]
        assert len(got) == len(pairs[t]) and set(got) == pairs[t]
        assert (seg == 1).sum() == (seg == 2).sum() > 0      # the box is periodic in x
        assert cd.GetArray("fn") is not None and cd.GetArray("chain") is not None
        assert cd.GetArray("force").GetNumberOfComponents() == 3


def test_a_multi_frame_file_without_frames_still_analyses_one_frame(tmp_path):
    out = tmp_path / "one"
    assert main(["analyze", G, C, "-o", str(out), "-q", "--no-fragility", "--n-boot", "0"]) == 0
    assert (out / "report.html").is_file() and not (out / "frames.csv").exists()
    last_t, rows, _ = lammps_raw(SHEAR / "grains.dump.gz")[-1]
    assert len(pd.read_csv(out / "grains.csv")) == len(rows)


@pytest.mark.parametrize("argv, message", [
    (["--workers", "2"], "--workers applies to a sequence: add --frames"),
    (["--scheduler", "serial", "--vtk"], "--scheduler, --vtk apply to a sequence"),
    (["--frames", "all", "--rule", "random"], "--rule applies to one frame"),
    (["--frames", "all", "--frame", "0"], "--frame applies to one frame"),
])
def test_options_for_one_frame_or_a_sequence_are_refused_in_the_other_mode(tmp_path, capsys,
                                                                            argv, message):
    assert main(["analyze", G, C, "-o", str(tmp_path / "x"), *argv]) == 1
    assert message in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


def test_a_bad_frame_selection_is_a_usage_error(tmp_path, capsys):
    with pytest.raises(SystemExit) as e:
        main(["analyze", G, C, "--frames", "1:x", "-o", str(tmp_path)])
    assert e.value.code == 2 and "expected all or A:B[:STEP]" in capsys.readouterr().err
