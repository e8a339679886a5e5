"""Independent builders of test packings and lattices (not the generators under test)."""

import numpy as np

import granet as gn


def random_packing(n=300, dim=2, seed=0, periodic=False, rmin=0.4, rmax=0.6):
    """Random (overlapping) disks or spheres in a box: a geometric, acyclic test bed.

    Contacts come from overlaps; orientation by height makes Q a DAG.
    """
    g = np.random.default_rng(seed)
    L = (n ** (1.0 / dim)) * 0.9
    x = g.random((n, dim)) * L
    r = g.uniform(rmin, rmax, n)
    box = [L] * (dim - 1) if periodic else None
    return gn.Packing(x, r, box=box)


def lattice(kind, shape, spacing=2.0):
    """Centres of a triangular, square (2D) or fcc (3D) lattice."""
    if kind == "square":
        i, j = np.meshgrid(np.arange(shape[0]), np.arange(shape[1]), indexing="ij")
        return np.column_stack([i.ravel(), j.ravel()]).astype(float) * spacing
    if kind == "triangular":
        i, j = np.meshgrid(np.arange(shape[0]), np.arange(shape[1]), indexing="ij")
        x = (i + 0.5 * (j % 2)) * spacing
        y = j * spacing * np.sqrt(3) / 2
        return np.column_stack([x.ravel(), y.ravel()])
    if kind == "fcc":
        a = spacing * np.sqrt(2)
        base = np.array([[0, 0, 0], [0.5, 0.5, 0], [0.5, 0, 0.5], [0, 0.5, 0.5]])
        i, j, k = np.meshgrid(*(np.arange(s) for s in shape), indexing="ij")
        cells = np.column_stack([i.ravel(), j.ravel(), k.ravel()])
        return ((cells[:, None, :] + base[None]) * a).reshape(-1, 3)
    raise ValueError(kind)


def slabbed_equals_single(pk, monkeypatch, min_samples, slab_samples):
    """navigation_map with the set samples forced into slabs (2 threads) against one thread.

    Returns ``(same_pairs, slabs_closed)``: whether the pairs agree, and whether
    the slabs ran and closed up (else the single triangulation was used).
    """
    from granet.network import _setvoronoi as sv
    from granet.network import _setvoronoi_slabs as ss

    one = gn.navigation_map(pk, workers=1)
    monkeypatch.setattr(ss, "MIN_SLAB_SAMPLES", min_samples)
    monkeypatch.setattr(ss, "SLAB_SAMPLES", slab_samples)
    results = []
    inner = sv.slab_simplices
    monkeypatch.setattr(sv, "slab_simplices", lambda *a: results.append(inner(*a)) or results[-1])
    many = gn.navigation_map(pk, workers=2)
    return many.pairs.tolist() == one.pairs.tolist(), bool(results) and results[0] is not None


def blames_the_caller(warning):
    """The warning names a frame outside granet (the caller's: its stacklevel is right). Under mutmut
    a trampoline frame sits in between, so the caller's own file cannot be asserted."""
    from pathlib import Path

    import granet

    return Path(granet.__file__).resolve().parent not in Path(warning.filename).resolve().parents


def ridge_area(vertices, a, b):
    """Area of a 3D Voronoi ridge: the convex polygon ``vertices`` in the plane normal to the
    branch from point ``a`` to point ``b``, by scipy's ConvexHull of its 2D coordinates."""
    from scipy.spatial import ConvexHull

    nrm = np.asarray(b, float) - np.asarray(a, float)
    nrm /= np.linalg.norm(nrm)
    e1 = np.cross(nrm, [1.0, 0.0, 0.0] if abs(nrm[0]) < 0.9 else [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(nrm, e1)
    v = np.asarray(vertices, float)
    return ConvexHull(np.column_stack([v @ e1, v @ e2])).volume
