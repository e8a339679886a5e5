"""The granet program: every command on small inputs, files and columns, one-line errors."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import granet as gn
from granet.io._api import EXACT_FLOATS
from granet.cli import main


def crystal_csv(path, width=8, rows=6, r=1.0, tag=True):
    """Triangular stack of equal disks with periodic sides: row k from the top carries k·πr²."""
    i, j = np.meshgrid(np.arange(width), np.arange(rows), indexing="ij")
    x = (i + 0.5 * (j % 2)) * 2 * r
    y = r + j * r * np.sqrt(3)
    df = pd.DataFrame({"id": np.arange(100, 100 + width * rows), "x": x.ravel(), "y": y.ravel(),
                       "r": r})
    text = df.to_csv(index=False, float_format="%.17g")
    if tag:
        text = f"# granet periods: {2 * r * width!r}\n" + text
    Path(path).write_text(text)
    return j.ravel(), rows


def run(args, capsys):
    rc = main([str(a) for a in args])
    out, err = capsys.readouterr()
    return rc, out, err


def assert_one_line_error(rc, err):
    assert rc == 1
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("granet: error: "), err
    assert "Traceback" not in err


def test_analyze_crystal_gives_exact_weights(tmp_path, capsys):
    row, rows = crystal_csv(tmp_path / "c.csv")
    out = tmp_path / "rep"
    rc, _, err = run(["analyze", tmp_path / "c.csv", "--out", out, "-q"], capsys)
    assert rc == 0 and err == ""
    g = pd.read_csv(out / "grains.csv")
    assert list(g.columns[:6]) == ["id", "x", "y", "r", "w0", "on_floor"]
    # the CLI writes what the library computes on the same grains, row for row (the exact
    # crystal values themselves are checked once, in tests/report/test_report.py)
    pk, _, _ = gn.io.from_tables(gn.io.read_grains(tmp_path / "c.csv"))
    lib = gn.propagate(gn.transmission(pk, gn.contacts(pk)))
    np.testing.assert_allclose(g["weight"], lib.weights, rtol=1e-12)
    np.testing.assert_array_equal(g["id"], np.arange(100, 100 + row.size))
    np.testing.assert_array_equal(g["layer"], rows - 1 - row)
    e = pd.read_parquet(out / "transmissions.parquet")
    # each grain above the bottom row passes half its weight to each of its two supports
    np.testing.assert_allclose(e["fraction"], 0.5)
    ids = g.set_index("id")["weight"]
    np.testing.assert_allclose(e["force"], 0.5 * ids.loc[e["sender_id"]].to_numpy(), rtol=1e-12)
    lay = pd.read_csv(out / "layers.csv")
    np.testing.assert_allclose(lay["w_mean"], g[g.layer >= 0].groupby("layer")["weight"].mean(),
                               rtol=1e-12)
    assert {"report.html", "parameters.json", "fits.csv", "elements.parquet"} <= set(os.listdir(out))


def test_analyze_without_the_periods_is_open_and_box_restores_them(tmp_path, capsys):
    row, rows = crystal_csv(tmp_path / "c.csv", tag=False)
    rc, _, _ = run(["analyze", tmp_path / "c.csv", "--box", "16", "--out", tmp_path / "a", "-q",
                    "--n-boot", "0"], capsys)
    assert rc == 0
    g = pd.read_csv(tmp_path / "a" / "grains.csv")
    np.testing.assert_allclose(g["weight"], (rows - row) * np.pi, rtol=1e-12)
    rc, _, _ = run(["analyze", tmp_path / "c.csv", "--out", tmp_path / "b", "-q", "--n-boot", "0"],
                   capsys)
    g = pd.read_csv(tmp_path / "b" / "grains.csv")
    assert rc == 0 and not np.allclose(g["weight"], (rows - row) * np.pi)  # open sides differ
    assert g["floor"].sum() == pytest.approx(row.size * np.pi, rel=1e-12)


def test_generate_then_analyze_deposition(tmp_path, capsys):
    f = tmp_path / "dep.csv"
    rc, _, err = run(["generate", "deposition", "300", "--radii", "0.8,1.2", "--seed", "3",
                      "-o", f, "-q"], capsys)
    assert rc == 0 and err == ""
    g = pd.read_csv(f, comment="#", **EXACT_FLOATS)  # pandas < 3: exact parsing on request
    c = pd.read_csv(tmp_path / "dep_contacts.csv")
    assert list(g.columns) == ["id", "x", "y", "r", "mass", "on_floor"]
    assert {"i", "j"} <= set(c.columns) and len(g) == 300
    assert g["r"].between(0.8, 1.2).all()
    # each grain not on the floor rests on exactly 2 supports
    assert len(c) == 2 * int((~g["on_floor"]).sum())
    pk, K = gn.generate.deposition(300, radii=(0.8, 1.2), seed=3)
    np.testing.assert_array_equal(g[["x", "y"]].to_numpy(), pk.centres)
    rc, _, _ = run(["analyze", f, tmp_path / "dep_contacts.csv", "-o", tmp_path / "r", "-q",
                    "--n-boot", "0", "--tables", "csv", "--no-fragility"], capsys)
    assert rc == 0
    files = set(os.listdir(tmp_path / "r"))
    assert "grains.csv" in files and not any(x.endswith(".parquet") for x in files)
    assert "fragility.csv" not in files and "chains.csv" in files
    res = pd.read_csv(tmp_path / "r" / "grains.csv")
    assert res["floor"].sum() == pytest.approx((np.pi * g["r"] ** 2).sum(), rel=1e-12)
    rc, out, _ = run(["info", f], capsys)
    assert rc == 0 and "grains: 300 in 2D" in out and "periods:" in out


def test_generate_qmodel_keeps_the_fractions(tmp_path, capsys):
    f = tmp_path / "q.parquet"
    rc, _, _ = run(["generate", "qmodel", "12", "9", "--seed", "1", "-o", f, "-q"], capsys)
    assert rc == 0
    g = pd.read_parquet(f)
    c = pd.read_parquet(tmp_path / "q_contacts.parquet")
    assert len(g) == 12 * 9 and len(c) == 12 * 8 * 2
    # rows of Q sum to one: the fractions of every sender add up to 1
    np.testing.assert_allclose(c.groupby("sender")["q"].sum(), 1.0, rtol=1e-12)
    _, T = gn.generate.qmodel(12, 9, seed=1)
    np.testing.assert_allclose(np.sort(c["q"]), np.sort(T.fractions))
    rc, _, _ = run(["analyze", f, tmp_path / "q_contacts.parquet", "--neighbours", "contacts",
                    "--rule", "random", "-o", tmp_path / "r", "-q", "--n-boot", "0"], capsys)
    assert rc == 0
    g = pd.read_csv(tmp_path / "r" / "grains.csv")
    # unit proper weights, periodic sides: <w> of row k from the top is k + 1 exactly
    np.testing.assert_allclose(g.groupby("y")["weight"].mean()[::-1], np.arange(1, 10), rtol=1e-12)


def test_generate_layered_graphml_and_analyze(tmp_path, capsys):
    f = tmp_path / "l.graphml"
    rc, _, _ = run(["generate", "layered", "2", "1", "4", "4", "--seed", "0", "-o", f, "-q"],
                   capsys)
    assert rc == 0
    rc, out, _ = run(["info", f], capsys)
    assert "grains: 60 in 2D" in out and "contacts: 56" in out        # 4 + 8 + 16 + 32
    rc, _, _ = run(["analyze", f, "--neighbours", "contacts", "-o", tmp_path / "r", "-q",
                    "--n-boot", "0"], capsys)
    assert rc == 0
    lay = pd.read_csv(tmp_path / "r" / "layers.csv")
    np.testing.assert_array_equal(lay["elements"], [4, 8, 16, 32])
    np.testing.assert_allclose(lay["n_plus_mean"], [2, 2, 2, 0])
    np.testing.assert_allclose(lay["n_minus_mean"], [0, 1, 1, 1])
    np.testing.assert_allclose(lay["c"], [1, 2, 4, 8])


def test_convert_round_trips(tmp_path, capsys):
    run(["generate", "deposition", "120", "--seed", "2", "-o", tmp_path / "d.csv", "-q"], capsys)
    rc, _, _ = run(["convert", tmp_path / "d.csv", tmp_path / "d_contacts.csv", "-o",
                    tmp_path / "d.graphml", "-q"], capsys)
    assert rc == 0
    g1 = gn.io.read_grains(tmp_path / "d.csv")
    g2 = gn.io.read_grains(tmp_path / "d.graphml")
    np.testing.assert_allclose(g2[["x", "y", "r"]].to_numpy(float), g1[["x", "y", "r"]].to_numpy())
    assert g2.attrs["periods"] == pytest.approx(
        [float(open(tmp_path / "d.csv").readline().split(":")[1])])
    rc, _, _ = run(["convert", tmp_path / "d.graphml", "-o", tmp_path / "e.parquet", "-q"], capsys)
    assert rc == 0
    c1 = pd.read_csv(tmp_path / "d_contacts.csv")
    c3 = pd.read_parquet(tmp_path / "e_contacts.parquet")
    assert sorted(map(tuple, c3[["i", "j"]].to_numpy().tolist())) == \
        sorted(map(tuple, c1[["i", "j"]].to_numpy().tolist()))


def test_info_on_a_lammps_dump(capsys):
    dumps = sorted(Path(__file__).parents[1].joinpath("data", "lammps").glob("*"))
    dump = next((p for p in dumps if p.is_file() and p.read_bytes()[:14] == b"ITEM: TIMESTEP"), None)
    if dump is None:
        pytest.skip("no LAMMPS dump in tests/data/lammps")
    rc, out, _ = run(["info", dump], capsys)
    assert rc == 0 and "format: lammps" in out and "frames:" in out


@pytest.mark.parametrize("args,needle", [
    (["analyze", "nothere.csv"], "no such file"),
    (["analyze", "BAD", "--rule", "bogus"], "unknown rule"),
    (["analyze", "BAD", "--load", "point"], "load"),
    (["analyze", "BROKEN"], "line 3"),
    (["analyze", "BAD", "--box", "-3"], "--box"),
    (["analyze", "BAD", "--rule", "measured"], "forces"),
    (["analyze", "BAD", "BAD", "BAD"], "one grains file"),
    (["info", "nothere.csv"], "no such file"),
    (["convert", "BAD", "-o", "x.xlsx"], "cannot tell the format"),
    (["convert", "BAD", "-o", "nodir/x.csv"], "does not exist"),
    (["analyze", "BAD", "-o", "nodir/out"], "does not exist"),
    (["generate", "deposition", "10", "--radii", "a,b", "-o", "g.csv"], "--radii"),
    (["generate", "qmodel", "3", "3", "--supports", "7", "-o", "g.csv"], "supports"),
    (["generate", "deposition", "10", "-o", "g.txt2"], "cannot tell"),
])
def test_bad_input_is_one_line_and_leaves_nothing(tmp_path, capsys, monkeypatch, args, needle):
    monkeypatch.chdir(tmp_path)
    crystal_csv(tmp_path / "BAD")
    (tmp_path / "BROKEN").write_text("id,x,y,r\n1,0,1,1\n2,0,zz,1\n")
    before = set(os.listdir(tmp_path))
    extra = ["--out", "out"] if args[0] == "analyze" and "-o" not in args else []
    rc, out, err = run(args + extra, capsys)
    assert_one_line_error(rc, err)
    assert needle in err
    assert set(os.listdir(tmp_path)) == before            # no report folder, no temporary files


def test_a_failing_analysis_leaves_the_previous_report(tmp_path, capsys):
    crystal_csv(tmp_path / "c.csv")
    out = tmp_path / "rep"
    assert run(["analyze", tmp_path / "c.csv", "-o", out, "-q"], capsys)[0] == 0
    before = {f: (out / f).read_bytes() for f in os.listdir(out)}
    (tmp_path / "bad.csv").write_text("id,x,y,r\n1,0,1,-1\n")
    rc, _, err = run(["analyze", tmp_path / "bad.csv", "-o", out, "-q"], capsys)
    assert_one_line_error(rc, err)
    assert {f: (out / f).read_bytes() for f in os.listdir(out)} == before
    assert sorted(os.listdir(tmp_path)) == ["bad.csv", "c.csv", "rep"]


def test_usage_errors_exit_2(capsys):
    with pytest.raises(SystemExit) as e:
        main(["analyze", "--format", "xls"])
    assert e.value.code == 2
    assert main([]) == 2


@pytest.mark.parametrize("cmd", [[], ["analyze"], ["generate"], ["generate", "deposition"],
                                 ["generate", "qmodel"], ["generate", "layered"], ["convert"],
                                 ["info"], ["ensemble"]])
def test_every_command_has_help(cmd, capsys):
    if cmd == ["ensemble"]:
        pytest.importorskip("dask")
    with pytest.raises(SystemExit) as e:
        main(cmd + ["--help"])
    assert e.value.code == 0
    assert "usage: granet" in capsys.readouterr().out


def test_quiet_is_silent_and_progress_goes_to_stderr(tmp_path, capsys):
    crystal_csv(tmp_path / "c.csv")
    rc, out, err = run(["analyze", tmp_path / "c.csv", "-o", tmp_path / "a", "--n-boot", "0",
                        "--progress", "on"], capsys)
    assert rc == 0 and out == "" and "report in" in err and "granet analyze" in err  # tqdm bar
    rc, out, err = run(["generate", "deposition", "50", "-o", tmp_path / "d.csv", "-q"], capsys)
    assert rc == 0 and out == "" and err == ""


def test_console_script_in_a_subprocess(tmp_path):
    """The installed program (python -m granet.cli is the same entry point)."""
    crystal_csv(tmp_path / "c.csv")
    exe = Path(sys.executable).with_name("granet")
    cmd = [str(exe)] if exe.is_file() else [sys.executable, "-m", "granet.cli"]
    r = subprocess.run(cmd + ["analyze", str(tmp_path / "c.csv"), "-o", str(tmp_path / "o"), "-q",
                              "--n-boot", "0"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "o" / "report.html").is_file()
    r = subprocess.run(cmd + ["info", str(tmp_path / "missing.csv")], capture_output=True,
                       text=True, timeout=300)
    assert r.returncode == 1 and r.stderr.strip().count("\n") == 0
    assert r.stderr.startswith("granet: error:")


def test_an_internal_failure_is_one_line_unless_debugging(tmp_path, capsys, monkeypatch):
    from granet.cli import _commands

    def broken(args):
        raise ZeroDivisionError("division by zero deep inside")

    crystal_csv(tmp_path / "c.csv")
    monkeypatch.setattr(_commands, "info", broken)
    rc, _, err = run(["info", tmp_path / "c.csv"], capsys)
    assert rc == 1 and err.count("\n") == 1
    assert err.startswith("granet: internal error: ZeroDivisionError: division by zero")
    monkeypatch.setenv("GRANET_DEBUG", "1")
    with pytest.raises(ZeroDivisionError):
        main(["info", str(tmp_path / "c.csv")])


REALDATA = Path(__file__).resolve().parents[3] / "shared" / "realdata"


@pytest.mark.realdata
@pytest.mark.parametrize("folder,files", [
    ("photoelastic-square-2025", ["particle_positions.txt", "Adjacency_list.txt"]),
    ("henkes-2d-frictional-shear-sim", ["PosVel5000.dat", "Contact5000.dat"]),
])
def test_analyze_measured_data(tmp_path, capsys, folder, files):
    paths = [REALDATA / folder / f for f in files]
    if not all(p.is_file() for p in paths):
        pytest.skip(f"{folder} is not in {REALDATA}")
    rc, _, err = run(["analyze", *paths, "-o", tmp_path / "r", "-q", "--n-boot", "0"], capsys)
    assert rc == 0, err
    meta = json.loads((tmp_path / "r" / "parameters.json").read_text())
    assert meta["parameters"]["rule"] == "measured"          # the contacts carry forces
    g = pd.read_parquet(tmp_path / "r" / "grains.parquet")
    total = g["w0"].sum()
    assert g["floor"].sum() + g["unsupported"].sum() == pytest.approx(total, rel=1e-12)
    assert meta["summary"]["total_weight"] == pytest.approx(total, rel=1e-12)


@pytest.mark.parametrize("extra", [[], ["--demo"]])
def test_main_job_on_the_default_dataset(tmp_path, capsys, extra):
    """The README's command: no input (or --demo) analyses granet's default dataset."""
    out = tmp_path / "granet-demo"
    rc, _, err = run(["analyze", *extra, "--out", out, "-q", "--n-boot", "10"], capsys)
    assert rc == 0, err
    meta = json.loads((out / "parameters.json").read_text())
    name = gn.datasets.DEFAULT
    assert name in meta["parameters"]["source"]
    pk, K = gn.datasets.load(name)
    g = pd.read_parquet(out / "grains.parquet")
    assert len(g) == pk.n and meta["summary"]["contacts"] == K.n_pairs
    assert g["floor"].sum() == pytest.approx(pk.weights.sum(), rel=1e-12)
    html = (out / "report.html").read_text(encoding="utf-8")
    assert html.count('src="data:image/png;base64,') >= 8


def test_analyze_orientation_by_recorded_supports(tmp_path, capsys):
    # the default dataset is a generated deposition: its recorded supports leave no grain
    # under-supported, while orienting by height reports the few that rest on a higher support
    assert main(["analyze", "-q", "--no-fragility", "--orientation", "supports",
                 "-o", str(tmp_path / "s")]) == 0
    params = json.loads((tmp_path / "s" / "parameters.json").read_text())
    assert params["parameters"]["orientation"] == "supports"
    assert params["summary"]["undersupported"] == 0
    pk, K = gn.datasets.load()
    a = gn.report.analyze(pk, K, orientation="supports", fragility=False, n_boot=5)
    b = gn.report.analyze(pk, K, orientation="down", fragility=False, n_boot=5)
    assert a.summary["undersupported"] == 0 < b.summary["undersupported"]
