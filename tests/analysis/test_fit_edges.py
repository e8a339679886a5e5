"""Every fit at the edges that break iterative routines: a documented value with a note,
never an exception and never a numpy/scipy RuntimeWarning (they are errors here)."""

import warnings

import numpy as np
import pytest
from scipy.stats import levy_stable

import granet.analysis as ga

RNG = np.random.default_rng(5)
EDGES = {
    "empty": np.array([]),
    "one value": np.array([1.0]),
    "five values": np.array([0.3, 1.2, 2.0, 0.7, 1.1]),
    "constant": np.full(500, 2.0),
    "mostly zero": np.r_[np.zeros(590), np.ones(10)],
    "half equal": np.r_[np.zeros(300), RNG.exponential(size=300)],
    "two values": np.r_[np.ones(300), np.full(300, 2.0)],
    "gamma near 1, beta 1": levy_stable.rvs(1.01, 1.0, size=600, random_state=1),
    "gamma 1, beta -1": levy_stable.rvs(1.0, -1.0, size=600, random_state=2),
    "gamma 0.5, beta 1": levy_stable.rvs(0.5, 1.0, size=600, random_state=3),
    "gaussian": levy_stable.rvs(2.0, 0.0, size=600, random_state=4),
}
FITS = {
    "stable cf": (lambda x: ga.fit_stable(x, n_boot=20, n_gof=10, seed=0), "gamma"),
    "stable quantile": (lambda x: ga.fit_stable(x, method="quantile", n_boot=20, n_gof=10, seed=0),
                        "gamma"),
    "stable beta=1": (lambda x: ga.fit_stable(x, beta=1, n_boot=20, n_gof=10, seed=0), "gamma"),
    "exponential tail": (lambda x: ga.fit_exponential_tail(x, n_boot=20, n_gof=10, seed=0), "decay"),
    "gamma": (lambda x: ga.fit_gamma(x, n_boot=20, n_gof=10, seed=0), "k"),
    "hill": (lambda x: ga.hill_estimator(x), "alpha"),
}


@pytest.mark.parametrize("edge", list(EDGES))
@pytest.mark.parametrize("fit", list(FITS))
def test_a_fit_at_the_edge_gives_a_value_or_a_note(fit, edge):
    f, key = FITS[fit]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        row = f(EDGES[edge]).iloc[0]
    value = row[key]
    if np.isfinite(value):
        # a number: every fitted quantile is a number too, or the note names it
        for q in [c for c in row.index if c.startswith("q_fit_")]:
            assert np.isfinite(row[q]) or q[6:].replace("_", ".") + " %" in row.note
    else:
        assert isinstance(row.note, str) and row.note, (fit, edge, row.to_dict())


@pytest.mark.parametrize("x, why", [
    (EDGES["constant"], "constant sample"),
    (EDGES["five values"], "too few samples"),
    (EDGES["mostly zero"], "more than half of the values are equal"),
])
def test_stable_fit_says_why_it_is_not_made(x, why):
    row = ga.fit_stable(x, n_boot=10, n_gof=5).iloc[0]
    assert np.isnan(row.gamma) and np.isnan(row.ks_stat) and why in row.note


def test_gamma_of_a_constant_sample_is_unbounded_not_a_number():
    row = ga.fit_gamma(np.full(50, 0.7), n_boot=0, n_gof=0).iloc[0]
    assert np.isnan(row.k) and "unbounded" in row.note and row["mean"] == pytest.approx(0.7)


def test_hill_of_equal_top_values_is_infinite_with_a_note():
    row = ga.hill_estimator(np.r_[np.zeros(590), np.ones(10)]).iloc[0]
    assert row.alpha == np.inf and row.alpha_lo == 0.0 and "largest values are equal" in row.note


def test_mle_that_scipy_cannot_fit_is_a_note(monkeypatch):
    from scipy.stats import levy_stable as ls

    def fails(*args, **kwargs):
        raise RuntimeError("optimizer failed")

    monkeypatch.setattr(ls, "fit", fails)
    row = ga.fit_stable(levy_stable.rvs(1.5, 0.0, size=300, random_state=1), method="mle",
                        n_boot=0, n_gof=0).iloc[0]
    assert np.isnan(row.gamma) and "did not converge" in row.note
