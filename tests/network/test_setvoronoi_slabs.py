"""The samples' triangulation in horizontal slabs equals one triangulation of all samples."""

import numpy as np
import pytest

import granet as gn
from builders import slabbed_equals_single
from granet.network import _setvoronoi as sv
from granet.network import _setvoronoi_slabs as ss
from granet.network._nav_images import floor_height
from granet.network._nav_points import band
from granet.network._nav_tess import delaunay_simplices
from granet.network._setvoronoi import surface_samples


def samples(dim, n, seed):
    pk, _ = gn.generate.deposition(n, dim=dim, radii=(0.5, 1.0), seed=seed, progress=False)
    r = pk.radii
    margin = 3.0 * r.max() + 2.0 * r.mean()
    x, owner = band(pk, margin, floor_height(pk), 1e-4 * r.min(), one_sided=False)
    rad = r[owner % pk.n]
    pts, row = surface_samples(x, rad - rad.min(), (1.0 if dim == 2 else 1.5) * rad.min(), owner)
    return pk, pts, row


def cross_set(simp, pts, row, original):
    """Cross simplices (two grains or more) with an original sample and a volume."""
    s = np.sort(row[simp], axis=1)
    cross = (s[:, 1:] != s[:, :-1]).any(axis=1) & original[simp].any(axis=1)
    v = pts[simp]
    vol = np.abs(np.linalg.det(v[:, 1:] - v[:, :1]))
    keep = cross & (vol > 1e-12)  # flat simplices (a flat top of images) may go either way
    return set(map(tuple, np.sort(simp[keep], axis=1).tolist()))


@pytest.mark.parametrize("dim, n", [(2, 3000), (3, 1500)])
def test_slabs_give_the_cross_simplices_of_one_triangulation(dim, n, monkeypatch):
    monkeypatch.setattr(ss, "MIN_SLAB_SAMPLES", 500)
    monkeypatch.setattr(ss, "SLAB_SAMPLES", 2000)  # several slabs
    pk, pts, row = samples(dim, n, seed=2)
    original = row < pk.n
    overlap = 4.0 * pk.radii.max()
    assert len(ss._cuts(pts, 4, overlap)) >= 2
    got = ss.slab_simplices(pts, row, original, overlap, workers=2)
    assert got is not None
    ref = delaunay_simplices(pts)
    assert cross_set(got, pts, row, original) == cross_set(ref, pts, row, original)


def test_a_too_small_overlap_is_detected(monkeypatch):
    """Simplices taller than the overlap are lost at the cuts: the closure check refuses."""
    monkeypatch.setattr(ss, "MIN_SLAB_SAMPLES", 500)
    monkeypatch.setattr(ss, "SLAB_SAMPLES", 1000)
    pk, pts, row = samples(2, 3000, seed=4)
    assert ss.slab_simplices(pts, row, row < pk.n, 0.05, workers=2) is None


def test_one_core_or_few_samples_use_one_triangulation():
    pk, pts, row = samples(2, 300, seed=1)
    assert ss.slab_simplices(pts, row, row < pk.n, 4.0, workers=1) is None
    assert ss.slab_simplices(pts, row, row < pk.n, 4.0, workers=2) is None  # below MIN_SLAB_SAMPLES


@pytest.mark.parametrize("dim, n", [(2, 2500), (3, 1200)])
def test_navigation_map_does_not_depend_on_the_slabs(dim, n, monkeypatch):
    pk, _ = gn.generate.deposition(n, dim=dim, radii=(0.5, 1.0), seed=7, progress=False)
    same, closed = slabbed_equals_single(pk, monkeypatch, 500, 2000)
    assert closed  # the slabs ran and closed up
    assert same


def test_open_sides_skip_the_slabs(monkeypatch):
    """Grains on an open side are on the samples' hull, where slabs cannot close up."""
    pk, _ = gn.generate.deposition(2500, dim=2, radii=(0.5, 1.0), seed=7, progress=False)
    monkeypatch.setattr(ss, "MIN_SLAB_SAMPLES", 500)
    asked = []
    monkeypatch.setattr(sv, "slab_simplices", lambda *a: asked.append(a) or None)
    gn.navigation_map(pk.replace(box=None), workers=2)
    assert asked == []  # not even tried
    gn.navigation_map(pk, workers=2)
    assert len(asked) == 1



def test_certification_in_chunks_on_threads_changes_nothing(monkeypatch):
    """The exact kernels run on chunks of proposals in threads: same pairs, same repairs."""
    pk, _ = gn.generate.deposition(1500, dim=3, radii=(0.3, 1.0), seed=3, progress=False)
    one = gn.navigation_map(pk, workers=1)
    calls = []
    inner = sv.in_chunks
    monkeypatch.setattr(sv, "in_chunks", lambda w, n, call: calls.append((w, n)) or inner(
        w, n, call, min_items=10))
    many = gn.navigation_map(pk, workers=2)
    assert len(calls) == 3 and all(w == 2 for w, _ in calls)  # certify, edges, repair
    assert min(n for _, n in calls) >= 20  # every kernel had chunks to share
    assert many.pairs.tolist() == one.pairs.tolist()
