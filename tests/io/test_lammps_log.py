"""LAMMPS dumps read with the run's log/input script: c_ID[k] / f_ID[k] columns mapped by the docs."""

import gzip

import numpy as np
import pytest

import granet as gn
from granet.cli import main
from granet.cli._inputs import parse_columns
from granet.io import read_contacts, read_grains

HEAD = "ITEM: TIMESTEP\n{t}\nITEM: NUMBER OF {kind}\n{n}\nITEM: BOX BOUNDS pp pp ff\n0 10\n0 10\n0 20\nITEM: {kind2} {cols}\n"


def dump(path, kind, rows, cols, t=100):
    kind2 = "ATOMS" if kind == "ATOMS" else "ENTRIES"
    text = HEAD.format(t=t, kind=kind, n=len(rows), kind2=kind2, cols=" ".join(cols))
    path.write_text(text + "".join(" ".join(map(str, r)) + "\n" for r in rows))
    return path


# a 3D run with gran/hooke/history: pN are p1-p3 tangential force on I, p4 |ft|, p5-p10 velocities
SCRIPT = """# input script of a small run
dimension 3
pair_style gran/hooke/history 2e5 NULL 50 NULL 0.5 1
compute p all property/local patom1 patom2
compute f all pair/local force fx fy fz p1 p2 p3 &
        p4 p5
fix lid all wall/gran hooke/history 2e5 NULL 50 NULL 0.5 1 zplane NULL 20 contacts
fix base all wall/gran hooke/history 2e5 NULL 50 NULL 0.5 1 zplane 0 NULL contacts
dump c all local 10 pairs.dump c_p[1] c_p[2] c_f[1] c_f[2] c_f[3] c_f[4] c_f[5] c_f[6] c_f[7] c_f[8] c_f[9]
dump a all custom 10 atoms.dump id x y z radius f_base[1] f_base[2] f_base[3] f_base[4] f_lid[1]
"""
LOCAL = ["c_p[1]", "c_p[2]"] + [f"c_f[{k}]" for k in range(1, 10)]
ROWS = [(5, 2, 3.0, 1.0, 0.0, 2.0, 0.25, 0.5, 0.0, 0.56, 0.1), (2, 7, 1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.1, 0.1, 0.0)]
ATOMS = ["id", "x", "y", "z", "radius", "f_base[1]", "f_base[2]", "f_base[3]", "f_base[4]", "f_lid[1]"]
AROWS = [(7, 1, 1, 0.4, 0.5, 1, 0.1, -0.2, 3.0, 0), (5, 2, 1, 2, 0.5, 0, 0, 0, 0, 0),
         (2, 3, 1, 0.45, 0.5, 1, 0.0, 0.0, 1.5, 0)]


@pytest.fixture
def run(tmp_path):
    (tmp_path / "in.run").write_text(SCRIPT)
    dump(tmp_path / "pairs.dump", "ENTRIES", ROWS, LOCAL)
    dump(tmp_path / "atoms.dump", "ATOMS", AROWS, ATOMS)
    return tmp_path


def test_gran_history_columns_from_the_input_script(run):
    c = read_contacts(run / "pairs.dump", log=run / "in.run", wall_contacts=False)
    rep = c.attrs["report"]
    assert rep["columns"]["fx"] == "-(c_f[2] + c_f[5])" and rep["dim"] == 3
    assert rep["unused"] == {"c_f[8]": "compute f pair/local: ft_mag", "c_f[9]": "compute f pair/local: vnx"}
    np.testing.assert_allclose(c[["fx", "fy", "fz"]], [[-1.25, -0.5, -2.0], [0.0, -1.0, -0.1]])
    np.testing.assert_allclose(c["fn"], [3.0, 1.0])
    assert "wall" not in c.columns


def test_user_column_sums_equal_the_log_mapping(run):
    by_log = read_contacts(run / "pairs.dump", log=run / "in.run", wall_contacts=False)
    cols = {"i": "c_p[1]", "j": "c_p[2]", "fx": ["c_f[2]", "c_f[5]"], "fy": ["c_f[3]", "c_f[6]"],
            "fz": ["c_f[4]", "c_f[7]"], "fn": "c_f[1]"}
    by_hand = read_contacts(run / "pairs.dump", columns=cols, log=None)
    np.testing.assert_array_equal(by_hand[["i", "j", "fx", "fy", "fz", "fn"]],
                                  by_log[["i", "j", "fx", "fy", "fz", "fn"]])
    assert by_hand.attrs["report"]["columns"]["fx"] == "-(c_f[2] + c_f[5])"
    # the same through the CLI's --columns syntax
    assert parse_columns("i=c_p[1],j=c_p[2],fx=c_f[2]+c_f[5]") == {"i": "c_p[1]", "j": "c_p[2]",
                                                                   "fx": ["c_f[2]", "c_f[5]"]}


def test_nothing_mapped_is_dropped_silently(run):
    p = run / "pairs.dump"
    with pytest.raises(gn.InputError, match="'bogus', which granet does not use"):
        read_contacts(p, columns={"i": "c_p[1]", "j": "c_p[2]", "bogus": "c_f[1]"}, log=None)
    with pytest.raises(gn.InputError, match="fx and fy but not fz; pass dim=2"):
        read_contacts(p, columns={"i": "c_p[1]", "j": "c_p[2]", "fx": "c_f[2]", "fy": "c_f[3]"}, log=None)
    with pytest.raises(gn.FormatError, match=r"a 3D force needs \['fx', 'fy', 'fz'\]"):
        read_contacts(p, columns={"i": "c_p[1]", "j": "c_p[2]", "fx": "c_f[2]", "fy": "c_f[3]"}, dim=3, log=None)
    with pytest.raises(gn.InputError, match=r"maps \['bx'\].*whole vectors"):
        read_contacts(p, columns={"i": "c_p[1]", "j": "c_p[2]", "bx": "c_f[2]"}, dim=3, log=None)
    c2 = read_contacts(p, columns={"i": "c_p[1]", "j": "c_p[2]", "fx": "c_f[2]", "fy": "c_f[3]"}, dim=2, log=None)
    np.testing.assert_allclose(c2[["fx", "fy"]], [[-1.0, 0.0], [0.0, -1.0]])
    # the normal part alone of a frictional pair style: a warning says the tangential part is missing
    script = SCRIPT.replace("p1 p2 p3 &\n        p4 p5", "")
    (run / "in.normal").write_text(script.replace(" c_f[5] c_f[6] c_f[7] c_f[8] c_f[9]", ""))
    dump(run / "n.dump", "ENTRIES", [r[:6] for r in ROWS], LOCAL[:6])
    with pytest.warns(gn.GranetWarning, match="normal part of the contact force only"):
        read_contacts(run / "n.dump", log=run / "in.normal", wall_contacts=False)


def test_wall_rows_from_the_fix_wall_gran_columns(run):
    walls = read_contacts(run / "atoms.dump", log=run / "in.run")
    assert walls["i"].tolist() == [7, 2] and walls["j"].tolist() == [-1, -1]
    assert walls["wall"].tolist() == ["base", "base"]
    np.testing.assert_allclose(walls[["fx", "fy", "fz"]], [[-0.1, 0.2, -3.0], [0.0, 0.0, -1.5]])  # on the wall
    # a dump local read with the log brings the wall rows of the per-atom dump beside it
    c = read_contacts(run / "pairs.dump", log=run / "in.run")
    assert (c["wall"] == "base").sum() == 2 and len(c) == 4
    assert c.attrs["report"]["wall_contacts"] == {"base": 2, "lid": 0}
    g = read_grains(run / "atoms.dump", log=run / "in.run")
    assert g["on_floor"].tolist() == [True, False, True]  # fix base is the lower plane; lid is not a floor
    # gzip: the same
    with open(run / "atoms.dump", "rb") as src, gzip.open(run / "atoms2.dump.gz", "wb") as dst:
        dst.write(src.read())
    assert read_contacts(run / "atoms2.dump.gz", log=run / "in.run")["i"].tolist() == [7, 2]


def test_wall_columns_need_the_log(run):
    with pytest.raises(gn.FormatError, match="read it with read_grains"):
        read_contacts(run / "atoms.dump", log=None)
    with pytest.raises(gn.InputError, match="needs the run's log"):
        gn.io.lammps.read_dump_walls(run / "atoms.dump", log=None)


def test_auto_log_only_when_it_names_the_dump(tmp_path):
    dump(tmp_path / "other.dump", "ENTRIES", ROWS, ["c_a[1]", "c_a[2]"] + [f"c_b[{k}]" for k in range(1, 10)])
    (tmp_path / "log.lammps").write_text("LAMMPS (29 Sep 2021)\n" + SCRIPT)
    with pytest.raises(gn.FormatError, match="cannot tell which columns"):
        read_contacts(tmp_path / "other.dump")
    dump(tmp_path / "pairs.dump", "ENTRIES", ROWS, LOCAL)
    c = read_contacts(tmp_path / "pairs.dump", wall_contacts=False)
    assert c.attrs["report"]["log"].endswith("log.lammps")


def test_cli_info_says_what_each_column_means(run, capsys):
    assert main(["info", str(run / "pairs.dump"), "--log", str(run / "in.run")]) == 0
    out = capsys.readouterr().out
    assert "fx = -(c_f[2] + c_f[5])" in out and "not used: c_f[9]" in out
    assert "contacts: 2 grain-grain, 2 grain-wall (base: 2)" in out
    assert main(["info", str(run / "pairs.dump"), "--log", str(run / "atoms.dump")]) == 0
    assert "needs:" in capsys.readouterr().out


def test_liggghts_pair_gran_local_through_its_log(tmp_path):
    (tmp_path / "in.liggghts").write_text("compute lc all pair/gran/local id force\n"
                                          "dump d all local 100 pg.dump c_lc[1] c_lc[2] c_lc[3] c_lc[4] c_lc[5] c_lc[6]\n")
    dump(tmp_path / "pg.dump", "ENTRIES", [(7, 9, 0, -2.0, -1.0, 0.5)], [f"c_lc[{k}]" for k in range(1, 7)])
    c = read_contacts(tmp_path / "pg.dump", log=tmp_path / "in.liggghts")
    assert c["i"].tolist() == [7] and c["j"].tolist() == [9]
    np.testing.assert_allclose(c[["fx", "fy", "fz"]].iloc[0], [2.0, 1.0, -0.5])  # force on particle 1
    assert c.attrs["report"]["columns_from"] == "LIGGGHTS pair/gran/local keywords"


def test_wall_contacts_file_without_wall_columns(run):
    with pytest.raises(gn.FormatError, match="this is a dump local"):
        read_contacts(run / "pairs.dump", log=run / "in.run", wall_contacts=run / "pairs.dump")
    plain = dump(run / "plain.dump", "ATOMS", [(1, 0, 0, 1, 0.5)], ["id", "x", "y", "z", "radius"])
    with pytest.raises(gn.FormatError, match="no column of .*fix ID wall/gran"):
        read_contacts(run / "pairs.dump", log=run / "in.run", wall_contacts=plain)


def test_cli_convert_with_columns_and_wall_contacts(run):
    import pandas as pd

    out = run / "out.csv"
    cols = "i=c_p[1],j=c_p[2],fx=c_f[2]+c_f[5],fy=c_f[3]+c_f[6],fz=c_f[4]+c_f[7]"
    argv = ["convert", str(run / "atoms.dump"), str(run / "pairs.dump"), "--log", str(run / "in.run"),
            "--columns", cols, "--wall-contacts", str(run / "atoms.dump"), "-o", str(out), "-q"]
    assert main(argv) == 0
    back = pd.read_csv(run / "out_contacts.csv", keep_default_na=False)
    api = read_contacts(run / "pairs.dump", log=run / "in.run")
    np.testing.assert_allclose(back[["fx", "fy", "fz"]].to_numpy(float), api[["fx", "fy", "fz"]].to_numpy())
    assert back["wall"].tolist() == ["", "", "base", "base"]
    assert main(["convert", str(run / "atoms.dump"), "--columns", "i=c_p[1]", "-o", str(out), "-q"]) == 1
    assert main(["convert", str(run / "atoms.dump"), str(run / "pairs.dump"), "--columns", "i:c_p[1]",
                 "-o", str(out), "-q"]) == 1
