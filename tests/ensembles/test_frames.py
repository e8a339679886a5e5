"""analyze_frames: every frame analysed (one task each), tracked, resumable; against the raw files."""

import shutil

import numpy as np
import pandas as pd
import pytest

import granet as gn
from frames_helpers import SHEAR, pegs_raw, runs, shear_raw, transitions, write_pegs

pytestmark = pytest.mark.filterwarnings(
    "ignore:only .* frames compared:granet.GranetWarning")

TABLES = ("grains", "contacts", "networks", "force_fits", "summary")


@pytest.fixture(scope="module")
def pegs(tmp_path_factory):
    return write_pegs(tmp_path_factory.mktemp("pegs"))


def _run(pegs, out, pos=None, adj=None, **kw):
    """analyze_frames of the PeGS sequence (serial unless a scheduler is given)."""
    kw.setdefault("scheduler", "serial")
    kw.setdefault("progress", False)
    return gn.ensembles.analyze_frames(pos or pegs[0], adj or pegs[1], out=out, format="pegs",
                                       read={"box": pegs[2]}, **kw)


def _frames_csv(out):
    return pd.read_csv(out / "frames.csv")


def _check_against_raw(out, labels, grains, pairs):
    f = _frames_csv(out)
    got = list(f[["frame", "contacts", "contacts_kept", "contacts_made", "contacts_broken"]]
               .itertuples(index=False, name=None))
    assert got == transitions(labels, pairs)
    assert f["grains"].tolist() == [grains[t] for t in labels]
    life = pd.read_csv(out / "contact_lifetimes.csv")
    assert list(life.columns[:6]) == ["i", "j", "first_frame", "last_frame", "frames", "censored"]
    assert sorted(life.iloc[:, :6].itertuples(index=False, name=None)) == runs(labels, pairs)
    c = pd.read_parquet(out / "frames" / "contacts")   # the whole dataset, every frame
    assert set(c["frame"]) == set(labels)
    for t in labels:
        ct = c[c["frame"] == t]
        assert {tuple(sorted(p)) for p in ct[["i", "j"]].itertuples(index=False, name=None)} == pairs[t]
    s = pd.read_parquet(out / "frames" / "summary")
    assert sorted(s["frame"]) == sorted(labels)
    assert (s.set_index("frame").loc[labels, "contacts"].to_numpy() == [len(pairs[t]) for t in labels]).all()


def test_pegs_frame_tables_counts_and_lifetimes_equal_the_raw_files(pegs, tmp_path):
    pos, adj, _ = pegs
    labels, grains, pairs = pegs_raw(pos, adj)
    run = _run(pegs, tmp_path / "out")
    _check_against_raw(tmp_path / "out", labels, grains, pairs)
    assert run.computed == len(labels) and len(run.frames) == len(labels)
    assert (tmp_path / "out" / "report.html").read_text().count("<img") >= 3
    g = run.table("grains")
    assert g.groupby("frame").size().tolist() == [grains[t] for t in labels]
    assert run.frames["measured_forces"].all()


def test_shear_fixture_counts_and_lifetimes_equal_the_raw_dumps(tmp_path):
    steps, grains, pairs = shear_raw()
    sel = steps[0:26:3]
    gn.ensembles.analyze_frames(SHEAR / "grains.dump.gz", SHEAR / "contacts.dump.gz",
                                out=tmp_path / "out", frames="0:26:3", scheduler="serial",
                                progress=False)
    _check_against_raw(tmp_path / "out", sel, grains, pairs)
    s = pd.read_parquet(tmp_path / "out" / "frames" / "summary")
    assert s["wall_contacts"].gt(0).all()         # the floor and the top wall hold the packing


def _dataset(out):
    """Every per-frame table (without the run times) and the CSV tables of a run directory."""
    got = {}
    for name in TABLES:
        df = pd.read_parquet(out / "frames" / name).drop(columns=["seconds"], errors="ignore")
        got[name] = df.sort_values(list(df.columns[:3]), kind="stable").reset_index(drop=True)
    for name in ("frames", "contact_lifetimes", "contact_survival"):
        got[name] = pd.read_csv(out / f"{name}.csv").drop(columns=["seconds"], errors="ignore")
    return got


def _same(a, b):
    assert a.keys() == b.keys()
    for k in a:
        pd.testing.assert_frame_equal(a[k], b[k], check_exact=True, obj=k)


def test_resume_after_a_partial_run_equals_an_uninterrupted_run(pegs, tmp_path):
    pos, adj, _ = pegs
    whole = tmp_path / "whole"
    _run(pegs, whole)
    part = tmp_path / "part"
    first = _run(pegs, part, frames="0:3")
    assert first.computed == 3 and len(first.frames) == 3
    # a run killed mid-frame: one frame's tables written but not its summary, and a temporary
    labels = pegs_raw(pos, adj)[0]
    killed = tmp_path / "killed"
    shutil.copytree(whole / "frames", killed / "frames")
    (killed / "frames" / "summary" / f"frame={labels[5]}.parquet").unlink()
    (killed / "frames" / "grains" / f".frame={labels[5]}.parquet.1.abc.tmp").write_bytes(b"partial")
    again = _run(pegs, part)
    assert again.computed == len(labels) - 3
    resumed = _run(pegs, killed)
    assert resumed.computed == 1
    assert not list((killed / "frames").glob("*/.*.tmp"))
    ref = _dataset(whole)
    _same(_dataset(part), ref)
    _same(_dataset(killed), ref)


def test_serial_and_a_two_worker_cluster_give_the_same_tables(pegs, tmp_path, cluster):
    _run(pegs, tmp_path / "serial")
    run = _run(pegs, tmp_path / "dask", scheduler=cluster)
    assert run.computed == len(run.frames)
    _same(_dataset(tmp_path / "dask"), _dataset(tmp_path / "serial"))


def test_other_options_in_the_same_directory_are_refused(pegs, tmp_path):
    _run(pegs, tmp_path, frames="0:4")
    with pytest.raises(gn.InputError, match=r"other options"):
        _run(pegs, tmp_path, seed=1)
    with pytest.raises(gn.InputError, match=r"unknown analysis option"):
        _run(pegs, tmp_path, n_boot=3)


def test_a_bad_frame_is_reported_by_label_and_the_others_are_saved(pegs, tmp_path):
    pos, adj, _ = pegs
    labels = pegs_raw(pos, adj)[0]
    bad = tmp_path / "adjacency.csv"
    lines = adj.read_text().splitlines()
    other = next(v.split(",")[1] for v in lines if v.startswith(f"{labels[2]},"))
    lines += [f"{labels[2]},999999,{other},0,1.0", f"{labels[2]},{other},999999,0,1.0"]  # no such grain
    bad.write_text("\n".join(lines) + "\n")
    with pytest.raises(gn.ensembles.FramesError, match=rf"1 of {len(labels)} frames failed.*frame {labels[2]}") as err:
        _run(pegs, tmp_path / "out", adj=bad)
    assert "999999" in err.value.failures[0]
    done = pd.read_parquet(tmp_path / "out" / "frames" / "summary")["frame"]
    assert sorted(done) == sorted(set(labels) - {labels[2]})


def test_the_permuted_copy_of_a_sequence_gives_the_same_tracking(pegs, tmp_path):
    """Ids renamed by one random map for the whole run: the same counts, runs mapped."""
    pos, adj, _ = pegs
    rng = np.random.default_rng(5)
    ids = sorted({int(line.split(",")[1]) for line in pos.read_text().split()})
    new = dict(zip(ids, (int(v) for v in rng.choice(10**6, len(ids), replace=False) + 1)))

    def renamed(path, cols):
        rows = [line.split(",") for line in path.read_text().split()]
        for r in rows:
            for c in cols:
                r[c] = str(new[int(r[c])])
        out = tmp_path / path.name
        out.write_text("\n".join(",".join(r) for r in rows) + "\n")
        return out

    p2, a2 = renamed(pos, (1,)), renamed(adj, (1, 2))
    a = _run(pegs, tmp_path / "a")
    b = _run(pegs, tmp_path / "b", pos=p2, adj=a2)
    cols = ["frame", "grains", "contacts", "contacts_kept", "contacts_made", "contacts_broken",
            "strong_contacts", "rattlers", "chains"]
    pd.testing.assert_frame_equal(a.frames[cols], b.frames[cols])
    la = {(tuple(sorted((new[i], new[j]))), f0, f1) for i, j, f0, f1 in
          a.lifetimes[["i", "j", "first_frame", "last_frame"]].itertuples(index=False)}
    lb = {((i, j), f0, f1) for i, j, f0, f1 in
          b.lifetimes[["i", "j", "first_frame", "last_frame"]].itertuples(index=False)}
    assert la == lb
    np.testing.assert_allclose(a.frames["mean_fn"], b.frames["mean_fn"], rtol=1e-12)


def test_the_progress_bar_counts_frames_only_when_asked(pegs, tmp_path, capsys, monkeypatch):
    monkeypatch.delenv("GRANET_PROGRESS", raising=False)
    _run(pegs, tmp_path / "quiet", frames="0:4", progress=None)   # stderr is not a terminal
    assert "frames" not in capsys.readouterr().err
    monkeypatch.setenv("GRANET_PROGRESS", "1")
    _run(pegs, tmp_path / "bar", frames="0:4", progress=None)
    err = capsys.readouterr().err
    assert "frames: 100%" in err and "4/4" in err
