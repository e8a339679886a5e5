"""Gravity in any direction and floors under overlapping grains (issue: right answers on real data).

The references are independent of the code under test: mirrored or rotated
copies of the same packing (the physics cannot depend on the frame), and
floors built by hand with known overlaps.
"""

import itertools
import warnings

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import granet as gn


def pipeline(pk, K, load_set=None, method="delaunay"):
    """Weights, layers, elements and the layer table of a packing."""
    C = gn.navigation_map(pk, contacts=K, method=method)
    T = gn.transmission(pk, K)
    res = gn.propagate(T)
    lay = gn.layers(C, T, load_set=load_set)
    return res, lay, C


def partition(labels):
    """Labels renumbered by first occurrence: equal for equal partitions."""
    _, first, inv = np.unique(labels, return_index=True, return_inverse=True)
    return np.argsort(np.argsort(first))[inv]


def signed_copy(pk, K, axes, signs, down=None):
    """The same packing with coordinates permuted/mirrored (and gravity with them)."""
    x = pk.centres[:, axes] * signs
    g = (np.asarray(pk.down)[axes] * signs) if down is None else down
    box = pk.box
    q = gn.Packing(x, pk.radii, weights=pk.weights, ids=pk.ids, box=box, down=g)
    return q, gn.Contacts(q.n, K.pairs, packing=q)


@pytest.fixture(scope="module")
def dep2d():
    return gn.datasets.load("deposition-2d")


def test_image_coordinates_equal_the_mirrored_packing(dep2d):
    """y grows downward with down=(0, 1): the floor is at the largest y, and every result
    is that of the same pile drawn upright."""
    pk, K = dep2d
    im, Kim = signed_copy(pk, K, [0, 1], np.array([1.0, -1.0]))
    assert np.allclose(im.down, [0.0, 1.0])
    assert (im.on_floor == pk.on_floor).all() and pk.on_floor.sum() > 10
    # the floor grains are at the largest y of the image
    assert im.centres[im.on_floor, 1].min() > np.quantile(im.centres[:, 1], 0.9)
    assert (gn.top_surface(im) == gn.top_surface(pk)).all()
    a, la, Ca = pipeline(pk, K)
    b, lb, Cb = pipeline(im, Kim)
    assert {tuple(p) for p in Ca.pairs} == {tuple(p) for p in Cb.pairs}
    np.testing.assert_array_equal(a.weights, b.weights)
    np.testing.assert_array_equal(a.floor, b.floor)
    np.testing.assert_array_equal(la.layer, lb.layer)
    np.testing.assert_array_equal(la.element, lb.element)
    ta, tb = la.table(a), lb.table(b)
    assert ta.equals(tb)
    # roughness: heights against gravity, positions on the horizontal axes of the frame
    assert gn.analysis.layer_roughness(la).equals(gn.analysis.layer_roughness(lb))


@pytest.mark.filterwarnings("ignore:degenerate layering:granet.GranetWarning")
def test_3d_gravity_along_any_axis_equals_the_upright_packing():
    pk, K = gn.generate.deposition(400, dim=3, seed=4, progress=False)
    up = gn.Packing(pk.centres, pk.radii)  # the same pile without a periodic box
    K0 = gn.Contacts(up.n, K.pairs, packing=up)
    ref_res, ref_lay, _ = pipeline(up, K0)
    for axes, sign in [([2, 0, 1], 1.0), ([0, 2, 1], -1.0), ([2, 1, 0], -1.0)]:
        # vertical axis moved to position `axes.index(2)`, pointing up (sign 1) or down
        signs = np.ones(3)
        signs[axes.index(2)] = sign
        q, Kq = signed_copy(up, K0, axes, signs)
        res, lay, _ = pipeline(q, Kq)
        np.testing.assert_allclose(res.weights, ref_res.weights, rtol=1e-12)
        np.testing.assert_array_equal(lay.layer, ref_lay.layer)
        np.testing.assert_array_equal(lay.element, ref_lay.element)
    assert ref_res.floor_total == pytest.approx(pk.weights.sum(), rel=1e-12)


@pytest.mark.filterwarnings("ignore:degenerate layering:granet.GranetWarning")
@settings(max_examples=25, deadline=None)
@given(angle=st.floats(-np.pi, np.pi), seed=st.integers(0, 50))
def test_rotating_a_packing_with_its_gravity_changes_nothing(angle, seed):
    """A rigid rotation of a (non-periodic) 2D pile together with down: same floor, Q,
    weights, layers and elements (load set: the same grains; C = K here: the navigation
    map's own rotation test is tests/network/test_nav_boundary.py)."""
    pk, K = gn.generate.deposition(150, seed=seed, progress=False)
    pk = gn.Packing(pk.centres, pk.radii)
    K = gn.Contacts(pk.n, K.pairs, packing=pk)
    c, s = np.cos(angle), np.sin(angle)
    R = np.array([[c, -s], [s, c]])
    rot = gn.Packing(pk.centres @ R.T, pk.radii, down=R @ np.asarray(pk.down))
    Kr = gn.Contacts(rot.n, K.pairs, packing=rot)
    assert (rot.on_floor == pk.on_floor).all()
    S = gn.top_surface(pk)
    a, la, _ = pipeline(pk, K, load_set=S, method="contacts")
    b, lb, _ = pipeline(rot, Kr, load_set=S, method="contacts")
    np.testing.assert_allclose(b.weights, a.weights, rtol=1e-9)
    np.testing.assert_array_equal(la.layer, lb.layer)
    # the same elements (labels may be numbered in another order within a layer)
    np.testing.assert_array_equal(partition(la.element), partition(lb.element))


@pytest.mark.parametrize("perm", list(itertools.permutations(range(2))))
@pytest.mark.parametrize("signs", list(itertools.product([1.0, -1.0], repeat=2)))
def test_quarter_turns_and_mirrors_keep_the_top_surface_and_loads(dep2d, perm, signs):
    pk, K = dep2d
    q, _ = signed_copy(gn.Packing(pk.centres, pk.radii), K, list(perm), np.array(signs))
    ref = gn.Packing(pk.centres, pk.radii)
    assert (gn.top_surface(q) == gn.top_surface(ref)).all()
    np.testing.assert_allclose(gn.weights.pressure(q), gn.weights.pressure(ref))


def test_floor_auto_finds_a_dem_wall_under_overlapping_grains():
    """Grains sunk into a wall by different amounts (as in DEM), a second row nestled on
    them: every first-row grain is on the floor, no second-row grain is."""
    g = np.random.default_rng(3)
    n = 40
    r = g.uniform(0.8, 1.2, n)
    x = np.cumsum(np.r_[0.0, r[:-1] + r[1:]] * 0.999)  # neighbours overlap by 0.1 %
    sink = g.uniform(0.0, 2e-3, n)  # overlap with the wall z = 0
    first = np.column_stack([x, r - sink])
    # second row: a grain resting on each pair of neighbours
    top = []
    for k in range(n - 1):
        a, b = first[k], first[k + 1]
        rt = 1.0
        d = np.linalg.norm(b - a)
        mid = (a + b) / 2
        h = np.sqrt(max((r[k] + rt) ** 2 - (d / 2) ** 2, 0.0))
        top.append(mid + [0.0, h])
    centres = np.vstack([first, np.array(top)])
    radii = np.r_[r, np.ones(n - 1)]
    pk = gn.Packing(centres, radii)
    assert pk.on_floor[:n].all() and not pk.on_floor[n:].any()
    assert pk.floor_policy.startswith("auto")
    old = gn.Packing(centres, radii, floor="lowest")
    assert old.on_floor.sum() == 1  # the old default found one grain


def test_unsupported_weight_warns_and_names_the_floor_and_down(dep2d):
    pk, K = dep2d
    wrong = pk.replace(down=[0.0, 1.0], floor="auto")  # gravity upside down: floor at the top
    with pytest.warns(gn.GranetWarning, match=r"ends unsupported.*floor: auto.*down=\[0.0, 1.0\]"):
        gn.propagate(gn.transmission(wrong, K))
    with warnings.catch_warnings():
        warnings.simplefilter("error", gn.GranetWarning)
        gn.propagate(gn.transmission(pk, K))  # the right floor: no warning


def test_gravity_along_a_periodic_axis_is_refused(dep2d):
    pk, K = dep2d
    with pytest.raises(gn.InputError, match="periodic axis 0"):
        gn.top_surface(pk.replace(down=[1.0, 0.0], on_floor=pk.on_floor))


def test_point_load_takes_the_first_grain_along_a_tilted_ray():
    # a big low grain and a small high one; a ray slanting right first meets the big one
    pk = gn.Packing([[0.0, 1.0], [0.6, 2.4]], [1.0, 0.3], down=[0.6, -0.8], on_floor=[True, False])
    load = gn.weights.point_load(pk, [0.0])
    # independent check: the ray through (0, 0) along down; the entry point highest
    # against gravity wins
    hits = []
    for i in range(2):
        c, rr = pk.centres[i], pk.radii[i]
        g = np.asarray(pk.down)
        t = (c - [0.0, 0.0]) @ g
        d2 = np.sum((c - t * g) ** 2)
        if d2 <= rr**2:
            hits.append((-(t - np.sqrt(rr**2 - d2)), i))  # height of the entry point
    assert load.argmax() == max(hits)[1]
