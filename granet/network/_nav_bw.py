r"""A compiled 3D Delaunay and regular triangulation (Bowyer-Watson), for the navigation map.

qhull builds the 3D regular triangulation as the lower hull of points
lifted to 4D; on the centres of a packing that costs more than all of voro++.
Here the points are inserted one by one in spatial (Morton) order into a
triangulation with an infinite vertex (CGAL's construction): each point
removes the tetrahedra whose (power) sphere it enters (the *cavity*, found
from the tetrahedron that holds it by a visibility walk) and is joined to the
faces of the cavity's boundary. A point whose power cell is empty (in no
conflict) is hidden, as in qhull's lower hull.

The predicates are floating point, like qhull's. Every new tetrahedron is
checked to be positively oriented and every cavity to be closed; when one is
not (a nearly degenerate input) :func:`bw_simplices` returns None and the
caller falls back to qhull. The result then is a valid triangulation in which
every tetrahedron was empty (to rounding) when made; it is compared with
qhull's on random, lattice and packing inputs in the tests.
"""

import numpy as np

from .._jit import njit

__all__ = ["bw_simplices", "morton_order"]

_INF = -1  # the infinite vertex
_SIGN = -1.0  # the sign of _power inside a positive tet (checked in the tests)


@njit(cache=True, inline="always")
def _orient(p, a, b, c, d):
    """det[b - a, c - a, d - a] (positive: d on the positive side of abc)."""
    bx, by, bz = p[b, 0] - p[a, 0], p[b, 1] - p[a, 1], p[b, 2] - p[a, 2]
    cx, cy, cz = p[c, 0] - p[a, 0], p[c, 1] - p[a, 1], p[c, 2] - p[a, 2]
    dx, dy, dz = p[d, 0] - p[a, 0], p[d, 1] - p[a, 1], p[d, 2] - p[a, 2]
    return bx * (cy * dz - cz * dy) - by * (cx * dz - cz * dx) + bz * (cx * dy - cy * dx)


@njit(cache=True, inline="always")
def _orient_pt(p, a, b, c, q):
    """det[b - a, c - a, q - a] for a query point ``q`` (a 3-vector)."""
    bx, by, bz = p[b, 0] - p[a, 0], p[b, 1] - p[a, 1], p[b, 2] - p[a, 2]
    cx, cy, cz = p[c, 0] - p[a, 0], p[c, 1] - p[a, 1], p[c, 2] - p[a, 2]
    dx, dy, dz = q[0] - p[a, 0], q[1] - p[a, 1], q[2] - p[a, 2]
    return bx * (cy * dz - cz * dy) - by * (cx * dz - cz * dx) + bz * (cx * dy - cy * dx)


@njit(cache=True, inline="always")
def _power(p, w, a, b, c, d, q):
    """Positive when point q is inside the (power) sphere of the positive tet abcd.

    The lifted test: det of the rows :math:`(v - q, |v - q|^2 - w_v + w_q)` of the
    four vertices, with the sign that makes the centroid of a positive tet inside.
    """
    qx, qy, qz, wq = p[q, 0], p[q, 1], p[q, 2], w[q]
    ax, ay, az = p[a, 0] - qx, p[a, 1] - qy, p[a, 2] - qz
    bx, by, bz = p[b, 0] - qx, p[b, 1] - qy, p[b, 2] - qz
    cx, cy, cz = p[c, 0] - qx, p[c, 1] - qy, p[c, 2] - qz
    dx, dy, dz = p[d, 0] - qx, p[d, 1] - qy, p[d, 2] - qz
    al = ax * ax + ay * ay + az * az - w[a] + wq
    bl = bx * bx + by * by + bz * bz - w[b] + wq
    cl = cx * cx + cy * cy + cz * cz - w[c] + wq
    dl = dx * dx + dy * dy + dz * dz - w[d] + wq
    ab = ax * by - bx * ay
    bc = bx * cy - cx * by
    cd = cx * dy - dx * cy
    da = dx * ay - ax * dy
    ac = ax * cy - cx * ay
    bd = bx * dy - dx * by
    abc = az * bc - bz * ac + cz * ab
    bcd = bz * cd - cz * bd + dz * bc
    cda = cz * da + dz * ac + az * cd
    dab = dz * ab + az * bd + bz * da
    return (dl * abc - cl * dab) + (bl * cda - al * bcd)


@njit(cache=True)
def _conflict(p, w, tv, tn, t, q, sign):
    """Is point q in conflict with tet t (its sphere, or beyond its hull face)?"""
    a, b, c, d = tv[t, 0], tv[t, 1], tv[t, 2], tv[t, 3]
    if d != _INF:
        return sign * _power(p, w, a, b, c, d, q) > 0.0
    o = _orient(p, a, b, c, q)
    if o > 0.0:
        return True
    if o < 0.0:
        return False
    f = tn[t, 3]  # on the hull plane: in conflict with the finite tet behind it
    return sign * _power(p, w, tv[f, 0], tv[f, 1], tv[f, 2], tv[f, 3], q) > 0.0


@njit(cache=True)
def _grow(tv, tn, mark):
    n = tv.shape[0] * 2
    tv2 = np.full((n, 4), -2, np.int64)
    tn2 = np.full((n, 4), -1, np.int64)
    mk2 = np.zeros(n, np.int64)
    tv2[: tv.shape[0]] = tv
    tn2[: tn.shape[0]] = tn
    mk2[: mark.shape[0]] = mark
    return tv2, tn2, mk2


@njit(cache=True, nogil=True)
def _triangulate(p, w, order):
    """Insert the points in ``order``; returns (tets, alive count, status).

    status 0: done; 1: degenerate (all points coplanar or too few); 2: a check failed.
    """
    n = p.shape[0]
    cap = 8 * n + 64
    tv = np.full((cap, 4), -2, np.int64)  # -2: a free slot
    tn = np.full((cap, 4), -1, np.int64)
    mark = np.zeros(cap, np.int64)
    free = np.empty(cap, np.int64)
    n_free = 0
    top = 0
    # the first tetrahedron: 4 points of the order not coplanar
    i0 = order[0]
    i1 = -1
    for s in range(1, n):
        j = order[s]
        if (p[j, 0] - p[i0, 0]) ** 2 + (p[j, 1] - p[i0, 1]) ** 2 + (p[j, 2] - p[i0, 2]) ** 2 > 0:
            i1 = j
            break
    if i1 < 0:
        return tv[:0], 0, 1
    i2 = -1
    for s in range(1, n):
        j = order[s]
        ux, uy, uz = p[i1, 0] - p[i0, 0], p[i1, 1] - p[i0, 1], p[i1, 2] - p[i0, 2]
        vx, vy, vz = p[j, 0] - p[i0, 0], p[j, 1] - p[i0, 1], p[j, 2] - p[i0, 2]
        cx, cy, cz = uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx
        if cx * cx + cy * cy + cz * cz > 1e-20 * (ux * ux + uy * uy + uz * uz) * (vx * vx + vy * vy + vz * vz):
            i2 = j
            break
    if i2 < 0:
        return tv[:0], 0, 1
    i3 = -1
    for s in range(1, n):
        j = order[s]
        if abs(_orient(p, i0, i1, i2, j)) > 1e-12:
            i3 = j
            break
    if i3 < 0:
        return tv[:0], 0, 1
    if _orient(p, i0, i1, i2, i3) < 0:
        i0, i1 = i1, i0
    verts = (i0, i1, i2, i3)
    tv[0, 0], tv[0, 1], tv[0, 2], tv[0, 3] = i0, i1, i2, i3
    top = 1
    for k in range(4):  # a ghost tet on the face opposite vertex k: outside on its positive side
        f = [verts[j] for j in range(4) if j != k]
        a, b, c = f[0], f[1], f[2]
        if _orient(p, a, b, c, verts[k]) > 0:
            a, b = b, a
        g = top
        top += 1
        tv[g, 0], tv[g, 1], tv[g, 2], tv[g, 3] = a, b, c, _INF
        tn[g, 3] = 0
        tn[0, k] = g
    # ghost-ghost adjacency: match faces sharing an edge of the first tet
    for g in range(1, 5):
        for s in range(3):
            u, v = tv[g, (s + 1) % 3], tv[g, (s + 2) % 3]
            for h in range(1, 5):
                if h == g:
                    continue
                has_u = has_v = False
                for e in range(3):
                    has_u |= tv[h, e] == u
                    has_v |= tv[h, e] == v
                if has_u and has_v:
                    tn[g, s] = h
    sign = _SIGN
    used = np.zeros(n, np.bool_)
    used[i0] = used[i1] = used[i2] = used[i3] = True
    stamp = 0
    stack = np.empty(64, np.int64)
    cav = np.empty(64, np.int64)
    bt = np.empty(64, np.int64)  # boundary facets: (tet, slot)
    bk = np.empty(64, np.int64)
    newt = np.empty(64, np.int64)
    mask = 511
    eu = np.empty(mask + 1, np.int64)
    ev = np.empty(mask + 1, np.int64)
    et = np.empty(mask + 1, np.int64)
    es = np.empty(mask + 1, np.int64)
    hstamp = np.full(mask + 1, -1, np.int64)  # slot used at insertion s
    last = 0
    rng = np.uint64(88172645463325252)
    for s in range(n):
        q_i = order[s]
        if used[q_i]:
            continue
        # locate: visibility walk from the last tet
        t = last
        if tv[t, 3] == _INF:
            t = tn[t, 3]
        steps = 0
        while True:
            steps += 1
            if steps > 10 * n + 1000:
                return tv[:0], 0, 2
            if tv[t, 3] == _INF:
                break
            rng ^= rng << np.uint64(13)
            rng ^= rng >> np.uint64(7)
            rng ^= rng << np.uint64(17)
            k0 = int(rng % np.uint64(4))
            moved = False
            for kk in range(4):
                k = (k0 + kk) % 4
                # the face opposite k: vertex k lies on its negative side for even k,
                # its positive side for odd k (t is positive); q beyond it: the other side
                o_q = _orient_pt(p, tv[t, (k + 1) % 4], tv[t, (k + 2) % 4], tv[t, (k + 3) % 4],
                                 p[q_i])
                if (o_q > 0.0) if k % 2 == 0 else (o_q < 0.0):
                    t = tn[t, k]
                    moved = True
                    break
            if not moved:
                break
        if not _conflict(p, w, tv, tn, t, q_i, sign):
            if tv[t, 3] != _INF:  # inside a tet and not in its sphere: hidden (empty power cell)
                used[q_i] = True
                continue
            return tv[:0], 0, 2
        # the cavity: tets in conflict connected to t
        stamp += 1
        mark[t] = stamp
        stack[0] = t
        n_stack = 1
        n_cav = 0
        n_b = 0
        while n_stack:
            n_stack -= 1
            u = stack[n_stack]
            if n_cav >= cav.size:
                cav = np.concatenate((cav, np.empty(cav.size, np.int64)))
            cav[n_cav] = u
            n_cav += 1
            for k in range(4):
                nb = tn[u, k]
                if mark[nb] == stamp:
                    continue
                if mark[nb] == -stamp:  # known outside
                    inside = False
                else:
                    inside = _conflict(p, w, tv, tn, nb, q_i, sign)
                if inside:
                    mark[nb] = stamp
                    if n_stack >= stack.size:
                        stack = np.concatenate((stack, np.empty(stack.size, np.int64)))
                    stack[n_stack] = nb
                    n_stack += 1
                else:
                    mark[nb] = -stamp
                    if n_b >= bt.size:
                        bt = np.concatenate((bt, np.empty(bt.size, np.int64)))
                        bk = np.concatenate((bk, np.empty(bk.size, np.int64)))
                    bt[n_b] = u
                    bk[n_b] = k
                    n_b += 1
        # new tets: each boundary facet joined to q (q takes the slot of the removed vertex)
        if newt.size < n_b:
            newt = np.empty(2 * n_b, np.int64)
        if 3 * n_b > mask // 2:  # the hash of the cavity's edges stays at most half full
            size = 2 * (mask + 1)
            while 3 * n_b > size // 2:
                size *= 2
            mask = size - 1
            eu = np.empty(size, np.int64)
            ev = np.empty(size, np.int64)
            et = np.empty(size, np.int64)
            es = np.empty(size, np.int64)
            hstamp = np.full(size, -1, np.int64)
        for j in range(n_b):
            if n_free:
                n_free -= 1
                g = free[n_free]
            else:
                if top >= tv.shape[0]:
                    tv, tn, mark = _grow(tv, tn, mark)
                    free = np.concatenate((free, np.empty(free.size, np.int64)))
                g = top
                top += 1
            newt[j] = g
        n_e = 0
        for j in range(n_b):
            u, k = bt[j], bk[j]
            g = newt[j]
            for e in range(4):
                tv[g, e] = tv[u, e]
            tv[g, k] = q_i
            mark[g] = 0
            if tv[g, 3] != _INF and _orient(p, tv[g, 0], tv[g, 1], tv[g, 2], tv[g, 3]) <= 0.0:
                return tv[:0], 0, 2
            nb = tn[u, k]
            tn[g, k] = nb
            for e in range(4):
                if tn[nb, e] == u:
                    tn[nb, e] = g
            # the three faces through q: the face opposite slot e (e != k) holds the
            # edge of the boundary facet without slot e
            for e in range(4):
                if e == k:
                    continue
                x_, y_ = -1, -1
                for f in range(4):
                    if f != k and f != e:
                        if x_ < 0:
                            x_ = tv[g, f]
                        else:
                            y_ = tv[g, f]
                lo_, hi_ = min(x_, y_), max(x_, y_)
                h_ = ((lo_ + 1) * 1000003 + hi_ * 7919) & mask
                while hstamp[h_] == s and (eu[h_] != lo_ or ev[h_] != hi_):
                    h_ = (h_ + 1) & mask
                if hstamp[h_] == s:  # the other new tet on this face
                    h, hs = et[h_], es[h_]
                    tn[g, e] = h
                    tn[h, hs] = g
                    et[h_] = -1
                    n_e -= 1
                else:
                    hstamp[h_] = s
                    eu[h_], ev[h_], et[h_], es[h_] = lo_, hi_, g, e
                    n_e += 1
        if n_e:  # an unmatched face: the cavity was not a ball
            return tv[:0], 0, 2
        for j in range(n_cav):
            u = cav[j]
            tv[u, 0] = -2
            if n_free >= free.size:
                free = np.concatenate((free, np.empty(free.size, np.int64)))
            free[n_free] = u
            n_free += 1
        used[q_i] = True
        last = newt[0]
    # the finite tets
    count = 0
    for t in range(top):
        if tv[t, 0] != -2 and tv[t, 3] != _INF:
            count += 1
    out = np.empty((count, 4), np.int64)
    c = 0
    for t in range(top):
        if tv[t, 0] != -2 and tv[t, 3] != _INF:
            out[c] = tv[t]
            c += 1
    return out, count, 0


@njit(cache=True, nogil=True)
def _spheres(p, w, tets):
    """Centre and squared radius of the (power) sphere of every tet (Cramer's rule)."""
    t_count = tets.shape[0]
    centre = np.empty((t_count, 3))
    r2 = np.empty(t_count)
    for t in range(t_count):
        a = tets[t, 0]
        m = np.empty((3, 3))
        rhs = np.empty(3)
        la = p[a, 0] ** 2 + p[a, 1] ** 2 + p[a, 2] ** 2 - w[a]
        for i in range(3):
            v = tets[t, i + 1]
            for e in range(3):
                m[i, e] = 2.0 * (p[v, e] - p[a, e])
            rhs[i] = p[v, 0] ** 2 + p[v, 1] ** 2 + p[v, 2] ** 2 - w[v] - la
        det = (m[0, 0] * (m[1, 1] * m[2, 2] - m[1, 2] * m[2, 1])
               - m[0, 1] * (m[1, 0] * m[2, 2] - m[1, 2] * m[2, 0])
               + m[0, 2] * (m[1, 0] * m[2, 1] - m[1, 1] * m[2, 0]))
        for e in range(3):
            mm = m.copy()
            for i in range(3):
                mm[i, e] = rhs[i]
            centre[t, e] = (mm[0, 0] * (mm[1, 1] * mm[2, 2] - mm[1, 2] * mm[2, 1])
                            - mm[0, 1] * (mm[1, 0] * mm[2, 2] - mm[1, 2] * mm[2, 0])
                            + mm[0, 2] * (mm[1, 0] * mm[2, 1] - mm[1, 1] * mm[2, 0])) / det
        d2 = 0.0
        for e in range(3):
            d2 += (p[a, e] - centre[t, e]) ** 2
        r2[t] = d2 - w[a]
    return centre, r2


def morton_order(x, bits=10):
    """Indices of the points in Morton (Z-curve) order on a ``2**bits`` grid."""
    lo = x.min(axis=0)
    span = float((x.max(axis=0) - lo).max()) or 1.0
    q = np.minimum(((x - lo) / span * (2**bits)).astype(np.int64), 2**bits - 1)
    key = np.zeros(x.shape[0], np.int64)
    for b in range(bits - 1, -1, -1):
        for a in range(x.shape[1]):
            key = (key << 1) | ((q[:, a] >> b) & 1)
    return np.argsort(key, kind="stable")


def bw_simplices(p, w=None, spheres=False):
    """Tetrahedra of the 3D Delaunay (``w=None``) or regular triangulation of ``p``.

    ``p`` should be centred and of unit extent (as qhull's input in
    :mod:`._nav_tess`); ``w``: the power weights (squared radii) in those units.
    Returns an (T, 4) int64 array of point indices, with ``spheres=True`` also
    ``(centre, r2)`` of every tet (same units), or None when the input is
    degenerate or a floating-point check failed (the caller then uses qhull).
    """
    p = np.ascontiguousarray(p, dtype=float)
    if p.shape[0] < 5 or p.shape[1] != 3:
        return None
    w = np.zeros(p.shape[0]) if w is None else np.ascontiguousarray(w, dtype=float)
    tets, _, status = _triangulate(p, w, morton_order(p))
    if status:
        return None
    return (tets, _spheres(p, w, tets)) if spheres else tets
