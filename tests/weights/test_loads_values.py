"""External loads on polydisperse grains at different heights: values, not only supports.

Identical disks in a row cannot tell a load that follows each grain's exposed
width (or its top at a point) from one that does not, so every case here uses
grains of different radii at different heights, with the expected loads worked
out by hand from the geometry (gravity along the default ``down``, -z).
"""

import numpy as np
import pytest

import granet as gn

# Four disks (x, z, r) whose shadows on the horizontal axis are
#   A [-1, 1], B [1, 5], D [4, 6], C [6.5, 7.5];
# D lies wholly above B (D's bottom 8 > B's top 7), so B is exposed on [1, 4] only.
DISKS = np.array([[0.0, 0.0, 1.0],    # A
                  [3.0, 5.0, 2.0],    # B
                  [7.0, -1.0, 0.5],   # C
                  [5.0, 9.0, 1.0]])   # D
EXPOSED = np.array([2.0, 3.0, 1.0, 2.0])  # exposed widths of A, B, C, D


def disks(rows=DISKS, **kw):
    rows = np.asarray(rows, float)
    return gn.Packing(rows[:, :2], rows[:, 2], **kw)


def test_pressure_is_proportional_to_each_grains_exposed_width():
    pk = disks()
    p = gn.weights.pressure(pk, total=8.0, resolution=0.02)
    # ray spacing 0.01: each exposed interval is counted to within one ray
    np.testing.assert_allclose(p, 8.0 * EXPOSED / EXPOSED.sum(), atol=0.02)
    assert p.sum() == pytest.approx(8.0, rel=1e-12)


def test_pressure_on_spheres_is_proportional_to_projected_area():
    # two spheres whose shadows do not overlap: loads ∝ π r²
    pk = gn.Packing([[0.0, 0.0, 0.0], [4.0, 0.0, 3.0]], [1.0, 2.0])
    p = gn.weights.pressure(pk, total=5.0, resolution=0.05)
    np.testing.assert_allclose(p, [1.0, 4.0], rtol=0.02)


def test_pressure_counts_a_covered_grain_only_where_it_is_exposed():
    # a small disk right above the centre of a large one hides the chord it covers
    pk = disks([[0.0, 0.0, 2.0], [0.0, 3.0, 0.5]])
    p = gn.weights.pressure(pk, total=1.0, resolution=0.02)
    np.testing.assert_allclose(p, [3.0 / 4.0, 1.0 / 4.0], atol=0.01)


@pytest.mark.parametrize("interval, expected", [
    ((-1.0, 3.0), {0: 2.0, 1: 2.0}),          # all of A and B's part [1, 3]
    ((2.0, 7.5), {1: 2.0, 3: 2.0, 2: 1.0}),   # B [2, 4], all of D and of C
    ((-0.5, 0.5), {0: 1.0}),                   # inside A alone
    ((0.1, 1.6), {0: 0.9, 1: 0.6}),            # not multiples of the default ray spacing
])
def test_strip_load_covers_its_whole_width_pro_rata(interval, expected):
    pk = disks()
    s = gn.weights.strip_load(pk, interval, total=1.0, resolution=0.02)
    want = np.zeros(pk.n)
    for i, width in expected.items():
        want[i] = width
    want /= want.sum()
    np.testing.assert_allclose(s, want, atol=0.01)


def test_periodic_strip_load_wraps_across_the_box():
    # box 12: the strip [10, 14] is [10, 12] ∪ [0, 2]; disks E at x 1 (r 1), F at x 11 (r 1)
    # and G at x 6 (r 1.5), outside the strip
    pk = disks([[1.0, 0.0, 1.0], [6.0, 2.0, 1.5], [11.0, 1.0, 1.0]], box=[12.0])
    s = gn.weights.strip_load(pk, (10.0, 14.0), total=3.0, resolution=0.02)
    # exposed inside the strip: E on [0, 2], F on [10, 12]: equal widths
    np.testing.assert_allclose(s, [1.5, 0.0, 1.5], atol=0.03)


def test_point_load_picks_the_grain_with_the_highest_top_at_the_point():
    # At x = 1.9 the big disk's chord is [-0.62, 0.62]; the small one's is [-1.22, -0.78]:
    # the small one has the higher *bottom* (-1.3 > -2) but the lower top under the point.
    pk = disks([[0.0, 0.0, 2.0], [2.1, -1.0, 0.3]])
    assert gn.weights.point_load(pk, 1.9, total=2.0).tolist() == [2.0, 0.0]


def test_point_load_uses_the_top_under_the_point_not_the_grains_summit():
    # The big disk's summit (z 2) is higher than the small disk's (z 1.35), but at
    # x = 2 the big disk's top is at 0 while the small one's is at 0.6 + 0.27.
    pk = disks([[0.0, 0.0, 2.0], [2.7, 0.6, 0.75]])
    assert gn.weights.point_load(pk, 2.0, total=1.0).tolist() == [0.0, 1.0]
    # and far from the small disk the big one carries it
    assert gn.weights.point_load(pk, 0.5, total=1.0).tolist() == [1.0, 0.0]


def test_point_load_in_3d_picks_the_highest_sphere_top():
    # Sphere 0 (r 2, centre height 0) and sphere 1 (r 0.5, centre height 2.6) with the
    # point (1.5, 0) under both: tops sqrt(4 - 2.25) = 1.32 and 2.6 + 0.5 = 3.1.
    pk = gn.Packing([[0.0, 0.0, 0.0], [1.5, 0.0, 2.6]], [2.0, 0.5])
    assert gn.weights.point_load(pk, [1.5, 0.0]).tolist() == [0.0, 1.0]
    # at (-1, 0) sphere 1 is not under the point
    assert gn.weights.point_load(pk, [-1.0, 0.0]).tolist() == [1.0, 0.0]


def test_point_load_on_overlapping_grains_picks_the_highest_top():
    # Overlapping grains (as in DEM or image data): at x = 1.9 the small disk's chord
    # [-0.4, 0.4] lies inside the big one's [-0.62, 0.62]; the big one's top is higher
    # although the small one's chord bottom is.
    pk = disks([[0.0, 0.0, 2.0], [2.2, 0.0, 0.5]])
    assert gn.weights.point_load(pk, 1.9).tolist() == [1.0, 0.0]
    # at x = 2.4 only the small disk is under the point
    assert gn.weights.point_load(pk, 2.4).tolist() == [0.0, 1.0]


def test_defaults_total_one_and_resolution_half():
    pk = disks()
    assert gn.weights.pressure(pk).sum() == pytest.approx(1.0, rel=1e-12)
    # default resolution 0.5 · r_min: rays every 0.25 from -0.875, so the strip
    # (0.1, 1.6) holds 4 rays over A and 2 over B (the exact widths are 0.9 and 0.6)
    np.testing.assert_allclose(gn.weights.strip_load(pk, (0.1, 1.6)), [4 / 6, 2 / 6, 0, 0], rtol=1e-12)


def test_rays_on_the_strip_edges_count():
    # rays at -0.875 + 0.25 k: the closed strip [0.125, 1.125] holds four rays over A, one over B
    pk = disks()
    np.testing.assert_allclose(gn.weights.strip_load(pk, (0.125, 1.125)), [0.8, 0.2, 0, 0], rtol=1e-12)
    # periodic: rays at 0.25 + 0.5 k (box 12, r_min 1); [10.25, 12.25] wraps to the ray at 0.25
    pk = disks([[1.0, 0.0, 1.0], [6.0, 2.0, 1.5], [11.0, 1.0, 1.0]], box=[12.0])
    np.testing.assert_allclose(gn.weights.strip_load(pk, (10.25, 12.25)), [0.2, 0, 0.8], rtol=1e-12)


def test_strip_without_rays_is_a_point_load_at_its_middle():
    # no ray falls in the zero-width strip at 4.5: the load goes to the top grain there (D)
    pk = disks()
    assert gn.weights.strip_load(pk, (4.5, 4.5), total=3.0).tolist() == [0, 0, 0, 3.0]
    assert gn.weights.strip_load(pk, (2.9, 2.95), total=2.0).tolist() == [0, 2.0, 0, 0]
    with pytest.raises(gn.InputError, match=r"strip interval must have lo <= hi, got \(2, 1\)"):
        gn.weights.strip_load(pk, (2, 1))


def test_point_load_at_a_grains_rim_loads_it():
    pk = disks([[0.0, 0.0, 1.0], [5.0, 0.0, 0.5]])
    assert gn.weights.point_load(pk, 1.0).tolist() == [1.0, 0.0]   # d² = r² exactly
    assert gn.weights.point_load(pk, 5.5).tolist() == [0.0, 1.0]
    with pytest.raises(gn.InputError, match=r"no grain lies under the point \[5.8\]"):
        gn.weights.point_load(pk, 5.8)   # 0.8 from a disk of radius 0.5


def test_point_load_across_a_periodic_boundary():
    # box 10: the point at x 0.3 is 0.8 from the disk centred at 9.5 (its image at -0.5)
    pk = disks([[9.5, 1.0, 1.0], [3.0, 1.0, 1.0]], box=[10.0])
    assert gn.weights.point_load(pk, 0.3).tolist() == [1.0, 0.0]
    # 3D with one periodic and one open axis
    pk = gn.Packing([[9.5, 5.0, 1.0], [3.0, 5.0, 1.0]], 1.0, box=[10.0, np.inf])
    assert gn.weights.point_load(pk, [0.3, 5.0]).tolist() == [1.0, 0.0]
    with pytest.raises(gn.InputError, match=r"no grain lies under the point \[0.3, 7.0\]"):
        gn.weights.point_load(pk, [0.3, 7.0])


def test_point_load_on_small_overlapping_grains_orders_by_the_top_at_the_point():
    # both chords shorter than 1: the lower-centred grain still has the higher top there
    pk = disks([[0.0, 0.0, 0.9], [0.85, 0.5, 0.9]])
    assert gn.weights.point_load(pk, 0.0).tolist() == [1.0, 0.0]    # tops 0.9 and 0.796


def test_bad_positions_and_coarse_rays_are_named():
    pk = disks()
    with pytest.raises(gn.InputError, match=r"position needs 1 (finite )?horizontal coordinates, got \[1.0, 2.0\]"):
        gn.weights.point_load(pk, [1.0, 2.0])
    pk3 = gn.Packing([[0.0, 0.0, 0.0]], 1.0)
    with pytest.raises(gn.InputError, match=r"position needs 2 (finite )?horizontal coordinates, got \[1.0\]"):
        gn.weights.point_load(pk3, 1.0)
    # a single grain under rays 3 radii apart is hit by one ray: it carries all the pressure
    one = disks([[0.0, 0.0, 1.0]])
    assert gn.weights.pressure(one, total=2.0, resolution=3.0).tolist() == [2.0]


def test_strip_axis_must_be_horizontal():
    with pytest.raises(gn.InputError, match=r"axis must be a horizontal axis \(0..0\), got 1"):
        gn.weights.strip_load(disks(), (0.0, 1.0), axis=1)
    pk3 = gn.Packing([[0.0, 0.0, 0.0], [3.0, 0.0, 0.0]], 1.0)
    with pytest.raises(gn.InputError, match=r"axis must be a horizontal axis \(0..1\), got 2"):
        gn.weights.strip_load(pk3, (0.0, 1.0), axis=2)
    # along the second horizontal axis of a 3D packing both spheres lie over [-0.5, 0.5]
    np.testing.assert_allclose(gn.weights.strip_load(pk3, (-0.5, 0.5), axis=1), [0.5, 0.5], rtol=1e-12)


@pytest.mark.parametrize("load", [
    lambda pk, total: gn.weights.pressure(pk, total=total),
    lambda pk, total: gn.weights.strip_load(pk, (-1.0, 8.0), total=total),
    lambda pk, total: gn.weights.point_load(pk, 0.0, total=total),
], ids=["pressure", "strip_load", "point_load"])
def test_total_is_any_number_at_least_zero(load):
    pk = disks()
    # a total below 1 is a valid load; it is distributed as the unit load scaled
    np.testing.assert_allclose(load(pk, 0.25), 0.25 * load(pk, 1.0), rtol=1e-15)
    assert load(pk, 0.25).sum() == pytest.approx(0.25, rel=1e-12)
    assert load(pk, 0.0).tolist() == [0.0] * pk.n
    with pytest.raises(gn.InputError, match=r"^total \(load\) must be >= 0, got -0.5$"):
        load(pk, -0.5)


def test_pressure_gives_a_hidden_last_grain_zero():
    # the small last disk lies wholly under the big one: every ray meets the big one first
    pk = disks([[0.0, 5.0, 2.0], [0.0, 0.0, 0.5]])
    assert gn.weights.pressure(pk, total=3.0).tolist() == [3.0, 0.0]


def test_pressure_without_a_ray_on_a_grain_is_an_error():
    # rays 200 apart: the single ray, midway between the two disks (x = 50), meets neither
    pk = disks([[0.0, 0.0, 1.0], [100.0, 0.0, 1.0]])
    with pytest.raises(gn.InputError, match="^no grain is exposed at the top surface$"):
        gn.weights.pressure(pk, resolution=200.0)


def line_columns(left, right, step):
    """The ray grid along an open axis: centred on the shadow [left, right] (granet.top_surface)."""
    m = int(np.ceil((right - left) / step))
    return 0.5 * (left + right) - 0.5 * (m - 1) * step + step * np.arange(m)


@pytest.mark.parametrize("chunk", [None, 1, 5])
def test_3d_strip_without_rays_is_a_line_load_along_its_middle(monkeypatch, chunk):
    if chunk is not None:  # the search along the line in chunks of points gives the same loads
        monkeypatch.setattr(gn.weights._loads, "_CHUNK", chunk)
    # spheres r 1 at x 0 and r 2 at x 5 (centres at y 0); rays every 0.05 along x over the
    # shadow [-1, 7]; the line y = 0.1 crosses sphere 0 where x² + 0.01 <= 1 and sphere 1
    # where (x - 5)² + 0.01 <= 4: each takes the load of the ray columns it covers there
    pk = gn.Packing([[0.0, 0.0, 0.0], [5.0, 0.0, 0.0]], [1.0, 2.0])
    x = line_columns(-1.0, 7.0, 0.05)
    cover = np.array([np.sum(x**2 + 0.01 <= 1), np.sum((x - 5) ** 2 + 0.01 <= 4)], float)
    assert cover.tolist() == [40, 80]  # about the chords 2 sqrt(0.99) and 2 sqrt(3.99)
    s = gn.weights.strip_load(pk, (0.1, 0.1), total=3.0, axis=1, resolution=0.05)
    np.testing.assert_allclose(s, 3.0 * cover / cover.sum(), rtol=1e-12)
    # the line y = 1.5 passes over sphere 0: all on sphere 1
    assert gn.weights.strip_load(pk, (1.5, 1.5), total=3.0, axis=1, resolution=0.05).tolist() == [0.0, 3.0]
    # along axis 0, the line x = 0.1 crosses only the small sphere
    assert gn.weights.strip_load(pk, (0.1, 0.1), axis=0).tolist() == [1.0, 0.0]
    # the line y = 2.5 misses both
    with pytest.raises(gn.InputError, match=r"no grain lies under the strip \(2.5, 2.5\) \(along axis 1\)"):
        gn.weights.strip_load(pk, (2.5, 2.5), axis=1)
