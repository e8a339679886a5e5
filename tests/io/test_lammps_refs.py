"""The frictional LAMMPS references (tests/lammps_refs.py): importer counts, forces and force balance."""

import gzip
import json

import numpy as np
import pandas as pd
import pytest
from lammps_refs import REFERENCES, load_reference, log_counts, net_forces

import granet as gn
from granet.cli import main

NAMES = sorted(REFERENCES)


def raw_dump(path):
    """The last snapshot of a (gzipped) dump parsed as a plain table: header by hand, rows by pandas."""
    with gzip.open(path, "rt") as fh:
        lines = fh.read().splitlines()
    at = max(k for k, t in enumerate(lines) if t.startswith("ITEM: TIMESTEP"))
    count = int(lines[at + 3])
    cols = lines[at + 8].split()[2:]
    rows = [r.split() for r in lines[at + 9:at + 9 + count]]
    return pd.DataFrame(np.array(rows, dtype=float), columns=cols)


@pytest.mark.parametrize("name", NAMES)
def test_one_call_counts_equal_what_lammps_printed(name):
    folder = REFERENCES[name]
    printed = log_counts(folder / "log.lammps")
    c = gn.io.read_contacts(folder / "contacts.dump.gz", log=folder / "log.lammps")
    wall = (c["wall"] != "").to_numpy()
    assert int((~wall).sum()) == printed["grain_grain"] == len(raw_dump(folder / "contacts.dump.gz"))
    assert int(wall.sum()) == printed["grain_wall"] > 0
    assert set(c.loc[wall, "wall"]) == {"floor"} and (c.loc[wall, "j"] == -1).all()
    rep = c.attrs["report"]
    assert rep["log"].endswith("log.lammps") and rep["wall_contacts"] == {"floor": printed["grain_wall"]}
    # found beside the dump without being told, and the per-atom dump read directly gives the same walls
    auto = gn.io.read_contacts(folder / "contacts.dump.gz")
    pd.testing.assert_frame_equal(auto, c)
    walls = gn.io.read_contacts(folder / "grains.dump.gz", log=folder / "in.deposit")
    assert len(walls) == printed["grain_wall"]
    np.testing.assert_array_equal(walls.drop(columns="wall").to_numpy(),
                                  c[wall].drop(columns=[k for k in c.columns if k not in walls.columns])
                                  [walls.columns.drop("wall")].to_numpy())


@pytest.mark.parametrize("name", NAMES)
def test_forces_equal_the_dumped_values(name):
    ref = load_reference(name)
    dim = ref.packing.dim
    raw = raw_dump(ref.folder / "contacts.dump.gz")
    c = ref.table[ref.table["wall"] == ""]
    np.testing.assert_array_equal(c["i"], raw["c_pl[1]"].astype(int))
    np.testing.assert_array_equal(c["j"], raw["c_pl[2]"].astype(int))
    # pair/local dist eng force fx fy fz p1 p2 p3 p4 p10 p11 p12 of pair granular: columns 4-6 the
    # normal force on atom I, 7-9 (p1-p3) the tangential force on I; the table: by i on j
    for k, a in enumerate("xyz"[:dim]):
        np.testing.assert_array_equal(c["f" + a], -(raw[f"c_pf[{4 + k}]"] + raw[f"c_pf[{7 + k}]"]))
        np.testing.assert_array_equal(c["b" + a], -raw[f"c_pf[{11 + k}]"])  # p10-p12 = x_I - x_J
    np.testing.assert_array_equal(c["fn"], raw["c_pf[3]"])
    assert (c["fn"] > 0).all()  # touching pairs only (cutoff radius), all repulsive
    # friction is really there: tangential parts up to the Coulomb limit mu = 0.5
    ratio = raw["c_pf[10]"] / raw["c_pf[3]"]
    assert ratio.max() <= 0.5 + 1e-9 and ratio.max() > 0.49 and ratio.median() > 0.05
    g = raw_dump(ref.folder / "grains.dump.gz")
    order = np.argsort(g["id"].to_numpy())
    assert not (np.diff(g["id"].to_numpy()) > 0).all()  # LAMMPS wrote the atoms unsorted
    assert ref.packing.ids.tolist() == g["id"].astype(int).tolist()
    flag = g["f_floor[1]"].to_numpy() > 0.5
    np.testing.assert_array_equal(ref.packing.on_floor, flag)
    np.testing.assert_array_equal(ref.wall_force, g[[f"f_floor[{2 + k}]" for k in range(dim)]].to_numpy())
    assert order.size == ref.packing.n >= 2000


@pytest.mark.parametrize("name", NAMES)
def test_every_grain_balances_weight_contacts_and_wall(name):
    """weight + contact forces + wall force = the total force LAMMPS dumped, grain by grain.

    This checks the data and every sign convention (pair/local's force on atom I, the
    normal form's force by i on j, the wall fix's force on the atom), and that the state
    is static: the dumped totals (the residual imbalance) are tiny against the weights.
    """
    ref = load_reference(name)
    pk = ref.packing
    net = net_forces(ref)
    scale = np.abs(ref.forces).max()
    np.testing.assert_allclose(net, ref.imbalance, rtol=0, atol=1e-9 * scale)  # %.12g dumps
    # static: the residuals sum to < 1e-6 of the weight; per grain < 1e-3 of its weight (3D: one
    # sphere squeezed between two nearly opposite contacts creeps, 3e-4; all others < 1e-7)
    resid = np.linalg.norm(ref.imbalance, axis=1)
    assert resid.sum() < 1e-6 * pk.weights.sum()
    assert (resid < 1e-3 * pk.weights).all() and (resid < 1e-7 * pk.weights).mean() > 0.999
    # the wall carries the whole weight (vertical), up to the summed residuals
    total = ref.wall_force[:, -1].sum()
    assert abs(total - pk.weights.sum()) <= np.abs(ref.imbalance[:, -1]).sum() + 1e-9 * scale
    # tangential wall forces are there too (a frictional floor)
    assert np.abs(ref.wall_force[:, 0]).max() > 1e-3 * np.abs(ref.wall_force[:, -1]).max()


def test_references_are_small_and_regenerable():
    from lammps_refs import DATA

    size = sum(p.stat().st_size for p in DATA.rglob("*") if p.is_file())
    assert size <= 3 * 2**20
    script = (DATA / "run.sh").read_text()
    assert "friction2d" in script and "gzip -n" in script
    for folder in REFERENCES.values():
        assert (folder / "in.deposit").is_file()
        assert gzip.open(folder / "grains.dump.gz").read(14) == b"ITEM: TIMESTEP"


def test_cli_analyze_reads_the_reference_like_the_api(tmp_path):
    folder = REFERENCES["2d"]
    g, c, log = folder / "grains.dump.gz", folder / "contacts.dump.gz", folder / "log.lammps"
    out = tmp_path / "conv.csv"
    assert main(["convert", str(g), str(c), "--log", str(log), "-o", str(out), "-q"]) == 0
    ref = load_reference("2d")
    back = pd.read_csv(tmp_path / "conv_contacts.csv", keep_default_na=False)
    np.testing.assert_allclose(back[["fx", "fy"]].to_numpy(float), ref.table[["fx", "fy"]].to_numpy(),
                               rtol=1e-12)
    assert (back["wall"] != "").sum() == ref.log_counts["grain_wall"]


def test_cli_analyze_equals_the_python_api(tmp_path):
    """``granet analyze GRAINS CONTACTS --log LOG`` reads what the one-call Python route reads."""
    folder = REFERENCES["2d"]
    out = tmp_path / "rep"
    argv = ["analyze", str(folder / "grains.dump.gz"), str(folder / "contacts.dump.gz"),
            "--log", str(folder / "log.lammps"), "--neighbours", "contacts", "--no-fragility",
            "--n-boot", "2", "--tables", "csv", "-o", str(out), "-q"]
    assert main(argv) == 0
    ref = load_reference("2d")
    params = json.loads((out / "parameters.json").read_text())["parameters"]
    a = gn.report.analyze(ref.packing, ref.contacts, forces=ref.forces, rule=params["rule"],
                          neighbours="contacts", n_boot=2, fragility=False, orientation=params["orientation"])
    cli = pd.read_csv(out / "grains.csv")
    api = a.tables["grains"]
    assert cli["id"].tolist() == api["id"].tolist() == ref.packing.ids.tolist()
    for col in ("w0", "on_floor", "weight", "floor", "unsupported", "layer"):
        np.testing.assert_allclose(cli[col].to_numpy(float), api[col].to_numpy(float), rtol=1e-12, atol=0)
    assert int(cli["on_floor"].sum()) == ref.log_counts["grain_wall"]
    tr = pd.read_csv(out / "transmissions.csv")
    np.testing.assert_allclose(tr["force"], a.tables["transmissions"]["force"], rtol=1e-12)
