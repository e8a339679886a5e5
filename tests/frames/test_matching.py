"""Grains matched by position (re-detected image particles) and force chains matched by overlap."""

import itertools

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings, strategies as st

import granet as gn
from granet.frames._chains import match_chains
from granet.frames._match import by_position
from frame_sequences import frame, sequence


def _relabel(frames, seed):
    """The frames after the first with fresh random ids (as a detector numbers them)."""
    rng = np.random.default_rng(seed)
    out = [frames[0]]
    for lab, pk, K, F in frames[1:]:
        new = rng.permutation(pk.n) + 5000
        pk2 = gn.Packing(pk.centres, pk.radii, ids=new)
        out.append((lab, pk2, gn.Contacts(pk.n, K.pairs, packing=pk2), F))
    return out


def test_position_matching_recovers_the_id_matching():
    frames, sets, _ = sequence(n_frames=8, seed=4, jitter=0.05)
    by_id = gn.frames.track(frames)
    by_pos = gn.frames.track(_relabel(frames, 1), match="position", max_shift=0.5)
    pd.testing.assert_frame_equal(by_id.frames, by_pos.frames)
    key = ["i", "j", "first_frame"]
    pd.testing.assert_frame_equal(by_id.lifetimes.sort_values(key).reset_index(drop=True),
                                  by_pos.lifetimes.sort_values(key).reset_index(drop=True))
    m = by_pos.matching
    assert m.matched.iloc[1:].tolist() == [80] * 7 and (m.matched_fraction.iloc[1:] == 1).all()
    # the reported displacements are those of the grains by their true ids
    for t in range(1, len(frames)):
        a, b = frames[t - 1][1], frames[t][1]
        d = np.linalg.norm(b.centres[b.index(a.ids)] - a.centres, axis=1)
        assert m.max_displacement.iloc[t] == pytest.approx(d.max())
        assert m.mean_displacement.iloc[t] == pytest.approx(d.mean())
        assert by_id.matching.max_displacement.iloc[t] == pytest.approx(d.max())


def test_grains_lost_and_new_get_reported_and_fresh_track_ids():
    x = np.array([[0.0, 0.0], [3.0, 0.0], [6.0, 0.0]])
    pk0 = gn.Packing(x, 1.0, ids=[1, 2, 3])
    pk1 = gn.Packing([[6.1, 0.0], [0.1, 0.0], [20.0, 0.0]], 1.0, ids=[9, 8, 7])   # 2 lost, one new
    K0 = gn.Contacts(3, [[0, 1], [1, 2]], packing=pk0)
    K1 = gn.Contacts(3, [[0, 2]], packing=pk1)
    tr = gn.frames.track([(0, pk0, K0, None), (1, pk1, K1, None)], match="position",
                         rearrangement_k=None)
    m = tr.matching.iloc[1]
    assert (m.matched, m.new_grains, m.lost_grains) == (2, 1, 1)
    assert m.max_displacement == pytest.approx(0.1)
    life = tr.lifetimes
    assert life[["i", "j"]].to_numpy().tolist() == [[1, 2], [2, 3], [3, 4]]   # the new grain is 4


def test_assignment_prefers_matching_every_grain_to_the_nearest():
    # greedy nearest would give current 0.6 to previous 1 and leave two grains unmatched
    p, a = by_position(np.array([[0.0], [1.0]]), np.array([[0.6], [1.6]]), 0.7)
    assert sorted(zip(p.tolist(), a.tolist())) == [(0, 0), (1, 1)]


def _brute(xp, xc, s):
    """Least sum d^2 - 2 s^2 (matched) over all one-to-one matchings within s (reference)."""
    best = 0.0
    d = np.linalg.norm(xp[:, None] - xc[None], axis=2)
    n_p, n_c = len(xp), len(xc)
    for k in range(1, min(n_p, n_c) + 1):
        for ps in itertools.combinations(range(n_p), k):
            for cs in itertools.permutations(range(n_c), k):
                dd = d[list(ps), list(cs)]
                if (dd <= s).all():
                    best = min(best, float((dd ** 2).sum()) - 2 * s * s * k)
    return best


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 5), st.integers(0, 5), st.integers(0, 10 ** 6), st.floats(0.2, 1.5))
def test_assignment_is_optimal(n_p, n_c, seed, s):
    rng = np.random.default_rng(seed)
    xp, xc = rng.random((n_p, 2)) * 2, rng.random((n_c, 2)) * 2
    p, a = by_position(xp, xc, s)
    assert len(set(p.tolist())) == p.size and len(set(a.tolist())) == a.size
    d = np.linalg.norm(xp[p] - xc[a], axis=1) if p.size else np.zeros(0)
    assert (d <= s + 1e-12).all()
    got = float((d ** 2).sum()) - 2 * s * s * p.size
    assert got == pytest.approx(_brute(xp, xc, s), abs=1e-9)


def test_match_chains_constructed_case():
    # previous chains: 0 = {1,2,3,4}, 1 = {10,11,12}, 2 = {20,21,22}
    # current chains:  0 = {1,2,3} (J = 3/4 with 0), 1 = {12,30,31,32} (J = 1/6 with 1: no),
    #                  2 = {20,21,22,23,24,25} (J = 3/6 = 0.5 with 2: continues at the threshold)
    pg = np.array([1, 2, 3, 4, 10, 11, 12, 20, 21, 22])
    pc = np.array([0, 0, 0, 0, 1, 1, 1, 2, 2, 2])
    cg = np.array([1, 2, 3, 12, 20, 21, 22, 23, 24, 25, 30, 31, 32])
    cc = np.array([0, 0, 0, 1, 2, 2, 2, 2, 2, 2, 1, 1, 1])
    o = np.argsort(cg)
    old, new = match_chains(pg, pc, cg[o], cc[o], 3, 3)
    assert sorted(zip(old.tolist(), new.tolist())) == [(0, 0), (2, 2)]
    old, new = match_chains(pg, pc, cg[o], cc[o], 3, 3, overlap=0.6)
    assert sorted(zip(old.tolist(), new.tolist())) == [(0, 0)]


def test_match_chains_tie_at_one_half_is_one_to_one():
    # previous chain {1,2,3,4} split into halves {1,2} and {3,4}: both J = 0.5
    old, new = match_chains(np.array([1, 2, 3, 4]), np.zeros(4, np.int64),
                            np.array([1, 2, 3, 4]), np.array([0, 0, 1, 1]), 1, 2)
    assert old.tolist() == [0] and new.tolist() == [0]


def _column_frame(label, columns, rng):
    """Vertical columns of touching unit disks (by id lists) pushed end to end, plus 40 free
    grains far away: each column is one Peters chain."""
    ids, xy, pairs = [], [], []
    for c, col in enumerate(columns):
        for k, g in enumerate(col):
            ids.append(g)
            xy.append((10.0 * c, 2.0 * k))
        pairs += list(zip(col[:-1], col[1:]))
    for k in range(40):
        ids.append(1000 + k)
        xy.append((200.0 + 3 * k, 0.0))
    fn = {frozenset(p): 1.0 + 0.01 * k for k, p in enumerate(pairs)}   # unequal: some are strong
    return frame(label, np.array(xy), np.ones(len(ids)), ids, pairs, rng, fn)


def test_chain_tracking_through_track():
    rng = np.random.default_rng(0)
    A, B, C = [1, 2, 3, 4], [10, 11, 12, 13], [20, 21, 22]
    frames = [_column_frame(0, [A, B], rng),
              _column_frame(1, [A[:3], B], rng),          # A loses a grain: J = 3/4, continues
              _column_frame(2, [A[:3], C], rng),          # B dies, C is born
              _column_frame(3, [C], rng)]                 # A dies
    for _, pk, K, F in frames:     # the columns are Peters chains (checked, not assumed)
        ch = gn.analysis.peters_chains(gn.Contacts(K.n_grains, K.pairs, attrs={"force": F}, packing=pk))
        assert ch.attrs["chains"] == sum(1 for g in pk.ids if g < 1000) // 3
    tr = gn.frames.track(frames, rearrangement_k=None)
    f = tr.frames
    assert f.chains.tolist() == [2, 2, 2, 1]
    assert f.chain_births.tolist() == [2, 0, 1, 0]
    assert f.chain_deaths.tolist() == [0, 0, 1, 1]
    ch = tr.chains
    got = sorted(ch[["first_frame", "last_frame", "frames", "max_size", "size", "censored"]]
                 .itertuples(index=False, name=None))
    assert got == [(0, 1, 2, 4, 4.0, True), (0, 2, 3, 4, pytest.approx(10 / 3), True),
                   (2, 3, 2, 3, 3.0, True)]
    assert ch.chain.tolist() == [0, 1, 2]


def _reference_chains(frames, overlap=0.5):
    """Chain births/deaths per frame from peters_chains' grain sets, matched in pure Python."""
    prev, births, deaths, counts = [], [], [], []
    for _, pk, K, F in frames:
        ch = gn.analysis.peters_chains(gn.Contacts(K.n_grains, K.pairs, attrs={"force": F}, packing=pk))
        lab = ch.chain.to_numpy()
        cur = [frozenset(pk.ids[lab == c].tolist()) for c in range(ch.attrs["chains"])]
        cand = sorted(((len(a & b) / len(a | b), -i, -j) for i, a in enumerate(prev)
                       for j, b in enumerate(cur) if len(a & b) / len(a | b) >= overlap), reverse=True)
        used_o, used_n = set(), set()
        for _, i, j in cand:
            if -i not in used_o and -j not in used_n:
                used_o.add(-i)
                used_n.add(-j)
        counts.append(len(cur))
        births.append(len(cur) - len(used_n))
        deaths.append(len(prev) - len(used_o))
        prev = cur
    return counts, births, deaths


def test_chain_counts_against_python_matching():
    frames, _, _ = sequence(n_frames=10, n=150, seed=2, forces=True, drop=0.1, back=0.5)
    f = gn.frames.track(frames).frames
    counts, births, deaths = _reference_chains(frames)
    assert sum(counts) > 10
    assert f.chains.tolist() == counts
    assert f.chain_births.tolist() == births
    assert f.chain_deaths.tolist() == deaths
