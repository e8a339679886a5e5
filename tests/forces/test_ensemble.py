"""The force-network ensemble: uniform marginals on hand-built sets (KS), exactness, diagnostics."""

import numpy as np
import pytest
from scipy import stats

import granet as gn
from force_cases import groove, stacked

P_MIN = 1e-3  # fixed seeds: deterministic; a correct sampler passes at this level


WALKS = ["billiard", "hit-and-run"]


@pytest.mark.parametrize("walk", WALKS)
@pytest.mark.parametrize("k", [2, 3, 4])
def test_frictionless_simplex_marginals(k, walk):
    """f_1 + … + f_k = W, f ≥ 0 is a (k-1)-simplex: uniform on it gives f_1/W ~ Beta(1, k-1)."""
    pk, walls = stacked(k, weight=2.0)
    S = gn.forces.ensemble(pk, None, mu=0, walls=walls, samples=1500, seed=k, thin=5 * (k - 1), walk=walk)
    assert S.diagnostics["walk"] == walk and S.diagnostics["chains"] == 4
    assert S.diagnostics["dim"] == k - 1
    for c in range(k):
        assert stats.kstest(S.fn[:, c] / 2.0, stats.beta(1, k - 1).cdf).pvalue > P_MIN
    assert np.abs(S.fn.sum(axis=1) - 2.0).max() < 1e-12


@pytest.mark.parametrize("walk", WALKS)
def test_coulomb_wedge_marginals_2d(walk):
    """Two stacked floor contacts with friction: |τ| ≤ μ min(f, W − f), a rhombus in (f, τ).

    f is triangular on [0, W] (mode W/2), τ triangular on [−μW/2, μW/2]."""
    mu = 0.5
    pk, walls = stacked(2)
    S = gn.forces.ensemble(pk, None, mu=mu, walls=walls, samples=1500, seed=3, thin=10, walk=walk)
    assert S.diagnostics["dim"] == 2
    assert stats.kstest(S.fn[:, 0], stats.triang(0.5, loc=0, scale=1).cdf).pvalue > P_MIN
    assert stats.kstest(S.ft[:, 0], stats.triang(0.5, loc=-mu / 2, scale=mu).cdf).pvalue > P_MIN
    assert (np.abs(S.ft) <= mu * S.fn + 1e-14).all()


def test_adapted_directions_mix_a_thin_wedge():
    """μ = 0.02: the rhombus |τ| ≤ μ min(f, W − f) is 50 times longer than wide.

    Isotropic hit-and-run crawls along it (with thin = 2 its f-marginal fails the KS test
    outright: measured p = 4e-18, ESS 43 of 2000); with the covariance-adapted directions the
    same chain passes (measured p = 0.23) with an ESS 26 times larger."""
    mu = 0.02
    pk, walls = stacked(2)
    one = dict(samples=2000, seed=3, thin=2, walk="hit-and-run", chains=1)
    runs = {True: gn.forces.ensemble(pk, None, mu=mu, walls=walls, **one)}
    with pytest.warns(gn.GranetWarning, match="may not have mixed"):
        runs[False] = gn.forces.ensemble(pk, None, mu=mu, walls=walls, adapt=False, **one)
    tri = stats.triang(0.5, loc=0, scale=1).cdf
    assert stats.kstest(runs[True].fn[:, 0], tri).pvalue > P_MIN
    assert stats.kstest(runs[True].ft[:, 0], stats.triang(0.5, loc=-mu / 2, scale=mu).cdf).pvalue > P_MIN
    assert stats.kstest(runs[False].fn[:, 0], tri).pvalue < 1e-6
    assert runs[True].diagnostics["ess_min"] > 10 * runs[False].diagnostics["ess_min"]
    # default thinning from the pilot: near-independent samples, with either walk
    for walk in WALKS:
        S = gn.forces.ensemble(pk, None, mu=mu, walls=walls, samples=2000, seed=3, walk=walk)
        assert S.diagnostics["ess_min"] > 0.4 * 2000 and stats.kstest(S.fn[:, 0], tri).pvalue > P_MIN
        assert S.diagnostics["rhat_max"] < 1.01


def test_second_order_cone_marginal_3d():
    """In 3D the tangential force is a 2-vector: |τ| ≤ μ min(f, W − f) is a double cone.

    The density of f is ∝ min(f, W − f)², CDF 4f³ below W/2 (W = 1). A polygonal
    cone would give a different law."""
    pk, walls = stacked(2, dim=3)
    S = gn.forces.ensemble(pk, None, mu=0.5, walls=walls, samples=1000, seed=4, thin=9)
    assert S.diagnostics["dim"] == 3 and S.diagnostics["walk"] == "hit-and-run"  # curved cones
    with pytest.raises(gn.InputError, match="hit-and-run"):
        gn.forces.ensemble(pk, None, mu=0.5, walls=walls, samples=10, walk="billiard")

    def cdf(f):
        f = np.asarray(f)
        return np.where(f <= 0.5, 4 * f**3, 1 - 4 * (1 - f) ** 3)

    assert stats.kstest(S.fn[:, 0], cdf).pvalue > P_MIN
    t = np.linalg.norm(S.ft, axis=2)
    assert (t <= 0.5 * S.fn + 1e-14).all()
    assert np.abs(S.ft[:, 0] + S.ft[:, 1]).max() < 1e-12  # horizontal balance


@pytest.mark.parametrize("walk", WALKS)
def test_vgroove_friction_family_is_uniform(walk):
    """90° groove, μ = 0.3: the family f = W/√2 − τ, |τ| ≤ μ f is a segment; f is uniform on
    [W/(√2(1+μ)), W/(√2(1−μ))]."""
    mu = 0.3
    pk, walls = groove(np.pi / 4)
    S = gn.forces.ensemble(pk, None, mu=mu, walls=walls, samples=1000, seed=2, walk=walk)
    c = 1 / np.sqrt(2)
    lo, hi = c / (1 + mu), c / (1 - mu)
    assert S.diagnostics["dim"] == 1
    assert stats.kstest(S.fn[:, 0], stats.uniform(lo, hi - lo).cdf).pvalue > P_MIN
    assert np.allclose(S.fn[:, 0], S.fn[:, 1])


def test_unbounded_wedge_needs_fmax():
    """μ ≥ 1 in a 90° groove: the disk can be wedged arbitrarily hard."""
    pk, walls = groove(np.pi / 4)
    with pytest.raises(gn.InputError, match="unbounded"):
        gn.forces.ensemble(pk, None, mu=1.2, walls=walls, samples=10)
    for walk in WALKS:
        S = gn.forces.ensemble(pk, None, mu=1.2, walls=walls, samples=1000, fmax=3.0, walk=walk)
        assert S.fn.max() <= 3.0 + 1e-12 and S.diagnostics["violation"] == 0.0


def test_forced_contact_is_fixed_at_zero():
    """A side wall touching a disk at its equator carries nothing without friction."""
    pk, walls = stacked(2)
    side = walls.iloc[:1].assign(wall="side", nx=1.0, ny=0.0)
    S = gn.forces.ensemble(pk, None, mu=0, walls=__import__("pandas").concat([walls, side]),
                           samples=1000, seed=1)
    assert S.contacts["forced"].tolist() == [False, False, True]
    assert (S.fn[:, 2] == 0).all() and S.diagnostics["forced"] == 1


def test_packing_chain_diagnostics_and_exactness():
    pk, K = gn.generate.deposition(25, dim=2, seed=3)
    S = gn.forces.ensemble(pk, K, mu=0.5, samples=1000, seed=1)
    d = S.diagnostics
    k = d["dim"]
    assert d["walk"] == "billiard" and d["rejected"] == 0 and d["reflections"] > 1
    assert k > 5 and d["burn_in"] == 1000 and d["adapted"] is True and d["chains"] == 4
    # default thinning: the pilot's autocorrelation time, so samples are roughly independent
    assert d["thin"] == int(np.ceil(d["tau_pilot"])) and d["tau_max"] < 3
    assert d["ess_min"] / d["samples"] > 0.3
    assert d["rhat_max"] < 1.01 and d["residual"] <= 1e-9 and d["violation"] == 0.0
    c = S.contacts
    assert {"mean", "var", "se", "tau", "ess", "rhat", "forced"} <= set(c.columns)
    assert np.allclose(c["ess"], 1000 / c["tau"]) and (c["rhat"] > 0.99).all()
    assert d["ess_min"] == pytest.approx(c["ess"].min())
    assert np.isfinite(c["se"]).all()
    assert np.array_equal(np.bincount(S.chain), [250] * 4) and (np.diff(S.chain) >= 0).all()
    acf = S.autocorrelation(20)
    assert acf.shape == (21, S.fn.shape[1]) and np.allclose(acf[0], 1.0)
    p = S.pdf(bins=20)
    assert np.sum(p["p"] * np.diff(p["f"]).mean()) == pytest.approx(1.0, rel=1e-6)
    # every sampled network balances every grain (independent check of a few) ...
    for q in (0, 249, 250, 999):
        F = S.network(q)
        assert gn.forces.residual(pk, K, F).attrs["max"] <= 1e-9
    # ... and every one respects f_n >= 0 and Coulomb's cone, checked here on the arrays
    assert S.fn.min() >= -1e-12 and (np.abs(S.ft) <= 0.5 * S.fn + 1e-12).all()
    assert (c["mean"] >= 0).all()


def _permuted(pk, K, seed=7):
    """The same packing with grains (rows), their ids and the contact rows randomly permuted;
    returns it and the new id of each old grain index."""
    gen = np.random.default_rng(seed)
    perm = gen.permutation(pk.n)            # new row q holds old grain perm[q]
    inv = np.argsort(perm)
    ids = gen.permutation(np.arange(1000, 1000 + pk.n))
    rows = gen.permutation(K.n_pairs)
    pkp = gn.Packing(pk.centres[perm], pk.radii[perm], weights=np.asarray(pk.weights)[perm], ids=ids,
                     floor=pk.floor, box=pk.box, on_floor=np.asarray(pk.on_floor)[perm])
    attrs = {"normal": np.asarray(K.attrs["normal"])[rows], "gap": np.asarray(K.attrs["gap"])[rows],
             "sender": inv[np.asarray(K.attrs["sender"])[rows]]}
    return pkp, gn.Contacts(pk.n, inv[K.pairs[rows]], attrs=attrs, packing=pkp), ids[inv]


def test_walks_agree_on_a_packing_and_on_permuted_ids():
    """The billiard and hit-and-run chains sample the same law: per-contact mean f_n agree
    within their standard errors, also with the grain rows, ids and contact rows permuted."""
    pk, K = gn.generate.deposition(25, dim=2, seed=3)
    A = gn.forces.ensemble(pk, K, mu=0.5, samples=2000, seed=2)
    # hit-and-run's autocorrelation time here is ~2500 steps: a shorter thin, no mixing check
    B = gn.forces.ensemble(pk, K, mu=0.5, samples=1000, seed=5, walk="hit-and-run", thin=100, burn_in=5000,
                           min_ess=0, max_rhat=0)
    ca, cb = A.contacts, B.contacts
    z = (ca["mean"] - cb["mean"]).abs() / np.sqrt(ca["se"] ** 2 + cb["se"] ** 2)
    assert z.max() < 5
    pkp, Kp, new_id = _permuted(pk, K)
    P = gn.forces.ensemble(pkp, Kp, mu=0.5, samples=2000, seed=2)

    def key(i, j, w):
        return (min(i, j), max(i, j), w)

    ref = {key(new_id[i], new_id[j] if j >= 0 else j, w): (m, e)
           for i, j, w, m, e in zip(ca["i"], ca["j"], ca["wall"], ca["mean"], ca["se"])}
    cp = P.contacts
    assert len(cp) == len(ref) and P.diagnostics["dim"] == A.diagnostics["dim"]
    zs = [abs(m - ref[key(i, j, w)][0]) / np.hypot(e, ref[key(i, j, w)][1])
          for i, j, w, m, e in zip(cp["i"], cp["j"], cp["wall"], cp["mean"], cp["se"])]
    assert max(zs) < 5


def test_two_independent_disks_fill_a_box():
    """Two separate disks, each on two stacked frictionless floor contacts: (f_a, f_b) is
    uniform on the square [0, W_a] × [0, W_b], so f_a and f_b are independent uniforms and
    f_a/W_a + f_b/W_b is triangular on [0, 2]; every sample balances both disks."""
    import pandas as pd

    pk = gn.Packing([[0.0, 1.0], [5.0, 1.0]], 1.0, weights=[1.0, 3.0], floor=None)
    walls = pd.DataFrame({"i": [0, 0, 1, 1], "j": -1, "wall": ["a", "b", "c", "d"], "nx": 0.0, "ny": -1.0})
    for walk in WALKS:
        S = gn.forces.ensemble(pk, None, mu=0, walls=walls, samples=2000, seed=11, walk=walk)
        # the pilot's autocorrelation time on a square is a few steps (the chains' dispersed starts
        # put on one origin: measured with offsets left in, hit-and-run thinned by 100)
        assert S.diagnostics["dim"] == 2 and S.diagnostics["thin"] <= 5
        u = S.fn[:, [0, 2]] / np.array([1.0, 3.0])
        for c in range(2):
            assert stats.kstest(u[:, c], stats.uniform(0, 1).cdf).pvalue > P_MIN
        assert stats.kstest(u.sum(axis=1), stats.triang(0.5, loc=0, scale=2).cdf).pvalue > P_MIN
        assert abs(stats.pearsonr(u[:, 0], u[:, 1])[0]) < 0.1
        assert np.abs(S.fn[:, 0] + S.fn[:, 1] - 1.0).max() < 1e-12
        assert np.abs(S.fn[:, 2] + S.fn[:, 3] - 3.0).max() < 1e-12 and S.fn.min() >= 0


def test_unmixed_chain_warns():
    """Ten samples cannot show mixing: the sampler says so (ESS below min_ess); min_ess=0 and
    max_rhat=0 switch the check off."""
    pk, walls = stacked(3)
    with pytest.warns(gn.GranetWarning, match="may not have mixed.*effective sample size"):
        gn.forces.ensemble(pk, None, mu=0, walls=walls, samples=10, seed=1)
    S = gn.forces.ensemble(pk, None, mu=0, walls=walls, samples=10, seed=1, min_ess=0, max_rhat=0)
    assert len(S) == 10 and S.diagnostics["chains"] == 4


def test_ensemble_refuses_large_and_bad_args():
    pk, walls = stacked(2)
    with pytest.raises(gn.InputError, match="samples"):
        gn.forces.ensemble(pk, None, walls=walls, samples=0)
    with pytest.raises(gn.InputError, match="fmax"):
        gn.forces.ensemble(pk, None, walls=walls, fmax=-1.0)
    with pytest.raises(gn.InputError, match="chains"):
        gn.forces.ensemble(pk, None, walls=walls, chains=0)
    with pytest.raises(gn.InputError, match="walk"):
        gn.forces.ensemble(pk, None, walls=walls, walk="gibbs")
    with pytest.raises(gn.InputError, match="flight"):
        gn.forces.ensemble(pk, None, walls=walls, flight=0.0)


def test_isostatic_pile_has_one_network_and_no_warning():
    """Frictionless and isostatic: the set is one point (dim 0), every sample is the unique
    network of the sparse LU solve, and there is nothing to mix (no warning)."""
    import warnings

    from force_cases import grooved_pile

    pk, K, walls = grooved_pile()
    ref = gn.forces.solve(pk, K, mu=0, walls=walls, method="linear")["fn"].to_numpy()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for walk in WALKS:
            S = gn.forces.ensemble(pk, K, mu=0, walls=walls, samples=20, seed=0, walk=walk)
            assert S.diagnostics["dim"] == 0 and S.diagnostics["rhat_max"] == 1.0
            assert np.abs(S.fn - ref).max() <= 1e-9 * ref.max()
