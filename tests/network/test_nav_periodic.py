"""Periodic point tessellations: one-sided bands, slabs and certification against the model.

The reference is always independent of the band machinery: whole copies of
the packing laid side by side in an open box (no periodic images, no
certification), pairs of the middle copy.
"""

import numpy as np
import pytest
from builders import random_packing, slabbed_equals_single
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import Delaunay, cKDTree

import granet as gn
from granet.network import _nav_slabs
from granet.network._nav_images import periodic_images
from granet.network._nav_tess import regular_simplices, delaunay_simplices
from granet.network._nav_verify import model_points, model_simplices


def pair_set(pairs):
    return set(map(tuple, np.asarray(pairs).tolist()))


def whole_copies_pairs(pk, method):
    """Pairs of the middle copy among 3 (2D) or 3 x 3 (3D) copies in an open box."""
    n, L = pk.n, pk.box
    grid = np.stack(np.meshgrid(*[[-1, 0, 1]] * (pk.dim - 1), indexing="ij"), -1)
    shifts = grid.reshape(-1, pk.dim - 1)
    mid = int(np.flatnonzero((shifts == 0).all(axis=1))[0])
    x = np.vstack([pk.centres + np.r_[s * L, 0.0] for s in shifts])
    big = gn.Packing(x, np.tile(pk.radii, len(shifts)), on_floor=np.tile(pk.on_floor, len(shifts)))
    p = gn.navigation_map(big, method=method).pairs
    q = p[((p >= mid * n) & (p < (mid + 1) * n)).any(axis=1)] % n
    q = q[q[:, 0] != q[:, 1]]  # a grain next to its own image (narrow box) is no pair
    return pair_set(np.column_stack([q.min(axis=1), q.max(axis=1)]))


def deposition(n, dim, seed):
    pk, _ = gn.generate.deposition(n, dim=dim, radii=(0.5, 1.0), seed=seed, progress=False)
    return pk


@pytest.mark.parametrize("dim, n", [(2, 500), (3, 350)])
@pytest.mark.parametrize("method", ["delaunay", "radical"])
@pytest.mark.parametrize("slab_rows", [100, 40_000])
def test_periodic_equals_whole_copies(dim, n, method, slab_rows, monkeypatch):
    monkeypatch.setattr(_nav_slabs, "SLAB_ROWS", slab_rows)  # 100: several slabs
    monkeypatch.setattr(_nav_slabs, "COMPILED_SLAB_ROWS", slab_rows)  # 3D
    pk = deposition(n, dim, seed=5)
    ref = whole_copies_pairs(pk, method)
    assert pair_set(gn.navigation_map(pk, method=method).pairs) == ref
    # the two-sided band behind face measures (nan for radical) agrees
    assert pair_set(gn.navigation_map(pk, method=method, faces=True).pairs) == ref


def test_slabs_are_used_and_threads_do_not_change_the_result(monkeypatch):
    pk = deposition(600, 2, seed=1)
    sizes = []
    inner = _nav_slabs._slab_keys
    monkeypatch.setattr(_nav_slabs, "SLAB_ROWS", 150)
    monkeypatch.setattr(_nav_slabs, "_slab_keys", lambda *a: sizes.append(len(a[0])) or inner(*a))
    many = gn.navigation_map(pk, method="delaunay")
    assert len(sizes) >= 3
    monkeypatch.setattr(_nav_slabs, "SLAB_ROWS", 10**9)
    one = gn.navigation_map(pk, method="delaunay")
    assert many.pairs.tolist() == one.pairs.tolist()


def test_one_sided_band_without_certification_is_wrong():
    """The certification is what makes half a band enough."""
    pk = deposition(500, 2, seed=3)
    n, L = pk.n, float(pk.box[0])
    margin = 3.0 * pk.radii.max() + 2.0 * pk.radii.mean()
    x, owner = periodic_images(pk.centres, pk.box, margin, one_sided=True)
    keys = _nav_slabs.slab_pair_keys(x, np.zeros(len(x)), pk.radii[owner], owner, n,
                                     limit=2.0 * pk.radii.mean())[0]  # unchecked, near
    unchecked = pair_set(np.column_stack([keys // n, keys % n]))
    ref = whole_copies_pairs(pk, "delaunay")
    # without a floor mirror the bottom differs too; compare grains away from it
    high = set(np.flatnonzero(pk.centres[:, 1] > 5.0).tolist())
    spurious = {p for p in unchecked - ref if p[0] in high and p[1] in high}
    assert spurious  # spurious pairs along the open side x = 0 of the band
    assert all(min(pk.centres[p[0], 0], pk.centres[p[1], 0]) < margin for p in spurious)


@pytest.mark.parametrize("dim", [2, 3])
def test_facet_spheres_are_the_circumspheres(dim):
    g = np.random.default_rng(dim)
    x = g.random((200, dim)) * 10
    simp, (c, r2) = regular_simplices(x, np.zeros(len(x)), spheres=True)
    tri = Delaunay(x)
    assert pair_set(np.sort(simp, axis=1)) == pair_set(np.sort(tri.simplices, axis=1))
    # independent circumcentres: |v - c|^2 equal for all vertices (linear solve)
    v = x[simp]
    A = 2.0 * (v[:, 1:] - v[:, :1])
    b = (v[:, 1:] ** 2).sum(-1) - (v[:, :1] ** 2).sum(-1)
    cc = np.linalg.solve(A, b[..., None])[..., 0]
    assert np.allclose(c, cc, atol=1e-9)
    assert np.allclose(r2, ((v[:, 0] - cc) ** 2).sum(-1), rtol=1e-9)
    # the Delaunay object gives the same spheres
    tri2, _, (c2, r22) = delaunay_simplices(x, full=True, spheres=True)
    order = {tuple(s): k for k, s in enumerate(np.sort(simp, axis=1).tolist())}
    k = [order[tuple(s)] for s in np.sort(tri2.simplices, axis=1).tolist()]
    assert np.allclose(c2, c[k], atol=1e-9) and np.allclose(r22, r2[k], rtol=1e-9)


def test_power_spheres_are_orthogonal_and_empty():
    g = np.random.default_rng(7)
    x = g.random((300, 3)) * 10
    w = g.uniform(0.2, 1.0, len(x)) ** 2
    simp, (c, r2) = regular_simplices(x, np.sqrt(w), spheres=True)
    pw = ((x[simp] - c[:, None]) ** 2).sum(-1) - w[simp]
    assert np.allclose(pw, r2[:, None], atol=1e-9)
    d, j = cKDTree(x).query(c, k=40)
    assert ((d**2 - w[j]) >= r2[:, None] - 1e-9).all()


def test_power_check_finds_a_heavy_point_beyond_the_nearest_sixteen():
    """A far point with a large weight can lie inside a power sphere."""
    ang = np.linspace(0, 2 * np.pi, 17, endpoint=False)
    ring = np.column_stack([2 * np.cos(ang) + 5, 2 * np.sin(ang) + 5, np.full(17, 5.0)])
    for w_far, inside in ((2.5, True), (2.0, False)):
        pts = np.vstack([ring, [[5.0, 7.5, 5.0]]])
        w = np.r_[np.zeros(17), w_far]
        tree = cKDTree(pts)
        keep = model_simplices(np.zeros((1, 4), int), np.array([[5.0, 5.0, 5.0]]),
                               np.array([3.9]), tree, w, np.full(3, np.inf), np.full(3, -np.inf),
                               1, length=1.0)
        assert keep[0] == (not inside)  # power 6.25 - 2.5 = 3.75 < 3.9; 4.25 is not


def test_model_points_wrap_into_the_cell():
    tree = model_points(np.array([[-1e-20, 1.0], [10.5, 2.0]]), np.array([10.0]))
    assert (tree.data[:, 0] >= 0).all() and (tree.data[:, 0] < 10).all()
    assert np.isclose(tree.query([[9.99, 1.0]])[0], 0.01)


def test_periodic_degenerate_row_falls_back():
    """Collinear centres need qhull's ghost points: the two-sided band takes over."""
    pk = gn.Packing([[2.0 * i + 1.0, 1.0] for i in range(6)], 1.0, box=[12.0])
    C = gn.navigation_map(pk, method="delaunay")
    assert pair_set(C.pairs) == {(i, i + 1) for i in range(5)} | {(0, 5)}


def test_periodic_degenerate_row_without_mirrors_falls_back_to_one_triangulation():
    """No max_gap: no floor mirrors, so the two-sided band is collinear too; the retry
    triangulates it whole (with ghosts) instead of declining again: the ring of neighbours."""
    pk = gn.Packing([[2.0 * i + 1.0, 1.0] for i in range(6)], 1.0, box=[12.0])
    for method in ("delaunay", "radical"):
        C = gn.navigation_map(pk, method=method, max_gap=np.inf)
        assert pair_set(C.pairs) == {(i, i + 1) for i in range(5)} | {(0, 5)}


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 10**6), size=st.floats(0.0, 1.0), dim=st.sampled_from([2, 3]))
def test_random_periodic_packings_equal_whole_copies(seed, size, dim):
    n = int(30 + 90 * size) if dim == 2 else int(100 + 150 * size)  # boxes 4.9-9.9 / 4.2-5.7
    pk = random_packing(n, dim=dim, seed=seed, periodic=True, rmin=0.3, rmax=0.5)
    limit = 2.0 * pk.radii.mean()
    for method in ("delaunay", "radical"):
        # the reference keeps every triangulation pair, whatever its face: so does the map here
        # (face_tol=0); the vanishing-face filter is tested in test_nav_faces.py
        C = gn.navigation_map(pk, method=method, face_tol=0.0)
        ref = whole_copies_pairs(pk, method)
        near = {p for p in ref if C.packing.displacement(*p) @ C.packing.displacement(*p)
                <= (limit + pk.radii[p[0]] + pk.radii[p[1]]) ** 2}
        got = pair_set(C.pairs)
        # every pair within max_gap; far interior pairs (kept whatever their gap) only
        # when one of their simplices fits in the band (navigation_map, Notes): never a
        # false one
        assert {p for p in got if p in near} == near and got <= ref


@pytest.mark.parametrize("method", ["delaunay", "radical", "set"])
def test_one_periodic_axis_in_3d_equals_copies_along_it(method):
    pk = deposition(500, 3, seed=3)
    L, n = float(pk.box[0]), pk.n
    half = gn.Packing(pk.centres, pk.radii, box=[L, np.inf], on_floor=pk.on_floor)
    x = np.vstack([pk.centres + [s * L, 0.0, 0.0] for s in (-1, 0, 1)])
    big = gn.Packing(x, np.tile(pk.radii, 3), on_floor=np.tile(pk.on_floor, 3))
    p = gn.navigation_map(big, method=method).pairs
    q = p[((p >= n) & (p < 2 * n)).any(axis=1)] % n
    q = q[q[:, 0] != q[:, 1]]  # a grain next to its own image is no pair
    ref = pair_set(np.column_stack([q.min(axis=1), q.max(axis=1)]))
    assert pair_set(gn.navigation_map(half, method=method).pairs) == ref


@pytest.mark.realdata
def test_measured_periodic_packing_equals_whole_copies(realdata, monkeypatch):
    """Henkes' sheared 2D DEM packing (periodic sides, no free surface, no floor mirror)."""
    import warnings

    from granet import io as gio

    d = realdata / "henkes-2d-frictional-shear-sim"
    g, c = gio.read_grains(d / "PosVel5000.dat"), gio.read_contacts(d / "Contact5000.dat")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", gn.GranetWarning)  # 40 Lees-Edwards images dropped
        pk, K, _ = gio.from_tables(g, c)
    assert pk.n == 1024 and pk.box.tolist() == [62.7755]
    for method in ("delaunay", "radical", "set"):
        C = gn.navigation_map(pk, contacts=K, method=method)
        assert pair_set(gn.navigation_map(pk, method=method).pairs) == whole_copies_pairs(pk, method)
        assert pair_set(K.pairs) <= pair_set(C.pairs)
    same, closed = slabbed_equals_single(pk, monkeypatch, 200, 1000)
    assert same and closed  # the slabs closed up on measured data too


def test_tile_membership_covers_each_tile_range():
    """A row is in tile k exactly when s_k <= c < s_{k+1} + m (first and last tiles open)."""
    g = np.random.default_rng(4)
    period, count, margin = 30.0, 5, 4.0
    c = g.uniform(-1.0, period + margin, 2000)
    rows, tile = _nav_slabs._tiles(c, period, count, margin)
    got = set(zip(rows.tolist(), tile.tolist()))
    w = period / count
    want = {(i, k) for i in range(c.size) for k in range(count)
            if (k == 0 or c[i] >= k * w) and (k == count - 1 or c[i] < (k + 1) * w + margin)}
    assert got == want


def test_tile_counts_respect_size_margin_and_threads():
    counts = _nav_slabs.tile_counts(120_000, [70.0, 70.0], 4.5, 8000)
    assert (counts >= 2).all() and abs(int(counts[0]) - int(counts[1])) <= 1  # columns
    rows = 120_000 * np.prod((70.0 / counts + 4.5) / 74.5)
    assert rows <= 8000 and (70.0 / counts >= 4.5).all()
    assert _nav_slabs.tile_counts(100, [10.0], 4.0, 8000, at_least=8).tolist() == [2]  # w >= m
    assert _nav_slabs.tile_counts(100, [50.0], 4.0, 8000, at_least=3).tolist() == [3]


def test_3d_columns_equal_one_triangulation(monkeypatch):
    pk = deposition(700, 3, seed=2)
    sizes = []
    inner = _nav_slabs._slab_keys
    monkeypatch.setattr(_nav_slabs, "_slab_keys", lambda *a: sizes.append(len(a[0])) or inner(*a))
    for method in ("radical", "delaunay"):
        monkeypatch.setattr(_nav_slabs, "SLAB_ROWS", 10**9)
        monkeypatch.setattr(_nav_slabs, "COMPILED_SLAB_ROWS", 10**9)
        sizes.clear()
        one = gn.navigation_map(pk, method=method, workers=1).pairs
        assert len(sizes) == 1
        monkeypatch.setattr(_nav_slabs, "SLAB_ROWS", 150)
        monkeypatch.setattr(_nav_slabs, "COMPILED_SLAB_ROWS", 150)
        sizes.clear()
        many = gn.navigation_map(pk, method=method, workers=2).pairs
        assert len(sizes) == 4  # 2 x 2: tiles along both periodic axes (the box is narrow)
        assert many.tolist() == one.tolist()


def test_periodic_degenerate_row_keeps_far_pairs_by_their_witness_below():
    """Radius 1 every 3 on a line (period 18, no floor), max_gap 0.5: every neighbour pair is a
    far pair (gap 1). Its faces' vertices, the circumcentres of the ghost triangles, lie far above
    and far below the row on the bisector x = midpoint; the one below is under the packing (a
    probe of radius 1 dropped there is stopped: 1.5 < 1 + 1 from both grains), so all six pairs
    stay, whichever ghost corner closes the triangle below."""
    pk = gn.Packing([[3.0 * i + 1.5, 1.0] for i in range(6)], 1.0, box=[18.0], floor=None)
    for method in ("delaunay", "radical"):
        for faces in (False, True):
            C = gn.navigation_map(pk, method=method, max_gap=0.5, faces=faces)
            assert pair_set(C.pairs) == {(i, i + 1) for i in range(5)} | {(0, 5)}


@pytest.mark.parametrize("unit", [1.0, 0.01])
def test_a_simplex_starting_on_a_tile_boundary_is_certified_once(unit, monkeypatch):
    """Tiles of width 10 (period 40, four tiles): grains at integer x, so many simplices have
    their smallest x exactly on a tile's start; each belongs to that tile ([lo, hi) homes) and
    is certified there, none is lost: the near pairs of whole copies."""
    monkeypatch.setattr(_nav_slabs, "SLAB_ROWS", 50)
    g = np.random.default_rng(8)
    x = np.column_stack([g.integers(0, 40, 160).astype(float), g.uniform(0.5, 12.0, 160)])
    keep = np.ones(len(x), bool)
    for i in range(len(x)):  # no overlaps (radius 0.45)
        keep[i] = keep[i] and (np.linalg.norm(x[:i][keep[:i]] - x[i], axis=1) > 0.9).all()
    pk = gn.Packing(x[keep] * unit, 0.45 * unit, box=[40.0 * unit])  # in any length unit
    counts = []
    inner = _nav_slabs.tile_counts
    monkeypatch.setattr(_nav_slabs, "tile_counts", lambda *a: counts.append(inner(*a)) or counts[-1])
    from granet.network import _navigation

    sides = []  # the one-sided band's tiles succeed: no retry on the two-sided band
    keys = _navigation.point_keys

    def point_keys(*a):
        if a[0].box is not None:
            sides.append(a[7])
        return keys(*a)

    monkeypatch.setattr(_navigation, "point_keys", point_keys)
    lengths = []
    check = _nav_slabs.model_simplices
    monkeypatch.setattr(_nav_slabs, "model_simplices",
                        lambda *a, **k: lengths.append(k["length"]) or check(*a, **k))
    for method in ("delaunay", "radical"):
        got, ref = pair_set(gn.navigation_map(pk, method=method).pairs), whole_copies_pairs(pk, method)
        # every pair within max_gap (the mean diameter 0.9); far pairs only when one of their
        # simplices is narrower than the margin (navigation_map, Notes), never a false one
        near = {p for p in ref if np.linalg.norm(pk.displacement(*p)) / unit - 0.9 <= 0.9}
        assert {p for p in got if p in near} == near and got <= ref
    assert counts and all(c.tolist() == [4] for c in counts)  # width 10 > margin 3 r + 2 r = 2.25
    assert len(lengths) >= 8 and set(lengths) == {0.45 * unit}  # each tile's check: the largest radius
    assert sides == [True, True]
