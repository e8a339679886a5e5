"""floor="auto" on flat floors whose grains do not overlap each other (issue: 1 of 23 found).

Grains of generated or measured packings sink into a flat wall by different
amounts (0-3 % of r here) while no two grains overlap, so the grain-grain
overlap scale is 0. The references are the constructions themselves: the
grains put on the floor, independent of the code under test.
"""

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import granet as gn


def sunk(pk, rng, depth=0.03):
    """A generated deposition's centres with its floor grains sunk by U(0, depth) r into the floor."""
    x = pk.centres.copy()
    fl = np.asarray(pk.on_floor)
    x[fl, -1] -= rng.uniform(0.0, depth, fl.sum()) * pk.radii[fl]
    return x, fl


def row_with_a_pile(seed, n=23, depth=0.03):
    """A row of n polydisperse disks on the floor y = 0, sunk U(0, depth) r, neighbours apart
    by a random gap (no overlap), a disk nestled on each pair, and random non-overlapping disks
    above (random sequential addition). Returns centres, radii and the floor flags."""
    g = np.random.default_rng(seed)
    r = g.uniform(0.8, 1.2, n)
    x = np.cumsum(np.r_[0.0, (r[:-1] + r[1:]) * (1.0 + g.uniform(0.0, 0.2, n - 1))])
    row = np.column_stack([x, r * (1.0 - g.uniform(0.0, depth, n))])
    top, rt = [], []
    for k in range(n - 1):
        a, b, rk = row[k], row[k + 1], g.uniform(0.8, 1.2)
        # the disk touching both neighbours (circle intersection), above them
        d = np.linalg.norm(b - a)
        ra, rb = r[k] + rk, r[k + 1] + rk
        t = (ra**2 - rb**2 + d**2) / (2 * d)
        e = (b - a) / d
        p = a + t * e + np.sqrt(ra**2 - t**2) * np.array([-e[1], e[0]])
        top.append(p)
        rt.append(rk)
    centres, radii = np.vstack([row, top]), np.r_[r, rt]
    lo, hi = centres[:, 0].min(), centres[:, 0].max()
    while radii.size < 3 * n:  # random disks above, none overlapping
        c = np.array([g.uniform(lo, hi), g.uniform(3.0, 12.0)])
        rc = g.uniform(0.8, 1.2)
        if np.all(np.linalg.norm(centres - c, axis=1) >= radii + rc):
            centres, radii = np.vstack([centres, c]), np.r_[radii, rc]
    return centres, radii, np.arange(radii.size) < n


def permuted(x, r, flags, seed):
    """The same packing with the rows in random order and random distinct ids."""
    g = np.random.default_rng(seed)
    p = g.permutation(r.size)
    ids = g.choice(10 * r.size, r.size, replace=False) + 1000
    return x[p], r[p], flags[p], ids


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_auto_finds_a_generated_floor_sunk_by_up_to_3_percent(dim, seed):
    pk, _ = gn.generate.deposition(300, dim=dim, radii=(0.8, 1.2), seed=seed)
    x, fl = sunk(pk, np.random.default_rng(seed))
    assert fl.sum() >= 10
    x, r, fl, ids = permuted(x, pk.radii, fl, seed)
    got = gn.Packing(x, r, ids=ids, box=pk.box)
    assert (got.on_floor == fl).all(), got.floor_policy
    assert got.floor_policy.startswith("auto")
    # image coordinates: the vertical axis mirrored, gravity along +axis, the floor at the largest
    down = np.zeros(dim)
    down[-1] = 1.0
    img = gn.Packing(x * np.r_[np.ones(dim - 1), -1.0], r, ids=ids, box=pk.box, down=down)
    assert (img.on_floor == fl).all()


@pytest.mark.parametrize("seed", [3, 4])
def test_auto_finds_a_row_of_23_on_a_flat_floor(seed):
    x, r, fl, ids = permuted(*row_with_a_pile(seed), seed)
    pk = gn.Packing(x, r, ids=ids)
    assert pk.on_floor.sum() == 23 and (pk.on_floor == fl).all()
    img = gn.Packing(x * [1.0, -1.0], r, ids=ids, down=(0, 1))
    assert (img.on_floor == fl).all()
    # the overlap scale alone (no break) finds fewer: the reported case
    assert gn.Packing(x, r, floor="lowest").on_floor.sum() == 1


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10**6), depth=st.floats(0.0, 0.03), n=st.integers(2, 30))
def test_auto_floor_is_the_row_whatever_the_sinking(seed, depth, n):
    x, r, fl = row_with_a_pile(seed, n=n, depth=depth)
    assert (gn.Packing(x, r).on_floor == fl).all()


def test_a_ragged_bottom_without_a_break_is_not_a_floor():
    """Bottoms spread evenly over half a radius (no break): only the overlap rule applies, here
    the lowest grain."""
    n = 20
    x = np.column_stack([np.arange(n) * 2.5, 1.0 + np.linspace(0.0, 0.5, n)])
    pk = gn.Packing(x, 1.0)
    assert pk.on_floor.tolist() == [True] + [False] * (n - 1)
    assert "overlap scale" in pk.floor_policy


@pytest.mark.parametrize("name", ["deposition-2d", "deposition-3d", "bidisperse-2d", "qmodel-2d"])
def test_auto_on_the_bundled_datasets_is_their_recorded_floor(name):
    pk, _ = gn.datasets.load(name)
    again = gn.Packing(pk.centres, pk.radii, box=pk.box, down=pk.down)
    assert (again.on_floor == pk.on_floor).all()
