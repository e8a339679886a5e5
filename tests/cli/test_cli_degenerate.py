"""Files without rows through ``granet info``, ``convert`` and ``analyze``: exit 0, complete output
that says the packing is empty (the reader's GranetWarning), never a partial folder."""

import warnings

import pandas as pd
import pytest

import granet as gn
from granet.cli import main

ZERO_ATOMS = ("ITEM: TIMESTEP\n40\nITEM: NUMBER OF ATOMS\n0\nITEM: BOX BOUNDS ff ff ff\n-10 10\n-10 10\n"
              "-0.5 0.5\nITEM: ATOMS id x y z radius\n")
INPUTS = {"grains.csv": "id,x,y,r\n", "grains.dump": ZERO_ATOMS}


def shown():
    """The warning filters of these runs: the reader's GranetWarning reaches the CLI, which shows it
    (what the tests read on stderr); any other GranetWarning, and every RuntimeWarning, is an error."""
    warnings.simplefilter("error", RuntimeWarning)  # none may reach the user
    warnings.filterwarnings("always", r"'.*'( timestep \d+)?: no grain rows \(0 grains\)", gn.GranetWarning)


def run(args, capsys):
    with warnings.catch_warnings():
        shown()
        rc = main([str(a) for a in args])
    out, err = capsys.readouterr()
    return rc, out, err


@pytest.fixture(params=sorted(INPUTS))
def empty(request, tmp_path):
    p = tmp_path / request.param
    p.write_text(INPUTS[request.param])
    return p


def test_info_says_the_file_has_no_grains(empty, capsys):
    rc, out, err = run(["info", empty], capsys)
    assert rc == 0
    assert "grains: 0 in 2D" in out
    assert f"{empty.name}'" in err and "no grain rows (0 grains)" in err and "Mean of empty" not in err


@pytest.mark.parametrize("ext", [".csv", ".parquet", ".graphml"])
def test_convert_writes_the_empty_table_and_says_so(empty, capsys, ext):
    out = empty.parent / ("out" + ext)
    rc, _, err = run(["convert", empty, "-o", out], capsys)
    assert rc == 0 and "no grain rows" in err and "0 grains ->" in err
    with pytest.warns(gn.GranetWarning, match="no grain rows"):
        back = gn.io.read_grains(out)
    assert len(back) == 0 and list(back.columns) == ["id", "x", "y", "r"]
    if ext == ".csv":
        assert pd.read_csv(out).columns.tolist() == ["id", "x", "y", "r"]


def test_analyze_writes_a_complete_report_saying_why_each_section_is_empty(empty, capsys):
    out = empty.parent / "report"
    with warnings.catch_warnings():
        shown()
        rc = main(["analyze", str(empty), "--n-boot", "0", "-o", str(out)])
    err = capsys.readouterr().err
    assert rc == 0 and "no grain rows (0 grains)" in err
    for f in ("report.html", "parameters.json", "grains.csv", "contacts.csv", "layers.parquet", "chains.csv",
              "fits.csv", "transmissions.csv"):
        assert (out / f).is_file(), f
    html = (out / "report.html").read_text(encoding="utf-8").lower()
    for section in ("fits", "chains", "fragility", "layers"):
        assert f"skipped ({section})" in html
    assert "no grains" in html
    assert not list(out.parent.glob(".report*"))  # no temporary folder left beside it


def test_analyze_of_an_empty_packing_lets_no_runtime_warning_through(tmp_path, capsys, monkeypatch):
    p = tmp_path / "grains.csv"
    p.write_text(INPUTS["grains.csv"])
    monkeypatch.setenv("GRANET_DEBUG", "1")  # the warning, made an error, propagates (not one line)
    rc, _, err = run(["analyze", p, "--n-boot", "0", "-o", tmp_path / "r"], capsys)
    assert rc == 0 and "Mean of empty slice" not in err
