"""Convex programs over force networks (private): Clarabel cones, HiGHS LPs, exact polishing."""

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .._errors import GranetError

__all__ = ["cone_rows", "clarabel_solve", "polish", "violations", "active_set_least_norm", "active_set_newton",
           "dual_newton"]

#: Normal forces below -ACTIVE (scaled by the largest load) in a unique
#: frictionless solution mean tension: no admissible network exists.
ACTIVE = 1e-7
#: Rounding allowance of the Coulomb check |f_t| ≤ μ f_n, relative to the largest load.
CONE_TOL = 1e-14


def cone_rows(m, dim, mu, friction, wedge_only=False):
    """Rows ``G`` and cones with ``G x (+ margin) ∈ cones`` for the contact constraints.

    2D with friction: ``μ f_n ∓ f_t ≥ 0`` (the exact Coulomb wedge) and
    ``f_n ≥ 0``; 3D: the second-order cone ``(μ f_n, f_t) ∈ SOC(3)``;
    frictionless: ``f_n ≥ 0``. Returns ``(G, kinds)`` with ``kinds`` a list of
    ``("nonneg", rows)`` / ``("soc", size, count)`` blocks in row order.
    ``wedge_only`` (2D, μ > 0): the two wedge rows per contact alone, the same
    set (``f_n ≥ 0`` follows from ``μ f_n ≥ |f_t|``) with a third fewer rows
    for the interior point's KKT system.
    """
    v = dim if friction else 1
    c = np.arange(m) * v
    if not friction:
        return sp.csr_matrix((np.ones(m), (np.arange(m), c)), shape=(m, m * v)), [("nonneg", m)]
    if dim == 2 and wedge_only and mu > 0:
        r = np.arange(2 * m).reshape(m, 2)
        rows = np.concatenate([r[:, 0], r[:, 0], r[:, 1], r[:, 1]])
        cols = np.concatenate([c, c + 1, c, c + 1])
        vals = np.concatenate([np.full(m, mu), -np.ones(m), np.full(m, mu), np.ones(m)])
        return sp.csr_matrix((vals, (rows, cols)), shape=(2 * m, 2 * m)), [("nonneg", 2 * m)]
    if dim == 2:
        r = np.arange(3 * m).reshape(m, 3)
        rows = np.concatenate([r[:, 0], r[:, 1], r[:, 1], r[:, 2], r[:, 2]])
        cols = np.concatenate([c, c, c + 1, c, c + 1])
        vals = np.concatenate([np.ones(m), np.full(m, mu), -np.ones(m), np.full(m, mu), np.ones(m)])
        return sp.csr_matrix((vals, (rows, cols)), shape=(3 * m, 2 * m)), [("nonneg", 3 * m)]
    r = np.arange(3 * m).reshape(m, 3)
    rows = np.concatenate([r[:, 0], r[:, 1], r[:, 2]])
    cols = np.concatenate([c, c + 1, c + 2])
    vals = np.concatenate([np.full(m, mu), np.ones(m), np.ones(m)])
    return sp.csr_matrix((vals, (rows, cols)), shape=(3 * m, 3 * m)), [("soc", 3, m)]


def _cones(kinds):
    import clarabel

    out = []
    for k in kinds:
        if k[0] == "zero":
            out.append(clarabel.ZeroConeT(k[1]))
        elif k[0] == "nonneg":
            out.append(clarabel.NonnegativeConeT(k[1]))
        else:
            out.extend(clarabel.SecondOrderConeT(k[1]) for _ in range(k[2]))
    return out


#: Clarabel's KKT solver by dimension of the packing. Measured (the conic solve of
#: gn.forces.solve alone, CPU seconds, 2 cores at load 3-9): in 3D faer (supernodal) is 7-16
#: times faster than qdldl (the 3D LAMMPS reference, 1.5e4 unknowns: 9.7 against 68; a
#: 3000-grain deposition, 2.6e4 unknowns: 16 against 253); in 2D qdldl is as fast at 7e3
#: unknowns (the 2D LAMMPS reference) and twice as fast at 4e4 (a 1e4-grain deposition, mu = 1:
#: 3.8 against 7.3; the whole solve 4.1 against 7.4). The network is the same (bit for bit there).
KKT_SOLVER = {2: "qdldl", 3: "faer"}


def clarabel_solve(P, q, blocks, tol=1e-12, max_iter=400, dim=3, refine=None, dual=False):
    """Minimise ½xᵀPx + qᵀx subject to ``G x + h ∈ cone`` for each ``(G, h, kinds)`` block.

    ``dim`` (of the packing) picks the KKT solver, :data:`KKT_SOLVER`.
    ``refine``: ``(reltol, max_iter)`` of Clarabel's iterative refinement of
    each KKT solve (default Clarabel's, 1e-13 and 10).
    Returns ``(x, status)``, with ``dual``: ``(x, z, status)``, ``z`` the
    multipliers of the rows in block order; status is the Clarabel status name.
    """
    import clarabel

    A = sp.vstack([-G for G, _, _ in blocks]).tocsc()
    b = np.concatenate([np.asarray(h, float) for _, h, _ in blocks])
    cones = _cones([k for _, _, kinds in blocks for k in kinds])
    st = clarabel.DefaultSettings()
    st.verbose = False
    st.max_iter = max_iter
    st.tol_gap_abs = st.tol_gap_rel = st.tol_feas = tol
    st.tol_ktratio = 1e-8
    if refine is not None:
        st.iterative_refinement_reltol, st.iterative_refinement_max_iter = float(refine[0]), int(refine[1])
    try:
        st.direct_solve_method = KKT_SOLVER.get(dim, "faer")
    except Exception:  # pragma: no cover - builds without faer
        pass
    n = A.shape[1]
    P = sp.csc_matrix((n, n)) if P is None else sp.triu(P).tocsc()
    sol = clarabel.DefaultSolver(P, np.asarray(q, float), A, b, cones, st).solve()
    status = str(sol.status).split(".")[-1]
    return (np.asarray(sol.x), np.asarray(sol.z), status) if dual else (np.asarray(sol.x), status)


def violations(x, m, dim, mu, friction):
    """Largest f_n < 0 and largest Coulomb excess |f_t| - μ f_n (scaled units)."""
    v = dim if friction else 1
    X = x.reshape(m, v)
    neg = float(max(0.0, -X[:, 0].min())) if m else 0.0
    if not friction or not m:
        return neg, 0.0
    excess = np.linalg.norm(X[:, 1:], axis=1) - mu * X[:, 0]
    return neg, float(max(0.0, excess.max()))


def polish(A, b, x, m, dim, mu, friction, tol, rounds=60):
    """Put ``x`` on ``A x = b`` to ``tol`` while keeping it exactly in the cones.

    Alternating projections (von Neumann) between the affine space of the
    balance equations (the least-norm correction: regularised normal
    equations with iterative refinement, one sparse LU for every round) and
    the cones (f_n < 0 set to 0; a tangential force outside the Coulomb cone
    scaled onto it). The returned network is in the cones to rounding and
    balanced to ``tol`` (scaled units; the interior-point solution it starts
    from is within ~1e-8 of both). Raises if that is not reached.
    """
    v = dim if friction else 1
    xv = np.array(x, float)
    solver = _LeastNorm(A)
    res = np.inf
    for _ in range(rounds):
        xv = xv + solver(b - A @ xv)
        X = xv.reshape(m, v)
        neg = X[:, 0] < 0
        X[neg] = 0.0
        if friction:
            tn = np.linalg.norm(X[:, 1:], axis=1)
            out = tn > mu * X[:, 0]
            X[out, 1:] *= (mu * X[out, 0] / tn[out])[:, None]
        new = float(np.abs(b - A @ xv).max()) if b.size else 0.0
        if new <= 1e-3 * tol or (new <= tol and new >= 0.9 * res):
            res = new
            break
        res = new
    if res <= tol:
        return xv
    neg_v, exc_v = violations(xv, m, dim, mu, friction)
    raise GranetError(f"could not polish the force network onto the balance equations "
                      f"(residual {res:.2e}, f_n < 0 by {neg_v:.2e}, cone excess {exc_v:.2e})")


def _cut(values, scale, default):
    """Threshold between the active (≈ 0) and inactive values of an interior-point solution.

    Interior-point iterates leave active constraints at ~1e-9..1e-15 and
    inactive ones far away; the cut is put in the widest gap (a factor > 100)
    of the sorted values below 1e-3 of ``scale``, else at ``default · scale``.
    """
    v = np.sort(np.abs(values[values < 1e-3 * scale]))
    v = v[v > 0]
    if v.size >= 1:
        lv = np.log10(np.concatenate([v, [1e-3 * scale]]))
        k = int(np.argmax(np.diff(lv)))
        if lv[k + 1] - lv[k] > 2:
            return 10 ** (0.5 * (lv[k] + lv[k + 1]))
    return default * scale


def active_set_least_norm(A, b, x, m, dim, mu, friction, tol, active=1e-5, certify=False):
    """The least-norm network on the active set of an interior-point solution, or None.

    An interior-point solution of ``min ‖x‖²`` is accurate only to about the
    square root of its duality gap near active constraints. With the active
    set read off ``x`` (f_n below ``active`` times the largest: the contact
    is zero; within it of the Coulomb cone: on the cone, its tangential
    direction kept, exact in 2D where the cone is a wedge), the optimum is the
    weighted least-norm solution of the balance equations over the remaining
    unknowns (one sparse LU). Returned when admissible, else None (a
    contact wrongly read as inactive makes it inadmissible; one wrongly read
    as active costs optimality only at the interior-point accuracy).
    ``certify``: return only a network that is optimal exactly, the projection
    onto the cones of ``Aᵀλ`` (λ the multipliers of this solve) when that
    balances to ``tol`` (see :func:`dual_newton`), else None.
    """
    v = dim if friction else 1
    X = np.asarray(x, float).reshape(m, v)
    scale = max(1.0, float(np.abs(X[:, 0]).max()) if m else 1.0)
    zero = X[:, 0] <= _cut(X[:, 0], scale, active)
    bound = np.zeros(m, bool)
    u = np.zeros((m, max(v - 1, 0)))
    if friction:
        tn = np.linalg.norm(X[:, 1:], axis=1)
        gap = mu * X[:, 0] - tn
        bound = ~zero & (gap <= _cut(gap[~zero], scale, active))
        u[bound] = X[bound, 1:] / tn[bound, None]
    cf, cb = np.flatnonzero(~zero & ~bound), np.flatnonzero(bound)
    rows = [(cf[:, None] * v + np.arange(v)).ravel()]
    cols = [np.arange(cf.size * v)]
    vals = [np.ones(cf.size * v)]
    off = cf.size * v
    if cb.size:
        rows.append((cb[:, None] * v + np.arange(v)).ravel())
        cols.append(np.repeat(off + np.arange(cb.size), v))
        vals.append(np.column_stack([np.ones(cb.size), mu * u[cb]]).ravel())
    nz = off + cb.size
    if not nz or not b.size:
        return None
    Z = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                      shape=(m * v, nz))
    w = np.asarray(Z.multiply(Z).sum(axis=0)).ravel()          # ‖x‖² = Σ w_k z_k²
    Aw = (A @ Z @ sp.diags(1.0 / np.sqrt(w))).tocsr()
    try:
        solver = _LeastNorm(Aw)
    except RuntimeError:
        return None
    lam = solver.multipliers(b)
    if certify:   # optimal for the multipliers λ by construction: only the balance is checked
        xv, _ = _project(A.T @ lam, m, v, mu)
    else:
        xv = Z @ ((Aw.T @ lam) / np.sqrt(w))
    if np.abs(b - A @ xv).max() > tol:
        return None
    neg, exc = violations(xv, m, dim, mu, friction)
    if neg > 0 or exc > CONE_TOL:
        return None
    return xv


def active_set_newton(A, b, x, m, dim, mu, friction, tol, active=1e-5, rounds=12):
    """Put an interior-point solution exactly on the balance equations within its active set, or None.

    Where :func:`active_set_least_norm` fails (in 3D a contact on its cone
    keeps the direction of its tangential force, one degree of freedom too
    few), move ``x`` by least-norm corrections within the faces it touches:
    contacts with f_n below ``active`` (times the largest) stay 0, contacts
    on the cone move along it (its generator, and in 3D around it) and the
    others freely; after each step the cone contacts are put back on their
    cone (a second-order change), so the residual falls quadratically. The
    correction is of the size of the interior-point error (~1e-8), so the
    network stays optimal to that accuracy. Returns None unless balance to
    ``tol`` and the constraints hold exactly.
    """
    v = dim if friction else 1
    X = np.array(x, float).reshape(m, v)
    scale = max(1.0, float(np.abs(X[:, 0]).max()) if m else 1.0)
    zero = X[:, 0] <= _cut(X[:, 0], scale, active)
    X[zero] = 0.0
    bound = np.zeros(m, bool)
    if friction:
        tn = np.linalg.norm(X[:, 1:], axis=1)
        gap = mu * X[:, 0] - tn
        bound = ~zero & (gap <= _cut(gap[~zero], scale, active))
    if not b.size:
        return None
    last = np.inf
    solver, faces = None, None
    for _ in range(rounds):
        if friction:
            tn = np.linalg.norm(X[:, 1:], axis=1)
            ok = bound & (tn > 0)
            X[ok, 1:] *= (mu * X[ok, 0] / tn[ok])[:, None]
            # a bound contact without a tangential direction (tn = 0) has f_n ~ 0: zero it
            X[bound & ~ok] = 0.0
            zero |= bound & ~ok
            bound &= ok
        xv = X.ravel()
        r = b - A @ xv
        res = float(np.abs(r).max())
        if res <= tol:
            neg, exc = violations(xv, m, dim, mu, friction)
            return xv.copy() if neg <= 0 and exc <= CONE_TOL else None
        if res > 0.1 * last:  # not converging: the face cannot balance (a wrong active set)
            return None
        last = res
        Z = _face_basis(X, zero, bound, m, v, mu)
        AZ = (A @ Z).tocsr()
        try:  # the faces move by ~the interior-point error: one factorisation serves every round
            same = faces is not None and np.array_equal(faces[0], zero) and np.array_equal(faces[1], bound)
            solver = solver.near(AZ) if same else _LeastNorm(AZ)
            faces = (zero.copy(), bound.copy())
            dz = solver(r)
        except RuntimeError:
            return None
        X += (Z @ dz).reshape(m, v)
        if (X[~zero, 0] < 0).any():
            return None
        if friction:  # free contacts pushed through their cone: the active set was wrong
            tn = np.linalg.norm(X[:, 1:], axis=1)
            if (tn[~zero & ~bound] > mu * X[~zero & ~bound, 0] * (1 + 1e-12)).any():
                return None
    return None


def _project(z, m, v, mu):
    """Euclidean projection of per-contact vectors ``(f_n, f_t)`` onto the Coulomb cones.

    Returns the projection and ``(inside, face, w, alpha, s)``: contacts left
    as they are, contacts put on the cone's surface (tangential direction
    ``w``, ``f_n = alpha``, ``s = |f_t|`` before), the others go to 0.
    """
    Z = z.reshape(m, v)
    t = Z[:, 0]
    if v == 1:
        return np.maximum(t, 0.0), (t > 0, None, None, None, None)
    u = Z[:, 1:]
    s = np.linalg.norm(u, axis=1)
    inside = s <= mu * t
    face = ~inside & (mu * s > -t)
    X = np.where(inside[:, None], Z, 0.0)
    w = np.zeros_like(u)
    w[face] = u[face] / s[face, None]
    alpha = (t + mu * s) / (1.0 + mu * mu)
    X[face, 0] = alpha[face]
    X[face, 1:] = (alpha[face] * mu * (1.0 - 1e-15))[:, None] * w[face]   # strictly in the cone
    return X.ravel(), (inside, face, w, alpha, s)


def _project_jacobian(info, m, v, mu):
    """Block-diagonal (generalised) Jacobian of :func:`_project` at its argument."""
    inside, face, w, alpha, s = info
    if v == 1:
        return sp.diags(inside.astype(float))
    J = np.zeros((m, v, v))
    J[inside] = np.eye(v)
    e = np.concatenate([np.ones((m, 1)), mu * w], axis=1)
    Jf = e[:, :, None] * e[:, None, :] / (1.0 + mu * mu)
    if v > 2:   # 3D: the projection also turns with the tangential direction
        coef = np.where(face, alpha * mu / np.where(s > 0, s, 1.0), 0.0)
        Jf[:, 1:, 1:] += coef[:, None, None] * (np.eye(v - 1)[None] - w[:, :, None] * w[:, None, :])
    J[face] = Jf[face]
    r = np.arange(m * v).reshape(m, v)
    rows = np.broadcast_to(r[:, :, None], (m, v, v)).ravel()
    cols = np.broadcast_to(r[:, None, :], (m, v, v)).ravel()
    return sp.csr_matrix((J.ravel(), (rows, cols)), shape=(m * v, m * v))


def dual_newton(A, b, y, m, dim, mu, friction, tol, rounds=25):
    """The exact least-norm network from approximate multipliers ``y`` of its balance rows, or None.

    The least-norm admissible network is ``x = Π(Aᵀ y)`` (Π the projection
    onto the cones, :func:`_project`) for the ``y`` maximising the concave,
    once differentiable dual ``bᵀy − ½‖Π(Aᵀ y)‖²`` (Moreau), whose gradient
    is the balance residual ``b − A x``. Semismooth Newton steps (Hessian
    ``A J Aᵀ``, J the projection's Jacobian, regularised; one sparse
    factorisation each) with a backtracking line search take ``y`` from the
    interior point's multipliers to ``‖b − A x‖∞ ≤ tol``, quadratically
    near the solution: one step from an interior point at 1e-12 (1e-6 to
    ~1e-12 on a 10⁴-grain deposition). The returned ``x`` is then optimal exactly (it is in
    the cones by construction, and the optimality conditions hold with the
    multipliers ``y``): no active set is guessed. None if the steps stall
    (an infeasible or degenerate system: the caller falls back).
    """
    start = _dual_start(A, b, y, m, dim, mu, friction)
    if start is None:
        return None
    A, AT, v, y, x, info, phi = start
    e = A.shape[0]
    for _ in range(rounds):
        g = b - A @ x
        res = float(np.abs(g).max())
        if not np.isfinite(res):
            return None
        if res <= tol:   # x is then the exact least-norm network for loads within tol of b
            neg, exc = violations(x, m, dim, mu, friction)
            return x if neg <= 0 and exc <= CONE_TOL else None
        H = (A @ _project_jacobian(info, m, v, mu) @ AT).tocsc()
        lam = 1e-12 * max(float(H.diagonal().max()), 1.0) + 1e-2 * min(res, 1.0)
        try:
            lu = spla.splu((H + lam * sp.identity(e, format="csc")).tocsc(), permc_spec="MMD_AT_PLUS_A",
                           diag_pivot_thresh=0.0, options={"SymmetricMode": True})
        except RuntimeError:
            return None
        step = _dual_step(A, AT, b, y, lu.solve(g), g, phi, res, m, v, mu)
        if step is None:
            return None
        y, x, info, phi, _ = step
    return None


def _dual_start(A, b, y, m, dim, mu, friction):
    """``(A, Aᵀ, v, y, x = Π(Aᵀy), info, φ)`` at the start of :func:`dual_newton`, or None without rows."""
    v = dim if friction else 1
    A = A.tocsr()
    if not A.shape[0]:
        return None
    AT = A.T.tocsr()
    y = np.array(y, float)
    x, info = _project(AT @ y, m, v, mu)
    return A, AT, v, y, x, info, b @ y - 0.5 * (x @ x)


def _dual_step(A, AT, b, y, d, g, phi, res, m, v, mu):
    """The backtracking step of :func:`dual_newton` along ``d``: ``(y, x, info, phi, t)`` after it
    (``t``: the step length taken, 1 for a full step), or None.

    Armijo on the dual ``φ = bᵀy − ½‖Π(Aᵀy)‖²``; near the solution its increase (~res²) is
    below the rounding of its value, and a step halving the residual is taken instead.
    """
    gd = float(g @ d)
    if not (np.isfinite(gd) and gd > 0):
        return None
    step = 1.0
    for _ in range(30):
        yn = y + step * d
        xn, infon = _project(AT @ yn, m, v, mu)
        phin = b @ yn - 0.5 * (xn @ xn)
        if phin >= phi + 1e-4 * step * gd or float(np.abs(b - A @ xn).max()) <= 0.5 * res:
            return yn, xn, infon, phin, step
        step *= 0.5
    return None


def _face_basis(X, zero, bound, m, v, mu):
    """(m v, k) sparse basis of the moves of a network within its active faces."""
    free = np.flatnonzero(~zero & ~bound)
    cb = np.flatnonzero(bound)
    rows = [(free[:, None] * v + np.arange(v)).ravel()]
    cols = [np.arange(free.size * v)]
    vals = [np.ones(free.size * v)]
    off = free.size * v
    if cb.size:
        u = X[cb, 1:] / np.linalg.norm(X[cb, 1:], axis=1)[:, None]
        rows.append((cb[:, None] * v + np.arange(v)).ravel())       # along the generator
        cols.append(np.repeat(off + np.arange(cb.size), v))
        vals.append(np.column_stack([np.ones(cb.size), mu * u]).ravel())
        off += cb.size
        if v == 3:                                                   # around the cone
            perp = np.column_stack([-u[:, 1], u[:, 0]])
            rows.append((cb[:, None] * v + np.array([1, 2])).ravel())
            cols.append(np.repeat(off + np.arange(cb.size), 2))
            vals.append(perp.ravel())
            off += cb.size
    return sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                         shape=(m * v, off))


class _LeastNorm:
    """Least-norm ``δ`` with ``A δ ≈ r``: ``(A Aᵀ + λI) y = r`` refined, ``δ = Aᵀ y`` (one LU).

    ``A Aᵀ + λI`` is symmetric positive definite: SuperLU factorises it in
    symmetric mode (minimum degree on its pattern, diagonal pivots), half
    the fill and time of its default column ordering (measured: 3D,
    1.8·10⁴ rows, 3.6 s against 7.1 s, 1.7·10⁷ against 3.3·10⁷ entries).
    """

    def __init__(self, A, lu=None):
        self.A = A.tocsr()
        if lu is not None:
            self.lu = lu
            return
        M = (self.A @ self.A.T).tocsc()
        lam = 1e-13 * max(float(M.diagonal().max()) if M.shape[0] else 1.0, 1.0)
        self.lu = spla.splu((M + lam * sp.identity(M.shape[0], format="csc")).tocsc(),
                            permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                            options={"SymmetricMode": True})

    def near(self, A):
        """The same factorisation for a matrix ``A`` close to this one (refinement absorbs the difference)."""
        return _LeastNorm(A, self.lu)

    def multipliers(self, r, refine=4):
        """``y`` with ``A Aᵀ y ≈ r`` on the range of A (the correction is ``Aᵀ y``)."""
        y = np.zeros(self.A.shape[0])
        if not r.size:
            return y
        rr = r.copy()
        for _ in range(refine):
            y += self.lu.solve(rr)
            rr = r - self.A @ (self.A.T @ y)
            if np.abs(rr).max() <= 1e-15 * max(1.0, np.abs(r).max()):
                break
        if not np.all(np.isfinite(y)):
            raise RuntimeError("least-norm solve: singular system")
        return y

    def __call__(self, r, refine=4):
        return self.A.T @ self.multipliers(r, refine)
