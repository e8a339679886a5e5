"""gn.io.write_dump: LAMMPS text dumps read back by granet, by LAMMPS read_dump and by OVITO.

The packings and result columns are made here (random ids, results rows in another order); the
references are those arrays, compared with what each reader gives back.
"""

import shutil
import subprocess

import numpy as np
import pandas as pd
import pytest

import granet as gn


def _case(dim, periodic, seed=0, n=40):
    rng = np.random.default_rng(seed)
    L = 12.0
    xyz = rng.uniform(0, L, (n, dim))
    r = rng.uniform(0.3, 0.6, n)
    ids = rng.choice(10**6, n, replace=False) + 1
    pk = gn.Packing(xyz, r, ids=ids, box=[L] * (dim - 1) if periodic else None)
    results = pd.DataFrame({"id": ids, "layer": rng.integers(-1, 6, n), "weight": rng.exponential(2.0, n),
                            "chain": rng.random(n) < 0.3, "rattler": rng.random(n) < 0.1})
    return pk, results.iloc[rng.permutation(n)].reset_index(drop=True)


@pytest.mark.parametrize("dim,periodic", [(2, True), (2, False), (3, True), (3, False)])
def test_granet_reads_back_the_positions_and_the_columns(tmp_path, dim, periodic):
    pk, res = _case(dim, periodic)
    path = tmp_path / "grains.dump"
    gn.io.write_dump(path, pk, res, timestep=1234)
    g = gn.io.read_grains(path, log=None)
    assert g.attrs["timestep"] == 1234
    np.testing.assert_array_equal(g["id"], pk.ids)
    np.testing.assert_array_equal(g[list("xyz"[:dim])].to_numpy(), pk.centres)
    np.testing.assert_array_equal(g["r"], pk.radii)
    by_id = res.set_index("id").loc[pk.ids]
    for col in ("layer", "weight"):
        np.testing.assert_array_equal(g[col], by_id[col])
    for col in ("chain", "rattler"):  # booleans as 0/1
        np.testing.assert_array_equal(g[col], by_id[col].astype(int))
    assert (g["type"] == 1).all()
    if periodic:
        assert g.attrs["periods"] == [12.0] * (dim - 1)
    else:
        assert "periods" not in g.attrs
    pk2, _, _ = gn.io.from_tables(g)
    np.testing.assert_array_equal(pk2.centres, pk.centres)


def test_grain_results_table_goes_in_as_it_is(tmp_path):
    pk = gn.Packing([[0.0, 1.0], [2.0, 1.0], [1.0, 1.0 + 3 ** 0.5]], 1.0, ids=[7, 8, 9])
    prop = gn.propagate(gn.transmission(pk, gn.contacts(pk)))
    res = gn.io.grain_results(pk, prop)
    gn.io.write_dump(tmp_path / "g.dump", pk, res)
    head = (tmp_path / "g.dump").read_text().splitlines()[8]
    assert head == "ITEM: ATOMS id type x y z radius w0 on_floor weight floor unsupported"
    g = gn.io.read_grains(tmp_path / "g.dump", log=None)
    np.testing.assert_array_equal(g["weight"], prop.weights)
    np.testing.assert_array_equal(g["floor"], prop.floor)


def test_several_frames_by_append_are_the_frames_of_the_file(tmp_path):
    path = tmp_path / "run.dump"
    cases = [_case(2, True, seed=s) for s in range(3)]
    for k, (pk, res) in enumerate(cases):
        gn.io.write_dump(path, pk, res, timestep=100 * k, append=k > 0)
    assert gn.io.frames(path) == [0, 100, 200]
    for f, (pk, _) in zip(gn.io.iter_frames(path), cases):
        np.testing.assert_array_equal(f.packing.ids, pk.ids)
        np.testing.assert_array_equal(f.packing.centres, pk.centres)
    # without append, the file is replaced
    gn.io.write_dump(path, *cases[0], timestep=5)
    assert gn.io.frames(path) == [5]


def test_bad_arguments_name_the_problem_and_leave_the_file(tmp_path):
    pk, res = _case(2, False)
    path = tmp_path / "g.dump"
    gn.io.write_dump(path, pk, res, timestep=10)
    before = path.read_bytes()
    with pytest.raises(gn.InputError, match="ends at timestep 10; append a later one"):
        gn.io.write_dump(path, pk, res, timestep=10, append=True)
    with pytest.raises(gn.InputError, match="results has 39 rows, the packing 40"):
        gn.io.write_dump(path, pk, res.iloc[1:])
    with pytest.raises(gn.InputError, match="no row for grain id"):
        gn.io.write_dump(path, pk, res.assign(id=res["id"] + 10**7))
    with pytest.raises(gn.InputError, match="column 'name' is not numeric"):
        gn.io.write_dump(path, pk, res.assign(name="a"))
    with pytest.raises(gn.InputError, match="cannot be a dump column"):
        gn.io.write_dump(path, pk, res.rename(columns={"layer": "my layer"}))
    with pytest.raises(gn.InputError, match="timestep must be an integer"):
        gn.io.write_dump(path, pk, timestep=-1)
    with pytest.raises(gn.InputError, match="box must hold"):
        gn.io.write_dump(path, pk, box=[[0, 1]])
    assert path.read_bytes() == before
    (tmp_path / "t.csv").write_text("id,x,y,r\n")
    with pytest.raises(gn.InputError, match="not a LAMMPS dump"):
        gn.io.write_dump(tmp_path / "t.csv", pk, append=True)


_READ_DUMP = """units lj
dimension {dim}
atom_style sphere
boundary {boundary}
region box block 0 1 0 1 {zbox}
create_box 1 box
read_dump in.dump {step} {fields} box yes add keep
write_dump all custom out.dump id x y z modify sort id format float %.17g
"""


@pytest.mark.parametrize("dim,periodic", [(2, True), (3, False)])
def test_lammps_read_dump_reads_the_positions_back(tmp_path, dim, periodic):
    lmp = shutil.which("lmp")
    if lmp is None:
        pytest.skip("LAMMPS (lmp, Debian package lammps) is not installed")
    pk, res = _case(dim, periodic)
    gn.io.write_dump(tmp_path / "in.dump", pk, res, timestep=10)
    gn.io.write_dump(tmp_path / "in.dump", *_case(dim, periodic, seed=1), timestep=20, append=True)
    boundary = ("p" if periodic else "f") + (" f p" if dim == 2 else " p f" if periodic else " f f")
    script = _READ_DUMP.format(dim=dim, boundary=boundary, step=10, fields="x y" if dim == 2 else "x y z",
                               zbox="-0.5 0.5" if dim == 2 else "0 1")
    (tmp_path / "in.read").write_text(script)
    out = subprocess.run([lmp, "-in", "in.read", "-log", "none", "-screen", "none"], cwd=tmp_path,
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stdout + out.stderr
    lines = (tmp_path / "out.dump").read_text().splitlines()
    assert lines[1] == "10" and int(lines[3]) == pk.n
    box = np.array([[float(v) for v in s.split()] for s in lines[5:8]])
    rows = np.array([s.split() for s in lines[9:]], float)
    order = np.argsort(pk.ids)
    np.testing.assert_array_equal(rows[:, 0].astype(np.int64), pk.ids[order])
    np.testing.assert_array_equal(rows[:, 1:1 + dim], pk.centres[order])
    lo = (pk.centres - pk.radii[:, None]).min(axis=0)
    hi = (pk.centres + pk.radii[:, None]).max(axis=0)
    for a in range(dim):
        want = (0.0, 12.0) if periodic and a < dim - 1 else (lo[a], hi[a])
        np.testing.assert_array_equal(box[a], want)


def test_ovito_reads_the_positions_radii_and_columns(tmp_path):
    pytest.importorskip("ovito", reason="OVITO's Python module (pip install granet[ovito]) is not installed")
    from ovito.io import import_file

    cases = [_case(2, True, seed=s) for s in range(2)]
    path = tmp_path / "g.dump"
    for k, (pk, res) in enumerate(cases):
        gn.io.write_dump(path, pk, res, timestep=10 * k, append=k > 0)
    pipeline = import_file(str(path))
    assert pipeline.source.num_frames == 2
    for k, (pk, res) in enumerate(cases):
        data = pipeline.compute(k)
        p = data.particles
        ids = np.asarray(p["Particle Identifier"])
        np.testing.assert_array_equal(ids, pk.ids)
        # OVITO's number parser is not correctly rounded: within a few ulp of the 17 digits written
        np.testing.assert_allclose(np.asarray(p.positions)[:, :2], pk.centres, rtol=1e-15, atol=0)
        np.testing.assert_array_equal(np.asarray(p.positions)[:, 2], 0.0)
        radius = np.asarray(p["Radius"])  # OVITO keeps radii in single precision
        assert radius.dtype == np.float32
        np.testing.assert_allclose(radius, pk.radii, rtol=np.finfo(np.float32).eps, atol=0)
        by_id = res.set_index("id").loc[pk.ids]
        np.testing.assert_allclose(np.asarray(p["weight"]), by_id["weight"], rtol=1e-15, atol=0)
        for col in ("layer", "chain", "rattler"):
            np.testing.assert_array_equal(np.asarray(p[col]), by_id[col].astype(int))
        assert tuple(data.cell.pbc) == (True, False, True)
        np.testing.assert_array_equal(np.asarray(data.cell[...])[0, :], [12.0, 0.0, 0.0, 0.0])


from hypothesis import given, settings, strategies as st  # noqa: E402

_coord = st.floats(-1e6, 1e6, allow_nan=False, allow_infinity=False)


@settings(max_examples=30, deadline=None)
@given(st.lists(st.tuples(_coord, _coord, st.floats(1e-6, 1e3)), min_size=1, max_size=12),
       st.integers(0, 2**62), st.randoms(use_true_random=False))
def test_any_packing_reads_back_exactly(tmp_path_factory, rows, timestep, rnd):
    """17 significant digits: every double comes back as it was, whatever the ids' order."""
    xy = np.array([r[:2] for r in rows])
    r = np.array([r[2] for r in rows])
    ids = np.array(rnd.sample(range(1, 10**9), len(rows)))
    pk = gn.Packing(xy, r, ids=ids)
    path = tmp_path_factory.mktemp("dump") / "g.dump"
    gn.io.write_dump(path, pk, pd.DataFrame({"id": ids[::-1], "v": xy[::-1, 0] / 3.0}), timestep=timestep)
    g = gn.io.read_grains(path, log=None)
    assert g.attrs["timestep"] == timestep
    np.testing.assert_array_equal(g["id"], ids)
    np.testing.assert_array_equal(g[["x", "y"]].to_numpy(), xy)
    np.testing.assert_array_equal(g["r"], r)
    np.testing.assert_array_equal(g["v"], xy[:, 0] / 3.0)


def test_one_file_per_frame_reads_back_as_a_glob(tmp_path):
    cases = [_case(2, True, seed=s) for s in range(3)]
    for k, (pk, res) in enumerate(cases):
        gn.io.write_dump(tmp_path / f"frame_{500 * k}.dump", pk, res, timestep=500 * k)
    got = list(gn.io.iter_frames(tmp_path / "frame_*.dump"))
    assert [f.label for f in got] == [0, 500, 1000]
    for f, (pk, _) in zip(got, cases):
        np.testing.assert_array_equal(f.packing.centres, pk.centres)
