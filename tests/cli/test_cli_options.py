"""The newcomer's CLI (issue 16): python -m granet, bundled datasets by name, --rule stored,
--down, --radii bidisperse, --progress, defaults in every --help, reasons for skipped sections."""

import argparse
import json
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

import granet as gn
from granet.cli import build_parser, main


def run(args, capsys):
    rc = main([str(a) for a in args])
    out, err = capsys.readouterr()
    return rc, out, err


def one_line_error(rc, err, text):
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert rc == 1 and len(lines) == 1 and lines[0].startswith("granet: error: "), err
    assert text in lines[0], err


def stack_csv(path, flip=False, width=6, rows=5):
    """Triangular stack of unit disks, periodic sides; ``flip``: image coordinates (y down)."""
    i, j = np.meshgrid(np.arange(width), np.arange(rows), indexing="ij")
    x = (i + 0.5 * (j % 2)) * 2.0
    y = 1.0 + j * np.sqrt(3)
    df = pd.DataFrame({"id": np.arange(7, 7 + width * rows)[::-1], "x": x.ravel(),
                       "y": (-y if flip else y).ravel(), "r": 1.0})
    path.write_text(f"# granet periods: {2.0 * width!r}\n" + df.to_csv(index=False, float_format="%.17g"))
    return j.ravel(), rows


def test_python_dash_m_granet_is_the_program(tmp_path):
    r = subprocess.run([sys.executable, "-m", "granet", "--version"], capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 0 and r.stdout.strip() == f"granet {gn.__version__}"
    r = subprocess.run([sys.executable, "-m", "granet", "info", str(tmp_path / "none.csv")],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 1 and r.stderr.startswith("granet: error:")


def _options(parser, path=()):
    """Every (command path, action) of the parser tree."""
    for a in parser._actions:
        if isinstance(a, argparse._SubParsersAction):
            for name, p in a.choices.items():
                yield from _options(p, path + (name,))
        else:
            yield path, a, parser


def test_every_option_has_help_and_shows_its_default():
    seen = 0
    for path, a, parser in _options(build_parser()):
        if isinstance(a, (argparse._HelpAction, argparse._VersionAction)):
            continue
        assert a.help, f"granet {' '.join(path)} {a.dest} has no help text"
        if a.option_strings and a.nargs != 0:  # options taking a value say their default
            text = parser._get_formatter()._get_help_string(a)
            assert "(default" in text, f"granet {' '.join(path)} {a.option_strings[0]}: {text!r}"
            seen += 1
    assert seen > 40


def test_generate_help_shows_defaults(capsys):
    with pytest.raises(SystemExit):
        main(["generate", "deposition", "--help"])
    out = capsys.readouterr().out
    assert "dimension D (default: 2)" in " ".join(out.split())
    assert "bidisperse:R_SMALL,R_LARGE" in out and "fresh entropy" in out


def test_datasets_lists_the_bundled_ones(capsys):
    rc, out, _ = run(["datasets"], capsys)
    assert rc == 0
    for name in gn.datasets.names():
        assert name in out
    rc, out, _ = run(["datasets", "qmodel-2d"], capsys)
    assert rc == 0 and "seed: 20024" in out and "granet analyze --demo qmodel-2d" in out
    one_line_error(*run(["datasets", "nope"], capsys)[::2], "no dataset 'nope'")


def test_demo_qmodel_uses_the_stored_fractions_and_fits(tmp_path, capsys):
    out = tmp_path / "q"
    rc, _, err = run(["analyze", "--demo", "qmodel-2d", "-o", out, "--n-boot", "0",
                      "--neighbours", "contacts"], capsys)
    assert rc == 0, err
    assert "rule: stored (auto: the contacts table stores the fractions q)" in err
    assert "contacts: 8064, stored with the dataset 'qmodel-2d'" in err
    assert "orientation: supports" in err
    meta = json.loads((out / "parameters.json").read_text())
    p = meta["parameters"]
    assert p["rule"] == "stored" and p["dataset"] == "qmodel-2d"
    assert p["dataset_seed"] == gn.datasets.info("qmodel-2d")["seed"] == 20024
    fits = pd.read_csv(out / "fits.csv")
    assert set(fits["law"]) == {"gamma", "exponential", "stable"}
    g = fits.set_index("law")
    assert 0.2 < g.loc["gamma", "var"] < 0.5       # q-model N = 2 at depth 64 (1/N at infinity)
    # unit proper weights, periodic rows: <w> of row k from the top is exactly k + 1
    grains = pd.read_parquet(out / "grains.parquet")
    row = np.round(grains["y"].max() - grains["y"]).astype(int)
    np.testing.assert_allclose(grains.groupby(row)["weight"].mean(), np.arange(1, 65), rtol=1e-12)
    assert meta["skipped"]["fragility"].startswith("the rule is 'stored'")
    html = (out / "report.html").read_text(encoding="utf-8")
    assert "the rule is &#x27;stored&#x27;" in html


def _generated_qmodel(tmp_path, capsys):
    path = tmp_path / "q.csv"
    assert run(["generate", "qmodel", "12", "9", "--seed", "5", "-o", path, "-q"], capsys)[0] == 0
    return path, tmp_path / "q_contacts.csv"


def test_rule_stored_on_files_with_ids_in_any_order(tmp_path, capsys):
    g, c = _generated_qmodel(tmp_path, capsys)
    grains = pd.read_csv(g, comment="#")
    contacts = pd.read_csv(c)
    # external ids in arbitrary order, not the row numbers
    rng = np.random.default_rng(0)
    new = rng.permutation(10 * len(grains))[: len(grains)] + 1000
    m = dict(zip(grains["id"], new))
    grains = grains.assign(id=grains["id"].map(m)).sample(frac=1.0, random_state=1)
    contacts = contacts.assign(i=contacts["i"].map(m), j=contacts["j"].map(m),
                               sender=contacts["sender"].map(m))
    periods = g.read_text().splitlines()[0]
    (tmp_path / "s.csv").write_text(periods + "\n" + grains.to_csv(index=False, float_format="%.17g"))
    contacts.to_csv(tmp_path / "s_contacts.csv", index=False, float_format="%.17g")
    out = tmp_path / "r"
    rc, _, err = run(["analyze", tmp_path / "s.csv", tmp_path / "s_contacts.csv", "--rule", "stored",
                      "-o", out, "--n-boot", "0", "--neighbours", "contacts"], capsys)
    assert rc == 0, err
    assert "rule: stored (chosen with --rule)" in err
    # the generator's own transmission, propagated through the API
    pk, T = gn.generate.qmodel(12, 9, seed=5)
    w = pd.Series(np.asarray(gn.propagate(T).weights), index=np.asarray(pk.ids)).rename(index=m)
    got = pd.read_parquet(out / "grains.parquet").set_index("id")["weight"]
    np.testing.assert_allclose(got.loc[w.index], w.to_numpy(), rtol=1e-12)
    # per-contact table: every pair of K with its sender, q and transmitted weight
    per = pd.read_csv(out / "contacts.csv")
    assert len(per) == len(contacts) and {"i", "j", "sender", "q", "transmitted"} <= set(per)
    edges = pd.read_csv(out / "transmissions.csv")
    assert per["transmitted"].sum() == pytest.approx(edges["force"].sum(), rel=1e-12)


def test_rule_choices_are_printed_and_checked(tmp_path, capsys):
    g, c = _generated_qmodel(tmp_path, capsys)
    rc, _, err = run(["analyze", g, c, "--rule", "uniform", "-o", tmp_path / "u", "--n-boot", "0",
                      "--no-fragility"], capsys)
    assert rc == 0 and "rule: uniform (chosen with --rule)" in err
    assert "orientation: supports (auto: the contacts table records which grain rests" in err
    assert "fragility: skipped, not requested" in err
    stack_csv(tmp_path / "s.csv")
    one_line_error(*run(["analyze", tmp_path / "s.csv", "--rule", "stored", "-o", tmp_path / "x"],
                        capsys)[::2], "--rule stored needs a contacts table with fractions")
    assert not (tmp_path / "x").exists()
    one_line_error(*run(["analyze", g, c, "--rule", "stored", "--orientation", "down", "-o",
                         tmp_path / "x"], capsys)[::2], "follows the stored senders")


def test_geometric_contacts_say_so_with_their_tolerance(tmp_path, capsys):
    stack_csv(tmp_path / "s.csv")
    rc, _, err = run(["analyze", tmp_path / "s.csv", "-o", tmp_path / "a", "--n-boot", "0",
                      "--contact-tol", "1e-3"], capsys)
    assert rc == 0, err
    assert "found geometrically (no contacts file): gap <= 0.001·(r_i + r_j)/2" in err
    assert "rule: uniform (auto: no forces or fractions in the input)" in err
    assert "orientation: down (auto: the higher grain" in err and "gravity down = (0, -1)" in err
    meta = json.loads((tmp_path / "a" / "parameters.json").read_text())
    assert meta["parameters"]["contacts"].startswith("found geometrically")


def test_down_for_image_coordinates_mirrors_exactly(tmp_path, capsys):
    row, rows = stack_csv(tmp_path / "up.csv")
    stack_csv(tmp_path / "img.csv", flip=True)
    outs = {}
    for name, extra in (("up", []), ("img", ["--down", "0,1"])):
        rc, _, err = run(["analyze", tmp_path / f"{name}.csv", "-o", tmp_path / name, "--n-boot", "0",
                          "--no-fragility", *extra], capsys)
        assert rc == 0, err
        outs[name] = pd.read_parquet(tmp_path / name / "grains.parquet").set_index("id")
    assert "gravity down = (0, 1)" in err
    a, b = outs["up"], outs["img"]
    np.testing.assert_allclose(b.loc[a.index, "weight"], a["weight"], rtol=1e-12)
    np.testing.assert_array_equal(b.loc[a.index, "layer"], a["layer"])
    assert a["floor"].sum() == pytest.approx(a["w0"].sum(), rel=1e-12)
    meta = json.loads((tmp_path / "img" / "parameters.json").read_text())
    assert meta["parameters"]["down"] == "0 1"


@pytest.mark.parametrize("down, text", [
    ("0,0", "is the zero vector"), ("0,0,1", "has 3 component(s) but"), ("x,1", "comma-separated"),
    ("0,nan", "finite"),
])
def test_bad_down_is_a_clear_error(tmp_path, capsys, down, text):
    stack_csv(tmp_path / "s.csv")
    one_line_error(*run(["analyze", tmp_path / "s.csv", f"--down={down}", "-o", tmp_path / "o"],
                        capsys)[::2], text)
    if down != "0,0,1":  # the same check on a bundled dataset (3D: 0,0,1 would be valid)
        one_line_error(*run(["analyze", "--demo", "deposition-3d", f"--down={down}", "-o",
                             tmp_path / "o"], capsys)[::2], text)


def test_down_on_a_dataset_of_the_wrong_dimension(tmp_path, capsys):
    one_line_error(*run(["analyze", "--demo", "deposition-3d", "--down", "0,1", "-o", tmp_path / "o"],
                        capsys)[::2], "has 2 component(s) but the packing is 3D")


def test_demo_by_name_records_the_datasets_seed(tmp_path, capsys):
    rc, _, err = run(["analyze", "--demo", "bidisperse-2d", "-o", tmp_path / "b", "--n-boot", "0",
                      "--no-fragility", "--neighbours", "contacts", "-q"], capsys)
    assert rc == 0 and err == ""
    p = json.loads((tmp_path / "b" / "parameters.json").read_text())["parameters"]
    assert p["dataset_seed"] == 20022 and "seed=20022" in p["dataset_command"]
    assert p["orientation"] == "supports"   # the dataset records each grain's supports
    one_line_error(*run(["analyze", "--demo", "nope", "-o", tmp_path / "n"], capsys)[::2],
                   "no dataset 'nope'")
    one_line_error(*run(["analyze", "--demo", "qmodel-2d", "x.csv", "-o", tmp_path / "n"],
                        capsys)[::2], "not both")


def test_generate_bidisperse_radii(tmp_path, capsys):
    path = tmp_path / "b.csv"
    rc, _, err = run(["generate", "deposition", "40", "--radii", "bidisperse:0.5,1,0.25",
                      "--seed", "2", "-o", path, "-q"], capsys)
    assert rc == 0, err
    r = pd.read_csv(path, comment="#")["r"].value_counts()
    assert r.to_dict() == {0.5: 30, 1.0: 10}
    rc, _, _ = run(["generate", "deposition", "40", "--radii", "bidisperse:0.5,1", "--seed", "2",
                    "-o", path, "-q"], capsys)
    assert rc == 0 and pd.read_csv(path, comment="#")["r"].value_counts().to_dict() == {0.5: 20, 1.0: 20}
    for bad, text in (("bidisperse:0.5", "bidisperse:R_SMALL"), ("lognormal:1,2", "--radii needs"),
                      ("bidisperse:0.5,1,2", "FRAC_LARGE must be in [0, 1]")):
        one_line_error(*run(["generate", "deposition", "40", "--radii", bad, "-o", path], capsys)[::2],
                       text)


def test_progress_bars_only_on_a_terminal(tmp_path, capsys, monkeypatch):
    stack_csv(tmp_path / "s.csv")
    args = ["analyze", tmp_path / "s.csv", "--n-boot", "0", "--no-fragility"]
    rc, _, err = run(args + ["-o", tmp_path / "a"], capsys)        # stderr is not a terminal here
    assert rc == 0 and "\r" not in err and "step" not in err
    rc, _, err = run(args + ["-o", tmp_path / "b", "--progress", "on"], capsys)
    assert rc == 0 and "granet analyze" in err
    from granet.cli import _commands

    class Tty:
        def isatty(self):
            return True

    ns = argparse.Namespace(quiet=False, progress="auto")
    monkeypatch.setattr(_commands.sys, "stderr", Tty())
    assert _commands.progress(ns) is True
    assert _commands.progress(argparse.Namespace(quiet=False, progress="off")) is False
    assert _commands.progress(argparse.Namespace(quiet=True, progress="on")) is False


def test_measured_vector_forces_orient_by_force(tmp_path, capsys):
    """A periodic triangular stack whose contact forces balance every grain: each grain pushes
    each of its two supports with a vertical force of half its weight (row k from the top
    carries k·π), so orienting by force must give back exactly those weights."""
    row, rows = stack_csv(tmp_path / "g.csv")
    g = pd.read_csv(tmp_path / "g.csv", comment="#")
    pk = gn.Packing(g[["x", "y"]].to_numpy(), 1.0, box=[12.0])
    K = gn.contacts(pk)
    p = K.pairs
    d = pk.displacement(p[:, 0], p[:, 1])              # from pairs[:, 0] to pairs[:, 1]
    up = np.where(d[:, 1] < 0, p[:, 0], p[:, 1])        # the higher grain of the pair
    lo = np.where(d[:, 1] < 0, p[:, 1], p[:, 0])
    slanted = np.abs(d[:, 1]) > 1e-9
    u = pk.displacement(up, lo)                         # unit vectors, upper → lower
    w = (rows - row) * np.pi                            # exact weights
    f = np.where(slanted, w[up] / 2 / np.where(slanted, -u[:, 1], 1.0), 0.0)[:, None] * u
    pd.DataFrame({"i": g["id"].to_numpy()[up], "j": g["id"].to_numpy()[lo],
                  "fx": f[:, 0], "fy": f[:, 1]}).to_csv(tmp_path / "c.csv", index=False,
                                                        float_format="%.17g")
    rc, _, err = run(["analyze", tmp_path / "g.csv", tmp_path / "c.csv", "-o", tmp_path / "o",
                      "--n-boot", "0"], capsys)
    assert rc == 0, err
    assert "rule: measured (auto: the contacts carry forces)" in err
    assert "orientation: force (auto: vector contact forces" in err
    out = pd.read_parquet(tmp_path / "o" / "grains.parquet").set_index("id")
    np.testing.assert_allclose(out.loc[g["id"], "weight"], w, rtol=1e-12)
    meta = json.loads((tmp_path / "o" / "parameters.json").read_text())
    assert meta["parameters"]["orientation"] == "force"
