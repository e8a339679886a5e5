"""3D least-norm networks by semismooth Newton on the dual with conjugate gradients (issue 29).

``dual_newton_cg`` (what solve() runs first in 3D) factorises nothing; its network is checked
against the route it replaces, Clarabel's interior point made exact by ``dual_newton`` (sparse
LU), on small 3D depositions and on the same packing with its grains, ids and contact rows in
another order; its two linear-algebra pieces against dense references.
"""

import numpy as np
import pytest
import scipy.sparse as sp

import granet as gn
import granet.forces._conic as conic
from granet.forces._dual_cg import _block_jacobi, _pcg, dual_newton_cg
from granet.forces._solve import system


def _reference(S, tol):
    """The former 3D route: Clarabel (least norm, exact cones), then Newton from its multipliers."""
    G, kinds = conic.cone_rows(S.m, S.dim, S.mu, S.friction)
    n = S.n_unknowns
    _, z, status = conic.clarabel_solve(sp.identity(n, format="csc"), np.zeros(n),
                                        [(S.A, -S.b, [("zero", S.A.shape[0])]),
                                         (G, np.zeros(G.shape[0]), kinds)], dim=S.dim, dual=True)
    assert status in ("Solved", "AlmostSolved")      # as solve() accepts it
    x = conic.dual_newton(S.A.tocsr(), S.b, z[:S.A.shape[0]], S.m, S.dim, S.mu, True, tol)
    assert x is not None
    return x


@pytest.mark.parametrize("n,mu,radii,seed", [(60, 3.0, 1.0, 5), (150, 1.0, (0.8, 1.2), 1),
                                             (150, 0.7, (0.8, 1.2), 3)])
def test_same_network_as_the_interior_point_route(n, mu, radii, seed):
    pk, K = gn.generate.deposition(n, dim=3, seed=seed, radii=radii)
    S = system(pk, K, mu)
    tol = 0.5e-9 * min(1.0, float(pk.radii.min()))
    ref = _reference(S, tol)
    stats = {}
    x = dual_newton_cg(S.A, S.b, np.zeros(S.A.shape[0]), S.m, 3, mu, True, tol, S.rows // S.nr, stats=stats)
    assert x is not None and stats["steps"] > 1 and stats["cg"] > stats["steps"]
    W = float(pk.weights.max())
    assert np.abs(S.A @ x - S.b).max() <= tol
    neg, exc = conic.violations(x, S.m, 3, mu, True)
    assert neg == 0 and exc <= conic.CONE_TOL
    assert np.abs(x - ref).max() * S.scale <= 1e-9 * W
    assert abs(x @ x - ref @ ref) <= 1e-12 * (ref @ ref)
    # and solve() returns it (the first route it tries in 3D)
    F = gn.forces.solve(pk, K, mu=mu)
    ft = F[["ftx", "fty", "ftz"]].to_numpy()
    got = np.column_stack([F["fn"].to_numpy(), np.einsum("md,mkd->mk", ft, S.net.tangents)]).ravel()
    assert np.abs(got - ref * S.scale).max() <= 1e-9 * W
    assert F.attrs["residual"] <= 1e-9


def test_permuted_grains_ids_and_contact_rows_give_the_same_network():
    pk, K = gn.generate.deposition(150, dim=3, seed=2, radii=(0.8, 1.2))
    F = gn.forces.solve(pk, K, mu=1.0)
    rng = np.random.default_rng(4)
    perm = rng.permutation(pk.n)                                  # new row q holds old grain perm[q]
    ids = rng.permutation(np.arange(5000, 5000 + pk.n))
    pk2 = gn.Packing(pk.centres[perm], pk.radii[perm], weights=pk.weights[perm], ids=ids,
                     box=pk.box, down=pk.down, on_floor=np.asarray(pk.on_floor)[perm])
    inv = np.empty(pk.n, np.int64)
    inv[perm] = np.arange(pk.n)
    pairs = inv[K.pairs][rng.permutation(K.n_pairs)]
    F2 = gn.forces.solve(pk2, gn.Contacts(pk.n, pairs, packing=pk2), mu=1.0)
    back = dict(zip(ids, np.asarray(pk.ids)[perm]))
    F2 = F2.assign(i=F2["i"].map(back), j=F2["j"].map(lambda v: back.get(v, -1)))
    key = ["i", "j", "wall"]
    cols = ["fx", "fy", "fz"]

    def canonical(T):   # a pair in either orientation: the force by the lower id on the other
        T = T.copy()
        flip = (T["j"] >= 0) & (T["i"] > T["j"])
        T.loc[flip, ["i", "j"]] = T.loc[flip, ["j", "i"]].to_numpy()
        T.loc[flip, cols] = -T.loc[flip, cols].to_numpy()
        return T.sort_values(key).reset_index(drop=True)

    a, b = canonical(F), canonical(F2)
    assert a[key].equals(b[key])
    np.testing.assert_allclose(b[cols].to_numpy(), a[cols].to_numpy(), rtol=0, atol=1e-9 * pk.weights.max())


def test_infeasible_packing_gives_none_and_solve_still_names_the_grains():
    """A sequential deposition at a small mu has grains no network balances: the dual is
    unbounded, the Newton steps stall (None), and solve() falls back to the interior point and
    its diagnosis."""
    pk, K = gn.generate.deposition(120, dim=3, seed=1, radii=(0.8, 1.2))
    S = system(pk, K, 0.05)
    tol = 0.5e-9 * min(1.0, float(pk.radii.min()))
    assert dual_newton_cg(S.A, S.b, np.zeros(S.A.shape[0]), S.m, 3, 0.05, True, tol, S.rows // S.nr) is None
    with pytest.raises(gn.forces.ForceBalanceError) as err:
        gn.forces.solve(pk, K, mu=0.05)
    assert len(err.value.table) > 0


def test_block_jacobi_and_pcg_against_dense_linear_algebra():
    rng = np.random.default_rng(0)
    groups = np.repeat(np.arange(7), [6, 3, 6, 1, 5, 6, 2])
    e = groups.size
    B = rng.normal(size=(e, 3 * e))
    H = B @ B.T + 0.1 * np.eye(e)
    H[np.abs(H) < 0.5] = 0.0                               # sparse-ish, kept symmetric
    H = 0.5 * (H + H.T) + e * np.eye(e)                    # diagonally dominant: positive definite
    Hs = sp.csr_matrix(H)
    Minv = _block_jacobi(Hs, groups).toarray()
    D = np.where(groups[:, None] == groups[None, :], H, 0.0)
    np.testing.assert_allclose(Minv, np.linalg.inv(D), atol=1e-12)
    g = rng.normal(size=e)
    d, its = _pcg(Hs, g, sp.csr_matrix(Minv), 1e-12, 500)
    assert 1 < its <= e + 5
    np.testing.assert_allclose(d, np.linalg.solve(H, g), rtol=0, atol=1e-10 * np.abs(np.linalg.solve(H, g)).max())
