"""Sequential deposition: literature values (Visscher & Bolsterli 1972) and invariants."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import granet as gn
from granet.generate import deposition, support_contacts


def slab_fraction(pk, z1, z2):
    """Exact solid fraction of the slab z1 < z < z2 (disk / sphere sections)."""
    z, r = np.asarray(pk.centres)[:, -1], np.asarray(pk.radii)

    def below(h):
        t = np.clip((h - z) / r, -1, 1)
        if pk.dim == 2:
            return r**2 * (t * np.sqrt(1 - t**2) + np.arcsin(t) + np.pi / 2)
        return np.pi * r**3 * (2 / 3 + t - t**3 / 3)

    return float((below(z2) - below(z1)).sum() / (np.prod(pk.box) * (z2 - z1)))


def bulk_slab(pk, margin):
    """Heights [margin, lowest local surface - margin]: away from floor and free surface."""
    x, r = np.asarray(pk.centres), np.asarray(pk.radii)
    cell = 4 * 2 * r.max()
    nb = np.maximum((np.asarray(pk.box) // cell).astype(int), 1)
    idx = np.zeros(pk.n, dtype=int)
    for a in range(pk.dim - 1):
        idx = idx * nb[a] + np.minimum((x[:, a] / pk.box[a] * nb[a]).astype(int), nb[a] - 1)
    top = np.full(int(np.prod(nb)), -np.inf)
    np.maximum.at(top, idx, x[:, -1])
    return margin, float(top.min()) - margin


@pytest.fixture(scope="module")
def pile2d():
    return deposition(20000, dim=2, seed=3)


@pytest.fixture(scope="module")
def pile3d():
    return deposition(30000, dim=3, seed=3)


def test_2d_bulk_packing_fraction_and_contact_number(pile2d):
    pk, K = pile2d
    z1, z2 = bulk_slab(pk, margin=20.0)
    assert z2 - z1 > 100  # a thick bulk slab
    phi = slab_fraction(pk, z1, z2)
    assert abs(phi - 0.82) <= 0.015, phi
    z = np.asarray(pk.centres)[:, -1]
    inside = (z > z1) & (z < z2)
    assert abs(K.degree[inside].mean() - 4.0) <= 0.03
    # the same from geometry: contacts found within a small tolerance
    Kg = gn.contacts(pk, tol=1e-6)
    assert abs(Kg.degree[inside].mean() - 4.0) <= 0.05


def test_3d_bulk_packing_fraction_and_contact_number(pile3d):
    pk, K = pile3d
    z1, z2 = bulk_slab(pk, margin=8.0)
    assert z2 - z1 > 25
    phi = slab_fraction(pk, z1, z2)
    assert abs(phi - 0.58) <= 0.02, phi
    z = np.asarray(pk.centres)[:, -1]
    inside = (z > z1) & (z < z2)
    assert abs(K.degree[inside].mean() - 6.0) <= 0.05


def test_floor_and_surface_are_looser_than_bulk(pile2d):
    # sanity of the slab measure: the profile drops at the free surface
    pk, _ = pile2d
    z1, z2 = bulk_slab(pk, 20.0)
    top = float(np.asarray(pk.centres)[:, -1].max())
    assert slab_fraction(pk, z2 + 20.0, top) < 0.75 < slab_fraction(pk, z1, z2)


@pytest.mark.parametrize("which", ["pile2d", "pile3d"])
def test_invariants_of_large_piles(which, request, checks):
    pk, K = request.getfixturevalue(which)
    sup = checks.check_deposit(pk, K)
    # supports were deposited before the grain they carry
    g = np.flatnonzero(~pk.on_floor)
    assert np.all(sup[g] < g[:, None])
    # consistent with geometry: K is contained in the contacts found with a small tolerance
    assert gn.contacts(pk, tol=1e-6).contains(K)
    assert isinstance(K, gn.Contacts) and K.packing is pk
    assert pk.box.shape == (pk.dim - 1,)


def test_exact_orientation_gives_a_conserving_dag(pile3d):
    pk, K = pile3d
    s = np.asarray(K.attrs["sender"])
    t = np.where(K.pairs[:, 0] == s, K.pairs[:, 1], K.pairs[:, 0])
    T = gn.Transmission.from_arrays(pk.n, s, t, np.full(s.size, 1 / 3), packing=pk, strict=True)
    res = gn.propagate(T)
    assert res.floor.sum() == pytest.approx(pk.weights.sum(), rel=1e-12)
    assert np.all(res.unsupported == 0)


def test_same_seed_same_packing():
    a, Ka = deposition(3000, dim=3, radii=(0.5, 1.0), seed=11)
    b, Kb = deposition(3000, dim=3, radii=(0.5, 1.0), seed=np.random.default_rng(11))
    c, _ = deposition(3000, dim=3, radii=(0.5, 1.0), seed=12)
    assert np.array_equal(a.centres, b.centres) and np.array_equal(Ka.pairs, Kb.pairs)
    assert not np.array_equal(a.centres, c.centres)


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("radii", [(0.5, 1.0), ("bidisperse", 0.7, 1.0, 0.3)])
def test_polydisperse(dim, radii, checks):
    n = 4000 if dim == 2 else 5000
    pk, K = deposition(n, dim=dim, radii=radii, seed=5)
    checks.check_deposit(pk, K)
    r = np.asarray(pk.radii)
    if radii[0] == "bidisperse":
        assert np.sum(r == 1.0) == round(0.3 * n) and set(np.unique(r)) == {0.7, 1.0}
    else:
        assert 0.5 <= r.min() and r.max() <= 1.0 and r.std() > 0.1


def test_given_radii_and_width(checks):
    r = np.r_[np.full(500, 0.6), np.full(500, 1.2)]
    pk, K = deposition(1000, radii=r, width=40.0, seed=1)
    checks.check_deposit(pk, K)
    assert np.array_equal(pk.radii, r) and pk.box.tolist() == [40.0]
    # the large grains came last, so they sit on top
    assert np.median(pk.centres[500:, 1]) > np.median(pk.centres[:500, 1])


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**31), n=st.integers(1, 400), dim=st.sampled_from([2, 3]),
       lo=st.floats(0.2, 1.0))
def test_property_invariants(seed, n, dim, lo, checks):
    pk, K = deposition(n, dim=dim, radii=(lo, 1.0), seed=seed)
    checks.check_deposit(pk, K)
    assert K.n_pairs == dim * int((~pk.on_floor).sum())


def test_support_contacts_attributes(pile2d):
    pk, K = pile2d
    assert np.max(np.abs(K.attrs["gap"])) < 1e-9
    nrm = np.asarray(K.attrs["normal"])
    d = pk.displacement(K.pairs[:, 0], K.pairs[:, 1])
    assert np.allclose(nrm, d / np.linalg.norm(d, axis=1)[:, None])
    sup = np.full((pk.n, 2), -1)
    sup[5] = [0, 1]
    K2 = support_contacts(pk, sup)
    assert K2.pairs.tolist() == [[0, 5], [1, 5]] and K2.attrs["sender"].tolist() == [5, 5]


@pytest.mark.parametrize("kwargs, match", [
    (dict(n=10, dim=4), "dim"),
    (dict(n=0), "positive integer"),
    (dict(n=10, radii=(1.0, 0.5)), "0 < a <= b"),
    (dict(n=10, radii=("bidisperse", 1, 2, 1.5)), "fraction"),
    (dict(n=10, radii="big"), "radii must be"),
    (dict(n=3, radii=[1.0, -1.0, 1.0]), "radius of grain 1"),
    (dict(n=3, radii=[1.0, 1.0]), "shape"),
    (dict(n=10, width=5.0), "at least 5 largest diameters"),
])
def test_bad_input(kwargs, match):
    with pytest.raises(gn.InputError, match=match):
        deposition(**kwargs)
