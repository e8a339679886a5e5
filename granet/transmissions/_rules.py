"""Transmission rules: how a grain shares its weight among its supports (η)."""

import numpy as np
import pandas as pd

from .._errors import InputError
from .._validate import rng

__all__ = ["uniform_fractions", "random_fractions", "balance_fractions",
           "measured_fractions", "normalise_rows",
           "contact_force_vectors"]


def normalise_rows(src, values, n):
    """Divide each edge value by the sum over its sender's edges (rows sum to 1)."""
    tot = np.bincount(src, weights=values, minlength=n)
    with np.errstate(invalid="ignore", divide="ignore"):
        q = values / tot[src]
    q[~np.isfinite(q)] = 0.0
    return q


def uniform_fractions(src, n):
    r"""The paper's rule: :math:`\eta_{j,i} = 1/s_j`."""
    s = np.bincount(src, minlength=n)
    return 1.0 / s[src]


def random_fractions(src, n, seed=None, alpha=1.0):
    """The q-model rule: each grain's fractions are Dirichlet(α, …, α) over its supports.

    With α = 1 (default) the fractions are uniform on the simplex.
    """
    g = rng(seed)
    if alpha == 1.0:
        x = g.standard_exponential(src.size)
    else:
        x = g.standard_gamma(alpha, src.size)
    return normalise_rows(src, x, n)


def _unit_branch(pk, src, dst):
    d = pk.displacement(src, dst)
    return d / np.linalg.norm(d, axis=1)[:, None]


def balance_fractions(pk, src, dst, indptr):
    r"""Central contact forces that balance each grain's weight vector exactly.

    Grain *j* pushes supporter *i* with a force :math:`f_{ji}\,u_{ji}` along the
    unit branch vector :math:`u_{ji}` (from *j* to *i*). Equilibrium of *j*
    under its weight :math:`w_j\hat g` needs :math:`\sum_i f_{ji}u_{ji} = w_j\hat g`
    with :math:`f \ge 0`, and *i* receives the vertical part
    :math:`q_{ji} = f_{ji}\,u_{ji}\cdot\hat g / w_j`. With D supports the
    solution is unique; with more, the non-negative least-norm one is taken.

    Returns
    -------
    q : ndarray (E,)
    failures : DataFrame
        Grains without a non-negative balancing solution (``grain``, ``id``,
        ``supports``, ``residual``); their fractions come from the
        non-negative least-squares forces, normalised.
    """
    n, dim = pk.n, pk.dim
    g = pk.down
    u = _unit_branch(pk, src, dst)
    s = np.diff(indptr)
    q = np.zeros(src.size)
    fail_g, fail_r = [], []
    for k in np.unique(s[s > 0]):
        senders = np.flatnonzero(s == k)
        rows = indptr[senders][:, None] + np.arange(k)[None, :]  # (m, k) edge indices
        U = np.transpose(u[rows], (0, 2, 1))  # (m, D, k)
        if k == dim:
            det_ok = np.abs(np.linalg.det(U)) > 1e-12
            f = np.full((senders.size, k), np.nan)
            if det_ok.any():
                f[det_ok] = np.linalg.solve(U[det_ok], np.broadcast_to(g, (int(det_ok.sum()), dim))[..., None])[..., 0]
        else:
            # least-norm (k > D) or least-squares (k < D) solution
            f = (np.linalg.pinv(U) @ g[:, None])[..., 0]
        resid = np.linalg.norm(np.einsum("mdk,mk->md", U, np.nan_to_num(f)) - g, axis=1)
        good = np.all(f >= -1e-12, axis=1) & (resid <= 1e-9)
        f = np.where(good[:, None], np.clip(np.nan_to_num(f), 0, None), 0.0)
        for m in np.flatnonzero(~good):  # few grains: centre outside the support simplex
            fm, r = _nonneg_balance(U[m], g)
            f[m] = fm
            if r > 1e-9:
                fail_g.append(senders[m])
                fail_r.append(r)
        vert = np.einsum("mdk,d->mk", U, g)
        q[rows] = f * vert
    q = normalise_rows(src, np.clip(q, 0, None), n)
    fail_g = np.asarray(fail_g, dtype=np.int64)
    failures = pd.DataFrame({"grain": fail_g, "id": np.asarray(pk.ids)[fail_g],
                             "supports": s[fail_g], "residual": np.asarray(fail_r, float)})
    return q, failures.sort_values("grain", ignore_index=True)


def _nonneg_balance(U, g):
    """Non-negative forces for U f = g: the least-norm ones when any exist, else NNLS.

    Returns ``(f, residual)``; a residual above 1e-9 means no non-negative
    balancing forces exist, and ``f`` are the non-negative least-squares ones.
    Otherwise ``f`` is the non-negative solution of least norm: with
    ``f = f0 + N z`` (``f0 = U⁺g`` the least-norm solution, ``N`` an orthonormal
    basis of U's null space, so ``|f|² = |f0|² + |z|²``) it is the least-distance
    problem ``min |z|`` subject to ``N z >= -f0``, solved exactly by one more NNLS
    (Lawson & Hanson 1974, ch. 23).
    """
    from scipy.linalg import null_space
    from scipy.optimize import nnls

    if U.shape[1] == 0:  # no supports: no forces, the whole weight unbalanced (scipy's nnls
        return np.zeros(0), float(np.linalg.norm(g))  # aborts the process on zero columns)
    try:
        f, r = nnls(U, g)
    except RuntimeError:  # scipy's iteration cap: report the grain as unbalanced, not a traceback
        f = np.clip(np.linalg.lstsq(U, g, rcond=None)[0], 0.0, None)
        return f, max(float(np.linalg.norm(U @ f - g)), 2e-9)
    if r > 1e-9:
        return f, r
    f0 = np.linalg.pinv(U) @ g
    N = null_space(U)
    if N.shape[1] == 0:  # the balance is unique
        return f, 0.0
    E = np.vstack([N.T, -f0[None, :]])
    rhs = np.zeros(E.shape[0])
    rhs[-1] = 1.0
    try:
        u, _ = nnls(E, rhs)
    except RuntimeError:  # no least-norm refinement: the NNLS balance stands
        return f, 0.0
    res = E @ u - rhs
    if res[-1] < -1e-12:  # res[-1] = -(1 - ...) < 0 when the constraints are feasible
        fl = np.clip(f0 + N @ (-res[:-1] / res[-1]), 0.0, None)
        if np.linalg.norm(U @ fl - g) <= 1e-10:
            return fl, 0.0
    return f, 0.0


def contact_force_vectors(pk, contacts, forces):
    r"""Measured contact forces as vectors :math:`\mathbf f_{ab}`, the force by
    ``pairs[:, 0]`` on ``pairs[:, 1]``, shape (M, D).

    ``forces`` is either that (M, D) array or (M,) scalar normal forces
    (compressive positive), which act along the contact normal
    (``contacts.attrs["normal"]``, else the branch vector from ``pairs[:, 0]`` to
    ``pairs[:, 1]``). Raises :class:`~granet.InputError` naming the grain ids of
    the first contact whose force is not finite, or when the shape of the forces
    or of the normals is wrong.
    """
    m = contacts.n_pairs
    f = np.asarray(forces, dtype=float)
    if f.shape == (m,):
        p = contacts.pairs
        nvec = contacts.attrs.get("normal")
        if nvec is None:
            nvec = _unit_branch(pk, p[:, 0], p[:, 1])
        elif np.shape(nvec) != (m, pk.dim):
            raise InputError(f'contacts.attrs["normal"] has shape {np.shape(nvec)}, expected '
                             f"({m}, {pk.dim}): one {pk.dim}-D unit vector per contact, to direct "
                             "the scalar normal forces")
        f = f[:, None] * np.asarray(nvec, dtype=float)
    if f.shape != (m, pk.dim):
        raise InputError(f"forces must have shape ({m}, {pk.dim}) (vector force by pairs[:, 0] on "
                         f"pairs[:, 1]) or ({m},) (normal forces), got {f.shape}")
    bad = ~np.isfinite(f).all(axis=1)
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        ids = np.asarray(pk.ids)[contacts.pairs[k]].tolist()
        raise InputError(f"force of the contact between grains (ids) {ids} is not finite")
    return f


def measured_fractions(pk, contacts, src, dst, edge_pair, sender_first, forces):
    r"""Fractions from measured contact forces: :math:`\eta_{j,i} = f^{down}_{j,i}/\sum_i f^{down}_{j,i}`.

    Parameters
    ----------
    forces : array_like, shape (M,) or (M, D)
        Per contact of ``contacts.pairs``: a vector force exerted by
        ``pairs[:, 0]`` on ``pairs[:, 1]``, or a scalar normal force
        (compressive positive), directed along the contact normal
        (:func:`contact_force_vectors`).
    edge_pair : (E,) index of the contact of each edge; sender_first : (E,) bool,
        True where the sender is ``pairs[:, 0]``.

    Returns
    -------
    q : ndarray (E,)
    negative : DataFrame
        Edges whose downward force component is negative (they carry 0).
    """
    F = contact_force_vectors(pk, contacts, forces)
    f = np.where(sender_first[:, None], F[edge_pair], -F[edge_pair])
    fdown = f @ pk.down
    neg = fdown < 0
    negative = pd.DataFrame({"sender": src[neg], "supporter": dst[neg], "f_down": fdown[neg]})
    return normalise_rows(src, np.where(neg, 0.0, fdown), pk.n), negative
