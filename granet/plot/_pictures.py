"""Pictures of a packing: the force chains (paper Figs. 1 and 3) and the layers (Fig. 4)."""

import numpy as np

from .._errors import InputError
from ._common import axes, segments, view

__all__ = ["grains", "force_chains", "layers"]


#: above this many drawn grains the pictures are binned maps (one pixel ≈ one grain at the
#: report's size) instead of one disk per grain; every collection is rasterised anyway
BIN_ABOVE = 20000
#: pixels across a binned map
BIN_PIXELS = 600


def _grid(xy, r):
    """Pixel index of every grain and the image shape/extent of a binned map."""
    lo = (xy - r[:, None]).min(axis=0)
    hi = (xy + r[:, None]).max(axis=0)
    h = float(hi[0] - lo[0]) / BIN_PIXELS or 1.0
    nx, ny = BIN_PIXELS, max(int(np.ceil(float(hi[1] - lo[1]) / h)), 1)
    ij = np.clip(((xy - lo) / h).astype(np.int64), 0, [nx - 1, ny - 1])
    return ij[:, 1] * nx + ij[:, 0], (ny, nx), (lo[0], lo[0] + nx * h, lo[1], lo[1] + ny * h)


def _binned(ax, xy, r, rgba, zorder=1):
    """The grains as a binned image: each pixel the mean colour of the grains whose centre is
    in it (transparent where none is)."""
    from matplotlib.colors import to_rgba_array

    rgba = to_rgba_array(rgba)
    rgba = np.broadcast_to(rgba, (xy.shape[0], 4)) if len(rgba) == 1 else rgba
    pix, shape, extent = _grid(xy, r)
    cnt = np.bincount(pix, minlength=shape[0] * shape[1])
    img = np.zeros((cnt.size, 4))
    for k in range(4):
        img[:, k] = np.bincount(pix, rgba[:, k], minlength=cnt.size) / np.maximum(cnt, 1)
    img[cnt == 0, 3] = 0.0
    return ax.imshow(img.reshape(shape + (4,)), origin="lower", extent=extent,
                     interpolation="nearest", zorder=zorder, aspect="equal")


def _disks(ax, xy, r, facecolors="0.85", edgecolors="0.55", linewidths=0.3, zorder=1):
    from matplotlib.collections import EllipseCollection

    if r.size > BIN_ABOVE:
        return _binned(ax, xy, r, facecolors, zorder)
    coll = EllipseCollection(2 * r, 2 * r, np.zeros(r.size), units="xy", offsets=xy,
                             offset_transform=ax.transData, facecolors=facecolors,
                             edgecolors=edgecolors, linewidths=linewidths, zorder=zorder)
    coll.set_rasterized(True)
    ax.add_collection(coll)
    return coll


def _binned_forces(ax, seg, f, fmax, cmap, xy, r):
    """The largest transmitted weight per pixel (sampled at both ends and the middle of
    every segment) as an image; returns it (for the colour bar)."""
    pix, shape, extent = _grid(xy, r)
    h = (extent[1] - extent[0]) / shape[1]
    pts = np.concatenate([seg[:, 0], seg[:, 1], seg.mean(axis=1)])
    ij = ((pts - [extent[0], extent[2]]) / h).astype(np.int64)
    inside = (ij[:, 0] >= 0) & (ij[:, 0] < shape[1]) & (ij[:, 1] >= 0) & (ij[:, 1] < shape[0])
    p = (ij[:, 1] * shape[1] + ij[:, 0])[inside]
    v = np.tile(f, 3)[inside]
    img = np.full(shape[0] * shape[1], np.nan)
    order = np.argsort(v, kind="stable")
    img[p[order]] = v[order]          # the last write wins: the largest value per pixel
    im = ax.imshow(np.ma.masked_invalid(img.reshape(shape)), origin="lower", extent=extent,
                   interpolation="nearest", cmap=cmap, vmin=0.0, vmax=fmax, zorder=2,
                   aspect="equal")
    return im


def _frame(ax, pk, xy, r):
    if xy.size:
        lo = (xy - r[:, None]).min(axis=0)
        hi = (xy + r[:, None]).max(axis=0)
        pad = 0.02 * float((hi - lo).max())
        ax.set_xlim(lo[0] - pad, hi[0] + pad)
        ax.set_ylim(min(lo[1], 0.0) - pad, hi[1] + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x" if pk.dim == 2 else "horizontal")
    ax.set_ylabel("height")


def grains(pk, ax=None, color="0.85", mode="slice", axis=0, position=None):
    """Draw the grains of a packing as disks (3D: a vertical slice or projection).

    Parameters
    ----------
    pk : Packing
    ax : matplotlib Axes, optional
    color : colour or array of per-grain values
    mode, axis, position
        How a 3D packing is shown, see :func:`granet.plot.view`.

    Returns
    -------
    Axes

    Examples
    --------
    >>> import matplotlib; matplotlib.use("Agg")
    >>> import granet as gn
    >>> pk, _ = gn.generate.deposition(50, seed=0)
    >>> ax = gn.plot.grains(pk)
    >>> len(ax.collections)
    1
    """
    ax = axes(ax)
    shown, xy, r = view(pk, mode, axis, position)
    _disks(ax, xy, r, facecolors=color)
    _frame(ax, pk, xy, r)
    return ax


def force_chains(pk, propagation, ax=None, cmap="inferno_r", width=4.0, min_force=0.0,
                 colorbar=True, mode="slice", axis=0, position=None):
    r"""The force-chain picture: grains as disks, transmissions as segments scaled by force.

    Each transmission j → i of the propagation is a segment between the two
    centres whose width and colour grow with the transmitted weight
    :math:`w_j Q_{j,i}` (the paper's Figs. 1 and 3). Segments are drawn
    lightest first, so the chains come out on top. Above ``BIN_ABOVE`` (2·10⁴) drawn grains
    the picture is a binned map (600 pixels across): grains as a grey mask, and per pixel
    the largest transmitted weight of the segments through it; the collections are
    rasterised in every case (a vector file holds an image, not one path per grain).

    Parameters
    ----------
    pk : Packing
    propagation : Propagation
        From :func:`granet.propagate`; its ``forces`` are drawn.
    ax : matplotlib Axes, optional
    cmap : str
        Colormap of the force (normalised by the largest force).
    width : float
        Line width (points) of the largest force; others scale linearly.
    min_force : float
        Forces below this fraction of the largest are not drawn.
    colorbar : bool
    mode, axis, position
        How a 3D packing is shown (``"slice"`` or ``"projection"``), see
        :func:`granet.plot.view`.

    Returns
    -------
    Axes

    Examples
    --------
    >>> import matplotlib; matplotlib.use("Agg")
    >>> import granet as gn
    >>> pk, K = gn.generate.deposition(100, seed=0)
    >>> res = gn.propagate(gn.transmission(pk, K))
    >>> ax = gn.plot.force_chains(pk, res)
    >>> [type(c).__name__ for c in ax.collections]
    ['EllipseCollection', 'LineCollection']
    """
    from matplotlib.collections import LineCollection

    T = propagation.transmission
    if T.n_grains != pk.n:
        raise InputError(f"the propagation is on {T.n_grains} grains, the packing has {pk.n}")
    ax = axes(ax)
    shown, xy, r = view(pk, mode, axis, position)
    _disks(ax, xy, r, facecolors="0.93", edgecolors="0.7")
    f = np.asarray(propagation.forces, float)
    seg, keep = segments(pk, T.senders, T.supporters, shown, axis)
    f = f[keep]
    fmax = float(f.max()) if f.size else 0.0
    if fmax > 0:
        rel = f / fmax
        sel = rel >= min_force
        order = np.argsort(rel[sel], kind="stable")
        rel_s = rel[sel][order]
        if r.size > BIN_ABOVE:
            lc = _binned_forces(ax, seg[sel], f[sel], fmax, cmap, xy, r)
        else:
            lc = LineCollection(seg[sel][order], linewidths=0.2 + width * rel_s, cmap=cmap,
                                zorder=2, capstyle="round")
            lc.set_array(f[sel][order])
            lc.set_clim(0.0, fmax)
            lc.set_rasterized(True)
            ax.add_collection(lc)
        if colorbar:
            ax.figure.colorbar(lc, ax=ax, label="transmitted weight $w_j Q_{ji}$", shrink=0.8)
    _frame(ax, pk, xy, r)
    return ax


def layers(pk, layering, ax=None, cmap="turbo", outline=True, mode="slice", axis=0,
           position=None):
    """The layer picture: grains coloured by layer, elements outlined (paper Fig. 4).

    Grains are coloured by their layer α (unreached grains white). Each
    element of more than one grain is outlined: its grains get a dark rim and
    the transmissions inside the element are drawn as dark segments, so an
    element reads as one connected shape. Above ``BIN_ABOVE`` (2·10⁴) drawn grains: a binned
    map (each pixel the mean colour of its grains), without the outlines.

    Parameters
    ----------
    pk : Packing
    layering : Layering
        From :func:`granet.layers`.
    ax : matplotlib Axes, optional
    cmap : str
        Colormap over the layers.
    outline : bool
        Outline the elements.
    mode, axis, position
        How a 3D packing is shown, see :func:`granet.plot.view`.

    Returns
    -------
    Axes

    Examples
    --------
    >>> import matplotlib; matplotlib.use("Agg")
    >>> import granet as gn
    >>> pk, K = gn.generate.deposition(100, seed=0)
    >>> T = gn.transmission(pk, K)
    >>> lay = gn.layers(gn.navigation_map(pk, contacts=K), T)
    >>> ax = gn.plot.layers(pk, lay)
    >>> len(ax.collections)
    2
    """
    import matplotlib as mpl
    from matplotlib.collections import LineCollection

    lay = np.asarray(layering.layer)
    if lay.size != pk.n:
        raise InputError(f"the layering is on {lay.size} grains, the packing has {pk.n}")
    ax = axes(ax)
    shown, xy, r = view(pk, mode, axis, position)
    L = max(int(layering.n_layers), 1)
    cm = mpl.colormaps[cmap].resampled(max(L, 2))
    ls = lay[shown]
    face = np.where(ls[:, None] >= 0, cm(np.clip(ls, 0, None) / max(L - 1, 1)), (1, 1, 1, 1))
    el = np.asarray(layering.element)
    size = np.asarray(layering.element_size)
    multi = np.zeros(pk.n, bool)
    reached = el >= 0
    multi[reached] = size[el[reached]] > 1
    edge = np.where(multi[shown][:, None] & outline, (0.15, 0.15, 0.15, 1.0), (0.5, 0.5, 0.5, 1.0))
    lw = np.where(multi[shown] & outline, 0.7, 0.3)
    _disks(ax, xy, r, facecolors=face, edgecolors=edge, linewidths=lw)
    if outline and r.size <= BIN_ABOVE:   # (a binned map has no room for the outlines)
        T = layering.transmission
        s, t = np.asarray(T.senders), np.asarray(T.supporters)
        inside = (lay[s] >= 0) & (lay[s] == lay[t])
        seg, _ = segments(pk, s[inside], t[inside], shown, axis)
        lc = LineCollection(seg, colors="0.15", linewidths=0.9, zorder=2)
        lc.set_rasterized(True)
        ax.add_collection(lc)
    sm = mpl.cm.ScalarMappable(norm=mpl.colors.Normalize(-0.5, L - 0.5), cmap=cm)
    ax.figure.colorbar(sm, ax=ax, label=r"layer $\alpha$", shrink=0.8)
    _frame(ax, pk, xy, r)
    return ax
