r"""Set Voronoi (additively weighted Voronoi) of disks and spheres by surface sampling.

The set Voronoi cell of grain i holds the points closer to its *surface*
than to any other: :math:`|x-c_i| - r_i \le |x-c_j| - r_j`. Two facts make
the sampled construction cheap and accurate:

1. The diagram does not change when every radius is reduced by the same
   amount :math:`\delta` (both sides of the inequality shift by
   :math:`\delta`). We take :math:`\delta = \min_i r_i`, so the smallest
   grains become points (represented exactly by their centre) and the other
   surfaces shrink to radius :math:`\rho_i = r_i - \min r`. For equal radii
   the construction *is* the Delaunay triangulation of the centres.
2. On the shrunk surfaces, samples are spaced by ``resolution`` (an arc
   length in 2D, the square root of the area per sample in 3D, in units of
   the smallest radius); a grain with :math:`2\pi\rho_i` (2D) or
   :math:`4\pi\rho_i^2` (3D) below one spacing (squared) is its centre alone,
   an error of at most :math:`\rho_i` in distance. An edge of the Delaunay
   triangulation of all samples that joins samples of two grains (a Voronoi
   face of the samples separates them) makes them *sampled* neighbours.
3. The sampled diagram is only a proposal: its vertices are certified and
   repaired exactly by :mod:`._setvoronoi_exact`, so the neighbour set does
   not depend on the sampling beyond the limits listed in
   :func:`granet.navigation_map` (Notes).
"""

import math
from concurrent.futures import ThreadPoolExecutor

import numpy as np
from .._jit import njit

from .._validate import threads
from ._nav_tess import (delaunay_simplices, minus_keys, regular_simplices, row_order,
                        union_keys, unique_keys)
from ._setvoronoi_exact import axis_point_free, cell_grid, certify, check_edges, repair
from ._setvoronoi_slabs import slab_simplices

__all__ = ["surface_samples", "ridge_measure", "surface_distance", "bisector_crossing"]

_CMAX = 9  # largest repair cluster
_SLACK = 0.1  # grains this close (in sample spacings) to a failed ball join its cluster
_GOLDEN = math.pi * (3.0 - math.sqrt(5.0))


def in_chunks(workers, n, call, min_items=2048):
    """``call(a, b)`` on contiguous chunks of ``range(n)`` on threads, outputs concatenated.

    The exact kernels release the GIL (numba ``nogil``) and treat every item
    on its own, so the chunks give the same arrays as one call.
    """
    k = max(1, min(int(workers), n // min_items))
    if k == 1:
        return call(0, n)
    cuts = np.linspace(0, n, k + 1).astype(np.int64)
    with ThreadPoolExecutor(max_workers=k) as pool:
        parts = list(pool.map(lambda i: call(cuts[i], cuts[i + 1]), range(k)))
    return tuple(np.concatenate([p[j] for p in parts]) for j in range(len(parts[0])))


def surface_distance(x, centre, radius):
    r"""Distance from points ``x`` to the surface of a grain, :math:`|x - c| - r`."""
    return np.linalg.norm(np.asarray(x, float) - np.asarray(centre, float), axis=-1) - radius


def bisector_crossing(ci, ri, cj, rj, origin, direction, tol=1e-13):
    r"""Exact point where a line crosses the set-Voronoi boundary of two grains.

    Solves :math:`|x-c_i| - r_i = |x-c_j| - r_j` for
    :math:`x = o + s\,u` by bisection on the segment of the line between the
    feet of the two centres (where the difference changes sign).

    Parameters
    ----------
    ci, cj : array_like, shape (D,)
        Centres.
    ri, rj : float
        Radii.
    origin, direction : array_like, shape (D,)
        The line :math:`o + s\,u`.

    Returns
    -------
    ndarray, shape (D,)

    Examples
    --------
    >>> from granet.network._setvoronoi import bisector_crossing
    >>> bisector_crossing([0, 0], 1.0, [2, 0], 0.5, [0, 1], [1, 0]).round(4).tolist()
    [1.3594, 1.0]
    """
    ci, cj, o, u = (np.asarray(v, float) for v in (ci, cj, origin, direction))
    u = u / np.linalg.norm(u)

    def f(s):
        x = o + s * u
        return (np.linalg.norm(x - ci) - ri) - (np.linalg.norm(x - cj) - rj)

    span = np.linalg.norm(ci - o) + np.linalg.norm(cj - o) + ri + rj + 1.0
    a, b = -span, span
    fa, fb = f(a), f(b)
    while fa * fb > 0 and span < 1e12:  # widen until the sign changes
        span *= 4.0
        a, b = -span, span
        fa, fb = f(a), f(b)
    if fa * fb > 0:
        raise ValueError("the line does not cross the bisector")
    while b - a > tol * max(1.0, abs(a) + abs(b)):
        m = 0.5 * (a + b)
        fm = f(m)
        if fa * fm <= 0:
            b = m
        else:
            a, fa = m, fm
    return o + 0.5 * (a + b) * u


def _counts(rho, spacing, dim):
    """Samples per grain: 1 (the centre) when the shrunk surface is below one spacing."""
    if dim == 2:
        m = np.ceil(2.0 * math.pi * rho / spacing)
        return np.where(m <= 1, 1, np.maximum(m, 3)).astype(np.int64)
    m = np.ceil(4.0 * math.pi * rho**2 / spacing**2)
    return np.where(m <= 1, 1, np.maximum(m, 4)).astype(np.int64)


def surface_samples(centres, rho, spacing, key, seed=0):
    """Points on the spheres (circles) of radii ``rho`` about ``centres``.

    Parameters
    ----------
    centres : ndarray, shape (M, D)
    rho : ndarray, shape (M,)
        Shrunk radii (>= 0).
    spacing : float
        Target distance between samples along the surface.
    key : ndarray of int, shape (M,)
        Grain identity of each row: rows with the same key (a grain and its
        periodic images) get the same sample pattern.
    seed : int
        Seed of the random orientation of each grain's pattern.

    Returns
    -------
    points : ndarray, shape (S, D)
    row : ndarray, shape (S,)
        The row of ``centres`` each sample belongs to.
    """
    dim = centres.shape[1]
    m = _counts(rho, spacing, dim)
    row = np.repeat(np.arange(m.size), m)
    k = np.arange(row.size) - np.repeat(np.cumsum(m) - m, m)
    mm = m[row].astype(float)
    n_keys = int(key.max()) + 1 if key.size else 1
    rng = np.random.default_rng(seed)
    if dim == 2:
        phase = rng.uniform(0.0, 2.0 * math.pi, n_keys)[key[row]]
        t = phase + 2.0 * math.pi * k / mm
        v = np.column_stack([np.cos(t), np.sin(t)])
    else:
        z = 1.0 - (2.0 * k + 1.0) / mm
        s = np.sqrt(np.maximum(0.0, 1.0 - z * z))
        t = k * _GOLDEN
        v = np.column_stack([s * np.cos(t), s * np.sin(t), z])
        q = rng.normal(size=(n_keys, 4))
        q /= np.linalg.norm(q, axis=1, keepdims=True)
        q = q[key[row]]
        w, qv = q[:, :1], q[:, 1:]
        c = np.cross(qv, v)
        v = v + 2.0 * w * c + 2.0 * np.cross(qv, c)  # rotate by the unit quaternion
    # a tiny deterministic inward radial jitter (1e-4 of the radius) breaks the
    # exact cocircularity of each grain's samples, a degenerate input for qhull;
    # the certified vertices are exact whatever the sample positions
    h = (key[row].astype(np.uint64) * np.uint64(2654435761) + k.astype(np.uint64) * np.uint64(40503))
    u = (h % np.uint64(1 << 20)).astype(float) / float(1 << 20)
    pts = centres[row] + (rho[row] * (1.0 - 1e-4 * u))[:, None] * v
    single = m[row] == 1
    pts[single] = centres[row[single]]
    return pts, row


def _circumcentres(p):
    """Circumcentres of simplices given as (T, D+1, D) vertex coordinates."""
    a = p[:, 1:] - p[:, :1]
    rhs = 0.5 * (a * a).sum(axis=2)
    det = np.linalg.det(a)
    size = np.abs(a).max(axis=(1, 2)) ** a.shape[1]
    flat = ~(np.abs(det) > 1e-13 * size)  # zero-volume simplices: use the centroid
    a[flat] = np.eye(a.shape[1])
    c = p[:, 0] + np.linalg.solve(a, rhs[..., None])[..., 0]
    c[flat] = p[flat].mean(axis=1)
    return c


def ridge_measure(tri, scale, point_row, owner, n_grains):
    """Grain pairs and the total measure of the Voronoi ridges between their points.

    For each Delaunay edge whose ends belong to different grains, the dual
    Voronoi ridge (a segment in 2D, a polygon in 3D) is measured and summed
    per grain pair: the face length (2D) or area (3D) of the pair. A pair seen
    across a periodic boundary is found from both sides, so ridges with one
    end in an image count one half. Ridges of convex-hull edges of the points
    are unbounded (measure inf), also when the triangulation holds far ghost
    corners (points numbered from ``len(point_row)``, added for a degenerate
    input such as collinear or coplanar points): a ridge with an end in a
    simplex with a ghost vertex is one of the points' unbounded ridges (bounded
    only by the ghosts, at a distance without meaning), so the ridges of
    collinear (2D) or coplanar (3D) points, all unbounded, are inf. Floor
    mirrors and periodic images are points, and do bound the ridges they cut.

    Returns
    -------
    pairs : ndarray, shape (P, 2)
        Sorted unique grain pairs ``i < j``.
    face : ndarray, shape (P,)
    """
    m = point_row.shape[0]
    grain = owner[point_row]
    original = point_row < n_grains
    simp, nbr = tri.simplices, tri.neighbors
    cc = _circumcentres(tri.points[simp])
    ghost = np.r_[(simp >= m).any(axis=1), True]  # [-1]: no neighbour (the hull)
    dim = tri.points.shape[1]
    if dim == 2:
        t = np.repeat(np.arange(simp.shape[0]), 3)
        k = np.tile(np.arange(3), simp.shape[0])
        a = simp[t, (k + 1) % 3]
        b = simp[t, (k + 2) % 3]
        nb = nbr[t, k]
        sel = (nb > t) | (nb < 0)  # each edge once; nb < 0: convex-hull edge
        t, a, b, nb = t[sel], a[sel], b[sel], nb[sel]
        meas = np.full(t.size, np.inf)
        ok = ~ghost[t] & ~ghost[nb]
        meas[ok] = np.linalg.norm(cc[t[ok]] - cc[nb[ok]], axis=1) * scale
    else:
        la, lb = np.triu_indices(4, 1)
        other = np.array([[x for x in range(4) if x not in (i, j)] for i, j in zip(la, lb)])
        t = np.repeat(np.arange(simp.shape[0]), 6)
        e = np.tile(np.arange(6), simp.shape[0])
        # the lower point number first: every tetrahedron of an edge then turns about the same
        # n (qhull happens to list any two points in the same order in all simplices; another
        # order would double some triangles of the ridge's fan and miss others)
        a, b = np.minimum(simp[t, la[e]], simp[t, lb[e]]), np.maximum(simp[t, la[e]], simp[t, lb[e]])
        lx, ly = other[e, 0], other[e, 1]
        P = tri.points
        n = P[b] - P[a]
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        det = np.einsum("ij,ij->i", np.cross(P[simp[t, lx]] - P[a], P[simp[t, ly]] - P[a]), n)
        nb = np.where(det > 0, nbr[t, lx], nbr[t, ly])  # next tetrahedron counter-clockwise
        mid = 0.5 * (P[a] + P[b])
        ok = ~ghost[t] & ~ghost[nb]
        area = np.full(t.size, np.inf)
        area[ok] = 0.5 * np.einsum(
            "ij,ij->i", np.cross(cc[t[ok]] - mid[ok], cc[nb[ok]] - mid[ok]), n[ok])
        meas = area * scale**2
    real = (a < m) & (b < m)
    a, b, meas = a[real], b[real], meas[real]
    ga, gb = grain[a], grain[b]
    keep = (ga != gb) & (original[a] | original[b]) & (ga < n_grains) & (gb < n_grains)
    ga, gb, meas = ga[keep], gb[keep], meas[keep]
    w = np.where(original[a[keep]] & original[b[keep]], 1.0, 0.5)
    lo, hi = np.minimum(ga, gb), np.maximum(ga, gb)
    n_g = int(n_grains)
    key, inv = np.unique(lo.astype(np.int64) * n_g + hi, return_inverse=True)
    face = np.bincount(inv, weights=w * meas, minlength=key.size)
    return np.column_stack([key // n_g, key % n_g]), np.abs(face)


@njit(cache=True, nogil=True)
def _cross_row_keys(simp, prow, owner, m):
    """Keys ``lo * m + hi`` of the row pairs of simplex edges between samples of two grains."""
    t_count, k = simp.shape
    s = prow.shape[0]
    out = np.empty(t_count * (k * (k - 1) // 2), np.int64)
    c = 0
    for t in range(t_count):
        for a in range(k):
            pa = simp[t, a]
            if pa >= s:  # a ghost point
                continue
            ra = prow[pa]
            for b in range(a + 1, k):
                pb = simp[t, b]
                if pb >= s:
                    continue
                rb = prow[pb]
                if owner[ra] != owner[rb]:
                    out[c] = min(ra, rb) * m + max(ra, rb)
                    c += 1
    return out[:c]


def _key_pairs(a, b, m):
    lo, hi = np.minimum(a, b).astype(np.int64), np.maximum(a, b).astype(np.int64)
    return unique_keys(lo * m + hi)


def _tuple_pairs(tuples, m):
    k = tuples.shape[1]
    ia, ib = np.triu_indices(k, 1)
    return _key_pairs(tuples[:, ia].ravel(), tuples[:, ib].ravel(), m)


def set_edges(x, rad, owner, n_grains, resolution, exact=True, full=False, seed=0, workers=None,
              slabs=True, stage=None, vertices=False):
    """Row pairs (grain or periodic image) that are set-Voronoi neighbours.

    Parameters
    ----------
    x, rad : ndarray
        Centres and radii of the rows (grains then their periodic images).
    owner : ndarray
        Original grain of each row.
    n_grains : int
    resolution : float
        Sample spacing on the shrunk surfaces, in units of the smallest radius.
    exact : bool
        Certify every sampled vertex exactly and repair the wrong ones (see
        :mod:`._setvoronoi_exact`); otherwise return the sampled pairs.
    full : bool
        Also return ``(tri, scale, point_row)`` for face measures.
    workers : int, optional
        Threads for the samples' triangulation and the exact certification.
    slabs : bool
        Triangulate the samples in horizontal slabs (:mod:`._setvoronoi_slabs`);
        pointless when grains of the packing lie on an open side.
    stage : callable, optional
        ``stage(name)`` is called as each stage starts (progress display).
    vertices : bool
        Also return ``(tuples, points, simp, pts, prow)``, last: the certified
        vertices (row tuples, ball centres; none for equal radii or
        ``exact=False``) and the sampled triangulation, for
        :func:`._setvoronoi_faces.far_face_points`.

    Returns
    -------
    ra, rb : ndarray
        Row pairs with at least one original row and different owners.
    stats : dict
        Counts: ``"samples"``, proposed ``"vertices"``, ``"failed"`` ones,
        ``"edge_conflicts"`` found and proposals ``"repaired"``.
    """
    stage = stage or (lambda name: None)
    rmin = float(rad.min())
    spacing = resolution * rmin
    stage("sampling surfaces")
    pts, prow = surface_samples(x, rad - rmin, spacing, owner, seed=seed)
    stage(f"triangulating {pts.shape[0]:,} samples")
    if full:
        tri, scale = delaunay_simplices(pts, full=True)
        simp = tri.simplices
    elif pts.shape[0] == x.shape[0]:  # every grain is a point: exactly method="delaunay"
        simp = regular_simplices(pts, np.zeros(pts.shape[0]))
    else:
        simp = slab_simplices(pts, prow, prow < n_grains, 4.0 * float(rad.max()),
                              workers) if slabs else None
        if simp is None:  # one slab pays better, or the slabs did not close up
            simp = delaunay_simplices(pts)
    s = prow.shape[0]
    mrows = x.shape[0]
    stats = {"samples": s, "vertices": 0, "failed": 0, "repaired": 0}
    samp = unique_keys(_cross_row_keys(simp, prow, owner, mrows))
    vt, vp = np.zeros((0, x.shape[1] + 1), np.int64), np.zeros((0, x.shape[1]))
    if exact and rad.max() > rmin:  # unequal radii: certify the vertices
        stage("certifying vertices")
        samp, vt, vp = _certified_pairs(x, rad, simp, pts, prow, samp, mrows, n_grains, spacing,
                                        stats, threads(workers))
    ra, rb = samp // mrows, samp % mrows
    keep = (ra < n_grains) | (rb < n_grains)
    out = (ra[keep], rb[keep], stats)
    if full:
        out = out + ((tri, scale, prow),)
    return out + ((vt, vp, simp, pts, prow),) if vertices else out


def _certified_pairs(x, rad, simp, pts, prow, samp, mrows, n_grains, spacing, stats, workers):
    s = prow.shape[0]
    # CSR adjacency of the rows in the sampled triangulation
    a, b = samp // mrows, samp % mrows
    src = np.concatenate([a, b])
    dst = np.concatenate([b, a])
    order = np.argsort(src, kind="stable")
    indices = dst[order]
    indptr = np.zeros(mrows + 1, dtype=np.int64)
    np.cumsum(np.bincount(src, minlength=mrows), out=indptr[1:])
    # proposed vertices: simplices whose samples belong to D+1 different rows
    real = np.flatnonzero((simp < s).all(axis=1))
    sr = np.sort(prow[simp[real]], axis=1)
    distinct = (np.diff(sr, axis=1) > 0).all(axis=1) & (sr[:, 0] < n_grains)
    sr, real = sr[distinct], real[distinct]
    order = row_order(sr, mrows)
    sr, real = sr[order], real[order]
    head = np.ones(sr.shape[0], dtype=bool)
    head[1:] = (sr[1:] != sr[:-1]).any(axis=1)
    tuples, real = np.ascontiguousarray(sr[head]), real[head]
    v0 = _circumcentres(pts[simp[real]])
    rmean = float(rad.mean())
    grid = cell_grid(x, rad)
    tol = 1e-9 * rmean
    status, v, R = in_chunks(workers, tuples.shape[0], lambda a, b: certify(
        x, rad, tuples[a:b], v0[a:b], indptr, indices, tol, grid))
    bad = status > 0
    stats["vertices"], stats["failed"] = int(tuples.shape[0]), int(bad.sum())
    # Voronoi edges between two certified vertices: a cell may cut their middle
    etup, ev, eR = _edge_conflicts(x, rad, tuples[~bad], v[~bad], grid, indptr, indices, tol,
                                   workers)
    stats["edge_conflicts"] = int(etup.shape[0])
    if not bad.any() and not etup.shape[0]:
        return samp, tuples, v
    ftup = np.vstack([tuples[bad], etup])
    fv = np.vstack([v[bad], ev])
    fR = np.concatenate([R[bad], eR])
    fst = np.concatenate([status[bad], np.zeros(etup.shape[0], dtype=status.dtype)])
    self_ok = np.concatenate([np.zeros(int(bad.sum()), dtype=bool), np.ones(etup.shape[0], dtype=bool)])
    reach = float(np.abs(fR).max()) + 2.0 * spacing + rmean

    def repair_chunk(a, b):
        found, source = repair(x, rad, ftup[a:b], fv[a:b], fR[a:b], indptr, indices, tol,
                               _SLACK * spacing, reach, _CMAX, grid, self_ok[a:b])
        return found, source + a

    found, source = in_chunks(workers, ftup.shape[0], repair_chunk)
    stats["repaired"] = int(unique_keys(source).size)
    good = _tuple_pairs(np.vstack([tuples[~bad], found]), mrows)
    # a degenerate proposal left unrepaired (grains with their own mirror images
    # at the floor, where many cells meet at one point) keeps its sampled pairs
    keep_deg = minus_keys(np.flatnonzero(fst == 3), source)
    wrong = minus_keys(_tuple_pairs(tuples[bad], mrows), good)
    # a pair of a failed proposal with no certified vertex may still share a face (one
    # without vertex: a collinear row's straight faces); kept when the point of its bisector
    # between the centres is in no other cell
    wrong = wrong[~axis_point_free(x, rad, wrong // mrows, wrong % mrows, grid, indptr, indices,
                                   tol)]
    # the vertices: certified, repaired (solved again from their proposal for the
    # centre) and the degenerate ones kept (their sampled vertex)
    _, fv2, _ = certify(x, rad, found, fv[source], indptr, indices, tol, grid)
    vt = np.vstack([tuples[~bad], found, ftup[keep_deg]])
    vp = np.vstack([v[~bad], fv2, fv[keep_deg]])
    return (union_keys(minus_keys(samp, wrong), good, _tuple_pairs(ftup[keep_deg], mrows)),
            vt, vp)


def _edge_conflicts(x, rad, tuples, v, grid, indptr, indices, tol, workers=1):
    """Edges (D-subsets shared by two certified vertices) cut by another cell.

    Returns the proposals (edge grains + intruder), points and radii for repair.
    """
    k1 = tuples.shape[1]
    d = k1 - 1
    if tuples.shape[0] < 2:
        return np.zeros((0, k1), np.int64), np.zeros((0, d)), np.zeros(0)
    faces, owner_t = [], []
    for drop in range(k1):  # the D+1 faces of every vertex tuple
        cols = [c for c in range(k1) if c != drop]
        faces.append(tuples[:, cols])
        owner_t.append(np.arange(tuples.shape[0]))
    faces = np.vstack(faces)
    owner_t = np.concatenate(owner_t)
    order = row_order(faces, x.shape[0])
    faces, owner_t = faces[order], owner_t[order]
    same = (faces[1:] == faces[:-1]).all(axis=1)
    pair = np.flatnonzero(same)  # consecutive equal faces: the two vertices of an edge
    if pair.size == 0:
        return np.zeros((0, k1), np.int64), np.zeros((0, d)), np.zeros(0)
    edges = np.ascontiguousarray(faces[pair])
    v1, v2 = v[owner_t[pair]], v[owner_t[pair + 1]]
    intr, p, rr = in_chunks(workers, edges.shape[0], lambda a, b: check_edges(
        x, rad, edges[a:b], v1[a:b], v2[a:b], grid, indptr, indices, tol))
    hit = intr >= 0
    etup = np.sort(np.column_stack([edges[hit], intr[hit]]), axis=1)
    return np.ascontiguousarray(etup), p[hit], rr[hit]
