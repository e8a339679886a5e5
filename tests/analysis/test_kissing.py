"""Kissing-number bounds on every generated packing: no grain touches more grains than
geometry allows (6 in 2D and 12 in 3D for equal grains; angular / cap bounds otherwise)."""

import numpy as np
import pytest

import granet as gn
import granet.analysis as ga


def _touching(pk, K):
    n = np.bincount(np.asarray(K.pairs).ravel(), minlength=pk.n)
    return n


def _check(pk, K=None):
    bound = ga.kissing_bound(pk)
    geometric = gn.contacts(pk)              # every pair within the contact tolerance
    for k in (geometric, K) if K is not None else (geometric,):
        z = _touching(pk, k)
        assert (z <= bound).all(), (pk.dim, int((z - bound).max()))
    return _touching(pk, geometric).max()


def test_bound_values():
    assert ga.kissing_bound(gn.Packing([[0.0, 0.0], [9.0, 0.0]], 1.0)).tolist() == [6, 6]
    assert ga.kissing_bound(gn.Packing([[0.0, 0, 0], [9.0, 0, 0]], 1.0)).tolist() == [12, 12]
    # 2D: a disk of radius 1/sin(pi/7) - 1 is exactly touched by 7 unit disks in a ring
    r = 1 / np.sin(np.pi / 7) - 1
    ang = 2 * np.pi * np.arange(7) / 7
    x = np.r_[[[0.0, 0.0]], (1 + r) * np.column_stack([np.cos(ang), np.sin(ang)])]
    pk = gn.Packing(x + 10, np.r_[r, np.ones(7)])
    assert ga.kissing_bound(pk)[0] == 7 and _touching(pk, gn.contacts(pk))[0] == 7
    # the hexagonal ring reaches the 2D bound 6, fcc reaches 12
    ang = 2 * np.pi * np.arange(6) / 6
    hexa = gn.Packing(np.r_[[[0.0, 0.0]], 2 * np.column_stack([np.cos(ang), np.sin(ang)])] + 10, 1.0)
    assert _touching(hexa, gn.contacts(hexa))[0] == 6 == ga.kissing_bound(hexa)[0]
    fcc = np.array([[a, b, c] for a in (-1, 0, 1) for b in (-1, 0, 1) for c in (-1, 0, 1)
                    if (a + b + c) % 2 == 0], float) * np.sqrt(2)
    pk3 = gn.Packing(fcc + 10, 1.0)
    centre = int(np.flatnonzero((np.abs(fcc) < 1e-9).all(axis=1))[0])
    assert _touching(pk3, gn.contacts(pk3))[centre] == 12 == ga.kissing_bound(pk3)[centre]


@pytest.mark.parametrize("dim,radii,n", [
    (2, 1.0, 1500), (2, (0.8, 1.2), 1500), (2, ("bidisperse", 0.7, 1.0, 0.5), 1500),
    (3, 1.0, 800), (3, (0.8, 1.2), 800)])
def test_depositions_respect_the_bound(dim, radii, n):
    pk, K = gn.generate.deposition(n, dim=dim, radii=radii, seed=11)
    zmax = _check(pk, K)
    assert zmax >= dim + 1   # not vacuous: grains do touch several others


def test_perturbed_packings_respect_the_bound():
    pk, K = gn.generate.deposition(600, seed=5, radii=(0.9, 1.1))
    _check(*gn.generate.remove(pk, 300, K, seed=0))
    _check(*gn.generate.insert(pk, 1.0, K, seed=0))
    new, K2, _ = gn.generate.displace(pk, 5, 0.5, seed=0, K=K)
    _check(new, K2)
    _check(gn.generate.tilt(pk, 0.2), K)


def test_qmodel_lattice_respects_the_bound():
    for dim, supports in ((2, 2), (2, 3), (3, 3), (3, 4)):
        pk, T = gn.generate.qmodel(8, 6, supports=supports, dim=dim, seed=0)
        _check(pk)
