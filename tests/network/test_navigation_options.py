"""navigation_map's options by hand: max_gap's default and bound, C = K, the progress stages.

Two grains of radius 1 on the floor with surface gap g: the pair is kept when
g <= max_gap, and a far pair when its face vertex, on the floor between the
grains, is under the packing, i.e. when a probe of the mean radius (diameter 2)
cannot pass between them: g < 2.
"""

import warnings

import numpy as np
import pytest

import granet as gn


def two(gap):
    return gn.Packing([[0.0, 1.0], [2.0 + gap, 1.0]], 1.0)


@pytest.mark.parametrize("gap", [1.99, 2.01])
def test_default_max_gap_is_the_mean_diameter(gap):
    want = [[0, 1]] if gap <= 2.0 else []
    for method in ("set", "delaunay", "radical"):
        C = gn.navigation_map(two(gap), method=method)
        assert C.pairs.tolist() == want
        assert C.attrs["gap"] == pytest.approx([gap] * len(want), abs=1e-12)


def test_max_gap_zero_is_allowed_and_the_face_vertex_decides():
    touching = gn.navigation_map(two(0.0), method="set", max_gap=0.0)
    assert touching.pairs.tolist() == [[0, 1]] and touching.attrs["gap"][0] == 0.0
    for method in ("set", "delaunay", "radical"):  # a probe of diameter 2 cannot pass 1.99
        assert gn.navigation_map(two(1.99), method=method, max_gap=0.0).pairs.tolist() == [[0, 1]]
        assert gn.navigation_map(two(2.01), method=method, max_gap=0.0).pairs.tolist() == []
        assert gn.navigation_map(two(2.01), method=method, max_gap=2.02).pairs.tolist() == [[0, 1]]



@pytest.mark.parametrize("gap", [2.5, 3.0])
def test_a_gap_of_exactly_max_gap_is_kept(gap):
    """max_gap bounds the gap inclusively: a pair whose gap equals it (exact in binary) is kept,
    though as a far pair it would go (a probe of diameter 2 passes a gap of 2.5 or 3)."""
    for method in ("set", "delaunay", "radical"):
        C = gn.navigation_map(two(gap), method=method, max_gap=gap)
        assert C.pairs.tolist() == [[0, 1]] and C.attrs["gap"][0] == gap
        assert gn.navigation_map(two(gap), method=method, max_gap=gap - 0.25).pairs.tolist() == []

def test_method_contacts_is_k_with_its_gaps():
    pk = gn.Packing([[0.0, 0.0], [1.5, 0.0], [0.0, 5.0]], [1.0, 0.6, 0.5])
    K = gn.Contacts(3, [[0, 1], [0, 2]], packing=pk)
    C = gn.navigation_map(pk, contacts=K, method="contacts")
    assert C.pairs.tolist() == [[0, 1], [0, 2]]
    assert C.attrs["gap"].tolist() == pytest.approx([-0.1, 3.5], abs=1e-12)
    assert isinstance(C, gn.Neighbours) and C.packing is pk


@pytest.mark.parametrize("method, stages", [
    ("set", ["periodic images", "sampling surfaces", "triangulating 54 samples",
             "certifying vertices", "pairs"]),
    ("delaunay", ["periodic images", "triangulating", "pairs"])])
def test_progress_counts_the_stages(method, stages, monkeypatch):
    """The bar shows k/total with the name of stage k + 1 as each stage starts (read from the
    bar's own count and postfix, not from its printed lines, which tqdm may skip under load)."""
    import granet.network._navigation as nav
    seen = []

    class Recording(nav._Stages):
        def __call__(self, name):
            super().__call__(name)
            seen.append((self.bar.n, self.bar.total, self.bar.postfix))

    monkeypatch.setattr(nav, "_Stages", Recording)
    pk = gn.Packing([[0.0, 0.0], [2.2, -1.6], [2.2, 1.6], [4.4, 0.0]], [1.0, 0.2, 0.2, 1.0])
    gn.navigation_map(pk, method=method, max_gap=np.inf, progress=True)
    assert seen == [(k, len(stages), s) for k, s in enumerate(stages)]


def voronoi_pairs(x):
    from scipy.spatial import Voronoi

    return sorted(map(tuple, np.sort(Voronoi(x).ridge_points, axis=1).tolist()))


def test_four_grains_keep_every_voronoi_pair():
    """D+2 grains are triangulated without ghost corners: the hull pair (0, 1), whose empty
    circles reach far below (the third grain is 0.01 above their line), stays."""
    four = np.array([[0.0, 0.0], [10.0, 0.0], [5.0, 0.01], [5.0, 6.0]])
    pk = gn.Packing(four + [0.0, 50.0], 0.5, floor=None)
    for method in ("delaunay", "radical"):
        got = gn.navigation_map(pk, method=method, max_gap=np.inf).pairs
        assert sorted(map(tuple, got.tolist())) == voronoi_pairs(four)
    assert (0, 1) in voronoi_pairs(four)


@pytest.mark.parametrize("method, radii", [("radical", 0.5), ("set", 0.5), ("set", [0.4, 0.5, 0.6, 0.5] * 5)])
def test_the_progress_bar_ends_full(monkeypatch, method, radii):
    # the stages bar counts a stage as done when the next starts: the last one (and a stage
    # skipped, such as the certification of equal spheres) must still be counted at the end
    import granet.network._navigation as nav
    bars = []
    real = nav._Stages

    class Recording(real):
        def __init__(self, total, show):
            super().__init__(total, show)
            bars.append(self.bar)

    monkeypatch.setattr(nav, "_Stages", Recording)
    x = np.array([[i % 5, i // 5] for i in range(20)], float) * 1.1
    gn.navigation_map(gn.Packing(x, radii), method=method, progress=True)  # (a disabled bar counts nothing)
    (bar,) = bars
    assert bar.n == bar.total


@pytest.mark.parametrize("n", [0, 1])
@pytest.mark.parametrize("method", ["set", "radical", "delaunay"])
@pytest.mark.parametrize("faces", [False, True])
def test_fewer_than_two_grains_have_an_empty_navigation_map(n, method, faces):
    # no pairs (int64, shape (0, 2)), no gap or face values, and no warning (the default
    # max_gap of no grains is not a mean of nothing)
    pk = gn.Packing(np.zeros((n, 2)) + [0.0, 1.0], np.full(n, 0.5))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        C = gn.navigation_map(pk, method=method, faces=faces, progress=False)
    assert C.n_grains == n and C.n_pairs == 0
    assert C.pairs.dtype == np.int64 and C.pairs.shape == (0, 2)
    assert C.attrs["gap"].shape == (0,)
    assert ("face" in C.attrs) == faces
    if faces:
        assert C.attrs["face"].shape == (0,)
