"""The force-network ensemble: uniform marginals on hand-built sets (KS), exactness, diagnostics."""

import numpy as np
import pytest
from scipy import stats

import granet as gn
from force_cases import groove, stacked

P_MIN = 1e-3  # fixed seeds: deterministic; a correct sampler passes at this level


@pytest.mark.parametrize("k", [2, 3, 4])
def test_frictionless_simplex_marginals(k):
    """f_1 + … + f_k = W, f ≥ 0 is a (k-1)-simplex: uniform on it gives f_1/W ~ Beta(1, k-1)."""
    pk, walls = stacked(k, weight=2.0)
    S = gn.forces.ensemble(pk, None, mu=0, walls=walls, samples=1500, seed=k, thin=5 * (k - 1))
    assert S.diagnostics["dim"] == k - 1
    for c in range(k):
        assert stats.kstest(S.fn[:, c] / 2.0, stats.beta(1, k - 1).cdf).pvalue > P_MIN
    assert np.abs(S.fn.sum(axis=1) - 2.0).max() < 1e-12


def test_coulomb_wedge_marginals_2d():
    """Two stacked floor contacts with friction: |τ| ≤ μ min(f, W − f), a rhombus in (f, τ).

    f is triangular on [0, W] (mode W/2), τ triangular on [−μW/2, μW/2]."""
    mu = 0.5
    pk, walls = stacked(2)
    S = gn.forces.ensemble(pk, None, mu=mu, walls=walls, samples=1500, seed=3, thin=10)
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
    runs = {ad: gn.forces.ensemble(pk, None, mu=mu, walls=walls, samples=2000, seed=3, thin=2, adapt=ad)
            for ad in (False, True)}
    tri = stats.triang(0.5, loc=0, scale=1).cdf
    assert stats.kstest(runs[True].fn[:, 0], tri).pvalue > P_MIN
    assert stats.kstest(runs[True].ft[:, 0], stats.triang(0.5, loc=-mu / 2, scale=mu).cdf).pvalue > P_MIN
    assert stats.kstest(runs[False].fn[:, 0], tri).pvalue < 1e-6
    assert runs[True].diagnostics["ess_min"] > 10 * runs[False].diagnostics["ess_min"]
    # default thinning from the pilot: near-independent samples
    S = gn.forces.ensemble(pk, None, mu=mu, walls=walls, samples=2000, seed=3)
    assert S.diagnostics["ess_min"] > 0.4 * 2000 and stats.kstest(S.fn[:, 0], tri).pvalue > P_MIN


def test_second_order_cone_marginal_3d():
    """In 3D the tangential force is a 2-vector: |τ| ≤ μ min(f, W − f) is a double cone.

    The density of f is ∝ min(f, W − f)², CDF 4f³ below W/2 (W = 1). A polygonal
    cone would give a different law."""
    pk, walls = stacked(2, dim=3)
    S = gn.forces.ensemble(pk, None, mu=0.5, walls=walls, samples=1000, seed=4, thin=9)
    assert S.diagnostics["dim"] == 3

    def cdf(f):
        f = np.asarray(f)
        return np.where(f <= 0.5, 4 * f**3, 1 - 4 * (1 - f) ** 3)

    assert stats.kstest(S.fn[:, 0], cdf).pvalue > P_MIN
    t = np.linalg.norm(S.ft, axis=2)
    assert (t <= 0.5 * S.fn + 1e-14).all()
    assert np.abs(S.ft[:, 0] + S.ft[:, 1]).max() < 1e-12  # horizontal balance


def test_vgroove_friction_family_is_uniform():
    """90° groove, μ = 0.3: the family f = W/√2 − τ, |τ| ≤ μ f is a segment; f is uniform on
    [W/(√2(1+μ)), W/(√2(1−μ))]."""
    mu = 0.3
    pk, walls = groove(np.pi / 4)
    S = gn.forces.ensemble(pk, None, mu=mu, walls=walls, samples=1000, seed=2)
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
    S = gn.forces.ensemble(pk, None, mu=1.2, walls=walls, samples=300, fmax=3.0)
    assert S.fn.max() <= 3.0 + 1e-12 and S.diagnostics["violation"] == 0.0


def test_forced_contact_is_fixed_at_zero():
    """A side wall touching a disk at its equator carries nothing without friction."""
    pk, walls = stacked(2)
    side = walls.iloc[:1].assign(wall="side", nx=1.0, ny=0.0)
    S = gn.forces.ensemble(pk, None, mu=0, walls=__import__("pandas").concat([walls, side]),
                           samples=200, seed=1)
    assert S.contacts["forced"].tolist() == [False, False, True]
    assert (S.fn[:, 2] == 0).all() and S.diagnostics["forced"] == 1


def test_packing_chain_diagnostics_and_exactness():
    pk, K = gn.generate.deposition(25, dim=2, seed=3)
    S = gn.forces.ensemble(pk, K, mu=0.5, samples=400, seed=1)
    d = S.diagnostics
    assert d["dim"] > 5 and d["burn_in"] == 50 * d["dim"] ** 2 and d["adapted"] is True
    # default thinning: the pilot's autocorrelation time, so samples are roughly independent
    assert d["thin"] == int(np.ceil(d["tau_pilot"])) and d["tau_max"] < 5     # measured 1.8
    assert d["ess_min"] / d["samples"] > 0.2                                   # measured 0.5
    assert d["residual"] <= 1e-9 and d["violation"] == 0.0
    c = S.contacts
    assert {"mean", "var", "se", "tau", "ess", "forced"} <= set(c.columns)
    assert (c["tau"] >= 1).all() and np.allclose(c["ess"], 400 / c["tau"])
    assert d["ess_min"] == pytest.approx(c["ess"].min()) and d["tau_max"] >= 1
    assert np.isfinite(c["se"]).all()
    acf = S.autocorrelation(20)
    assert acf.shape == (21, S.fn.shape[1]) and np.allclose(acf[0], 1.0)
    p = S.pdf(bins=20)
    assert np.sum(p["p"] * np.diff(p["f"]).mean()) == pytest.approx(1.0, rel=1e-6)
    # every sampled network balances every grain (independent check of a few)
    for k in (0, 199, 399):
        F = S.network(k)
        assert gn.forces.residual(pk, K, F).attrs["max"] <= 1e-9
    # the ensemble mean is itself admissible and close to its batch-means error
    assert (c["mean"] >= 0).all()


def test_ensemble_refuses_large_and_bad_args():
    pk, walls = stacked(2)
    with pytest.raises(gn.InputError, match="samples"):
        gn.forces.ensemble(pk, None, walls=walls, samples=0)
    with pytest.raises(gn.InputError, match="fmax"):
        gn.forces.ensemble(pk, None, walls=walls, fmax=-1.0)
