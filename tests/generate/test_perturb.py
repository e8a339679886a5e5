"""Perturbations: what each keeps, what it changes, and that re-settled piles stay valid."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import granet as gn
from granet.generate import deposition, displace, insert, remove, supports_of, tilt


@pytest.fixture(scope="module", params=[2, 3])
def pile(request):
    dim = request.param
    return deposition(1500 if dim == 2 else 2500, dim=dim, radii=(0.6, 1.0), seed=8)


def dependents(sup, seeds):
    """Reference closure by plain iteration: grains resting, directly or not, on seeds."""
    out = set(int(s) for s in np.atleast_1d(seeds))
    changed = True
    while changed:
        changed = False
        for j in range(sup.shape[0]):
            if j not in out and any(int(s) in out for s in sup[j] if s >= 0):
                out.add(j)
                changed = True
    return np.array(sorted(out))


def test_supports_of_matches_recorded(pile, checks):
    pk, K = pile
    sup = supports_of(pk, K)[:, : pk.dim]
    ref = checks.support_table(pk, K)
    assert np.array_equal(np.sort(sup, axis=1), np.sort(ref, axis=1))


def test_remove_resettles_only_what_rested_on_it(pile, checks):
    pk, K = pile
    sup = checks.support_table(pk, K)
    # a grain carrying a handful of others, directly or not
    rng = np.random.default_rng(0)
    for i in rng.permutation(pk.n):
        group = dependents(sup, int(i))
        if 5 <= group.size <= 60:
            break
    i = int(i)
    new, K2 = remove(pk, i, K)
    checks.check_deposit(new, K2)
    assert new.n == pk.n - 1 and i not in set(new.ids.tolist())
    keep = np.setdiff1d(np.arange(pk.n), group)        # untouched grains: exactly in place
    idx = np.searchsorted(new.ids, keep)
    assert np.array_equal(new.ids[idx], keep)
    assert np.array_equal(new.centres[idx], pk.centres[keep])
    moved = np.setdiff1d(group, [i])
    midx = np.searchsorted(new.ids, moved)
    # the re-settled grains fell on the whole (single ones may be lifted out of an overlap)
    assert new.centres[midx, -1].mean() < pk.centres[moved, -1].mean()
    assert np.abs(new.centres[midx] - pk.centres[moved]).max() > 0.1
    # weights and radii follow their grains
    assert np.array_equal(new.radii[idx], pk.radii[keep])
    assert new.weights.sum() == pytest.approx(pk.weights.sum() - pk.weights[i])


def test_displace_without_resettle_moves_exactly_k_grains(pile):
    pk, K = pile
    new, Kg, moved = displace(pk, 5, 0.3, seed=1, resettle=False)
    box = np.r_[np.asarray(pk.box), np.inf]
    delta = np.asarray(new.centres) - np.asarray(pk.centres)
    delta[:, :-1] -= box[:-1] * np.round(delta[:, :-1] / box[:-1])
    dist = np.linalg.norm(delta, axis=1)
    assert moved.size == 5 and not np.any(pk.on_floor[moved])
    assert np.allclose(dist[moved], 0.3) and np.all(dist[np.setdiff1d(np.arange(pk.n), moved)] == 0)
    assert isinstance(Kg, gn.Contacts) and Kg.packing is new


def test_displace_with_resettle(pile, checks):
    pk, K = pile
    sup = checks.support_table(pk, K)
    new, K2, moved = displace(pk, 4, 0.8, seed=5, K=K)
    checks.check_deposit(new, K2)
    assert new.n == pk.n and np.array_equal(new.ids, pk.ids)
    group = dependents(sup, moved)
    keep = np.setdiff1d(np.arange(pk.n), group)
    assert np.array_equal(new.centres[keep], pk.centres[keep])
    # the untouched grains keep their supports
    s_new = checks.support_table(new, K2)
    assert np.array_equal(s_new[keep], sup[keep])


def test_insert_drops_one_grain(pile, checks):
    pk, K = pile
    new, K2 = insert(pk, 0.8, K, seed=3)
    checks.check_deposit(new, K2)
    assert new.n == pk.n + 1 and new.ids[-1] == pk.ids.max() + 1
    assert np.array_equal(new.centres[:-1], pk.centres)
    assert new.weights[-1] == pytest.approx(np.pi * 0.64 if pk.dim == 2 else 4 / 3 * np.pi * 0.512)
    assert np.array_equal(checks.support_table(new, K2)[:-1], checks.support_table(pk, K))


def test_without_recorded_supports_geometry_is_used(checks):
    # the geometric contacts oriented by height give the recorded supports of every grain
    # not in a wedge contact (a support not below the grain it carries)
    pk, K = deposition(600, dim=2, radii=(0.5, 1.0), seed=21)
    rec = np.sort(checks.support_table(pk, K), axis=1)
    geo = np.sort(supports_of(pk, gn.contacts(pk))[:, :2], axis=1)
    z = np.asarray(pk.centres)[:, -1]
    s = np.asarray(K.attrs["sender"])
    t = np.where(K.pairs[:, 0] == s, K.pairs[:, 1], K.pairs[:, 0])
    wedge = z[t] >= z[s]                  # a support not below the grain it carries
    plain = ~pk.on_floor
    plain[s[wedge]] = plain[t[wedge]] = False
    assert plain.sum() > 0.9 * (~pk.on_floor).sum()
    assert np.array_equal(geo[plain], rec[plain])
    # where both relations give the same dependents, removal gives the same pile
    full = supports_of(pk, gn.contacts(pk))
    for i in range(300, pk.n):
        if np.array_equal(dependents(full, i), dependents(checks.support_table(pk, K), i)):
            break
    a, Ka = remove(pk, i, K)
    b, Kb = remove(pk, i)              # default: geometric contacts oriented by height
    assert np.array_equal(a.centres, b.centres)
    checks.check_deposit(a, Ka)


def test_tilt_keeps_everything_but_down(pile):
    pk, K = pile
    t = tilt(pk, 0.2)
    assert np.array_equal(t.centres, pk.centres) and np.array_equal(t.on_floor, pk.on_floor)
    assert t.down == pytest.approx(np.r_[np.sin(0.2), np.zeros(pk.dim - 2), -np.cos(0.2)])
    T0, T1 = gn.transmission(pk, K), gn.transmission(t, K)
    # the same contacts re-oriented: some flip, weight is still conserved
    e0 = set(zip(T0.senders.tolist(), T0.supporters.tolist()))
    e1 = set(zip(T1.senders.tolist(), T1.supporters.tolist()))
    assert e0 != e1
    assert gn.propagate(T1).floor.sum() + gn.propagate(T1).unsupported.sum() == pytest.approx(pk.weights.sum())


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 10**6), grain=st.integers(0, 10**6), delta=st.floats(0.0, 3.0))
def test_property_perturbations_keep_a_valid_deposit(seed, grain, delta, checks):
    pk, K = deposition(300, dim=2 + seed % 2, radii=(0.5, 1.0), seed=seed)
    i = grain % pk.n
    new, K2 = remove(pk, i, K, seed=seed)
    checks.check_deposit(new, K2)
    new, K2, _ = displace(new, 0, delta, seed=seed, K=K2, grains=[i % new.n])
    checks.check_deposit(new, K2)
    new, K2 = insert(new, 0.7, K2, seed=seed)
    checks.check_deposit(new, K2)


def test_errors(pile):
    pk, K = pile
    with pytest.raises(gn.InputError, match="only"):
        displace(pk, pk.n, 0.1, K=K)
    with pytest.raises(gn.InputError, match="outside"):
        remove(pk, pk.n, K)
    with pytest.raises(gn.InputError, match="vertical gravity"):
        remove(tilt(pk, 0.1), 0, K)
    with pytest.raises(gn.InputError, match="radius"):
        insert(pk, -1.0, K)
    with pytest.raises(gn.InputError, match="periodic"):
        remove(gn.Packing([[0.0, 1.0], [5.0, 1.0]], 1.0), 0, None)
