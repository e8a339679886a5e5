"""Under the packing or outside it: :class:`Shadows` against its definition, point by point.

A point p is under the packing when some grain i has a horizontal distance
h < r_i + rho to the vertical through p (minimum image along periodic axes)
and x_{i,D} + sqrt((r_i + rho)^2 - h^2) > p_D. The reference below tests
every grain for every point (no grid).
"""

import numpy as np
import pytest

from granet.network._nav_surface import Shadows


def under_brute(x, r, box, rho, p):
    reach = r + (r.mean() if rho is None else rho)
    d = p[:, None, :-1] - x[None, :, :-1]
    if box is not None:
        for a, L in enumerate(box):
            if np.isfinite(L):
                d[..., a] -= np.round(d[..., a] / L) * L
    h2 = (d * d).sum(axis=-1)
    top = x[:, -1] + np.sqrt(np.maximum(reach**2 - h2, 0.0))
    return ((h2 < reach**2) & (top > p[:, None, -1])).any(axis=1)


def heap(n, dim, seed, box=None):
    """Grains piled unevenly (a rough free surface with gaps), radii 0.3-1.2."""
    g = np.random.default_rng(seed)
    width = 12.0
    x = g.uniform(0.0, width, (n, dim))
    x[:, -1] = g.uniform(0.0, 4.0, n) * (1.0 + np.sin(x[:, 0]))  # valleys and peaks
    if box is not None:  # some centres outside the period: Shadows wraps them
        x[: n // 4, 0] += box[0]
        x[n // 4: n // 2, 0] -= box[0]
    return x, g.uniform(0.3, 1.2, n)


def probe_points(x, r, m, seed):
    g = np.random.default_rng(seed + 100)
    lo, hi = x.min(axis=0) - 3.0, x.max(axis=0) + 3.0  # also beside the heap and above it
    hi[-1] += 3.0
    return g.uniform(lo, hi, (m, x.shape[1]))


@pytest.mark.parametrize("dim, box", [(2, None), (2, [12.0]), (3, None), (3, [12.0, np.inf]),
                                      (3, [12.0, 9.0])])
@pytest.mark.parametrize("rho", [None, 0.05, 1.5])
def test_under_is_the_definition(dim, box, rho):
    x, r = heap(60 if dim == 2 else 150, dim, seed=dim, box=box)
    p = probe_points(x, r, 4000, seed=dim)
    got = Shadows(x, r, box, probe=rho).under(p)
    want = under_brute(x, r, box, rho, p)
    assert 0.1 < want.mean() < 0.9  # both kinds of points, many of each
    assert np.array_equal(got, want)


def test_points_just_above_and_below_a_lone_grain():
    """One grain of radius 1 at height 2, probe 0.5: stopped below 2 + sqrt(2.25 - h^2)."""
    s = Shadows(np.array([[0.0, 2.0]]), np.array([1.0]), probe=0.5)
    h = np.array([0.0, 0.0, 1.2, 1.2, 1.49, 1.51, -1.2])
    top = 2.0 + np.sqrt(np.maximum(2.25 - h * h, 0.0))
    z = np.array([top[0] - 1e-9, top[1] + 1e-9, top[2] - 1e-9, top[3] + 1e-9, 2.0, 2.0,
                  top[6] - 1e-9])
    assert s.under(np.column_stack([h, z])).tolist() == [True, False, True, False, True, False,
                                                         True]



def cell_lists(s):
    """The grains each cell of the shadow grid lists, cell by cell (k = u * ny + v)."""
    indptr, grains = s._args[-2], s._args[-1]
    return [grains[indptr[k]:indptr[k + 1]].tolist() for k in range(indptr.size - 1)]


@pytest.mark.parametrize("scale", [1.0, 1e-4])
def test_a_cell_stops_listing_under_a_grain_that_covers_it_2d(scale):
    """Grain A (reach 2, at 0) covers the middle cell; B (reach 1, at x = 1.2) lies in A's shadow there.

    Radii 1.5 (A) and 0.5 (B), probe 0.5: reaches 2 and 1, cells of side 1.5 from
    x = -2: [-2, -0.5], [-0.5, 1], [1, 2.5] (one thin cell across). Over the middle cell
    A stops the probe everywhere above sqrt(4 - 1^2) = 1.732 (farthest corner at |x| = 1),
    above B's top 0.65 + 1 = 1.65, so the cell lists A alone; over the right cell (2.5
    from A at its far end) A covers nothing and both are listed; B misses the left cell
    (1.7 away). B comes first by index, by bottom (-0.35 > -2) and by x + reach
    (2.2 > 2): only the highest-reach-first order prunes it. A thin cell 1.5 wide (or,
    in units of 1e-4, a width of 1e-6 / side) would lower A's cover below 1.65.
    """
    x = np.array([[1.2, 0.65], [0.0, 0.0]]) * scale
    r = np.array([0.5, 1.5]) * scale
    s = Shadows(x, r, probe=0.5 * scale)
    assert cell_lists(s) == [[1], [1], [1, 0]]
    p = np.column_stack([np.linspace(-2.5, 3.0, 56), np.tile([0.5, 1.6, 1.7, 1.8], 14)]) * scale
    assert np.array_equal(s.under(p), under_brute(x, r, None, 0.5 * scale, p))


def test_a_cell_stops_listing_under_a_grain_that_covers_it_3d():
    """As in 2D, B at (1.2, 1.2): A (reach 2) covers the middle cell [-0.5, 1]^2 above
    sqrt(4 - 2) = 1.414, above B's top 0.25 + 1 = 1.25; B comes first by index, bottom,
    x + reach and y + reach."""
    x = np.array([[1.2, 1.2, 0.25], [0.0, 0.0, 0.0]])
    r = np.array([0.5, 1.5])
    s = Shadows(x, r, probe=0.5)
    lists = cell_lists(s)
    assert lists[4] == [1]  # the middle cell (u, v) = (1, 1)
    # B meets the cells with u, v in {1, 2} and no other, the middle one pruned
    assert [k for k in range(9) if 0 in lists[k]] == [5, 7, 8]
    g = np.random.default_rng(5)
    p = g.uniform([-2.5, -2.5, -1.0], [2.5, 2.5, 2.5], (400, 3))
    assert np.array_equal(s.under(p), under_brute(x, r, None, 0.5, p))
