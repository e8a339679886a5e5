"""Goodness of fit of the distribution fits and the Hill tail index, against known laws."""

import numpy as np
import pytest
from scipy import stats
from scipy.stats import levy_stable

import granet.analysis as ga
from granet import InputError


def test_stable_pvalues_are_roughly_uniform_under_the_null():
    # stable samples fitted by a stable law: the parametric-bootstrap p-value is ~ U(0, 1)
    p = np.array([ga.fit_stable(levy_stable.rvs(1.5, 0.5, size=250, random_state=500 + s),
                                method="quantile", n_boot=0, n_gof=40, seed=s).ks_pvalue[0]
                  for s in range(30)])
    assert stats.kstest(p, "uniform").pvalue > 0.01
    assert np.mean(p < 0.1) <= 0.25 and np.mean(p > 0.5) >= 0.3


def test_stable_fit_of_gamma_samples_is_rejected():
    # Gamma(2) has exponential tails: the stable fit must fail its test, and Hill sees no heavy tail
    for s in range(4):
        x = np.random.default_rng(s).gamma(2.0, 0.5, 1500)
        r = ga.fit_stable(x, method="quantile", n_boot=0, n_gof=40, seed=s).iloc[0]
        assert r.ks_pvalue <= 0.05
        assert r.tail_evidence.startswith("no evidence for a heavy tail") and "rejected" in r.tail_evidence
        assert r.q_fit_0_1 < 0 <= r.q_obs_0_1 and "negative" in r.note  # a negative weight


def test_gamma_and_exponential_fits_pass_their_own_null_and_fail_elsewhere():
    g = np.random.default_rng(3)
    pg = [ga.fit_gamma(g.gamma(2.0, 0.5, 400), n_boot=0, n_gof=50, seed=s).ks_pvalue[0]
          for s in range(20)]
    assert stats.kstest(pg, "uniform").pvalue > 0.01
    lognormal = g.lognormal(0.0, 1.0, 3000)
    assert ga.fit_gamma(lognormal, n_boot=0, n_gof=50, seed=0).ks_pvalue[0] <= 0.05
    pe = [ga.fit_exponential_tail(1 + g.exponential(0.5, 300), n_boot=0, n_gof=50, seed=s)
          .ks_pvalue[0] for s in range(20)]
    assert stats.kstest(pe, "uniform").pvalue > 0.01
    half_normal = 1 + np.abs(g.normal(0, 1, 3000))
    assert ga.fit_exponential_tail(half_normal, n_boot=0, n_gof=50, seed=0).ks_pvalue[0] <= 0.05


def test_tail_quantiles_are_the_fitted_laws():
    x = np.random.default_rng(0).gamma(3.0, 1 / 3.0, 4000)
    r = ga.fit_gamma(x, n_boot=0, n_gof=0).iloc[0]
    assert np.isnan(r.ks_pvalue) and r.ks_stat > 0
    assert r.q_fit_99 == pytest.approx(stats.gamma.ppf(0.99, r.k, scale=r["mean"] / r.k))
    assert r.q_obs_99 == pytest.approx(np.quantile(x, 0.99))


def test_too_few_samples_gives_no_gamma():
    x = levy_stable.rvs(1.2, 0.0, size=90, random_state=1)
    r = ga.fit_stable(x).iloc[0]
    assert np.isnan(r.gamma) and "too few samples (n = 90 < 200)" in r.note
    assert np.isfinite(ga.fit_stable(x, min_n=50, n_boot=0, n_gof=0).gamma[0])


@pytest.mark.parametrize("alpha", [0.8, 1.5, 3.0])
def test_hill_recovers_the_pareto_index(alpha):
    hits = 0
    for s in range(20):
        x = np.random.default_rng(s).pareto(alpha, 5000) + 1.0   # P(X > x) = x^-alpha exactly
        r = ga.hill_estimator(x).iloc[0]
        assert r.k == 70
        hits += r.alpha_lo <= alpha <= r.alpha_hi
    assert hits >= 16   # 95 % intervals


@pytest.mark.parametrize("gamma", [0.8, 1.2])
def test_hill_recovers_the_stable_exponent(gamma):
    # a totally skewed stable law has P(X > x) ~ x^-gamma; bias is small for gamma well below 2
    est = [ga.hill_estimator(levy_stable.rvs(gamma, 1.0, size=20000, random_state=s)).alpha[0]
           for s in range(5)]
    assert abs(np.median(est) - gamma) < 0.12


def test_hill_sees_no_heavy_tail_in_exponential_samples():
    x = np.random.default_rng(0).exponential(1.0, 20000)
    r = ga.hill_estimator(x).iloc[0]
    assert r.alpha_lo > 2 and ga._gof.tail_verdict(r.alpha_hi, 0.5) == "no evidence for a heavy tail"


def test_hill_input_checks():
    assert np.isnan(ga.hill_estimator([1.0, 2.0]).alpha[0])
    with pytest.raises(InputError):
        ga.hill_estimator(np.arange(1.0, 100.0), k=200)


def _exp_args():
    return (lambda X: X.mean(axis=1, keepdims=True), lambda X, th: stats.expon.cdf(X, scale=th),
            lambda th, size, g: g.exponential(th[0], size))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_subsampled_bootstrap_agrees_with_the_full_size_one(seed):
    # the reference: the parametric bootstrap at the sample's own size (n = 30000), against
    # samples of m = 1500 with sqrt(n)-scaled distances; same data, 400 samples each (p to +-0.025)
    from granet.analysis._gof import ks_bootstrap

    x = np.random.default_rng(seed).exponential(2.0, 30_000)
    if seed == 2:   # off the null: a Gamma(1.3) sample, rejected by both
        x = np.random.default_rng(seed).gamma(1.3, 1.0, 30_000)
    d, p_full = ks_bootstrap(x, *_exp_args(), n_gof=400, seed=10)
    d2, p_sub = ks_bootstrap(x, *_exp_args(), n_gof=400, seed=11, size=1500)
    assert d2 == d
    assert abs(p_full - p_sub) < 0.12
    if seed == 2:
        assert p_full < 0.01 and p_sub < 0.01


def test_subsampled_null_matches_stephens_critical_values():
    # literature reference: Stephens (1974, JASA 69, 730) for the exponential with estimated mean,
    # the 5 % and 1 % points of (D - 0.2/n)(sqrt n + 0.26 + 0.5/sqrt n) are 1.094 and 1.308.
    # p-values from the subsampled bootstrap at data of those distances are 5 % and 1 %.
    from granet.analysis._gof import ks_bootstrap

    n = 40_000
    x = stats.expon.ppf((np.arange(n) + 0.5) / n)    # D = 1/(2n): at the mean it fits exactly
    for crit, level in ((1.094, 0.05), (1.308, 0.01)):
        target = crit / (np.sqrt(n) + 0.26 + 0.5 / np.sqrt(n)) + 0.2 / n
        fit = lambda X: X.mean(axis=1, keepdims=True)   # noqa: E731
        # a CDF shifted by `target` at the median of the data gives the data that distance
        cdf_data = lambda X, th: np.clip(stats.expon.cdf(X, scale=th) + target, 0, 1)  # noqa: E731
        d, p = ks_bootstrap(x, fit, cdf_data, _exp_args()[2], n_gof=2000, seed=3, size=2000,
                            null_cdf=_exp_args()[1])
        assert abs(d - target) < 1e-3
        assert abs(p - level) < 2.6 * np.sqrt(level * (1 - level) / 2000) + 0.006, (crit, p)


def test_stable_subsampled_goodness_of_fit_agrees_with_the_full_size_one():
    x = levy_stable.rvs(1.6, 0.6, size=25_000, random_state=4)
    full = ga.fit_stable(x, n_boot=0, n_gof=100, seed=0).iloc[0]
    sub = ga.fit_stable(x, n_boot=0, n_gof=100, seed=0, gof_size=2500).iloc[0]
    same = ["gamma", "beta", "scale", "loc", "ks_stat", "q_fit_1", "q_fit_99", "hill"]
    assert [sub[c] for c in same] == [full[c] for c in same]
    assert abs(full.ks_pvalue - sub.ks_pvalue) < 0.25
    g = np.random.default_rng(1).gamma(2.0, 0.5, 25_000)   # no heavy tail: rejected by both
    assert ga.fit_stable(g, n_boot=0, n_gof=50, seed=0, gof_size=2500).ks_pvalue[0] < 0.05
