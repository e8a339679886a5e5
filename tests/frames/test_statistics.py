"""Survival of contacts, force autocorrelation and strong-network persistence of a tracked
sequence, against hand computations and independent pure-Python references."""

from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import granet as gn
from frame_sequences import sequence

#: contact runs of the hand example, by frame position (0..5), on grains 0..7 in a row
RUNS = {"A": ((0, 1), [1, 2]), "B": ((1, 2), [1, 2, 3]), "C": ((2, 3), [2, 3, 4, 5]),
        "D": ((3, 4), [0, 1]), "E": ((4, 5), [3]), "F": ((5, 6), [4, 5]), "G": ((6, 7), [1, 3, 4])}


def hand_sequence():
    pk = gn.Packing(np.column_stack([2.0 * np.arange(8), np.ones(8)]), 1.0)
    out = []
    for t in range(6):
        pairs = [p for p, frames in RUNS.values() if t in frames]
        out.append((t, pk, gn.Contacts(8, np.array(pairs).reshape(-1, 2), packing=pk), None))
    return out


def test_survival_by_hand():
    # runs not starting in frame 0: A 2 (event), B 3 (event), C 4 (censored: in the last frame),
    # E 1, F 2 (censored), G 1 and G 2 (G breaks after frame 1, forms again in 3, breaks after 4)
    tr = gn.frames.track(hand_sequence(), rearrangement_k=None)
    km = tr.survival()
    s1 = Fraction(5, 7)                 # 7 at risk, E and G's first run break
    s2 = s1 * Fraction(3, 5)            # A, B, C, F, G2 at risk; A and G2 break; F censored
    s3 = s2 * Fraction(1, 2)            # B, C at risk; B breaks
    assert km.lifetime.tolist() == [1, 2, 3, 4]
    assert km.at_risk.tolist() == [7, 5, 2, 1]
    assert km.events.tolist() == [2, 2, 1, 0]
    assert km.censored.tolist() == [0, 1, 0, 1]
    assert np.allclose(km.survival, [float(s1), float(s2), float(s3), float(s3)], rtol=0, atol=1e-15)
    # D (frames 0-1, left-censored) counted as born in frame 0: lifetime 2, an event
    keep = tr.survival(left="keep")
    k1 = Fraction(6, 8)
    k2 = k1 * Fraction(3, 6)
    k3 = k2 * Fraction(1, 2)
    assert keep.at_risk.tolist() == [8, 6, 2, 1]
    assert np.allclose(keep.survival, [float(k1), float(k2), float(k3), float(k3)], rtol=0, atol=1e-15)


def test_hand_lifetimes():
    life = gn.frames.track(hand_sequence(), rearrangement_k=None).lifetimes
    got = sorted(life[["i", "j", "first_frame", "last_frame", "frames", "left_censored",
                       "right_censored"]].itertuples(index=False, name=None))
    assert got == sorted([(0, 1, 1, 2, 2, False, False), (1, 2, 1, 3, 3, False, False),
                          (2, 3, 2, 5, 4, False, True), (3, 4, 0, 1, 2, True, False),
                          (4, 5, 3, 3, 1, False, False), (5, 6, 4, 5, 2, False, True),
                          (6, 7, 1, 1, 1, False, False), (6, 7, 3, 4, 2, False, False)])


def _km_loop(durations, observed):
    """Textbook Kaplan–Meier, one distinct time at a time (reference)."""
    out, s = [], 1.0
    for t in sorted(set(durations)):
        n = sum(1 for d in durations if d >= t)
        d = sum(1 for dd, o in zip(durations, observed) if dd == t and o)
        s *= 1 - d / n
        out.append((t, n, d, s))
    return out


def test_survival_matches_a_loop_on_a_random_sequence():
    frames, sets, _ = sequence(n_frames=15, seed=11, drop=0.3, back=0.4)
    tr = gn.frames.track(frames)
    life = tr.lifetimes
    use = ~life.left_censored
    ref = _km_loop(life.frames[use].tolist(), (~life.right_censored[use]).tolist())
    km = tr.survival()
    assert km.lifetime.tolist() == [r[0] for r in ref]
    assert km.at_risk.tolist() == [r[1] for r in ref]
    assert km.events.tolist() == [r[2] for r in ref]
    assert np.allclose(km.survival, [r[3] for r in ref], rtol=1e-12)


def test_survival_matches_lifelines_when_installed():
    lifelines = pytest.importorskip("lifelines")
    frames, _, _ = sequence(n_frames=15, seed=12, drop=0.3, back=0.4)
    tr = gn.frames.track(frames)
    life = tr.lifetimes[~tr.lifetimes.left_censored]
    kmf = lifelines.KaplanMeierFitter().fit(life.frames, event_observed=~life.right_censored)
    km = tr.survival()
    ref = kmf.survival_function_.iloc[:, 0]
    assert np.allclose(km.survival, ref.loc[km.lifetime.to_numpy()].to_numpy())


def test_survival_without_runs_warns():
    pk = gn.Packing([[0.0, 0.0], [2.0, 0.0]], 1.0)
    K = gn.Contacts(2, [[0, 1]], packing=pk)
    tr = gn.frames.track([(0, pk, K, None), (1, pk, K, None)], rearrangement_k=None)
    with pytest.warns(gn.GranetWarning, match="every run starts in the first frame"):
        assert len(tr.survival()) == 0
    assert tr.survival(left="keep").at_risk.tolist() == [1]
    with pytest.raises(gn.InputError, match="left must be"):
        tr.survival(left="yes")


@pytest.fixture(scope="module")
def forced():
    frames, sets, _ = sequence(n_frames=10, seed=7, forces=True, drop=0.2, back=0.5)
    # the normal forces back from the frames (by id pair), for the references
    fn = []
    for _, pk, K, F in frames:
        q = np.asarray(K.pairs)
        b = pk.displacement(q[:, 0], q[:, 1])
        f = np.einsum("ij,ij->i", F, b / np.linalg.norm(b, axis=1)[:, None])
        fn.append({frozenset(pk.ids[list(p)].tolist()): v for p, v in zip(q, f)})
    return frames, sets, fn


@pytest.mark.parametrize("unforced", [None, 4])
def test_force_autocorrelation_against_loops(forced, unforced):
    frames, sets, fn = forced
    frames = list(frames)
    if unforced is not None:        # one frame without forces: its contacts still continue runs
        lab, pk, K, _ = frames[unforced]
        frames[unforced] = (lab, pk, K, None)
    tr = gn.frames.track(frames, chains=False)
    ac = tr.force_autocorrelation(max_lag=5)
    dev = [{p: v - np.mean(list(d.values())) for p, v in d.items()} if t != unforced else None
           for t, d in enumerate(fn)]
    var = np.mean([v * v for d in dev if d is not None for v in d.values()])
    T = len(frames)
    for tau in range(6):
        prods = [dev[t][p] * dev[t + tau][p] for t in range(T - tau) for p in sets[t]
                 if dev[t] is not None and dev[t + tau] is not None
                 and all(p in sets[s] for s in range(t, t + tau + 1))]
        assert ac.pairs[tau] == len(prods)
        assert np.isclose(ac.correlation[tau], np.mean(prods) / var, rtol=1e-10)
    assert ac.correlation[0] == pytest.approx(1.0)
    assert len(tr.force_autocorrelation(max_lag=10 ** 9)) == T


def test_force_autocorrelation_needs_forces():
    frames, _, _ = sequence(n_frames=3, seed=0)
    tr = gn.frames.track(frames, rearrangement_k=None)
    with pytest.raises(gn.InputError, match="no forces"):
        tr.force_autocorrelation()
    frames, _, _ = sequence(n_frames=3, seed=0, forces=True)
    with pytest.raises(gn.InputError, match="keep_forces=False"):
        gn.frames.track(frames, rearrangement_k=None, keep_forces=False).force_autocorrelation()
    with pytest.raises(gn.InputError, match="max_lag"):
        gn.frames.track(frames, rearrangement_k=None).force_autocorrelation(max_lag=-1)


def test_strong_persistence_against_sets(forced):
    frames, sets, fn = forced
    f = gn.frames.track(frames, chains=False).frames
    strong = [{p for p, v in d.items() if v > np.mean(list(d.values()))} for d in fn]
    assert f.strong.tolist() == [len(s) for s in strong]
    assert np.isnan(f.strong_persistence.iloc[0])
    ref = [len(strong[t - 1] & strong[t]) / len(strong[t - 1]) for t in range(1, len(strong))]
    assert np.allclose(f.strong_persistence.to_numpy()[1:], ref, rtol=1e-12)


def test_forces_absent_give_missing_force_columns():
    frames, _, _ = sequence(n_frames=3, seed=0)
    f = gn.frames.track(frames, rearrangement_k=None).frames
    assert f.strong.isna().all() and f.chains.isna().all() and f.strong_persistence.isna().all()


@settings(max_examples=20, deadline=None)
@given(st.integers(3, 10), st.integers(0, 10 ** 6), st.floats(0.05, 0.9), st.floats(0.0, 1.0))
def test_survival_properties(n_frames, seed, drop, back):
    frames, _, _ = sequence(n_frames=n_frames, n=25, seed=seed, drop=drop, back=back)
    tr = gn.frames.track(frames, rearrangement_k=None)
    km = tr.survival(left="keep")
    life = tr.lifetimes
    assert km.events.sum() == (~life.right_censored).sum()
    assert km.events.sum() + km.censored.sum() == len(life) == km.at_risk.iloc[0]
    s = km.survival.to_numpy()
    assert np.all((s >= 0) & (s <= 1)) and np.all(np.diff(s) <= 0)
