"""The measured force network: permuted grain ids, invariants (hypothesis), a PeGS frame,
degenerate samples, Peters chains on measured forces, and the real data sets."""

import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import granet as gn
from lammps_refs import load_reference

PEGS = Path(__file__).resolve().parents[1] / "data" / "pegs" / "Step09_0001_solved_NormWeightedAdjacencyMatrix.dlm"


def _permuted(ref, seed):
    """The same run with the grain rows and contact rows shuffled and the ids relabelled."""
    g = np.random.default_rng(seed)
    grains, table = ref.grains.copy(), ref.table.copy()
    old = grains["id"].to_numpy()
    new = g.permutation(10**6)[: old.size] + 7
    relabel = dict(zip(old.tolist(), new.tolist()))
    grains["id"] = new
    table["i"] = table["i"].map(relabel)
    table["j"] = table["j"].map(lambda v: relabel.get(v, v))
    grains = grains.iloc[g.permutation(len(grains))].reset_index(drop=True)
    table = table.iloc[g.permutation(len(table))].reset_index(drop=True)
    grains.attrs, table.attrs = dict(ref.grains.attrs), dict(ref.table.attrs)
    pk, K, _ = gn.io.from_tables(grains, table)
    return pk, K, table, relabel


@pytest.mark.parametrize("name", ["2d", "3d", "isostatic2d"])
def test_permuted_ids_give_the_same_results(name):
    ref = load_reference(name)
    pk2, K2, t2, relabel = _permuted(ref, 3)
    pk, K = ref.packing, ref.contacts
    ids = np.array([relabel[int(v)] for v in pk.ids])
    # per grain, matched by id
    for fn in (lambda p, k, t: gn.analysis.coordination(p, k, walls=t),
               lambda p, k, t: gn.analysis.stress_tensors(p, k, walls=t)):
        a = fn(pk, K, ref.table).assign(id=ids).set_index("id").drop(columns="grain")
        b = fn(pk2, K2, t2).set_index("id").drop(columns="grain").loc[a.index]
        pd.testing.assert_frame_equal(a, b, check_exact=False, rtol=1e-9, atol=1e-9 * 300)
    c1 = gn.analysis.coordination(pk, K, walls=ref.table).attrs
    c2 = gn.analysis.coordination(pk2, K2, walls=t2).attrs
    assert {k: v for k, v in c1.items() if k != "force_tol"} == {k: v for k, v in c2.items() if k != "force_tol"}
    for walls in ("auto", None):
        np.testing.assert_allclose(gn.analysis.packing_stress(pk, K, walls=walls if walls else None),
                                   gn.analysis.packing_stress(pk2, K2, walls=walls if walls else None),
                                   rtol=1e-10, atol=1e-12)
    fa = gn.analysis.force_distribution(K, slabs=2, n_gof=0, mu=0.5)
    fb = gn.analysis.force_distribution(K2, slabs=2, n_gof=0, mu=0.5)
    pd.testing.assert_frame_equal(fa, fb, check_exact=False, rtol=1e-10)
    pd.testing.assert_frame_equal(fa.attrs["mobilisation"], fb.attrs["mobilisation"], check_exact=False,
                                  rtol=1e-10)
    pd.testing.assert_frame_equal(gn.analysis.strong_weak_networks(K), gn.analysis.strong_weak_networks(K2),
                                  check_exact=False, rtol=1e-10)
    np.testing.assert_allclose(gn.analysis.fabric_tensor(K), gn.analysis.fabric_tensor(K2), atol=1e-12)
    pd.testing.assert_frame_equal(gn.analysis.stress_profile(pk, K, bins=4),
                                  gn.analysis.stress_profile(pk2, K2, bins=4), check_exact=False, rtol=1e-9)
    # Peters chains on the measured forces: the same chain partition and capable grains by id
    pa, pb = gn.analysis.peters_chains(K, pk), gn.analysis.peters_chains(K2, pk2)
    pa = pa.assign(id=ids).set_index("id")
    pb = pb.assign(id=np.asarray(pk2.ids)).set_index("id").loc[pa.index]
    assert (pa.capable == pb.capable).all() and pa.attrs["chains"] == pb.attrs["chains"] > 0
    np.testing.assert_allclose(pa.major_stress, pb.major_stress, rtol=1e-9, atol=1e-9)
    part = lambda df: sorted(sorted(s) for s in df[df.chain >= 0].groupby("chain").groups.values())  # noqa: E731
    assert part(pa) == part(pb)


def test_peters_chains_major_stress_is_the_grain_stress_without_walls():
    ref = load_reference("2d")
    pc = gn.analysis.peters_chains(ref.contacts, ref.packing)
    st = gn.analysis.stress_tensors(ref.packing, ref.contacts, walls=None)
    np.testing.assert_allclose(pc.major_stress, st.s1 * st.volume, rtol=1e-9, atol=1e-9)
    # chains are made of capable grains, linked along their major stress
    assert pc.capable[pc.chain >= 0].all()


def _rotation(d, angles):
    if d == 2:
        c, s = np.cos(angles[0]), np.sin(angles[0])
        return np.array([[c, -s], [s, c]])
    q, _ = np.linalg.qr(np.array(angles[:9]).reshape(3, 3) + 3 * np.eye(3))
    return q


@settings(max_examples=40, deadline=None)
@given(d=st.sampled_from([2, 3]), seed=st.integers(0, 2**31 - 1),
       angles=st.lists(st.floats(-3, 3), min_size=9, max_size=9))
def test_central_forces_give_symmetric_tensors_with_rotation_invariants(d, seed, angles):
    g = np.random.default_rng(seed)
    n = int(g.integers(3, 30))
    x = g.uniform(0, 10, (n, d))
    m = int(g.integers(1, 3 * n))
    p = g.integers(0, n, (m, 2))
    p = p[p[:, 0] != p[:, 1]]
    if len(p) == 0:
        return
    b = x[p[:, 1]] - x[p[:, 0]]
    F = g.uniform(0.1, 2.0, len(p))[:, None] * b / np.linalg.norm(b, axis=1)[:, None]   # central, repulsive
    Q = _rotation(d, angles)
    rows = []
    for xx, FF in ((x, F), (x @ Q.T, F @ Q.T)):
        pk = gn.Packing(xx + 100, 0.01, floor=None)
        K = gn.Contacts(n, p, attrs={"force": FF}, packing=pk)
        rows.append((gn.analysis.stress_tensors(pk, K, walls=None), gn.analysis.packing_stress(pk, K, walls=None),
                     gn.analysis.fabric_tensor(K)))
    (s0, P0, phi0), (s1, P1, phi1) = rows
    np.testing.assert_allclose(P0, P0.T, atol=1e-9 * np.abs(P0).max())        # symmetric
    np.testing.assert_allclose(P1, Q @ P0 @ Q.T, atol=1e-9 * np.abs(P0).max())  # a tensor
    assert np.all(np.linalg.eigvalsh(P0) >= -1e-9 * np.abs(P0).max())       # repulsive: compression
    assert np.abs(s0.asymmetry).max() < 1e-9
    for c in ["pressure", "deviatoric", "s1", "s2"] + (["s3"] if d == 3 else []):
        np.testing.assert_allclose(s1[c], s0[c], rtol=1e-7, atol=1e-9 * max(1.0, s0[c].abs().max()))
    assert np.trace(phi0) == pytest.approx(1.0, rel=1e-12)
    np.testing.assert_allclose(phi1, Q @ phi0 @ Q.T, atol=1e-12)
    # Σ V_i σ_i = V σ for any forces (here: the central ones)
    V = s0.volume.sum()
    np.testing.assert_allclose(np.sum(s0.pressure * s0.volume), np.trace(P0) / d * V,
                               rtol=1e-9, atol=1e-12)


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_grain_tensors_sum_to_the_packing_tensor_for_any_forces(seed):
    g = np.random.default_rng(seed)
    n, d = int(g.integers(2, 25)), int(g.integers(2, 4))
    x = g.uniform(0, 5, (n, d))
    p = g.integers(0, n, (int(g.integers(1, 40)), 2))
    p = p[p[:, 0] != p[:, 1]]
    if len(p) == 0:
        return
    pk = gn.Packing(x + 10, g.uniform(0.01, 0.05, n), floor=None)
    wf = g.normal(size=(n, d)) * (g.random((n, 1)) < 0.3)
    K = gn.Contacts(n, p, attrs={"force": g.normal(size=(len(p), d))}, packing=pk, wall_forces=wf)
    st_ = gn.analysis.stress_tensors(pk, K)
    P = gn.analysis.packing_stress(pk, K)
    sym = 0.5 * (P + P.T)
    ax = "xyz"
    V = st_.volume.sum()
    for a in range(d):
        for b in range(a, d):
            assert np.sum(st_[f"s{ax[a]}{ax[b]}"] * st_.volume) / V == pytest.approx(
                sym[a, b], abs=1e-9 * max(1.0, np.abs(sym).max()))


def _pegs():
    g = gn.io.read_grains(PEGS)
    with pytest.warns(gn.GranetWarning, match="fitted on one disk only"):
        c = gn.io.read_contacts(PEGS)
    return g, c


def test_pegs_frame():
    g, c = _pegs()
    pk, K, _ = gn.io.from_tables(g, c, down=[0, 1])        # image coordinates
    cf = gn.analysis.contact_forces(K, walls=None)
    ids = np.asarray(pk.ids)
    got = cf.assign(a=ids[cf.i], b=ids[cf.j]).set_index(["a", "b"]).sort_index()
    want = c.set_index(["i", "j"]).sort_index()
    np.testing.assert_allclose(got.fn, want.fn, rtol=1e-12)
    np.testing.assert_allclose(got.ft, want.ft.abs(), rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(got.f, np.hypot(want.fn, want.ft), rtol=1e-12)
    # the virial by hand: l from i to j, F = fn n + ft t (t = (-n_y, n_x))
    xy = g.set_index("id")[["x", "y"]]
    l = xy.loc[want.index.get_level_values(1)].to_numpy() - xy.loc[want.index.get_level_values(0)].to_numpy()
    n = l / np.linalg.norm(l, axis=1)[:, None]
    F = want.fn.to_numpy()[:, None] * n + want.ft.to_numpy()[:, None] * np.c_[-n[:, 1], n[:, 0]]
    V = float(np.sum(np.pi * g.r**2))
    np.testing.assert_allclose(gn.analysis.packing_stress(pk, K), l.T @ F / V, rtol=1e-12)
    co = gn.analysis.coordination(pk, K)
    assert co.attrs["frictional"] and co.attrs["rule"] == "frictional: z < 2"
    # disk 7 touches nobody, disk 8 only disk 3 (one side): both rattlers; no force from walls here
    zz = np.bincount(K.pairs.ravel(), minlength=pk.n)
    np.testing.assert_array_equal(co.z, zz)
    assert set(ids[co.rattler]) == {7, 8}
    # eight disks: too few for any fit, NaN rows with a note and a warning, never an exception
    with pytest.warns(gn.GranetWarning, match="fits not made"):
        fd = gn.analysis.force_distribution(K, n_gof=10)
    assert fd[["decay", "exponent", "shape", "ks_stat"]].isna().all().all()
    assert fd.note.str.contains("too few values").all()
    sw = gn.analysis.strong_weak_networks(K)
    assert sw.contacts.sum() == K.n_pairs


def test_degenerate_samples_warn_and_give_nan_rows():
    x = np.c_[np.arange(60.0) * 2, np.ones(60)]
    pk = gn.Packing(x, 1.0)
    p = np.c_[np.arange(59), np.arange(1, 60)]
    K = gn.Contacts(60, p, attrs={"force": np.tile([1.0, 0.0], (59, 1))}, packing=pk)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        with pytest.warns(gn.GranetWarning, match="fits not made"):
            fd = gn.analysis.force_distribution(K, slabs=3, mu=0.3)
        assert (fd.note != "").all() and fd.ks_pvalue.isna().all()
        gam = fd[fd.law == "gamma"].set_index("slab").note      # all at one depth: one slab holds them
        assert gam[-1] == gam[0] == "all 59 values are equal" and gam[1] == "too few values (n = 0 < 20)"
        assert fd.attrs["mobilisation"].coulomb_fraction.dropna().eq(0).all()
        # no contact at all
        K0 = gn.Contacts(60, np.zeros((0, 2), np.int64), attrs={"force": np.zeros((0, 2))}, packing=pk)
        with pytest.warns(gn.GranetWarning):
            f0 = gn.analysis.force_distribution(K0)
        assert f0.n.eq(0).all() and f0.attrs["moments"].m2.isna().all()
        with pytest.warns(gn.GranetWarning, match="every grain"):
            c0 = gn.analysis.coordination(pk, K0)
        assert np.isnan(c0.attrs["z_m"]) and c0.rattler.all()
        with pytest.warns(gn.GranetWarning):
            assert np.isnan(gn.analysis.fabric_tensor(K0)).all()
        with pytest.warns(gn.GranetWarning):
            assert gn.analysis.strong_weak_networks(K0).contacts.eq(0).all()
        assert np.all(gn.analysis.packing_stress(pk, K0) == 0)
        prof = gn.analysis.stress_profile(pk, K0, bins=2)
        assert prof.load.eq(0).all()
    # tensile contacts are left out of the distribution, with a warning
    F = np.tile([1.0, 0.0], (59, 1)) * np.linspace(0.1, 3, 59)[:, None]
    F[:5] *= -1
    Kt = gn.Contacts(60, p, attrs={"force": F}, packing=pk)
    with pytest.warns(gn.GranetWarning, match="5 of 59 contacts pull"):
        ft = gn.analysis.force_distribution(Kt, n_gof=0)
    assert ft.attrs["excluded"] == 5 and ft.contacts[0] == 54


def test_bad_input_is_refused():
    pk = gn.Packing([[0.0, 1.0], [2.0, 1.0]], 1.0)
    K = gn.Contacts(2, [[0, 1]], packing=pk)
    with pytest.raises(gn.InputError, match="no measured forces"):
        gn.analysis.contact_forces(K)
    Kf = gn.Contacts(2, [[0, 1]], attrs={"force": [[1.0, 0.0]]}, packing=pk)
    with pytest.raises(gn.InputError, match="walls must be"):
        gn.analysis.stress_tensors(pk, Kf, walls="floor")
    with pytest.raises(gn.InputError, match="volume must be > 0"):
        gn.analysis.packing_stress(pk, Kf, volume=0)
    with pytest.raises(gn.InputError, match="mu must be > 0"):
        gn.analysis.force_distribution(Kf, mu=-1)
    with pytest.raises(gn.InputError, match="force_tol"):
        gn.analysis.coordination(pk, Kf, force_tol=-1)
    with pytest.raises(gn.InputError, match="packing"):
        gn.analysis.contact_forces(gn.Contacts(2, [[0, 1]], attrs={"force": [[1.0, 0.0]]}))


@pytest.mark.realdata
def test_henkes_mobilisation_against_the_raw_file(realdata):
    d = realdata / "henkes-2d-frictional-shear-sim"
    c = np.loadtxt(d / "Contact5000.dat")          # i j nx ny fullmobi fn ft1 ft2 (SOURCE.txt)
    g = gn.io.read_grains(d / "PosVel5000.dat")
    pk, K, _ = gn.io.from_tables(g, gn.io.read_contacts(d / "Contact5000.dat"), images="keep")
    fd = gn.analysis.force_distribution(K, mu=0.1, n_gof=20, seed=0)
    fn, ft = c[:, 5], np.abs(c[:, 6] + c[:, 7])
    x = fn / fn.mean()
    row = fd.set_index("law")
    assert row.loc["exponential_tail", "decay"] == pytest.approx(np.mean(x[x > 1] - 1), rel=1e-9)
    mob = fd.attrs["mobilisation"].iloc[0]
    assert mob.q50 == pytest.approx(np.median(ft / (0.1 * fn)), rel=1e-9)
    co = gn.analysis.coordination(pk, K, mu=0.1, gravity=False)      # a sheared box, no gravity
    z = np.bincount(c[:, :2].astype(int).ravel(), minlength=pk.n)
    assert co.attrs["rule"] == "frictional: z < 2"
    np.testing.assert_array_equal(co.z, z)                          # every listed contact carries force
    r = z < 2
    while True:   # independent iterated removal
        live = ~r[c[:, 0].astype(int)] & ~r[c[:, 1].astype(int)]
        zz = np.bincount(c[live, :2].astype(int).ravel(), minlength=pk.n)
        new = ~r & (zz < 2)
        if not new.any():
            break
        r |= new
    np.testing.assert_array_equal(co.rattler, r)


@pytest.mark.realdata
def test_photoelastic_square_frame(realdata):
    d = realdata / "photoelastic-square-2025"
    g = gn.io.read_grains(d / "particle_positions.txt")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", gn.GranetWarning)
        c = gn.io.read_contacts(d / "Adjacency_list.txt", grains=g)
        pk, K, _ = gn.io.from_tables(g, c, down=(0, 1))
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        cf = gn.analysis.contact_forces(K, walls=c)
        assert (cf.j == -1).sum() == 52 and (cf.j >= 0).sum() == 750
        with pytest.warns(gn.GranetWarning, match="contacts pull"):    # the 16 negative rows
            fd = gn.analysis.force_distribution(K, mu=0.3, n_gof=20, seed=0)
        assert (fd.note == "").all() and fd.attrs["excluded"] > 0
        co = gn.analysis.coordination(pk, K, walls=c, mu=0.3)
        assert co.attrs["frictional"] and 2 < co.attrs["z_m"] < 5
        st = gn.analysis.stress_tensors(pk, K, walls=c)
        assert np.isfinite(st.pressure).all()
        pc = gn.analysis.peters_chains(K, pk)
        assert pc.attrs["chains"] > 0


def _chain_of(forces):
    n = forces.size + 1
    pk = gn.Packing(np.c_[np.arange(n) * 2.0, np.ones(n)], 1.0)
    return gn.Contacts(n, np.c_[np.arange(n - 1), np.arange(1, n)],
                       attrs={"force": np.c_[forces, np.zeros(forces.size)]}, packing=pk)


def test_bootstrap_pvalues_accept_the_true_law_and_reject_a_wrong_one():
    """The KS p-value of a law fitted to the data needs the parametric bootstrap: it accepts
    samples of the law (p not small) and rejects a law the data do not follow."""
    g = np.random.default_rng(5)
    ok = gn.analysis.force_distribution(_chain_of(g.exponential(1.0, 3000)), n_gof=100, seed=1)
    row = ok.set_index("law")
    assert row.loc["exponential_tail", "ks_pvalue"] > 0.05 and row.loc["gamma", "ks_pvalue"] > 0.05
    assert row.loc["gamma", "shape"] == pytest.approx(1.0, abs=0.08)
    bad = gn.analysis.force_distribution(_chain_of(g.uniform(0.5, 1.5, 3000)), n_gof=100, seed=1)
    row = bad.set_index("law")
    assert row.loc["exponential_tail", "ks_pvalue"] < 0.02      # a uniform excess is not exponential
    assert row.loc["gamma", "ks_pvalue"] < 0.02
