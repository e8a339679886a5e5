"""Reports of measured force networks: the comparison with the scalar model first, and no gravity."""

import re
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import granet as gn
from granet.cli import main
from granet.cli._inputs import read_packing
from lammps_refs import load_reference

DATA = Path(__file__).resolve().parents[1] / "data"
ISO = DATA / "lammps" / "isostatic2d"
PEGS = DATA / "pegs" / "Step09_0001_solved_NormWeightedAdjacencyMatrix.dlm"


def _quiet(f, *a, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", gn.GranetWarning)
        return f(*a, **kw)


@pytest.fixture(scope="module")
def iso():
    ref = load_reference("isostatic2d")
    a = _quiet(gn.report.analyze, ref.packing, ref.contacts, forces=ref.forces, rule="measured",
               orientation="force", n_boot=0, n_gof=0, fragility=False, n_draws=5)
    return ref, a


def test_measured_forces_give_the_model_comparison_first(iso, tmp_path):
    ref, a = iso
    t = a.tables
    mv = t["model_vs_measured"]
    assert list(mv.columns[:8]) == ["rule", "kind", "rank", "pearson_r", "spearman_r",
                                    "median_rel_error", "p90_rel_error", "floor_fraction"]
    assert mv["rule"].iloc[0] == "measured" and set(mv["rule"]) == {"measured", "uniform",
                                                                    "random", "balance"}
    # the same numbers as the analysis function on its own
    ref_table = _quiet(gn.analysis.model_vs_measured, ref.packing, ref.contacts, n_draws=5)
    pd.testing.assert_frame_equal(mv, ref_table)
    # the measured network's own tables, and its columns in grains.csv
    assert {"model_vs_measured_layers", "model_loads", "contact_forces",
            "measured_contacts"} <= set(t)
    assert {"z", "rattler", "pressure", "sxx", "syy", "sxy"} <= set(t["grains"].columns)
    html = a.to_html()
    heads = re.findall(r"<h2>(.*?)</h2>", html)
    assert heads[0] == "Measured forces and the scalar model"
    # force-oriented under-support is a note in that section, not a headline card
    assert "<span>under-supported</span>" not in html
    if a.summary["undersupported"]:
        assert "normal for a frictional packing" in html
    path = a.write(tmp_path / "out", formats=("csv",))
    files = set(p.name for p in path.parent.iterdir())
    assert {"model_vs_measured.csv", "contact_forces.csv", "grains.csv"} <= files
    back = pd.read_csv(path.parent / "model_vs_measured.csv")
    assert back["rule"].tolist() == mv["rule"].tolist()
    # contact_forces.csv: one row per law fitted to f_n/<f_n>, the pooled exponential tail's
    # decay the maximum-likelihood one, mean(x - 1) over x > 1, of the measured normal forces
    laws = pd.read_csv(path.parent / "contact_forces.csv")
    assert {"law", "decay", "ks_pvalue"} <= set(laws.columns)
    assert {"exponential_tail", "power_law_below_mean", "gamma"} <= set(laws["law"])
    mc = t["measured_contacts"]
    fn = mc.loc[mc["j"] >= 0, "fn"].to_numpy()   # grain-grain contacts (walls: j = -1)
    pooled = laws[(laws["law"] == "exponential_tail") & (laws["slab"] == -1)].iloc[0]
    x = fn / fn.mean()
    assert pooled["n"] == (x > 1).sum()
    assert pooled["decay"] == pytest.approx((x[x > 1] - 1).mean(), rel=1e-12)


def test_relabelled_ids_give_the_same_report_table(iso):
    ref, a = iso
    g = np.random.default_rng(3)
    grains, table = ref.grains.copy(), ref.table.copy()
    new = dict(zip(grains["id"], g.permutation(5 * len(grains))[: len(grains)] + 7))
    grains["id"] = grains["id"].map(new)
    grains.attrs = ref.grains.attrs
    table["i"] = table["i"].map(new)
    table["j"] = table["j"].map(lambda v: new.get(v, v))
    pk, K, f = _quiet(gn.io.from_tables, grains, table)
    b = _quiet(gn.report.analyze, pk, K, forces=f, rule="measured", orientation="force", n_boot=0,
               n_gof=0, fragility=False, n_draws=5)
    pd.testing.assert_frame_equal(b.tables["model_vs_measured"], a.tables["model_vs_measured"])


def test_a_solved_network_joins_the_comparison():
    pk, K = gn.generate.deposition(60, seed=5)
    F = gn.forces.solve(pk, K, mu=0.5)
    grain = F["j"].to_numpy() != -1
    f = F.loc[grain, ["fx", "fy"]].to_numpy()
    i, j = pk.index(F["i"].to_numpy()[grain]), pk.index(F["j"].to_numpy()[grain])
    key = {(min(a, b), max(a, b)): (k, 1.0 if a < b else -1.0) for k, (a, b) in enumerate(zip(i, j))}
    rows = [key[(a, b)] for a, b in K.pairs]
    forces = np.array([f[k] * s for k, s in rows])
    a = _quiet(gn.report.analyze, pk, K, forces=forces, rule="measured", n_boot=0, n_gof=0,
               fragility=False, vector_mu=0.5, n_draws=3)
    mv = a.tables["model_vs_measured"].set_index("rule")
    assert mv.loc["solved", "kind"] == "vector"
    # the "measured" forces are that solved network: it predicts them exactly
    assert mv.loc["solved", "median_rel_error"] < 1e-9 and mv.loc["solved", "rank"] == 1
    assert "vector_summary" not in a.tables   # the old comparison with a solve is replaced


def test_without_gravity_the_report_is_the_measured_network(tmp_path):
    pk, K, f, _ = _quiet(read_packing, [PEGS], down=np.array([0.0, 1.0]))
    a = _quiet(gn.report.analyze, pk, K, forces=f, down=None)
    assert a.propagation is None and a.layering is None
    assert {"transmission", "weights", "layers", "fits", "chains"} <= set(a.skipped)
    assert all("no gravity" in v for k, v in a.skipped.items() if k != "force distribution")
    assert {"contact_forces", "measured_contacts", "grains", "network"} <= set(a.tables)
    assert "model_vs_measured" not in a.tables and "z" in a.tables["grains"]
    html = a.to_html()
    assert re.findall(r"<h2>(.*?)</h2>", html)[0] == "Measured force network"
    assert 'id="fig-measured_forces"' in html and "Per layer" not in html
    path = a.write(tmp_path / "flat", formats=("csv",))
    assert not (path.parent / "layers.csv").exists()
    with pytest.raises(gn.InputError, match="measured vector contact forces"):
        gn.report.analyze(pk, K, down=None)


def test_forces_without_net_load_along_down_suggest_no_gravity():
    pk, K, f, _ = _quiet(read_packing, [PEGS], down=np.array([0.0, 1.0]))
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always", gn.GranetWarning)
        a = gn.report.analyze(pk, K, forces=f, n_boot=0, n_gof=0, fragility=False, n_draws=3)
    said = [str(w.message) for w in rec if "--gravity none" in str(w.message)]
    assert said and any("--gravity none" in n for n in a.warnings)


def test_a_lammps_pile_does_not_suggest_no_gravity(iso):
    _, a = iso
    assert not any("--gravity none" in n for n in a.warnings)


def test_cli_compares_with_the_dems_forces_and_runs_without_gravity(tmp_path, capsys):
    out = tmp_path / "iso"
    rc = _quiet(main, [str(v) for v in ["analyze", ISO / "grains.dump.gz", ISO / "contacts.dump.gz",
                                        "--log", ISO / "log.lammps", "--n-boot", "0",
                                        "--no-fragility", "--tables", "csv", "-o", out]])
    err = capsys.readouterr().err
    assert rc == 0 and "measured forces vs model: best" in err
    mv = pd.read_csv(out / "model_vs_measured.csv")
    assert mv["rule"].iloc[0] == "measured"
    flat = tmp_path / "flat"
    rc = _quiet(main, ["analyze", str(PEGS), "--gravity", "none", "--tables", "csv", "-o", str(flat)])
    err = capsys.readouterr().err
    assert rc == 0 and "gravity: none" in err
    assert (flat / "contact_forces.csv").is_file() and not (flat / "layers.csv").exists()
    csv = tmp_path / "pk.csv"
    gn.io.write_table(csv, gn.io.to_tables(*gn.generate.deposition(20, seed=0))[0])
    rc = _quiet(main, ["analyze", str(csv), "--gravity", "none", "-o", str(tmp_path / "x")])
    err = capsys.readouterr().err
    assert rc == 1 and "--gravity none analyses measured vector contact forces" in err


def test_in_3d_the_grains_keep_their_height_and_the_coordination_has_its_own_column():
    """z is the centre's third coordinate in 3D: the coordination number must not overwrite it."""
    ref = load_reference("3d")
    a = _quiet(gn.report.analyze, ref.packing, ref.contacts, forces=ref.forces, rule="measured",
               orientation="force", n_boot=0, n_gof=0, fragility=False, n_draws=2)
    g = a.tables["grains"]
    at = ref.packing.index(g["id"].to_numpy())
    np.testing.assert_array_equal(g["z"].to_numpy(), ref.packing.centres[at, 2])
    # coordination: force-carrying contacts per grain, walls included, counted here from K
    fn = np.asarray(ref.contacts.attrs["fn"]) if "fn" in ref.contacts.attrs else \
        np.linalg.norm(ref.forces, axis=1)
    p = np.asarray(ref.contacts.pairs)[fn > 0]
    count = np.bincount(p.ravel(), minlength=ref.packing.n)
    wall = np.abs(np.asarray(ref.contacts.wall_forces)).sum(axis=1) > 0
    assert (g["coordination"].to_numpy() == (count + wall)[at]).mean() > 0.99
