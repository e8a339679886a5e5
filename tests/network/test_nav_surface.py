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
