"""Fractions stored in float32 (``float32=True``): the weights stay within the stated bound
of the float64 ones, |w32_i - w_i| <= ((1 + u)^h_i - 1) w_i with u = 2**-24 and h_i the
grain's level, and conservation within 1e-9 + u Σw / Σw0 (Transmission.from_arrays)."""

import warnings

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.sparse.linalg import spsolve

import granet as gn
from granet.weights._propagate import CONSERVATION_RTOL, conservation_tolerance

U = 2.0**-24


def layered(width, depth, seed, thirds=False):
    """Rows of ``width``; each grain above row 0 passes weight to two grains of the row
    below, random fractions (or 1/3 and 2/3, both rounded up in float32)."""
    g = np.random.default_rng(seed)
    n = width * depth
    up = np.arange(width, n)
    a = up - width
    b = (up // width - 1) * width + (up % width + 1 + g.integers(0, width - 1, up.size)) % width
    src, dst = np.r_[up, up], np.r_[a, b]
    if thirds:
        q = np.r_[np.full(up.size, 1 / 3), np.full(up.size, 2 / 3)]
    else:
        x = g.random(up.size) * 0.9 + 0.05
        q = np.r_[x, 1 - x]
    return n, src, dst, q, np.arange(n) < width


def reference(n, src, dst, q, w0):
    """An independent solve of (I - Qᵀ) w = w0 (scipy's sparse LU)."""
    Q = sp.csr_matrix((q, (src, dst)), shape=(n, n))
    return spsolve((sp.identity(n) - Q.T).tocsc(), w0)


@pytest.mark.parametrize("thirds", [False, True])
@pytest.mark.parametrize("permute", [False, True])
def test_float32_weights_lie_within_the_stated_bound(thirds, permute):
    n, src, dst, q, floor = layered(40, 60, seed=1, thirds=thirds)
    w0 = np.random.default_rng(2).exponential(1.0, n)
    if permute:
        p = np.random.default_rng(3).permutation(n)
        inv = np.empty(n, np.int64)
        inv[p] = np.arange(n)
        src, dst, floor, w0 = inv[src], inv[dst], floor[p], w0[p]
    T = gn.Transmission.from_arrays(n, src, dst, q, w0=w0, on_floor=floor, float32=True)
    assert T.fractions.dtype == np.float32 and T.fraction_dtype == np.float32
    assert len(T.report.bad_rows) == 0  # rows within 1e-9 + u of 1
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no ConservationError, no warning
        res = gn.propagate(T)
    w = reference(n, src, dst, q, w0)  # float64 fractions
    h = np.asarray(T.levels, np.float64)
    bound = ((1 + U) ** h - 1) * w + 1e-13 * (h + 1) * w  # + float64 rounding
    err = np.abs(res.weights - w)
    assert np.all(err <= bound)
    # the rounded fractions are swept exactly (float64 arithmetic): the solve with them
    q32 = np.asarray(T.fractions, np.float64)
    order = np.lexsort((dst, src))
    w32 = reference(n, src[order], dst[order], q32, w0)
    np.testing.assert_allclose(res.weights, w32, rtol=1e-12)
    deep = h == h.max()
    if thirds:  # every fraction rounded up by u/2: the bound's order is reached
        # (the weight of a grain at level h comes from every level above it: on average about
        # h/2 fractions, each u/2 too large, so the error is about h u / 4 of the weight)
        assert np.all(res.weights >= w)
        ratio = err[deep] / (h[deep] * U * w[deep])
        assert ratio.mean() >= 0.2
        assert res.conservation_error > CONSERVATION_RTOL  # a float64 check would refuse it
    assert res.conservation_error <= conservation_tolerance(res)
    total = w0.sum()
    assert conservation_tolerance(res) <= CONSERVATION_RTOL + U * (h.max() + 1) * 1.001
    assert conservation_tolerance(res) == pytest.approx(CONSERVATION_RTOL + U * res.weights.sum() / total)


def test_float32_conservation_within_its_tolerance_on_a_compact_transmission():
    n, src, dst, q, floor = layered(300, 250, seed=4, thirds=True)  # > 2**16 edges: compiled paths
    T = gn.Transmission.from_arrays(n, src, dst, q, on_floor=floor, compact=True, float32=True)
    T64 = gn.Transmission.from_arrays(n, src, dst, q, on_floor=floor)
    r32, r64 = gn.propagate(T), gn.propagate(T64)
    h = np.asarray(T.levels, np.float64)
    assert np.all(np.abs(r32.weights - r64.weights) <= ((1 + U) ** h - 1 + 1e-12) * r64.weights)
    assert CONSERVATION_RTOL < r32.conservation_error <= conservation_tolerance(r32)
    assert r64.conservation_error <= CONSERVATION_RTOL


def test_float32_rows_that_do_not_sum_to_one_are_still_reported():
    T = gn.Transmission.from_arrays(3, [2, 2, 1], [0, 1, 0], [0.5, 0.49, 1.0], float32=True)
    assert T.report.bad_rows["grain"].tolist() == [2]
    with pytest.warns(gn.GranetWarning, match="not conserved"):
        gn.propagate(T)
