"""rule=("dirichlet", a): each fraction follows the exact Dirichlet marginal Beta(a, (s-1) a)."""

import numpy as np
import pytest
from scipy import stats

import granet as gn

M, S = 3000, 3  # M independent grains, each resting on S grains of its own


@pytest.fixture(scope="module")
def stool():
    # grain k (height 1) rests on grains M + S k + t (height 0), t < S
    top = np.column_stack([np.arange(M) * 10.0, np.ones(M)])
    feet = np.column_stack([np.repeat(np.arange(M) * 10.0, S) + np.tile(np.arange(S) - 1.0, M),
                            np.zeros(M * S)])
    pk = gn.Packing(np.vstack([top, feet]), 0.6)
    pairs = np.column_stack([np.repeat(np.arange(M), S), M + np.arange(M * S)])
    return pk, gn.Contacts(pk.n, pairs, packing=pk)


def first_fraction_of_each_row(T):
    s = T.supports
    assert np.all(s[:M] == S) and np.all(s[M:] == 0)
    return np.asarray(T.fractions)[np.asarray(T.indptr)[:M]]


@pytest.mark.parametrize("a", [0.3, 4.0])
def test_dirichlet_fractions_have_the_beta_marginal(stool, a):
    pk, K = stool
    T = gn.transmission(pk, K, rule=("dirichlet", a), seed=11)
    rows = np.asarray(T.matrix.sum(axis=1)).ravel()[:M]
    np.testing.assert_allclose(rows, 1.0, rtol=1e-12)
    q = first_fraction_of_each_row(T)
    law = stats.beta(a, (S - 1) * a)
    assert stats.kstest(q, law.cdf).pvalue > 1e-3
    # the moments: mean 1/S and variance (S-1) / (S² (S a + 1)), within 4 standard errors
    var = (S - 1) / (S**2 * (S * a + 1))
    assert abs(q.mean() - 1 / S) < 4 * np.sqrt(var / M)
    assert abs(q.var() - var) < 4 * np.sqrt((law.moment(4) - 4 * law.mean() * law.moment(3)
                                             + 6 * law.mean()**2 * law.moment(2)
                                             - 3 * law.mean()**4 - var**2) / M)


def test_dirichlet_concentration_changes_the_spread(stool):
    # the two laws are far apart: each sample fails the other's KS test
    pk, K = stool
    lo = first_fraction_of_each_row(gn.transmission(pk, K, rule=("dirichlet", 0.3), seed=1))
    hi = first_fraction_of_each_row(gn.transmission(pk, K, rule=("dirichlet", 4.0), seed=1))
    assert stats.kstest(lo, stats.beta(4.0, 8.0).cdf).pvalue < 1e-6
    assert stats.kstest(hi, stats.beta(0.3, 0.6).cdf).pvalue < 1e-6
    assert lo.var() > 3 * hi.var()


def test_dirichlet_one_is_the_random_rule(stool):
    pk, K = stool
    q = first_fraction_of_each_row(gn.transmission(pk, K, rule=("dirichlet", 1.0), seed=3))
    assert stats.kstest(q, stats.beta(1.0, S - 1.0).cdf).pvalue > 1e-3
