"""Periodic images in a margin band, and far ghost points, for tessellations."""

import math

import numpy as np

__all__ = ["periodic_images", "floor_mirror", "floor_height", "ghost_corners"]


def periodic_images(x, box, margin, one_sided=False):
    """Points with their periodic images inside a band of width ``margin``.

    Along each periodic horizontal axis (finite entry of ``box``), copies
    shifted by whole periods are added when they fall within ``margin`` of the
    periodic cell ``[0, L)``; axes are treated one after the other, so corner
    images are made too. A margin wider than the period uses several shifts.
    With ``one_sided=True`` the band is on the upper side only, so the rows are
    exactly the periodic points in ``[0, L + margin)`` along each periodic
    axis (half the images of the two-sided band ``[-margin, L + margin)``).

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
        for s in range(0 if one_sided else -k, k + 1):
            if s == 0:
                continue
            c = pts[:, a] + s * L
            sel = np.flatnonzero((c >= -margin) & (c < L + margin))
            y = pts[sel].copy()
            y[:, a] = c[sel]
            new_p.append(y), new_o.append(own[sel])
        pts, own = np.vstack(new_p), np.concatenate(new_o)
    return pts, own


def floor_height(pk):
    """Height of the base: ``pk.floor``, else the lowest bottom of the grains on the floor."""
    if pk.floor is not None:
        return float(pk.floor)
    on = pk.on_floor
    if on.any():
        return float((pk.centres[on, -1] - pk.radii[on]).min())
    return None


def floor_mirror(x, owner, n_grains, base, margin, shift=0.0):
    """Append the mirror images across the floor plane of rows within ``margin`` of it.

    The floor is the plane ``x_D = base``. Above the floor a mirror grain is
    never nearer (in surface, power or centre distance) than its original,
    so the cells above the floor are unchanged, and every cell that reached
    below the floor is cut by it: faces through the space under the floor
    disappear. Mirror rows get owner ``n_grains + owner`` (virtual grains).

    Exact mirror pairs make every two grains and their images cocircular
    (cospherical), which slows qhull down by a third; the images are
    therefore shifted horizontally by a deterministic amount up to ``shift``,
    which can only matter for faces confined to a slab that thin above the
    floor. The shift is a function of the owner, so the mirrors of the
    periodic images of a grain are images of its mirror.
    """
    sel = np.flatnonzero(x[:, -1] - base < margin)
    y = x[sel].copy()
    y[:, -1] = 2.0 * base - y[:, -1]
    y[:, :-1] += shift * _jitter(owner[sel], x.shape[1] - 1)
    return np.vstack([x, y]), np.concatenate([owner, owner[sel] + n_grains])


def _jitter(owner, d):
    """Deterministic numbers in [-1, 1), shape (len(owner), d), a function of ``owner`` only."""
    k = (owner.astype(np.uint64)[:, None] * np.uint64(d) + np.arange(d, dtype=np.uint64))
    k = (k + np.uint64(0x9E3779B97F4A7C15)) * np.uint64(0xBF58476D1CE4E5B9)  # splitmix64 mix
    k ^= k >> np.uint64(31)
    k *= np.uint64(0x94D049BB133111EB)
    k ^= k >> np.uint64(29)
    return (k >> np.uint64(11)).astype(np.float64) / 2.0**52 - 1.0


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
