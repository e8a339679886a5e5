"""The helpers of the set Voronoi, each against hand-computed cases or a brute force.

The bisector crossing against scipy's root finder, the sample counts and
patterns against their definition, the circumcentres against equal distances,
the chunks of the threaded kernels, the slab cuts against a loop over the
columns of samples, and the face points of far pairs against the certified
balls that hold the pair.
"""

import itertools
import math
from types import SimpleNamespace

import numpy as np
import pytest
from scipy.optimize import brentq

from builders import ridge_area
from granet.network import _setvoronoi as sv
from granet.network import _setvoronoi_slabs as ss
from granet.network._setvoronoi import (_circumcentres, _counts, bisector_crossing, in_chunks,
                                        surface_distance, surface_samples)


# -- distances and the bisector -----------------------------------------------------------
def test_surface_distance_is_centre_distance_minus_radius():
    x = [[3.0, 4.0], [0.0, 1.0], [-6.0, 8.0]]
    got = surface_distance(x, [0.0, 0.0], 2.0)
    np.testing.assert_allclose(got, [3.0, -1.0, 8.0], rtol=0, atol=1e-15)
    assert surface_distance([1.0, 2.0, 2.0], [0.0, 0.0, 0.0], 0.5) == pytest.approx(2.5, abs=1e-15)


def _reference_root(ci, ri, cj, rj, o, u):
    """The parameter s of the crossing on o + s u/|u|, by scipy's brentq from a bracket found by scan."""
    ci, cj, o, u = (np.asarray(v, float) for v in (ci, cj, o, u))
    u = u / np.linalg.norm(u)

    def f(s):
        x = o + s * u
        return (np.linalg.norm(x - ci) - ri) - (np.linalg.norm(x - cj) - rj)

    grid = np.concatenate([-np.logspace(8, -3, 400), [0.0], np.logspace(-3, 8, 400)])
    vals = np.array([f(s) for s in grid])
    k = np.flatnonzero(np.sign(vals[1:]) != np.sign(vals[:-1]))
    assert k.size == 1  # one crossing
    a, b = grid[k[0]], grid[k[0] + 1]
    return brentq(f, a, b, xtol=1e-300, rtol=4 * np.finfo(float).eps, maxiter=500), u


CASES = [  # ci, ri, cj, rj, origin, direction (not unit), all centres off the origin
    ([0.3, -0.2], 1.0, [2.1, 0.4], 0.5, [0.4, 0.9], [2.0, 0.5]),
    ([1.0, 1.0], 0.7, [-1.5, 2.0], 0.2, [0.5, -0.3], [-0.6, 0.8]),
    ([0.2, 0.1, -0.4], 0.9, [1.3, -0.7, 0.5], 0.3, [0.1, 0.2, 0.3], [3.0, -2.0, 1.0]),
    ([-2.0, 0.5, 1.0], 0.4, [0.5, 0.5, -1.0], 1.1, [0.0, 1.0, 0.0], [0.5, 0.1, -0.4]),
    # the origin near i and j far: the span sum ||ci - o|| - ||cj - o|| + ... would be negative
    ([0.1, 0.0], 0.3, [9.0, 0.5], 0.2, [0.0, 0.0], [1.0, 0.05]),
]


@pytest.mark.parametrize("ci, ri, cj, rj, o, u", CASES)
def test_bisector_crossing_is_the_root_on_the_line(ci, ri, cj, rj, o, u):
    s, unit = _reference_root(ci, ri, cj, rj, o, u)
    got = bisector_crossing(ci, ri, cj, rj, o, u)
    want = np.asarray(o, float) + s * unit
    # the bracket is bisected down to 1e-13 of its ends' size: the midpoint is within half of it
    np.testing.assert_allclose(got, want, rtol=0, atol=0.5e-13 * max(1.0, 2 * abs(s)) + 1e-15)
    # and it is on the bisector: equal surface distances
    di = surface_distance(got, ci, ri)
    dj = surface_distance(got, cj, rj)
    assert abs(di - dj) < 1e-12


def test_bisector_crossing_near_the_origin_to_its_tolerance():
    """Crossings within 1 of the origin: the bracket ends shrink to 1e-13 (absolute) apart, so
    the midpoint is within 5e-14 of the root (plus the reference's rounding)."""
    g = np.random.default_rng(7)
    for _ in range(40):
        ci, cj = g.uniform(-1, 1, 2), g.uniform(-1, 1, 2)
        ri, rj = g.uniform(0.1, 0.3, 2)
        if np.linalg.norm(cj - ci) < 0.5:
            continue
        u = cj - ci
        mid = 0.5 * (ci + cj) + 0.5 * (ri - rj) * u / np.linalg.norm(u)  # the crossing on ci-cj
        o = mid - g.uniform(-0.9, 0.9) * u / np.linalg.norm(u)
        s, unit = _reference_root(ci, ri, cj, rj, o, u)
        assert abs(s) < 0.95
        got = bisector_crossing(ci, ri, cj, rj, o, u)
        assert abs((got - o) @ unit - s) < 6e-14


def test_bisector_crossing_far_along_a_line_nearly_parallel_to_the_asymptote():
    """The crossing lies far beyond the first bracket: the bracket widens (by 4) until it holds it.

    Centres 2 apart, radii differing by 1.9, direction 0.96 of the way along the centres: the
    surface-distance difference tends to 2 * 0.96 - 1.9 = 0.02 only far away."""
    ci, ri, cj, rj = [0.0, 0.0], 1.95, [2.0, 0.0], 0.05
    o, u = [0.0, 0.3], [0.96, math.sqrt(1 - 0.96**2)]
    s, unit = _reference_root(ci, ri, cj, rj, o, u)
    span0 = math.hypot(0.0, 0.3) + math.hypot(2.0, 0.3) + ri + rj + 1.0
    assert s > span0  # beyond the first bracket
    got = bisector_crossing(ci, ri, cj, rj, o, u)
    np.testing.assert_allclose(got, np.asarray(o) + s * unit, rtol=0, atol=1e-13 * 2 * s + 1e-15)
    # equal grains, a line nearly along their bisector: the difference stays within +-0.01 of 0
    # (a product of the two ends far below 1) and the crossing is 30 away
    ci, cj, o, u = [-0.5, 0.0], [0.5, 0.0], [0.3, 0.0], [0.01, 1.0]
    s, unit = _reference_root(ci, 0.5, cj, 0.5, o, u)
    assert s < -25.0
    got = bisector_crossing(ci, 0.5, cj, 0.5, o, u)
    np.testing.assert_allclose(got, np.asarray(o) + s * unit, rtol=0, atol=1e-13 * 2 * abs(s) + 1e-15)


def test_bisector_crossing_at_a_midpoint_exactly():
    """Equal grains symmetric about the origin's foot: the first midpoint is the crossing, f = 0."""
    got = bisector_crossing([-1.0, 0.0], 0.5, [1.0, 0.0], 0.5, [0.0, 5.0], [1.0, 0.0])
    np.testing.assert_allclose(got, [0.0, 5.0], rtol=0, atol=1e-13)
    got = bisector_crossing([-1.0, 0.0, 2.0], 0.5, [1.0, 0.0, 2.0], 0.5, [0.0, 3.0, 0.0],
                            [2.0, 0.0, 0.0])
    np.testing.assert_allclose(got, [0.0, 3.0, 0.0], rtol=0, atol=1e-13)


def test_bisector_crossing_refuses_a_line_that_misses_the_bisector():
    # radii differing by more than the centres' projection on the line: |x - ci| - |x - cj|
    # stays within (-0.5, 0.5) along the x axis, below ri - rj = 0.6 everywhere
    with pytest.raises(ValueError, match="does not cross the bisector"):
        bisector_crossing([0.0, 0.0], 0.6, [0.5, 0.0], 0.0, [0.0, 1.0], [1.0, 0.0])


def test_bisector_crossing_far_from_the_origin_stops():
    """A crossing 1e4 away: the stopping width is relative to the bracket, not absolute."""
    got = bisector_crossing([1e4 - 1.0, 0.0], 0.5, [1e4 + 1.0, 0.0], 0.5, [0.0, 2.0], [1.0, 0.0])
    np.testing.assert_allclose(got, [1e4, 2.0], rtol=0, atol=1e-8)


# -- threads ----------------------------------------------------------------------------------
def test_in_chunks_cuts_contiguous_chunks_and_concatenates():
    calls = []

    def call(a, b):
        calls.append((int(a), int(b)))
        return np.arange(a, b), 2 * np.arange(a, b)

    got = in_chunks(3, 10, call, min_items=2)
    assert sorted(calls) == [(0, 3), (3, 6), (6, 10)]  # linspace(0, 10, 4) cut down to ints
    assert len(got) == 2 and got[0].tolist() == list(range(10)) and got[1].tolist() == list(range(0, 20, 2))
    calls.clear()
    in_chunks(8, 9, call, min_items=4)  # at most n // min_items = 2 chunks
    assert sorted(calls) == [(0, 4), (4, 9)]
    calls.clear()
    got = in_chunks(1, 10, call, min_items=2)  # one worker: one plain call
    assert calls == [(0, 10)] and got[0].tolist() == list(range(10))
    calls.clear()
    in_chunks(4, 4095, call)  # the default min_items 2048: one chunk
    assert calls == [(0, 4095)]
    calls.clear()
    in_chunks(4, 4096, call)
    assert sorted(calls) == [(0, 2048), (2048, 4096)]


# -- samples ----------------------------------------------------------------------------------
def test_counts_per_grain_by_the_surface_over_the_spacing():
    s = 0.5
    # 2D: ceil(2 pi rho / s), 1 (the centre) when at most 1, else at least 3
    rho = np.array([0.0, 0.3, 1.5, 2.6]) * s / (2 * math.pi)
    assert _counts(rho, s, 2).tolist() == [1, 1, 3, 3]
    rho = np.array([3.2, 7.5]) * s / (2 * math.pi)
    assert _counts(rho, s, 2).tolist() == [4, 8]
    # 3D: ceil(4 pi rho^2 / s^2), 1 when at most 1, else at least 4
    rho = np.sqrt(np.array([0.0, 0.6, 1.3, 3.5, 4.2, 9.9]) / (4 * math.pi)) * s
    assert _counts(rho, s, 3).tolist() == [1, 1, 4, 4, 5, 10]
    # another spacing (at 0.5, 1 / s^2 and 2 / s coincide)
    rho = np.sqrt(np.array([3.5, 9.9, 20.2]) / (4 * math.pi)) * 0.25
    assert _counts(rho, 0.25, 3).tolist() == [4, 10, 21]
    assert _counts(rho, s, 3).dtype == np.int64 and _counts(rho[:4], s, 2).dtype == np.int64


@pytest.mark.parametrize("dim", [2, 3])
def test_surface_samples_lie_on_the_shrunk_surfaces(dim):
    g = np.random.default_rng(dim)
    c = g.uniform(-3, 3, (5, dim))
    rho = np.array([0.0, 0.8, 1.3, 0.8, 0.02])
    key = np.array([0, 1, 2, 1, 3])  # rows 1 and 3: a grain and its image
    spacing = 0.4
    pts, row = surface_samples(c, rho, spacing, key, seed=5)
    m = _counts(rho, spacing, dim)
    assert m[0] == 1 and m[4] == 1 and m[1] > 3
    assert row.tolist() == np.repeat(np.arange(5), m).tolist()
    d = np.linalg.norm(pts - c[row], axis=1)
    # a point grain is its centre; the others within the inward jitter of 1e-4 of the radius
    assert (pts[row == 0] == c[0]).all() and (pts[row == 4] == c[4]).all()
    sel = m[row] > 1
    assert (d[sel] <= rho[row[sel]] * (1 + 1e-15)).all()
    assert (d[sel] >= rho[row[sel]] * (1 - 1e-4)).all()
    assert np.ptp(d[row == 2]) > 1e-6 * rho[2]  # the jitter is there
    # a grain and its image: the same pattern, shifted
    np.testing.assert_allclose(pts[row == 3] - c[3], pts[row == 1] - c[1], rtol=0, atol=1e-12)
    # the pattern spreads over the whole sphere: its centroid is near the centre
    for i in (1, 2):
        assert np.linalg.norm((pts[row == i] - c[i]).mean(axis=0)) < 0.2 * rho[i]
    # another seed turns each pattern
    other, row2 = surface_samples(c, rho, spacing, key, seed=6)
    assert row2.tolist() == row.tolist() and not np.allclose(other[row == 2], pts[row == 2])


def test_surface_samples_in_2d_are_evenly_spaced_in_angle():
    c = np.array([[1.0, 2.0], [-1.0, 0.5]])
    rho = np.array([1.0, 0.5])
    pts, row = surface_samples(c, rho, 0.5, np.array([0, 1]), seed=1)
    for i, m in ((0, 13), (1, 7)):  # ceil(2 pi rho / 0.5)
        v = pts[row == i] - c[i]
        assert v.shape[0] == m
        ang = np.unwrap(np.arctan2(v[:, 1], v[:, 0]))
        np.testing.assert_allclose(np.diff(ang), 2 * math.pi / m, rtol=0, atol=1e-12)


def test_surface_samples_in_3d_cover_the_sphere_evenly():
    """A Fibonacci sphere: every sample's nearest other sample is about one spacing away."""
    pts, row = surface_samples(np.zeros((1, 3)), np.array([2.0]), 0.5, np.array([0]), seed=0)
    m = math.ceil(4 * math.pi * 4 / 0.25)
    assert pts.shape == (m, 3)
    d = np.linalg.norm(pts[:, None] - pts[None], axis=-1)
    np.fill_diagonal(d, np.inf)
    nn = d.min(axis=1)
    assert 0.35 < nn.min() and nn.max() < 0.65  # evenly spread around spacing 0.5
    z = pts[:, 2] / np.linalg.norm(pts, axis=1)
    # the rotated pattern still has equal areas: as many samples above any plane through the centre
    assert abs((z > 0).sum() - m / 2) < 0.05 * m


def test_surface_samples_of_no_rows():
    pts, row = surface_samples(np.zeros((0, 2)), np.zeros(0), 0.5, np.zeros(0, np.int64))
    assert pts.shape == (0, 2) and row.shape == (0,)


def test_circumcentres_are_equidistant_from_the_vertices():
    g = np.random.default_rng(3)
    for dim in (2, 3):
        p = g.uniform(-2, 2, (20, dim + 1, dim))
        c = _circumcentres(p.copy())
        d = np.linalg.norm(p - c[:, None], axis=2)
        np.testing.assert_allclose(d, d[:, :1].repeat(dim + 1, axis=1), rtol=1e-9)
    # the right triangle: the midpoint of the hypotenuse
    assert _circumcentres(np.array([[[1.0, 1.0], [3.0, 1.0], [1.0, 5.0]]])).tolist() == [[2.0, 3.0]]
    # a flat simplex has no circumcentre: the centroid
    flat = np.array([[[0.0, 0.0], [1.0, 1.0], [3.0, 3.0]], [[0.0, 0.0], [2.0, 0.0], [0.0, 2.0]]])
    np.testing.assert_allclose(_circumcentres(flat), [[4 / 3, 4 / 3], [1.0, 1.0]], rtol=0, atol=1e-15)
    # nearly flat beyond the threshold 1e-13 of the size: still solved (a far circumcentre)
    thin = np.array([[[0.0, 0.0], [2.0, 0.0], [1.0, 1e-6]]])
    c = _circumcentres(thin)
    np.testing.assert_allclose(c, [[1.0, (1e-12 - 1.0) / 2e-6]], rtol=1e-9)
    # the threshold is relative (det over size^D): the same in any length unit; (0, 0), (2, 0),
    # (1, h) has det 2h of size 2^2, circumcentre (1, (h^2 - 1) / 2h)
    for unit in (1e-3, 1.0, 1e3):
        tri = np.array([[[0.0, 0.0], [2.0, 0.0], [1.0, 1e-10]], [[0.0, 0.0], [2.0, 0.0], [1.0, 1e-14]]])
        c = _circumcentres(tri * unit)
        np.testing.assert_allclose(c[0], [unit, (1e-20 - 1.0) / 2e-10 * unit], rtol=1e-6)
        np.testing.assert_allclose(c[1], [unit, 1e-14 / 3 * unit], rtol=1e-9)  # flat: centroid
    # exactly at the threshold (det 2h = 4e-13 = 1e-13 * 2^2, exact in binary): flat
    edge = _circumcentres(np.array([[[0.0, 0.0], [2.0, 0.0], [1.0, 2e-13]]]))
    np.testing.assert_allclose(edge, [[1.0, 2e-13 / 3]], rtol=1e-12)


# -- slab cuts ---------------------------------------------------------------------------------
def cuts_brute(pts, count, overlap):
    """The slab boundaries by their definition, column by column with a dict."""
    lo = pts[:, :-1].min(axis=0)
    top = {}
    for p in pts:
        cell = tuple(int(v) for v in np.floor((p[:-1] - lo) / (2.0 * overlap)))
        top[cell] = max(top.get(cell, -np.inf), p[-1])
    ceiling = min(top.values()) - overlap
    z = pts[:, -1]
    out = []
    for k in range(1, count):
        c = min(float(np.quantile(z, k / count)), ceiling)
        prev = out[-1] if out else float(z.min())
        if c - prev >= overlap:
            out.append(c)
    return out


def test_cuts_of_hand_made_columns():
    # one column (x all the same), z = 0..8: the median 4 is exactly one overlap above the bottom
    pts = np.column_stack([np.full(9, 3.0), np.arange(9.0)])
    assert ss._cuts(pts, 2, 4.0) == [4.0]
    assert ss._cuts(pts, 2, 4.5) == []
    # two columns 0-2 and 2-4 (overlap 1), tops 9 and 3: the top slab starts below 3 - 1 = 2
    pts = np.array([[10.0, z] for z in range(10)] + [[12.5, z] for z in (0.0, 1.0, 2.0, 3.0)])
    assert ss._cuts(pts, 2, 1.0) == [2.0]


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("overlap", [0.7, 1.5, 3.0])
def test_cuts_equal_the_column_by_column_definition(dim, overlap):
    g = np.random.default_rng(dim * 10 + int(overlap * 10))
    n = 3000
    x = g.uniform(0.0, 1.0, (n, dim)) * ([23.0, 9.0, 10.0][:dim - 1] + [10.0])
    x[:, :-1] += [5.3, -2.1][:dim - 1]  # the horizontal minimum is not 0, nor the same on each axis
    low = x[:, 0] < 7.0  # a low column band: the ceiling binds for some overlaps
    x[low, -1] *= 0.45
    for count in (3, 4, 7):
        got = ss._cuts(x, count, overlap)
        assert got == pytest.approx(cuts_brute(x, count, overlap), abs=1e-12)
    # and without the low band (no ceiling below the quantiles)
    y = x[~low]
    for count in (3, 4, 7):
        assert ss._cuts(y, count, overlap) == pytest.approx(cuts_brute(y, count, overlap), abs=1e-12)


def test_cuts_columns_are_cells_of_both_horizontal_axes():
    """3D: a column low along y only, and many x cells (a row-major key must not collide)."""
    g = np.random.default_rng(4)
    x = np.column_stack([g.uniform(0, 40, 4000), g.uniform(0, 4, 4000), g.uniform(0, 10, 4000)])
    x[(x[:, 1] > 2.0) & (x[:, 0] > 30.0), 2] *= 0.3
    for overlap in (0.5, 1.0):
        assert ss._cuts(x, 4, overlap) == pytest.approx(cuts_brute(x, 4, overlap), abs=1e-12)


def test_distinct_counts_the_values_of_each_row():
    rows = np.array([[3, 1, 2], [5, 5, 1], [7, 7, 7], [2, 9, 2], [0, 1, 1]])
    assert ss._distinct(rows).tolist() == [3, 2, 1, 2, 2]
    assert ss._distinct(np.array([[4, 4, 6, 6], [1, 2, 1, 3]])).tolist() == [2, 3]


# -- one slab and the closure check -----------------------------------------------------------
def _slab_samples(seed):
    """Samples of ~120 disks (radii 0.5-1) on a jittered grid, 5 to 9 samples each."""
    g = np.random.default_rng(seed)
    i, j = np.meshgrid(np.arange(10), np.arange(12), indexing="ij")
    c = np.column_stack([i.ravel(), j.ravel()]) * 2.2 + g.uniform(-0.3, 0.3, (120, 2))
    r = g.uniform(0.5, 1.0, 120)
    pts, row = surface_samples(c, r - 0.5, 0.35, np.arange(120), seed=seed)
    return pts, row


def _slab_brute(pts, row, idx, home_lo, home_hi, original, tol_len):
    """Kept simplices and open facets of one slab by their definitions (every sample tested)."""
    from granet.network._nav_tess import delaunay_simplices

    x = pts[idx]
    simp = delaunay_simplices(x)
    g = idx[simp]
    a = pts[g[:, 1:]] - pts[g[:, :1]]
    centre = pts[g[:, 0]] + np.linalg.solve(a, 0.5 * (a * a).sum(axis=2)[..., None])[..., 0]
    r2 = ((pts[g[:, 0]] - centre) ** 2).sum(axis=1)
    d2 = ((pts[None, :, :] - centre[:, None, :]) ** 2).sum(axis=2).min(axis=1)
    empty = d2 >= r2 - 1e-9 * (r2 + tol_len**2)
    cross = np.array([len(set(row[s].tolist())) >= 2 for s in g])
    zmin = pts[g, -1].min(axis=1)
    keep = empty & cross & (zmin >= home_lo) & (zmin < home_hi)
    facets = {}
    for t, s in enumerate(g):
        for i in range(s.size):
            facets.setdefault(tuple(sorted(np.delete(s, i).tolist())), []).append(t)
    kept, open_ = set(), set()
    for t in np.flatnonzero(keep):
        kept.add(tuple(sorted(g[t].tolist())))
        for i in range(g.shape[1]):
            f = tuple(sorted(np.delete(g[t], i).tolist()))
            other = [u for u in facets[f] if u != t]
            if (not other or not keep[other[0]]) and original[list(f)].any() and \
                    len(set(row[list(f)].tolist())) >= 2:
                open_.add(f)
    return kept, open_


@pytest.mark.parametrize("seed", [1, 2])
def test_slab_keeps_the_certified_simplices_at_home_and_their_open_facets(seed):
    from scipy.spatial import cKDTree

    pts, row = _slab_samples(seed)
    original = row < 100  # the last 20 rows play periodic images
    z = pts[:, -1]
    tree = cKDTree(pts)
    for lo, hi, home_hi in [(6.0, 14.0, 11.0), (-np.inf, 9.5, 6.0), (12.0, np.inf, np.inf)]:
        idx = np.flatnonzero((z >= lo) & (z < hi))
        out = ss._slab(pts, row, idx, lo, hi, lo, home_hi, tree, original, 2.0)
        kept, open_ = _slab_brute(pts, row, idx, lo, home_hi, original, 2.0)
        got_kept = set(map(tuple, np.sort(out[0], axis=1).tolist()))
        got_open = set(map(tuple, np.sort(out[1], axis=1).tolist()))
        assert got_kept == kept
        assert got_open == open_
        assert len(kept) > 50 and len(open_) > 5  # open facets along the slab's cut(s)
    # a slab that is not the whole set keeps simplices the whole triangulation does not have
    idx = np.flatnonzero((z >= 6.0) & (z < 14.0))
    from granet.network._nav_tess import delaunay_simplices

    local = set(map(tuple, np.sort(idx[delaunay_simplices(pts[idx])], axis=1).tolist()))
    whole = set(map(tuple, np.sort(delaunay_simplices(pts), axis=1).tolist()))
    assert local - whole  # (so the certification above had something to reject)


def test_slab_of_a_degenerate_set_declines():
    """Collinear samples: qhull needs its ghost corners, the slab returns None."""
    pts = np.column_stack([np.arange(6.0), np.arange(6.0)])
    row = np.arange(6)
    from scipy.spatial import cKDTree

    out = ss._slab(pts, row, np.arange(6), -np.inf, np.inf, -np.inf, np.inf, cKDTree(pts),
                   np.ones(6, bool), 1.0)
    assert out is None


def test_closed_needs_every_original_sample_and_matched_facets():
    from granet.network._nav_tess import delaunay_simplices

    g = np.random.default_rng(0)
    pts = g.uniform(0, 10, (60, 2))
    simp = delaunay_simplices(pts)
    original = np.zeros(60, bool)
    original[:40] = True
    none = np.zeros((0, 2), np.int64)
    assert ss._closed(pts, original, simp, none)
    # an original sample in no simplex
    assert not ss._closed(pts, original, simp[~(simp == 7).any(axis=1)], none)
    # ... a sample that is not original may be missing
    assert ss._closed(pts, original, simp[~(simp == 50).any(axis=1)], none)
    inner = np.array([[s[0], s[1]] for s in np.sort(simp, axis=1)])  # edges of the triangles
    from scipy.spatial import ConvexHull

    hull = ConvexHull(pts)
    hull_edges = np.sort(hull.simplices, axis=1)
    on_hull = set(map(tuple, hull_edges.tolist()))
    interior = np.array([e for e in inner.tolist() if tuple(e) not in on_hull][:3])
    assert interior.shape[0] == 3
    # registered by both slabs: matched
    assert ss._closed(pts, original, simp, np.vstack([interior, interior[:, ::-1]]))
    # registered once, off the hull: not closed
    assert not ss._closed(pts, original, simp, np.vstack([interior, interior[:2, ::-1]]))
    # three times: not closed
    assert not ss._closed(pts, original, simp, np.vstack([interior, interior, interior[:1]]))
    # once, on the hull: closed
    assert ss._closed(pts, original, simp, np.vstack([interior, interior[:, ::-1], hull_edges[:4]]))
    # a facet whose vertices are on different hull planes is not on the hull
    diag = np.array([[hull.vertices[0], hull.vertices[len(hull.vertices) // 2]]])
    assert not ss._closed(pts, original, simp, diag)
    # one single facet on the hull and one off it: not closed
    assert not ss._closed(pts, original, simp, np.vstack([hull_edges[:1], interior[:1]]))
    # far from the origin (coordinates ~1e5): the hull test's tolerance is relative to them
    far = pts * 1e4 + 1e5
    assert ss._closed(far, original, simp, np.vstack([interior, interior[:, ::-1], hull_edges]))
    assert not ss._closed(far, original, simp, np.vstack([interior, interior[:, ::-1], diag]))


# -- face measures of the samples' Voronoi ---------------------------------------------------
def _ridge_brute(points, grain, original):
    """{grain pair: summed ridge measure} from scipy's Voronoi of the points (weight 1/2 when one
    end is an image; grain -1: a ghost point, whose ridges are no pairs)."""
    from scipy.spatial import Voronoi

    vor = Voronoi(points)
    out = {}
    for (p, q), rv in zip(vor.ridge_points, vor.ridge_vertices):
        if grain[p] == grain[q] or min(grain[p], grain[q]) < 0 or not (original[p] or original[q]):
            continue
        if -1 in rv:
            m = np.inf
        elif points.shape[1] == 2:
            m = np.linalg.norm(vor.vertices[rv[0]] - vor.vertices[rv[1]])
        else:
            m = ridge_area(vor.vertices[rv], points[p], points[q])
        w = 1.0 if original[p] and original[q] else 0.5
        key = (int(min(grain[p], grain[q])), int(max(grain[p], grain[q])))
        out[key] = out.get(key, 0.0) + w * m
    return out


def _renumbered(tri, first):
    """The triangulation with simplex ``first`` moved to number 0 (neighbours renumbered)."""
    m = tri.simplices.shape[0]
    perm = np.r_[first, np.delete(np.arange(m), first)]
    new_of = np.empty(m, np.int64)
    new_of[perm] = np.arange(m)
    nb = tri.neighbors[perm]
    return SimpleNamespace(points=tri.points, simplices=tri.simplices[perm],
                           neighbors=np.where(nb >= 0, new_of[np.maximum(nb, 0)], -1))


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("ghosts", [False, True])
def test_ridge_measure_sums_the_ridges_of_each_grain_pair(dim, ghosts):
    """Rows 0-7 are grains, rows 8-10 images of grains 0-2, rows 11-12 mirrors of grains 0 and 3
    below the floor (owners n + 0, n + 3: virtual grains, no pairs); every row has 3 points;
    the triangulation is made on the points scaled by 1/2.5 (with ghost corners after the
    points), with an interior simplex as number 0. With or without ghosts, the ridges are those
    of scipy's Voronoi of the points alone (inf on the hull)."""
    from scipy.spatial import Delaunay

    from granet.network._nav_images import ghost_corners
    from granet.network._setvoronoi import ridge_measure

    g = np.random.default_rng(dim)
    n, rows = 8, 13
    owner = np.r_[np.arange(n), 0, 1, 2, n + 0, n + 3]
    centres = g.uniform(0, 6, (rows, dim))
    point_row = np.repeat(np.arange(rows), 3)
    points = centres[point_row] + g.uniform(-0.4, 0.4, (point_row.size, dim))
    grain, original = owner[point_row], point_row < n
    if ghosts:
        corners = ghost_corners(points, pad=30.0)
        points_all = np.vstack([points, corners])
        grain = np.r_[grain, np.full(len(corners), -1)]
        original = np.r_[original, np.zeros(len(corners), bool)]
    else:
        points_all = points
    scale = 2.5
    tri = Delaunay(points_all / scale)
    inner = np.flatnonzero((tri.neighbors >= 0).all(axis=1) & (tri.simplices < len(points)).all(axis=1))
    tri = _renumbered(tri, inner[len(inner) // 2])
    grain_pairs = np.where(grain >= n, -1, grain)  # a mirror is no grain of a pair
    # the ridges of the points alone: the ghosts change no ridge, and the hull's stay
    # unbounded (not cut by the ghosts' far cells)
    want = _ridge_brute(points, grain_pairs[:len(points)], original[:len(points)])
    # the first two vertices of every simplex swapped (and their neighbours): the same
    # triangulation with each edge's ends in the other order in some simplices only (qhull lists
    # any two points in the same order in all simplices; the 3D areas must not depend on it)
    swap = np.r_[1, 0, np.arange(2, dim + 1)]
    flipped = SimpleNamespace(points=tri.points, simplices=tri.simplices[:, swap],
                              neighbors=tri.neighbors[:, swap])
    for t in (tri, flipped):
        pairs, face = ridge_measure(t, scale, point_row, owner, n)
        assert pairs.tolist() == [list(k) for k in sorted(want)]
        np.testing.assert_allclose(face, [want[k] for k in sorted(want)], rtol=1e-9)
    assert pairs.dtype.kind == "i"
    assert np.isinf(face).any() and np.isfinite(face).any()  # the hull's ridges are unbounded
    if dim == 2:  # some pairs are seen through images (weight 1/2): as originals they would
        # differ (in 3D the few image pairs are all on the hull: inf either way)
        as_one = _ridge_brute(points, grain_pairs[:len(points)], grain_pairs[:len(points)] >= 0)
        assert any(as_one.get(k) != v for k, v in want.items())
    if ghosts:  # the ghosts' own far ridges would bound the hull's: finite, and meaningless
        bounded = _ridge_brute(points_all, grain_pairs, original)
        assert np.isfinite(list(bounded.values())).all()


# -- face points of far pairs -------------------------------------------------------------------
def _circumcentre(p):
    a = p[1:] - p[0]
    return p[0] + np.linalg.solve(a, 0.5 * (a * a).sum(axis=1))


def test_far_face_points_take_certified_vertices_else_the_sampled_ones():
    from granet.network._setvoronoi_faces import far_face_points

    tuples = np.array([[0, 1, 2], [1, 2, 3]])  # certified vertices (rows), their ball centres
    points = np.array([[10.0, 11.0], [20.0, 21.0]])
    pts = np.array([[0.0, 0.0], [1.0, 0.2], [0.3, 1.1], [1.4, 1.5], [2.0, -0.5], [3.0, 3.0],
                    [4.0, 3.2], [3.5, 4.1]])
    prow = np.array([3, 4, 4, 5, 3, 0, 1, 2])  # the row of each sample
    simp = np.array([[0, 1, 3],   # rows 3, 4, 5: edges 3-4 and 4-5
                     [0, 1, 2],   # rows 3, 4, 4: edges 3-4 twice, counted once
                     [4, 1, 8],   # a ghost (8 >= 8 samples): skipped
                     [5, 6, 7],   # rows 0, 1, 2: pairs with certified vertices
                     [3, 5, 6]])  # rows 5, 0, 1: no far pair without a vertex
    # far pairs, with repeats and either order: (0,1) (0,1) (1,2) (3,4) (3,4) (4,5) (1,2)
    fa = np.array([1, 0, 2, 4, 3, 5, 1])
    fb = np.array([0, 1, 1, 3, 4, 4, 2])
    which, got = far_face_points(fa, fb, (tuples, points, simp, pts, prow), 6)
    want = [(0, (10.0, 11.0)), (2, (10.0, 11.0)), (2, (20.0, 21.0)),
            (3, tuple(_circumcentre(pts[[0, 1, 3]]))), (3, tuple(_circumcentre(pts[[0, 1, 2]]))),
            (5, tuple(_circumcentre(pts[[0, 1, 3]])))]
    assert which.shape == (6,) and got.shape == (6, 2)
    got_set = sorted((int(w), tuple(np.round(p, 12))) for w, p in zip(which, got))
    assert got_set == sorted((w, tuple(np.round(p, 12))) for w, p in want)
    # every far pair has a certified vertex: the samples are not read
    which, got = far_face_points(np.array([2, 0]), np.array([3, 2]), (tuples, points, None, pts, prow), 6)
    assert sorted(zip(which.tolist(), got.tolist())) == [(0, [20.0, 21.0]), (1, [10.0, 11.0])]


def test_far_face_points_in_3d():
    from granet.network._setvoronoi_faces import far_face_points

    tuples = np.array([[0, 1, 2, 3]])
    points = np.array([[1.0, 2.0, 3.0]])
    pts = np.array([[0.0, 0.0, 0.0], [1.0, 0.1, 0.0], [0.2, 1.0, 0.1], [0.1, 0.3, 1.2], [2.0, 2.0, 2.0]])
    prow = np.array([4, 5, 4, 6, 0])
    simp = np.array([[0, 1, 2, 3], [1, 2, 3, 4]])
    which, got = far_face_points(np.array([3, 5, 1]), np.array([0, 4, 2]), (tuples, points, simp, pts, prow), 7)
    want = sorted([(0, (1.0, 2.0, 3.0)), (2, (1.0, 2.0, 3.0)), (1, tuple(_circumcentre(pts[[0, 1, 2, 3]]))),
                   (1, tuple(_circumcentre(pts[[1, 2, 3, 4]])))])
    assert sorted((int(w), tuple(np.round(p, 12))) for w, p in zip(which, got)) == \
        [(w, tuple(np.round(p, 12))) for w, p in want]


# -- the cell grid of the exact kernels -----------------------------------------------------------
@pytest.mark.parametrize("dim", [2, 3])
def test_cell_grid_lists_the_rows_of_every_cell(dim):
    from granet.network._setvoronoi_exact import cell_grid

    g = np.random.default_rng(dim)
    X = g.uniform(-3.0, 9.0, (200, dim)) * ([1.0, 0.5, 0.8][:dim])
    R = g.uniform(0.2, 0.7, 200)
    lo, cell, dims, start, order, rmax = cell_grid(X, R)
    assert rmax == R.max() and cell == 2 * R.max()
    np.testing.assert_array_equal(lo, X.min(axis=0))
    ijk = np.floor((X - X.min(axis=0)) / (2 * R.max())).astype(int)
    np.testing.assert_array_equal(dims, ijk.max(axis=0) + 1)
    assert start.shape == (int(np.prod(dims)) + 1,) and start[0] == 0 and start[-1] == 200
    for c in range(int(np.prod(dims))):
        idx = np.unravel_index(c, tuple(dims))  # row-major cell number
        members = np.flatnonzero((ijk == np.array(idx)).all(axis=1))
        assert order[start[c]:start[c + 1]].tolist() == members.tolist()  # in row order
    for a in (lo, dims, start, order):
        assert a.dtype == (np.float64 if a is lo else np.int64)


def test_key_pairs_of_rows_and_of_vertex_tuples():
    keys = sv._key_pairs(np.array([3, 1, 4, 1]), np.array([1, 3, 2, 3]), 10)
    assert keys.tolist() == [13, 24]
    keys = sv._tuple_pairs(np.array([[0, 2, 5], [2, 5, 7]]), 10)
    assert keys.tolist() == [2, 5, 25, 27, 57]
    keys = sv._tuple_pairs(np.array([[1, 2, 3, 4]]), 5)
    assert keys.tolist() == [7, 8, 9, 13, 14, 19]


# -- the certified pairs -----------------------------------------------------------------------
def test_set_navigation_map_does_not_depend_on_the_length_unit():
    """The exact certification's tolerances scale with the radii: mm or km, the same pairs."""
    import granet as gn

    g = np.random.default_rng(3)
    x = np.stack(np.meshgrid(np.arange(7), np.arange(6), indexing="ij"), -1).reshape(-1, 2) * 2.0
    x = x + g.uniform(-0.4, 0.4, x.shape)
    r = g.uniform(0.3, 1.0, len(x))
    base = gn.navigation_map(gn.Packing(x, r, floor=None), max_gap=np.inf).pairs.tolist()
    assert base != gn.navigation_map(gn.Packing(x, r, floor=None), method="delaunay",
                                     max_gap=np.inf).pairs.tolist()  # unequal radii matter here
    for s in (1e-3, 1e3):
        q = gn.Packing(x * s, r * s, floor=None)
        assert gn.navigation_map(q, max_gap=np.inf).pairs.tolist() == base


def test_collinear_grains_of_nearly_equal_radii():
    """Every grain one sample (their shrunk surfaces are below one spacing) on a line: qhull needs
    its ghost corners, whose simplices propose no vertex."""
    import granet as gn

    pk = gn.Packing([[0.0, 0.0], [2.0, 0.0], [4.0, 0.0]], [1.0, 1.0001, 1.0], floor=None)
    assert gn.navigation_map(pk, max_gap=np.inf).pairs.tolist() == [[0, 1], [1, 2]]
    ra, rb, stats = sv.set_edges(pk.centres, pk.radii, np.arange(3), 3, 1.0)
    assert sorted(zip(ra.tolist(), rb.tolist())) == [(0, 1), (1, 2)]
    assert stats["samples"] == 3 and stats["vertices"] == 0


@pytest.mark.parametrize("dim", [2, 3])
def test_set_edges_propose_each_vertex_tuple_once(dim):
    """stats["vertices"]: the distinct row tuples of the sample simplices with D+1 rows, one original."""
    from granet.network._nav_tess import delaunay_simplices

    g = np.random.default_rng(dim)
    m = 6 if dim == 2 else 3
    x = np.stack(np.meshgrid(*[np.arange(m)] * dim, indexing="ij"), -1).reshape(-1, dim) * 2.0
    n = x.shape[0]
    x = x + g.uniform(-0.3, 0.3, x.shape)
    rad = g.uniform(0.4, 0.7, n)
    owner = np.arange(n)
    n_orig = n - 5  # the last 5 rows play images of grains 0-4
    owner[n_orig:] = np.arange(5)
    ra, rb, stats, (vt, vp, simp, pts, prow) = sv.set_edges(x, rad, owner, n_orig, 1.0, slabs=False,
                                                            vertices=True)
    # the samples' triangulation is that of the points returned (one qhull call)
    sr = np.sort(prow[simp], axis=1)
    distinct = (np.diff(sr, axis=1) > 0).all(axis=1) & (sr[:, 0] < n_orig)
    assert stats["vertices"] == len(set(map(tuple, sr[distinct].tolist())))
    assert stats["vertices"] > 10


def test_certification_in_chunks_changes_nothing_2d(monkeypatch):
    """The exact kernels on chunks of proposals in two threads (chunks of 10 and more): the same
    pairs, counts and vertices as one call; and every vertex returned, certified or repaired,
    is the centre of a ball tangent to its D+1 grains that no other grain enters (brute force)."""
    import granet as gn

    pk, _ = gn.generate.deposition(300, dim=2, radii=(0.3, 1.0), seed=3, progress=False)
    x, r, n = pk.centres, pk.radii, pk.n
    one = sv.set_edges(x, r, np.arange(n), n, 2.0, workers=1, vertices=True)
    calls = []
    inner = sv.in_chunks
    monkeypatch.setattr(sv, "in_chunks", lambda w, m, call: calls.append((w, m)) or inner(
        w, m, call, min_items=10))
    many = sv.set_edges(x, r, np.arange(n), n, 2.0, workers=2, vertices=True)
    assert len(calls) == 3 and all(w == 2 for w, _ in calls)  # certify, edges, repair
    assert min(m for _, m in calls) >= 20  # every kernel had chunks to share
    assert many[2] == one[2] and one[2]["failed"] > 0 and one[2]["repaired"] > 0
    for a, b in zip(one[:2] + one[3][:2], many[:2] + many[3][:2]):
        assert np.array_equal(a, b)
    vt, vp = one[3][:2]
    gap = np.linalg.norm(vp[:, None, :] - x[None, :, :], axis=2) - r[None, :]  # (V, N)
    own = np.take_along_axis(gap, vt, axis=1)
    R = own.mean(axis=1)
    assert np.abs(own - R[:, None]).max() < 1e-9 * r.mean()  # tangent to its grains
    others = gap.copy()
    np.put_along_axis(others, vt, np.inf, axis=1)
    assert (others.min(axis=1) > R - 1e-9 * r.mean()).all()  # and empty


@pytest.mark.parametrize("unit", [1.0, 1e-3, 1e3])
@pytest.mark.parametrize("dh", [1e-4, -1e-4])
def test_certification_tolerance_follows_the_length_unit(unit, dh):
    """Radii 1, 0.2, 0.2, 1 at (0, 0), (2.2, -h), (2.2, h), (4.4, 0) (four_grains): at the midpoint
    the large surfaces are 1.2 away, the small ones h - 0.2. At h = 1.4 + 1e-4 the large cells
    meet there (pair 0-3), at 1.4 - 1e-4 the small ones do (1-2): the samples cannot tell 1e-4
    apart, the exact certification does, in any length unit (its tolerance scales with it)."""
    h = 1.4 + dh
    x = np.array([[0.0, 0.0], [2.2, -h], [2.2, h], [4.4, 0.0]]) * unit
    r = np.array([1.0, 0.2, 0.2, 1.0]) * unit
    ra, rb, _ = sv.set_edges(x, r, np.arange(4), 4, 1.0)
    inner = (0, 3) if dh > 0 else (1, 2)
    assert sorted(zip(ra.tolist(), rb.tolist())) == sorted([(0, 1), (0, 2), (1, 3), (2, 3), inner])


def _apollonius_vertices(x, r):
    """Brute force (2D): every ball tangent to three grains (|v - c| = R + r, closed form: v is
    linear in R, then one quadratic) that no other grain enters: {(i, j, k): [v, ...]}."""
    out = {}
    for t in itertools.combinations(range(len(r)), 3):
        c, q = x[list(t)], r[list(t)]
        A = 2.0 * (c[1:] - c[0])  # A v = b0 + b1 R
        b0 = (c[1:] ** 2).sum(1) - (c[0] ** 2).sum() - q[1:] ** 2 + q[0] ** 2
        b1 = -2.0 * (q[1:] - q[0])
        a, b = np.linalg.solve(A, b0), np.linalg.solve(A, b1)
        e = a - c[0]  # |e + b R|^2 = (R + q0)^2
        roots = np.roots([b @ b - 1.0, 2.0 * (e @ b) - 2.0 * q[0], e @ e - q[0] ** 2])
        for R in roots[np.isreal(roots)].real:
            v = a + b * R
            gap = np.linalg.norm(x - v, axis=1) - r
            if R + q.min() > 0 and np.allclose(gap[list(t)], R) and \
                    (np.delete(gap, list(t)) > R + 1e-9).all():
                out.setdefault(t, []).append(v)
    return out


@pytest.mark.parametrize("perm", [[0, 1, 2, 3], [1, 0, 2, 3]])
def test_edge_conflict_finds_the_second_vertex_of_a_triple(perm):
    """Four grains where triple (1, 2, 3) has two Voronoi vertices: at resolution 1 the samples
    propose one of them and (0, 2, 3); the edge check between these two (face 2-3) finds grain
    1's cell cutting it, and the repair adds the second (1, 2, 3) vertex. The vertices returned
    are every empty tangent ball of the four grains (closed-form brute force). Permuted so
    that the intruding grain is grain 0 too."""
    x = np.array([[2.81, 5.047], [2.042, 2.363], [0.939, 2.575], [4.358, 1.745]])[perm]
    r = np.array([0.29, 0.104, 0.562, 2.032])[perm]
    ra, rb, stats, (vt, vp, *_) = sv.set_edges(x, r, np.arange(4), 4, 1.0, vertices=True)
    a, b = perm[0], perm[1]  # the labels of the first two grains
    pairs = sorted(tuple(sorted(p)) for p in [(a, 2), (a, 3), (b, 2), (b, 3), (2, 3)])
    assert sorted(zip(ra.tolist(), rb.tolist())) == pairs
    assert stats["edge_conflicts"] == 1 and stats["failed"] == 0 and stats["repaired"] == 1
    want = _apollonius_vertices(x, r)
    assert {t: len(v) for t, v in want.items()} == {tuple(sorted((a, 2, 3))): 1, tuple(sorted((b, 2, 3))): 2}
    got = sorted((tuple(t), tuple(np.round(v, 6))) for t, v in zip(vt.tolist(), vp))
    ref = sorted((t, tuple(np.round(v, 6))) for t, vs in want.items() for v in vs)
    assert got == ref


def test_surface_samples_default_to_seed_0():
    """The samples' orientation is random with a fixed default seed: two calls give the same
    samples and pairs, those of seed=0; seed=1 turns the patterns (so the seed is used)."""
    x = np.array([[0.0, 0.0], [2.3, 0.4], [1.0, 2.2]])
    r = np.array([1.0, 0.5, 0.8])
    one, two, zero, other = (sv.set_edges(x, r, np.arange(3), 3, 1.0, vertices=True, **kw)
                             for kw in ({}, {}, {"seed": 0}, {"seed": 1}))
    for got in (two, zero):
        assert np.array_equal(got[3][3], one[3][3]) and np.array_equal(got[0], one[0])
    assert not np.array_equal(other[3][3], one[3][3])
    pts, prow = surface_samples(x, r - 0.5, 0.5, np.arange(3))
    pts0, prow0 = surface_samples(x, r - 0.5, 0.5, np.arange(3), seed=0)
    assert np.array_equal(pts, pts0) and np.array_equal(prow, prow0)


def test_equal_radii_count_no_vertices():
    """Equal radii: every grain is one point, the triangulation is the Delaunay one and nothing
    is certified: the counts are the samples only."""
    x = np.array([[0.0, 0.0], [2.3, 0.4], [1.0, 2.2], [3.0, 3.0]])
    ra, rb, stats = sv.set_edges(x, np.full(4, 0.8), np.arange(4), 4, 1.0)
    assert stats == {"samples": 4, "vertices": 0, "failed": 0, "repaired": 0}
    assert sorted(zip(ra.tolist(), rb.tolist())) == [(0, 1), (0, 2), (1, 2), (1, 3), (2, 3)]


def test_huge_balls_are_checked_against_the_sampled_neighbours():
    """4356 grains on a jittered grid, 40 larger ones on its border: the balls of nearly collinear
    border triples reach more than the 4096 grains the cell-grid shortlist holds, and are tested
    against the grains adjacent in the sampled triangulation (the CSR adjacency) instead. Some
    fail there (a neighbour enters); every vertex returned with a ball of radius > 100 (these
    and a few more) is tangent to its grains and empty of all the others (brute force)."""
    g = np.random.default_rng(1)
    m = 66
    base = np.stack(np.meshgrid(np.arange(m), np.arange(m), indexing="ij"), -1).reshape(-1, 2) * 2.0
    x = base + g.uniform(-0.2, 0.2, base.shape)
    r = np.full(len(x), 0.5)
    edge = np.flatnonzero((base == 0).any(axis=1) | (base == 2.0 * (m - 1)).any(axis=1))
    r[g.choice(edge, 40, replace=False)] = 0.9
    ra, rb, stats, (vt, vp, *_) = sv.set_edges(x, r, np.arange(len(x)), len(x), 2.0, slabs=False,
                                               vertices=True)
    assert stats["failed"] > 0
    own = np.linalg.norm(vp[:, None, :] - x[vt], axis=2) - r[vt]
    R = own.mean(axis=1)
    huge = np.flatnonzero(R > 100.0)
    assert huge.size >= 4, huge.size
    gap = np.linalg.norm(vp[huge, None, :] - x[None], axis=2) - r[None]
    np.testing.assert_allclose(own[huge], R[huge][:, None] * np.ones((1, 3)), rtol=1e-9)
    np.put_along_axis(gap, vt[huge], np.inf, axis=1)
    assert (gap.min(axis=1) > R[huge] - 1e-9).all()


def test_sample_patterns_are_turned_uniformly():
    """2D: each grain's samples start at a random phase, uniform on the circle: over 4000 grains
    the first samples' directions average to almost nothing (|mean e^(i theta)| ~ 1/sqrt(4000);
    a phase confined to part of the circle, or spread over more than one turn, leaves 0.18 or
    more), and all four quadrants hold about a quarter of them."""
    n = 4000
    x = np.column_stack([np.arange(n) * 3.0, np.zeros(n)])
    pts, row = surface_samples(x, np.ones(n), 0.5, np.arange(n))
    first = np.r_[0, np.flatnonzero(np.diff(row)) + 1]
    theta = np.arctan2(*(pts[first] - x[row[first]]).T[::-1])
    assert abs(np.exp(1j * theta).mean()) < 0.06
    quarter = np.bincount(((theta % (2 * np.pi)) // (np.pi / 2)).astype(int), minlength=4)
    assert (np.abs(quarter / n - 0.25) < 0.03).all()


@pytest.mark.parametrize("compile_now", [False, True])
def test_certified_vertices_without_a_common_face(compile_now, monkeypatch):
    """Five grains on a line and one above: of the five proposals, (0, 1, 5), (3, 4, 5) and the
    collinear (1, 2, 3) (solved in the line's frame, below it) are certified, two fail (entered),
    so the edge check sees vertices with no face in common; the repairs give the rest (among
    them (1, 2, 3)'s mirror ball above the line). The pairs are those of a brute-force grid labelling
    by the nearest surface (spacing 0.02 over [-40, 60] x [-40, 45]). Kernels as plain Python
    (small input) and compiled."""
    from granet import _jit

    if compile_now:
        monkeypatch.setattr(_jit, "INTERPRET_SECONDS", 0.0)
    x = np.array([[3.703, 0.0], [7.656, 0.0], [11.194, 0.0], [13.613, 0.0], [17.089, 0.0],
                  [1.592, 5.199]])
    r = np.array([0.724, 0.968, 0.375, 0.611, 0.49, 0.442])
    ra, rb, stats = sv.set_edges(x, r, np.arange(6), 6, 2.0)
    assert stats["vertices"] == 5 and stats["failed"] == 2 and stats["edge_conflicts"] == 0
    assert ra.dtype == rb.dtype == np.int64  # row numbers, to index with
    assert sorted(zip(ra.tolist(), rb.tolist())) == [(0, 1), (0, 5), (1, 2), (1, 3), (1, 5), (2, 3),
                                                     (3, 4), (3, 5), (4, 5)]
    # the three repairs in chunks of one and two on two threads: the same pairs and vertices
    one = sv.set_edges(x, r, np.arange(6), 6, 2.0, vertices=True)
    inner = sv.in_chunks
    monkeypatch.setattr(sv, "in_chunks", lambda w, m, call: inner(w, m, call, min_items=1))
    many = sv.set_edges(x, r, np.arange(6), 6, 2.0, workers=2, vertices=True)
    assert many[2] == one[2]
    for a, b in zip(one[:2] + one[3][:2], many[:2] + many[3][:2]):
        assert np.array_equal(a, b)
