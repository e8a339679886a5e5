"""Point loads under a tilted gravity, checked against independent constructions.

A tilted ray through the horizontal point ``p`` (on the plane where the
vertical coordinate is 0) is a vertical ray of the packing rotated so that
``down`` becomes -z; in a periodic box it meets the same grain as in the open
packing made of the periodic images, however far the ray drifts sideways over
the packing's height. Both references go through granet's open-packing path
with the default ``down``, not through the periodic wrap under test.
"""

import itertools

import numpy as np
import pytest

import granet as gn

DOWN_2D = np.array([0.6, -0.8])


def loaded(load):
    """The one grain a point load puts its force on."""
    (i,) = np.flatnonzero(load)
    return int(i)


def test_the_tilted_ray_passes_through_p_at_height_zero():
    # the ray through (p, 0) along (0.6, -0.8) is at x = p - 0.75 z: through the small
    # grain A at (-3, 4) for p = 0 and through B at (1.5, -2) below it; A meets it first
    pk = gn.Packing([[-3.0, 4.0], [1.5, -2.0]], [0.2, 0.5], down=DOWN_2D, floor=None)
    assert gn.weights.point_load(pk, 0.0, total=2.0).tolist() == [2.0, 0.0]
    # a ray through (p, 0) with p = 0.75 (x = 0.75 - 0.75 z) misses A by 0.75 · 0.8 = 0.6 > 0.2
    # and B by 0.6 > 0.5: nothing is under it
    with pytest.raises(gn.InputError, match=r"no grain lies under the point \[0.75\]"):
        gn.weights.point_load(pk, 0.75)
    # p = 0.5 misses A (0.4 > 0.2 from its centre) and meets B (0.4 < 0.5)
    assert gn.weights.point_load(pk, 0.5).tolist() == [0.0, 1.0]


def rotation_to_upright(g):
    """The rotation R (2D) with R g = (0, -1)."""
    return np.array([[-g[1], g[0]], [-g[0], -g[1]]])


def test_tilted_point_load_equals_the_vertical_one_on_the_rotated_packing():
    rng = np.random.default_rng(5)
    n = 60
    x = np.column_stack([rng.uniform(0, 20, n), rng.uniform(0, 15, n)])
    r = rng.uniform(0.3, 1.2, n)
    tilted = gn.Packing(x, r, down=DOWN_2D, floor=None)
    R = rotation_to_upright(DOWN_2D)
    upright = gn.Packing(x @ R.T, r, floor=None)
    hits = 0
    for p in np.linspace(-10.0, 30.0, 81):
        # R maps (p, 0) to (0.8 p, -0.6 p): the vertical ray at x = 0.8 p
        try:
            want = loaded(gn.weights.point_load(upright, 0.8 * p))
        except gn.InputError:
            with pytest.raises(gn.InputError, match="no grain lies under"):
                gn.weights.point_load(tilted, p)
            continue
        assert loaded(gn.weights.point_load(tilted, p)) == want, p
        hits += 1
    assert hits > 40  # most rays meet a grain: the comparison is not vacuous


def images(x, r, box, reps):
    """The open packing of the periodic images x + k·box, |k| <= reps along each periodic axis;
    image m is grain m % n."""
    box = np.asarray(box, float)
    per = np.flatnonzero(np.isfinite(box))
    shifts = []
    for ks in itertools.product(range(-reps, reps + 1), repeat=per.size):
        s = np.zeros(x.shape[1])
        s[per] = np.asarray(ks) * box[per]
        shifts.append(s)
    return np.concatenate([x + s for s in shifts]), np.tile(r, len(shifts))


@pytest.mark.parametrize("dim, box, down", [
    (2, [10.0], [0.6, -0.8]),
    (2, [7.0], [-0.45, -0.7]),                    # drifting left, not unit (normalised)
    (3, [10.0, 12.0], [0.3, -0.5, -0.8]),         # both horizontal axes periodic, different drifts
    (3, [10.0, np.inf], [0.4, 0.5, -0.7]),        # one periodic, one open axis
])
def test_tilted_periodic_point_load_equals_the_open_packing_of_images(dim, box, down):
    # grains up to 30 high: over that height the ray drifts by up to ~2 periods sideways,
    # so the wrap must follow the ray to each grain's height
    rng = np.random.default_rng(dim)
    n = 40 if dim == 2 else 100
    lo = np.zeros(dim)
    hi = np.r_[np.where(np.isfinite(box), box, 12.0), 30.0]
    x = rng.uniform(lo, hi, (n, dim))
    r = rng.uniform(0.4, 1.0, n)
    periodic = gn.Packing(x, r, box=box, down=down, floor=None)
    big_x, big_r = images(periodic.centres, r, box, reps=5)
    ref = gn.Packing(big_x, big_r, down=down, floor=None)
    hits = 0
    # points beyond the box on the periodic axes, over the grains on the open one
    for p in rng.uniform(np.where(np.isfinite(box), -3.0, 1.0), np.where(np.isfinite(box), 15.0, 11.0),
                         (60, dim - 1)):
        try:
            want = loaded(gn.weights.point_load(ref, p)) % n
        except gn.InputError:
            with pytest.raises(gn.InputError, match="no grain lies under"):
                gn.weights.point_load(periodic, p)
            continue
        assert loaded(gn.weights.point_load(periodic, p)) == want, p
        hits += 1
    assert hits > 10  # enough rays meet a grain for the comparison to mean something
