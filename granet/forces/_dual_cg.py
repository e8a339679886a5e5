"""The least-norm force network by semismooth Newton on its dual, each step by conjugate gradients (private).

For packings too large for a sparse factorisation (3D: the interior point's KKT factor, and
the finish's of ``A J Aᵀ``, grow like the number of grains to the 4/3 and more): memory and
work per step are linear in the contacts, no matrix is factorised.
"""

import numpy as np
import scipy.sparse as sp

from ._conic import CONE_TOL, _dual_start, _dual_step, _project_jacobian, violations

__all__ = ["dual_newton_cg"]


def _block_jacobi(H, groups):
    """The inverse of the block-diagonal part of ``H`` (blocks: consecutive rows with equal ``groups``)."""
    e = H.shape[0]
    start = np.r_[0, np.flatnonzero(np.diff(groups)) + 1]
    size = np.diff(np.r_[start, e])
    k = int(size.max()) if e else 1
    blk = np.repeat(np.arange(start.size), size)
    loc = np.arange(e) - start[blk]
    C = H.tocoo()
    same = blk[C.row] == blk[C.col]
    B = np.zeros((start.size, k, k))
    B[blk[C.row[same]], loc[C.row[same]], loc[C.col[same]]] = C.data[same]
    pad = np.arange(k)[None, :] >= size[:, None]       # unused slots of smaller blocks: identity
    B[:, np.arange(k), np.arange(k)] += pad
    Binv = np.linalg.inv(B)
    i_loc, j_loc = np.meshgrid(np.arange(k), np.arange(k), indexing="ij")
    rows = start[:, None, None] + i_loc[None]
    cols = start[:, None, None] + j_loc[None]
    keep = (i_loc[None] < size[:, None, None]) & (j_loc[None] < size[:, None, None])
    return sp.csr_matrix((Binv[keep], (rows[keep], cols[keep])), shape=(e, e))


def _dot(a, b):
    """``a · b`` without BLAS (on a loaded machine, BLAS threads waiting for each other cost more than
    the few thousand flops of a vector reduction)."""
    return float(np.einsum("i,i->", a, b))


def _pcg(H, g, Minv, rtol, maxiter):
    """Preconditioned conjugate gradients for ``H d = g`` (H symmetric positive definite)."""
    d = np.zeros_like(g)
    r = g.copy()
    z = Minv @ r
    p = z.copy()
    rz = _dot(r, z)
    stop = (rtol * rtol) * _dot(g, g)
    for it in range(1, maxiter + 1):
        Hp = H @ p
        alpha = rz / _dot(p, Hp)
        d += alpha * p
        r -= alpha * Hp
        if _dot(r, r) <= stop:
            return d, it
        z = Minv @ r
        rz, rz_old = _dot(r, z), rz
        p *= rz / rz_old
        p += z
    return d, maxiter


def dual_newton_cg(A, b, y, m, dim, mu, friction, tol, groups, rounds=400, stall=100, finish=3, cg_maxiter=5000,
                   stats=None):
    """The exact least-norm network ``x = Π(Aᵀy)`` with ``‖b − A x‖∞ ≤ tol``, or None.

    As :func:`granet.forces._conic.dual_newton` (the same dual, the same
    certificate: the returned ``x`` is in the cones by construction and
    optimal for the multipliers ``y``), but each Newton system
    ``(A J Aᵀ + λI) d = g`` is solved inexactly by conjugate gradients
    preconditioned by its per-grain diagonal blocks (``groups``: the grain of
    each row, rows of a grain consecutive), to a relative residual
    ``min(0.1, √res)`` (superlinear convergence), so that nothing is
    factorised. Once balanced to ``tol`` the network is the exact optimum for
    loads within ``tol`` of ``b``; up to ``finish`` more steps take the
    residual to ``1e-4 tol`` (the optimum for ``b`` itself, to rounding), and
    the best balanced network is returned. ``y`` may be zeros (a cold start: the first step is the
    least-norm solution without the cones). None after ``rounds`` steps, or
    when ``stall`` steps in a row have not halved the smallest residual so
    far (an infeasible packing: the dual is unbounded, the caller falls
    back to the interior point and its diagnosis). ``stats``: a dict that
    receives the Newton steps, the conjugate-gradient iterations and the
    last residual.
    """
    start = _dual_start(A, b, y, m, dim, mu, friction)
    if start is None:
        return None
    A, AT, v, y, x, info, phi = start
    e = A.shape[0]
    groups = np.asarray(groups)
    total, best, since, done, done_at = 0, np.inf, 0, None, 0
    for k in range(rounds):
        g = b - A @ x
        res = float(np.abs(g).max())
        if stats is not None:
            stats.update(steps=k, cg=total, residual=res)
        if not np.isfinite(res):
            return None
        if res <= tol:   # exact for loads within res of b: a few more steps make it exact to rounding
            neg, exc = violations(x, m, dim, mu, friction)
            if neg <= 0 and exc <= CONE_TOL and (done is None or res < done[0]):
                done = (res, x)
            if res <= 1e-4 * tol or k >= finish + done_at:
                return done[1] if done is not None else None
        elif done is not None:
            return done[1]
        if done is None:
            done_at = k + 1
        best, since = (res, 0) if res <= 0.5 * best else (best, since + 1)
        if since > stall:
            return None
        H = (A @ _project_jacobian(info, m, v, mu) @ AT).tocsr()
        lam = 1e-12 * max(float(H.diagonal().max()), 1.0) + 1e-2 * min(res, 1.0)
        H = (H + lam * sp.identity(e, format="csr")).tocsr()
        d, its = _pcg(H, g, _block_jacobi(H, groups), min(0.1, np.sqrt(res)), cg_maxiter)
        total += its
        step = _dual_step(A, AT, b, y, d, g, phi, res, m, v, mu)
        if step is None:
            return None
        y, x, info, phi, _ = step
    return done[1] if done is not None else None
