r"""Vanishing faces: pairs of the navigation map whose shared face has no measure.

When more than D+1 grains lie on one empty sphere (a square of a lattice, a
cube, four disks on a circle) every triangulation of them is Delaunay, and
which of their diagonals become edges is decided by round-off: the Voronoi
face of such a diagonal is a point (or, in 3D, a segment) of zero measure.
:func:`granet.navigation_map` therefore drops every pair whose face measure
is below ``face_tol * (r_i + r_j)**(D-1)`` (granet's own rule), so C does not
depend on float noise, never a contact of K.

Plane bisectors (``"delaunay"``, ``"radical"``, ``"set"`` with equal radii):
the face of a pair (a, b) is the bisector plane of the pair,
:math:`|x - c_a|^2 - w_a = |x - c_b|^2 - w_b`, clipped by the half-spaces
:math:`|x - c_a|^2 - w_a \le |x - c_c|^2 - w_c` of the grains c that are
neighbours of both (every edge of the face lies on one of them, whatever
the triangulation chose among cospherical grains) and by the floor plane
when the floor is a wall: :func:`plane_faces`, a compiled kernel, exact to
round-off. Curved bisectors (``"set"`` with unequal radii): the face's
vertices are the certified vertices of the pair; :func:`vertex_faces`
measures the polygon they span (2D: their spread; 3D: the area of the
polygon of the vertices around the pair's axis), zero exactly when the face
shrinks to a point or a segment.
"""

import math

import numpy as np

from .._jit import njit
from ._setvoronoi import in_chunks

__all__ = ["FACE_TOL", "plane_faces", "vertex_faces", "vanishing"]

FACE_TOL = 1e-9  # default face_tol of navigation_map


@njit(cache=True, nogil=True)
def _csr(keys, n):
    """CSR of the sorted pair keys: each grain's partners below it, then above it, in order."""
    indptr = np.zeros(n + 1, np.int64)
    for p in range(keys.size):
        indptr[keys[p] // n + 1] += 1
        indptr[keys[p] % n + 1] += 1
    for g in range(n):
        indptr[g + 1] += indptr[g]
    fill = indptr[:-1].copy()
    indices = np.empty(2 * keys.size, np.int64)
    for p in range(keys.size):  # keys ascend: each grain's lower partners come in order
        lo, hi = keys[p] // n, keys[p] % n
        indices[fill[hi]] = lo
        fill[hi] += 1
    for p in range(keys.size):  # then its upper partners, also in order
        lo, hi = keys[p] // n, keys[p] % n
        indices[fill[lo]] = hi
        fill[lo] += 1
    return indptr, indices


def neighbour_lists(keys, n):
    """CSR ``(indptr, indices)`` of the sorted unique pair keys ``lo * n + hi`` (sorted lists)."""
    return _csr(np.ascontiguousarray(keys, dtype=np.int64), int(n))


@njit(cache=True, inline="always")
def _disp(x, i, j, box, out):
    """Minimum-image displacement ``x[j] - x[i]`` into ``out``; returns its squared length."""
    s = 0.0
    for e in range(x.shape[1]):
        d = x[j, e] - x[i, e]
        L = box[e]
        if L < math.inf:
            d -= L * math.floor(d / L + 0.5)
        out[e] = d
        s += d * d
    return s


@njit(cache=True, inline="always")
def _cutters(a, b, indptr, indices, every, out):
    """The grains whose half-spaces cut the face of (a, b) into ``out``; returns their count.

    ``every=False``: the common neighbours of a and b (they hold every edge of a
    bounded face); ``every=True``: all neighbours of either (the whole cells).
    """
    i, j = indptr[a], indptr[b]
    ia, ib = indptr[a + 1], indptr[b + 1]
    m = 0
    while i < ia or j < ib:
        if j >= ib or (i < ia and indices[i] < indices[j]):
            c = indices[i]
            i += 1
            if not every:
                continue
        elif i >= ia or indices[j] < indices[i]:
            c = indices[j]
            j += 1
            if not every:
                continue
        else:
            c = indices[i]
            i += 1
            j += 1
        if c != a and c != b:
            out[m] = c
            m += 1
    return m


@njit(cache=True, inline="always")
def _clip(ps, pt, la, lb, lr, qs, qt, ma, mb, mr, m, al, be, r0):
    """Cut the convex polygon (vertices ``ps, pt``; the edge leaving vertex k on the line
    ``la s + lb t = lr``) by ``al s + be t <= r0``; returns its new vertex count."""
    # Sutherland-Hodgman: clip the convex polygon by al s + be t <= r0; a new
    # vertex is the intersection of the two lines (not an interpolation along a
    # long edge), so its accuracy does not depend on the size of the start square,
    # unless the lines are parallel to round-off (below)
    k_out = 0
    for k in range(m):
        l = k + 1 if k + 1 < m else 0
        fk = al * ps[k] + be * pt[k] - r0
        fl = al * ps[l] + be * pt[l] - r0
        if fk <= 0.0:
            qs[k_out], qt[k_out] = ps[k], pt[k]
            if fk == 0.0 and fl > 0.0:  # leaving from the line itself
                ma[k_out], mb[k_out], mr[k_out] = al, be, r0
            else:
                ma[k_out], mb[k_out], mr[k_out] = la[k], lb[k], lr[k]
            k_out += 1
        if (fk < 0.0 < fl) or (fl < 0.0 < fk):
            # the crossing lies on the edge from k to l: the intersection of the two
            # lines where they cross at an angle (sine above 1e-3) and it falls, to
            # round-off, in the edge's bounding box; else the point along the edge, which
            # keeps the polygon inside the one it cuts. Lines parallel to round-off are
            # common in lattices: the bisectors of two grains can meet this one in the
            # same line (cubic: the grains at c and c + d), and the second cut then
            # crosses an edge along the first; their "intersection" from a det of
            # round-off was a point far off the edge (a face diagonal of a rotated cubic
            # lattice measured 5e14 instead of 0, a cubic face 4.17 instead of 4)
            det = la[k] * be - al * lb[k]
            s, t = math.nan, math.nan
            if det * det >= 1e-6 * (la[k] * la[k] + lb[k] * lb[k]) * (al * al + be * be):
                s = (lr[k] * be - r0 * lb[k]) / det
                t = (la[k] * r0 - al * lr[k]) / det
            slack = 1e-9 * (abs(ps[l] - ps[k]) + abs(pt[l] - pt[k]))
            if not (min(ps[k], ps[l]) - slack <= s <= max(ps[k], ps[l]) + slack
                    and min(pt[k], pt[l]) - slack <= t <= max(pt[k], pt[l]) + slack):
                f = fk / (fk - fl)
                s = ps[k] + f * (ps[l] - ps[k])
                t = pt[k] + f * (pt[l] - pt[k])
            qs[k_out], qt[k_out] = s, t
            if fk < 0.0:  # leaving: the edge from here runs along the new line
                ma[k_out], mb[k_out], mr[k_out] = al, be, r0
            else:  # entering: along the old edge
                ma[k_out], mb[k_out], mr[k_out] = la[k], lb[k], lr[k]
            k_out += 1
    for k in range(k_out):
        ps[k], pt[k] = qs[k], qt[k]
        la[k], lb[k], lr[k] = ma[k], mb[k], mr[k]
    return k_out


@njit(cache=True, nogil=True)
def _plane_faces(x, w, lo, hi, indptr, indices, box, base, big, least):
    """Face measure of every pair ``(lo[p], hi[p])`` (see :func:`plane_faces`)."""
    n_pairs = lo.size
    dim = x.shape[1]
    out = np.empty(n_pairs)
    d = np.empty(dim)
    e = np.empty(dim)
    u = np.empty(dim)
    v = np.empty(dim)
    x0 = np.empty(dim)
    most = 1
    for g in range(indptr.size - 1):
        most = max(most, indptr[g + 1] - indptr[g])
    cut = np.empty(2 * most + 2, np.int64)
    ps = np.empty(2 * most + 16)  # a cut adds one vertex at most
    pt = np.empty(ps.size)
    qs = np.empty(ps.size)
    qt = np.empty(ps.size)
    # the line of the edge leaving each vertex: al s + be t = r0
    la, lb, lr = np.empty(ps.size), np.empty(ps.size), np.empty(ps.size)
    ma, mb, mr = np.empty(ps.size), np.empty(ps.size), np.empty(ps.size)
    floor = base == base  # not nan
    for p in range(n_pairs):
        a, b = lo[p], hi[p]
        dd = _disp(x, a, b, box, d)
        if not dd > 0.0:
            out[p] = math.inf
            continue
        h = 0.5 * (dd + w[a] - w[b]) / dd
        for k in range(dim):
            x0[k] = h * d[k]  # the bisector's foot, relative to grain a
        nd = math.sqrt(dd)
        half = big[p]
        # the face's frame: unit vectors u (and v in 3D) orthogonal to d
        if dim == 2:
            u[0], u[1] = -d[1] / nd, d[0] / nd
        else:
            k0 = 0  # the axis least along d
            for k in range(1, 3):
                if abs(d[k]) < abs(d[k0]):
                    k0 = k
            for k in range(3):
                e[k] = 1.0 if k == k0 else 0.0
            # u = e x d / |e x d|, v = d x u / |d|
            u[0] = e[1] * d[2] - e[2] * d[1]
            u[1] = e[2] * d[0] - e[0] * d[2]
            u[2] = e[0] * d[1] - e[1] * d[0]
            nu = math.sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2])
            for k in range(3):
                u[k] /= nu
            v[0] = (d[1] * u[2] - d[2] * u[1]) / nd
            v[1] = (d[2] * u[0] - d[0] * u[2]) / nd
            v[2] = (d[0] * u[1] - d[1] * u[0]) / nd
        if least[p] > 0.0:
            # a ball about the foot inside every half-space of a's cell (its neighbours
            # hold it whole) and above the floor: the face holds a disc (segment) of its
            # radius; no need to clip when that alone reaches ``least``
            need = 0.5 * least[p] if dim == 2 else math.sqrt(least[p] / math.pi)
            rad = math.inf
            for q in range(indptr[a], indptr[a + 1] + (1 if floor else 0)):
                if q < indptr[a + 1]:
                    c = indices[q]
                    if c == b:
                        continue
                    ee = _disp(x, a, c, box, e)
                    rhs = 0.5 * (ee + w[a] - w[c])
                else:
                    for k in range(dim):
                        e[k] = 0.0
                    e[dim - 1] = -1.0
                    rhs = x[a, dim - 1] - base
                r0 = rhs
                ed = 0.0
                for k in range(dim):
                    r0 -= e[k] * x0[k]
                    ed += e[k] * d[k]
                ed /= dd
                en = 0.0
                for k in range(dim):
                    en += (e[k] - ed * d[k]) ** 2
                if r0 < need * math.sqrt(en):
                    rad = 0.0
                    break
            if rad > 0.0:
                out[p] = least[p]
                continue
        for every in (False, True):
            # the face: the interval [t0, t1] (2D) or a polygon (3D) of the bisector, cut from
            # a segment (square) of half-side ``half`` about the foot
            t0, t1 = -math.inf, math.inf
            m = 4
            ps[0], pt[0], ps[1], pt[1] = -half, -half, half, -half
            ps[2], pt[2], ps[3], pt[3] = half, half, -half, half
            la[0], lb[0], lr[0] = 0.0, -1.0, half  # -t <= half, from (-h, -h) to (h, -h)
            la[1], lb[1], lr[1] = 1.0, 0.0, half
            la[2], lb[2], lr[2] = 0.0, 1.0, half
            la[3], lb[3], lr[3] = -1.0, 0.0, half
            empty = False
            n_cut = _cutters(a, b, indptr, indices, every, cut)
            for q in range(n_cut + 1):
                if q < n_cut:  # |y - c_a|^2 - w_a <= |y - c_c|^2 - w_c
                    c = cut[q]
                    ee = _disp(x, a, c, box, e)
                    rhs = 0.5 * (ee + w[a] - w[c])
                elif floor:  # y_D >= base, i.e. -y_D <= -base (relative to a)
                    for k in range(dim):
                        e[k] = 0.0
                    e[dim - 1] = -1.0
                    rhs = x[a, dim - 1] - base
                else:
                    break
                # e . (x0 + s u + t v) <= rhs
                r0 = rhs
                al = 0.0
                be = 0.0
                for k in range(dim):
                    r0 -= e[k] * x0[k]
                    al += e[k] * u[k]
                    if dim == 3:
                        be += e[k] * v[k]
                if dim == 2:
                    if al > 0.0:
                        t1 = min(t1, r0 / al)
                    elif al < 0.0:
                        t0 = max(t0, r0 / al)
                    elif r0 < 0.0:
                        empty = True
                    if t1 <= t0:
                        empty = True
                        break
                    continue
                m = _clip(ps, pt, la, lb, lr, qs, qt, ma, mb, mr, m, al, be, r0)
                if m < 3:
                    empty = True
                    break
            if empty:
                out[p] = 0.0
                break
            if dim == 2:
                out[p] = t1 - t0
                bounded = -math.inf < t0 and t1 < math.inf
            else:
                area = 0.0
                bounded = True
                for k in range(m):
                    l = k + 1 if k + 1 < m else 0
                    area += ps[k] * pt[l] - ps[l] * pt[k]
                    if abs(ps[k]) >= half or abs(pt[k]) >= half:
                        bounded = False
                out[p] = 0.5 * abs(area)
            if bounded:  # the common neighbours hold every edge of a bounded face
                break
            # open along the common neighbours: a face on the hull, or none at all
            # (an edge of a degenerate hull); the whole cells decide
    return out


def plane_faces(x, w, keys, n, box=None, base=None, least=None, workers=1):
    """Face measure (length in 2D, area in 3D) of every pair with a plane bisector.

    Parameters
    ----------
    x : ndarray, shape (N, D)
        Grain centres (the last axis up when ``base`` is given).
    w : ndarray, shape (N,)
        Power weights: zeros for Voronoi faces, squared radii for power faces.
    keys : ndarray of int64
        Sorted unique pair keys ``lo * n + hi``; the neighbours of a grain are
        its partners among them (a superset of its true neighbours suffices).
    box : ndarray, shape (D-1,), optional
        Periods of the horizontal axes (inf: open); displacements are minimum
        images.
    base : float, optional
        Height of the floor when it is a wall: faces are cut at it.
    least : ndarray, shape (P,), optional
        Where a face surely measures at least ``least`` (it holds a disc, or
        in 2D a segment, of that measure about the foot of the bisector), the
        result is ``least`` itself, without cutting the face: the decision
        ``measure < least`` is exact and most faces are not cut.
    workers : int
        Threads (the pairs are measured independently: the result does not
        depend on it).

    Returns
    -------
    ndarray, shape (P,)
        The measure; a face open to infinity is inf in 2D and, in 3D, cut at a
        square of half-side ``100 |c_b - c_a|`` about its foot (so large, not
        inf, unless it is open only beyond that square, or has no width: a ray).
    """
    keys = np.asarray(keys, np.int64)
    if not keys.size:
        return np.zeros(0)
    x = np.ascontiguousarray(x, dtype=float)
    lo, hi = keys // n, keys % n
    indptr, indices = neighbour_lists(keys, n)
    period = np.full(x.shape[1], np.inf)
    if box is not None:
        period[:-1] = np.asarray(box, float)
    d = x[hi] - x[lo]
    big = 1e2 * np.sqrt((d * d).sum(axis=1) + np.abs(w[lo]) + np.abs(w[hi]))
    big[~(big > 0)] = 1.0
    least = np.zeros(keys.size) if least is None else np.ascontiguousarray(least, dtype=float)
    w = np.ascontiguousarray(w, dtype=float)
    base = np.nan if base is None else float(base)
    return in_chunks(workers, keys.size, lambda i, j: (_plane_faces(
        x, w, lo[i:j], hi[i:j], indptr, indices, period, base, big[i:j], least[i:j]),),
        min_items=20_000)[0]


def vertex_faces(ra, rb, x, tuples, points):
    """Face measure proxy of row pairs from the vertices of their faces (curved bisectors).

    The vertices of the face of rows ``(ra, rb)`` are the ``points`` of the
    ``tuples`` (rows of D+1 grains or images) that hold both. 2D: the
    distance between the two vertices of a face that has two (an arc between
    them, longer than this chord); inf for a face with fewer (open, or
    without vertex). 3D: the area of the polygon of the vertices taken in
    order of angle about the pair's axis, for a face whose vertices close a
    ring (every other grain of the tuples met twice); inf for the others.
    Zero exactly when the face shrinks to a point or a segment.
    """
    ra, rb = np.asarray(ra, np.int64), np.asarray(rb, np.int64)
    out = np.full(ra.size, np.inf)
    if not ra.size or not tuples.shape[0]:
        return out
    m = int(max(x.shape[0], tuples.max() + 1))
    tuples, points = _distinct_vertices(tuples, points)
    k1 = tuples.shape[1]
    dim = k1 - 1
    key = np.minimum(ra, rb) * m + np.maximum(ra, rb)
    order = np.argsort(key, kind="stable")
    skey = key[order]
    # every (pair of rows, vertex) of the tuples that names a wanted pair
    ia, ib = np.triu_indices(k1, 1)
    tk = (np.minimum(tuples[:, ia], tuples[:, ib]) * m
          + np.maximum(tuples[:, ia], tuples[:, ib])).ravel()
    pos = np.minimum(np.searchsorted(skey, tk), skey.size - 1)
    hit = np.flatnonzero(skey[pos] == tk)   # flat index: vertex hit // ia.size, column hit % ia.size
    del tk
    pos = pos[hit]
    if not pos.size:
        return out
    g = np.argsort(pos, kind="stable")
    pos, hit = pos[g], hit[g]
    del g
    vert, col = hit // ia.size, hit % ia.size
    del hit
    # the measures in blocks of whole faces (each face's vertices stay together and in order,
    # so every block gives the numbers of one pass; the memory is that of one block)
    first = np.flatnonzero(np.r_[True, pos[1:] != pos[:-1]])
    bounds = [0]
    while bounds[-1] < first.size:
        nxt = int(np.searchsorted(first, first[bounds[-1]] + FACE_BLOCK, side="left"))
        bounds.append(min(max(nxt, bounds[-1] + 1), first.size))
    ends = np.r_[first, pos.size]
    for g0, g1 in zip(bounds[:-1], bounds[1:]):
        a0, a1 = int(ends[g0]), int(ends[g1])
        _face_block(out, pos[a0:a1], vert[a0:a1], col[a0:a1], ra, rb, order, x, tuples, points,
                    ia, ib, k1, dim)
    return out


#: (pair, vertex) incidences measured at a time by :func:`vertex_faces`
FACE_BLOCK = 1 << 18


def _face_block(out, pos, vert, col, ra, rb, order, x, tuples, points, ia, ib, k1, dim):
    """:func:`vertex_faces` for a block of whole faces (``pos`` sorted, grouped by face)."""
    start = np.flatnonzero(np.r_[True, pos[1:] != pos[:-1]])
    count = np.diff(np.r_[start, pos.size])
    group = np.repeat(np.arange(start.size), count)
    pts = points[vert]
    if dim == 2:
        lo_, hi_ = np.minimum.reduceat(pts, start), np.maximum.reduceat(pts, start)
        spread = np.sqrt(((hi_ - lo_) ** 2).sum(axis=1))
        closed = count == 2
        meas = np.where(closed, spread, np.inf)
    else:
        # the other two grains of each vertex: a ring closes when each is met twice
        others = np.array([[c for c in range(k1) if c not in (i, j)] for i, j in zip(ia, ib)])
        oth = tuples[vert[:, None], others[col]]
        og, orow = np.repeat(group, 2), oth.ravel()
        o = np.lexsort((orow, og))
        og, orow = og[o], orow[o]
        ostart = np.flatnonzero(np.r_[True, (og[1:] != og[:-1]) | (orow[1:] != orow[:-1])])
        ocount = np.diff(np.r_[ostart, og.size])
        odd = np.zeros(start.size, bool)
        np.logical_or.at(odd, og[ostart], ocount % 2 == 1)
        closed = ~odd & (count >= 3)
        # project on the plane orthogonal to the pair's axis, sort by angle about the centroid
        a, b = ra[order[pos]], rb[order[pos]]
        d = x[b] - x[a]
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        axis = np.argmin(np.abs(d), axis=1)
        e = np.zeros_like(d)
        e[np.arange(d.shape[0]), axis] = 1.0
        u = np.cross(e, d)
        u /= np.linalg.norm(u, axis=1, keepdims=True)
        v = np.cross(d, u)
        s, t = (pts * u).sum(axis=1), (pts * v).sum(axis=1)
        cs = np.bincount(group, s) / count
        ct = np.bincount(group, t) / count
        s, t = s - cs[group], t - ct[group]
        ang = np.arctan2(t, s)
        o = np.lexsort((ang, group))
        s, t = s[o], t[o]
        nxt = np.arange(s.size) + 1
        last = np.r_[start[1:], s.size] - 1
        nxt[last] = start
        cross = s * t[nxt] - s[nxt] * t
        area = 0.5 * np.abs(np.add.reduceat(cross, start))
        meas = np.where(closed, area, np.inf)
    out[order[pos[start]]] = meas


def _distinct_vertices(tuples, points, rel=1e-9):
    """The vertices once each: a vertex found twice (certified and repaired, or from two
    proposals) has the same grains and the same point to round-off."""
    tuples = np.sort(tuples, axis=1)
    order = np.lexsort(tuple(points.T[::-1]) + tuple(tuples.T[::-1]))
    tuples, points = tuples[order], points[order]
    scale = rel * max(float(np.abs(points).max()), 1.0) if points.size else 0.0
    same = (tuples[1:] == tuples[:-1]).all(axis=1) & (
        np.abs(points[1:] - points[:-1]).max(axis=1) <= scale)
    keep = np.r_[True, ~same]
    return np.ascontiguousarray(tuples[keep]), points[keep]


def vanishing(measure, keys, n, radii, dim, tol, protect=None):
    """Mask of the pairs whose face measure is below ``tol * (r_i + r_j)**(D-1)``,
    except the pairs of ``protect`` (sorted keys: the contacts, always neighbours)."""
    lo, hi = keys // n, keys % n
    small = measure < tol * (radii[lo] + radii[hi]) ** (dim - 1)
    if protect is not None and protect.size and small.any():
        pos = np.minimum(np.searchsorted(protect, keys), protect.size - 1)
        small &= protect[pos] != keys
    return small
