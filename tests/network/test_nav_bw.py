"""The compiled 3D Delaunay / regular triangulation against qhull and against its definition.

References: scipy's qhull Delaunay, qhull's lower hull of the lifted points
(granet's fallback path, forced with ``COMPILED_3D = False``), and the
definition itself: positive tetrahedra filling the convex hull, with (power)
spheres empty of every point.
"""

import numpy as np
import pytest
from builders import lattice
from scipy.spatial import ConvexHull, Delaunay, cKDTree

import granet as gn
from granet.network import _nav_bw, _nav_tess
from granet.network._nav_bw import bw_simplices


def tet_set(t):
    return set(map(tuple, np.sort(np.asarray(t), axis=1).tolist()))


def normalised(x):
    c = x.mean(axis=0)
    return (x - c) / np.abs(x - c).max()


def qhull_regular(x, r, monkeypatch):
    monkeypatch.setattr(_nav_tess, "COMPILED_3D", False)
    out = _nav_tess.regular_simplices(x, r)
    monkeypatch.setattr(_nav_tess, "COMPILED_3D", True)
    return out


def assert_is_regular_triangulation(p, w, tets, centre, r2):
    """Positive tets that tile the hull, every power sphere empty (to rounding)."""
    v = p[tets]
    vol = np.einsum("ij,ij->i", v[:, 1] - v[:, 0], np.cross(v[:, 2] - v[:, 0], v[:, 3] - v[:, 0]))
    assert (vol > 0).all()
    assert vol.sum() / 6 == pytest.approx(ConvexHull(p).volume, rel=1e-9)
    k = min(32, len(p))
    d, j = cKDTree(p).query(centre, k=k)
    assert ((d * d - w[j]) >= r2[:, None] - 1e-9).all()


def test_the_sign_of_the_power_test():
    p = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [0.25, 0.25, 0.25], [3, 3, 3]])
    w = np.zeros(6)
    assert _nav_bw._orient(p, 0, 1, 2, 3) > 0
    assert _nav_bw._SIGN * _nav_bw._power(p, w, 0, 1, 2, 3, 4) > 0  # the centroid is inside
    assert _nav_bw._SIGN * _nav_bw._power(p, w, 0, 1, 2, 3, 5) < 0  # a far point is not
    w[4] = -10.0  # a point of negative weight is outside every sphere it does not reach
    assert _nav_bw._SIGN * _nav_bw._power(p, w, 0, 1, 2, 3, 4) < 0


@pytest.mark.parametrize("seed", [0, 1])
def test_delaunay_equals_qhull(seed):
    x = np.random.default_rng(seed).random((1500, 3))
    t = bw_simplices(normalised(x))
    assert t is not None and tet_set(t) == tet_set(Delaunay(x).simplices)


def test_regular_equals_qhull_lower_hull_with_hidden_points(monkeypatch):
    g = np.random.default_rng(3)
    x = g.random((1200, 3)) * 10
    r = g.uniform(0.0, 1.2, len(x))
    p, s = normalised(x), np.abs(x - x.mean(axis=0)).max()
    w = (r / s) ** 2
    t, (c, r2) = bw_simplices(p, w, spheres=True)
    hidden = len(x) - np.unique(t).size
    assert hidden > 10  # large weights hide some small neighbours (empty power cells)
    assert tet_set(t) == tet_set(qhull_regular(x, r, monkeypatch))
    assert_is_regular_triangulation(p, w, t, c, r2)


def test_deposition_with_floor_mirrors_equals_qhull(monkeypatch):
    pk, _ = gn.generate.deposition(1500, dim=3, radii=(0.5, 1.0), seed=4, progress=False)
    from granet.network._nav_images import floor_mirror

    x, owner = floor_mirror(pk.centres, np.arange(pk.n), pk.n, 0.0, 4.0, shift=1e-4)
    r = pk.radii[owner % pk.n]
    for rad in (np.zeros(len(x)), r):
        assert tet_set(_nav_tess.regular_simplices(x, rad)) == tet_set(
            qhull_regular(x, rad, monkeypatch))


def test_degenerate_inputs_are_declined_or_right():
    cubic = np.stack(np.meshgrid(*[np.arange(5.0)] * 3, indexing="ij"), -1).reshape(-1, 3)
    for x in (cubic, lattice("fcc", (3, 3, 3))):  # every cell cospherical
        p = normalised(x)
        out = bw_simplices(p, spheres=True)
        if out is not None:  # any Delaunay triangulation of cospherical points is right
            t, (c, r2) = out
            assert_is_regular_triangulation(p, np.zeros(len(p)), t, c, r2)
    flat = np.column_stack([np.random.default_rng(0).random((40, 2)), np.zeros(40)])
    assert bw_simplices(flat) is None  # coplanar: qhull's ghost corners take over
    assert bw_simplices(np.zeros((3, 3))) is None


@pytest.mark.parametrize("method", ["delaunay", "radical"])
def test_navigation_map_is_that_of_qhull(method, monkeypatch):
    pk, _ = gn.generate.deposition(900, dim=3, radii=(0.5, 1.0), seed=6, progress=False)
    open_pk = gn.Packing(pk.centres, pk.radii, on_floor=pk.on_floor)
    for p in (pk, open_pk):
        fast = gn.navigation_map(p, method=method, max_gap=np.inf).pairs
        ours = gn.navigation_map(p, method=method).pairs
        monkeypatch.setattr(_nav_tess, "COMPILED_3D", False)
        assert fast.tolist() == gn.navigation_map(p, method=method, max_gap=np.inf).pairs.tolist()
        assert ours.tolist() == gn.navigation_map(p, method=method).pairs.tolist()
        monkeypatch.setattr(_nav_tess, "COMPILED_3D", True)


def _morton_brute(x, bits):
    """The Z-curve order by its definition: bits of the cell numbers interleaved, high bits first."""
    lo = x.min(axis=0)
    span = float((x.max(axis=0) - lo).max()) or 1.0
    keys = []
    for i, p in enumerate(x):
        q = [min(int(np.floor((p[a] - lo[a]) / span * 2**bits)), 2**bits - 1) for a in range(x.shape[1])]
        k = 0
        for b in reversed(range(bits)):
            for a in range(x.shape[1]):
                k = 2 * k + ((q[a] >> b) & 1)
        keys.append((k, i))
    return [i for _, i in sorted(keys)]


@pytest.mark.parametrize("bits", [None, 3, 1])
def test_morton_order_is_the_z_curve(bits):
    from granet.network._nav_bw import morton_order

    g = np.random.default_rng(5)
    x = g.uniform(0, 1, (300, 3)) * [3.0, 1.5, 0.7] + [-2.0, 4.0, 0.5]  # not a unit cube at 0
    # two points in one cell of the 2**10 grid, in two cells of the 2**11 grid, the later one first
    lo, span = x.min(axis=0), float(np.ptp(x, axis=0).max())
    half = span / 2**11
    x[7] = [lo[0] + 600 * half + 1.5 * half, 4.5, 0.6]
    x[8] = [lo[0] + 600 * half + 0.5 * half, 4.5, 0.6]
    got = morton_order(x) if bits is None else morton_order(x, bits)
    assert got.tolist() == _morton_brute(x, 10 if bits is None else bits)
    # on a 2 x 2 x 2 grid: the corners in the order of their (x, y, z) bits
    c = np.array([[a, b, d] for a in (0.0, 1.0) for b in (0.0, 1.0) for d in (0.0, 1.0)])
    perm = g.permutation(8)
    assert morton_order(c[perm], 1).tolist() == np.argsort(perm).tolist()
    assert morton_order(np.zeros((4, 3))).tolist() == [0, 1, 2, 3]  # all in one cell: stable


def test_five_points_are_triangulated_and_other_dimensions_declined():
    """The smallest input bw_simplices takes is 5 points (D + 2); 2D points and 4 points go to qhull."""
    p = np.array([[0.0, 0.0, 0.0], [1.0, 0.1, 0.0], [0.2, 1.0, 0.1], [0.1, 0.3, 1.0], [0.9, 0.8, 0.7]])
    p = p - p.mean(axis=0)
    got = bw_simplices(p)
    assert got is not None and tet_set(got) == tet_set(Delaunay(p).simplices)
    assert bw_simplices(p[:4]) is None
    g = np.random.default_rng(1)
    assert bw_simplices(g.uniform(-0.5, 0.5, (12, 2))) is None
    assert bw_simplices(g.uniform(-0.5, 0.5, (12, 4))) is None


def test_regular_simplices_are_bowyer_watson_in_3d_only(monkeypatch):
    """3D regular triangulations in general position come from the compiled Bowyer-Watson
    construction, whose tetrahedra are used as they are (qhull is not called, and gives the same
    ones); 2D ones from qhull, without asking _nav_bw."""
    import scipy.spatial

    g = np.random.default_rng(9)
    x3, r3 = g.uniform(0, 5, (60, 3)), g.uniform(0.2, 0.5, 60)
    x2, r2 = g.uniform(0, 5, (60, 2)), g.uniform(0.2, 0.5, 60)
    monkeypatch.setattr(_nav_tess, "COMPILED_3D", False)
    ref3 = sorted(map(tuple, np.sort(_nav_tess.regular_simplices(x3, r3), axis=1).tolist()))
    monkeypatch.setattr(_nav_tess, "COMPILED_3D", True)
    asked = []
    inner = _nav_tess.bw_simplices
    monkeypatch.setattr(_nav_tess, "bw_simplices", lambda p, *a, **k: asked.append(p.shape[1]) or inner(p, *a, **k))
    ref2 = _nav_tess.regular_simplices(x2, r2)
    assert asked == [] and ref2.shape[1] == 3

    def no_qhull(*a, **k):
        raise AssertionError("qhull called")

    monkeypatch.setattr(scipy.spatial, "ConvexHull", no_qhull)
    got3 = sorted(map(tuple, np.sort(_nav_tess.regular_simplices(x3, r3), axis=1).tolist()))
    assert asked == [3] and got3 == ref3
