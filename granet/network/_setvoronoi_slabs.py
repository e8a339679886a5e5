r"""The Delaunay triangulation of the surface samples, in horizontal slabs on threads.

The samples' triangulation is most of the cost of ``method="set"``. The
samples are cut into horizontal slabs ``[c_k, c_{k+1} + w)`` (the top slab
holds the whole free surface), each triangulated on its own thread (scipy
releases the GIL). A simplex of a slab is a simplex of the whole
triangulation exactly when its circumsphere is empty of all samples
(certified at once when the sphere stays inside the slab, else by a KD-tree
query), and it is kept by the slab of its lowest vertex only.

The result must be the *same* set of simplices as one triangulation of all
samples wherever it matters (around the samples of the original grains), and
that is checked, not assumed: the kept simplices around every such sample
must close up, i.e. every facet through it is shared by two kept simplices
or lies on the convex hull of all samples (kept simplices are simplices of
the whole triangulation, so a closed star is the whole star). A facet is
shared for certain when its neighbour in the slab is kept by the same slab;
the others (along the slab boundaries) are registered by both slabs and
matched. Anything else (a void taller than the overlap, degenerate input)
returns None and the caller triangulates all samples at once.
"""

import math
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from .._validate import threads
from ._nav_tess import delaunay_simplices, row_order

__all__ = ["slab_simplices", "SLAB_SAMPLES", "MIN_SLAB_SAMPLES"]

SLAB_SAMPLES = 200_000  # more samples than this per thread: more slabs
# in 2D slabs a quarter as large: qhull's memory of the slabs triangulated at once was the
# navigation map's peak (2.1 kB/grain at 10^5 disks, 1.3 with these), for the same time (the
# overlap of a 2D slab of 50 000 samples is a few per cent of it; in 3D it would not be)
SLAB_SAMPLES_2D = 50_000
MIN_SLAB_SAMPLES = 20_000  # fewer samples than twice this: one triangulation


def _cuts(pts, count, overlap):
    """Heights ``c_1 < … < c_{K-1}`` of the slab boundaries, all below the free surface."""
    z = pts[:, -1]
    h = pts[:, :-1]
    cell = np.floor((h - h.min(axis=0)) / (2.0 * overlap)).astype(np.int64)
    key = np.zeros(cell.shape[0], dtype=np.int64)
    for a in range(cell.shape[1]):
        key = key * (int(cell[:, a].max()) + 1) + cell[:, a]
    order = np.argsort(key, kind="stable")
    ks = key[order]
    starts = np.flatnonzero(np.r_[True, ks[1:] != ks[:-1]])
    top = np.maximum.reduceat(z[order], starts)  # highest sample of every column
    ceiling = float(top.min()) - overlap  # the top slab starts below the lowest column top
    cuts = []
    for c in np.quantile(z, np.arange(1, count) / count):
        c = min(float(c), ceiling)
        if c - (cuts[-1] if cuts else float(z.min())) >= overlap:
            cuts.append(c)
    return cuts


def _distinct(rows):
    """Number of distinct values in every row of a small int array."""
    s = np.sort(rows, axis=1)
    return 1 + (s[:, 1:] != s[:, :-1]).sum(axis=1)


def _slab(pts, row, idx, lo, hi, home_lo, home_hi, tree, original, tol_len):
    """Certified cross simplices of one slab whose lowest vertex is at home, and its open facets."""
    x = pts[idx]
    tri, _, (centre, r2) = delaunay_simplices(x, full=True, spheres=True)
    simp = tri.simplices
    if (simp >= x.shape[0]).any():  # qhull needed ghost points: degenerate
        return None
    R = np.sqrt(np.maximum(r2, 0.0))
    cz = centre[:, -1]
    cert = (cz - R > lo) & (cz + R < hi)
    ask = np.flatnonzero(~cert)
    if ask.size:
        d, _ = tree.query(centre[ask], k=1)
        cert[ask] = d * d >= r2[ask] - 1e-9 * (r2[ask] + tol_len * tol_len)
    zmin = x[simp, -1].min(axis=1)
    cross = _distinct(row[idx[simp]]) >= 2
    keep = cert & cross & (zmin >= home_lo) & (zmin < home_hi)
    kept = np.flatnonzero(keep)
    g = idx[simp[kept]]  # global sample indices
    # cross facets (opposite vertex i; samples of two grains or more) through
    # an original grain's sample whose neighbour is not kept by this slab
    # (uncertified, outside it, or kept by another slab): each must be
    # registered by the slab on its other side too
    nb = tri.neighbors[kept]
    open_rows = []
    for i in range(simp.shape[1]):
        n_i = nb[:, i]
        is_open = (n_i < 0) | ~keep[np.maximum(n_i, 0)]
        facet = np.delete(g, i, axis=1)
        is_open &= original[facet].any(axis=1) & (_distinct(row[facet]) >= 2)
        open_rows.append(facet[is_open])
    return g, np.vstack(open_rows)


def slab_simplices(pts, row, original, overlap, workers=None):
    """Cross simplices of the Delaunay triangulation of ``pts``, from horizontal slabs, or None.

    Only *cross* simplices (samples of two grains or more) are returned: the
    simplices inside one grain's samples are the arbitrary triangulation of
    nearly cospherical points (they differ between any two qhull runs) and
    carry no pair.

    Parameters
    ----------
    pts : ndarray, shape (S, D)
        Samples.
    row : ndarray of int, shape (S,)
        The grain (row) of each sample.
    original : ndarray of bool, shape (S,)
        Samples of original grains: around them the slabs must give exactly
        the cross simplices of one triangulation of all samples.
    overlap : float
        Each slab reaches ``overlap`` above the next boundary (a few grain
        diameters: taller voids make the check fail).
    workers : int, optional
        Threads (default: the available cores).

    Returns
    -------
    ndarray, shape (T, D+1) or None
        None when slabs do not pay (too few samples or cores) or the check
        fails: triangulate all samples at once then.
    """
    workers = threads(workers)
    s = pts.shape[0]
    if workers < 2 or s < 2 * MIN_SLAB_SAMPLES:
        return None
    per = SLAB_SAMPLES if pts.shape[1] == 3 else min(SLAB_SAMPLES, SLAB_SAMPLES_2D)
    count = max(workers, math.ceil(s / per))
    cuts = _cuts(pts, count, overlap)
    if not cuts:
        return None
    z = pts[:, -1]
    bounds = [-np.inf] + cuts + [np.inf]
    from scipy.spatial import cKDTree  # scipy.spatial loads on first use

    tree = cKDTree(pts)
    jobs = []
    for k in range(len(bounds) - 1):
        lo, home_hi = bounds[k], bounds[k + 1]
        hi = home_hi + overlap if k < len(bounds) - 2 else np.inf
        idx = np.flatnonzero((z >= lo) & (z < hi))
        jobs.append((pts, row, idx, lo, hi, lo, home_hi, tree, original, overlap))
    with ThreadPoolExecutor(max_workers=min(workers, len(jobs))) as pool:
        parts = list(pool.map(lambda job: _slab(*job), jobs))
    if any(p is None for p in parts):
        return None
    simp = np.vstack([p[0] for p in parts])
    if not _closed(pts, original, simp, np.vstack([p[1] for p in parts])):
        return None
    return simp


def _closed(pts, original, simp, open_facets):
    """Every original sample is in a cross simplex; every open facet is shared or on the hull.

    Around a sample of grain A the cross simplices fill the outside of A's
    sample polytope; if some were missing, a cross facet through the sample
    would separate a kept one from a missing one and stay unmatched.
    """
    seen = np.zeros(pts.shape[0], dtype=bool)
    seen[simp.ravel()] = True
    if not seen[original].all():
        return False
    if not open_facets.shape[0]:
        return True
    f = np.sort(open_facets, axis=1)  # a facet as its sorted vertices
    order = row_order(f, pts.shape[0])
    f = f[order]
    new = np.r_[True, (f[1:] != f[:-1]).any(axis=1)]
    starts = np.flatnonzero(new)
    counts = np.diff(np.r_[starts, f.shape[0]])
    if (counts > 2).any():
        return False
    single = f[starts[counts == 1]]
    if not single.shape[0]:
        return True
    from scipy.spatial import ConvexHull, QhullError

    try:
        eq = ConvexHull(pts).equations  # unit outward normals and offsets
    except QhullError:
        return False
    # on the hull: all its vertices on one hull plane (a flat top, such as the
    # highest grain and its periodic images, is triangulated either way)
    tol = 1e-9 * float(np.abs(pts).max())
    dist = np.abs(np.einsum("fkd,pd->fkp", pts[single], eq[:, :-1]) + eq[:, -1])
    return bool((dist <= tol).all(axis=1).any(axis=1).all())
