"""Point tessellations of a packing: Delaunay and regular triangulations of the centres.

The rows of a tessellation are the grains, their periodic images in a band
and their floor mirrors (:func:`band`); :func:`point_keys` triangulates them
and returns the grain pairs of the edges. On periodic packings every simplex
is certified against the whole infinite periodic packing
(:mod:`._nav_verify`), which lets the band be one-sided and cut into tiles
triangulated in parallel (:mod:`._nav_slabs`).
"""

import numpy as np

from ._nav_images import floor_mirror, periodic_images
from ._nav_slabs import slab_pair_keys
from ._nav_tess import cross_edges, delaunay_simplices, regular_simplices, unique_keys
from ._nav_verify import model_points, model_simplices

__all__ = ["band", "point_keys", "row_keys"]


def band(pk, margin, base, shift, one_sided):
    """Rows of a tessellation: grains, periodic images in the band, floor mirrors."""
    x, owner = periodic_images(pk.centres, pk.box, margin, one_sided=one_sided)
    if base is not None:
        x, owner = floor_mirror(x, owner, pk.n, base, margin, shift=shift)
    return x, owner


def point_keys(pk, method, limit, margin, base, shift, faces, one_sided, workers):
    """Pair keys of the Delaunay or regular triangulation of the centres and their images.

    Periodic packings: the rows are the grains, their images in a band of
    width ``margin`` (``[-margin, L + margin)``, or ``[0, L + margin)`` when
    ``one_sided``) and the floor mirrors. Every simplex of the model (the
    infinite periodic packing) whose extent along each periodic axis is below
    ``margin`` has a translate with all its vertices among the rows; spurious
    simplices along the edges of the band are removed by certifying each
    sphere against the whole model (:mod:`._nav_verify`), so a one-sided band
    (edges found between images too), cut in tiles triangulated in parallel
    (:mod:`._nav_slabs`), gives the same pairs as whole copies. Returns
    ``(keys, tri, scale, x, owner)`` with ``keys = (near, far, mid)`` (see
    :func:`row_keys`), or None when qhull needed ghost points in a one-sided band
    (degenerate input).
    """
    n, r = pk.n, pk.radii
    x, owner = band(pk, margin, base, shift, one_sided)
    rad = r[owner % n] if method == "radical" else np.zeros(x.shape[0])
    periodic = pk.box is not None and bool(np.isfinite(pk.box).any())
    check = _model_check(pk, margin, base, shift, one_sided, method == "radical") \
        if periodic else None
    if not faces and (one_sided or not periodic):
        axes = np.flatnonzero(np.isfinite(pk.box)) if periodic else np.zeros(0, np.int64)
        key = slab_pair_keys(x, rad, r[owner % n], owner, n, limit, check, axes=axes,
                             periods=pk.box[axes] if periodic else None,
                             margin=margin, workers=workers)
        return None if key is None else (key, None, None, x, owner)
    tri = scale = None
    if faces and method == "delaunay":
        tri, scale, spheres = delaunay_simplices(x, full=True, spheres=True)
        simplices = tri.simplices
    else:
        simplices, spheres = regular_simplices(x, rad, spheres=True)
    keep = None
    if periodic:  # two-sided band: ghost simplices (degenerate input) are kept unchecked
        tree, weight, lo, hi, length = check
        keep = (simplices >= x.shape[0]).any(axis=1) | model_simplices(
            simplices, *spheres, tree, weight, lo, hi, x.shape[0], length=length)
        simplices = simplices[keep]
    ra, rb, t = cross_edges(simplices, np.arange(x.shape[0]), owner, n, which=True)
    near, far, _, _, sel = row_keys(ra, rb, x, owner, r, limit)
    return (near, far, spheres[0][keep_rows(keep, t[sel])]), tri, scale, x, owner


def row_keys(ra, rb, x, owner, r, limit):
    """Keys ``lo * n + hi`` of the grain pairs of row pairs: ``(near, far, fa, fb, sel)``.

    Mirrors are dropped. ``near``: sorted unique keys of the edges whose own
    surface gap (between these two rows, not the minimum image) is at most
    ``limit``; ``far``: the keys of the others (with repeats), ``fa, fb`` their
    rows and ``sel`` their positions in ``ra`` (for the outer-boundary test).
    """
    n = r.size
    ga, gb = owner[ra], owner[rb]
    real = np.flatnonzero((ga < n) & (gb < n) & (ga != gb))  # owners >= n are mirror images
    ga, gb = ga[real], gb[real]
    key = np.minimum(ga, gb).astype(np.int64) * n + np.maximum(ga, gb)
    if not np.isfinite(limit):
        return unique_keys(key), key[:0], real[:0], real[:0], real[:0]
    d = x[ra[real]] - x[rb[real]]
    far = np.sqrt((d * d).sum(axis=1)) - r[ga] - r[gb] > limit
    sel = real[far]
    return unique_keys(key[~far]), key[far], ra[sel], rb[sel], sel


def keep_rows(keep, t):
    """Rows of the kept simplices (mask ``keep``, or None for all) at the kept positions ``t``."""
    return t if keep is None else np.flatnonzero(keep)[t]


def _model_check(pk, margin, base, shift, one_sided, weighted):
    """``(tree, weight, lo, hi, length)``: the periodic model and the band's complete region."""
    n, r = pk.n, pk.radii
    mx, mo = pk.centres, np.arange(n)
    if base is not None:  # the model's mirror grains, exactly as in the band
        mx, mo = floor_mirror(mx, mo, n, base, margin, shift=shift)
    tree = model_points(mx, pk.box)
    weight = r[mo % n] ** 2 if weighted else None
    lo, hi = np.full(pk.dim, -np.inf), np.full(pk.dim, np.inf)
    slack = 2.0 * shift + 1e-9 * float(np.max(pk.box[np.isfinite(pk.box)]))
    for a, L in enumerate(pk.box):
        if np.isfinite(L):
            lo[a] = (0.0 if one_sided else -margin) + slack
            hi[a] = L + margin - slack
    return tree, weight, lo, hi, float(r.max())
