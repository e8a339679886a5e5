"""Lévy-stable fits recover the parameters of scipy's levy_stable samples."""

import numpy as np
import pytest
from scipy.stats import levy_stable

import granet.analysis as ga
from granet import InputError

CASES = [(1.5, 0.0), (1.5, 0.5), (1.2, 0.8), (1.8, -0.3), (0.9, 1.0)]


@pytest.mark.parametrize("alpha,beta", CASES)
def test_recovers_gamma_and_beta_within_bootstrap_interval(alpha, beta):
    """Default (CF) fit: the 95% bootstrap intervals cover the true gamma and beta in
    most of 30 independent samples (a calibration check, not one lucky seed)."""
    hits_g = hits_b = 0
    for s in range(30):
        x = levy_stable.rvs(alpha, beta, loc=1.0, scale=2.0, size=3000, random_state=100 + s)
        row = ga.fit_stable(x, n_boot=100, seed=s, n_gof=0).iloc[0]
        hits_g += row.gamma_lo <= alpha <= row.gamma_hi
        hits_b += row.beta_lo - 1e-12 <= beta <= row.beta_hi + 1e-12
        assert row.gamma_hi - row.gamma_lo < 0.3  # informative, not the whole range
        assert abs(row.scale - 2.0) < 0.25
    assert hits_g >= 24 and hits_b >= 24


@pytest.mark.parametrize("alpha,beta", [(1.5, 0.0), (1.8, -0.3), (0.9, 1.0)])
def test_quantile_method_calibrated_for_moderate_skew(alpha, beta):
    hits = 0
    for s in range(30):
        x = levy_stable.rvs(alpha, beta, size=3000, random_state=200 + s)
        row = ga.fit_stable(x, method="quantile", n_boot=100, seed=s, n_gof=0).iloc[0]
        hits += (row.gamma_lo <= alpha <= row.gamma_hi) and (row.beta_lo - 1e-12 <= beta <= row.beta_hi + 1e-12)
    assert hits >= 24


def test_fixed_beta_totally_skewed():
    x = levy_stable.rvs(1.3, 1.0, size=6000, random_state=3)
    row = ga.fit_stable(x, beta=1.0, method="cf", n_boot=40, seed=1, n_gof=0).iloc[0]
    assert row.beta == 1.0 and row.beta_lo == 1.0 and row.beta_hi == 1.0
    assert row.gamma_lo <= 1.3 <= row.gamma_hi


def test_gaussian_is_gamma_two():
    x = np.random.default_rng(0).normal(3.0, 1.0, 20000)
    g, b, c, d = ga.stable_quantile_estimate(x)
    # N(mu, s^2) is stable with gamma = 2 and scale s / sqrt(2)
    assert g > 1.95
    assert abs(c - 1 / np.sqrt(2)) < 0.03 and abs(d - 3.0) < 0.03
    g, b, c, d = ga.stable_cf_estimate(x)
    assert g > 1.97 and abs(c - 1 / np.sqrt(2)) < 0.02


def test_cauchy_scale_location():
    x = levy_stable.rvs(1.0, 0.0, loc=-2.0, scale=0.5, size=20000, random_state=4)
    row = ga.fit_stable(x, n_boot=50, seed=0, n_gof=0).iloc[0]
    assert abs(row.gamma - 1) < 0.05 and abs(row.scale - 0.5) < 0.03
    # S1 location is discontinuous at gamma = 1; the S0 location is the stable summary
    assert abs(row.loc0 + 2) < 0.03 and row.loc0_lo < -2 < row.loc0_hi


def test_bootstrap_is_reproducible_and_no_boot_gives_nan():
    x = levy_stable.rvs(1.5, 0.2, size=2000, random_state=9)
    a = ga.fit_stable(x, seed=3, n_gof=20)
    b = ga.fit_stable(x, seed=3, n_gof=20)
    assert a.equals(b)
    c = ga.fit_stable(x, n_boot=0)
    assert np.isnan(c.gamma_lo[0]) and c.gamma[0] == a.gamma[0]


# a constant or too short sample is no error: a NaN row with a note (tests/analysis/test_fit_edges.py)
@pytest.mark.parametrize("bad", [[np.nan] * 20, [1.0, np.inf] * 150])
def test_bad_samples_are_refused(bad):
    with pytest.raises(InputError):
        ga.fit_stable(bad)


@pytest.mark.parametrize("sample, why", [([1.0] * 300, "constant sample"), ([1.0, 2.0], "too few samples")])
def test_degenerate_samples_give_a_row_saying_why(sample, why):
    row = ga.fit_stable(sample).iloc[0]
    assert np.isnan(row.gamma) and why in row.note


def test_bad_options_are_refused():
    x = np.arange(100.0)
    with pytest.raises(InputError, match="method"):
        ga.fit_stable(x, method="magic")
    with pytest.raises(InputError, match="beta"):
        ga.fit_stable(x, beta=2)


from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402


@settings(max_examples=25, deadline=None)
@given(a=st.floats(0.01, 100.0), b=st.floats(-1e3, 1e3), seed=st.integers(0, 10**6))
def test_quantile_estimate_is_affine_equivariant(a, b, seed):
    # quantiles are exactly equivariant, so gamma and beta are invariant, the scale
    # scales, and the S0 location (continuous in gamma) moves with the data
    x = levy_stable.rvs(1.4, 0.3, size=400, random_state=seed)
    g1, b1, c1, d1 = ga.stable_quantile_estimate(x)
    g2, b2, c2, d2 = ga.stable_quantile_estimate(a * x + b)
    assert g2 == pytest.approx(g1, abs=1e-9) and b2 == pytest.approx(b1, abs=1e-9)
    assert c2 == pytest.approx(a * c1, rel=1e-9)
    r1 = ga.fit_stable(x, method="quantile", n_boot=0, n_gof=0).iloc[0]
    r2 = ga.fit_stable(a * x + b, method="quantile", n_boot=0, n_gof=0).iloc[0]
    assert r2.loc0 == pytest.approx(a * r1.loc0 + b, rel=1e-7, abs=1e-7 * (abs(b) + a))


@settings(max_examples=10, deadline=None)
@given(a=st.floats(0.1, 10.0), b=st.floats(-100, 100), seed=st.integers(0, 10**6))
def test_cf_estimate_is_affine_equivariant(a, b, seed):
    x = levy_stable.rvs(1.6, -0.4, size=1000, random_state=seed)
    g1, b1, c1, d1 = ga.stable_cf_estimate(x)
    g2, b2, c2, d2 = ga.stable_cf_estimate(a * x + b)
    assert g2 == pytest.approx(g1, abs=1e-6) and b2 == pytest.approx(b1, abs=1e-6)
    assert c2 == pytest.approx(a * c1, rel=1e-6)


def test_fitted_quantiles_where_scipy_ppf_does_not_converge():
    """Seed 112 of the (1.2, 0.8) calibration sample fits to γ ≈ 1.15, β ≈ 0.66, where
    scipy's levy_stable.ppf raises at p = 0.001: the fit still returns, and every fitted
    quantile is a root of scipy's own CDF (checked independently of the inversion)."""
    x = levy_stable.rvs(1.2, 0.8, loc=1.0, scale=2.0, size=3000, random_state=112)
    row = ga.fit_stable(x, n_boot=100, seed=12, n_gof=0).iloc[0]
    assert row.note == ""
    for p, name in [(0.001, "0_1"), (0.01, "1"), (0.99, "99"), (0.999, "99_9")]:
        q = row[f"q_fit_{name}"]
        assert np.isfinite(q)
        assert abs(levy_stable.cdf(q, row.gamma, row.beta, loc=row["loc"], scale=row.scale) - p) < 1e-6


def test_stable_ppf_agrees_with_scipy_where_it_converges():
    p = np.array([0.001, 0.01, 0.3, 0.5, 0.9, 0.999])
    for a, b in [(1.5, 0.0), (1.8, -0.3), (0.9, 1.0), (2.0, 0.0)]:
        ref = levy_stable.ppf(p, a, b, loc=0.7, scale=1.3)
        np.testing.assert_allclose(ga.stable_ppf(p, a, b, loc=0.7, scale=1.3), ref, rtol=1e-8)


def test_stable_ppf_at_the_edges_is_nan_not_an_exception():
    q = ga.stable_ppf([0.0, 1.0, np.nan, 0.5], 1.5, 0.0)
    assert np.isnan(q[:3]).all() and abs(q[3]) < 1e-9  # symmetric law: median at 0


def test_uncomputable_fitted_quantile_is_nan_with_a_note(monkeypatch):
    from scipy.stats import levy_stable as ls

    def broken(*args, **kwargs):
        raise RuntimeError("Failed to converge after 100 iterations.")

    monkeypatch.setattr(ls, "ppf", broken)
    monkeypatch.setattr(ls, "cdf", lambda *a, **k: np.nan)
    x = levy_stable.rvs(1.5, 0.5, size=400, random_state=4)
    row = ga.fit_stable(x, n_boot=0, n_gof=0).iloc[0]
    assert np.isnan([row.q_fit_0_1, row.q_fit_99_9]).all()
    assert "could not be computed" in row.note and "0.1 %" in row.note
    assert np.isfinite(row.gamma)
