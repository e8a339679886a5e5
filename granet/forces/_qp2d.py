"""The least-norm 2D force network by semismooth Newton on its dual, without an interior point (private).

In 2D (and without friction) the Coulomb cones are polyhedral and the
least-norm admissible network ``x = Π(Aᵀy)`` (Π the projection onto the
cones) is reached by semismooth Newton steps on the concave dual
``bᵀy − ½‖Π(Aᵀy)‖²`` from ``y = 0`` (whose first step is the cones'-free
least-norm solution ``(A Aᵀ)⁻¹ b``). Every step factorises ``A J Aᵀ`` (J the
projection's block-diagonal Jacobian), whose sparsity pattern does not depend
on J: the pattern, its ordering and the symbolic analysis are computed once,
and each step only refactorises numerically (QDLDL when installed, else
SuperLU in symmetric mode).
"""

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ._conic import CONE_TOL, _dual_step, _project, violations

__all__ = ["DualNewton"]

#: Regularisation of the Newton matrix, ``A J Aᵀ + λ I`` with ``λ = LAM · min(‖b − A x‖∞, 1)``
#: (scaled units; the Jacobian is singular wherever a grain has fewer active contact
#: directions than equations). Measured on a 2D 10⁴-grain deposition (μ = 1), steps to 1e-10:
#: 29 at 1e-2, 17 at 1e-3, 13–14 at 3e-4…3e-5, 18 at 1e-5, 27 at 1e-8.
LAM = 1e-4
#: The steps give up (the caller falls back to the interior point) after STALL consecutive
#: steps cut short by the line search: a packing with many near-mechanisms (grains on two or
#: three contacts at their cones, as in a loose DEM frame), where the steps stay short for tens
#: of iterations (the 2D LAMMPS reference: 60 to 150 steps), or an infeasible one.
STALL = 6
#: Steps of the cold start before it gives up: the depositions at μ = 1 (400 to 10⁴ grains) need
#: 8 to 14; nearer the friction limit (μ = 0.7) 18 to 40, with long runs of cut steps; an
#: infeasible packing would go on (its dual is unbounded) until this many.
ROUNDS = 25
#: More than this fraction of the balanced grains on exactly two contacts: the interior point
#: first, no cold start (the 2D LAMMPS reference: 21 %, 115 steps; the depositions: 1-4 %).
TWO_CONTACTS = 0.1


class _Hessian:
    """``A J Aᵀ`` on a fixed sparsity pattern: per-contact dense blocks summed into its CSC upper triangle."""

    def __init__(self, A, m, v):
        e = A.shape[0]
        C = A.tocoo()
        con, comp = C.col // v, C.col % v
        key = con.astype(np.int64) * e + C.row
        u, inv = np.unique(key, return_inverse=True)
        ucon = u // e
        start = np.searchsorted(ucon, np.arange(m))
        slot = np.arange(u.size) - start[ucon]
        k = int(slot.max()) + 1 if slot.size else 1
        R = np.full((m, k), -1, np.int64)
        R[ucon, slot] = u % e
        self.V = np.zeros((m, k, v))
        self.V[con, slot[inv], comp] = C.data       # rows of A touched by each contact
        ri = np.broadcast_to(R[:, :, None], (m, k, k))
        ci = np.broadcast_to(R[:, None, :], (m, k, k))
        self.ok = (ri >= 0) & (ci >= 0) & (ri <= ci)
        keys = ci[self.ok] * e + ri[self.ok]
        pat, pos = np.unique(np.concatenate([keys, np.arange(e, dtype=np.int64) * (e + 1)]),
                             return_inverse=True)
        self.map, self.diag = pos[:keys.size], pos[keys.size:]
        self.nnz, self.e = pat.size, e
        self.indices = (pat % e).astype(np.int32)
        self.indptr = np.concatenate([[0], np.cumsum(np.bincount(pat // e, minlength=e))]).astype(np.int32)

    def upper(self, J, lam):
        """The upper triangle (CSC) of ``A J Aᵀ + lam I`` for per-contact blocks ``J`` (m, v, v)."""
        blocks = np.einsum("csp,cpq,ctq->cst", self.V, J, self.V, optimize=True)
        data = np.bincount(self.map, blocks[self.ok], minlength=self.nnz)
        data[self.diag] += lam
        return sp.csc_matrix((data, self.indices, self.indptr), shape=(self.e, self.e))


class _Factor:
    """Symmetric positive definite factorisation, refactorised numerically on a fixed pattern."""

    def __init__(self, upper):
        try:
            import qdldl
        except ImportError:  # optional: SuperLU in symmetric mode, analysis repeated
            qdldl = None
        self.qdldl = qdldl
        self.solver = None
        self.update(upper)

    def update(self, upper):
        if self.qdldl is not None:
            if self.solver is None:
                self.solver = self.qdldl.Solver(upper, upper=True)
            else:
                self.solver.update(upper, upper=True)
            self.solve = self.solver.solve
            return
        full = (upper + sp.triu(upper, 1).T).tocsc()
        self.solve = spla.splu(full, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                               options={"SymmetricMode": True}).solve


def _jacobian_blocks(info, m, v, mu):
    """(m, v, v) blocks of the projection's Jacobian (2D wedge or f_n ≥ 0)."""
    inside, face, w, _, _ = info
    J = np.zeros((m, v, v))
    J[inside] = np.eye(v)
    if v > 1:
        g = np.concatenate([np.ones((m, 1)), mu * w], axis=1)
        J[face] = (g[:, :, None] * g[:, None, :])[face] / (1.0 + mu * mu)
    return J


class DualNewton:
    """Semismooth Newton on the dual of the least-norm 2D network, its Newton matrix's pattern kept.

    ``run(y)`` returns the least-norm admissible network ``x`` with
    ``‖A x − b‖∞ ≤ tol``, or None. ``x = Π(Aᵀy)`` is in the cones by
    construction and optimal with the multipliers ``y`` (as
    :func:`~granet.forces._conic.dual_newton`). Runs share the pattern, the
    ordering and the symbolic analysis of the Newton matrix.
    """

    def __init__(self, A, b, m, mu, friction, tol):
        self.A = A.tocsr()
        self.AT = self.A.T.tocsr()
        self.b, self.m, self.mu, self.friction, self.tol = b, m, mu, friction, tol
        self.v = 2 if friction else 1
        self.H = _Hessian(self.A, m, self.v) if b.size and m else None
        self.fac = None

    def run(self, y=None, rounds=40, stall=None):
        """Newton steps from ``y`` (default 0); None after ``rounds``, or ``stall`` steps in a row cut short."""
        A, AT, b, m, v, mu = self.A, self.AT, self.b, self.m, self.v, self.mu
        if self.H is None:
            return None
        y = np.zeros(b.size) if y is None else np.array(y, float)
        x, info = _project(AT @ y, m, v, mu)
        phi = b @ y - 0.5 * (x @ x)
        cut = 0
        for _ in range(rounds):
            g = b - A @ x
            res = float(np.abs(g).max())
            if not np.isfinite(res):
                return None
            if res <= self.tol:
                neg, exc = violations(x, m, 2, mu, self.friction)
                return x if neg <= 0 and exc <= CONE_TOL else None
            M = self.H.upper(_jacobian_blocks(info, m, v, mu), 1e-12 + LAM * min(res, 1.0))
            if self.fac is None:
                self.fac = _Factor(M)
            else:
                self.fac.update(M)
            d = self.fac.solve(g)
            step = _dual_step(A, AT, b, y, d, g, phi, res, m, v, mu)
            if step is None:
                return None
            y, x, info, phi, t = step
            cut = cut + 1 if t < 1.0 else 0
            if stall is not None and cut >= stall:
                return None
        return None
