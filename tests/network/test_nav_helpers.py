"""The helpers of the navigation map, each against hand-computed cases.

The edge extraction of a triangulation, the ghost corners, the tiles of a
periodic band, the region a band certifies without a query, the contacts
added to C, the key sets and the row order: every expected value here is
worked out by hand, from the definition (the band must hold every model point
inside its region) or by numpy's own sort (``np.lexsort``).
"""

import numpy as np
import pytest
from scipy.spatial import cKDTree

import granet as gn
from granet.network._nav_images import floor_mirror, ghost_corners
from granet.network._nav_points import _model_check, band
from granet.network._nav_slabs import _tiles, tile_counts
from granet.network._nav_tess import (cross_edges, minus_keys, row_order, simplex_edges, union_keys,
                                      unique_keys)
from granet.network._nav_verify import model_points, model_simplices


def triples(ra, rb, t=None):
    t = np.full(len(ra), -1) if t is None else t
    return sorted(zip(np.asarray(ra).tolist(), np.asarray(rb).tolist(), np.asarray(t).tolist()))


# -- edges of a triangulation -------------------------------------------------------
def test_simplex_edges_are_the_pairs_of_vertices():
    assert simplex_edges(np.array([[4, 7, 9]])).tolist() == [[4, 7], [4, 9], [7, 9]]
    assert simplex_edges(np.array([[0, 1, 2, 3]])).tolist() == [[0, 1], [0, 2], [0, 3], [1, 2],
                                                                [1, 3], [2, 3]]


# rows 0-2 are grains 0-2, rows 3-5 their images; point 6 is a ghost corner
OWNER = np.array([0, 1, 2, 0, 1, 2])
SIMPLICES = np.array([[0, 4, 3],   # (0, 4) kept; (0, 3) grain and own image; (4, 3) two images
                      [1, 3, 5],   # (1, 3), (1, 5) kept; (3, 5) two images
                      [2, 1, 6],   # (2, 1) kept; the ghost's edges dropped
                      [3, 4, 5]])  # images only


def test_cross_edges_keep_edges_between_grains_with_an_original():
    got = cross_edges(SIMPLICES, np.arange(6), OWNER, 3, which=True)
    assert triples(*got) == [(0, 4, 0), (1, 3, 1), (1, 5, 1), (2, 1, 2)]
    ra, rb = cross_edges(SIMPLICES, np.arange(6), OWNER, 3)  # by default without the simplices
    assert triples(ra, rb) == [(0, 4, -1), (1, 3, -1), (1, 5, -1), (2, 1, -1)]


def test_cross_edges_between_images_when_asked():
    got = cross_edges(SIMPLICES, np.arange(6), OWNER, 3, originals_only=False, which=True)
    assert triples(*got) == [(0, 4, 0), (1, 3, 1), (1, 5, 1), (2, 1, 2), (3, 4, 3), (3, 5, 1),
                             (3, 5, 3), (4, 3, 0), (4, 5, 3)]


def test_cross_edges_of_one_simplex_and_of_samples():
    got = cross_edges(np.array([[0, 1, 2]]), np.arange(6), OWNER, 3, which=True)
    assert triples(*got) == [(0, 1, 0), (0, 2, 0), (1, 2, 0)]
    # points 0-6 are samples of rows [0, 0, 1, 2, 3, 1, 2] (row 3: an image of grain 0); the
    # last simplex has only point numbers >= 3 but two original rows
    rows = np.array([0, 0, 1, 2, 3, 1, 2])
    simp = np.array([[0, 1, 2], [1, 3, 4], [2, 4, 7], [4, 5, 6]])  # point 7: a ghost
    got = cross_edges(simp, rows, np.array([0, 1, 2, 0]), 3, which=True)
    assert triples(*got) == [(0, 1, 0), (0, 1, 0), (0, 2, 1), (1, 2, 3), (1, 3, 2), (2, 3, 1),
                             (3, 1, 3), (3, 2, 3)]


# -- ghost corners ------------------------------------------------------------------
def test_ghost_corners_are_the_corners_of_the_padded_box():
    got = ghost_corners(np.array([[0.0, 5.0], [1.0, 7.0], [0.5, 6.0]]), 1.0)
    assert sorted(map(tuple, got.tolist())) == [(-1.0, 4.0), (-1.0, 8.0), (2.0, 4.0), (2.0, 8.0)]
    got = ghost_corners(np.array([[0.0, 0.0, 3.0], [2.0, 1.0, 4.0]]), 0.5)
    want = [(x, y, z) for x in (-0.5, 2.5) for y in (-0.5, 1.5) for z in (2.5, 4.5)]
    assert sorted(map(tuple, got.tolist())) == want


# -- tiles of a periodic band -------------------------------------------------------
def test_tile_membership_at_the_exact_overlap_bound():
    """Tile k holds [s_k, s_{k+1} + m): a row exactly at s_k + m is in tile k only."""
    c = np.array([10.0, 9.999, 6.0, 5.999])  # w = 6, m = 4: s_1 + m = 10
    rows, tile = _tiles(c, 30.0, 5, 4.0)
    assert sorted(zip(rows.tolist(), tile.tolist())) == [(0, 1), (1, 0), (1, 1), (2, 0), (2, 1),
                                                         (3, 0)]


# -- the region a band certifies without a query ------------------------------------
def _edge_packing(margin, slack, L=20.0):
    """Grains just past the band's edges: their images fall outside the band by slack / 2."""
    x = np.array([[margin + slack / 2, 0.6],       # image at L + m + slack/2 (outside [0, L + m))
                  [L - margin - slack / 2, 0.8],   # image at -m - slack/2 (outside [-m, L + m))
                  [7.0, 0.5], [12.0, 3.5], [2.0, 1.9]])
    return gn.Packing(x, [0.5, 0.5, 0.5, 0.5, 0.45], box=[L], floor=0.0)


@pytest.mark.parametrize("one_sided", [True, False])
@pytest.mark.parametrize("weighted", [True, False])
def test_model_region_holds_only_band_rows(one_sided, weighted):
    margin, shift, L = 3.0, 1e-3, 20.0
    slack = 2.0 * shift + 1e-9 * L
    pk = _edge_packing(margin, slack, L)
    x, owner = band(pk, margin, 0.0, shift, one_sided)
    tree, weight, lo, hi, length = _model_check(pk, margin, 0.0, shift, one_sided, weighted)
    assert length == 0.5
    # the model is the grains and their (jittered) floor mirrors: every band row is a
    # translate of a model point, with the weight of its grain
    wrapped = x.copy()
    wrapped[:, 0] = np.mod(wrapped[:, 0], L)
    d, j = tree.query(wrapped)
    assert d.max() < 1e-12 and tree.n == 5 + 4  # the grain at height 3.5 has no mirror
    if weighted:
        assert np.array_equal(weight[j], pk.radii[owner % pk.n] ** 2)
    else:
        assert weight is None
    # every translate of a model point inside the region is a band row (the two edge
    # grains' images lie outside the band by slack / 2)
    reps, _ = floor_mirror(pk.centres, np.arange(pk.n), pk.n, 0.0, margin, shift=shift)
    model = np.vstack([reps + [s * L, 0.0] for s in range(-2, 3)])
    inside = model[((model > lo) & (model < hi)).all(axis=1)]
    assert cKDTree_distance(inside, x).max() < 1e-12
    # ... and the region is most of the band: unbounded vertically, cut by a sliver along x
    band_lo = 0.0 if one_sided else -margin
    assert lo[1] == -np.inf and hi[1] == np.inf
    assert band_lo < lo[0] < band_lo + 0.01 * margin
    assert L + margin - 0.01 * margin < hi[0] < L + margin


def cKDTree_distance(a, b):
    return cKDTree(b).query(a)[0]


# -- contacts added to C ------------------------------------------------------------
def test_contacts_missing_from_the_tessellation_are_added_once():
    """A rhombus: the Delaunay edges are the four sides and the short diagonal (0, 1);
    the contacts (0, 1), already in C, and (2, 3), the long diagonal, are given."""
    pk = gn.Packing([[0.0, 0.0], [4.0, 0.0], [2.0, 3.0], [2.0, -3.0]], 1.0)
    K = gn.Contacts(4, [[0, 1], [2, 3]], packing=pk)
    C = gn.navigation_map(pk, contacts=K, method="delaunay", max_gap=np.inf, faces=True)
    got = {tuple(p): (g, f) for p, g, f in zip(C.pairs.tolist(), C.attrs["gap"], C.attrs["face"])}
    side = np.sqrt(13.0) - 2.0
    # the short diagonal's face joins the circumcentres (2, 5/6) and (2, -5/6); the sides
    # lie on the convex hull; the long diagonal is no face
    want = {(0, 1): (2.0, 5.0 / 3.0), (0, 2): (side, np.inf), (0, 3): (side, np.inf),
            (1, 2): (side, np.inf), (1, 3): (side, np.inf), (2, 3): (4.0, 0.0)}
    assert got.keys() == want.keys() and C.n_pairs == 6
    for p, (g, f) in want.items():
        assert got[p][0] == pytest.approx(g, abs=1e-12) and got[p][1] == pytest.approx(f, rel=1e-9)



def test_radical_faces_are_nan_and_added_contacts_zero():
    """The rhombus above with radii 0.5 (grains 0, 1) and 2.4 (2, 3), radical method: at the
    centre (2, 0), where the bisectors x = 2 (of 0-1) and y = 0 (of 2-3) cross, the power
    to 2 and 3 is 9 - 5.76 = 3.24 < 4 - 0.25 = 3.75, so 2-3 share a face and 0-1 do not (the
    Delaunay diagonal): the four sides and (2, 3), nan face measures; the contact (0, 1) is
    added with face 0."""
    pk = gn.Packing([[0.0, 0.0], [4.0, 0.0], [2.0, 3.0], [2.0, -3.0]], [0.5, 0.5, 2.4, 2.4])
    K = gn.Contacts(4, [[0, 1]], packing=pk)
    C = gn.navigation_map(pk, contacts=K, method="radical", max_gap=np.inf, faces=True)
    got = dict(zip(map(tuple, C.pairs.tolist()), C.attrs["face"].tolist()))
    assert got.keys() == {(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)}
    assert got[(0, 1)] == 0.0
    assert all(np.isnan(f) for p, f in got.items() if p != (0, 1))

# -- sorted keys and row order ------------------------------------------------------
def test_key_sets():
    assert unique_keys([5, 1, 3, 3, 9, 1]).tolist() == [1, 3, 5, 9]
    assert unique_keys(np.zeros(0, np.int64)).tolist() == []
    assert union_keys([4, 2], [2, 7], []).tolist() == [2, 4, 7]
    assert minus_keys([5, 1, 3, 3, 9], [3, 10]).tolist() == [1, 5, 9]
    assert minus_keys([5, 1, 5], []).tolist() == [1, 5]
    assert minus_keys([2, 4], [1, 2, 3, 4, 5]).tolist() == []
    # int64 keys whatever comes in: a union with an empty float array (np.concatenate makes
    # float64) still gives integer keys, to index and divide with
    got = union_keys(np.array([12, 3], np.int64), np.zeros(0))
    assert got.dtype == np.int64 and got.tolist() == [3, 12]


@pytest.mark.parametrize("bound", [7, 2**20, 2**32, 2**40])
def test_row_order_is_the_stable_lexicographic_order(bound):
    """np.lexsort of the columns (stable: equal rows keep their order), whatever the bound."""
    g = np.random.default_rng(bound)
    rows = g.integers(max(0, bound - 3), bound, (300, 3))  # many equal rows
    rows[:5] = [[bound - 1, bound - 1, 1], [bound - 1, bound - 1, 0], [bound - 2, bound - 1, 0],
                [bound - 1, bound - 2, 1], [bound - 1, bound - 1, 1]]
    want = np.lexsort(rows.T[::-1])
    assert row_order(rows, bound).tolist() == want.tolist()
    assert row_order(rows[:, :2], bound).tolist() == np.lexsort(rows[:, 1::-1].T).tolist()
    assert row_order(rows[:0], bound).tolist() == []


def test_tile_counts_by_hand():
    """rows(c) = N prod((P/c + m) / (P + m)); split the widest axis while rows > target,
    never below a width of m."""
    assert tile_counts(1000, [10.0], 0.0, 250).tolist() == [4]  # 1000 / 4 = 250: not above
    assert tile_counts(1000, [10.0], 0.0, 2000).tolist() == [1]  # one tile by default
    assert tile_counts(1000, [10.0], 0.0, 2000, at_least=3).tolist() == [3]
    assert tile_counts(1000, [10.0], 2.0, 400).tolist() == [4]  # 1000 (2.5 + 2) / 12 = 375
    assert tile_counts(1000, [10.0], 2.0, 1).tolist() == [5]  # width 2 = m is allowed, 5/3 not
    assert tile_counts(10**6, [30.0, 10.0], 0.0, 10**6 / 6).tolist() == [4, 2]  # widest first


# -- certification of spheres against the model -------------------------------------
def test_model_simplices_region_and_ghosts():
    """Inside the region [lo, hi] (reach sqrt(R^2 + w_max) included, strictly) a sphere is
    kept without a query; elsewhere it is kept when no model point is inside it; a simplex
    with a ghost vertex (row >= n_points) never."""
    tree = cKDTree([[10.0, 10.0], [6.0, 10.0], [19.0, 10.0], [5.7, 15.0]])
    centre = np.array([[10.0, 10.0],   # inside the region (holds a point: not queried)
                       [10.0, 10.0],   # the same with a ghost vertex
                       [6.0, 10.0],    # touches lo: queried, holds (6, 10)
                       [19.0, 10.0],   # touches hi: queried, holds (19, 10)
                       [5.7, 15.0],    # reach 0.5: inside by 0.2 (holds a point: not queried)
                       [30.0, 30.0],   # outside, empty
                       [30.0, 30.0]])  # the same with a ghost vertex
    r2 = np.array([1.0, 1.0, 1.0, 1.0, 0.25, 1.0, 1.0])
    simp = np.array([[0, 1, 2], [0, 1, 3], [0, 1, 2], [0, 1, 2], [0, 1, 2], [0, 1, 2], [3, 1, 2]])
    keep = model_simplices(simp, centre, r2, tree, None, np.array([5.0, 5.0]),
                           np.array([20.0, 20.0]), 3)
    assert keep.tolist() == [True, False, False, False, True, True, False]


def test_model_simplices_tolerance():
    """A point inside a sphere by more than rel (|R^2| + w_max + length^2) empties it."""
    inner = 4.0 - 6.5e-9  # R^2 = 4: inside by 6.5e-9, between 1e-9 (4 + 1) and 1e-9 (4 + 4)
    tree = cKDTree([[9.0 + np.sqrt(inner), 9.0]])
    far = np.array([100.0, 100.0])  # the region holds no sphere
    args = (np.array([[0, 1, 2]]), np.array([[9.0, 9.0]]), np.array([4.0]), tree, None, far, far, 3)
    assert model_simplices(*args).tolist() == [False]
    assert model_simplices(*args, length=2.0).tolist() == [True]
    assert model_simplices(*args, rel=2e-9).tolist() == [True]


def test_model_simplices_boundary_and_weighted_tolerance():
    far = np.array([100.0, 100.0])  # the region holds no sphere
    simp, centre, r2 = np.array([[0, 1, 2]]), np.array([[9.0, 9.0]]), np.array([4.0])
    # with rel = 0 a point on the sphere leaves it empty (power exactly R^2)
    on = cKDTree([[11.0, 9.0], [20.0, 20.0]])
    assert model_simplices(simp, centre, r2, on, None, far, far, 3, rel=0.0).tolist() == [True]
    w = np.array([5.0, 0.0])  # |x - c|^2 - w = 9 - 5 = 4 at (12, 9)
    on = cKDTree([[12.0, 9.0], [20.0, 20.0]])
    assert model_simplices(simp, centre, r2, on, w, far, far, 3, rel=0.0).tolist() == [True]
    # the tolerance grows with w_max: a point inside by 5e-9 is roundoff when w_max = 4
    # (1e-9 (4 + 4 + 1)), not when w_max = 0 (1e-9 (4 + 0 + 1))
    inner = 4.0 - 5e-9
    tree = cKDTree([[9.0 + np.sqrt(inner), 9.0], [19.0, 9.0]])
    for heavy, empty in ((4.0, True), (0.0, False)):
        got = model_simplices(simp, centre, r2, tree, np.array([0.0, heavy]), far, far, 3)
        assert got.tolist() == [empty]


def test_power_check_beyond_the_nearest_sixteen_at_short_range():
    """16 + 1 points at distance 1.5 (power 2.25 >= R^2 = 1.8) and a point of weight w at
    distance 1.6, beyond them: inside when 2.56 - w < 1.8. The 16th nearest point bounds
    the power of the rest from below by 1.5^2 - w_max (not 2 * 1.5 - w_max)."""
    ang = np.linspace(0.0, 2.0 * np.pi, 17, endpoint=False)
    ring = np.column_stack([1.5 * np.cos(ang), 1.5 * np.sin(ang)])
    pts = np.vstack([ring, [[0.0, 1.6]]])
    far = np.array([100.0, 100.0])
    for w_far, empty in ((1.0, False), (0.5, True)):
        got = model_simplices(np.zeros((1, 3), int), np.zeros((1, 2)), np.array([1.8]),
                              cKDTree(pts), np.r_[np.zeros(17), w_far], far, far, 1)
        assert got.tolist() == [empty]


def test_contacts_are_told_apart_by_their_pair_keys():
    """Grains on a line, in the order 0 4 1 3 2 5: C is the consecutive pairs; the contacts
    (0, 2) and (1, 2) are missing from it, while (1, 4) and (0, 4), whose keys lo n -+ hi
    would equal theirs under a sign slip, are in it."""
    x = np.zeros((6, 2)) + 1.0
    x[[0, 4, 1, 3, 2, 5], 0] = [0.0, 2.0, 4.0, 6.0, 8.0, 10.0]
    pk = gn.Packing(x, 1.0, floor=None)
    K = gn.Contacts(6, [[0, 2], [1, 2]], packing=pk)
    C = gn.navigation_map(pk, contacts=K, method="delaunay", max_gap=np.inf)
    got = dict(zip(map(tuple, C.pairs.tolist()), C.attrs["gap"].tolist()))
    assert sorted(got) == [(0, 2), (0, 4), (1, 2), (1, 3), (1, 4), (2, 3), (2, 5)]
    assert got[(0, 2)] == pytest.approx(6.0) and got[(1, 2)] == pytest.approx(2.0)
    assert got[(0, 4)] == pytest.approx(0.0, abs=1e-12)


def test_power_check_beyond_the_nearest_sixteen_across_the_period():
    """The same ring (scaled by 1/20) at the edge of a period of 0.5: the heavy point lies
    across the periodic boundary (stored at x = 0.47, 0.03 to the left of the centre)."""
    ang = np.linspace(0.0, 2.0 * np.pi, 17, endpoint=False)
    c = np.array([0.0, 0.25])
    ring = c + np.column_stack([0.075 * np.cos(ang), 0.075 * np.sin(ang)])
    heavy = c + [-0.03, np.sqrt(0.08**2 - 0.03**2)]  # distance 0.08
    tree = model_points(np.vstack([ring, [heavy]]), np.array([0.5]))
    far = np.array([100.0, 100.0])
    for w_far, empty in ((1.0 / 400, False), (0.5 / 400, True)):
        got = model_simplices(np.zeros((1, 3), int), c[None], np.array([1.8 / 400]), tree,
                              np.r_[np.zeros(17), w_far], far, far, 1, length=0.05)
        assert got.tolist() == [empty]


def test_power_check_beyond_the_nearest_sixteen_on_the_sphere():
    """Ring at 1.25 (power 1.5625), a point of weight w at distance 1.5: power 2.25 - w on the
    sphere R^2 = 1.5 for w = 0.75 (exact), inside by 1e-9 (roundoff) for w = 0.75 + 1e-9."""
    ang = np.linspace(0.0, 2.0 * np.pi, 17, endpoint=False)
    pts = np.vstack([np.column_stack([1.25 * np.cos(ang), 1.25 * np.sin(ang)]), [[0.0, 1.5]]])
    far = np.array([100.0, 100.0])
    for w_far, rel in ((0.75, 0.0), (0.75 + 1e-9, 1e-9)):
        got = model_simplices(np.zeros((1, 3), int), np.zeros((1, 2)), np.array([1.5]),
                              cKDTree(pts), np.r_[np.zeros(17), w_far], far, far, 1, rel=rel)
        assert got.tolist() == [True]


# -- the floor's mirror images ------------------------------------------------------------------
def test_floor_mirror_reflects_the_rows_near_a_raised_floor():
    from granet.network._nav_images import _jitter

    x = np.array([[0.0, 1.6], [1.0, 3.5], [2.0, 3.6], [3.0, 9.0], [4.0, 1.5]])
    owner = np.array([0, 1, 2, 3, 0])  # row 4: an image of grain 0
    got, own = floor_mirror(x, owner, 4, 1.5, 2.0)  # floor at 1.5: rows below 3.5 are mirrored
    assert got[:5].tolist() == x.tolist()
    assert got[5:].tolist() == [[0.0, 1.4], [4.0, 1.5]]  # row 1 is exactly 2.0 above: not mirrored
    assert own.tolist() == [0, 1, 2, 3, 0, 4, 4]  # mirrors are virtual grains n + owner
    # with a shift, the mirrors move horizontally by shift * jitter(owner): the same for a grain
    # and its image, within [-shift, shift)
    got, _ = floor_mirror(x, owner, 4, 1.5, 2.0, shift=0.01)
    np.testing.assert_allclose(got[5:, 1], [1.4, 1.5], rtol=0, atol=1e-15)
    dx = got[5:, 0] - x[[0, 4], 0]
    assert dx[0] == pytest.approx(dx[1], abs=1e-15) and 0.0 < abs(dx[0]) < 0.01
    np.testing.assert_allclose(dx[0], 0.01 * _jitter(np.array([0]), 1)[0, 0], rtol=1e-12)


def test_jitter_is_spread_over_minus_one_to_one_by_owner():
    from granet.network._nav_images import _jitter

    j = _jitter(np.arange(4000), 2)
    assert j.shape == (4000, 2) and j.min() >= -1.0 and j.max() < 1.0
    assert np.unique(j).size == j.size  # no two owners or axes alike
    assert abs(j.mean()) < 0.03 and abs(j.std() - 1 / np.sqrt(3)) < 0.02  # uniform-like
    assert abs(np.corrcoef(j[:, 0], j[:, 1])[0, 1]) < 0.05
    assert _jitter(np.array([7, 3, 7]), 2)[0].tolist() == _jitter(np.array([7]), 2)[0].tolist()


# -- periodic images in a band -------------------------------------------------------------------
def _images_brute(x, box, margin, one_sided):
    """Every shift by whole periods (several per axis), kept when inside the band on each axis."""
    import itertools

    per = [a for a, L in enumerate(box) if np.isfinite(L)]
    out = set()
    for i, p in enumerate(x):
        ranges = [range(0 if one_sided else -12, 13) for _ in per]
        for s in itertools.product(*ranges):
            q = p.copy()
            for a, k in zip(per, s):
                q[a] += k * box[a]
            if all(-margin <= q[a] < box[a] + margin for a in per):
                out.add((i, *np.round(q, 9).tolist()))
    return out


@pytest.mark.parametrize("box, margin", [([5.0], 1.5), ([0.8], 2.0), ([np.inf, 4.0], 1.0),
                                         ([3.0, 2.5], 0.7), ([0.6, np.inf], 1.3)])
@pytest.mark.parametrize("one_sided", [False, True])
def test_periodic_images_are_every_shift_inside_the_band(box, margin, one_sided):
    from granet.network._nav_images import periodic_images

    g = np.random.default_rng(len(box))
    box = np.array(box)
    dim = len(box) + 1
    x = g.uniform(0, 1, (12, dim)) * np.r_[np.where(np.isfinite(box), box, 7.0), 3.0]
    pts, own = periodic_images(x, box, margin, one_sided=one_sided)
    assert pts[:12].tolist() == x.tolist() and own[:12].tolist() == list(range(12))
    got = {(int(o), *np.round(p, 9).tolist()) for o, p in zip(own, pts)}
    assert len(got) == len(own)  # no row twice
    assert got == _images_brute(x, box, margin, one_sided)
    if not one_sided:  # the default is the two-sided band
        d_pts, d_own = periodic_images(x, box, margin)
        assert d_pts.tolist() == pts.tolist() and d_own.tolist() == own.tolist()


def test_periodic_images_of_one_point_and_of_none():
    from granet.network._nav_images import periodic_images

    pts, own = periodic_images(np.array([[0.5, 1.0]]), np.array([2.0]), 1.0)
    assert sorted(pts[:, 0].tolist()) == [0.5, 2.5] and own.tolist() == [0, 0]
    # the band is [-margin, L + margin): an image exactly at -margin is in, at L + margin out
    pts, _ = periodic_images(np.array([[0.5, 1.0], [1.5, 1.0]]), np.array([2.0]), 1.5)
    assert sorted(pts[:, 0].tolist()) == [-1.5, -0.5, 0.5, 1.5, 2.5]
    pts, own = periodic_images(np.zeros((0, 2)), np.array([2.0]), 1.0)
    assert pts.shape == (0, 2) and own.size == 0
    pts, own = periodic_images(np.array([[0.5, 1.0]]), None, 1.0)
    assert pts.tolist() == [[0.5, 1.0]] and own.tolist() == [0]


def test_one_sided_band_holds_the_rows_of_zero_to_period_plus_margin():
    """point_keys on a periodic packing without faces triangulates the one-sided band: its rows
    are exactly the periodic points in [0, L + m) along the periodic axis (brute force over
    the shifts -1, 0, 1), each owned by its grain; the two-sided band adds [-m, 0)."""
    from granet.network._nav_points import point_keys

    g = np.random.default_rng(4)
    L, m = 10.0, 2.5
    pk = gn.Packing(np.column_stack([g.uniform(0, L, 30), g.uniform(0.3, 6.0, 30)]), 0.3, box=[L])
    x0 = pk.centres
    for one_sided, lo in ((True, 0.0), (False, -m)):
        x, owner = band(pk, m, None, 0.0, one_sided)
        want = sorted((round(a + s * L, 12), round(b, 12), i) for s in (-1, 0, 1)
                      for i, (a, b) in enumerate(x0) if lo <= a + s * L < L + m)
        got = sorted((round(a, 12), round(b, 12), int(o)) for (a, b), o in zip(x, owner))
        assert got == want
    keys, tri, scale, x, owner = point_keys(pk, "delaunay", 0.6, m, None, 1e-5, False, True, 1)
    assert x[:, 0].min() >= 0.0 and len(x) == len([w for w in want if w[0] >= 0.0])


def test_point_keys_certify_against_the_model_with_its_floor_mirrors(monkeypatch):
    """The periodic model that certifies the band's spheres holds the grains and, with a floor,
    their mirrors across it (those within the margin: heights 2 base - z), as the band does."""
    from granet.network import _nav_points

    seen = []
    inner = _nav_points._model_check
    monkeypatch.setattr(_nav_points, "_model_check", lambda *a: seen.append(inner(*a)) or seen[-1])
    g = np.random.default_rng(6)
    L, m, base = 10.0, 2.5, 0.0
    z = np.r_[g.uniform(0.3, 2.0, 10), g.uniform(3.0, 6.0, 20)]  # 10 within m of the floor
    pk = gn.Packing(np.column_stack([g.uniform(0, L, 30), z]), 0.3, box=[L])
    _nav_points.point_keys(pk, "delaunay", 0.6, m, base, 0.0, False, True, 1)
    tree = seen[0][0]
    heights = np.sort(tree.data[:, 1])
    np.testing.assert_allclose(heights, np.sort(np.r_[z, 2.0 * base - z[:10]]), rtol=0, atol=1e-12)


@pytest.mark.parametrize("method", ["delaunay", "radical"])
def test_two_sided_band_certifies_with_the_power_weights_and_length(method, monkeypatch):
    """Face measures take the two-sided band, whose spheres are certified against the model with
    the weights of the method (the squared radii for radical, none for Delaunay) and the
    largest radius as the length of its tolerance."""
    from granet.network import _nav_points

    seen = []
    inner = _nav_points.model_simplices
    monkeypatch.setattr(_nav_points, "model_simplices",
                        lambda *a, **k: seen.append((a, k)) or inner(*a, **k))
    g = np.random.default_rng(7)
    r = g.uniform(0.2, 0.5, 30)
    pk = gn.Packing(np.column_stack([g.uniform(0, 10.0, 30), g.uniform(0.5, 6.0, 30)]), r, box=[10.0])
    gn.navigation_map(pk, method=method, faces=True)
    (args, kw), = seen
    weight, tree = args[4], args[3]
    assert kw["length"] == r.max()
    if method == "delaunay":
        assert weight is None
    else:  # the model's points are the grains, then their floor mirrors (owner order)
        own = cKDTree(pk.centres).query(tree.data[:30])[1]
        np.testing.assert_allclose(weight[:30], r[own] ** 2, rtol=1e-15)


def test_point_tessellations_do_not_depend_on_where_the_packing_lies():
    """The same 80 grains moved by 10^4 and 10^7 along x (far from the origin, as in a large
    simulation's coordinates): the same Delaunay and radical pairs (the triangulation is made on
    the points centred on their centroid, per axis)."""
    from builders import random_packing

    pk = random_packing(80, dim=2, seed=3, rmin=0.3, rmax=0.6)
    ref = [gn.navigation_map(gn.Packing(pk.centres, pk.radii, floor=None), method=m,
                             max_gap=np.inf).pairs.tolist() for m in ("delaunay", "radical")]
    for off in (1e4, 1e7):
        q = gn.Packing(pk.centres + [off, 0.0], pk.radii, floor=None)
        got = [gn.navigation_map(q, method=m, max_gap=np.inf).pairs.tolist() for m in ("delaunay", "radical")]
        assert got == ref
