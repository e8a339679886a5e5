"""Invariants of the drawing geometry and of the command-line spellings (hypothesis)."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from hypothesis import example, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

import granet as gn  # noqa: E402
import granet.plot as gp  # noqa: E402
from granet.report import parse_load, parse_rule  # noqa: E402

finite = st.floats(-50, 50, allow_nan=False, allow_infinity=False)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), position=st.floats(-5, 25), periodic=st.booleans())
def test_slice_shows_exactly_the_grains_cut_by_the_plane(seed, position, periodic):
    g = np.random.default_rng(seed)
    n = 30
    x = g.uniform(0, 20, (n, 3))
    r = g.uniform(0.3, 2.0, n)
    box = (20.0, 20.0) if periodic else None
    pk = gn.Packing(x, r, box=box)
    shown, xy, rr = gp.view(pk, "slice", axis=0, position=position)
    d = x[:, 1] - position
    if periodic:
        d = d - 20.0 * np.round(d / 20.0)
    np.testing.assert_array_equal(shown, np.flatnonzero(np.abs(d) < r))
    # Pythagoras: section radius² + distance² = radius²
    np.testing.assert_allclose(rr**2 + d[shown] ** 2, r[shown] ** 2, rtol=1e-9, atol=1e-12)
    assert np.all(rr > 0) and np.all(rr <= r[shown])
    np.testing.assert_array_equal(xy, x[shown][:, [0, 2]])


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), width=st.floats(5, 40))
def test_segments_are_minimum_image_bonds(seed, width):
    g = np.random.default_rng(seed)
    n = 25
    pk = gn.Packing(np.column_stack([g.uniform(0, width, n), g.uniform(0, 10, n)]), 0.5,
                    box=(width,))
    a, b = g.integers(0, n, 40), g.integers(0, n, 40)
    seg, keep = gp._common.segments(pk, a, b)
    assert keep.all()
    np.testing.assert_allclose(seg[:, 0], pk.centres[a])
    v = seg[:, 1] - seg[:, 0]
    assert np.all(np.abs(v[:, 0]) <= width / 2 + 1e-9)          # never across the whole box
    np.testing.assert_allclose(v[:, 1], pk.centres[b, 1] - pk.centres[a, 1])
    # the end point is an image of b: same height, horizontal offset a multiple of the period
    k = (seg[:, 1, 0] - pk.centres[b, 0]) / width
    np.testing.assert_allclose(k, np.round(k), atol=1e-9)


@settings(max_examples=25, deadline=None)
@given(f=st.lists(st.floats(0.0, 1e6, allow_nan=False), min_size=1, max_size=30),
       width=st.floats(0.5, 10))
@example(f=[5e-324], width=1.0)
@example(f=[0.0, 5e-324], width=0.5)
def test_force_segments_scale_monotonically(f, width):
    n = len(f) + 1
    T = gn.Transmission.from_arrays(n, np.arange(1, n), np.zeros(n - 1, np.int64), np.ones(n - 1),
                                    w0=np.r_[0.0, f])
    pk = gn.Packing(np.column_stack([np.arange(n) * 3.0, np.r_[0.0, np.ones(n - 1) * 2]]), 1.0)
    res = gn.propagate(T)
    ax = gp.force_chains(pk, res, width=width, colorbar=False)
    if max(f) == 0:
        assert len(ax.collections) == 1          # nothing carries weight: disks only
    else:
        lc = ax.collections[1]
        ff = np.asarray(lc.get_array())
        lw = np.asarray(lc.get_linewidths())
        np.testing.assert_allclose(np.sort(ff), np.sort(f))
        # ratio first, as the code does: width * 5e-324 underflows to 0 before the division
        np.testing.assert_allclose(lw, 0.2 + width * (ff / max(f)))
    plt.close("all")


@given(lo=finite, hi=finite, total=st.floats(1e-3, 1e6))
def test_strip_and_point_spellings_round_trip(lo, hi, total):
    assert parse_load(f"strip:{lo!r},{hi!r}:{total!r}") == ("strip", (lo, hi), total)
    assert parse_load(f"point:{lo!r}:{total!r}") == ("point", (lo,), total)
    assert parse_load(f"point:{lo!r},{hi!r}") == ("point", (lo, hi), 1.0)
    assert parse_load(f"pressure:{total!r}") == ("pressure", (), total)


@given(a=st.floats(1e-6, 1e6))
def test_dirichlet_spelling_round_trips(a):
    assert parse_rule(f"dirichlet:{a!r}") == ("dirichlet", a)
