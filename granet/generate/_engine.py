"""Sequential-deposition engine (numba, private).

A grain is dropped (or released from a given position), falls along
``-e_z``, rolls by steepest descent over the grains already present and stops
when it rests on D grains with its weight inside their cone of normals, or on
the floor ``z = 0``. The motion is exact and event driven: between events the
centre moves on a straight line (free fall), on a great circle around one
support (rolling on one grain, in the vertical plane) or, in 3D, on the
circle of points touching two supports; the next event (first new contact,
the floor, a support force vanishing, the equator of a single support) is
found in closed form, as the first root of ``a + b cos t + c sin t``.

At every event the active supports are those of the projection of gravity on
the cone of feasible motions (a tiny KKT problem, solved by enumerating the
at most 2^4 subsets). Coordinates are 3-vectors ``(x, y, z)``; in 2D the
``y`` column is 0 and every motion stays in the ``xz`` plane.

Grains live in a cell grid (linked lists, columns of width >= one largest
diameter), periodic in the horizontal axes and growing upwards.

:func:`settle_auto` (the perturbations' entry) runs :func:`settle` as plain
Python (:func:`granet._jit.interpreted`) while the work is small:
re-settling the few hundred grains above a removed one takes 0.2-0.7 s that
way, against 5-10 s to compile the engine (its kernels are the largest in
granet); :func:`granet.generate.deposition` always compiles it. The results
are identical: the kernels use ``math`` (not ``np``) for every
transcendental function, and the tests compare both ways bit for bit.
"""

import math

import numpy as np
from .._jit import compiled, interpreted, njit

_BIG = 1e300
_TWO_PI = 2.0 * np.pi
_ANGTOL = 1e-11      # an entry angle this close below 2*pi counts as "touching now"
_STABLE_V = 1e-9     # |projected gravity| below this: at rest
_OVERLAP = 1e-10     # final check: overlap allowed, relative to the pair's contact distance


@njit(cache=True, interpret=0)
def _entry(a, b, c, tmax):
    """Smallest t in [0, tmax] where f(t) = a + b cos t + c sin t goes from >= 0 to < 0."""
    rho = np.sqrt(b * b + c * c)
    if rho < 1e-300:
        return _BIG
    cc = -a / rho
    if cc <= -1.0:
        return _BIG
    if cc >= 1.0:
        return 0.0
    t = (math.atan2(c, b) + math.acos(cc)) % _TWO_PI
    if t > _TWO_PI - _ANGTOL:
        return 0.0
    if t <= tmax:
        return t
    return _BIG


@njit(cache=True, interpret=0)
def _insert(j, X, head, nxt, cellof, coltop, gp, gi):
    """Put grain j in its cell (growing the grid upwards); returns the head array."""
    ncx, ncy = gi[0], gi[1]
    ix = int(np.floor(X[j, 0] / gp[2])) % ncx
    iy = int(np.floor(X[j, 1] / gp[3])) % ncy if gi[3] == 3 else 0
    iz = max(int(np.floor(X[j, 2] / gp[4])), 0)
    ncol = ncx * ncy
    if iz >= gi[2]:
        cap = max(2 * gi[2], iz + 16)
        h2 = np.full(cap * ncol, -1, np.int64)
        for k in range(head.size):  # not h2[:head.size] = head: its shape check compiles for ~1 s
            h2[k] = head[k]
        head = h2
        gi[2] = cap
    col = iy * ncx + ix
    c = iz * ncol + col
    nxt[j] = head[c]
    head[c] = j
    cellof[j] = c
    if X[j, 2] > coltop[col]:
        coltop[col] = X[j, 2]
    return head


@njit(cache=True, interpret=0)
def _gather(lo, hi, head, nxt, gp, gi, buf, shx, shy):
    """Grains in the cells meeting the box [lo, hi] (unwrapped coordinates).

    Returns the count m; ``buf[:m]`` are grain indices and ``shx, shy`` the
    periodic shifts to add to their stored centres.
    """
    ncx, ncy, nzcap = gi[0], gi[1], gi[2]
    ix0 = int(np.floor(lo[0] / gp[2]))
    ix1 = int(np.floor(hi[0] / gp[2]))
    if ix1 - ix0 + 1 > ncx:
        ix1 = ix0 + ncx - 1
    if gi[3] == 3:
        iy0 = int(np.floor(lo[1] / gp[3]))
        iy1 = int(np.floor(hi[1] / gp[3]))
        if iy1 - iy0 + 1 > ncy:
            iy1 = iy0 + ncy - 1
    else:
        iy0 = 0
        iy1 = 0
    iz0 = max(0, int(np.floor(lo[2] / gp[4])))
    iz1 = min(nzcap - 1, int(np.floor(hi[2] / gp[4])))
    m = 0
    for iz in range(iz0, iz1 + 1):
        for iy in range(iy0, iy1 + 1):
            wy = iy % ncy
            sy = ((iy - wy) // ncy) * gp[1]
            for ix in range(ix0, ix1 + 1):
                wx = ix % ncx
                sx = ((ix - wx) // ncx) * gp[0]
                j = head[(iz * ncy + wy) * ncx + wx]
                while j >= 0:
                    buf[m] = j
                    shx[m] = sx
                    shy[m] = sy
                    m += 1
                    j = nxt[j]
    return m


@njit(cache=True, interpret=0)
def _kkt(N, nc, v):
    """Project gravity (0, 0, -1) on the cone {u : u . N[k] >= 0}.

    Returns the bit mask of the supports that push (lambda > 0); ``v`` gets the
    projected gravity (the direction of motion). -1 if no subset is consistent.
    """
    best = -1
    for size in range(0, min(nc, 3) + 1):
        for mask in range(1 << nc):
            cnt = 0
            idx0 = -1
            idx1 = -1
            idx2 = -1
            for k in range(nc):
                if (mask >> k) & 1:
                    if cnt == 0:
                        idx0 = k
                    elif cnt == 1:
                        idx1 = k
                    else:
                        idx2 = k
                    cnt += 1
            if cnt != size:
                continue
            v[0] = 0.0
            v[1] = 0.0
            v[2] = -1.0
            ok = True
            if size == 1:
                la = N[idx0, 2]
                if la <= 0.0:
                    ok = False
                else:
                    for d in range(3):
                        v[d] += la * N[idx0, d]
            elif size == 2:
                # cross product t = n1 x n2: the motion keeping both contacts is along t
                t0 = N[idx0, 1] * N[idx1, 2] - N[idx0, 2] * N[idx1, 1]
                t1 = N[idx0, 2] * N[idx1, 0] - N[idx0, 0] * N[idx1, 2]
                t2 = N[idx0, 0] * N[idx1, 1] - N[idx0, 1] * N[idx1, 0]
                det = t0 * t0 + t1 * t1 + t2 * t2     # = 1 - (n1 . n2)^2
                if det < 1e-300:
                    ok = False
                else:
                    d12 = N[idx0, 0] * N[idx1, 0] + N[idx0, 1] * N[idx1, 1] + N[idx0, 2] * N[idx1, 2]
                    ra = N[idx0, 2]
                    rb = N[idx1, 2]
                    la = (ra - d12 * rb) / det
                    lb = (rb - d12 * ra) / det
                    if la <= 0.0 or lb <= 0.0:
                        ok = False
                    else:
                        # v = (g . t) t / |t|^2, exact 0 in 2D (t is along y); stable even
                        # for a grain wedged between nearly opposite normals
                        f = -t2 / det
                        v[0] = f * t0
                        v[1] = f * t1
                        v[2] = f * t2
            elif size == 3:
                a = N[idx0]
                b = N[idx1]
                c = N[idx2]
                bc0 = b[1] * c[2] - b[2] * c[1]
                bc1 = b[2] * c[0] - b[0] * c[2]
                bc2 = b[0] * c[1] - b[1] * c[0]
                det = a[0] * bc0 + a[1] * bc1 + a[2] * bc2
                if det == 0.0:
                    ok = False
                else:
                    la = bc2 / det
                    lb = (c[0] * a[1] - c[1] * a[0]) / det
                    lc = (a[0] * b[1] - a[1] * b[0]) / det
                    if la <= 0.0 or lb <= 0.0 or lc <= 0.0:
                        ok = False
                    else:
                        v[0] = 0.0
                        v[1] = 0.0
                        v[2] = 0.0
            if not ok:
                continue
            for k in range(nc):
                if not (mask >> k) & 1:
                    if v[0] * N[k, 0] + v[1] * N[k, 1] + v[2] * N[k, 2] < -1e-12:
                        ok = False
                        break
            if ok:
                best = mask
                return best
    return best


@njit(cache=True, interpret=0)
def _image(X, j, p, gp, dim, out):
    """Centre of grain j in the periodic image nearest to p."""
    dx = X[j, 0] - p[0]
    dx -= gp[0] * np.floor(dx / gp[0] + 0.5)
    out[0] = p[0] + dx
    if dim == 3:
        dy = X[j, 1] - p[1]
        dy -= gp[1] * np.floor(dy / gp[1] + 0.5)
        out[1] = p[1] + dy
    else:
        out[1] = 0.0
    out[2] = X[j, 2]


@njit(cache=True, interpret=0)
def _descend(p, r, X, R, head, nxt, gp, gi, rmax, cont, maxev, buf, shx, shy, S):
    """Move a grain from p until it rests. Returns 0 (on D supports, in ``cont``),
    1 (on the floor) or -1 (degenerate: no progress or an unstable rest)."""
    dim = gi[3]
    C = S[0:5]       # image centres of the contacts
    N = S[5:10]      # unit normals (support -> grain)
    v = S[10]
    e1 = S[11]
    e2 = S[12]
    c0 = S[13]
    u = S[14]
    lo = S[15]
    hi = S[16]
    q = S[17]
    NR = S[18:23]    # normals of the supports released at the last event
    nc = np.int64(0)  # not the literal 0, for which numba would compile _kkt a second time
    rel = np.empty(5, np.int64)
    nrel = 0
    W, Wy = gp[0], gp[1]
    h = r + rmax
    for _ev in range(maxev):
        p[0] = p[0] % W
        if dim == 3:
            p[1] = p[1] % Wy
        for k in range(nc):
            _image(X, cont[k], p, gp, dim, C[k])
            dn = 0.0
            for d in range(3):
                N[k, d] = p[d] - C[k, d]
                dn += N[k, d] * N[k, d]
            dn = np.sqrt(dn)
            for d in range(3):
                N[k, d] /= dn
        mask = _kkt(N, nc, v)
        if mask < 0:
            return -1
        # keep the pushing supports, remember the released ones
        nrel = 0
        m = 0
        for k in range(nc):
            if (mask >> k) & 1:
                cont[m] = cont[k]
                for d in range(3):
                    C[m, d] = C[k, d]
                    N[m, d] = N[k, d]
                m += 1
            else:
                rel[nrel] = cont[k]
                for d in range(3):
                    NR[nrel, d] = N[k, d]
                nrel += 1
        nc = m
        vn = np.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
        if vn < _STABLE_V:
            if nc == dim:
                return 0
            if nc + nrel == dim:
                # gravity on the boundary of the cone of all D normals: at rest, one
                # support carrying nothing
                for k in range(nrel):
                    cont[nc + k] = rel[k]
                return 0
            # unstable balance (exactly on top of one grain, or of the ridge of two):
            # the slightest push tips it, in a direction fixed by the position
            hsh = (p[0] * 12.9898 + p[1] * 78.233 + p[2] * 37.719) * 43758.5453
            ang = _TWO_PI * (hsh - np.floor(hsh))
            v[0] = math.cos(ang)
            v[1] = math.sin(ang) if dim == 3 else 0.0
            v[2] = 0.0
            if nc == 2:   # along the ridge, t = n1 x n2
                t0 = N[0, 1] * N[1, 2] - N[0, 2] * N[1, 1]
                t1 = N[0, 2] * N[1, 0] - N[0, 0] * N[1, 2]
                t2 = N[0, 0] * N[1, 1] - N[0, 1] * N[1, 0]
                sg = 1.0 if t0 * v[0] + t1 * v[1] >= 0 else -1.0
                v[0] = sg * t0
                v[1] = sg * t1
                v[2] = sg * t2
            elif nc == 1:
                vdn = v[0] * N[0, 0] + v[1] * N[0, 1]
                for d in range(3):
                    v[d] -= vdn * N[0, d]
            vn = np.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
            if nc == 0 or nc > 2 or vn < 1e-300:
                return -1
            # the push must not drive the grain into a released contact
            for sgn in range(2):
                bad = False
                for k in range(nrel):
                    if v[0] * NR[k, 0] + v[1] * NR[k, 1] + v[2] * NR[k, 2] < 0.0:
                        bad = True
                if not bad:
                    break
                if nc == 1 or sgn == 1:
                    return -1
                for d in range(3):
                    v[d] = -v[d]
            for d in range(3):
                v[d] *= 1e-6 / vn
            vn = 1e-6
        best = _BIG
        kind = 0          # 0: end of path, 1: floor, 2: new contact
        bj = -1
        if nc == 0:
            # free fall: highest contact below, scanning cell rows downwards
            lo[0] = p[0] - h
            hi[0] = p[0] + h
            lo[1] = p[1] - h
            hi[1] = p[1] + h
            zbest = r
            iz = min(int(np.floor(p[2] / gp[4])), gi[2] - 1)
            while iz >= 0:
                if (iz + 1) * gp[4] + h < zbest:
                    break
                lo[2] = iz * gp[4] + 0.5 * gp[4]
                hi[2] = lo[2]
                mm = _gather(lo, hi, head, nxt, gp, gi, buf, shx, shy)
                for t in range(mm):
                    j = buf[t]
                    Rj = r + R[j]
                    dx = p[0] - X[j, 0] - shx[t]
                    dy = p[1] - X[j, 1] - shy[t]
                    dh2 = dx * dx + dy * dy
                    if dh2 >= Rj * Rj or X[j, 2] >= p[2]:
                        continue
                    zc = X[j, 2] + np.sqrt(Rj * Rj - dh2)
                    if zc > p[2] + 1e-9 * Rj:
                        continue
                    if zc > p[2] - 1e-10 * Rj:
                        skip = False
                        for k in range(nrel):
                            if rel[k] == j:
                                skip = True
                        if skip:
                            continue
                    if zc > zbest:
                        zbest = zc
                        bj = j
                iz -= 1
            if bj < 0:
                p[2] = r
                return 1
            p[2] = zbest
            cont[nc] = bj
            nc += 1
            continue
        if nc == 1:
            Ra = r + R[cont[0]]
            for d in range(3):
                c0[d] = C[0, d]
                e1[d] = N[0, d]
                e2[d] = v[d] / vn
            rho = Ra
            tmax = math.atan2(abs(e1[2]), abs(e2[2]))  # equator of the support
            lo[2] = c0[2] - h
        elif nc == 2 and dim == 3:
            RA = r + R[cont[0]]
            RB = r + R[cont[1]]
            L = 0.0
            for d in range(3):
                u[d] = C[1, d] - C[0, d]
                L += u[d] * u[d]
            L = np.sqrt(L)
            for d in range(3):
                u[d] /= L
            s = (L * L + RA * RA - RB * RB) / (2.0 * L)
            rho2 = RA * RA - s * s
            if rho2 <= 0.0:
                return -1
            rho = np.sqrt(rho2)
            wu = 0.0
            for d in range(3):
                c0[d] = C[0, d] + s * u[d]
                q[d] = p[d] - c0[d]
                wu += q[d] * u[d]
            qn = 0.0
            for d in range(3):
                q[d] -= wu * u[d]
                qn += q[d] * q[d]
            qn = np.sqrt(qn)
            for d in range(3):
                e1[d] = q[d] / qn
            e2[0] = u[1] * e1[2] - u[2] * e1[1]
            e2[1] = u[2] * e1[0] - u[0] * e1[2]
            e2[2] = u[0] * e1[1] - u[1] * e1[0]
            if e2[0] * v[0] + e2[1] * v[1] + e2[2] * v[2] < 0.0:
                for d in range(3):
                    e2[d] = -e2[d]
            g1 = -e1[2]
            g2 = -e2[2]
            tmax = math.atan2(abs(g2), g1)            # lowest point of the circle
            # a support force vanishes (lambda_A, lambda_B cross zero)
            Gu = u[2]
            sB = s - L
            t = _entry(Gu, sB / rho * g1, sB / rho * g2, tmax)
            if t < best:
                best = t
                kind = 0
            t = _entry(-Gu, -s / rho * g1, -s / rho * g2, tmax)
            if t < best:
                best = t
                kind = 0
            lo[2] = c0[2] - rho - h
        else:
            return -1
        if tmax < best:
            best = tmax
            kind = 0
        # the floor
        t = _entry(c0[2] - r, rho * e1[2], rho * e2[2], tmax)
        if t < best:
            best = t
            kind = 1
        # new contacts along the arc
        lo[0] = c0[0] - rho - h
        hi[0] = c0[0] + rho + h
        if dim == 3:
            lo[1] = c0[1] - rho - h
            hi[1] = c0[1] + rho + h
        else:
            lo[1] = 0.0
            hi[1] = 0.0
        hi[2] = p[2] + h
        mm = _gather(lo, hi, head, nxt, gp, gi, buf, shx, shy)
        for tt in range(mm):
            j = buf[tt]
            if j == cont[0] or (nc == 2 and j == cont[1]):
                continue
            Rj = r + R[j]
            d0 = c0[0] - X[j, 0] - shx[tt]
            d1 = c0[1] - X[j, 1] - shy[tt]
            d2 = c0[2] - X[j, 2]
            a_ = d0 * d0 + d1 * d1 + d2 * d2 + rho * rho - Rj * Rj
            b_ = 2.0 * rho * (d0 * e1[0] + d1 * e1[1] + d2 * e1[2])
            c_ = 2.0 * rho * (d0 * e2[0] + d1 * e2[1] + d2 * e2[2])
            t = _entry(a_, b_, c_, tmax)
            if t < 1e-10:
                skip = False
                for k in range(nrel):
                    if rel[k] == j:
                        skip = True
                if skip:
                    continue
            if t < best:
                best = t
                kind = 2
                bj = j
        cb = math.cos(best)
        sb = math.sin(best)
        for d in range(3):
            p[d] = c0[d] + rho * (cb * e1[d] + sb * e2[d])
        if kind == 1:
            p[2] = r
            return 1
        if kind == 2:
            cont[nc] = bj
            nc += 1
    return -1


@njit(cache=True, interpret=0)
def _overlaps(p, r, X, R, head, nxt, gp, gi, rmax, buf, shx, shy, lo, hi, tol):
    """Largest relative overlap (1 - dist / (r + r_j)) of a grain at p, and its partner."""
    h = r + rmax
    for d in range(3):
        lo[d] = p[d] - h
        hi[d] = p[d] + h
    if gi[3] == 2:
        lo[1] = 0.0
        hi[1] = 0.0
    mm = _gather(lo, hi, head, nxt, gp, gi, buf, shx, shy)
    worst = -1.0
    wj = -1
    for t in range(mm):
        j = buf[t]
        Rj = r + R[j]
        d0 = p[0] - X[j, 0] - shx[t]
        d1 = p[1] - X[j, 1] - shy[t]
        d2 = p[2] - X[j, 2]
        dist = np.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        ov = 1.0 - dist / Rj
        if ov > tol and ov > worst:
            worst = ov
            wj = j
    return worst, wj


@njit(cache=True, interpret=0)  # compiled for deposition(); settle_auto decides otherwise
def settle(X, R, present, queue, start, from_top, dim, W, Wy, sup, onfl, extra, maxev):
    """Settle the grains of ``queue`` one by one among the ``present`` ones.

    Parameters (all arrays are modified in place)
    ----------
    X : (n, 3) centres (present grains fixed; settled grains written).
    R : (n,) radii. present : (n,) bool.
    queue : (m,) grain order. start : (m, 3) start positions.
    from_top : (m,) bool: drop from above the pile at start[:, :2] (else
        release at ``start``, lifted vertically out of any overlap).
    sup : (n, 3) supports written (-1 = none). onfl : (n,) floor flags written.
    extra : (k, 2) uniform numbers for new drop positions after a degenerate
        descent (measure zero; counted).

    Returns
    -------
    (retries, ok) : number of re-drops, and False if ``extra`` ran out.
    """
    n = X.shape[0]
    rmax = 0.0
    for j in range(n):
        if present[j] and R[j] > rmax:
            rmax = R[j]
    for k in range(queue.size):
        if R[queue[k]] > rmax:
            rmax = R[queue[k]]
    gp = np.empty(5)
    gi = np.empty(4, np.int64)
    ncx = max(1, int(W / (2.0 * rmax)))
    ncy = max(1, int(Wy / (2.0 * rmax))) if dim == 3 else 1
    gp[0] = W
    gp[1] = Wy
    gp[2] = W / ncx
    gp[3] = Wy / ncy
    gp[4] = 2.0 * rmax
    zmax = 0.0
    for j in range(n):
        if present[j] and X[j, 2] > zmax:
            zmax = X[j, 2]
    gi[0] = ncx
    gi[1] = ncy
    gi[2] = int(zmax / gp[4]) + 16
    gi[3] = dim
    ncol = ncx * ncy
    head = np.full(gi[2] * ncol, -1, np.int64)
    nxt = np.full(n, -1, np.int64)
    cellof = np.full(n, -1, np.int64)
    coltop = np.full(ncol, -np.inf)
    for j in range(n):
        if present[j]:
            head = _insert(j, X, head, nxt, cellof, coltop, gp, gi)
    buf = np.empty(n + 1, np.int64)
    shx = np.empty(n + 1)
    shy = np.empty(n + 1)
    S = np.empty((23, 3))
    S5 = np.empty((5, 3))
    p = np.empty(3)
    lo = np.empty(3)
    hi = np.empty(3)
    cont = np.full(5, -1, np.int64)
    retries = 0
    ke = 0
    for qi in range(queue.size):
        i = queue[qi]
        r = R[i]
        h = r + rmax
        for d in range(3):
            p[d] = start[qi, d]
        top = from_top[qi]
        while True:
            if dim == 2:
                p[1] = 0.0
            if top:
                # start just above everything in the columns the grain can touch
                ix0 = int(np.floor((p[0] - h) / gp[2]))
                ix1 = int(np.floor((p[0] + h) / gp[2]))
                iy0 = int(np.floor((p[1] - h) / gp[3])) if dim == 3 else 0
                iy1 = int(np.floor((p[1] + h) / gp[3])) if dim == 3 else 0
                zt = -np.inf
                for iy in range(iy0, iy1 + 1):
                    for ix in range(ix0, ix1 + 1):
                        c = (iy % ncy) * ncx + (ix % ncx)
                        if coltop[c] > zt:
                            zt = coltop[c]
                p[2] = max(zt + h, r) + 1e-6 * r
            else:
                if p[2] < r:
                    p[2] = r
                for _it in range(1000):
                    ov, j = _overlaps(p, r, X, R, head, nxt, gp, gi, rmax, buf, shx, shy,
                                      lo, hi, 1e-12)
                    if j < 0:
                        break
                    _image(X, j, p, gp, dim, S5[0])
                    dx = p[0] - S5[0, 0]
                    dy = p[1] - S5[0, 1]
                    Rj = r + R[j]
                    p[2] = S5[0, 2] + np.sqrt(max(Rj * Rj - dx * dx - dy * dy, 0.0)) * (1 + 1e-13)
            for k in range(5):
                cont[k] = -1
            status = _descend(p, r, X, R, head, nxt, gp, gi, rmax, cont, maxev, buf, shx, shy, S)
            if status >= 0:
                ov, j = _overlaps(p, r, X, R, head, nxt, gp, gi, rmax, buf, shx, shy, lo, hi,
                                  _OVERLAP)
                if j < 0:
                    break
            retries += 1
            if ke >= extra.shape[0]:
                return retries, False
            p[0] = extra[ke, 0] * W
            p[1] = extra[ke, 1] * Wy
            ke += 1
            top = True
        p[0] = p[0] % W
        if dim == 3:
            p[1] = p[1] % Wy
        for d in range(3):
            X[i, d] = p[d]
        for k in range(3):
            sup[i, k] = -1
        if status == 1:
            onfl[i] = True
        else:
            onfl[i] = False
            for k in range(dim):
                sup[i, k] = cont[k]
        present[i] = True
        head = _insert(i, X, head, nxt, cellof, coltop, gp, gi)
    return retries, True


# grains settled as plain Python per process before the engine is compiled: about 0.5 ms
# (2D) to 2 ms (3D) per grain, against 4-10 s for a first compilation (a cached one loads in
# a fraction of a second, and a session that re-settles more pays for it once)
INTERPRET_BUDGET = 1000
_interpreted = [0]


def settle_auto(X, R, present, queue, *args):
    """:func:`settle`, as plain Python while this process has settled fewer than
    :data:`INTERPRET_BUDGET` grains that way and the engine is not compiled."""
    n = _interpreted[0] + queue.size
    if n <= INTERPRET_BUDGET and not compiled(settle):
        _interpreted[0] = n
        return interpreted(settle)(X, R, present, queue, *args)
    return settle(X, R, present, queue, *args)
