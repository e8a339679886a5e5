"""Set Voronoi of grains whose centres lie in one line (2D) or plane (3D).

The tangent balls of D+1 such grains are solved in the plane's frame
(``_solve_flat``), checked against their definition and hand-solved cases;
the neighbours of collinear rows against a brute force that walks every
pair's bisector (the whole hyperbola branch, out to far away) and tests the
additively weighted condition at each point.
"""

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import granet as gn
from granet.network import _setvoronoi as sv
from granet.network._setvoronoi_exact import _solve_ball

ROW_X = np.array([[0.0, 0.0], [2.5, 0.0], [5.0, 0.0], [7.5, 0.0]])
ROW_R = np.array([1.0, 0.5, 1.0, 1.0])
ROW_PAIRS = [(0, 1), (0, 2), (1, 2), (2, 3)]


def bisector_margins(x, r, t_max=12.0, m=100_001):
    """Brute force (2D): for every pair, the largest margin by which the pair's surfaces are
    nearer than every other grain's, over points of their bisector (the branch of
    |p - c_i| - r_i = |p - c_j| - r_j, parametrised as a hyperbola about the centres' midpoint,
    |sinh t| up to sinh(t_max), about 8e4 half-distances away). A pair is a neighbour when the
    margin is positive: some point of its bisector lies in no other cell."""
    n = len(r)
    t = np.linspace(-t_max, t_max, m)
    out = {}
    for i in range(n):
        for j in range(i + 1, n):
            d = np.linalg.norm(x[j] - x[i])
            u = (x[j] - x[i]) / d
            w = np.array([-u[1], u[0]])
            a = 0.5 * abs(r[i] - r[j])  # |p - c_i| - |p - c_j| = r_i - r_j
            b = np.sqrt(max((0.5 * d) ** 2 - a * a, 0.0))
            xi = np.sign(r[i] - r[j]) * a * np.cosh(t)  # the branch nearer the smaller grain
            p = 0.5 * (x[i] + x[j]) + xi[:, None] * u + (b * np.sinh(t))[:, None] * w
            gap = np.linalg.norm(p[:, None, :] - x[None], axis=2) - r  # (m, n)
            own = gap[:, i]
            assert (np.abs(gap[:, j] - own) <= 1e-9 * (1.0 + np.abs(own))).all()  # on the bisector
            out[(i, j)] = float((np.delete(gap, [i, j], axis=1).min(axis=1) - own).max()) \
                if n > 2 else np.inf
    return out


def set_pairs(x, r, resolution, perm=None):
    """navigation_map(method="set") of the grains with ids permuted, mapped back."""
    n = len(r)
    perm = np.arange(n) if perm is None else np.asarray(perm)
    C = gn.navigation_map(gn.Packing(x[perm], r[perm], floor=None), method="set",
                          max_gap=np.inf, resolution=resolution)
    return sorted(tuple(sorted((int(perm[a]), int(perm[b])))) for a, b in C.pairs)


def test_bisector_brute_force_on_the_row():
    """The reference itself on the row of the issue: 0-2 share the line x = 2.5 beyond y = +-6
    (margins over grain 1, 0.5 - sqrt(6.25 + y^2) + |y|, and grain 3, sqrt(25 + y^2) -
    sqrt(6.25 + y^2): their minimum peaks at 0.374 near |y| = 25); 0-3 are separated everywhere by
    grain 2 (whose surface is nearer on x = 3.75 by sqrt(14.06 + y^2) - sqrt(1.56 + y^2) > 0,
    tending to 0)."""
    m = bisector_margins(ROW_X, ROW_R)
    assert sorted(k for k, v in m.items() if v > 1e-6) == ROW_PAIRS
    assert m[(0, 2)] == pytest.approx(0.37405, abs=1e-4) and -1e-3 < m[(0, 3)] < 0


@pytest.mark.parametrize("resolution", [2.0, 1.5, 1.0, 0.75, 0.5, 0.25])
@pytest.mark.parametrize("perm", [[0, 1, 2, 3], [3, 1, 0, 2], [2, 3, 1, 0]])
def test_collinear_row_keeps_the_pairs_without_a_vertex(resolution, perm):
    """Radii 1, 0.5, 1, 1 at x = 0, 2.5, 5, 7.5: grains 2 and 3 share a face without vertex
    (their bisector x = 6.25 meets no other cell); 0 and 3 are no pair, nor 1 and 3. The
    samples propose (0, 1, 2), solved exactly (two balls at (2.5, +-6), radius 5.5), and at
    finer resolutions (0, 2, 3), collinear with equal radii: no tangent ball. Its pairs with no
    certified vertex are kept only when the point of their bisector between the centres is in no
    other cell: 2-3 at x = 6.25 is, 0-3 at x = 3.75 lies in grain 2's cell."""
    want = sorted(k for k, v in bisector_margins(ROW_X, ROW_R).items() if v > 1e-6)
    assert want == ROW_PAIRS
    assert set_pairs(ROW_X, ROW_R, resolution, perm) == want
    p = np.asarray(perm)
    ra, rb, stats, (vt, vp, *_) = sv.set_edges(ROW_X[p], ROW_R[p], np.arange(4), 4, resolution,
                                               vertices=True)
    assert sorted(tuple(sorted((int(p[a]), int(p[b])))) for a, b in zip(ra, rb)) == want
    assert stats["repaired"] == 0  # (0, 2, 3) has no ball, and none of its subsets replaces it
    assert sorted(map(tuple, np.sort(p[vt], axis=1).tolist())) == [(0, 1, 2)]
    np.testing.assert_allclose(np.abs(vp - [2.5, 0.0]), [[0.0, 6.0]], atol=1e-12)


@pytest.mark.parametrize("resolution", [2.0, 0.5])
def test_collinear_vertex_is_solved_exactly(resolution):
    """Radii 1, 0.5, 1 at x = 0, 2.5, 5: the outer cells meet beyond the small one, at
    (2.5, +-y) with sqrt(2.5^2 + y^2) - 1 = y - 0.5, i.e. y = 6 (ball radius 5.5); all three pairs
    are neighbours. The proposed vertex (0, 1, 2) has collinear centres, solved in the line's
    frame: certified, at one of the two exact balls."""
    x, r = ROW_X[:3], ROW_R[:3]
    ra, rb, stats, (vt, vp, *_) = sv.set_edges(x, r, np.arange(3), 3, resolution, vertices=True)
    assert sorted(zip(ra.tolist(), rb.tolist())) == [(0, 1), (0, 2), (1, 2)]
    assert stats == {"samples": stats["samples"], "vertices": 1, "failed": 0, "repaired": 0,
                     "edge_conflicts": 0}
    assert vt.tolist() == [[0, 1, 2]]
    np.testing.assert_allclose(np.abs(vp), [[2.5, 6.0]], atol=1e-12)


@pytest.mark.parametrize("angle", [0.3, 1.0, np.pi / 2, np.pi])
def test_turned_collinear_row_has_the_same_pairs(angle):
    """The row of the issue along another direction (not an axis: the line's frame is not the
    coordinates'), also shifted: the same neighbours. Turned by pi/2 or pi, the centres are off
    the line by round-off (cos(pi/2) = 6e-17): taken as collinear, not as a triangle whose
    tangent ball of 0, 2 and 3 lies 4e16 away (which would make 0-3 a pair)."""
    c, s = np.cos(angle), np.sin(angle)
    x = ROW_X @ np.array([[c, s], [-s, c]]) + [3.0, -7.0]
    assert set_pairs(x, ROW_R, 1.0) == ROW_PAIRS


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(gaps=st.lists(st.floats(0.0, 1.5), min_size=3, max_size=5),
       radii=st.lists(st.floats(0.3, 1.0), min_size=6, max_size=6),
       resolution=st.sampled_from([1.0, 0.5]), seed=st.integers(0, 100))
def test_random_collinear_rows_equal_the_bisector_brute_force(gaps, radii, resolution, seed):
    """Rows of 4-6 grains on a line (surface gaps 0-1.5, radii 0.3-1) against the brute force,
    with ids permuted. Rows where some pair's margin is within 1e-3 of zero (a tie, decided only
    far away or by a hair) are left out."""
    n = len(gaps) + 1
    r = np.array(radii[:n])
    assume(np.diff(np.sort(r)).min() > 1e-2)
    cx = np.concatenate([[0.0], np.cumsum(r[:-1] + r[1:] + np.array(gaps))])
    x = np.column_stack([cx, np.zeros(n)])
    margins = bisector_margins(x, r, m=20_001)
    assume(min(abs(v) for v in margins.values()) > 1e-3)
    want = sorted(k for k, v in margins.items() if v > 0)
    perm = np.random.default_rng(seed).permutation(n)
    assert set_pairs(x, r, resolution, perm) == want


# -- the tangent balls of flat tuples ----------------------------------------------------------
def _ball(x, r, rows, v0):
    out = np.zeros(x.shape[1])
    R, status = _solve_ball(x, r, np.asarray(rows, np.int64), np.asarray(v0, float), out)
    return R, status, out


def test_collinear_ball_by_hand_and_on_either_side():
    """(0, 1, 2) of the row: the ball nearest the guess, above or below the line."""
    for side in (1.0, -1.0):
        R, status, v = _ball(ROW_X, ROW_R, [0, 1, 2], [2.0, 3.0 * side])
        assert status == 0 and R == pytest.approx(5.5, abs=1e-12)
        np.testing.assert_allclose(v, [2.5, 6.0 * side], atol=1e-12)
    assert _ball(ROW_X, ROW_R, [0, 2, 3], [3.0, 50.0])[1] == 2  # equal radii: inconsistent
    # (1, 0, 3): x = 3.75 (equal outer radii), sqrt(3.75^2 + y^2) - 1 = sqrt(1.25^2 + y^2) - 0.5:
    # the two roots differ by 0.5 and their squares by 12.5, so they are 12.75 and 12.25,
    # y^2 = 12.25^2 - 1.25^2 = 148.5, R = 11.75 (grain 2 enters it: solved, not certified)
    R, status, v = _ball(ROW_X, ROW_R, [1, 0, 3], [3.0, -50.0])
    assert status == 0 and R == pytest.approx(11.75, abs=1e-12)
    np.testing.assert_allclose(v, [3.75, -np.sqrt(148.5)], atol=1e-12)


@pytest.mark.parametrize("seed", range(5))
def test_coplanar_balls_are_tangent_to_their_four_spheres(seed):
    """Four spheres with centres in a tilted plane (3D): when solved, the ball touches all four
    surfaces (|v - c_k| - r_k = R) and its centre is on the guess's side of the plane; its
    mirror image across the plane is the other solution. The 2x2 lifted check: the same in-plane
    foot as the 2D problem reduced by hand (|s - f_k|^2 + t^2 = (R + r_k)^2)."""
    g = np.random.default_rng(seed)
    q, _ = np.linalg.qr(g.normal(size=(3, 3)))
    inplane = g.uniform(-3, 3, (4, 2))
    x = np.column_stack([inplane, np.zeros(4)]) @ q.T + g.uniform(-5, 5, 3)
    r = g.uniform(0.2, 1.0, 4)
    normal = q[:, 2]
    for side in (1.0, -1.0):
        guess = x.mean(axis=0) + 10.0 * side * normal
        R, status, v = _ball(x, r, [0, 1, 2, 3], guess)
        if status != 0:
            assert status == 2
            continue
        np.testing.assert_allclose(np.linalg.norm(v - x, axis=1) - r, R, atol=1e-9)
        assert np.sign((v - x[0]) @ normal) in (side, 0.0)
        # the reduced problem in the plane: (s, R) from three linear equations, by numpy
        f = (x - x[0]) @ q[:, :2]
        A = np.column_stack([2 * f[1:], 2 * (r[1:] - r[0])])
        h = (f[1:] ** 2).sum(1) - r[1:] ** 2 + r[0] ** 2
        s_ref = np.linalg.solve(A, h)
        np.testing.assert_allclose((v - x[0]) @ q[:, :2], s_ref[:2], atol=1e-9)
        assert R == pytest.approx(s_ref[2], abs=1e-9)


def test_flat_tuples_without_a_ball_or_with_a_family():
    """Equal spheres on a square (cocircular, coplanar): every point of the axis through the
    square's centre is a tangent ball (status 3, a family); on a non-cocircular quadrilateral
    none is (2). Four collinear spheres: a circle of balls when consistent (equal radii cannot
    be: 2)."""
    sq = np.array([[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [2.0, 2.0, 0.0], [0.0, 2.0, 0.0]])
    r = np.full(4, 0.7)
    assert _ball(sq, r, [0, 1, 2, 3], [1.0, 1.0, 3.0])[1] == 3
    kite = sq + [[0.0, 0.0, 0.0], [0.3, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]
    assert _ball(kite, r, [0, 1, 2, 3], [1.0, 1.0, 3.0])[1] == 2
    line = np.column_stack([[0.0, 2.0, 4.5, 7.0], np.zeros(4), np.zeros(4)])
    assert _ball(line, r, [0, 1, 2, 3], [3.0, 1.0, 1.0])[1] == 2
    # radii growing along the line with slope 1 (each sphere holds the previous one, touching
    # it inside): every ball tangent to the first is tangent to all, a family
    cone = np.array([0.5, 2.5, 5.0, 7.5])
    assert _ball(line, cone, [0, 1, 2, 3], [3.0, 1.0, 1.0])[1] == 3


# -- face measures of flat rows ---------------------------------------------------------------
def _faces(pk, method):
    C = gn.navigation_map(pk, method=method, max_gap=np.inf, faces=True)
    return {tuple(p): f for p, f in zip(C.pairs.tolist(), C.attrs["face"])}


@pytest.mark.parametrize("method", ["set", "delaunay"])
def test_faces_of_a_collinear_row_of_equal_grains_are_unbounded(method):
    """Equal disks on a line: the cells are strips, every face an infinite line (inf), not the
    length at which the triangulation's far ghost corners happen to cut it; also turned."""
    line = gn.Packing([[2.0 * i, 1.0] for i in range(6)], 1.0, floor=None)
    assert _faces(line, method) == {(i, i + 1): np.inf for i in range(5)}
    c, s = np.cos(0.7), np.sin(0.7)
    turned = gn.Packing(line.centres @ np.array([[c, s], [-s, c]]), 1.0, floor=None)
    assert _faces(turned, method) == {(i, i + 1): np.inf for i in range(5)}


@pytest.mark.parametrize("method", ["set", "delaunay"])
def test_faces_of_a_coplanar_layer_are_unbounded(method):
    """Equal spheres with centres in one plane (a jittered 4 x 3 layer): every face reaches out
    of the plane to infinity on both sides, inf."""
    g = np.random.default_rng(0)
    xy = np.stack(np.meshgrid(np.arange(4), np.arange(3), indexing="ij"), -1).reshape(-1, 2) * 2.0
    x = np.column_stack([xy + g.uniform(-0.2, 0.2, xy.shape), np.ones(len(xy))])
    faces = _faces(gn.Packing(x, 1.0, floor=None), method)
    assert len(faces) >= 17 and all(f == np.inf for f in faces.values())


def test_faces_of_the_unequal_row_bounded_by_its_vertices():
    """The row of the issue: grain 1's cell is closed by the vertices (2.5, +-6) of (0, 1, 2), so
    its faces 0-1 and 1-2 are finite arcs (at least their chord, 12; the sampled diagram's
    length), while 0-2 (two rays beyond the vertices) and 2-3 (a whole line) are inf."""
    f = _faces(gn.Packing(ROW_X, ROW_R, floor=None), "set")
    assert sorted(f) == ROW_PAIRS
    assert f[(0, 2)] == f[(2, 3)] == np.inf
    assert 12.0 < f[(0, 1)] < 14.0 and 12.0 < f[(1, 2)] < 14.0


def test_flat_solver_compiled_equals_plain_python(monkeypatch):
    """The flat tuples above (2D row, 3D coplanar and collinear) solved by the compiled kernel:
    bit for bit the plain-Python results."""
    from granet import _jit

    g = np.random.default_rng(7)
    q, _ = np.linalg.qr(g.normal(size=(3, 3)))
    plane = np.column_stack([g.uniform(-3, 3, (4, 2)), np.zeros(4)]) @ q.T
    line = np.column_stack([[0.0, 2.0, 4.5, 7.0], np.zeros(4), np.zeros(4)])
    cases = [(ROW_X, ROW_R, [0, 1, 2], [2.0, 3.0]), (ROW_X, ROW_R, [0, 2, 3], [3.0, 50.0]),
             (ROW_X, ROW_R, [1, 0, 3], [3.0, -50.0]),
             (plane, g.uniform(0.2, 1.0, 4), [0, 1, 2, 3], 10.0 * q[:, 2]),
             (line, np.full(4, 0.7), [0, 1, 2, 3], [3.0, 1.0, 1.0]),
             (line, np.array([0.5, 2.5, 5.0, 7.5]), [0, 1, 2, 3], [3.0, 1.0, 1.0])]
    plain = [_ball(*c) for c in cases]
    monkeypatch.setattr(_jit, "INTERPRET_SECONDS", 0.0)
    for c, (R, status, v) in zip(cases, plain):
        R2, status2, v2 = _ball(*c)
        assert (R2, status2) == (R, status) and np.array_equal(v2, v)
