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
