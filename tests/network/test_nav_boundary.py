"""The outer-boundary treatment of the navigation map for "set" and for a tilted down (issue 17).

References independent of granet's tessellation code: scipy's Delaunay of the
centres with the "under the packing" test written out by brute force over all
grains (the definition in navigation_map's Notes), a brute-force grid
assignment of the plane to the nearest grain surface, and rotated copies of the
same packing (the neighbours cannot depend on the frame).
"""

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from scipy.spatial import Delaunay
from scipy.spatial.transform import Rotation

import granet as gn

from .test_navigation import grid_pairs, holed, pair_set


def gaps(x, r, pairs, box=None):
    """Surface gaps of pairs (minimum image along the periodic horizontal axes of ``box``)."""
    p = np.asarray(sorted(pairs))
    d = x[p[:, 0]] - x[p[:, 1]]
    if box is not None:
        per = np.r_[np.asarray(box, float), np.inf]
        fin = np.isfinite(per)
        d[:, fin] -= per[fin] * np.round(d[:, fin] / per[fin])
    return dict(zip(map(tuple, p.tolist()), np.linalg.norm(d, axis=1) - r[p[:, 0]] - r[p[:, 1]]))


def under(points, x, r):
    """Brute force: a probe of the mean radius lowered along -e_D is stopped above the point."""
    s = r + r.mean()
    h2 = ((points[:, None, :-1] - x[None, :, :-1]) ** 2).sum(axis=2)
    top = x[None, :, -1] + np.sqrt(np.maximum(s[None, :] ** 2 - h2, 0.0))
    return ((h2 < s[None, :] ** 2) & (top > points[:, None, -1])).any(axis=1)


def point_rule(x, r, limit):
    """The Delaunay pairs of the centres (scipy) kept by the boundary rule, written out."""
    tri = Delaunay(x)
    simp = tri.simplices
    p = x[simp]
    a = p[:, 1:] - p[:, :1]
    cc = p[:, 0] + np.linalg.solve(a, 0.5 * (a * a).sum(axis=2)[..., None])[..., 0]
    inside = under(cc, x, r)
    kept, every = set(), set()
    for t, s in enumerate(simp):
        for i in range(len(s)):
            for j in range(i + 1, len(s)):
                q = (min(s[i], s[j]), max(s[i], s[j]))
                every.add(q)
                g = np.linalg.norm(x[q[0]] - x[q[1]]) - r[q[0]] - r[q[1]]
                if g <= limit or inside[t]:
                    kept.add(q)
    return kept, every


@pytest.mark.parametrize("dim,n", [(2, 400), (3, 500)])
def test_set_equals_the_point_rule_for_equal_radii(dim, n):
    """Equal radii: the set Voronoi is the Voronoi of the centres, so "set" keeps and
    removes exactly the pairs of the boundary rule applied to scipy's Delaunay."""
    pk, _ = gn.generate.deposition(n, dim=dim, seed=5, progress=False)
    pk = gn.Packing(pk.centres, pk.radii, floor=None)  # open below too: no mirror
    x, r = pk.centres, pk.radii
    limit = 2.0 * r.mean()
    kept, every = point_rule(x, r, limit)
    g = gaps(x, r, every)
    far_kept = {q for q in kept if g[q] > limit}
    assert len(every - kept) > 10 and len(far_kept) >= 2  # both sides of the rule occur
    assert pair_set(gn.navigation_map(pk, method="set").pairs) == kept
    assert pair_set(gn.navigation_map(pk, method="delaunay").pairs) == kept


@pytest.mark.parametrize("dim", [2, 3])
def test_set_equals_delaunay_for_equal_radii_with_floor_and_periodic_sides(dim):
    """A periodic pile with a floor and a hole inside: "set" is "delaunay", hole faces kept."""
    pk, _ = gn.generate.deposition(1500 if dim == 2 else 1000, dim=dim, seed=2, progress=False)
    x = pk.centres
    hole = np.linalg.norm(x - np.r_[0.5 * pk.box, np.median(x[:, -1])], axis=1) < 4.0
    pk = gn.Packing(x[~hole], pk.radii[~hole], box=pk.box, on_floor=pk.on_floor[~hole])
    s = pair_set(gn.navigation_map(pk, method="set").pairs)
    u = pair_set(gn.navigation_map(pk, method="set", max_gap=np.inf).pairs)
    assert s == pair_set(gn.navigation_map(pk, method="delaunay").pairs)
    g = gaps(pk.centres, pk.radii, u, pk.box)
    assert u - s and any(g[q] > 2.0 for q in s)  # far pairs both removed and kept


@pytest.mark.parametrize("dim", [2, 3])
def test_set_hole_keeps_its_interior_faces(dim):
    """Unequal grains around a hole: every face near the hole is kept whatever its gap
    (2D: the brute-force grid of the set Voronoi), the far pairs that go are on the hull."""
    pk, centre = holed(dim)
    pk = gn.Packing(pk.centres, pk.radii, floor=None)  # no floor mirror: only the rule removes
    x, r = pk.centres, pk.radii
    near = set(np.flatnonzero(np.linalg.norm(x - centre, axis=1) < 7.0).tolist())
    sel = lambda s: {p for p in s if p[0] in near and p[1] in near}  # noqa: E731
    kept = pair_set(gn.navigation_map(pk, method="set").pairs)
    unbounded = pair_set(gn.navigation_map(pk, method="set", max_gap=np.inf).pairs)
    g = gaps(x, r, unbounded)
    assert max(g[p] for p in sel(kept)) > 2.0 * r.mean() + 2.0  # faces across the hole
    assert sel(kept) == sel(unbounded)
    if dim == 2:
        ref, _ = grid_pairs(x, r, 0.02, centre - 8.0, centre + 8.0)
        assert sel(kept) == sel(ref)
    removed = unbounded - kept
    assert removed and all(g[p] > 2.0 * r.mean() for p in removed)


def tilted(pk, R):
    return gn.Packing(pk.centres @ R.T, pk.radii, down=R @ np.asarray(pk.down))


@pytest.fixture(scope="module")
def pile2d():
    pk, _ = gn.generate.deposition(160, seed=11, radii=(0.5, 1.0), progress=False)
    return gn.Packing(pk.centres, pk.radii)


@settings(max_examples=15, deadline=None)
@given(angle=st.floats(-np.pi, np.pi))
def test_rotating_with_a_tilted_down_keeps_the_pairs_2d(pile2d, angle):
    """A 2D pile rotated together with its down: the same pairs for every method
    ("under" and the floor follow down, not the axis closest to it)."""
    c, s = np.cos(angle), np.sin(angle)
    rot = tilted(pile2d, np.array([[c, -s], [s, c]]))
    assert (rot.on_floor == pile2d.on_floor).all()
    for method in ("delaunay", "radical", "set"):
        ref = pair_set(gn.navigation_map(pile2d, method=method).pairs)
        assert pair_set(gn.navigation_map(rot, method=method).pairs) == ref, method


def test_the_pile_has_far_pairs_removed_and_kept(pile2d):
    """The fixture exercises the rule: some far pairs go, others stay."""
    kept = pair_set(gn.navigation_map(pile2d, method="set").pairs)
    u = pair_set(gn.navigation_map(pile2d, method="set", max_gap=np.inf).pairs)
    g = gaps(pile2d.centres, pile2d.radii, u)
    limit = 2.0 * pile2d.radii.mean()
    assert len(u - kept) > 5 and any(g[q] > limit for q in kept)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_rotating_with_a_tilted_down_keeps_the_pairs_3d(seed):
    pk, _ = gn.generate.deposition(500, dim=3, seed=3, radii=(0.5, 1.0), progress=False)
    pk = gn.Packing(pk.centres, pk.radii)
    rot = tilted(pk, Rotation.random(random_state=seed).as_matrix())
    assert (rot.on_floor == pk.on_floor).all()
    for method in ("delaunay", "radical"):
        ref = pair_set(gn.navigation_map(pk, method=method).pairs)
        assert pair_set(gn.navigation_map(rot, method=method).pairs) == ref, method
    # "set" in 3D: the sampled tessellation itself can differ by rare pairs between
    # orientations (sample patterns turn with the grains); the rule adds no difference
    a, b = (pair_set(gn.navigation_map(q, method="set").pairs) for q in (pk, rot))
    ua, ub = (pair_set(gn.navigation_map(q, method="set", max_gap=np.inf).pairs)
              for q in (pk, rot))
    assert len(a ^ b) <= 2 and (a ^ b) <= (ua ^ ub)


@pytest.mark.parametrize("method", ["delaunay", "radical", "set"])
def test_a_tilted_hole_stays_interior(method):
    """The holed packing turned by 35 degrees with its down: the same pairs, the hole's
    far faces among them; with down left vertical the tilted surface loses other pairs."""
    pk, centre = holed(2)
    pk = gn.Packing(pk.centres, pk.radii)
    c, s = np.cos(0.61), np.sin(0.61)
    R = np.array([[c, -s], [s, c]])
    ref = pair_set(gn.navigation_map(pk, method=method).pairs)
    got = pair_set(gn.navigation_map(tilted(pk, R), method=method).pairs)
    assert got == ref
    x, r = pk.centres, pk.radii
    g = gaps(x, r, ref)
    hole = {p for p in ref if g[p] > 2.0 * r.mean()
            and np.linalg.norm(x[list(p)].mean(axis=0) - centre) < 6.0}
    assert hole
    upright = gn.Packing(pk.centres @ R.T, pk.radii)  # down = -e_2: another boundary
    assert hole <= pair_set(gn.navigation_map(upright, method=method).pairs) != got


@settings(max_examples=30, deadline=None)
@given(down=st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3), dim=st.sampled_from([2, 3]))
def test_upright_turns_down_onto_minus_e_d(down, dim):
    """The upright frame is a rotation (det +1, distances kept) taking down to -e_D; a
    signed-axis down or a periodic box keeps the exact gravity frame."""
    from granet.packing._frame import framed_packing, upright_packing

    g = np.asarray(down[:dim])
    if np.count_nonzero(g) < 2 or np.linalg.norm(g) < 1e-3:  # a tilted down
        g = np.r_[np.full(dim - 1, 0.3), -1.0]
    x = np.random.default_rng(0).normal(size=(dim + 3, dim)) * 5.0
    pk = gn.Packing(x, 0.1, down=g, floor=None)
    up = upright_packing(pk)
    np.testing.assert_allclose(up.down, np.r_[np.zeros(dim - 1), -1.0], atol=0)
    q = np.linalg.lstsq(x - x[0], up.centres - up.centres[0], rcond=None)[0].T
    np.testing.assert_allclose(q @ q.T, np.eye(dim), atol=1e-12)
    assert np.linalg.det(q) == pytest.approx(1.0)
    np.testing.assert_allclose(q @ np.asarray(pk.down), up.down, atol=1e-12)
    axis = gn.Packing(x, 0.1, down=np.eye(dim)[0], floor=None)
    assert upright_packing(axis).centres.tolist() == framed_packing(axis).centres.tolist()
    if dim == 3 and np.count_nonzero(g[:2]) == 2 and abs(g[2]) > max(abs(g[:2])):
        per = gn.Packing(x, 0.1, down=g, box=[50.0, 50.0], floor=None)
        assert upright_packing(per).centres.tolist() == framed_packing(per).centres.tolist()
