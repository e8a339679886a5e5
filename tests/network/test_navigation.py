"""The navigation map C: set Voronoi, Delaunay and radical neighbours (issue 4).

Every expected answer comes from an independent source: scipy's Voronoi of
the centres, closed-form geometry, or a brute-force assignment of the points
of a fine grid to the nearest grain surface (or power distance).
"""

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy.spatial import Voronoi, cKDTree

import granet as gn
from builders import ridge_area
from granet.network._setvoronoi import bisector_crossing, surface_samples


# -- packings ---------------------------------------------------------------
def polydisperse(n, dim, seed, radii=(0.5, 1.0)):
    """A deposition packing (gn.generate.deposition) or, if that does not exist, a jittered lattice."""
    dep = getattr(getattr(gn, "generate", None), "deposition", None)
    if dep is not None:
        pk, _ = dep(n, dim=dim, radii=radii, seed=seed)
        return pk
    g = np.random.default_rng(seed)
    m = int(np.ceil(n ** (1 / dim)))
    grid = np.stack(np.meshgrid(*[np.arange(m)] * dim, indexing="ij"), -1).reshape(-1, dim)[:n]
    x = 2.0 * radii[1] * grid + g.uniform(-0.3, 0.3, (n, dim)) * (radii[1] - radii[0])
    r = g.uniform(*radii, n) * 0.999
    return gn.Packing(x, r)


def jittered_triangular(nx, ny, seed, jitter=0.05):
    g = np.random.default_rng(seed)
    i, j = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    x = np.column_stack([(2.0 * i + j % 2).ravel(), (np.sqrt(3) * j).ravel()])
    return x + g.normal(0, jitter, x.shape)


def pair_set(pairs):
    return set(map(tuple, np.asarray(pairs).tolist()))


def grid_pairs(centres, radii, h, lo, hi, power=False, above=None):
    """Brute force: label grid points by the nearest surface (or power distance).

    Returns the pairs of labels of face-adjacent grid points, and the labels
    touching the grid border (their cells are cut by the grid).
    """
    axes = [np.arange(a, b + h / 2, h) for a, b in zip(lo, hi)]
    mesh = np.stack(np.meshgrid(*axes, indexing="ij"), -1)
    shape = mesh.shape[:-1]
    pts = mesh.reshape(-1, len(lo))
    # shortlist the k nearest centres; exact because the nearest surface (power)
    # grain is never farther than the first centre plus the spread of radii
    k = min(len(radii), 16)
    dist, idx = cKDTree(centres).query(pts, k=k)
    dist, idx = dist.reshape(len(pts), k), idx.reshape(len(pts), k)
    f = dist**2 - radii[idx] ** 2 if power else dist - radii[idx]
    if k < len(radii):
        far = dist[:, -1] ** 2 - radii.max() ** 2 if power else dist[:, -1] - radii.max()
        assert (far >= f.min(axis=1)).all(), "grid brute force: shortlist too short"
    lab = idx[np.arange(len(pts)), f.argmin(axis=1)]
    if above is not None:  # points below the floor belong to nobody
        lab[pts[:, -1] < above] = -1
    lab = lab.reshape(shape)
    out = set()
    for ax in range(lab.ndim):
        a = np.moveaxis(lab, ax, 0)
        u, v = a[:-1].ravel(), a[1:].ravel()
        k = (u != v) & (u >= 0) & (v >= 0)
        out |= pair_set(np.column_stack([np.minimum(u[k], v[k]), np.maximum(u[k], v[k])]))
    border = set()
    for ax in range(lab.ndim):
        a = np.moveaxis(lab, ax, 0)
        border |= set(np.unique(a[0]).tolist()) | set(np.unique(a[-1]).tolist())
    return out, border


def voronoi_ridges(x):
    v = Voronoi(x)
    return pair_set(np.sort(v.ridge_points, axis=1)), v


# -- equal radii: set == delaunay == Voronoi of the centres ---------------------
@pytest.mark.parametrize("dim", [2, 3])
def test_equal_radii_set_equals_delaunay_equals_voronoi(dim):
    g = np.random.default_rng(7)
    if dim == 2:
        x = jittered_triangular(14, 12, seed=1)
    else:
        x = np.stack(np.meshgrid(*[np.arange(7)] * 3, indexing="ij"), -1).reshape(-1, 3) * 2.0
        x = x + g.uniform(-0.3, 0.3, x.shape)
    pk = gn.Packing(x, 0.8)
    ridges, _ = voronoi_ridges(x)
    c_set = pair_set(gn.navigation_map(pk, method="set", max_gap=np.inf).pairs)
    c_del = pair_set(gn.navigation_map(pk, method="delaunay", max_gap=np.inf).pairs)
    assert c_set == c_del
    lo, hi = x.min(0) + 2.5, x.max(0) - 2.5
    interior = set(np.flatnonzero(((x > lo) & (x < hi)).all(axis=1)).tolist())
    assert len(interior) >= 27
    sel = lambda s: {p for p in s if p[0] in interior or p[1] in interior}  # noqa: E731
    assert sel(c_set) == sel(ridges)
    if dim == 2:  # in 2D even the convex-hull pairs agree
        assert c_set == ridges
    # with the default outer-boundary treatment, interior grains keep all their
    # ridges, whatever their gap, and "set" removes exactly the pairs "delaunay" does
    far = {p for p in sel(ridges) if np.linalg.norm(x[p[0]] - x[p[1]]) - 1.6 > 1.6}
    assert far if dim == 3 else True  # 3D: cube diagonals, gap 1.86 > 1.6
    c_set = pair_set(gn.navigation_map(pk).pairs)
    assert sel(c_set) == sel(ridges)
    assert c_set == pair_set(gn.navigation_map(pk, method="delaunay").pairs) != c_del


def test_equal_radii_square_lattice_set_is_delaunay():
    # exactly cocircular centres: the diagonal is arbitrary, but "set" makes the same choice
    x = np.stack(np.meshgrid(np.arange(8.0), np.arange(8.0), indexing="ij"), -1).reshape(-1, 2) * 2
    pk = gn.Packing(x, 1.0)
    a = gn.navigation_map(pk, method="set")
    b = gn.navigation_map(pk, method="delaunay")
    np.testing.assert_array_equal(a.pairs, b.pairs)
    assert a.contains(gn.contacts(pk))  # the 112 lattice contacts


def test_radical_equals_delaunay_for_equal_radii():
    x = jittered_triangular(12, 10, seed=3)
    pk = gn.Packing(x, 1.0)
    a = gn.navigation_map(pk, method="radical", max_gap=np.inf)
    b = gn.navigation_map(pk, method="delaunay", max_gap=np.inf)
    np.testing.assert_array_equal(a.pairs, b.pairs)


# -- exactness -------------------------------------------------------------------
def test_two_disk_bisector_closed_form():
    # |x| - 1 = |x - (2, 0)| - 0.5 on the lines y = 0, 0.5, 1 (values given in issue 4)
    xs = [bisector_crossing([0, 0], 1.0, [2, 0], 0.5, [0, y], [1, 0])[0] for y in (0, 0.5, 1)]
    np.testing.assert_allclose(xs, [1.2500, 1.2814, 1.3594], atol=5e-5)
    # the radical line is x = 1.1875 everywhere: equal power distance there
    for y in (0.0, 0.5, 1.0, 3.0):
        p = np.array([1.1875, y])
        assert (p**2).sum() - 1.0 == pytest.approx(((p - [2, 0]) ** 2).sum() - 0.25)


@pytest.mark.parametrize("resolution, tol", [(1.0, 5e-2), (0.25, 4e-3), (0.05, 2e-4)])
def test_two_disk_sampled_boundary(resolution, tol):
    """The Voronoi of granet's surface samples reproduces the set-Voronoi boundary."""
    c = np.array([[0.0, 0.0], [2.0, 0.0]])
    r = np.array([1.0, 0.5])
    rmin = r.min()
    pts, row = surface_samples(c, r - rmin, resolution * rmin, np.arange(2))
    assert (row == 1).sum() == 1  # the smallest grain is its centre alone
    vor = Voronoi(pts)
    found = []
    for y0, expect in [(0.0, 1.2500), (0.5, 1.2814), (1.0, 1.3594)]:
        xs = []
        for (p, q), rv in zip(vor.ridge_points, vor.ridge_vertices):
            if row[p] == row[q] or -1 in rv:
                continue
            (x1, y1), (x2, y2) = vor.vertices[rv]
            if min(y1, y2) <= y0 <= max(y1, y2) and y1 != y2:
                xs.append(x1 + (y0 - y1) * (x2 - x1) / (y2 - y1))
        assert len(xs) == 1
        found.append(xs[0])
        assert xs[0] == pytest.approx(expect, abs=tol + 5e-5)
    assert not np.allclose(found, 1.1875, atol=0.05)  # not the radical line


def four_grains(h):
    """Two large grains on the x axis, two small ones above and below the midpoint."""
    return gn.Packing([[0.0, 0.0], [2.2, -h], [2.2, h], [4.4, 0.0]], [1.0, 0.2, 0.2, 1.0],
                      floor=None)


def test_set_and_radical_differ_and_each_is_right():
    # At the midpoint m = (2.2, 0): surface distances 1.2 (large) vs h - 0.2 (small);
    # power distances 3.84 vs h^2 - 0.04. For 1.4 < h < 1.97 the set Voronoi gives
    # m to the large grains (0-3 neighbours), the radical tessellation to the small
    # ones (1-2 neighbours).
    pk = four_grains(1.6)
    c_set = pair_set(gn.navigation_map(pk, method="set", max_gap=np.inf).pairs)
    c_rad = pair_set(gn.navigation_map(pk, method="radical", max_gap=np.inf).pairs)
    hull = {(0, 1), (0, 2), (1, 3), (2, 3)}
    assert c_set == hull | {(0, 3)}
    assert c_rad == hull | {(1, 2)}
    # brute force on a grid, independent of any triangulation
    lo, hi = (-1.5, -3.5), (5.9, 3.5)
    g_set, _ = grid_pairs(pk.centres, pk.radii, 0.01, lo, hi)
    g_rad, _ = grid_pairs(pk.centres, pk.radii, 0.01, lo, hi, power=True)
    assert g_set == c_set and g_rad == c_rad
    # below h = 1.4 both tessellations agree on 1-2
    low = pair_set(gn.navigation_map(four_grains(1.2), max_gap=np.inf).pairs)
    assert low == hull | {(1, 2)}


def test_certify_and_repair_flip_wrong_proposals():
    """The exact kernels reject the radical triangles of four_grains(1.6) and find the set ones."""
    from granet.network._setvoronoi_exact import cell_grid, certify, repair

    pk = four_grains(1.6)
    x, r = np.ascontiguousarray(pk.centres), np.ascontiguousarray(pk.radii)
    full = np.array([[j for j in range(4) if j != i] for i in range(4)]).ravel()
    indptr, indices = np.arange(0, 13, 3), full  # everybody adjacent to everybody
    grid = cell_grid(x, r)
    wrong = np.array([[0, 1, 2], [1, 2, 3]])
    status, v, R = certify(x, r, wrong, x[wrong].mean(axis=1), indptr, indices, 1e-12, grid)
    assert status.tolist() == [1, 1]  # the tangent circles exist, each holds a grain
    found, _ = repair(x, r, wrong, v, R, indptr, indices, 1e-12, 0.5, 10.0, 9, grid,
                      np.zeros(2, dtype=bool))
    assert set(map(tuple, np.sort(found, axis=1).tolist())) == {(0, 1, 3), (0, 2, 3)}
    right = np.array([[0, 1, 3], [0, 2, 3]])
    status, v, R = certify(x, r, right, x[right].mean(axis=1), indptr, indices, 1e-12, grid)
    assert status.tolist() == [0, 0]
    # the certified circle is tangent to its three grains (closed form, to rounding)
    d = np.linalg.norm(x[right[0]] - v[0], axis=1) - r[right[0]]
    np.testing.assert_allclose(d, R[0], rtol=1e-12)


@pytest.mark.parametrize("dim, n, h", [(2, 80, 0.02), (3, 125, 0.09)])
def test_set_voronoi_matches_brute_force_grid(dim, n, h):
    """Interior grains: granet's set Voronoi == nearest-surface grid labelling.

    Pairs that only one method finds must have a face too small for the grid.
    """
    g = np.random.default_rng(11 + dim)
    m = int(round(n ** (1 / dim)))
    base = np.stack(np.meshgrid(*[np.arange(m)] * dim, indexing="ij"), -1).reshape(-1, dim)
    x = (base * 1.9 + g.uniform(-0.35, 0.35, base.shape))[:n]
    r = g.uniform(0.3, 0.85, len(x))
    pk = gn.Packing(x, r, floor=None)
    C = gn.navigation_map(pk, method="set", max_gap=np.inf)
    # face measures come from the samples: take them from a fine sampling
    fine = gn.navigation_map(pk, method="set", max_gap=np.inf, faces=True, resolution=0.25)
    lo, hi = x.min(0) - 1.0, x.max(0) + 1.0
    ref, border = grid_pairs(x, r, h, lo, hi)
    inner = set(range(len(x))) - border
    sel = lambda s: {p for p in s if p[0] in inner and p[1] in inner}  # noqa: E731
    mine = sel(pair_set(C.pairs))
    assert sel(pair_set(fine.pairs)) == sel(pair_set(C.pairs))
    face = dict(zip(map(tuple, fine.pairs.tolist()), fine.attrs["face"]))
    small = (3 * h) ** (dim - 1)
    assert all(face[p] < small for p in mine - sel(ref)), sorted(mine - sel(ref))
    missing = sel(ref) - mine
    assert not missing, sorted(missing)
    # and they differ from the Voronoi of the centres on this polydisperse set
    assert sel(pair_set(gn.navigation_map(pk, method="delaunay", max_gap=np.inf).pairs)) != mine


def test_radical_matches_brute_force_grid():
    g = np.random.default_rng(5)
    base = np.stack(np.meshgrid(np.arange(8), np.arange(8), indexing="ij"), -1).reshape(-1, 2)
    x = base * 1.9 + g.uniform(-0.35, 0.35, base.shape)
    r = g.uniform(0.3, 0.85, len(x))
    pk = gn.Packing(x, r, floor=None)
    C = gn.navigation_map(pk, method="radical", max_gap=np.inf)
    ref, border = grid_pairs(x, r, 0.02, x.min(0) - 1, x.max(0) + 1, power=True)
    inner = set(range(len(x))) - border
    sel = lambda s: {p for p in s if p[0] in inner and p[1] in inner}  # noqa: E731
    assert sel(pair_set(C.pairs)) == sel(ref)


# -- convergence with the sampling resolution ------------------------------------
@pytest.mark.parametrize("dim, n, resolutions", [(2, 800, (2.0, 1.0, 0.5, 0.25)),
                                                 (3, 250, (1.5, 1.0, 0.6))])
def test_converged_in_resolution(dim, n, resolutions):
    pk = polydisperse(n, dim, seed=4)
    sets = [pair_set(gn.navigation_map(pk, resolution=h).pairs) for h in resolutions]
    assert (1.0 if dim == 2 else 1.5) in resolutions  # the documented default
    for s in sets[1:]:
        assert s == sets[0]
    # the set Voronoi really differs from the centres' Voronoi here
    assert pair_set(gn.navigation_map(pk, method="delaunay").pairs) != sets[0]


def test_uncertified_sampling_is_not_converged():
    """Without the exact vertex certification, coarse sampling gets pairs wrong.

    This shows the certification is doing the work the convergence test sees.
    """
    from granet.network._nav_images import floor_height, floor_mirror, periodic_images
    from granet.network._setvoronoi import set_edges

    pk = polydisperse(800, 2, seed=4)
    r = pk.radii
    x, owner = periodic_images(pk.centres, pk.box, 6.0)
    x, owner = floor_mirror(x, owner, pk.n, floor_height(pk), 6.0)
    rad = r[owner % pk.n]

    def pairs(res, exact):
        ra, rb, _ = set_edges(x, rad, owner, pk.n, res, exact=exact)
        a, b = owner[ra], owner[rb]
        k = (a < pk.n) & (b < pk.n)
        return pair_set(np.column_stack([np.minimum(a[k], b[k]), np.maximum(a[k], b[k])]))

    exact = pairs(1.0, True)
    assert pairs(0.25, True) == exact
    assert pairs(1.0, False) != exact


# -- periodic boundaries ----------------------------------------------------------
@pytest.mark.parametrize("method", ["set", "delaunay", "radical"])
def test_periodic_margin_equals_whole_copies(method):
    pk = polydisperse(400, 2, seed=9)
    if pk.box is None:
        pytest.skip("needs a periodic packing")
    L = pk.box[0]
    n = pk.n
    C = gn.navigation_map(pk, method=method)
    # independent: three whole copies side by side, open box, pairs of the middle copy
    x3 = np.vstack([pk.centres + [s * L, 0.0] for s in (-1, 0, 1)])
    pk3 = gn.Packing(x3, np.tile(pk.radii, 3), on_floor=np.tile(pk.on_floor, 3))
    C3 = gn.navigation_map(pk3, method=method)
    p = C3.pairs
    mid = ((p >= n) & (p < 2 * n)).any(axis=1)
    q = p[mid] % n
    ref = pair_set(np.column_stack([q.min(1), q.max(1)]))
    assert pair_set(C.pairs) == ref
    # minimum-image gaps, so pairs across the boundary are close
    assert C.attrs["gap"].max() <= 2 * pk.radii.mean() + 1e-12


def test_periodic_3d_has_no_seam():
    pk = polydisperse(300, 3, seed=2)
    if pk.box is None:
        pytest.skip("needs a periodic packing")
    C = gn.navigation_map(pk)
    d = pk.displacement(C.pairs[:, 0], C.pairs[:, 1])
    raw = pk.centres[C.pairs[:, 1]] - pk.centres[C.pairs[:, 0]]
    across = (np.abs(raw[:, :2]) > pk.box / 2).any(axis=1)
    assert across.sum() > 10  # neighbours found across the periodic sides
    assert np.linalg.norm(d, axis=1).max() < 4 * pk.radii.max() + 2 * pk.radii.mean()


# -- outer boundary -----------------------------------------------------------------
def test_floor_is_a_wall():
    # two large grains on the floor, a small one between them lifted 0.05 off the
    # floor and a grain on top: above the floor, grains 1 and 3 keep 0 and 2 apart;
    # the unbounded tessellation joins 0 and 2 far below the floor (from a depth of
    # about 40, where the lift of grain 1 outweighs its horizontal advantage).
    x = np.array([[0.0, 1.0], [2.0, 0.35], [4.0, 1.0], [2.0, 1.9]])
    r = np.array([1.0, 0.3, 1.0, 0.9])
    pk = gn.Packing(x, r)  # floor = lowest bottom = 0
    assert pk.on_floor.tolist() == [True, False, True, False]
    unbounded = pair_set(gn.navigation_map(pk, max_gap=np.inf).pairs)
    assert (0, 2) in unbounded
    ref, _ = grid_pairs(x, r, 0.01, (-2.0, 0.0), (6.0, 5.0), above=0.0)  # above the floor only
    assert (0, 2) not in ref
    assert pair_set(gn.navigation_map(pk, max_gap=10.0).pairs) == ref == unbounded - {(0, 2)}


def test_free_surface_hull_artefacts_dropped():
    # a floor row with two towers: the convex hull joins the tower tops across the gap
    row = [[2.0 * i, 1.0] for i in range(10)]
    towers = [[0.0, 1.0 + 2.0 * k] for k in range(1, 5)] + [[18.0, 1.0 + 2.0 * k] for k in range(1, 5)]
    x = np.array(row + towers)
    pk = gn.Packing(x, 1.0)
    unbounded = pair_set(gn.navigation_map(pk, max_gap=np.inf).pairs)
    gaps = {p: np.linalg.norm(x[p[0]] - x[p[1]]) - 2.0 for p in unbounded}
    assert max(gaps.values()) > 10.0  # far pairs along the hull exist without treatment
    C = gn.navigation_map(pk)
    kept = pair_set(C.pairs)
    # equal grains on a straight floor row have no face below the floor, so only
    # the gap rule acts here: every pair within one diameter stays, no other
    assert kept == {p for p in unbounded if gaps[p] <= 2.0 + 1e-9}
    assert len(kept) == 19  # 9 along the row, 4 + 4 up the towers, 2 tower-row diagonals
    assert C.contains(gn.contacts(pk))


# -- C contains K, attributes ---------------------------------------------------------
@pytest.mark.parametrize("method", ["set", "delaunay", "radical", "contacts"])
def test_contains_contacts(method):
    pk = polydisperse(300, 2, seed=1)
    K = gn.contacts(pk, tol=1e-6)
    far = gn.Contacts(pk.n, np.vstack([K.pairs, [[0, pk.n - 1]]]), packing=pk)  # an imported contact
    for k in (K, far):
        C = gn.navigation_map(pk, contacts=k, method=method)
        assert C.contains(k)
        assert C.attrs["gap"].shape == (C.n_pairs,)
    C = gn.navigation_map(pk, contacts=far)
    i = np.flatnonzero((C.pairs == [0, pk.n - 1]).all(axis=1))[0]
    d = pk.displacement(0, pk.n - 1)
    assert C.attrs["gap"][i] == pytest.approx(np.linalg.norm(d) - pk.radii[0] - pk.radii[-1])


def test_faces_match_scipy_voronoi():
    # 2D lengths and 3D areas of the Voronoi faces of the centres, interior pairs
    x2 = jittered_triangular(10, 10, seed=4)
    C = gn.navigation_map(gn.Packing(x2, 1.0), method="delaunay", max_gap=np.inf, faces=True)
    _, vor = voronoi_ridges(x2)
    face = dict(zip(map(tuple, C.pairs.tolist()), C.attrs["face"]))
    checked = 0
    for (p, q), rv in zip(vor.ridge_points, vor.ridge_vertices):
        if -1 in rv:
            assert face[(min(p, q), max(p, q))] == np.inf
            continue
        length = np.linalg.norm(vor.vertices[rv[0]] - vor.vertices[rv[1]])
        assert face[(min(p, q), max(p, q))] == pytest.approx(length, rel=1e-9, abs=1e-12)
        checked += 1
    assert checked > 200
    g = np.random.default_rng(2)
    x3 = g.uniform(0, 6, (150, 3))
    C = gn.navigation_map(gn.Packing(x3, 0.1), method="delaunay", max_gap=np.inf, faces=True)
    _, vor = voronoi_ridges(x3)
    face = dict(zip(map(tuple, C.pairs.tolist()), C.attrs["face"]))
    checked = 0
    for (p, q), rv in zip(vor.ridge_points, vor.ridge_vertices):
        if -1 in rv:
            continue
        area = ridge_area(vor.vertices[rv], x3[p], x3[q])
        assert face[(min(p, q), max(p, q))] == pytest.approx(area, rel=1e-7)
        checked += 1
    assert checked > 100


def test_set_faces_equal_delaunay_faces_for_equal_radii():
    x = jittered_triangular(9, 9, seed=8)
    pk = gn.Packing(x, 1.0)
    a = gn.navigation_map(pk, method="set", faces=True)
    b = gn.navigation_map(pk, method="delaunay", faces=True)
    np.testing.assert_array_equal(a.pairs, b.pairs)
    np.testing.assert_allclose(a.attrs["face"], b.attrs["face"])


# -- invariants (hypothesis) ---------------------------------------------------------
@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(3, 40), spread=st.floats(0.0, 0.6))
def test_set_invariant_under_relabelling(seed, n, spread):
    """Relabelling, translating or scaling the grains does not change the neighbours.

    The random grains sit inside a ring of frame grains, so that their cells are
    bounded (pairs of the unbounded hull come from the sampled hull, not from
    certified vertices).
    """
    g = np.random.default_rng(seed)
    side = 3.0 * np.sqrt(n)
    x = g.uniform(0, side, (n, 2))
    r = 0.5 + spread * g.random(n)
    t = np.linspace(0, 2 * np.pi, 24, endpoint=False)
    ring = side / 2 + 1.5 * side * np.column_stack([np.cos(t), np.sin(t)])
    x, r = np.vstack([x, ring]), np.concatenate([r, np.full(24, 0.5)])
    m = len(x)
    # a grain inside another has an empty cell: the relation is not defined there
    dist = np.linalg.norm(x[:, None] - x[None], axis=-1) + np.eye(m) * 1e9
    assume(not (dist + r[:, None] <= r[None, :] + 1e-9).any())

    def inner(C, perm=None):
        p = C.pairs if perm is None else perm[C.pairs]
        p = np.column_stack([p.min(1), p.max(1)])
        return pair_set(p[(p < n).any(axis=1)])

    C = gn.navigation_map(gn.Packing(x, r, floor=None), max_gap=np.inf)
    perm = g.permutation(m)
    C2 = gn.navigation_map(gn.Packing(x[perm], r[perm], floor=None), max_gap=np.inf)
    assert inner(C2, perm) == inner(C)
    C3 = gn.navigation_map(gn.Packing(2.5 * x + 100.0, 2.5 * r, floor=None), max_gap=np.inf)
    assert inner(C3) == inner(C)
    if spread == 0.0:
        D = gn.navigation_map(gn.Packing(x, r, floor=None), method="delaunay", max_gap=np.inf)
        assert inner(D) == inner(C)


# -- small and degenerate inputs, errors -----------------------------------------------
def test_small_and_degenerate_inputs():
    assert gn.navigation_map(gn.Packing([[0.0, 0.0]], 1.0)).n_pairs == 0
    two = gn.Packing([[0.0, 1.0], [2.0, 1.0]], [1.0, 0.5])
    for m in ("set", "delaunay", "radical"):
        assert gn.navigation_map(two, method=m).pairs.tolist() == [[0, 1]]
    line = gn.Packing([[2.0 * i, 1.0] for i in range(6)], 1.0)  # collinear centres
    for m in ("set", "delaunay", "radical"):
        assert gn.navigation_map(line, method=m, max_gap=np.inf).pairs.tolist() == [
            [i, i + 1] for i in range(5)]


def test_errors():
    pk = polydisperse(20, 2, seed=0)
    with pytest.raises(gn.InputError, match="unknown navigation-map method"):
        gn.navigation_map(pk, method="voronoi")
    with pytest.raises(gn.InputError, match="resolution"):
        gn.navigation_map(pk, resolution=0)
    with pytest.raises(gn.InputError, match="max_gap"):
        gn.navigation_map(pk, max_gap=-1.0)
    with pytest.raises(gn.InputError, match="workers must be >= 1"):
        gn.navigation_map(pk, workers=0)
    with pytest.raises(gn.InputError, match="workers must be a whole number"):
        gn.navigation_map(pk, workers="two")
    with pytest.raises(gn.InputError, match="needs the contacts"):
        gn.navigation_map(pk, method="contacts")
    K = gn.contacts(gn.Packing([[0.0, 1.0], [2.0, 1.0]], 1.0))
    with pytest.raises(gn.InputError, match="contacts are on 2 grains"):
        gn.navigation_map(pk, contacts=K)


def test_progress_bar_names_the_stages(capfd):
    pk = polydisperse(300, 2, seed=1)
    quiet = gn.navigation_map(pk, progress=False)
    assert "navigation map" not in capfd.readouterr().err
    loud = gn.navigation_map(pk, progress=True)
    err = capfd.readouterr().err
    assert "navigation map" in err and "certifying vertices" in err
    assert loud.pairs.tolist() == quiet.pairs.tolist()


# -- outer boundary confined to the boundary (issue 17) ---------------------------------
def holed(dim, seed=3):
    """A jittered lattice of unequal grains with a big hole in its middle (and its centre)."""
    g = np.random.default_rng(seed)
    m = (26, 16) if dim == 2 else (9, 9, 9)
    x = np.stack(np.meshgrid(*[np.arange(k) for k in m], indexing="ij"), -1).reshape(-1, dim) * 2.0
    x = x + g.uniform(-0.2, 0.2, x.shape) + 1.0
    centre = x.mean(axis=0)
    x = x[np.linalg.norm(x - centre, axis=1) > (4.5 if dim == 2 else 3.6)]
    return gn.Packing(x, g.uniform(0.5, 0.95, len(x))), centre


@pytest.mark.parametrize("dim", [2, 3])
def test_interior_faces_kept_whatever_their_gap(dim):
    pk, centre = holed(dim)
    x, r = pk.centres, pk.radii
    near = set(np.flatnonzero(np.linalg.norm(x - centre, axis=1) < 7.0).tolist())
    sel = lambda s: {p for p in s if p[0] in near and p[1] in near}  # noqa: E731
    gap = lambda p: np.linalg.norm(x[p[0]] - x[p[1]]) - r[p[0]] - r[p[1]]  # noqa: E731
    # the whole Delaunay of the centres (scipy), independent of granet
    ridges = sel(voronoi_ridges(x)[0])
    assert max(gap(p) for p in ridges) > 2.0 * r.mean() + 2.0  # faces across the hole
    assert sel(pair_set(gn.navigation_map(pk, method="delaunay").pairs)) == ridges
    # the power diagram: brute force on a grid (2D), granet's unbounded one (3D)
    rad = sel(pair_set(gn.navigation_map(pk, method="radical").pairs))
    if dim == 2:
        ref, _ = grid_pairs(x, r, 0.02, centre - 8.0, centre + 8.0, power=True)
        assert rad == sel(ref)
    else:
        assert rad == sel(pair_set(gn.navigation_map(pk, method="radical", max_gap=np.inf).pairs))
    assert max(gap(p) for p in rad) > 2.0 * r.mean() + 2.0


@pytest.mark.parametrize("method", ["delaunay", "radical", "set"])
def test_boundary_far_pairs_still_removed(method):
    """Far pairs of the unbounded hull go (free surface, open sides), the hole's stay."""
    pk, centre = holed(2)
    x, r = pk.centres, pk.radii
    limit = 2.0 * r.mean()
    unbounded = pair_set(gn.navigation_map(pk, method=method, max_gap=np.inf).pairs)
    kept = pair_set(gn.navigation_map(pk, method=method).pairs)
    gap = {p: np.linalg.norm(x[p[0]] - x[p[1]]) - r[p[0]] - r[p[1]] for p in unbounded}
    hole = {p for p in unbounded if gap[p] > limit
            and np.linalg.norm(x[list(p)].mean(axis=0) - centre) < 6.0}
    assert hole and hole <= kept
    assert kept <= unbounded
    removed = unbounded - kept
    assert all(gap[p] > limit for p in removed)  # only far pairs go
    # ... and only along the outer boundary: both grains on the outer ring of the
    # lattice (its first or last column or row), none inside
    lo, hi = x.min(axis=0) + 0.5, x.max(axis=0) - 0.5
    ring = set(np.flatnonzero(((x < lo) | (x > hi)).any(axis=1)).tolist())
    assert len(removed) > 10 and all(p[0] in ring and p[1] in ring for p in removed)
    assert any(min(x[p[0], 1], x[p[1], 1]) > hi[1] for p in removed)  # some along the top
