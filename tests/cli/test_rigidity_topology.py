"""granet analyze --rigidity --topology: the four tables, on a generated packing and a
committed LAMMPS frame, against the library functions and independent counts."""

from pathlib import Path

import networkx as nx
import numpy as np
import pandas as pd
import pytest

import granet as gn
from granet.cli import main
from granet.io._api import EXACT_FLOATS

pytest.importorskip("gudhi")
LAMMPS = Path(__file__).resolve().parents[1] / "data" / "lammps" / "friction2d"


def check_tables(out, pk, K, game):
    rc = pd.read_csv(out / "rigid_clusters.csv", keep_default_na=False)
    assert list(rc.columns) == ["i", "j", "wall", "cluster", "sliding"]
    rg = pd.read_csv(out / "rigidity.csv")
    assert list(rg.columns[:6]) == ["clusters", "largest_grains", "largest_contacts", "floppy_modes",
                                    "redundant", "game"] and len(rg) == 1 and rg.game[0] == game
    dg = pd.read_csv(out / "persistence_diagram.csv", **EXACT_FLOATS)   # pandas < 3: exact on request
    assert list(dg.columns[:3]) == ["dim", "birth", "death"]
    bt = pd.read_csv(out / "betti.csv", **EXACT_FLOATS)
    assert list(bt.columns) == ["threshold", "b0", "b1"]
    # the rigid clusters: ids of the contacts of K, labels consistent with the summary
    grain = rc[rc.j >= 0]
    assert len(grain) == K.n_pairs
    ids = np.asarray(pk.ids) if pk.ids is not None else np.arange(pk.n)
    got = {tuple(sorted(p)) for p in grain[["i", "j"]].to_numpy().tolist()}
    assert got == {tuple(sorted(p)) for p in ids[K.pairs].tolist()}
    sizes = rc[rc.cluster >= 0].groupby("cluster").size()
    assert rg.clusters[0] == sizes.size and (sizes.size == 0 or rg.largest_contacts[0] == sizes.iloc[0])
    # b0 over every contact equals the connected components of K (networkx)
    G = nx.Graph()
    G.add_edges_from(K.pairs.tolist())
    assert bt.b0.iloc[-1] == nx.number_connected_components(G)
    assert (dg.birth >= dg.death).all()
    return rc, rg, dg, bt


@pytest.mark.filterwarnings("ignore:degenerate layering:granet.GranetWarning")  # 150 disks: thin layers
def test_generated_packing(tmp_path, capsys):
    pk, K = gn.generate.deposition(150, seed=3)
    df = pd.DataFrame({"id": np.arange(pk.n) + 10, "x": pk.centres[:, 0], "y": pk.centres[:, 1],
                       "r": pk.radii})
    f = tmp_path / "grains.csv"
    df.to_csv(f, index=False, float_format="%.17g")
    out = tmp_path / "out"
    rc = main(["analyze", str(f), "--rigidity", "--topology", "--no-fragility", "--n-boot", "5", "-o", str(out),
               "--tables", "csv"])
    assert rc == 0
    capsys.readouterr()
    g = gn.io.read_grains(f)
    pk2, _, _ = gn.io.from_tables(g)
    K2 = gn.contacts(pk2, tol=1e-6)
    rcl, rg, dg, bt = check_tables(out, pk2, K2, "(2,3)")
    ref = gn.rigidity.rigid_clusters(pk2, K2).summary
    assert rg[["clusters", "largest_grains", "floppy_modes", "redundant"]].to_dict("records") == \
        ref[["clusters", "largest_grains", "floppy_modes", "redundant"]].to_dict("records")


def test_lammps_frame(tmp_path, capsys):
    out = tmp_path / "out"
    rc = main(["analyze", str(LAMMPS / "grains.dump.gz"), str(LAMMPS / "contacts.dump.gz"), "--rigidity", "0.5",
               "--topology", "--no-fragility", "--n-boot", "5", "-o", str(out), "--tables", "csv"])
    assert rc == 0
    capsys.readouterr()
    g = gn.io.read_grains(LAMMPS / "grains.dump.gz")
    pk, K, _ = gn.io.from_tables(g, gn.io.read_contacts(LAMMPS / "contacts.dump.gz"))
    rcl, rg, dg, bt = check_tables(out, pk, K, "(3,3)")
    top = gn.analysis.force_topology(K)
    np.testing.assert_allclose(bt.threshold, top.betti.threshold, rtol=1e-15)
    assert bt.b1.tolist() == top.betti.b1.tolist()
    ref = gn.rigidity.rigid_clusters(pk, K, mu=0.5)
    assert rcl.cluster.tolist() == ref.contacts.cluster.tolist()
    assert (rcl.wall != "").sum() == (ref.contacts.wall != "").sum() > 0
