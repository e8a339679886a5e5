"""Scalar rules against vector loads: carried loads by hand, the comparison tables, the report."""

import numpy as np
import pandas as pd
import pytest

import granet as gn


def test_carried_load_pyramid_by_hand():
    """Frictionless pyramid held by walls: the top disk carries its weight W, each bottom disk
    its own weight plus W/2 (vertical part of W/√3 along the 60° line), whatever the walls take."""
    x, h = 1.05, np.sqrt(4 - 1.05**2)
    pk = gn.Packing([[-x, 1.0], [x, 1.0], [0.0, 1.0 + h]], 1.0, weights=[1.0, 1.0, 2.0])
    walls = pd.DataFrame({"i": [0, 1], "j": -1, "wall": ["left", "right"], "nx": [-1.0, 1.0], "ny": 0.0})
    F = gn.forces.solve(pk, gn.contacts(pk), mu=0, walls=walls)
    assert gn.analysis.carried_load(pk, F) == pytest.approx([2.0, 2.0, 2.0], rel=1e-12)
    assert gn.analysis.transmitted_load(pk, gn.contacts(pk), F) == pytest.approx([2.0, 2.0, 2.0])
    cmp = gn.analysis.scalar_vs_vector(pk, gn.contacts(pk), F, rules=("uniform",))
    # uniform: the top disk sends half its weight to each support, as the vector network does
    assert cmp.grains["uniform"].to_numpy() == pytest.approx([2.0, 2.0, 2.0])
    assert cmp.grains["near_wall"].tolist() == [True, True, False]
    assert cmp.summary.loc["uniform", "mae"] == pytest.approx(0.0, abs=1e-12)


def test_comparison_tables_on_a_deposition():
    pk, K = gn.generate.deposition(150, seed=4)
    F = gn.forces.solve(pk, K, mu=0.5)
    W = gn.analysis.carried_load(pk, F)
    assert W[pk.on_floor].sum() == pytest.approx(pk.weights.sum(), rel=1e-9)  # all weight reaches the floor
    assert (W >= pk.weights - 1e-9).all()
    # the lead's force-oriented measured transmission propagates the same loads (independent path)
    assert gn.analysis.transmitted_load(pk, K, F) == pytest.approx(W, rel=1e-9, abs=1e-9 * W.max())
    cmp = gn.analysis.scalar_vs_vector(pk, K, F, seed=1)
    assert list(cmp.summary.index) == ["uniform", "random", "balance"]
    assert {"pearson", "spearman", "mae", "rmse", "p05", "p95", "layer_r", "mae_bulk"} <= set(cmp.summary)
    g = cmp.grains
    assert g["vector"].to_numpy() == pytest.approx(W)
    assert np.allclose(g["err_uniform"], (g["uniform"] - W) / W.mean())
    assert cmp.layers["n"].sum() == pk.n
    # the scalar rules correlate with the vector loads, and layer means agree closely
    assert (cmp.summary["pearson"] > 0.3).all() and (cmp.summary["layer_r"] > 0.9).all()
    r = np.corrcoef(g["vector"], g["balance"])[0, 1]
    assert cmp.summary.loc["balance", "pearson"] == pytest.approx(r)


def test_report_section(tmp_path):
    pk, K = gn.generate.deposition(40, seed=2)
    a = gn.report.analyze(pk, K, n_boot=0, fragility=False, neighbours="delaunay", vector_mu=0.5)
    assert {"vector_summary", "vector_layers", "vector_grains"} <= set(a.tables)
    assert "Scalar model vs vector forces" in a.to_html()


def test_cli_forces(tmp_path):
    from granet.cli import main

    src = tmp_path / "pk.csv"
    assert main(["generate", "deposition", "40", "--seed", "3", "-o", str(src), "-q"]) == 0
    out = tmp_path / "rep"
    assert main(["analyze", str(src), str(tmp_path / "pk_contacts.csv"), "--forces", "0.5",
                 "--n-boot", "0", "--no-fragility", "--neighbours", "delaunay", "-q",
                 "--tables", "csv", "-o", str(out)]) == 0
    assert (out / "vector_summary.csv").is_file()
    assert "Scalar model vs vector forces" in (out / "report.html").read_text()
