"""3D rigidity from the rigidity matrix of the actual positions (private).

Grains are points (3 velocity components, frictionless bars) or rigid bodies
(velocity v and angular velocity ω; a sticking contact fixes the relative
velocity at the contact point, 3 rows; a sliding one its normal part, 1 row);
walls are rigid bodies. The motions are the null space of the matrix, from a
dense singular value decomposition (numpy's rank tolerance by default). A set
of bodies is rigid when every motion restricted to it is a rigid-body motion
to within :data:`MOTION_TOL` (the motions are orthonormal).
"""

import numpy as np
import scipy.sparse as sp

from .._errors import InputError

#: largest number of velocity unknowns the dense decomposition takes
MAX_DOF = 12_000
#: residual of a motion off the rigid-body motions of a set that still counts as rigid
MOTION_TOL = 1e-8


def _cross_matrix(r):
    """(K, 3, 3) matrices [r]x with [r]x w = r x w."""
    z = np.zeros(len(r))
    return np.stack([np.stack([z, -r[:, 2], r[:, 1]], 1), np.stack([r[:, 2], z, -r[:, 0]], 1),
                     np.stack([-r[:, 1], r[:, 0], z], 1)], 1)


def rank_game(pk, ci, cj, n_wall_contacts, n_walls, frictional, sliding, rank_tol, wall_normal=None):
    """(rank, rows, cluster label per contact (-1: none), unknowns) of the 3D framework."""
    n = pk.n
    nb = n + n_walls
    body = np.zeros(nb, bool)
    body[n:] = True
    if frictional:
        body[:] = True
    dof = np.where(body, 6, 3)
    start = np.r_[0, np.cumsum(dof)[:-1]]
    cols = int(dof.sum())
    if cols > MAX_DOF:
        raise InputError(f"the 3D rigidity matrix has {cols} unknowns; the dense rank method takes at most "
                         f"{MAX_DOF} (about {MAX_DOF // 3} frictionless grains): analyse a part of the packing")
    X = np.zeros((nb, 3))
    X[:n] = pk.centres
    R = pk.radii
    m = ci.size
    mp = m - n_wall_contacts
    nrm = np.zeros((m, 3))
    pt = np.zeros((m, 3))
    if mp:
        br = pk.displacement(ci[:mp], cj[:mp])
        dist = np.linalg.norm(br, axis=1)
        nrm[:mp] = br / np.where(dist > 0, dist, 1.0)[:, None]
        t = R[ci[:mp]] / (R[ci[:mp]] + R[cj[:mp]])
        pt[:mp] = X[ci[:mp]] + t[:, None] * br
    if n_wall_contacts:
        down = np.asarray(pk.down, float)
        wn = np.tile(down, (n_wall_contacts, 1)) if wall_normal is None else wall_normal
        g = ci[mp:]
        nrm[mp:] = wn
        pt[mp:] = X[g] + R[g][:, None] * wn
        for w in range(n_walls):     # a wall's reference point: the mean of its contact points
            sel = cj[mp:] == n + w
            X[n + w] = pt[mp:][sel].mean(axis=0)
    rows_i, rows_c, rows_v = [], [], []
    r = 0

    def add(dirs, k):
        """Rows d·(u_j(p) - u_i(p)) for the contacts k, one per direction in dirs (K, q, 3)."""
        nonlocal r
        q = dirs.shape[1]
        for side, sign in ((ci, -1.0), (cj, 1.0)):
            b = side[k]
            for s in range(q):
                d = dirs[:, s]
                rid = r + np.arange(k.size) * q + s
                for a in range(3):
                    rows_i.append(rid)
                    rows_c.append(start[b] + a)
                    rows_v.append(sign * d[:, a])
                isb = body[b]
                if isb.any():
                    lever = pt[k[isb]] - X[b[isb]]              # d·(ω × lever) = (lever × d)·ω
                    c = np.cross(lever, d[isb])
                    for a in range(3):
                        rows_i.append(rid[isb])
                        rows_c.append(start[b[isb]] + 3 + a)
                        rows_v.append(sign * c[:, a])
        r += k.size * q

    k_all = np.arange(m)
    if frictional:
        k1, k3 = k_all[sliding], k_all[~sliding]
        add(nrm[k1][:, None, :], k1)
        add(np.tile(np.eye(3), (k3.size, 1, 1)), k3)
    else:
        add(nrm[:, None, :], k_all)
    M = sp.csr_matrix((np.concatenate(rows_v) if rows_v else np.zeros(0),
                       (np.concatenate(rows_i) if rows_i else np.zeros(0, int),
                        np.concatenate(rows_c) if rows_c else np.zeros(0, int))), shape=(r, cols))
    D = M.toarray()
    if r:
        _, s, Vt = np.linalg.svd(D, full_matrices=True)
        tol = s.max(initial=0.0) * max(D.shape) * np.finfo(float).eps if rank_tol is None else float(rank_tol)
        rank = int(np.sum(s > tol))
    else:
        Vt, rank = np.eye(cols), 0
    F = Vt[rank:].T                                     # (cols, f) orthonormal motions
    comp = _clusters(nb, ci, cj, body, start, X, F)
    return rank, r, comp, cols


def _rigid(S, body, start, X, F):
    """Every motion restricted to S is a rigid-body motion (to MOTION_TOL)."""
    if F.shape[1] == 0:
        return True
    S = np.asarray(S)
    A, idx = [], []
    for v in S:
        A.append(np.c_[np.eye(3), -_cross_matrix(X[v][None])[0]])     # v + ω × x = v - [x]x ω
        idx.extend(start[v] + np.arange(3))
        if body[v]:
            A.append(np.c_[np.zeros((3, 3)), np.eye(3)])
            idx.extend(start[v] + 3 + np.arange(3))
    A = np.vstack(A)
    V = F[np.asarray(idx)]
    Q, _ = np.linalg.qr(A)
    res = V - Q @ (Q.T @ V)
    return float(np.abs(res).max(initial=0.0)) <= MOTION_TOL


def _clusters(nb, ci, cj, body, start, X, F):
    """Rigid component label per contact, grown over neighbours from each unlabelled contact."""
    m = ci.size
    adj = [[] for _ in range(nb)]
    for k in range(m):
        adj[ci[k]].append(cj[k])
        adj[cj[k]].append(ci[k])
    comp = np.full(m, -1, np.int64)
    tried = np.zeros(m, bool)
    label = 0
    for k in range(m):
        if comp[k] >= 0 or tried[k]:
            continue
        tried[k] = True
        S = [int(ci[k]), int(cj[k])]
        if not _rigid(S, body, start, X, F):
            continue
        inS = {S[0], S[1]}
        queue = list(S)
        out = set()
        while queue:
            x = queue.pop()
            for w in adj[x]:
                if w in inS or w in out:
                    continue
                if _rigid(S + [w], body, start, X, F):
                    S.append(w)
                    inS.add(w)
                    queue.append(w)
                else:
                    out.add(w)
            if not queue:      # a body rigid with the grown set may have been refused earlier
                again = [w for w in out if _rigid(S + [w], body, start, X, F)]
                for w in again:
                    out.discard(w)
                    S.append(w)
                    inS.add(w)
                    queue.append(w)
        sel = np.isin(ci, S) & np.isin(cj, S) & (comp < 0)
        comp[sel] = label
        tried[sel] = True
        label += 1
    return comp
