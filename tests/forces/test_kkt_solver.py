"""Clarabel's KKT solver by dimension (issue 29: qdldl is twice as fast as faer on a 1e4-grain 2D
deposition, faer 7-16 times faster in 3D): the choice changes the time, not the answer."""

import clarabel
import numpy as np
import pytest
from lammps_refs import load_reference

import granet as gn
import granet.forces._conic as conic
import granet.forces._qp2d as qp2d


@pytest.fixture
def spy(monkeypatch):
    """Records the direct_solve_method of every Clarabel solver built."""
    used = []
    real = clarabel.DefaultSolver

    def make(P, q, A, b, cones, settings):
        used.append(settings.direct_solve_method)
        return real(P, q, A, b, cones, settings)

    monkeypatch.setattr(clarabel, "DefaultSolver", make)
    return used


def _deposition():
    return gn.generate.deposition(400, dim=2, seed=1, radii=(0.8, 1.2))


@pytest.mark.parametrize("case", ["deposition", "lammps"])
def test_2d_uses_qdldl_and_the_network_is_that_of_faer(case, spy, monkeypatch):
    # the interior point's own choice: the Newton solve from y = 0 (granet.forces._qp2d), which
    # finishes most 2D packings without it, is disabled
    monkeypatch.setattr(qp2d.DualNewton, "run", lambda self, *a, **k: None)
    if case == "lammps":
        ref = load_reference("2d")
        pk, K, mu = ref.packing, ref.table, 0.5
    else:
        (pk, K), mu = _deposition(), 1.0
    F = gn.forces.solve(pk, K, mu=mu)
    assert spy == ["qdldl"]
    monkeypatch.setitem(conic.KKT_SOLVER, 2, "faer")
    G = gn.forces.solve(pk, K, mu=mu)
    assert spy == ["qdldl", "faer"]
    W = pk.weights.max()
    for net in (F, G):   # both balance every grain, and to the same network
        assert net.attrs["residual"] <= 1e-9
        assert gn.forces.residual(pk, None, net)["relative"].max() <= 1e-9
    cols = ["fn", "ft", "fx", "fy"]
    assert np.abs(F[cols].to_numpy() - G[cols].to_numpy()).max() <= 1e-9 * W


def test_3d_keeps_faer(spy):
    pk, K = gn.generate.deposition(60, dim=3, seed=4, radii=(0.8, 1.2))
    try:
        gn.forces.solve(pk, K, mu=1.0)
    except gn.forces.ForceBalanceError:
        pass                                  # the diagnosis is a conic program too
    assert spy and set(spy) == {"faer"}
