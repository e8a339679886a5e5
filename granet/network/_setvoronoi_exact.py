r"""Exact certification of the sampled set-Voronoi vertices (numba kernels).

A vertex of the set (additively weighted) Voronoi diagram of disks or
spheres is the centre :math:`v` of a ball tangent to D+1 grains,
:math:`|v-c_a| - r_a = R` for the D+1 grains ``a``, that no other grain's
surface enters: :math:`|v-c_b| - r_b \ge R`. Two grains are neighbours
when a vertex is shared by both.

The sampled triangulation (:mod:`._setvoronoi`) proposes the vertices: the
sample simplices whose D+1 samples belong to D+1 different grains. Each is
solved in closed form (subtracting the squared tangency equations leaves a
linear system for :math:`v` in terms of :math:`R`, then a quadratic in
:math:`R`; the root nearest the sampled vertex is taken) and tested against
every grain that can reach the ball (a cell grid of one largest diameter;
for balls reaching far outside the packing, the grains adjacent to its grains
in the sampled triangulation). A proposed
vertex that fails the test (a near-degenerate configuration that sampling
resolved wrongly) is repaired: every (D+1)-subset of the cluster formed by
its grains and the grains whose surfaces come close to its ball is solved and
tested, and the empty balls replace it.
"""

import numpy as np
from .._jit import njit

__all__ = ["certify", "repair", "check_edges", "cell_grid", "axis_point_free"]


def cell_grid(X, Rr):
    """A uniform cell grid over the rows (cells of one largest diameter).

    Returns the tuple ``(lo, cell, dims, start, order, rmax)`` the kernels use:
    the rows of cell ``c`` (row-major index) are ``order[start[c]:start[c+1]]``.
    """
    rmax = float(Rr.max())
    cell = 2.0 * rmax
    lo = X.min(axis=0)
    ijk = np.floor((X - lo) / cell).astype(np.int64)
    dims = ijk.max(axis=0) + 1
    cid = np.zeros(X.shape[0], dtype=np.int64)
    for k in range(X.shape[1]):
        cid = cid * dims[k] + ijk[:, k]
    order = np.argsort(cid, kind="stable")
    start = np.zeros(int(np.prod(dims)) + 1, dtype=np.int64)
    np.cumsum(np.bincount(cid, minlength=start.size - 1), out=start[1:])
    return (lo.astype(np.float64), cell, dims.astype(np.int64), start, order.astype(np.int64), rmax)


@njit(cache=True)
def _solve_ball(X, Rr, rows, v0, out_v):
    """Tangent ball of the D+1 grains ``rows`` nearest ``v0``.

    Returns (R, status): status 0 solved, 2 no real tangent ball, 3 degenerate (a
    family of tangent balls). Centres in one hyperplane are solved by :func:`_solve_flat`.
    """
    d = X.shape[1]
    a0 = rows[0]
    r0 = Rr[a0]
    A = np.zeros((d, d))
    b = np.zeros(d)
    g = np.zeros(d)
    for k in range(d):
        a = rows[k + 1]
        cc = 0.0
        for m in range(d):
            c = X[a, m] - X[a0, m]
            A[k, m] = 2.0 * c
            cc += c * c
        b[k] = cc - Rr[a] ** 2 + r0 * r0
        g[k] = 2.0 * (Rr[a] - r0)
    inv = np.zeros((d, d))
    if _flat(A) or not _inv_small(A, inv, 1e-12):
        return _solve_flat(X, Rr, rows, v0, out_v)
    p = np.zeros(d)
    q = np.zeros(d)
    for i in range(d):
        for j in range(d):
            p[i] += inv[i, j] * b[j]
            q[i] -= inv[i, j] * g[j]
    qa = -1.0
    qb = -r0
    qc = -r0 * r0
    for i in range(d):
        qa += q[i] * q[i]
        qb += p[i] * q[i]
        qc += p[i] * p[i]
    # qa R^2 + 2 qb R + qc = 0
    roots = np.empty(2)
    nr = 0
    if abs(qa) < 1e-14 * (1.0 + abs(qb)):
        if qb != 0.0:
            roots[0] = -qc / (2.0 * qb)
            nr = 1
    else:
        disc = qb * qb - qa * qc
        if disc < 0.0:
            if disc < -1e-12 * (qb * qb + abs(qa * qc)):
                return 0.0, 2
            disc = 0.0
        s = np.sqrt(disc)
        # numerically stable pair of roots
        t = -(qb + s) if qb >= 0 else -(qb - s)
        if t != 0.0:
            roots[0] = t / qa
            roots[1] = qc / t
            nr = 2
        else:
            roots[0] = 0.0
            nr = 1
    best = -1.0
    bestR = 0.0
    ok = False
    for k in range(nr):
        R = roots[k]
        valid = True
        for m in range(d + 1):
            if R + Rr[rows[m]] < -1e-12 * (abs(R) + Rr[rows[m]]):
                valid = False
        if not valid:
            continue
        dist = 0.0
        for i in range(d):
            e = X[a0, i] + p[i] + q[i] * R - v0[i]
            dist += e * e
        if not ok or dist < best:
            best = dist
            bestR = R
            ok = True
    if not ok:
        return 0.0, 2
    for i in range(d):
        out_v[i] = X[a0, i] + p[i] + q[i] * bestR
    return bestR, 0


_FLAT = 1e-10  # centres this close to one hyperplane (relative volume) are taken as in it


@njit(cache=True)
def _flat(A):
    """True when the rows of ``A`` (edge vectors from one centre) span a volume below
    ``_FLAT`` times the product of their lengths: the centres lie in one hyperplane up to
    round-off (a turned collinear row). Their exact tangent ball would lie about a length over
    ``_FLAT`` away, decided by the noise of the coordinates."""
    d = A.shape[0]
    prod = 1.0
    for k in range(d):
        s = 0.0
        for m in range(d):
            s += A[k, m] * A[k, m]
        prod *= np.sqrt(s)
    if d == 2:
        det = A[0, 0] * A[1, 1] - A[0, 1] * A[1, 0]
    else:
        det = (A[0, 0] * (A[1, 1] * A[2, 2] - A[1, 2] * A[2, 1])
               - A[0, 1] * (A[1, 0] * A[2, 2] - A[1, 2] * A[2, 0])
               + A[0, 2] * (A[1, 0] * A[2, 1] - A[1, 1] * A[2, 0]))
    return abs(det) <= _FLAT * prod


@njit(cache=True)
def _solve_flat(X, Rr, rows, v0, out_v):
    r"""Tangent ball of D+1 grains whose centres lie in one hyperplane (collinear in 2D,
    coplanar in 3D), nearest ``v0``.

    In an orthonormal frame ``u`` of the hyperplane through ``c_0`` with normal ``n``, the
    centre is :math:`v = c_0 + U s + t n`; subtracting the squared tangency equations
    leaves D linear equations :math:`2 f_k \cdot s + 2 (r_k - r_0) R = |f_k|^2 - r_k^2 + r_0^2`
    (:math:`f_k = U^T (c_k - c_0)`) for :math:`(s, R)`, then
    :math:`t^2 = (R + r_0)^2 - |s|^2`: the two balls mirror each other across the
    hyperplane (the one on ``v0``'s side is taken). Status 0 solved, 2 no tangent ball (the
    linear equations inconsistent, :math:`t^2 < 0`, or a negative radius), 3 a family of
    balls (consistent singular equations, or centres within a lower-dimensional flat).
    """
    d = X.shape[1]
    a0 = rows[0]
    r0 = Rr[a0]
    e = np.zeros((d, d))
    big = -1
    emax = 0.0
    for k in range(d):
        s = 0.0
        for m in range(d):
            e[k, m] = X[rows[k + 1], m] - X[a0, m]
            s += e[k, m] ** 2
        if s > emax:
            emax = s
            big = k
    if big < 0:
        return 0.0, 3
    emax = np.sqrt(emax)
    U = np.zeros((d - 1, d))
    nrm = np.zeros(d)
    for m in range(d):
        U[0, m] = e[big, m] / emax
    if d == 2:
        nrm[0] = -U[0, 1]
        nrm[1] = U[0, 0]
    else:
        best = 0.0
        for i in range(d):
            for j in range(i + 1, d):
                c0 = e[i, 1] * e[j, 2] - e[i, 2] * e[j, 1]
                c1 = e[i, 2] * e[j, 0] - e[i, 0] * e[j, 2]
                c2 = e[i, 0] * e[j, 1] - e[i, 1] * e[j, 0]
                s = c0 * c0 + c1 * c1 + c2 * c2
                if s > best:
                    best = s
                    nrm[0], nrm[1], nrm[2] = c0, c1, c2
        if best <= (_FLAT * emax * emax) ** 2:  # collinear centres
            return _solve_line(X, Rr, rows, e[big] / emax)
        best = np.sqrt(best)
        for m in range(d):
            nrm[m] /= best
        U[1, 0] = nrm[1] * U[0, 2] - nrm[2] * U[0, 1]
        U[1, 1] = nrm[2] * U[0, 0] - nrm[0] * U[0, 2]
        U[1, 2] = nrm[0] * U[0, 1] - nrm[1] * U[0, 0]
    M = np.zeros((d, d))
    h = np.zeros(d)
    hscale = 0.0
    for k in range(d):
        ff = 0.0
        for j in range(d - 1):
            f = 0.0
            for m in range(d):
                f += U[j, m] * e[k, m]
            M[k, j] = 2.0 * f
            ff += f * f
        rk = Rr[rows[k + 1]]
        M[k, d - 1] = 2.0 * (rk - r0)
        h[k] = ff - rk * rk + r0 * r0
        hscale = max(hscale, ff + rk * rk + r0 * r0)
    inv = np.zeros((d, d))
    if not _inv_small(M, inv, 1e-12):
        # singular: consistent (a family of balls) when h is orthogonal to the left null
        # vector y of M (y M = 0)
        y = np.zeros(d)
        if d == 2:
            j = 0 if abs(M[0, 0]) + abs(M[1, 0]) >= abs(M[0, 1]) + abs(M[1, 1]) else 1
            y[0], y[1] = M[1, j], -M[0, j]
        else:
            best = 0.0
            for i in range(d):
                for j in range(i + 1, d):
                    c0 = M[1, i] * M[2, j] - M[2, i] * M[1, j]
                    c1 = M[2, i] * M[0, j] - M[0, i] * M[2, j]
                    c2 = M[0, i] * M[1, j] - M[1, i] * M[0, j]
                    s = c0 * c0 + c1 * c1 + c2 * c2
                    if s > best:
                        best = s
                        y[0], y[1], y[2] = c0, c1, c2
        yn = 0.0
        yh = 0.0
        for k in range(d):
            yn += y[k] * y[k]
            yh += y[k] * h[k]
        if yn == 0.0 or abs(yh) <= 1e-9 * np.sqrt(yn) * hscale:
            return 0.0, 3
        return 0.0, 2
    z = np.zeros(d)
    for i in range(d):
        for j in range(d):
            z[i] += inv[i, j] * h[j]
    R = z[d - 1]
    t2 = (R + r0) ** 2
    for j in range(d - 1):
        t2 -= z[j] * z[j]
    if t2 < 0.0:
        if t2 < -1e-12 * ((R + r0) ** 2 + emax * emax):
            return 0.0, 2
        t2 = 0.0
    for m in range(d + 1):
        if R + Rr[rows[m]] < -1e-12 * (abs(R) + Rr[rows[m]]):
            return 0.0, 2
    side = 0.0
    for m in range(d):
        side += nrm[m] * (v0[m] - X[a0, m])
    t = np.sqrt(t2) if side >= 0.0 else -np.sqrt(t2)
    for m in range(d):
        acc = X[a0, m] + t * nrm[m]
        for j in range(d - 1):
            acc += z[j] * U[j, m]
        out_v[m] = acc
    return R, 0


@njit(cache=True)
def _solve_line(X, Rr, rows, u):
    r"""Four spheres with centres on one line (unit vector ``u``): status 2 or 3, never solved.

    A tangent ball's centre :math:`c_0 + s u + w` (:math:`w \perp u`) has the three linear
    equations :math:`2 f_k s + 2 (r_k - r_0) R = f_k^2 - r_k^2 + r_0^2` in two unknowns: when
    they are consistent (the right side in the span of the columns), every :math:`w` of one
    length gives a ball (a circle of them, status 3); else there is none (status 2).
    """
    a0 = rows[0]
    r0 = Rr[a0]
    c1 = np.zeros(3)
    c2 = np.zeros(3)
    h = np.zeros(3)
    for k in range(3):
        f = 0.0
        for m in range(3):
            f += (X[rows[k + 1], m] - X[a0, m]) * u[m]
        rk = Rr[rows[k + 1]]
        c1[k] = 2.0 * f
        c2[k] = 2.0 * (rk - r0)
        h[k] = f * f - rk * rk + r0 * r0
    n1, n2, nh = np.sqrt(np.sum(c1 * c1)), np.sqrt(np.sum(c2 * c2)), np.sqrt(np.sum(h * h))
    x12 = np.cross(c1, c2)
    if np.sqrt(np.sum(x12 * x12)) > _FLAT * n1 * n2:  # rank 2: h in the plane of the columns
        consistent = abs(np.sum(x12 * h)) <= 1e-9 * n1 * n2 * nh
    else:  # rank 1 (c1 != 0: the centres are distinct): h along c1
        xh = np.cross(c1, h)
        consistent = np.sqrt(np.sum(xh * xh)) <= 1e-9 * n1 * nh
    return 0.0, 3 if consistent else 2


@njit(cache=True)
def _near(v, Q, lo, cell, dims, start, order, buf, maxcells):
    """Rows of the cell grid whose cells meet the cube ``v ± Q``.

    Returns the count, -1 if ``buf`` overflows, -2 if the cube spans more
    than ``maxcells`` cells (a ball far outside the packing).
    """
    d = v.shape[0]
    imin = np.empty(d, dtype=np.int64)
    imax = np.empty(d, dtype=np.int64)
    count = 1
    for k in range(d):
        a = int(np.floor((v[k] - Q - lo[k]) / cell))
        b = int(np.floor((v[k] + Q - lo[k]) / cell))
        a = max(a, 0)
        b = min(b, dims[k] - 1)
        if a > b:
            return 0
        imin[k] = a
        imax[k] = b
        count *= b - a + 1
    if count > maxcells:
        return -2
    idx = imin.copy()
    nb = 0
    while True:
        cid = 0
        for k in range(d):
            cid = cid * dims[k] + idx[k]
        for q in range(start[cid], start[cid + 1]):
            if nb >= buf.shape[0]:
                return -1
            buf[nb] = order[q]
            nb += 1
        k = d - 1
        while k >= 0 and idx[k] == imax[k]:
            idx[k] = imin[k]
            k -= 1
        if k < 0:
            break
        idx[k] += 1
    return nb


@njit(cache=True)
def _empty_grid(X, Rr, rows, v, R, grid, indptr, indices, tol, buf):
    """No grain enters the ball (v, R): all grains within reach via the cell grid
    (the sampled neighbours of ``rows`` for balls reaching far outside)."""
    lo, cell, dims, start, order, rmax = grid
    nb = _near(v, R + rmax + tol, lo, cell, dims, start, order, buf, 4096)
    if nb < 0:
        return _empty(X, Rr, rows, v, R, indptr, indices, tol)
    nrow = rows.shape[0]
    for m in range(nb):
        b = buf[m]
        if not _in(b, rows, nrow) and _enters(X, Rr, b, v, R, tol):
            return False
    return True


@njit(cache=True)
def _enters(X, Rr, b, v, R, tol):
    """True when grain b's surface comes closer than R - tol to v."""
    s = 0.0
    for i in range(X.shape[1]):
        e = v[i] - X[b, i]
        s += e * e
    return np.sqrt(s) - Rr[b] < R - tol


@njit(cache=True)
def _in(x, arr, n):
    for k in range(n):
        if arr[k] == x:
            return True
    return False


@njit(cache=True)
def _empty(X, Rr, rows, v, R, indptr, indices, tol):
    """True when no grain adjacent to ``rows`` enters the ball (v, R)."""
    nrow = rows.shape[0]
    for m in range(nrow):
        a = rows[m]
        for k in range(indptr[a], indptr[a + 1]):
            b = indices[k]
            if not _in(b, rows, nrow) and _enters(X, Rr, b, v, R, tol):
                return False
    return True


@njit(cache=True, nogil=True)
def certify(X, Rr, tuples, v0, indptr, indices, tol, grid):
    """Solve and test every proposed vertex.

    Returns
    -------
    status : (T,) int8
        0: the ball exists and is empty (a true vertex); 1: another grain
        enters it; 2: no tangent ball; 3: degenerate (a family of tangent
        balls, see :func:`_solve_flat`).
    v : (T, D) ball centres (the sampled vertex when unsolved)
    R : (T,) ball radii (mean surface distance from the sampled vertex when unsolved)
    """
    T = tuples.shape[0]
    d = X.shape[1]
    k1 = tuples.shape[1]
    status = np.zeros(T, dtype=np.int8)
    v = v0.copy()
    R = np.zeros(T)
    buf = np.zeros(d)
    near = np.empty(65536, dtype=np.int64)
    for t in range(T):
        rows = tuples[t]
        Rt, st = _solve_ball(X, Rr, rows, v0[t], buf)
        if st == 0:
            for i in range(d):
                v[t, i] = buf[i]
            R[t] = Rt
            if not _empty_grid(X, Rr, rows, buf, Rt, grid, indptr, indices, tol, near):
                status[t] = 1
        else:
            status[t] = st
            acc = 0.0
            for m in range(k1):
                s = 0.0
                for i in range(d):
                    e = v0[t, i] - X[rows[m], i]
                    s += e * e
                acc += np.sqrt(s) - Rr[rows[m]]
            R[t] = acc / k1
    return status, v, R


@njit(cache=True, nogil=True)
def repair(X, Rr, tuples, v, R, indptr, indices, tol, slack, reach, cmax, grid, self_ok):
    """Empty tangent balls among the subsets of the cluster of each failed vertex.

    Parameters
    ----------
    tuples, v, R : the failed proposals (rows, vertex, radius estimate).
    slack : grains whose surface is within ``R + slack`` of ``v`` join the cluster.
    reach : a repaired ball centre must lie within ``reach`` of ``v``.
    cmax : largest cluster.
    self_ok : (T,) bool, the proposal itself may be an answer (edge conflicts).

    Returns
    -------
    found : (F, D+1) rows of the certified balls (with repeats)
    source : (F,) index of the failed proposal each came from
    """
    T = tuples.shape[0]
    d = X.shape[1]
    k1 = d + 1
    ncomb = 1
    for m in range(k1):
        ncomb = ncomb * (cmax - m) // (m + 1)
    cap = T * ncomb + 1
    found = np.empty((cap, k1), dtype=np.int64)
    source = np.empty(cap, dtype=np.int64)
    nf = 0
    cand = np.empty(4096, dtype=np.int64)
    gapc = np.empty(4096)
    cl = np.empty(cmax, dtype=np.int64)
    sub = np.empty(k1, dtype=np.int64)
    buf = np.zeros(d)
    near = np.empty(65536, dtype=np.int64)
    near2 = np.empty(65536, dtype=np.int64)
    lo, cell, dims, start, order, rmax = grid
    for t in range(T):
        rows = tuples[t]
        nc = 0
        for m in range(k1):
            cl[m] = rows[m]
        # grains near the ball (cell grid; else the sampled neighbours of its grains),
        # ordered by how far they stay out of it
        nb = _near(v[t], abs(R[t]) + slack + rmax, lo, cell, dims, start, order, near, 4096)
        if nb < 0:
            nb = 0
            for m in range(k1):
                a = rows[m]
                for k in range(indptr[a], indptr[a + 1]):
                    if nb < near.shape[0]:
                        near[nb] = indices[k]
                        nb += 1
        for q in range(nb):
            b = near[q]
            if _in(b, rows, k1) or _in(b, cand, nc) or nc >= cand.shape[0]:
                continue
            s = 0.0
            for i in range(d):
                e = v[t, i] - X[b, i]
                s += e * e
            g = np.sqrt(s) - Rr[b] - R[t]
            if g < slack:
                cand[nc] = b
                gapc[nc] = g
                nc += 1
        rank = np.argsort(gapc[:nc])
        ncl = k1
        for m in range(min(nc, cmax - k1)):
            cl[ncl] = cand[rank[m]]
            ncl += 1
        # enumerate the (D+1)-subsets of the cluster, except the proposal itself
        idx = np.arange(k1)
        while True:
            if self_ok[t] or idx[k1 - 1] >= k1:  # not the failed proposal (indices 0..D)
                for m in range(k1):
                    sub[m] = cl[idx[m]]
                Rt, st = _solve_ball(X, Rr, sub, v[t], buf)
                if st == 0:
                    s = 0.0
                    for i in range(d):
                        e = buf[i] - v[t, i]
                        s += e * e
                    if np.sqrt(s) <= reach and _empty_grid(X, Rr, sub, buf, Rt, grid, indptr,
                                                           indices, tol, near2):
                        if nf < cap:
                            for m in range(k1):
                                found[nf, m] = sub[m]
                            source[nf] = t
                            nf += 1
            # next combination
            j = k1 - 1
            while j >= 0 and idx[j] == ncl - k1 + j:
                j -= 1
            if j < 0:
                break
            idx[j] += 1
            for m in range(j + 1, k1):
                idx[m] = idx[m - 1] + 1
    return found[:nf], source[:nf]


@njit(cache=True)
def _inv_small(A, inv, rel=1e-13):
    """Inverse of a 2x2 or 3x3 matrix by cofactors into ``inv``; False when singular.

    Singular: ``|det|`` below ``rel`` times the sum of the magnitudes of its terms.
    """
    d = A.shape[0]
    if d == 2:
        det = A[0, 0] * A[1, 1] - A[0, 1] * A[1, 0]
        scale = abs(A[0, 0] * A[1, 1]) + abs(A[0, 1] * A[1, 0])
        if scale == 0.0 or abs(det) < rel * scale:
            return False
        inv[0, 0] = A[1, 1] / det
        inv[0, 1] = -A[0, 1] / det
        inv[1, 0] = -A[1, 0] / det
        inv[1, 1] = A[0, 0] / det
        return True
    for i in range(3):
        for j in range(3):
            i1, i2 = (i + 1) % 3, (i + 2) % 3
            j1, j2 = (j + 1) % 3, (j + 2) % 3
            inv[j, i] = A[i1, j1] * A[i2, j2] - A[i1, j2] * A[i2, j1]
    det = A[0, 0] * inv[0, 0] + A[0, 1] * inv[1, 0] + A[0, 2] * inv[2, 0]
    scale = 0.0
    for i in range(3):
        scale += abs(A[0, i] * inv[i, 0])
    if scale == 0.0 or abs(det) < rel * scale:
        return False
    for i in range(3):
        for j in range(3):
            inv[i, j] /= det
    return True


@njit(cache=True, nogil=True)
def check_edges(X, Rr, edges, v1, v2, grid, indptr, indices, tol):
    """Look for a grain whose cell cuts a Voronoi edge between two certified vertices.

    The edge of the D grains ``edges[e]`` runs from ``v1[e]`` to ``v2[e]``.
    At the fractions 1/4, 1/2 and 3/4 of the way, the point of the edge in the
    plane perpendicular to ``v2 - v1`` is found by Newton's method and its
    ball tested for emptiness. A vertex test alone cannot see a cell that
    enters the middle of an edge and leaves it again (CGAL's "edge conflict").

    Returns
    -------
    intruder : (E,) row of the grain found inside a ball, or -1
    p : (E, D) the point of the edge where it was found
    R : (E,) the ball radius there
    """
    E = edges.shape[0]
    d = X.shape[1]
    intruder = np.full(E, -1, dtype=np.int64)
    P = np.zeros((E, d))
    RR = np.zeros(E)
    A = np.zeros((d, d))
    inv = np.zeros((d, d))
    F = np.zeros(d)
    x = np.zeros(d)
    u = np.zeros(d)
    g0 = np.zeros(d)
    near = np.empty(65536, dtype=np.int64)
    lo, cell, dims, start, order, rmax = grid
    for e in range(E):
        L = 0.0
        for i in range(d):
            u[i] = v2[e, i] - v1[e, i]
            L += u[i] * u[i]
        L = np.sqrt(L)
        if L < 1e-9 * rmax:
            continue
        for i in range(d):
            u[i] /= L
        rows = edges[e]
        for frac in (0.5, 0.25, 0.75):
            for i in range(d):
                x[i] = v1[e, i] + frac * (v2[e, i] - v1[e, i])
            m0 = x.copy()
            ok = False
            for it in range(30):
                # distances and gradients
                a0 = rows[0]
                s = 0.0
                for i in range(d):
                    g0[i] = x[i] - X[a0, i]
                    s += g0[i] * g0[i]
                n0 = np.sqrt(s)
                if n0 == 0.0:
                    break
                f0 = n0 - Rr[a0]
                for k in range(1, d):
                    a = rows[k]
                    s = 0.0
                    for i in range(d):
                        s += (x[i] - X[a, i]) ** 2
                    na = np.sqrt(s)
                    if na == 0.0:
                        break
                    F[k - 1] = (na - Rr[a]) - f0
                    for i in range(d):
                        A[k - 1, i] = (x[i] - X[a, i]) / na - g0[i] / n0
                s = 0.0
                for i in range(d):
                    A[d - 1, i] = u[i]
                    s += u[i] * (x[i] - m0[i])
                F[d - 1] = s
                if not _inv_small(A, inv):
                    break
                step = 0.0
                for i in range(d):
                    dx = 0.0
                    for j in range(d):
                        dx += inv[i, j] * F[j]
                    x[i] -= dx
                    step += dx * dx
                if np.sqrt(step) < 1e-12 * (1.0 + L):
                    ok = True
                    break
            if not ok:
                continue
            s = 0.0
            for i in range(d):
                s += (x[i] - X[rows[0], i]) ** 2
            Rx = np.sqrt(s) - Rr[rows[0]]
            dist_back = 0.0
            for i in range(d):
                dist_back += (x[i] - m0[i]) ** 2
            if np.sqrt(dist_back) > L + Rx + rmax:
                continue  # converged onto another branch far away
            nb = _near(x, Rx + rmax + tol, lo, cell, dims, start, order, near, 4096)
            if nb < 0:
                continue  # far outside the packing
            best = -tol
            who = -1
            for q in range(nb):
                b = near[q]
                if _in(b, rows, d):
                    continue
                s = 0.0
                for i in range(d):
                    s += (x[i] - X[b, i]) ** 2
                gap = np.sqrt(s) - Rr[b] - Rx
                if gap < best:
                    best = gap
                    who = b
            if who >= 0:
                intruder[e] = who
                for i in range(d):
                    P[e, i] = x[i]
                RR[e] = Rx
                break
    return intruder, P, RR


@njit(cache=True, nogil=True)
def axis_point_free(X, Rr, a, b, grid, indptr, indices, tol):
    r"""Whether the point of each pair's bisector on the segment of its centres is in no
    other cell.

    The point :math:`p = c_a + \tfrac{1}{2}(d + r_a - r_b)\,u` (``u`` the unit vector from
    :math:`c_a` to :math:`c_b`, ``d`` their distance) is equally far,
    :math:`R = (d - r_a - r_b)/2`, from both surfaces. When no other grain's surface comes
    closer than ``R - tol``, the two cells share ``p``: a certificate (sufficient, not
    necessary) that ``a`` and ``b`` are neighbours, which needs no vertex. In 2D it is
    also necessary for a face without vertex (the whole branch of the bisector, which
    crosses the segment). False when one grain holds the other (:math:`|r_a - r_b| \ge d`).
    """
    P = a.shape[0]
    d = X.shape[1]
    out = np.zeros(P, dtype=np.bool_)
    p = np.zeros(d)
    rows = np.zeros(2, dtype=np.int64)
    near = np.empty(65536, dtype=np.int64)
    for k in range(P):
        ia, ib = a[k], b[k]
        s = 0.0
        for i in range(d):
            s += (X[ib, i] - X[ia, i]) ** 2
        dist = np.sqrt(s)
        if not dist > abs(Rr[ia] - Rr[ib]):
            continue
        f = 0.5 * (dist + Rr[ia] - Rr[ib]) / dist
        for i in range(d):
            p[i] = X[ia, i] + f * (X[ib, i] - X[ia, i])
        rows[0], rows[1] = ia, ib
        out[k] = _empty_grid(X, Rr, rows, p, 0.5 * (dist - Rr[ia] - Rr[ib]), grid, indptr,
                             indices, tol, near)
    return out
