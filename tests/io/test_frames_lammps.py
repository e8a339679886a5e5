"""The LAMMPS-made sequence tests/data/lammps/shear2d (26 frames of a slowly compressed frictional
packing) read frame by frame by gn.io.iter_frames, against the raw dump text read here with plain
Python: per-frame grain and contact counts, contacts made / kept / broken between frames (by the
unordered pair of grain ids; the first frame against an empty one), and the wall forces.
"""

import gzip
import shutil
from pathlib import Path

import numpy as np
import pytest

import granet as gn

RUN = Path(__file__).resolve().parents[1] / "data" / "lammps" / "shear2d"


def _snapshots(path):
    """[(timestep, columns, rows as lists of strings)] of a (gzipped) dump, plain Python."""
    opener = gzip.open if str(path).endswith(".gz") else open
    with opener(path, "rt") as fh:
        lines = fh.read().splitlines()
    out, k = [], 0
    while k < len(lines):
        assert lines[k] == "ITEM: TIMESTEP"
        t, n = int(lines[k + 1]), int(lines[k + 3])
        cols = lines[k + 8].split()[2:]
        out.append((t, cols, [s.split() for s in lines[k + 9:k + 9 + n]], lines[k:k + 9]))
        k += 9 + n
    return out


def _raw_contacts(path):
    """{timestep: set of unordered (i, j)} from the dump local's c_pl[1], c_pl[2] columns."""
    out = {}
    for t, cols, rows, _ in _snapshots(path):
        a, b = cols.index("c_pl[1]"), cols.index("c_pl[2]")
        out[t] = {tuple(sorted((int(r[a]), int(r[b])))) for r in rows}
    return out


def _transitions(seq):
    """[(contacts, kept, made, broken)] of a sequence of pair sets, the first against an empty set."""
    out, prev = [], set()
    for s in seq:
        out.append((len(s), len(s & prev), len(s - prev), len(prev - s)))
        prev = s
    return out


def _pairs(frame):
    ids = frame.packing.ids
    return {tuple(sorted(map(int, ids[p]))) for p in frame.contacts.pairs}


@pytest.fixture(scope="module")
def raw():
    grains = _snapshots(RUN / "grains.dump.gz")
    return {"grains": grains, "contacts": _raw_contacts(RUN / "contacts.dump.gz")}


def test_the_fixture_is_a_sequence_of_20_to_50_frames_with_changing_contacts(raw):
    steps = [t for t, *_ in raw["grains"]]
    assert 20 <= len(steps) <= 50 and steps == list(raw["contacts"])
    tr = _transitions(raw["contacts"][t] for t in steps)
    assert sum(m for _, _, m, _ in tr[1:]) > 50 and sum(b for *_, b in tr[1:]) > 50  # it rearranges


def test_per_frame_counts_and_made_kept_broken_equal_the_raw_text(raw):
    frames = list(gn.io.iter_frames(RUN / "grains.dump.gz", RUN / "contacts.dump.gz"))
    steps = [t for t, *_ in raw["grains"]]
    assert [f.label for f in frames] == steps
    for f, (t, cols, rows, _) in zip(frames, raw["grains"]):
        assert sorted(map(int, f.packing.ids)) == sorted(int(r[cols.index("id")]) for r in rows)
        assert _pairs(f) == raw["contacts"][t]
    assert _transitions(_pairs(f) for f in frames) == _transitions(raw["contacts"][t] for t in steps)


def test_wall_forces_of_each_frame_are_the_dumped_ones(raw):
    """The floor's and the top wall's force on each grain (f_floor[2..3] + f_top[2..3] where their
    contact flag is 1) summed over the packing, frame by frame."""
    frames = gn.io.iter_frames(RUN / "grains.dump.gz", RUN / "contacts.dump.gz")
    for f, (t, cols, rows, _) in zip(frames, raw["grains"]):
        total = np.zeros(2)
        for r in rows:
            for w in ("floor", "top"):
                if float(r[cols.index(f"f_{w}[1]")]) == 1:
                    total += [float(r[cols.index(f"f_{w}[2]")]), float(r[cols.index(f"f_{w}[3]")])]
        np.testing.assert_allclose(f.contacts.wall_forces.sum(axis=0), total, rtol=1e-9, atol=1e-9)
        on_floor = {int(r[0]) for r in rows if float(r[cols.index("f_floor[1]")]) == 1}
        assert set(map(int, f.packing.ids[f.packing.on_floor])) == on_floor


def _permuted_copy(tmp_path, rng, drop=None):
    """The run with its atom ids renumbered (one random map for the whole run) and the rows of each
    snapshot shuffled, written as LAMMPS would with other ids and another atom order; ``drop``: a
    (file, timestep) to leave out."""
    ids = sorted({int(r[0]) for _, _, rows, _ in _snapshots(RUN / "grains.dump.gz") for r in rows})
    new = dict(zip(ids, (int(v) for v in rng.choice(10**7, len(ids), replace=False) + 1)))
    for name, id_cols in (("grains", ("id",)), ("contacts", ("c_pl[1]", "c_pl[2]"))):
        text = []
        for t, cols, rows, head in _snapshots(RUN / f"{name}.dump.gz"):
            if drop == (name, t):
                continue
            ks = [cols.index(c) for c in id_cols]
            for r in rows:
                for k in ks:
                    r[k] = str(new[int(r[k])])
            text += head + [" ".join(rows[q]) for q in rng.permutation(len(rows))]
        (tmp_path / f"{name}.dump").write_text("\n".join(text) + "\n")
    shutil.copy(RUN / "log.lammps", tmp_path / "log.lammps")
    return tmp_path / "grains.dump", tmp_path / "contacts.dump", new


def test_permuted_ids_and_shuffled_rows_give_the_same_sequence(raw, tmp_path):
    g, c, new = _permuted_copy(tmp_path, np.random.default_rng(27))
    frames = list(gn.io.iter_frames(g, c, log=tmp_path / "log.lammps"))
    steps = [t for t, *_ in raw["grains"]]
    assert [f.label for f in frames] == steps
    for f in frames:
        assert _pairs(f) == {tuple(sorted((new[i], new[j]))) for i, j in raw["contacts"][f.label]}
    assert _transitions(_pairs(f) for f in frames) == _transitions(raw["contacts"][t] for t in steps)


@pytest.mark.parametrize("name", ["grains", "contacts"])
def test_a_timestep_missing_in_one_dump_is_a_clear_error(tmp_path, name):
    g, c, _ = _permuted_copy(tmp_path, np.random.default_rng(1), drop=(name, 52000))
    with pytest.raises(gn.FormatError, match=r"timestep 52000 is in .* but not in ") as err:
        gn.io.iter_frames(g, c)
    assert str(g) in str(err.value) and str(c) in str(err.value)
    assert str(tmp_path / f"{name}.dump") in str(err.value).split("but not in")[1]


def test_the_data_file_is_the_packing_of_the_last_dump_frame(raw):
    """``write_data final.data`` ran at the last dumped timestep: granet's data-file reader gives the
    grains of the last frame (the dump prints 10 digits, the data file 17), and from the log the
    same weights and periods."""
    data = gn.io.read_grains(RUN / "final.data.gz")
    t, cols, rows, _ = raw["grains"][-1]
    assert gzip.open(RUN / "final.data.gz", "rt").readline().rstrip().endswith(f"timestep = {t}")
    dump = {int(r[0]): [float(r[cols.index(c)]) for c in ("x", "y", "radius", "mass")] for r in rows}
    assert sorted(data["id"]) == sorted(dump)
    ref = np.array([dump[int(i)] for i in data["id"]])
    np.testing.assert_allclose(data[["x", "y", "r", "mass"]].to_numpy(), ref, rtol=1e-9, atol=1e-9)
    last = next(gn.io.iter_frames(RUN / "grains.dump.gz", RUN / "contacts.dump.gz", frames=[t]))
    pk, _, _ = gn.io.from_tables(data)
    order = {int(i): k for k, i in enumerate(pk.ids)}
    rows_ = [order[int(i)] for i in last.packing.ids]
    np.testing.assert_allclose(pk.centres[rows_], last.packing.centres, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(pk.weights[rows_], last.packing.weights, rtol=1e-9)
    assert list(pk.box) == list(last.packing.box) == [19.5]


def test_cli_log_alone_equals_explicit_columns_on_the_last_frame(tmp_path):
    """``granet analyze grains contacts --log log.lammps`` with no other option reads the last frame
    of the sequence as the explicit column map (pair/local dist fx fy fz p1 p2 p3 p10 p11: the
    normal plus the tangential force) and ``--down`` do."""
    from granet.cli import main

    base = [str(RUN / "grains.dump.gz"), str(RUN / "contacts.dump.gz"), "--log", str(RUN / "log.lammps"),
            "--quiet", "--no-fragility", "--n-boot", "0"]
    assert main(["analyze", *base, "-o", str(tmp_path / "a")]) == 0
    cols = "i=c_pl[1],j=c_pl[2],fx=c_pf[2]+c_pf[5],fy=c_pf[3]+c_pf[6],fz=c_pf[4]+c_pf[7]"
    assert main(["analyze", *base, "--columns", cols, "--down", "0,-1", "-o", str(tmp_path / "b")]) == 0
    import pandas as pd

    for table in ("grains.csv", "model_vs_measured.csv"):
        a, b = pd.read_csv(tmp_path / "a" / table), pd.read_csv(tmp_path / "b" / table)
        pd.testing.assert_frame_equal(a, b, check_exact=False, rtol=1e-9)
    g = pd.read_csv(tmp_path / "a" / "grains.csv")
    assert len(g) == 255 and int(g["on_floor"].sum()) == 17


@pytest.mark.parametrize("wall_flag", [None, "all"])
def test_the_logs_thresholded_wall_dump_gives_the_wall_forces(wall_flag):
    """walldump2d: the floor contacts are in their own dump, written with ``dump_modify thresh
    f_floor[1] > 0.5`` (no flag column). Through the log, every row of it is a floor contact, as
    ``wall_flag="all"`` says explicitly; their forces are the ones dumped."""
    run = RUN.parent / "walldump2d"
    kw = {} if wall_flag is None else {"wall_flag": wall_flag}
    (f,) = gn.io.iter_frames(run / "grains.dump.gz", run / "contacts.dump.gz", log=run / "log.lammps", **kw)
    (t, cols, rows, _), = _snapshots(run / "wallcontacts.dump.gz")
    assert f.label == t
    ids = {int(r[0]) for r in rows}
    force = np.array([[float(r[cols.index("f_floor[2]")]), float(r[cols.index("f_floor[3]")])] for r in rows])
    assert set(map(int, f.packing.ids[f.packing.on_floor])) == ids
    np.testing.assert_allclose(f.contacts.wall_forces.sum(axis=0), force.sum(axis=0), rtol=1e-10)
