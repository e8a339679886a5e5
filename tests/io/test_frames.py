"""gn.io.iter_frames: every frame of a dump pair, a PeGS frame table or per-frame files, one at a time.

The references are the arrays each test writes into the files itself (or the raw text of the real
data read with plain Python): no granet code computes an expected value.
"""

import gc
import gzip
import weakref

import numpy as np
import pytest

import granet as gn
import granet.io._lammps as glammps
import granet.io._lammps_contacts as gcontacts

HEAD = "ITEM: TIMESTEP\n{t}\nITEM: NUMBER OF {kind}\n{n}\nITEM: BOX BOUNDS ff ff pp\n0 {w}\n0 {h}\n-0.5 0.5\n"


def _run(rng, nframes=5, side=6, ids=None):
    """A ``side x side`` lattice of unit disks (spacing 2: neighbours touch), jittered along x per
    frame; each frame's contacts a random subset of the lattice's neighbour pairs. Ids: ``ids``
    (default 1..N). Returns per frame (timestep, ids, xy, set of pairs, {pair: force on i})."""
    n = side * side
    ids = np.arange(1, n + 1) if ids is None else np.asarray(ids)
    ij = np.array([(a, a + 1) for a in range(n) if (a + 1) % side] + [(a, a + side) for a in range(n - side)])
    lattice = 2.0 * np.column_stack([np.arange(n) % side, np.arange(n) // side]) + 1.0
    out = []
    for k in range(nframes):
        xy = lattice + np.column_stack([rng.uniform(-1e-3, 1e-3, n), np.zeros(n)])
        keep = ij[rng.random(len(ij)) < 0.6]
        forces = {(int(ids[a]), int(ids[b])): rng.uniform(0.1, 1.0) for a, b in keep}
        out.append((1000 * k, ids, xy, set(forces), forces))
    return out


def _write(tmp_path, run, rng, drop=None, shuffle=True):
    """The run as LAMMPS writes it: a dump custom and a dump local (property/local patom1 patom2 +
    pair/local fx fy fz, the force on atom 1), rows in a random order per frame when ``shuffle``;
    ``drop=("grains"|"contacts", timestep)`` leaves that snapshot out of that file."""
    g, c = [], []
    w = h = 2.0 * int(np.sqrt(len(run[0][1])))
    for t, ids, xy, pairs, forces in run:
        order = rng.permutation(len(ids)) if shuffle else np.arange(len(ids))
        if drop != ("grains", t):
            g.append(HEAD.format(t=t, kind="ATOMS", n=len(ids), w=w, h=h) + "ITEM: ATOMS id type x y z radius\n"
                     + "".join(f"{ids[a]} 1 {xy[a, 0]:.17g} {xy[a, 1]:.17g} 0 1\n" for a in order))
        rows = [(i, j, f) for (i, j), f in forces.items()]
        rows = [rows[k] for k in (rng.permutation(len(rows)) if shuffle else range(len(rows)))]
        pos = {int(i): xy[a] for a, i in enumerate(ids)}
        lines = []
        for i, j, f in rows:  # force on i: along the unit vector from j to i (repulsive)
            u = (pos[i] - pos[j]) / np.linalg.norm(pos[i] - pos[j])
            lines.append(f"{i} {j} {f * u[0]:.17g} {f * u[1]:.17g} 0\n")
        if drop != ("contacts", t):
            c.append(HEAD.format(t=t, kind="ENTRIES", n=len(rows), w=w, h=h)
                     + "ITEM: ENTRIES c_pl[1] c_pl[2] c_pf[1] c_pf[2] c_pf[3]\n" + "".join(lines))
    (tmp_path / "grains.dump").write_text("".join(g))
    (tmp_path / "contacts.dump").write_text("".join(c))
    return tmp_path / "grains.dump", tmp_path / "contacts.dump"


def _pairs(frame):
    ids = frame.packing.ids
    return {tuple(sorted(map(int, ids[p]))) for p in frame.contacts.pairs}


@pytest.mark.parametrize("permuted", [False, True])
def test_every_frame_of_a_dump_pair_is_the_one_written(tmp_path, permuted):
    rng = np.random.default_rng(27)
    ids = rng.choice(10**6, 36, replace=False) + 5 if permuted else None
    run = _run(rng, ids=ids)
    g, c = _write(tmp_path, run, rng, shuffle=permuted)
    got = list(gn.io.iter_frames(g, c))
    assert [f.label for f in got] == [t for t, *_ in run]
    for f, (t, ids_, xy, pairs, forces) in zip(got, run):
        assert isinstance(f, gn.io.Frame)
        order = {int(i): a for a, i in enumerate(ids_)}
        rows = [order[int(i)] for i in f.packing.ids]
        assert sorted(map(int, f.packing.ids)) == sorted(map(int, ids_))
        np.testing.assert_array_equal(f.packing.centres, xy[rows])
        assert _pairs(f) == {tuple(sorted(p)) for p in pairs}
        # the force magnitude of each contact is the one written
        mag = {tuple(sorted(map(int, f.packing.ids[p]))): float(np.linalg.norm(v))
               for p, v in zip(f.contacts.pairs, f.forces)}
        for (i, j), fv in forces.items():
            assert mag[tuple(sorted((i, j)))] == pytest.approx(fv, rel=1e-12)


@pytest.mark.parametrize("side", ["grains", "contacts"])
def test_a_timestep_missing_in_one_file_names_it_and_both_files(tmp_path, side):
    rng = np.random.default_rng(1)
    g, c = _write(tmp_path, _run(rng, nframes=3), rng, drop=(side, 2000))
    with pytest.raises(gn.FormatError, match=r"timestep 2000 is in .*(grains|contacts)\.dump.* but not in "
                                             r".*(grains|contacts)\.dump") as err:
        gn.io.iter_frames(g, c)  # checked when called, before any frame is read
    assert "grains.dump" in str(err.value) and "contacts.dump" in str(err.value)


def test_frame_selection_by_position_slice_and_label(tmp_path):
    rng = np.random.default_rng(2)
    g, c = _write(tmp_path, _run(rng, nframes=6), rng)
    labels = [0, 1000, 2000, 3000, 4000, 5000]
    assert [f.label for f in gn.io.iter_frames(g, c, frames="all")] == labels
    assert [f.label for f in gn.io.iter_frames(g, c, frames="1:5:2")] == labels[1:5:2]
    assert [f.label for f in gn.io.iter_frames(g, c, frames=":2")] == labels[:2]
    assert [f.label for f in gn.io.iter_frames(g, c, frames=slice(None, None, -2))] == labels[::-2]
    assert [f.label for f in gn.io.iter_frames(g, c, frames=[4000, 0])] == [4000, 0]
    with pytest.raises(gn.InputError, match=r"no frame 4500"):
        gn.io.iter_frames(g, c, frames=[4500])
    with pytest.warns(gn.GranetWarning, match=r"frames='4:2' selects none of its 6 frames"):
        assert list(gn.io.iter_frames(g, c, frames="4:2")) == []
    for bad in ("every", "1:2:3:4", 3000):
        with pytest.raises(gn.InputError, match="frames"):
            gn.io.iter_frames(g, c, frames=bad)


def test_one_label_is_read_by_seeking_to_it(tmp_path, monkeypatch):
    rng = np.random.default_rng(3)
    run = _run(rng, nframes=6)
    g, c = _write(tmp_path, run, rng)
    seen = []
    real = glammps._data

    def spy(path, snap):
        seen.append((path.name if hasattr(path, "name") else str(path), snap.timestep))
        return real(path, snap)

    monkeypatch.setattr(glammps, "_data", spy)
    monkeypatch.setattr(gcontacts, "_data", spy)
    f = next(gn.io.iter_frames(g, c, frames=[4000]))
    assert f.label == 4000 and _pairs(f) == {tuple(sorted(p)) for p in run[4][3]}
    assert {t for _, t in seen} == {4000}  # no other snapshot's data was parsed


def test_frames_are_lazy_and_not_kept(tmp_path):
    rng = np.random.default_rng(4)
    g, c = _write(tmp_path, _run(rng, nframes=4), rng)
    it = gn.io.iter_frames(g, c)
    first = next(it)
    held = first.packing.centres
    ref = weakref.ref(held)
    del held
    gc.collect()
    assert ref() is not None  # the frame holds its arrays
    del first
    second = next(it)
    gc.collect()
    assert ref() is None and second.label == 1000


def _pegs_tables(tmp_path, rng, nframes=3, side=5):
    """PeGS particle_positions (frame, id, x, y, r, edge) and Adjacency_list (frame, id1, id2, ft, fn)
    with every contact listed from both sides, rows shuffled within each frame."""
    run = _run(rng, nframes=nframes, side=side, ids=rng.choice(5000, side * side, replace=False))
    pos, adj = [], []
    for k, (_, ids, xy, pairs, forces) in enumerate(run):
        label = 10 + 5 * k
        for a in rng.permutation(len(ids)):
            pos.append(f"{label},{ids[a]},{xy[a, 0]:.17g},{xy[a, 1]:.17g},1,0\n")
        rows = [(i, j, f) for (i, j), f in forces.items()] + [(j, i, f) for (i, j), f in forces.items()]
        for q in rng.permutation(len(rows)):
            i, j, f = rows[q]
            adj.append(f"{label},{i},{j},0,{f:.17g}\n")
    (tmp_path / "particle_positions.txt").write_text("".join(pos))
    (tmp_path / "Adjacency_list.txt").write_text("".join(adj))
    return tmp_path / "particle_positions.txt", tmp_path / "Adjacency_list.txt", run


def _raw_pegs_pairs(path):
    """{frame: set of unordered grain-grain pairs} from the adjacency text, plain Python."""
    out = {}
    for line in path.read_text().splitlines():
        fr, i, j = (int(float(v)) for v in line.split(",")[:3])
        if j >= 0:
            out.setdefault(fr, set()).add(tuple(sorted((i, j))))
    return out


def test_pegs_frame_column_tables(tmp_path):
    rng = np.random.default_rng(5)
    pos, adj, run = _pegs_tables(tmp_path, rng)
    ref = _raw_pegs_pairs(adj)
    got = list(gn.io.iter_frames(pos, adj))
    assert [f.label for f in got] == [10, 15, 20] == list(ref)
    for f, (_, ids, *_rest) in zip(got, run):
        assert _pairs(f) == ref[f.label]
        assert sorted(map(int, f.packing.ids)) == sorted(map(int, ids))
    # made / kept / broken against the previous frame (the first against an empty one), set arithmetic
    got_sets, ref_sets = [_pairs(f) for f in got], [ref[k] for k in ref]
    for k in range(len(got)):
        prev_g = got_sets[k - 1] if k else set()
        prev_r = ref_sets[k - 1] if k else set()
        now_g, now_r = got_sets[k], ref_sets[k]
        assert (len(now_g & prev_g), len(now_g - prev_g), len(prev_g - now_g)) == \
               (len(now_r & prev_r), len(now_r - prev_r), len(prev_r - now_r))
    one = next(gn.io.iter_frames(pos, adj, frames=[15]))
    assert one.label == 15 and _pairs(one) == ref[15]


def test_per_frame_files_by_glob_and_directory_in_natural_order(tmp_path):
    rng = np.random.default_rng(6)
    run = _run(rng, nframes=3, side=4)
    d = tmp_path / "seq"
    d.mkdir()
    for label, (_, ids, xy, pairs, _f) in zip((2, 10, 1), run):
        (d / f"grains_{label}.csv").write_text("id,x,y,r\n" + "".join(
            f"{i},{x:.17g},{y:.17g},1\n" for i, (x, y) in zip(ids, xy)))
        (d / f"contacts_{label}.csv").write_text("i,j\n" + "".join(f"{i},{j}\n" for i, j in sorted(pairs)))
    by_label = dict(zip((2, 10, 1), run))
    assert gn.io.frames(d / "grains_*.csv") == gn.io.frames(d) == [1, 2, 10]
    for source in (gn.io.iter_frames(d / "grains_*.csv", str(d / "contacts_*.csv")), gn.io.iter_frames(d)):
        got = list(source)
        assert [f.label for f in got] == [1, 2, 10]
        for f in got:
            assert _pairs(f) == {tuple(sorted(p)) for p in by_label[f.label][3]}
    (d / "contacts_2.csv").unlink()
    with pytest.raises(gn.FormatError, match=r"frame 2 is in .*grains_\*\.csv.* but not in .*contacts_\*\.csv"):
        gn.io.iter_frames(d / "grains_*.csv", d / "contacts_*.csv")
    with pytest.raises(gn.InputError, match="no file with a frame number"):
        gn.io.iter_frames(tmp_path / "nothing_*.csv")


def test_pegs_solved_sequence_by_glob(tmp_path):
    import shutil
    from pathlib import Path

    src = Path(__file__).resolve().parents[1] / "data" / "pegs"
    for k in (1, 2, 12):
        for p in src.glob("Step09_0001_solved_*.dlm"):
            shutil.copy(p, tmp_path / p.name.replace("_0001_", f"_{k:04d}_"))
    with pytest.warns(gn.GranetWarning, match="fitted on one disk only"):
        got = list(gn.io.iter_frames(tmp_path / "Step09_*_solved_ParticleData.dlm"))
    assert [f.label for f in got] == [1, 2, 12]
    ref = np.loadtxt(src / "Step09_0001_solved_BinaryAdjacencyMatrix.dlm", delimiter=",")
    pairs = {tuple(sorted((int(a), int(b)))) for a, b in zip(*np.nonzero(ref + ref.T))}
    for f in got:  # ids are the ParticleData rows' ids (1-based in PeGS)
        assert len(f.contacts.pairs) == len(pairs)


def test_log_gives_gravity_as_the_command_line_does(tmp_path):
    d = gn.io.__file__.rsplit("/granet/", 1)[0] + "/tests/data/lammps/walldump2d"
    f = next(gn.io.iter_frames(f"{d}/grains.dump.gz", f"{d}/contacts.dump.gz", log=f"{d}/log.lammps"))
    with gzip.open(f"{d}/grains.dump.gz", "rt") as fh:  # the run's masses; its log: fix gravity 2.0 along -y
        lines = fh.read().splitlines()
    k = next(i for i, s in enumerate(lines) if s.startswith("ITEM: ATOMS"))
    cols = lines[k].split()[2:]
    rows = {int(s.split()[0]): float(s.split()[cols.index("mass")]) for s in lines[k + 1:] if s.strip()}
    np.testing.assert_allclose(f.packing.weights, [2.0 * rows[int(i)] for i in f.packing.ids], rtol=1e-12)
    np.testing.assert_array_equal(f.packing.down, [0.0, -1.0])
    # the user's from_tables options win over the log's
    f = next(gn.io.iter_frames(f"{d}/grains.dump.gz", f"{d}/contacts.dump.gz", log=f"{d}/log.lammps",
                               gravity=1.0))
    np.testing.assert_allclose(f.packing.weights, [rows[int(i)] for i in f.packing.ids], rtol=1e-12)
    with pytest.raises(gn.FormatError, match="no such file"):
        gn.io.iter_frames(f"{d}/grains.dump.gz", log=tmp_path / "missing.lammps")
    (tmp_path / "g_1.csv").write_text("id,x,y,r\n1,0,1,1\n")
    with pytest.raises(gn.InputError, match="log= applies to LAMMPS"):
        gn.io.iter_frames(tmp_path / "g_1.csv", log=f"{d}/log.lammps")


@pytest.mark.realdata
def test_rigidlibrary_directory_pairs_posvel_and_contact_files(realdata):
    d = realdata / "henkes-2d-frictional-shear-sim"
    (f,) = gn.io.iter_frames(d, images="keep")
    n_grains = sum(1 for s in (d / "PosVel5000.dat").read_text().splitlines() if s.strip())
    raw = {tuple(sorted((int(float(s.split()[0])), int(float(s.split()[1])))))
           for s in (d / "Contact5000.dat").read_text().splitlines() if s.strip()}
    assert f.label == 5000 and len(f.packing.ids) == n_grains
    assert _pairs(f) == raw


@pytest.mark.realdata
def test_photoelastic_frame_table(realdata):
    d = realdata / "photoelastic-square-2025"
    with pytest.warns(gn.GranetWarning):
        (f,) = gn.io.iter_frames(d / "particle_positions.txt", d / "Adjacency_list.txt")
    ref = _raw_pegs_pairs(d / "Adjacency_list.txt")
    assert f.label == 100 and list(ref) == [100]
    assert _pairs(f) == ref[100]


def test_a_directory_of_several_unpaired_kinds_asks_for_a_pattern(tmp_path):
    for name in ("a_1.csv", "b_1.csv"):
        (tmp_path / name).write_text("id,x,y,r\n1,0,1,1\n")
    with pytest.raises(gn.InputError, match=r"several kinds \(a_#.csv, b_#.csv\).*glob pattern"):
        gn.io.iter_frames(tmp_path)
    (tmp_path / "grains_1.csv").write_text("id,x,y,r\n1,0,1,1\n")
    (tmp_path / "grains_01.csv").write_text("id,x,y,r\n1,0,1,1\n")
    with pytest.raises(gn.FormatError, match="two files of frame 1"):
        gn.io.iter_frames(tmp_path / "grains_*.csv")


def test_a_single_file_of_another_format_is_one_frame(tmp_path):
    (tmp_path / "grains_7.csv").write_text("id,x,y,r\n1,0,1,1\n2,2,1,1\n")
    (tmp_path / "contacts.csv").write_text("i,j\n1,2\n")
    (f,) = gn.io.iter_frames(tmp_path / "grains_7.csv", tmp_path / "contacts.csv")
    assert f.label == 7 and _pairs(f) == {(1, 2)}
    (f,) = gn.io.iter_frames(tmp_path / "grains_7.csv")
    assert len(f.contacts.pairs) == 0


from hypothesis import given, settings, strategies as st  # noqa: E402


@pytest.fixture(scope="module")
def six_frames(tmp_path_factory):
    rng = np.random.default_rng(9)
    return _write(tmp_path_factory.mktemp("six"), _run(rng, nframes=6, side=3), rng)


_bound = st.one_of(st.none(), st.integers(-8, 8))


@settings(max_examples=25, deadline=None)
@given(_bound, _bound, st.one_of(st.none(), st.integers(-3, 3).filter(lambda v: v != 0)))
def test_a_positions_string_selects_what_the_python_slice_does(six_frames, a, b, step):
    g, c = six_frames
    labels = [0, 1000, 2000, 3000, 4000, 5000]
    text = ":".join("" if v is None else str(v) for v in (a, b, step))
    want = labels[slice(a, b, step)]
    if want:
        assert [f.label for f in gn.io.iter_frames(g, c, frames=text)] == want
    else:  # an empty selection is warned about
        with pytest.warns(gn.GranetWarning, match="selects none"):
            assert list(gn.io.iter_frames(g, c, frames=text)) == []


def test_a_source_that_is_not_a_path_is_refused():
    with pytest.raises(gn.InputError, match="grains must be a path"):
        gn.io.iter_frames(["a.dump", "b.dump"])


def test_a_timestep_written_twice_names_both_lines(tmp_path):
    rng = np.random.default_rng(11)
    g, c = _write(tmp_path, _run(rng, nframes=2, side=3), rng)
    text = g.read_text()
    first = text.index("ITEM: TIMESTEP\n1000")
    g.write_text(text + text[first:])  # the last snapshot again
    n_first = text[:first].count("\n") + 1
    n_again = text.count("\n") + 1
    with pytest.raises(gn.FormatError, match=rf"line {n_again}: timestep 1000 is written again \(first at "
                                             rf"line {n_first}"):
        gn.io.iter_frames(g, c)


def test_labels_given_as_numpy_integers_come_back_as_the_files(tmp_path):
    rng = np.random.default_rng(12)
    g, c = _write(tmp_path, _run(rng, nframes=3, side=3), rng)
    f = next(gn.io.iter_frames(g, c, frames=np.array([2000])))
    assert f.label == 2000 and type(f.label) is int
