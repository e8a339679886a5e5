"""LAMMPS runs as users write them: a thresholded wall dump, a write_data file, gravity from the log.

The run tests/data/lammps/walldump2d (in.deposit; regenerate with ``bash run.sh walldump2d``)
dumps its floor contacts with ``dump_modify w thresh f_floor[1] > 0.5`` (no flag column), uses
gravity 2 along -y, and writes the same final state as dumps and with ``write_data``.
"""

import gzip
import math
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import granet as gn
from granet import FormatError, GranetWarning, InputError
from granet.cli._inputs import read_packing
from granet.io.lammps._log import gravity_of, read_log

DATA = Path(__file__).resolve().parents[1] / "data" / "lammps"
RUN = DATA / "walldump2d"


def _raw_rows(path, skip_until):
    """Data rows of a gzip text file after the line ``skip_until`` (an independent plain parser)."""
    lines = gzip.open(path, "rt").read().splitlines()
    k = next(n for n, ln in enumerate(lines) if ln.startswith(skip_until))
    return [ln.split() for ln in lines[k + 1:] if ln.strip()]


def test_fixture_is_small():
    for p in RUN.iterdir():
        assert p.stat().st_size < 200_000, p


# ---- 1. wall dump thresholded on the contact flag ----------------------------------------------

def test_thresholded_wall_dump_every_row_is_a_contact():
    c = gn.io.read_contacts(RUN / "contacts.dump.gz", log=RUN / "log.lammps")
    wall = c[c["wall"] != ""]
    raw = _raw_rows(RUN / "wallcontacts.dump.gz", "ITEM: ATOMS")
    # the run printed its grain-wall count (compute reduce sum f_floor[1])
    printed = [ln for ln in (RUN / "log.lammps").read_text().splitlines() if ln.startswith("grain-wall")]
    assert len(wall) == len(raw) == int(printed[-1].split()[-1])
    by_id = {int(r[0]): r for r in raw}
    for _, row in wall.iterrows():
        r = by_id[int(row["i"])]
        # the force by the grain on the wall is minus the fix's force on the atom
        assert row["fx"] == pytest.approx(-float(r[3])) and row["fy"] == pytest.approx(-float(r[4]))
        assert (row["nx"], row["ny"]) == (0.0, -1.0)
    rep = c.attrs["report"]
    assert "dump_modify w thresh f_floor[1] > 0.5" in rep["wall_rows"]["floor"]


def test_without_flag_or_threshold_the_error_names_the_options(tmp_path):
    log = (RUN / "log.lammps").read_text().replace("thresh f_floor[1] > 0.5", "")
    (tmp_path / "log.lammps").write_text(log)
    with pytest.raises(FormatError, match=r"wall_flag='all' \(--wall-flag all\)") as e:
        gn.io.read_contacts(RUN / "wallcontacts.dump.gz", log=tmp_path / "log.lammps")
    assert "wall_flag='force'" in str(e.value) and "f_floor[1]" in str(e.value)
    all_rows = gn.io.read_contacts(RUN / "wallcontacts.dump.gz", log=tmp_path / "log.lammps", wall_flag="all")
    by_force = gn.io.read_contacts(RUN / "wallcontacts.dump.gz", log=tmp_path / "log.lammps",
                                   wall_flag="force")
    assert len(all_rows) == len(by_force) == len(_raw_rows(RUN / "wallcontacts.dump.gz", "ITEM: ATOMS"))
    with pytest.raises(InputError, match="wall_flag"):
        gn.io.read_contacts(RUN / "wallcontacts.dump.gz", log=tmp_path / "log.lammps", wall_flag="yes")


@pytest.mark.parametrize("op,value,every", [(">", "0.5", True), (">=", "1", True), ("==", "1", True),
                                            ("!=", "0", True), (">", "-1", False), ("<", "0.5", False)])
def test_only_thresholds_that_keep_exactly_the_touching_atoms_count(tmp_path, op, value, every):
    log = (RUN / "log.lammps").read_text().replace("thresh f_floor[1] > 0.5", f"thresh f_floor[1] {op} {value}")
    (tmp_path / "log.lammps").write_text(log)
    run = read_log(tmp_path / "log.lammps")
    from granet.io.lammps._log import flag_threshold

    assert (flag_threshold(run.dumps[1], "floor") is not None) == every


def test_a_thresholded_grains_dump_is_warned_about(tmp_path):
    log = (RUN / "log.lammps").read_text().replace("dump_modify     g format float %.12g sort id",
                                                   "dump_modify     g format float %.12g sort id thresh y < 5")
    (tmp_path / "log.lammps").write_text(log)
    with pytest.warns(GranetWarning, match="may miss grains"):
        gn.io.read_grains(RUN / "grains.dump.gz", log=tmp_path / "log.lammps")


def test_cli_analyze_thresholded_run_with_the_log_only(tmp_path):
    from granet.cli import main

    out = tmp_path / "r"
    rc = main(["analyze", str(RUN / "grains.dump.gz"), str(RUN / "contacts.dump.gz"), "--log",
               str(RUN / "log.lammps"), "-o", str(out), "--quiet", "--no-fragility"])
    assert rc == 0 and (out / "report.html").is_file()


# ---- 2. write_data files -----------------------------------------------------------------------

def test_data_file_is_detected():
    assert gn.io.detect_format(RUN / "final.data.gz") == "lammps-data"


def test_data_file_gives_the_packing_of_the_last_dump():
    g = gn.io.read_grains(RUN / "final.data.gz")
    d = gn.io.read_grains(RUN / "grains.dump.gz")
    m = d.merge(g, on="id", suffixes=("_dump", "_data"), validate="one_to_one")
    assert len(m) == len(d) == len(g)
    for c in ("x", "y", "r", "mass"):  # the dump prints %.12g, the data file 17 digits
        np.testing.assert_allclose(m[c + "_data"], m[c + "_dump"], rtol=1e-10, atol=1e-10)
    assert g.attrs["periods"] == d.attrs["periods"] == [12.0]
    assert (m["type_data"] == m["type_dump"]).all()


def test_data_file_columns_against_a_plain_parse():
    rows = _raw_rows(RUN / "final.data.gz", "Atoms")
    rows = rows[:next(k for k, r in enumerate(rows) if r[0] == "Velocities")]
    g = gn.io.read_grains(RUN / "final.data.gz").set_index("id")
    for r in rows[::17]:
        i, dia, rho, x, y = int(r[0]), float(r[2]), float(r[3]), float(r[4]), float(r[5])
        assert g.loc[i, "x"] == x and g.loc[i, "y"] == y and g.loc[i, "r"] == dia / 2
        # LAMMPS atom_style sphere: mass = density * 4/3 pi r^3 (sphere volume, also in 2D); the run set
        # density/disc 1, i.e. mass = pi r^2
        assert g.loc[i, "mass"] == pytest.approx(rho * 4 / 3 * math.pi * (dia / 2) ** 3, rel=1e-14)
        assert g.loc[i, "mass"] == pytest.approx(math.pi * (dia / 2) ** 2, rel=1e-12)


def test_data_file_velocities_and_image_flags(tmp_path):
    text = ("LAMMPS data file via write_data\n\n3 atoms\n1 atom types\n\n0 4 xlo xhi\n0 5 ylo yhi\n"
            "0 6 zlo zhi\n\nAtoms # sphere\n\n"
            "7 1 1.0 2.0 0.5 1.0 1.0 1 0 0\n3 1 1.0 2.0 3.5 1.0 2.0 -2 0 0\n5 1 2.0 2.0 2.0 3.0 4.0 0 0 0\n"
            "\nVelocities\n\n3 0.3 0.0 0.1 0 0 0\n5 0.5 0.0 0.0 0 0 1\n7 0.7 0.0 0.0 0 0 0\n")
    (tmp_path / "x.data").write_text(text)
    g = gn.io.read_grains(tmp_path / "x.data", log=None)
    assert g["id"].tolist() == [7, 3, 5] and g["vx"].tolist() == [0.7, 0.3, 0.5] and g["wz"].tolist() == [0, 0, 1]
    assert g.attrs["periods"] == [4.0, np.inf]  # x has non-zero flags; y open (no log); z vertical
    assert "image flags" in g.attrs["report"]["periodic_from"]
    u = gn.io.read_grains(tmp_path / "x.data", log=None, images="unwrap")
    assert u["x"].tolist() == [4.5, 3.5 - 8.0, 2.0] and "periods" not in u.attrs
    with pytest.raises(InputError, match="images"):
        gn.io.read_grains(tmp_path / "x.data", log=None, images="yes")


def test_data_file_bpm_sphere_and_errors(tmp_path):
    head = "title\n\n2 atoms\n\n0 4 xlo xhi\n0 5 ylo yhi\n-0.5 0.5 zlo zhi\n\n"
    (tmp_path / "b.data").write_text(head + "Atoms # bpm/sphere\n\n1 9 1 1.0 1.0 0.5 0.5 0\n2 9 1 1.0 1.0 1.5 0.5 0\n")
    g = gn.io.read_grains(tmp_path / "b.data", log=None)
    assert g["molecule"].tolist() == [9, 9] and g["x"].tolist() == [0.5, 1.5]
    (tmp_path / "a.data").write_text(head + "Atoms # atomic\n\n1 1 0.5 0.5 0\n2 1 1.5 0.5 0\n")
    with pytest.raises(FormatError, match="'atomic' has no diameter"):
        gn.io.read_grains(tmp_path / "a.data")
    (tmp_path / "n.data").write_text(head + "Atoms\n\n1 1 1.0 1.0 0.5 0.5 0\n2 1 1.0 1.0 1.5 0.5 0\n")
    with pytest.raises(InputError, match="atom_style="):
        gn.io.read_grains(tmp_path / "n.data")
    assert len(gn.io.read_grains(tmp_path / "n.data", atom_style="sphere")) == 2
    (tmp_path / "t.data").write_text(head + "Atoms # sphere\n\n1 1 1.0 1.0 0.5 0.5 0\n")
    with pytest.raises(FormatError, match="announces 2 atoms"):
        gn.io.read_grains(tmp_path / "t.data")
    (tmp_path / "q.data").write_text(head + "Atoms # sphere\n\n1 1 1.0 1.0 0.5 0.5 0\n2 1 1.0 x 1.5 0.5 0\n")
    with pytest.raises(FormatError, match="line 12"):
        gn.io.read_grains(tmp_path / "q.data")
    with pytest.raises(FormatError, match="not their contacts"):
        gn.io.read_contacts(tmp_path / "b.data")


def test_data_file_permuted_ids_same_packing(tmp_path):
    lines = gzip.open(RUN / "final.data.gz", "rt").read().splitlines()
    a = lines.index("Atoms # sphere") + 2
    v = lines.index("Velocities")
    rows = lines[a:v - 1]
    rng = np.random.default_rng(5)
    perm = rng.permutation(len(rows))
    (tmp_path / "final.data").write_text("\n".join(lines[:a] + [rows[k] for k in perm] + lines[v - 1:]) + "\n")
    (tmp_path / "log.lammps").write_text((RUN / "log.lammps").read_text())
    g1 = gn.io.read_grains(RUN / "final.data.gz").sort_values("id").reset_index(drop=True)
    g2 = gn.io.read_grains(tmp_path / "final.data").sort_values("id").reset_index(drop=True)
    pd.testing.assert_frame_equal(g1[["id", "x", "y", "r", "mass", "vx"]], g2[["id", "x", "y", "r", "mass", "vx"]])


# ---- 3. gravity, units and walls from the log --------------------------------------------------

@pytest.mark.parametrize("args,dim,down", [
    (["2.0", "vector", "0", "-1", "0"], 2, [0, -1]),
    (["9.81", "vector", "0", "0", "-3"], 3, [0, 0, -1]),
    (["1.0", "vector", "1", "-1", "0"], 2, [2 ** -0.5, -(2 ** -0.5)]),
    (["1.0", "chute", "30"], 3, [0.5, 0, -(3 ** 0.5) / 2]),   # 30 degrees from -z towards +x
    (["1.0", "chute", "30"], 2, [0.5, -(3 ** 0.5) / 2]),
    (["1.0", "spherical", "0", "180"], 3, [0, 0, -1]),        # theta from +z
    (["1.0", "spherical", "90", "90"], 3, [0, 1, 0]),
    (["-1.0", "vector", "0", "1", "0"], 2, [0, -1]),          # a negative magnitude reverses it
])
def test_gravity_directions(args, dim, down):
    g = gravity_of({"g": ("gravity", args, 1)}, dim)
    np.testing.assert_allclose(g["down"], down, atol=1e-15)
    assert g["magnitude"] == abs(float(args[0]))


def test_gravity_by_variable_is_not_guessed():
    assert "unknown" in gravity_of({"g": ("gravity", ["v_g", "vector", "0", "-1", "0"], 1)}, 2)
    assert gravity_of({}, 2) is None


def test_weights_and_down_follow_the_log():
    notes = []
    pk, K, forces, _ = read_packing([RUN / "grains.dump.gz", RUN / "contacts.dump.gz"],
                                    log=str(RUN / "log.lammps"), notes=notes)
    g = gn.io.read_grains(RUN / "grains.dump.gz")
    np.testing.assert_allclose(pk.weights, 2.0 * g.set_index("id").loc[pk.ids, "mass"].to_numpy())
    np.testing.assert_array_equal(pk.down, [0.0, -1.0])
    assert any("gravity: down = (0, -1) from fix grav gravity 2.0" in n for n in notes)
    assert any(n.startswith("units: lj") for n in notes)
    # the floor carries the packing: total wall force = total weight (static state, gravity 2)
    wall_fy = K.wall_forces[:, 1].sum()
    assert wall_fy == pytest.approx(pk.weights.sum(), rel=1e-6)


def test_user_down_wins_over_the_log():
    notes = []
    pk, *_ = read_packing([RUN / "grains.dump.gz"], log=str(RUN / "log.lammps"), down=np.array([0.0, 1.0]),
                          notes=notes)
    np.testing.assert_array_equal(pk.down, [0.0, 1.0])
    assert any("down from --down" in n for n in notes)


def test_info_says_what_it_took_from_the_log(capsys):
    from granet.cli import main

    assert main(["info", str(RUN / "final.data.gz")]) == 0
    out = capsys.readouterr().out
    assert "format: lammps-data" in out and "gravity: down = (0, -1) from fix grav" in out
    assert "weights: mass * 2" in out and "units: lj" in out and "wall: fix floor wall/gran yplane 0.0" in out


# ---- 4. the committed depositions: --log alone == explicit column maps ---------------------------

_GRANULAR = {"i": "c_pl[1]", "j": "c_pl[2]", "fx": ["c_pf[4]", "c_pf[7]"], "fy": ["c_pf[5]", "c_pf[8]"],
             "fz": ["c_pf[6]", "c_pf[9]"]}  # pair/local dist eng force fx fy fz p1 p2 p3 (granular)
_LOCAL4 = {"i": "c_pl[1]", "j": "c_pl[2]", "fx": "c_pf[2]", "fy": "c_pf[3]", "fz": "c_pf[4]"}  # dist fx fy fz
CASES = {  # folder, files, explicit column map, down, the dump holding the floor's wall data
    "frictionless": (DATA, "grains.dump", "contacts.dump", _LOCAL4, [0.0, -1.0]),
    "friction2d": (DATA / "friction2d", "grains.dump.gz", "contacts.dump.gz", _GRANULAR, [0.0, -1.0]),
    "friction3d": (DATA / "friction3d", "grains.dump.gz", "contacts.dump.gz", _GRANULAR, [0.0, 0.0, -1.0]),
    "isostatic2d": (DATA / "isostatic2d", "grains.dump.gz", "contacts.dump.gz", _LOCAL4, [0.0, -1.0]),
    "walldump2d": (RUN, "grains.dump.gz", "contacts.dump.gz", _GRANULAR, [0.0, -1.0]),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_log_alone_gives_what_explicit_column_maps_give(name):
    folder, gfile, cfile, cols, down = CASES[name]
    paths = [folder / gfile, folder / cfile]
    log = str(folder / "log.lammps")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", GranetWarning)
        pk, K, f, _ = read_packing(paths, log=log)
        pk2, K2, f2, _ = read_packing(paths, log=log, columns=cols, down=np.array(down))
    np.testing.assert_array_equal(pk.down, down)
    np.testing.assert_array_equal(pk.centres, pk2.centres)
    np.testing.assert_array_equal(pk.radii, pk2.radii)
    np.testing.assert_array_equal(pk.weights, pk2.weights)
    np.testing.assert_array_equal(pk.on_floor, pk2.on_floor)
    np.testing.assert_array_equal(K.pairs, K2.pairs)
    np.testing.assert_allclose(f, f2, rtol=0, atol=1e-12 * np.abs(f).max())
    w1 = gn.propagate(gn.transmission(pk, K, rule="measured", forces=f))
    w2 = gn.propagate(gn.transmission(pk2, K2, rule="measured", forces=f2))
    np.testing.assert_allclose(w1.floor, w2.floor, rtol=1e-9, atol=1e-12)


def test_cli_log_alone_equals_explicit_columns(tmp_path):
    from granet.cli import main

    folder = DATA / "isostatic2d"
    base = [str(folder / "grains.dump.gz"), str(folder / "contacts.dump.gz"), "--log", str(folder / "log.lammps"),
            "--quiet", "--no-fragility", "--n-boot", "0"]
    assert main(["analyze", *base, "-o", str(tmp_path / "a")]) == 0
    cols = "i=c_pl[1],j=c_pl[2],fx=c_pf[2],fy=c_pf[3],fz=c_pf[4]"
    assert main(["analyze", *base, "--columns", cols, "--down", "0,-1", "-o", str(tmp_path / "b")]) == 0
    for table in ("grains.csv", "model_vs_measured.csv"):
        a, b = pd.read_csv(tmp_path / "a" / table), pd.read_csv(tmp_path / "b" / table)
        pd.testing.assert_frame_equal(a, b, check_exact=False, rtol=1e-9)


def test_wall_dump_at_other_timesteps_names_both_every(tmp_path):
    for name in ("contacts.dump.gz", "grains.dump.gz"):
        (tmp_path / name).write_bytes((RUN / name).read_bytes())
    text = gzip.open(RUN / "wallcontacts.dump.gz", "rt").read().replace("220000", "219000", 1)
    (tmp_path / "wallcontacts.dump").write_text(text)
    log = (RUN / "log.lammps").read_text().replace("dump            w all custom 1 ", "dump            w all custom 1000 ")
    (tmp_path / "log.lammps").write_text(log)
    with pytest.raises(FormatError, match="every 1000 steps, the contacts' dump c every 1"):
        gn.io.read_contacts(tmp_path / "contacts.dump.gz", log=tmp_path / "log.lammps")
