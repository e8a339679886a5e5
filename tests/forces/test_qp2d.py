"""The 2D least-norm network without an interior point (issue 29): semismooth Newton on the dual
from y = 0 (granet.forces._qp2d), its Newton matrix refactorised on a fixed pattern.

Checked against the interior-point path of before (Clarabel, then its exact finish), an
independent solver of the same convex program: the same network, a norm no larger, the cones
and the balance; the same report on an infeasible packing; and QDLDL against SuperLU.
"""

import sys

import numpy as np
import pytest
from lammps_refs import load_reference

import granet as gn
import granet.forces._qp2d as qp2d
import granet.forces._solve as solve_mod
from granet.forces._conic import CONE_TOL, violations
from granet.forces._solve import system


@pytest.fixture
def interior_point(monkeypatch):
    """solve() as before: Newton from y = 0 disabled, Clarabel's network made exact as it was."""
    def use():
        monkeypatch.setattr(qp2d.DualNewton, "run", lambda self, *a, **k: None)
    return use


@pytest.fixture
def clarabel_calls(monkeypatch):
    import granet.forces._conic as conic

    calls = []
    real = conic.clarabel_solve

    def spy(*a, **k):
        calls.append(1)
        return real(*a, **k)

    monkeypatch.setattr(solve_mod, "clarabel_solve", spy)
    return calls


def _permuted(pk, K, seed):
    """The same packing, its grains in another order with other ids, and its contacts."""
    rng = np.random.default_rng(seed)
    perm = rng.permutation(pk.n)
    ids = rng.permutation(np.arange(5000, 5000 + pk.n))
    pk2 = gn.Packing(pk.centres[perm], pk.radii[perm], weights=pk.weights[perm], ids=ids,
                     box=pk.box, down=pk.down, on_floor=np.asarray(pk.on_floor)[perm])
    inv = np.empty(pk.n, np.int64)
    inv[perm] = np.arange(pk.n)
    return pk2, gn.Contacts(pk.n, inv[K.pairs], packing=pk2)


def _case(name):
    if name == "lammps":
        ref = load_reference("2d")
        return ref.packing, ref.table, 0.5, {"rattlers": "ignore"}
    seed, mu = {"deposition": (1, 1.0), "deposition-mu0.7": (4, 0.7), "permuted": (1, 1.0)}[name]
    pk, K = gn.generate.deposition(400, dim=2, seed=seed, radii=(0.8, 1.2))
    if name == "permuted":
        pk, K = _permuted(pk, K, seed=17)
    return pk, K, mu, {}


def _x(F, friction):
    return F[["fn", "ft"]].to_numpy() if friction else F[["fn"]].to_numpy()


def _same_contacts(F, G):
    key = ["i", "j", "wall"]
    assert F[key].reset_index(drop=True).equals(G[key].reset_index(drop=True))


@pytest.mark.parametrize("name", ["deposition", "deposition-mu0.7", "permuted", "lammps"])
def test_the_network_is_that_of_the_interior_point(name, interior_point, clarabel_calls):
    pk, K, mu, kw = _case(name)
    F = gn.forces.solve(pk, K, mu=mu, **kw)
    newton_alone = not clarabel_calls
    interior_point()
    G = gn.forces.solve(pk, K, mu=mu, **kw)
    assert clarabel_calls                        # the reference did run the interior point
    _same_contacts(F, G)
    W = float(pk.weights.max())
    friction = mu > 0
    a, b = _x(F, friction), _x(G, friction)
    assert np.abs(a - b).max() <= 1e-9 * W
    assert (a ** 2).sum() <= (b ** 2).sum() * (1 + 1e-13)     # the norm no larger
    assert F.attrs["residual"] <= 1e-9
    assert gn.forces.residual(pk, None, F)["relative"].drop(
        index=pk.index(F.attrs["rattlers"]) if F.attrs["rattlers"] else []).max() <= 1e-9
    assert (F["fn"] >= 0).all()
    if friction:
        assert (np.abs(F["ft"]) <= mu * F["fn"] + CONE_TOL * W).all()
    # the depositions at mu = 1 are solved by Newton alone; the LAMMPS frame (21 % of its grains
    # on two contacts: near-mechanisms that keep every step short) goes to the interior point,
    # and a deposition nearer its friction limit may fall back to it
    if name in ("deposition", "permuted"):
        assert newton_alone
    if name == "lammps":
        assert not newton_alone


def test_lammps_frame_by_cold_newton_alone_is_the_same_network():
    """Without the routing to the interior point, Newton from y = 0 reaches the LAMMPS frame's
    network too (115 steps, short ones: slower, not wrong)."""
    ref = load_reference("2d")
    S = system(ref.packing, ref.table, 0.5, rattlers="ignore")
    tol = 0.5e-9 * min(1.0, float(ref.packing.radii.min()))
    x = qp2d.DualNewton(S.A, S.b, S.m, 0.5, True, tol).run(rounds=400)
    assert x is not None
    F = gn.forces.solve(ref.packing, ref.table, mu=0.5, rattlers="ignore")
    assert np.abs(F[["fn", "ft"]].to_numpy().ravel() - x * S.scale).max() <= 1e-9 * ref.packing.weights.max()


def test_newton_from_zero_is_optimal_by_its_multipliers():
    """The network is Π(Aᵀy): in the cones, and balanced; the optimality conditions hold with y."""
    pk, K = gn.generate.deposition(250, dim=2, seed=3, radii=(0.8, 1.2))
    S = system(pk, K, 1.0)
    tol = 0.5e-9 * min(1.0, float(pk.radii.min()))
    x = qp2d.DualNewton(S.A, S.b, S.m, 1.0, True, tol).run()
    assert x is not None
    assert np.abs(S.A @ x - S.b).max() <= tol
    neg, exc = violations(x, S.m, 2, 1.0, True)
    assert neg == 0 and exc <= CONE_TOL
    F = gn.forces.solve(pk, K, mu=1.0)
    assert np.abs(F[["fn", "ft"]].to_numpy().ravel() / S.scale - x).max() <= 1e-12


def test_superlu_gives_the_network_of_qdldl(monkeypatch):
    """QDLDL is optional: without it SuperLU factorises the same Newton matrices."""
    pytest.importorskip("qdldl")
    pk, K = gn.generate.deposition(300, dim=2, seed=1, radii=(0.8, 1.2))
    F = gn.forces.solve(pk, K, mu=1.0)
    monkeypatch.setitem(sys.modules, "qdldl", None)      # import qdldl now raises ImportError
    used = []
    real = qp2d._Factor.update

    def spy(self, upper):
        used.append(self.qdldl)
        real(self, upper)

    monkeypatch.setattr(qp2d._Factor, "update", spy)
    G = gn.forces.solve(pk, K, mu=1.0)
    assert used and all(u is None for u in used)
    assert np.abs(F[["fn", "ft"]].to_numpy() - G[["fn", "ft"]].to_numpy()).max() <= 1e-9 * pk.weights.max()


def test_hessian_on_its_fixed_pattern_is_a_j_at():
    pk, K = gn.generate.deposition(120, dim=2, seed=6, radii=(0.8, 1.2))
    S = system(pk, K, 0.6)
    H = qp2d._Hessian(S.A.tocsr(), S.m, 2)
    rng = np.random.default_rng(0)
    J = rng.normal(size=(S.m, 2, 2))
    J = J @ np.transpose(J, (0, 2, 1))
    J[rng.random(S.m) < 0.3] = 0.0                 # some contacts open: the pattern stays
    import scipy.sparse as sp
    blocks = sp.block_diag(list(J), format="csr")
    ref = (S.A @ blocks @ S.A.T).toarray() + 0.25 * np.eye(S.A.shape[0])
    U = H.upper(J, 0.25).toarray()
    full = U + np.triu(U, 1).T
    np.testing.assert_allclose(full, ref, atol=1e-12)


@pytest.mark.parametrize("mu", [0.1, 0.0])
def test_infeasible_packing_is_reported_as_before(mu, interior_point):
    """Too little friction, or none (non-unique: more unknowns than equations, then tensile)."""
    pk, K = gn.generate.deposition(200 if mu else 300, dim=2, seed=1 if mu else 2, radii=(0.8, 1.2))
    with pytest.raises(gn.forces.ForceBalanceError) as new:
        gn.forces.solve(pk, K, mu=mu)
    interior_point()
    with pytest.raises(gn.forces.ForceBalanceError) as old:
        gn.forces.solve(pk, K, mu=mu)
    assert str(new.value) == str(old.value)
    assert new.value.table.equals(old.value.table)
