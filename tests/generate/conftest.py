"""Independent checks of deposition packings (numpy/scipy only, no granet geometry)."""

import numpy as np
import pytest
from scipy.spatial import cKDTree


def min_image(d, box):
    """Minimum-image horizontal components of displacement vectors d (..., D)."""
    d = np.array(d, dtype=float)
    L = np.asarray(box, dtype=float)
    d[..., :-1] -= L * np.round(d[..., :-1] / L)
    return d


def worst_overlap(pk):
    """Largest overlap between any two grains, relative to the smaller radius (KD-tree)."""
    x, r = np.asarray(pk.centres), np.asarray(pk.radii)
    size = np.r_[np.asarray(pk.box, dtype=float), 0.0]
    tree = cKDTree(x, boxsize=size)
    pairs = tree.query_pairs(2 * r.max() * (1 + 1e-6), output_type="ndarray")
    if pairs.size == 0:
        return 0.0
    i, j = pairs[:, 0], pairs[:, 1]
    d = min_image(x[j] - x[i], pk.box)
    gap = np.linalg.norm(d, axis=1) - r[i] - r[j]
    return float(np.max(-gap / np.minimum(r[i], r[j])))


def support_table(pk, K):
    """(N, D) supports from K.attrs["sender"] (-1 for floor grains); asserts D per grain."""
    s = np.asarray(K.attrs["sender"])
    a, b = K.pairs[:, 0], K.pairs[:, 1]
    t = np.where(a == s, b, a)
    count = np.bincount(s, minlength=pk.n)
    on = np.asarray(pk.on_floor)
    assert np.all(count[on] == 0), "a floor grain has supports"
    assert np.all(count[~on] == pk.dim), f"support counts {np.unique(count[~on])}"
    order = np.argsort(s, kind="stable")
    sup = np.full((pk.n, pk.dim), -1)
    sup[~on] = t[order].reshape(-1, pk.dim)
    return sup


def check_deposit(pk, K, tol=1e-9):
    """All invariants of a sequential-deposition packing; returns the support table."""
    D, r, x = pk.dim, np.asarray(pk.radii), np.asarray(pk.centres)
    assert worst_overlap(pk) <= tol
    sup = support_table(pk, K)
    on = np.asarray(pk.on_floor)
    # floor grains touch the floor z = 0; the others are above it
    assert np.allclose(x[on, -1], r[on], rtol=0, atol=1e-12 * r.max())
    assert np.all(x[~on, -1] - r[~on] > -1e-12)
    g = np.flatnonzero(~on)
    if g.size == 0:
        return sup
    rel = min_image(x[g][:, None, :] - x[sup[g]], pk.box)        # support -> grain, (m, D, D)
    dist = np.linalg.norm(rel, axis=2)
    # every recorded support touches
    assert np.max(np.abs(dist - r[g][:, None] - r[sup[g]])) <= tol * r.max()
    # the centre projects inside the support simplex (horizontal barycentric coordinates)
    ph = -rel[:, :, :-1]                                           # supports relative to grain
    if D == 2:
        lo, hi = ph[:, :, 0].min(axis=1), ph[:, :, 0].max(axis=1)
        assert np.all(lo <= tol) and np.all(hi >= -tol)
    else:
        A = np.stack([ph[:, 1] - ph[:, 0], ph[:, 2] - ph[:, 0]], axis=2)   # (m, 2, 2)
        lam12 = np.linalg.solve(A, -ph[:, 0][..., None])[..., 0]
        bary = np.column_stack([1 - lam12.sum(axis=1), lam12])
        assert bary.min() >= -tol
    # gravity lies in the cone of the contact normals: sum_k f_k n_k = e_z with f >= 0
    n = rel / dist[..., None]
    ez = np.zeros(D)
    ez[-1] = 1.0
    f = np.linalg.solve(np.transpose(n, (0, 2, 1)), np.broadcast_to(ez, (g.size, D))[..., None])[..., 0]
    assert f.min() >= -tol
    return sup


@pytest.fixture(scope="session")
def checks():
    """The independent checkers, as a namespace."""
    class _C:
        pass
    c = _C()
    c.check_deposit = staticmethod(check_deposit)
    c.worst_overlap = staticmethod(worst_overlap)
    c.support_table = staticmethod(support_table)
    c.min_image = staticmethod(min_image)
    return c
