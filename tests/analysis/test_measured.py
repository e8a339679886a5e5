"""The measured force network (gn.analysis.contact_forces, coordination, force_distribution,
stress_tensors, packing_stress, stress_profile, fabric_tensor, strong_weak_networks) on the
committed LAMMPS depositions, against references computed from the raw dump text
(tests/lammps_raw.py: numpy/pandas only)."""

import numpy as np
import pandas as pd
import pytest
from scipy import stats

import granet as gn
from lammps_raw import raw
from lammps_refs import load_reference

NAMES = ["2d", "3d", "isostatic2d"]


@pytest.fixture(scope="module", params=NAMES)
def case(request):
    return load_reference(request.param), raw(request.param)


def _ids(ref):
    return np.asarray(ref.packing.ids)


def _raw_fn(r):
    dist = np.linalg.norm(r.d, axis=1)
    u = r.d / dist[:, None]                          # from j to i: a repulsive force on i is along u
    fn = np.einsum("ij,ij->i", r.f_on_i, u)
    ft = np.linalg.norm(r.f_on_i - fn[:, None] * u, axis=1)
    return fn, ft, u


def _key(a, b):
    return np.minimum(a, b) * 10**6 + np.maximum(a, b)


def test_contact_forces_are_the_dumped_forces(case):
    ref, r = case
    cf = gn.analysis.contact_forces(ref.contacts, walls=ref.table)
    gg = cf[cf.j >= 0]
    assert len(gg) == r.i.size == ref.contacts.n_pairs
    ids = _ids(ref)
    mine = pd.DataFrame({"k": _key(ids[gg.i], ids[gg.j]), "fn": gg.fn.to_numpy(), "ft": gg.ft.to_numpy(),
                         "f": gg.f.to_numpy()}).set_index("k")
    fn, ft, _ = _raw_fn(r)
    theirs = pd.DataFrame({"k": _key(r.i, r.j), "fn": fn, "ft": ft,
                           "f": np.linalg.norm(r.f_on_i, axis=1)}).set_index("k").loc[mine.index]
    scale = theirs.f.max()
    for c in ("fn", "ft", "f"):
        np.testing.assert_allclose(mine[c], theirs[c], rtol=0, atol=1e-9 * scale)
    assert (mine.fn > 0).all()
    # wall rows: one per (grain, wall) of the dump's contact flags
    w = cf[cf.j == -1]
    assert len(w) == r.wall_id.size
    xw = r.grains.loc[r.wall_id, list(r.axes)].to_numpy()
    n = (r.wall_point - xw) / np.linalg.norm(r.wall_point - xw, axis=1)[:, None]   # grain -> wall
    fnw = -np.einsum("ij,ij->i", r.wall_force, n)                                   # by the grain on it
    key_m = pd.Series(w.fn.to_numpy(), index=[f"{a}:{b}" for a, b in zip(ids[w.i], w.wall)]).sort_index()
    key_r = pd.Series(fnw, index=[f"{a}:{b}" for a, b in zip(r.wall_id, np.repeat(
        ["floor", "sides"], [int((r.grains["f_floor[1]"] == 1).sum()), r.wall_id.size
                             - int((r.grains["f_floor[1]"] == 1).sum())]))]).sort_index()
    np.testing.assert_allclose(key_m.to_numpy(), key_r.to_numpy(), rtol=1e-9)
    # lumped ("auto"): one row per grain, |f| = |sum of its wall forces|
    auto = gn.analysis.contact_forces(ref.contacts)
    aw = auto[auto.j == -1]
    tot = pd.DataFrame(r.wall_force, index=r.wall_id).groupby(level=0).sum()
    np.testing.assert_allclose(aw.f.to_numpy(), np.linalg.norm(tot.loc[ids[aw.i]].to_numpy(), axis=1),
                               rtol=1e-9)
    assert aw.ft.isna().all() and (auto.j >= 0).sum() == len(gg)


def _raw_rattlers(r, zmin, tol=1e-6):
    """Plain-Python iterated rattler removal on the raw dump (walls: one contact per flag)."""
    f = np.r_[np.linalg.norm(r.f_on_i, axis=1), np.linalg.norm(r.wall_force, axis=1)]
    thr = tol * f.mean()
    carry = f[: r.i.size] > thr
    nb = {int(k): [] for k in r.grains.index}
    for a, b in zip(r.i[carry], r.j[carry]):
        nb[int(a)].append(int(b))
        nb[int(b)].append(int(a))
    walls = {int(k): 0 for k in r.grains.index}
    for k, ok in zip(r.wall_id, f[r.i.size:] > thr):
        walls[int(k)] += int(ok)
    z0 = {k: len(v) + walls[k] for k, v in nb.items()}
    ratt = set()
    while True:
        new = {k for k in nb if k not in ratt and sum(o not in ratt for o in nb[k]) + walls[k] < zmin}
        if not new:
            break
        ratt |= new
    zm = {k: 0 if k in ratt else sum(o not in ratt for o in nb[k]) + walls[k] for k in nb}
    return ratt, z0, zm


@pytest.mark.parametrize("gravity", [True, False])
def test_rattlers_and_coordination_against_an_independent_removal(case, gravity):
    ref, r = case
    c = gn.analysis.coordination(ref.packing, ref.contacts, walls=ref.table, gravity=gravity)
    fric = ref.name != "isostatic2d"
    assert c.attrs["frictional"] is fric
    zmin = 2 if fric else (2 if gravity else 3)
    ratt, z0, zm = _raw_rattlers(r, zmin)
    ids = _ids(ref)
    assert set(ids[c.rattler.to_numpy()]) == ratt
    np.testing.assert_array_equal(c.z, [z0[int(k)] for k in ids])
    np.testing.assert_array_equal(c.z_m, [zm[int(k)] for k in ids])
    keep = [k for k in zm if k not in ratt]
    assert c.attrs["z_m"] == pytest.approx(np.mean([zm[k] for k in keep]), rel=1e-12)
    assert c.attrs["rattler_fraction"] == pytest.approx(len(ratt) / len(zm), rel=1e-12)
    assert c.attrs["z_iso"] == (r.dim + 1 if fric else 2 * r.dim)
    assert c.attrs["rule"] == ("frictional: z < 2" if fric else
                               "frictionless under gravity: z < 2" if gravity else "frictionless: z < 3")
    if not fric and not gravity:   # the jammed rule marks many weight-carrying grains (documented)
        assert c.attrs["rattler_fraction"] > 0.2
    if fric or gravity:
        assert c.attrs["rattler_fraction"] < 0.01


def test_wedged_grains_have_every_contact_above_their_centre():
    ref, r = load_reference("2d"), raw("2d")
    c = gn.analysis.coordination(ref.packing, ref.contacts, walls=ref.table)
    ids = _ids(ref)
    R = r.grains.radius
    t = R.loc[r.i].to_numpy() / (R.loc[r.i].to_numpy() + R.loc[r.j].to_numpy())
    # contact point height relative to each centre (y up; d = x_i - x_j)
    up_i = -t * r.d[:, 1] > 1e-9 * R.loc[r.i].to_numpy()
    up_j = (1 - t) * r.d[:, 1] > 1e-9 * R.loc[r.j].to_numpy()
    below = pd.concat([pd.Series(~up_i, index=r.i), pd.Series(~up_j, index=r.j),
                       pd.Series(True, index=r.wall_id)]).groupby(level=0).sum()
    ratt, _, _ = _raw_rattlers(r, 2)
    want = {int(k) for k, v in below.items() if v == 0 and int(k) not in ratt}
    assert set(ids[c.wedged.to_numpy()]) == want and len(want) > 0
    assert c.attrs["wedged"] == len(want)
    # frictionless data: nobody is wedged
    iso = load_reference("isostatic2d")
    assert not gn.analysis.coordination(iso.packing, iso.contacts, walls=iso.table).wedged.any()


def test_force_distribution_against_the_raw_normal_forces(case):
    """x = f_n/<f_n>; the exponential tail's likelihood prod (1/λ) exp(-(x-1)/λ) over x > 1 is
    largest where n/λ = Σ(x-1)/λ², i.e. λ = mean(x - 1); the power law (θ+1) x^θ on (0, 1) at
    n/(θ+1) + Σ ln x = 0."""
    ref, r = case
    fn, ft, u = _raw_fn(r)
    x = fn / fn.mean()
    fd = gn.analysis.force_distribution(ref.contacts, n_gof=50, seed=1, mu=0.5)
    row = fd.set_index("law")
    tail = x[x > 1] - 1
    assert row.loc["exponential_tail", "n"] == tail.size
    assert row.loc["exponential_tail", "decay"] == pytest.approx(tail.mean(), rel=1e-9)
    assert row.loc["exponential_tail", "ks_stat"] == pytest.approx(
        stats.kstest(tail, "expon", args=(0, tail.mean())).statistic, rel=1e-9)
    lo = x[x < 1]
    assert row.loc["power_law_below_mean", "exponent"] == pytest.approx(-1 - lo.size / np.log(lo).sum(),
                                                                        rel=1e-9)
    a, _, scale = stats.gamma.fit(x, floc=0)
    assert row.loc["gamma", "shape"] == pytest.approx(a, rel=1e-4)
    assert row.loc["gamma", "scale"] == pytest.approx(scale, rel=1e-4)
    for p in fd.ks_pvalue:
        assert 1 / 51 <= p <= 1
    m = fd.attrs["moments"].iloc[0]
    assert m.mean_fn == pytest.approx(fn.mean(), rel=1e-9)
    for k in (2, 3, 4):
        assert m[f"m{k}"] == pytest.approx(np.mean(x**k), rel=1e-9)
    assert m.below_mean == pytest.approx(np.mean(x < 1), rel=1e-12)
    mob = fd.attrs["mobilisation"].iloc[0]
    ratio = ft / (0.5 * fn)
    assert mob.q50 == pytest.approx(np.quantile(ratio, 0.5), rel=1e-9)
    assert mob["max"] == pytest.approx(ratio.max(), rel=1e-9)
    assert mob.coulomb_fraction == np.mean(ratio >= 1 - 1e-3)
    if ref.name != "isostatic2d":   # Coulomb mu = 0.5 in the input script: never exceeded
        assert mob.above_limit == 0 and ratio.max() <= 1 + 1e-9


def test_force_distribution_per_depth_slab(case):
    ref, r = case
    fn, _, _ = _raw_fn(r)
    R = r.grains.radius
    t = R.loc[r.i].to_numpy() / (R.loc[r.i].to_numpy() + R.loc[r.j].to_numpy())
    height = r.grains.loc[r.i, r.axes[-1]].to_numpy() - t * r.d[:, -1]     # contact point, up axis
    depth = -height
    edges = np.linspace(depth.min(), depth.max(), 4)
    slab = np.clip(np.digitize(depth, edges) - 1, 0, 2)
    fd = gn.analysis.force_distribution(ref.contacts, slabs=3, n_gof=0)
    assert fd.slab.tolist() == [-1] * 3 + [0] * 3 + [1] * 3 + [2] * 3
    tails = fd[fd.law == "exponential_tail"].set_index("slab")
    for s in range(3):
        f = fn[slab == s]
        x = f / f.mean()
        assert tails.loc[s, "contacts"] == f.size
        assert tails.loc[s, "mean_fn"] == pytest.approx(f.mean(), rel=1e-9)
        assert tails.loc[s, "decay"] == pytest.approx(np.mean(x[x > 1] - 1), rel=1e-9)
    # deeper slabs carry more: the slab means grow with depth (gravity)
    assert tails.loc[0, "mean_fn"] < tails.loc[1, "mean_fn"] < tails.loc[2, "mean_fn"]


def _raw_virial(r, lever="point"):
    """Σ l ⊗ F over grain pairs (l from i to j, F by i on j: l ⊗ F = d ⊗ f_on_i) plus the wall
    terms r ⊗ (force by the grain on the wall)."""
    v = r.d.T @ r.f_on_i
    x = r.grains.loc[r.wall_id, list(r.axes)].to_numpy()
    by = -r.wall_force
    if lever == "point":
        lev = r.wall_point - x
    else:   # the lumped convention: the surface point along the (total) wall force
        tot = pd.DataFrame(by, index=r.wall_id).groupby(level=0).sum()
        by = tot.to_numpy()
        rad = r.grains.loc[tot.index, "radius"].to_numpy()
        lev = rad[:, None] * by / np.linalg.norm(by, axis=1)[:, None]
    return v + lev.T @ by


def test_packing_stress_is_the_virial_of_the_dumped_forces(case):
    ref, r = case
    rad = r.grains.radius.to_numpy()
    V = float(np.sum(np.pi * rad**2 if r.dim == 2 else 4 / 3 * np.pi * rad**3))
    want = _raw_virial(r) / V
    got = gn.analysis.packing_stress(ref.packing, ref.contacts, walls=ref.table)
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-10 * np.abs(want).max())
    auto = gn.analysis.packing_stress(ref.packing, ref.contacts, volume=2 * V)
    np.testing.assert_allclose(auto, _raw_virial(r, "lumped") / (2 * V), rtol=0,
                               atol=1e-10 * np.abs(want).max())
    # the virial of a static packing is symmetric up to the DEM's torque residual
    assert np.abs(got - got.T).max() < 1e-4 * np.abs(got).max()
    # the grain tensors: their volume-weighted sum is the packing's (symmetric part)
    st = gn.analysis.stress_tensors(ref.packing, ref.contacts, walls=ref.table)
    ax = r.axes
    sym = 0.5 * (got + got.T)
    for a in range(r.dim):
        for b in range(a, r.dim):
            col = f"s{ax[a]}{ax[b]}"
            assert np.sum(st[col] * st.volume) / V == pytest.approx(sym[a, b], abs=1e-10 * np.abs(sym).max())
    np.testing.assert_allclose(st.attrs["packing"], got, rtol=1e-12, atol=1e-14 * np.abs(got).max())


def test_grain_stress_against_the_raw_contacts(case):
    ref, r = case
    R = r.grains.radius
    ri, rj = R.loc[r.i].to_numpy(), R.loc[r.j].to_numpy()
    t = ri / (ri + rj)
    # on i: lever -t d (d = x_i - x_j), force f_on_i; on j: lever (1 - t) d, force -f_on_i;
    # compression positive: sigma V = -Σ lever ⊗ force
    lev = np.vstack([-t[:, None] * r.d, (1 - t)[:, None] * r.d,
                     r.wall_point - r.grains.loc[r.wall_id, list(r.axes)].to_numpy()])
    frc = np.vstack([r.f_on_i, -r.f_on_i, r.wall_force])
    who = np.r_[r.i, r.j, r.wall_id]
    terms = -np.einsum("ka,kb->kab", lev, frc).reshape(len(who), -1)
    S = pd.DataFrame(terms, index=who).groupby(level=0).sum()
    vol = np.pi * R**2 if r.dim == 2 else 4 / 3 * np.pi * R**3
    st = gn.analysis.stress_tensors(ref.packing, ref.contacts, walls=ref.table).set_index("id")
    S = S.reindex(st.index, fill_value=0.0)
    d = r.dim
    M = S.to_numpy().reshape(-1, d, d) / vol.loc[st.index].to_numpy()[:, None, None]
    M = 0.5 * (M + np.swapaxes(M, 1, 2))
    scale = np.abs(M).max()
    ax = r.axes
    for a in range(d):
        for b in range(a, d):
            np.testing.assert_allclose(st[f"s{ax[a]}{ax[b]}"], M[:, a, b], rtol=0, atol=1e-10 * scale)
    ev = np.linalg.eigvalsh(M)
    np.testing.assert_allclose(st.s1, ev[:, -1], rtol=0, atol=1e-10 * scale)
    np.testing.assert_allclose(st.pressure, np.trace(M, axis1=1, axis2=2) / d, rtol=0, atol=1e-10 * scale)
    dev = M - (np.trace(M, axis1=1, axis2=2) / d)[:, None, None] * np.eye(d)
    np.testing.assert_allclose(st.deviatoric, np.sqrt(0.5 * np.sum(dev**2, axis=(1, 2))), rtol=0,
                               atol=1e-9 * scale)
    if d == 2:
        np.testing.assert_allclose(st.deviatoric, (ev[:, 1] - ev[:, 0]) / 2, rtol=0, atol=1e-9 * scale)
    # torque balance of the static state: the grain tensors are symmetric to the DEM residual
    assert st.asymmetry.max() < 1e-3


def test_stress_profile_load_is_the_weight_above(case):
    """Without side-wall friction (periodic sides, or frictionless walls) the vertical force
    across every horizontal plane is the weight above it (static balance)."""
    ref, r = case
    prof = gn.analysis.stress_profile(ref.packing, ref.contacts, bins=7, walls=ref.table)
    mass = r.grains["mass"].to_numpy()
    h = -r.grains[r.axes[-1]].to_numpy()     # depth, down = -last axis
    h = h - h.min()
    lo, hi = prof.depth_lo.to_numpy(), prof.depth_hi.to_numpy()
    want = mass @ np.clip((hi - h[:, None]) / (hi - lo), 0, 1)
    np.testing.assert_allclose(prof.weight_above, want, rtol=1e-12)
    np.testing.assert_allclose(prof.load, want, rtol=0, atol=1e-6 * mass.sum())
    assert prof.grains.sum() == len(mass)
    assert (np.diff(prof.sigma_vv) > 0).all()        # hydrostatic-like growth with depth
    assert (prof.k_ratio.between(0.3, 1.5)).all()


def test_strong_weak_networks_and_fabric_against_raw(case):
    ref, r = case
    fn, _, u = _raw_fn(r)
    strong = fn > fn.mean()
    tw = np.einsum("ij,ij->i", r.d, r.f_on_i)      # trace of l ⊗ F per contact
    t = gn.analysis.strong_weak_networks(ref.contacts).set_index("network")
    assert t.loc["strong", "contacts"] == strong.sum()
    assert t.loc["strong", "fraction_of_contacts"] == pytest.approx(strong.mean(), rel=1e-12)
    assert t.loc["strong", "fraction_of_stress"] == pytest.approx(tw[strong].sum() / tw.sum(), rel=1e-9)
    assert t.fraction_of_stress.sum() == pytest.approx(1, rel=1e-12)
    # Radjai et al. 1998: the strong network (about 1/3 of the contacts) carries most of the
    # pressure and nearly all the deviatoric stress
    assert 0.25 < t.loc["strong", "fraction_of_contacts"] < 0.45
    assert t.loc["strong", "fraction_of_stress"] > 0.65
    phi = gn.analysis.fabric_tensor(ref.contacts)
    np.testing.assert_allclose(phi, u.T @ u / len(u), rtol=0, atol=1e-12)
    assert np.trace(phi) == pytest.approx(1, rel=1e-12)
    ev = np.linalg.eigvalsh(u[strong].T @ u[strong] / strong.sum())
    assert t.loc["strong", "anisotropy"] == pytest.approx(ev[-1] - ev[0], rel=1e-9)
    ids = _ids(ref)
    pairs = ref.contacts.pairs
    at = pd.Index(_key(r.i, r.j)).get_indexer(_key(ids[pairs[:, 0]], ids[pairs[:, 1]]))  # K order
    assert (at >= 0).all()
    np.testing.assert_allclose(gn.analysis.fabric_tensor(ref.contacts, subset=strong[at]),
                               u[strong].T @ u[strong] / strong.sum(), atol=1e-12)
    np.testing.assert_allclose(gn.analysis.fabric_tensor(ref.contacts, subset=np.flatnonzero(strong[at])),
                               u[strong].T @ u[strong] / strong.sum(), atol=1e-12)
