"""Tracking contacts through frames: counts and runs against an independent set computation."""

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings, strategies as st

import granet as gn
from frame_sequences import frame, reference_counts, reference_runs, sequence


@pytest.fixture(scope="module")
def seq():
    return sequence(n_frames=12, seed=3, walls=True)


def test_counts_match_set_arithmetic(seq):
    frames, sets, _ = seq
    tr = gn.frames.track(frames)
    f = tr.frames
    assert f["frame"].tolist() == [fr[0] for fr in frames]
    got = list(zip(f.contacts_kept, f.contacts_made, f.contacts_broken))
    assert got == reference_counts(sets)
    assert f.contacts.tolist() == [len(s) for s in sets]
    assert f.grains.tolist() == [fr[1].n for fr in frames]
    assert f.contacts_kept.iloc[0] == 0 and f.contacts_broken.iloc[0] == 0


def test_lifetimes_match_runs(seq):
    frames, sets, _ = seq
    labels = [fr[0] for fr in frames]
    life = gn.frames.track(frames).lifetimes
    assert list(life.columns[:6]) == ["i", "j", "first_frame", "last_frame", "frames", "censored"]
    got = sorted(life[["i", "j", "first_frame", "last_frame", "frames", "censored"]]
                 .itertuples(index=False, name=None))
    assert got == reference_runs(sets, labels)
    assert (life.i < life.j).all()
    assert (life.left_censored == (life.first_frame == labels[0])).all()
    assert (life.right_censored == (life.last_frame == labels[-1])).all()


def test_wall_contacts_counted_apart_by_grain(seq):
    frames, sets, walls = seq
    f = gn.frames.track(frames).frames
    got = list(zip(f.wall_kept, f.wall_made, f.wall_broken))
    assert got == reference_counts(walls)
    assert f.wall_contacts.tolist() == [len(w) for w in walls]


def test_same_result_whatever_the_row_order():
    """Two renderings of the same sequence (with forces) in different random row orders."""
    a, sets, _ = sequence(n_frames=8, n=150, seed=5, forces=True)
    rng = np.random.default_rng(99)
    b = []
    for lab, pk, K, F in a:
        q = np.asarray(K.pairs)
        fn = {frozenset(pk.ids[list(p)].tolist()): v
              for p, v in zip(q, np.linalg.norm(F, axis=1))}
        b.append(frame(lab, pk.centres, pk.radii, pk.ids,
                       [tuple(pk.ids[list(p)].tolist()) for p in q], rng, fn))
    ta, tb = gn.frames.track(a), gn.frames.track(b)
    assert ta.frames.chains.sum() > 5
    pd.testing.assert_frame_equal(ta.frames, tb.frames)
    pd.testing.assert_frame_equal(ta.lifetimes, tb.lifetimes)
    pd.testing.assert_frame_equal(ta.chains, tb.chains)
    pd.testing.assert_frame_equal(ta.survival(), tb.survival())
    pd.testing.assert_frame_equal(ta.force_autocorrelation(), tb.force_autocorrelation())


def test_streaming_a_generator_once(seq):
    frames, sets, _ = seq
    consumed = []

    def gen():
        for fr in frames:
            consumed.append(fr[0])
            yield fr

    tr = gn.frames.track(gen())
    assert consumed == [fr[0] for fr in frames] and len(tr.frames) == len(frames)


def test_text_ids_and_labels():
    pk = gn.Packing([[0.0, 0.0], [2.0, 0.0], [4.0, 0.0]], 1.0, ids=["c", "a", "b"])
    seq = [("t0", pk, gn.Contacts(3, [[0, 1], [0, 2]], packing=pk), None),
           ("t1", pk, gn.Contacts(3, [[0, 1]], packing=pk), None)]
    tr = gn.frames.track(seq, rearrangement_k=None)
    life = tr.lifetimes.sort_values(["i", "j"])
    assert life[["i", "j", "frames"]].to_numpy().tolist() == [["a", "c", 2], ["b", "c", 1]]


def test_bad_input_names_the_frame():
    pk = gn.Packing([[0.0, 0.0], [2.0, 0.0]], 1.0)
    K = gn.Contacts(2, [[0, 1]], packing=pk)
    with pytest.raises(gn.InputError, match="frames is empty"):
        gn.frames.track([])
    with pytest.raises(gn.InputError, match="frame 1 of the sequence"):
        gn.frames.track([(0, pk, K, None), (1, pk)])
    with pytest.raises(gn.InputError, match="label 0 is repeated"):
        gn.frames.track([(0, pk, K, None), (0, pk, K, None)])
    with pytest.raises(gn.InputError, match=r"frame 'x' \(position 0\).*forces must have shape"):
        gn.frames.track([("x", pk, K, np.ones((3, 2)))])
    other = gn.Packing([[0.0, 0.0], [2.0, 0.0], [4.0, 0.0]], 1.0)
    with pytest.raises(gn.InputError, match="over the packing's 3 grains"):
        gn.frames.track([(0, other, K, None)])
    with pytest.raises(gn.InputError, match="match must be"):
        gn.frames.track([(0, pk, K, None)], match="name")


def test_rearrangement_rule_marks_a_burst():
    frames, sets, _ = sequence(n_frames=12, seed=1, drop=0.05, back=0.5)
    labels = [fr[0] for fr in frames]
    # frame 7 loses half its contacts
    lab, pk, K, _ = frames[7]
    keep = np.asarray(K.pairs)[::2]
    frames[7] = (lab, pk, gn.Contacts(pk.n, keep, packing=pk), None)
    tr = gn.frames.track(frames)
    f = tr.frames
    b = f.broken_fraction.to_numpy()[1:]
    med = np.median(b)
    mad = np.median(np.abs(b - med))
    expect = np.r_[False, b > med + 3 * 1.4826 * mad]
    assert f.rearrangement.tolist() == expect.tolist()
    assert f.rearrangement.iloc[7] and labels[7] == 70


def test_too_few_frames_warns():
    frames, _, _ = sequence(n_frames=3, seed=0)
    with pytest.warns(gn.GranetWarning, match="rearrangement rule needs at least 5"):
        tr = gn.frames.track(frames)
    assert not tr.frames.rearrangement.any()


@settings(max_examples=25, deadline=None)
@given(st.integers(2, 8), st.integers(0, 10 ** 6), st.floats(0.0, 0.9), st.floats(0.0, 1.0))
def test_invariants(n_frames, seed, drop, back):
    frames, sets, _ = sequence(n_frames=n_frames, n=25, seed=seed, drop=drop, back=back)
    tr = gn.frames.track(frames, rearrangement_k=None)
    f = tr.frames
    prev = np.r_[0, f.contacts.to_numpy()[:-1]]
    assert (f.contacts_kept + f.contacts_made == f.contacts).all()
    assert (f.contacts_kept + f.contacts_broken == prev).all()
    assert tr.lifetimes.frames.sum() == f.contacts.sum()
    assert (tr.lifetimes.frames >= 1).all()
    assert len(tr.lifetimes) == f.contacts_made.sum()


def test_frames_from_tables_with_wall_rows():
    grains = pd.DataFrame({"id": [1, 2, 3], "x": [1.0, 3.0, 5.0], "y": [1.0, 1.0, 1.0], "r": 1.0})
    rows0 = pd.DataFrame({"i": [1, 2, 1, 2], "j": [2, 3, -1, -1], "fn": [1.0, 2.0, 0.5, 0.7],
                          "wall": ["", "", "ymin", "ymin"]})
    rows1 = pd.DataFrame({"i": [2, 2, 3], "j": [3, -1, -1], "fn": [1.5, 0.7, 0.3],
                          "wall": ["", "ymin", "xmax"]})
    frames = []
    for label, rows in ((0, rows0), (1, rows1)):
        pk, K, F = gn.io.from_tables(grains.sample(frac=1, random_state=label), rows)
        frames.append((label, pk, K, F))
    with pytest.warns(gn.GranetWarning, match="no strong contact"):   # frame 1: a single contact
        f = gn.frames.track(frames, rearrangement_k=None).frames
    assert f[["wall_contacts", "wall_kept", "wall_made", "wall_broken"]].to_numpy().tolist() == [
        [2, 0, 2, 0], [2, 1, 1, 1]]
    assert f[["contacts", "contacts_kept", "contacts_made", "contacts_broken"]].to_numpy().tolist() == [
        [2, 0, 2, 0], [1, 1, 0, 1]]
    assert f.strong.tolist() == [1, 0] and f.strong_persistence.iloc[1] == 0.0   # 2-3 kept, not strong


def test_degenerate_frames_warn():
    pk = gn.Packing([[0.0, 0.0], [2.0, 0.0], [4.0, 0.0]], 1.0)
    K = gn.Contacts(3, [[0, 1], [1, 2]], packing=pk)
    with pytest.warns(gn.GranetWarning, match="no strong contact"):
        gn.frames.track([(0, pk, K, [1.0, 1.0])], rearrangement_k=None)
    far = gn.Packing([[0.0, 50.0], [2.0, 50.0], [4.0, 50.0]], 1.0)
    with pytest.warns(gn.GranetWarning, match="fewer than 50% of the grains in 1 frame"):
        tr = gn.frames.track([(0, pk, K, None), (1, far, gn.Contacts(3, [], packing=far), None)],
                             match="position", rearrangement_k=None)
    assert tr.matching.matched.tolist()[1] == 0 and tr.matching.new_grains.tolist() == [3, 3]


def test_streaming_keeps_only_the_previous_frame():
    """Each frame's force array is released once the frame after next is read."""
    import gc
    import weakref

    frames, _, _ = sequence(n_frames=6, seed=2, forces=True)
    refs = []

    def gen():
        for t, (lab, pk, K, F) in enumerate(frames):
            F = np.array(F)                       # the only reference is the tuple yielded
            refs.append(weakref.ref(F))
            gc.collect()
            assert all(r() is None for r in refs[:max(t - 1, 0)]), f"frame {t}: older frames alive"
            yield lab, pk, K, F
            del F

    tr = gn.frames.track(gen(), chains=False)
    gc.collect()
    assert all(r() is None for r in refs) and len(tr.frames) == 6


def test_three_dimensional_sequence():
    frames, sets, walls = sequence(n_frames=6, n=80, seed=8, forces=True, walls=True, dim=3)
    tr = gn.frames.track(frames)
    f = tr.frames
    assert list(zip(f.contacts_kept, f.contacts_made, f.contacts_broken)) == reference_counts(sets)
    assert list(zip(f.wall_kept, f.wall_made, f.wall_broken)) == reference_counts(walls)
    assert f.strong.notna().all() and f.chains.notna().all()
    assert tr.force_autocorrelation().correlation.iloc[0] == pytest.approx(1.0)
