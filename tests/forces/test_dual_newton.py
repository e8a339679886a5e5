"""The exact finish of the least-norm solve (issue 29): semismooth Newton on the dual.

``dual_newton`` makes the interior point's network exact: ``x = Π(Aᵀy)`` is in the cones by
construction and optimal for its multipliers ``y``, so balance alone remains. Checked here
against independent references: the projection against a brute-force nearest point, a
cold start (no interior point at all) against solve(), solve()'s network against Clarabel's
own objective, and the same packing with its grains in another order.
"""

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.optimize import minimize_scalar

import granet as gn
import granet.forces._conic as conic
from granet.forces._solve import system


def _nearest_in_cone_2d(z, mu):
    """Nearest point of {|t| <= mu n} to z = (n, t), by brute force over the candidates."""
    cands = [np.zeros(2)]
    if abs(z[1]) <= mu * z[0]:
        cands.append(np.asarray(z, float))
    for s in (1.0, -1.0):                          # the two edges of the wedge: rays (1, ±mu)
        e = np.array([1.0, s * mu]) / np.hypot(1.0, mu)
        cands.append(max(0.0, float(z @ e)) * e)
    return min(cands, key=lambda c: np.linalg.norm(c - z))


def _nearest_in_cone_3d(z, mu):
    """Nearest point of the cone |t| <= mu n in 3D by brute force: z itself, the origin, or the
    nearest point of a generator, its angle on a grid then refined by a bounded scalar minimiser."""
    if np.linalg.norm(z[1:]) <= mu * z[0]:
        return np.asarray(z, float)

    def point(ang):   # nearest point of the generator at angle ang
        e = np.array([1.0, mu * np.cos(ang), mu * np.sin(ang)]) / np.hypot(1.0, mu)
        return max(0.0, float(z @ e)) * e

    grid = np.linspace(0.0, 2 * np.pi, 721)
    k = int(np.argmin([np.linalg.norm(point(a) - z) for a in grid]))
    r = minimize_scalar(lambda a: np.linalg.norm(point(a) - z), bounds=(grid[max(k - 1, 0)], grid[min(k + 1, 720)]),
                        method="bounded", options={"xatol": 1e-12})
    return min((point(r.x), np.zeros(3)), key=lambda p: np.linalg.norm(p - z))


@pytest.mark.parametrize("mu", [0.3, 1.0, 2.5])
def test_projection_is_the_nearest_admissible_force(mu):
    rng = np.random.default_rng(3)
    z2 = rng.normal(size=(200, 2)) * 3
    p2, _ = conic._project(z2.ravel(), 200, 2, mu)
    ref2 = np.array([_nearest_in_cone_2d(z, mu) for z in z2])
    np.testing.assert_allclose(p2.reshape(200, 2), ref2, atol=1e-12)
    z3 = rng.normal(size=(40, 3)) * 3
    p3, _ = conic._project(z3.ravel(), 40, 3, mu)
    ref3 = np.array([_nearest_in_cone_3d(z, mu) for z in z3])
    # a scalar minimiser places a minimum to about the square root of the rounding: 1e-7
    np.testing.assert_allclose(p3.reshape(40, 3), ref3, atol=1e-7)
    for p, v in ((p2, 2), (p3, 3)):
        neg, exc = conic.violations(p, p.size // v, v, mu, True)
        assert neg == 0 and exc <= 0


def test_wedge_rows_are_the_same_set():
    """Without the f_n >= 0 rows, the 2D Coulomb wedge is the same set (mu > 0)."""
    rng = np.random.default_rng(0)
    x = rng.normal(size=(500, 2)).ravel()
    for mu in (0.2, 1.0, 4.0):
        full, _ = conic.cone_rows(500, 2, mu, True)
        wedge, kinds = conic.cone_rows(500, 2, mu, True, wedge_only=True)
        assert kinds == [("nonneg", 1000)] and wedge.shape == (1000, 1000)
        a = (full @ x).reshape(500, 3).min(axis=1) >= 0
        b = (wedge @ x).reshape(500, 2).min(axis=1) >= 0
        assert np.array_equal(a, b) and a.any() and not a.all()


def _raw(S, wedge_only=False):
    """Clarabel alone (no finish): the least-norm interior-point solution."""
    G, kinds = conic.cone_rows(S.m, S.dim, S.mu, S.friction, wedge_only=wedge_only)
    n = S.n_unknowns
    x, status = conic.clarabel_solve(sp.identity(n, format="csc"), np.zeros(n),
                                     [(S.A, -S.b, [("zero", S.A.shape[0])]), (G, np.zeros(G.shape[0]), kinds)],
                                     dim=S.dim)
    assert status == "Solved"
    return x


@pytest.mark.parametrize("dim,n,mu,radii", [(2, 150, 0.5, (0.8, 1.2)), (3, 60, 3.0, 1.0)])
def test_cold_start_and_solve_agree_and_beat_the_interior_point(dim, n, mu, radii):
    """From y = 0, without any interior point, the Newton iteration reaches the network solve()
    returns (to 1e-9 of the largest weight); that network is balanced, admissible, no longer
    (in norm) than Clarabel's own solution and within its accuracy of it."""
    pk, K = gn.generate.deposition(n, dim=dim, seed=5, radii=radii)
    F = gn.forces.solve(pk, K, mu=mu)
    S = system(pk, K, mu)
    tol = 0.5e-9 * min(1.0, float(pk.radii.min()))
    cold = conic.dual_newton(S.A, S.b, np.zeros(S.A.shape[0]), S.m, dim, mu, True, tol, rounds=300)
    assert cold is not None
    cols = ["fn", "ft"] if dim == 2 else None
    if dim == 2:
        x = F[cols].to_numpy().ravel() / S.scale
    else:   # the tangential vector in the solver's own tangent basis
        ft = F[["ftx", "fty", "ftz"]].to_numpy()
        x = np.column_stack([F["fn"].to_numpy(), np.einsum("md,mkd->mk", ft, S.net.tangents)]).ravel() / S.scale
    W = pk.weights.max()
    assert np.abs(cold - x).max() * S.scale <= 1e-9 * W
    assert np.abs(S.A @ x - S.b).max() <= tol
    neg, exc = conic.violations(x, S.m, dim, mu, True)
    assert neg == 0 and exc <= conic.CONE_TOL
    ip = _raw(S)
    assert x @ x <= ip @ ip * (1 + 1e-12)
    assert np.abs(ip - x).max() * S.scale <= 1e-5 * W


def test_permuted_ids_give_the_same_network():
    pk, K = gn.generate.deposition(150, dim=2, seed=5, radii=(0.8, 1.2))
    F = gn.forces.solve(pk, K, mu=0.5)
    rng = np.random.default_rng(11)
    perm = rng.permutation(pk.n)
    ids = rng.permutation(np.arange(1000, 1000 + pk.n))          # new ids, another order
    pk2 = gn.Packing(pk.centres[perm], pk.radii[perm], weights=pk.weights[perm], ids=ids,
                     box=pk.box, down=pk.down, on_floor=np.asarray(pk.on_floor)[perm])
    inv = np.empty(pk.n, np.int64)
    inv[perm] = np.arange(pk.n)
    K2 = gn.Contacts(pk.n, inv[K.pairs], packing=pk2)
    F2 = gn.forces.solve(pk2, K2, mu=0.5)
    # the same contacts, keyed by the original ids of their ends
    back = dict(zip(ids, np.asarray(pk.ids)[perm]))
    F2 = F2.assign(i=F2["i"].map(back), j=F2["j"].map(lambda v: back.get(v, -1)))
    key = ["i", "j", "wall"]

    def canonical(T):   # a grain pair in either orientation: the force by the lower id on the other
        T = T.copy()
        flip = (T["j"] >= 0) & (T["i"] > T["j"])
        T.loc[flip, ["i", "j"]] = T.loc[flip, ["j", "i"]].to_numpy()
        T.loc[flip, ["fx", "fy"]] = -T.loc[flip, ["fx", "fy"]].to_numpy()
        return T.sort_values(key).reset_index(drop=True)

    a, b = canonical(F), canonical(F2)
    assert a[key].equals(b[key])
    np.testing.assert_allclose(b[["fx", "fy"]].to_numpy(), a[["fx", "fy"]].to_numpy(), atol=1e-9 * pk.weights.max())


def test_certified_active_set_solution_is_the_optimum():
    """2D: the active-set solution is kept only when the projection of Aᵀλ balances; then it is
    the optimum, equal to the Newton one from the interior point's multipliers (no active set)
    to 1e-9 of the weight."""
    from lammps_refs import load_reference

    ref = load_reference("2d")
    S = system(ref.packing, ref.table, 0.5)
    tol = 0.5e-9 * min(1.0, float(ref.packing.radii.min()))
    A = S.A.tocsr()
    got = conic.active_set_least_norm(A, S.b, _raw(S, wedge_only=True), S.m, 2, 0.5, True, tol, certify=True)
    assert got is not None                    # measured: certified on this frame (as solve() runs it)
    # the other route, no active set: Newton on the dual from Clarabel's multipliers of the rows
    G, kinds = conic.cone_rows(S.m, 2, 0.5, True)
    n = S.n_unknowns
    _, z, _ = conic.clarabel_solve(sp.identity(n, format="csc"), np.zeros(n),
                                   [(S.A, -S.b, [("zero", A.shape[0])]), (G, np.zeros(G.shape[0]), kinds)],
                                   dim=2, dual=True)
    newton = conic.dual_newton(A, S.b, z[:A.shape[0]], S.m, 2, 0.5, True, tol)
    assert newton is not None
    assert np.abs(got - newton).max() * S.scale <= 1e-9 * ref.packing.weights.max()
    neg, exc = conic.violations(got, S.m, 2, 0.5, True)
    assert neg == 0 and exc <= conic.CONE_TOL and np.abs(A @ got - S.b).max() <= tol
