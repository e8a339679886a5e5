"""Periodic images in a margin band, and far ghost points, for tessellations."""

import math

import numpy as np

__all__ = ["periodic_images", "ghost_corners"]


def periodic_images(x, box, margin):
    """Points with their periodic images inside a band of width ``margin``.

    Along each periodic horizontal axis (finite entry of ``box``), copies
    shifted by whole periods are added when they fall within ``margin`` of the
    periodic cell ``[0, L)``; axes are treated one after the other, so corner
    images are made too. A margin wider than the period uses several shifts.

    Parameters
    ----------
    x : ndarray, shape (N, D)
        Coordinates, already wrapped into ``[0, L)`` along periodic axes.
    box : ndarray, shape (D-1,) or None
        Periods of the horizontal axes (inf = open).
    margin : float
        Width of the band of images kept on each side.

    Returns
    -------
    points : ndarray, shape (M, D)
        The N original points first, then the images.
    owner : ndarray, shape (M,)
        Index of the original point of each row.
    """
    n = x.shape[0]
    owner = np.arange(n)
    if box is None or n == 0:
        return x, owner
    pts, own = x, owner
    for a, L in enumerate(box):
        if not np.isfinite(L):
            continue
        k = max(1, math.ceil(margin / L))
        new_p, new_o = [pts], [own]
        for s in range(-k, k + 1):
            if s == 0:
                continue
            c = pts[:, a] + s * L
            sel = np.flatnonzero((c >= -margin) & (c < L + margin))
            y = pts[sel].copy()
            y[:, a] = c[sel]
            new_p.append(y), new_o.append(own[sel])
        pts, own = np.vstack(new_p), np.concatenate(new_o)
    return pts, own


def ghost_corners(points, pad):
    """The 2^D corners of the bounding box of ``points`` enlarged by ``pad``.

    Far ghost points make every triangulation non-degenerate (two grains,
    collinear centres) without changing the Delaunay edges between real
    points whose empty circles are smaller than the padding.
    """
    lo = points.min(axis=0) - pad
    hi = points.max(axis=0) + pad
    d = points.shape[1]
    corners = np.array(np.meshgrid(*[[0, 1]] * d, indexing="ij")).reshape(d, -1).T
    return lo + corners * (hi - lo)
