"""The committed frictionless LAMMPS deposition (tests/data/lammps): DEM forces against the constraints."""

from pathlib import Path

import numpy as np
import pytest

import granet as gn

LAMMPS = Path(__file__).resolve().parents[1] / "data" / "lammps"


@pytest.fixture(scope="module")
def dem():
    g = gn.io.read_grains(LAMMPS / "grains.dump")
    c = gn.io.read_contacts(LAMMPS / "contacts.dump")
    pk, K, _ = gn.io.from_tables(g, c)
    fixed = g["id"][g["type"] == 2].to_numpy()   # the floor particles, held by fix setforce 0
    return pk, K, gn.io.to_tables(pk, K)[1], fixed


def _on_fixed(F, fixed):
    fi, fj = F.i.isin(fixed), F.j.isin(fixed)
    return F[fj][["fx", "fy"]].sum().to_numpy() - F[fi][["fx", "fy"]].sum().to_numpy()


def test_dem_forces_are_feasible_up_to_the_dem_residual(dem):
    """gran/hooke with xmu = 0: the DEM's forces are central and compressive, and balance every
    mobile grain to the DEM's own residual (the dump's rounding and the residual motion)."""
    pk, K, ct, fixed = dem
    mobile = ~np.isin(pk.ids, fixed)
    r = gn.forces.residual(pk, K, ct)
    dem_res = float(r["relative"][mobile].max())
    assert dem_res < 1e-6
    n, f = ct[["nx", "ny"]].to_numpy(), ct[["fx", "fy"]].to_numpy()
    fn = (f * n).sum(axis=1)
    ft = -f[:, 0] * n[:, 1] + f[:, 1] * n[:, 0]
    W = pk.weights.max()
    assert fn.min() >= -dem_res * W and np.abs(ft).max() <= dem_res * W


def test_solved_network_reproduces_the_total_floor_force(dem):
    pk, K, ct, fixed = dem
    F = gn.forces.solve(pk, K, mu=0, fixed=fixed)
    assert F.attrs["residual"] <= 1e-9 and F.attrs["fixed"] == len(fixed)
    assert F.attrs["unique"] is False          # 772 contacts, 600 equations: hyperstatic
    mobile_weight = pk.weights[~np.isin(pk.ids, fixed)].sum()
    solved, dem_total = _on_fixed(F, fixed), _on_fixed(ct, fixed)
    assert solved == pytest.approx([0.0, -mobile_weight], abs=1e-9 * mobile_weight)
    # the DEM's total equals it to the DEM's residual (per grain, relative to the largest weight)
    assert np.abs(dem_total - solved).max() <= 1e-6 * pk.weights.max() * pk.n
    # per grain, the least-norm network is one member of a 172-dimensional family: the loads
    # agree only loosely (documented band: correlation > 0.4)
    WD, WS = gn.analysis.carried_load(pk, ct), gn.analysis.carried_load(pk, F)
    mob = ~np.isin(pk.ids, fixed)
    assert np.corrcoef(WD[mob], WS[mob])[0, 1] > 0.4
