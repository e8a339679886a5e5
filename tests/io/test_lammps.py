"""LAMMPS / LIGGGHTS dumps: the committed real run and synthetic edge cases."""

from pathlib import Path

import numpy as np
import pytest

import granet as gn
from granet.io import frames, from_tables, read_contacts, read_grains

RUN = Path(__file__).parents[1] / "data" / "lammps"


def write(path, text):
    path.write_text(text)
    return path


def _run_tables(timestep=None):
    g = read_grains(RUN / "grains.dump", timestep=timestep)
    c = read_contacts(RUN / "contacts.dump", timestep=timestep)
    floor = (g["type"] == 2).to_numpy()
    g = g.assign(on_floor=floor, mass=np.where(floor, 0.0, g["mass"]))  # floor disks: no own weight
    return g, c


def test_real_run_timesteps_and_counts():
    assert frames(RUN / "grains.dump") == [700000, 701000, 702000]
    assert frames(RUN / "contacts.dump") == [700000, 701000, 702000]
    g, c = _run_tables()
    assert len(g) == 320 and g.attrs["timestep"] == 702000 and g.attrs["periods"] == [20.0]
    assert g.columns.tolist()[:5] == ["id", "x", "y", "r", "mass"]
    assert len(c) == 772 and c.columns.tolist() == ["i", "j", "fx", "fy", "dist"]
    g0 = read_grains(RUN / "grains.dump", timestep=700000)
    assert g0.attrs["timestep"] == 700000
    with pytest.raises(gn.InputError, match="no timestep 5"):
        read_grains(RUN / "grains.dump", timestep=5)


def test_measured_transmission_reproduces_the_dem_floor_forces():
    g, c = _run_tables()
    pk, K, forces = from_tables(g, c)
    assert pk.box.tolist() == [20.0] and int(pk.on_floor.sum()) == 20
    # pair/local distances agree with the geometry (minimum image across x)
    np.testing.assert_allclose(np.linalg.norm(pk.displacement(K.pairs[:, 0], K.pairs[:, 1]), axis=1),
                               c["dist"].loc[K.attrs["row"]].to_numpy(), atol=1e-7)  # %.10g
    T = gn.transmission(pk, K, rule="measured", forces=forces)
    assert len(T.report.negative_forces) == 0  # frictionless repulsive contacts
    res = gn.propagate(T)
    # the DEM's support force on each floor disk: the vertical contact forces it receives
    fy = np.zeros(pk.n)
    np.add.at(fy, K.pairs[:, 1], forces[:, 1])
    np.add.at(fy, K.pairs[:, 0], -forces[:, 1])
    floor = np.flatnonzero(pk.on_floor)
    dem = -fy[floor]
    # the run's static residual: net vertical force on each mobile disk, from the dumped data
    residual = np.abs(fy - pk.weights)[~pk.on_floor].sum()
    assert residual < 1e-6 * pk.weights.sum()
    assert np.abs(res.floor[floor] - dem).sum() <= residual
    assert res.unsupported.sum() == 0
    np.testing.assert_allclose(res.floor.sum(), pk.weights.sum(), rtol=1e-12)
    # and the per-atom forces LAMMPS dumped are that small too (the deposit is static)
    assert np.abs(g.loc[~g["on_floor"], ["fx", "fy"]].to_numpy()).sum() < 1e-6


HEAD = "ITEM: TIMESTEP\n{t}\nITEM: NUMBER OF {kind}\n{n}\nITEM: BOX BOUNDS {flags}\n{box}ITEM: {kind2} {cols}\n"


def dump(t, kind, rows, cols, flags="pp ff pp", box="0 10\n0 20\n-0.5 0.5\n"):
    kind2 = "ATOMS" if kind == "ATOMS" else "ENTRIES"
    text = HEAD.format(t=t, kind=kind, n=len(rows), flags=flags, box=box, kind2=kind2, cols=" ".join(cols))
    return text + "".join(" ".join(map(str, r)) + "\n" for r in rows)


def test_any_column_order_scaled_and_tilted_box(tmp_path):
    rows = [(0.6, 0.25, 3, 0.5, 1.0), (0.1, 0.5, 1, 0.5, 2.0)]
    text = dump(0, "ATOMS", rows, ["xs", "ys", "id", "radius", "mass"], flags="xy xz yz pp ff pp",
                box="-2 10 2\n0 20 0\n-0.5 0.5 0\n")
    g = read_grains(write(tmp_path / "a.dump", text))
    # xlo = -2 - min(0, 2) = -2, xhi = 10 - max(0, 2) = 8: lx = 10; x = xlo + xs lx + ys xy
    np.testing.assert_allclose(g["x"], [-2 + 6 + 0.25 * 2, -2 + 1 + 0.5 * 2])
    np.testing.assert_allclose(g["y"], [5.0, 10.0])
    assert g["id"].tolist() == [3, 1] and "periods" not in g.attrs  # tilted: no simple periods
    text = dump(0, "ATOMS", [(1, 0.5, 2.0, 4.0, 0.3)], ["id", "diameter", "x", "y", "z"])
    g3 = read_grains(write(tmp_path / "b.dump", text))
    assert g3.columns.tolist() == ["id", "x", "y", "r"]  # constant z: 2D
    np.testing.assert_allclose(g3["r"], [0.25])
    g3 = read_grains(tmp_path / "b.dump", dim=3)
    assert g3.columns.tolist() == ["id", "x", "y", "z", "r"]


def test_dump_local_recognition_mapping_and_float_ids(tmp_path):
    cols = ["c_p[1]", "c_p[2]", "c_f[1]", "c_f[2]", "c_f[3]", "c_f[4]"]
    ok = dump(5, "ENTRIES", [(1, 2, 0.9, 1.0, -2.0, 0.0), (2, 3, 0.95, 0.0, 3.0, 0.0)], cols)
    c = read_contacts(write(tmp_path / "ok.dump", ok))
    assert c.columns.tolist() == ["i", "j", "fx", "fy", "dist"]
    np.testing.assert_allclose(c[["fx", "fy"]], [[-1.0, 2.0], [0.0, -3.0]])  # force on i -> by i on j
    c2 = read_contacts(tmp_path / "ok.dump", columns={"i": "c_p[2]", "j": "c_p[1]", "fn": "c_f[1]"})
    assert c2["i"].tolist() == [2, 3] and c2["fn"].tolist() == [0.9, 0.95]
    big = dump(5, "ENTRIES", [("1.23457e+06", 2, 0.9, 1.0, -2.0, 0.0)], cols)
    with pytest.raises(gn.FormatError, match=r"line 10: atom id '1.23457e\+06'.*dump_modify"):
        read_contacts(write(tmp_path / "big.dump", big))
    odd = dump(5, "ENTRIES", [(1, 2, 0.5, 1.0)], ["c_a[1]", "c_b[1]", "c_b[2]", "c_c[1]"])
    with pytest.raises(gn.FormatError, match="cannot tell which columns"):
        read_contacts(write(tmp_path / "odd.dump", odd))
    with pytest.raises(gn.FormatError, match="atom dump"):
        read_contacts(RUN / "grains.dump")


def test_malformed_dumps(tmp_path):
    good = dump(0, "ATOMS", [(1, 0, 1, 0, 0.5), (2, 1, 1, 0, 0.5)], ["id", "x", "y", "z", "radius"])
    lines = good.splitlines(keepends=True)
    with pytest.raises(gn.FormatError, match=r"line 11: .*only 1 lines \(truncated"):
        read_grains(write(tmp_path / "t.dump", "".join(lines[:-1])))
    with pytest.raises(gn.FormatError, match=r"line 10: fewer values"):
        read_grains(write(tmp_path / "s.dump", "".join(lines[:-2]) + "1 0 1\n" + lines[-1]))
    with pytest.raises(gn.FormatError, match=r"line 11: grain id 1 is duplicated"):
        read_grains(write(tmp_path / "d.dump", good.replace("\n2 1 1", "\n1 1 1")))
    with pytest.raises(gn.FormatError, match=r"line 10: coordinate x .*'abc'"):
        read_grains(write(tmp_path / "n.dump", good.replace("\n1 0 1", "\n1 abc 1")))
    with pytest.raises(gn.FormatError, match=r"line 6: box bounds"):
        read_grains(write(tmp_path / "b.dump", good.replace("0 10\n", "0\n")))
    with pytest.raises(gn.FormatError, match="not a LAMMPS dump"):
        read_grains(write(tmp_path / "x.dump", "hello\n" + good), format="lammps")
    with pytest.raises(gn.FormatError, match="more than the 2 announced"):
        read_grains(write(tmp_path / "m.dump", good + "3 1 1 0 0.5\n"))


def test_liggghts_pair_gran_local_fixed_order(tmp_path):
    # default keywords: pos(6) vel(6) id(3) force(3) torque(3) history(3) contactArea(1) = 25 columns
    row = [0, 0, 0, 1, 0.5, 0,   0, 0, 0, 0, 0, 0,   7, 9, 0,   -2.0, -1.0, 0,   0, 0, 0,   0, 0, 0,  0.1]
    text = dump(100, "ENTRIES", [row], [f"c_1[{k}]" for k in range(1, 26)])
    c = read_contacts(write(tmp_path / "l.dump", text), format="liggghts")
    assert c["i"].tolist() == [7] and c["j"].tolist() == [9] and c["periodic"].tolist() == [0]
    np.testing.assert_allclose(c[["fx", "fy"]].iloc[0], [2.0, 1.0])  # by particle 1 on 2
    np.testing.assert_allclose(c[["bx", "by"]].iloc[0], [1.0, 0.5])  # pos2 - pos1
    text = dump(100, "ENTRIES", [[7, 9, 0, -2.0, -1.0, 0.0]], [f"c_1[{k}]" for k in range(1, 7)])
    c = read_contacts(write(tmp_path / "l2.dump", text), format="liggghts", keywords=("force", "id"))
    np.testing.assert_allclose(c[["fx", "fy"]].iloc[0], [2.0, 1.0])
    with pytest.raises(gn.FormatError, match="do not fit"):
        read_contacts(tmp_path / "l2.dump", format="liggghts", keywords=("force", "id", "pos"))


def test_timestep_without_contacts(tmp_path):
    cols = ["c_p[1]", "c_p[2]", "c_f[1]", "c_f[2]", "c_f[3]"]
    text = dump(0, "ENTRIES", [], cols) + dump(10, "ENTRIES", [(1, 2, 0.5, -1.0, 0.0)], cols)
    p = write(tmp_path / "z.dump", text)
    assert frames(p) == [0, 10]
    with pytest.warns(gn.GranetWarning, match=r"z.dump' timestep 0: no contact rows"):
        empty = read_contacts(p, timestep=0)
    assert len(empty) == 0 and {"i", "j"} <= set(empty.columns)
    c = read_contacts(p)
    assert c[["i", "j"]].values.tolist() == [[1, 2]]
    g = read_grains(write(tmp_path / "g.dump", dump(3, "ATOMS", [(1, 0.0, 1.0, 0.0, 1.0), (2, 2.0, 1.0, 0.0, 1.0)],
                                                   ["id", "x", "y", "z", "radius"])))
    pk, K, forces = from_tables(g, empty)
    assert K.n_pairs == 0 and forces.shape == (0, 2)
    pk, K, forces = from_tables(g, c)
    np.testing.assert_allclose(forces, [[-0.5, 1.0]])


IMAX = 2 ** 63 - 1


@pytest.mark.parametrize("kind", ["ATOMS", "ENTRIES"])
@pytest.mark.parametrize("text", [str(IMAX + 1), str(-IMAX - 2), str(2 ** 64 - 1), "1" + "0" * 23,
                                  "+" + str(IMAX + 1), "-000" + str(IMAX + 2)])
def test_ids_beyond_64_bits_are_refused_naming_the_line(tmp_path, kind, text):
    """Whatever dtype pandas gives the column (int, uint64, object, float when another id is printed
    as 3.0), an id outside [-2**63, 2**63) is refused, never wrapped or saturated."""
    for other in ("3", "3.0"):
        if kind == "ATOMS":
            rows, cols = [(other, 0, 1, 0, 0.5), (text, 1, 1, 0, 0.5)], ["id", "x", "y", "z", "radius"]
        else:
            rows, cols = [(1, other, 0, 1, 0), (1, text, 0, 1, 0)], ["c_A[1]", "c_A[2]", "c_B[1]", "c_B[2]", "c_B[3]"]
        p = write(tmp_path / "big.dump", dump(0, kind, rows, cols))
        with pytest.raises(gn.FormatError, match=rf"big.dump' line 11: .*{abs(int(text))}.*64-bit"):
            (read_grains if kind == "ATOMS" else read_contacts)(p)


@pytest.mark.parametrize("other", ["3", "3.0"])
def test_ids_at_the_64_bit_limits_are_read_exactly(tmp_path, other):
    cols = ["c_A[1]", "c_A[2]", "c_B[1]", "c_B[2]", "c_B[3]"]
    rows = [(other, IMAX, 0, 1, 0), (other, "-" + str(IMAX + 1), 0, 1, 0), (other, "+0012", 0, 1, 0)]
    c = read_contacts(write(tmp_path / "edge.dump", dump(0, "ENTRIES", rows, cols)))
    assert c["j"].tolist() == [IMAX, -IMAX - 1, 12] and c["i"].tolist() == [3, 3, 3]


def test_float_printed_ids_too_large_to_be_exact_are_refused(tmp_path):
    cols = ["c_A[1]", "c_A[2]", "c_B[1]", "c_B[2]", "c_B[3]"]
    rows = [(1, 3, 0, 1, 0), (1, f"{2 ** 53 + 1}.0", 0, 1, 0)]  # a float cannot hold 2**53 + 1
    with pytest.raises(gn.FormatError, match=r"line 11: atom id '9007199254740993.0'.*exact"):
        read_contacts(write(tmp_path / "f.dump", dump(0, "ENTRIES", rows, cols)))
