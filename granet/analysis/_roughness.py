r"""Layers as rough surfaces: height profiles, interface width, height–height
correlation, roughness exponent, local curvature, the persistence of roughness
through the layers and its correlation with focalisation.

Provenance. The idea — layers are rough surfaces whose roughness persists
for a few layers, with force focalising on "mountains" and defocalising in
"valleys" — is the paper's (Section 7), stated qualitatively. Every
measure here is granet's own definition (given below with its equation),
using standard surface-growth quantities: the interface width and the
height–height correlation :math:`G(r) \propto r^\zeta` with roughness
exponent ζ (Barabási & Stanley, *Fractal Concepts in Surface Growth*, 1995).

A surface is the set of (horizontal position, height) of its grains. It is
binned on a regular grid of the D-1 horizontal axes (cell side ``bin_width``,
default one mean grain diameter; periodic axes of the packing's box wrap) and
the height of a cell is the mean height of the grains whose centre falls in
it. Heights are measured against gravity (:attr:`granet.Packing.height`).

Curvature is the discrete Laplacian :math:`\kappa = \nabla^2 h` of the binned
profile: :math:`\kappa < 0` on "mountains" (local maxima), :math:`\kappa > 0`
in "valleys". It is NaN where a neighbouring cell is empty.
"""

import numpy as np
import pandas as pd
from scipy import stats

from ..packing._frame import framed_packing
from .._errors import InputError
from .._validate import as_float_array, rng

__all__ = ["SurfaceGrid", "surface_roughness", "height_correlation", "layer_profiles",
           "layer_roughness", "layer_persistence", "persistence_length", "persistence_fit",
           "curvature_focalisation"]


class SurfaceGrid:
    """A regular grid over the horizontal axes (1 axis in 2D, 2 in 3D).

    Provenance: granet's own binning of layers (a regular grid of cell side ``bin_width``).

    Parameters
    ----------
    lo, hi : sequence of float
        Extent of each horizontal axis.
    bin_width : float
        Requested cell side; the number of cells per axis is
        ``round((hi - lo) / bin_width)`` (at least 1) so cells tile the extent.
    periodic : sequence of bool
        Axes that wrap around.
    """

    def __init__(self, lo, hi, bin_width, periodic):
        self.lo = np.atleast_1d(np.asarray(lo, float))
        self.hi = np.atleast_1d(np.asarray(hi, float))
        if not bin_width > 0:
            raise InputError(f"bin_width must be > 0, got {bin_width}")
        if np.any(self.hi <= self.lo):
            raise InputError("the surface has no horizontal extent")
        self.shape = tuple(np.maximum(np.round((self.hi - self.lo) / bin_width), 1).astype(int))
        self.spacing = (self.hi - self.lo) / np.array(self.shape)
        self.periodic = np.broadcast_to(np.asarray(periodic, bool), self.lo.shape).copy()

    @classmethod
    def for_packing(cls, pk, bin_width=None):
        """The grid covering a packing: [0, period) on periodic axes, else the
        extent of the centres."""
        if pk.n == 0:
            raise InputError("the packing has no grains: there is no surface to grid")
        bw = 2 * float(np.mean(pk.radii)) if bin_width is None else float(bin_width)
        fr = framed_packing(pk)  # horizontal axes of the gravity frame (any down)
        return _grid_for(fr.centres[:, :-1], bw, fr.box)

    @property
    def centres(self):
        """(n_cells, D-1) cell centres, in flat (C) order."""
        axes = [self.lo[a] + (np.arange(s) + 0.5) * self.spacing[a] for a, s in enumerate(self.shape)]
        mesh = np.meshgrid(*axes, indexing="ij")
        return np.column_stack([m.ravel() for m in mesh])

    def cell(self, x):
        """Flat cell index of horizontal positions ``x`` (n, D-1); -1 outside."""
        x = np.atleast_2d(np.asarray(x, float))
        if x.shape[1] != self.lo.size:
            raise InputError(f"positions need {self.lo.size} horizontal coordinates, got {x.shape[1]}")
        idx = np.floor((x - self.lo) / self.spacing).astype(np.int64)
        shape = np.array(self.shape)
        idx = np.where(self.periodic, np.mod(idx, shape), idx)
        ok = np.all((idx >= 0) & (idx < shape), axis=1)
        flat = np.full(x.shape[0], -1, np.int64)
        if ok.any():
            flat[ok] = np.ravel_multi_index(tuple(idx[ok].T), self.shape)
        return flat

    def profile(self, x, h):
        """Mean height per cell (NaN for empty cells) and counts, shaped like the grid."""
        c = self.cell(x)
        ok = c >= 0
        n = int(np.prod(self.shape))
        cnt = np.bincount(c[ok], minlength=n)
        s = np.bincount(c[ok], weights=np.asarray(h, float)[ok], minlength=n)
        with np.errstate(invalid="ignore", divide="ignore"):
            hp = np.where(cnt > 0, s / np.maximum(cnt, 1), np.nan)
        return hp.reshape(self.shape), cnt.reshape(self.shape)

    def curvature(self, hp):
        """Discrete Laplacian of a binned profile (NaN next to empty cells or open edges)."""
        out = np.zeros(self.shape)
        for a in range(len(self.shape)):
            up = np.roll(hp, -1, axis=a)
            dn = np.roll(hp, 1, axis=a)
            if not self.periodic[a]:
                sl = [slice(None)] * len(self.shape)
                sl[a] = slice(0, 1)
                dn[tuple(sl)] = np.nan
                sl[a] = slice(-1, None)
                up[tuple(sl)] = np.nan
            out = out + (up - 2 * hp + dn) / self.spacing[a] ** 2
        return out

    def structure_function(self, hp, max_lag=None):
        r"""Height–height correlation :math:`G(r) = \langle (h(x+r)-h(x))^2\rangle^{1/2}`.

        Computed for every lag vector with FFTs of the masked profile (zero
        padded along open axes), then averaged in shells of width one cell.
        """
        m = np.isfinite(hp).astype(float)
        h = np.where(m > 0, hp, 0.0)
        shape = tuple(s if p else 2 * s for s, p in zip(self.shape, self.periodic))
        axes = list(range(len(shape)))
        F = lambda a: np.fft.rfftn(a, shape, axes=axes)  # noqa: E731
        iF = lambda a: np.fft.irfftn(a, shape, axes=axes)  # noqa: E731
        fm, fh, fh2 = F(m), F(h), F(h * h)
        smm = iF(np.conj(fm) * fm)
        cross = iF(np.conj(fh2) * fm)
        shh = iF(np.conj(fh) * fh)
        with np.errstate(invalid="ignore", divide="ignore"):
            rev = np.ix_(*[np.r_[0, np.arange(s - 1, 0, -1)] for s in shape])
            d2 = cross + cross[rev] - 2 * shh  # S(h^2 m, m)(r) + S(h^2 m, m)(-r) - 2 S(hm, hm)(r)
        # lag of each FFT cell (signed, wrapped)
        lags = np.meshgrid(*[np.fft.fftfreq(s, 1.0 / s) for s in shape], indexing="ij")
        r = np.sqrt(sum((lg * self.spacing[a]) ** 2 for a, lg in enumerate(lags)))
        limit = 0.5 * np.min(np.array(self.shape) * self.spacing) if max_lag is None else max_lag
        step = float(np.min(self.spacing))
        shell = np.rint(r / step).astype(np.int64)
        ok = (smm > 0.5) & (r <= limit + 1e-9) & (shell > 0)
        k = shell[ok]
        w = smm[ok]
        num = np.bincount(k, weights=d2[ok])
        den = np.bincount(k, weights=w)
        cnt = np.bincount(k, weights=w)
        keep = den > 0
        lag = np.flatnonzero(keep)
        return pd.DataFrame({"r": lag * step, "G": np.sqrt(np.maximum(num[keep] / den[keep], 0)),
                             "pairs": np.rint(cnt[keep] / 2).astype(np.int64)})  # ±r: each pair twice


def _xy(x, h):
    x = as_float_array(x, "x")
    if x.ndim == 1:
        x = x[:, None]
    h = as_float_array(h, "h").ravel()
    if x.shape[0] != h.size:
        raise InputError(f"x ({x.shape[0]}) and h ({h.size}) differ in length")
    if x.shape[1] not in (1, 2):
        raise InputError(f"a surface has 1 or 2 horizontal coordinates, got {x.shape[1]}")
    return x, h


def _grid_for(x, bin_width, box):
    if box is None:
        box = np.full(x.shape[1], np.inf)
    box = np.broadcast_to(np.asarray(box, float), (x.shape[1],))
    per = np.isfinite(box)
    if bin_width is None:
        ext = np.where(per, np.where(per, box, 0.0), np.ptp(x, axis=0))
        bin_width = float(np.max(ext)) / max(int(round(x.shape[0] ** (1 / x.shape[1]))), 1)
    bin_width = float(bin_width)
    # open axes: cells centred on the extreme points, so regularly spaced points sit at centres
    lo = np.where(per, 0.0, x.min(axis=0) - bin_width / 2)
    hi = np.where(per, np.where(per, box, 0.0), x.max(axis=0) + bin_width / 2)
    return SurfaceGrid(lo, hi, bin_width, per)


def _exponent(sf, r_max):
    sel = (sf.r > 0) & (sf.r <= r_max) & (sf.G > 0)
    if sel.sum() < 3:
        return np.nan
    # the least-squares slope in closed form (np.polyfit's LAPACK call starts BLAS threads
    # that cost ~10 ms for these few points, once per layer)
    u, v = np.log(sf.r[sel]), np.log(sf.G[sel])
    u = u - u.mean()
    return float(u @ (v - v.mean()) / (u @ u))


def _summary(grid, hp, r_max=None):
    ok = np.isfinite(hp)
    hv = hp[ok]
    kap = grid.curvature(hp)
    sf = grid.structure_function(hp)
    if r_max is None:
        r_max = 0.25 * float(np.min(np.array(grid.shape) * grid.spacing))
    return {"cells": int(ok.sum()), "mean_height": float(hv.mean()) if hv.size else np.nan,
            "width": float(hv.std()) if hv.size else np.nan,
            "roughness_exponent": _exponent(sf, r_max) if hv.size and hv.std() > 0 else np.nan,
            "mean_abs_curvature": float(np.nanmean(np.abs(kap))) if np.isfinite(kap).any() else np.nan}


def surface_roughness(x, h, bin_width=None, box=None, r_max=None):
    r"""Roughness of one surface given by points (horizontal position, height).

    Provenance: standard surface-growth measures (Barabási & Stanley 1995) on granet's binning.

    Parameters
    ----------
    x : array_like, shape (n,) or (n, D-1)
        Horizontal coordinates.
    h : array_like, shape (n,)
        Heights.
    bin_width : float, optional
        Grid cell side; default such that there are about as many cells as points.
    box : sequence of float, optional
        Periods of the horizontal axes (inf = open).
    r_max : float, optional
        Largest lag of the roughness-exponent fit (default a quarter of the
        smallest extent).

    Returns
    -------
    DataFrame, one row
        ``cells`` (occupied grid cells), ``mean_height``, ``width`` (interface
        width :math:`W = \langle (h - \bar h)^2\rangle^{1/2}` over occupied
        cells), ``roughness_exponent`` ζ (slope of log G(r) against log r for
        r ≤ r_max; NaN for a flat surface), ``mean_abs_curvature``.

    Examples
    --------
    >>> import numpy as np
    >>> x = (np.arange(100) + 0.5) / 100
    >>> r = surface_roughness(x, 0.3 * np.sin(2 * np.pi * x), bin_width=0.01, box=[1.0])
    >>> bool(abs(r.width[0] - 0.3 / np.sqrt(2)) < 1e-12)
    True
    """
    x, h = _xy(x, h)
    grid = _grid_for(x, bin_width, box)
    hp, _ = grid.profile(x, h)
    return pd.DataFrame([_summary(grid, hp, r_max)])


def height_correlation(x, h, bin_width=None, box=None, max_lag=None):
    r"""Height–height correlation :math:`G(r) = \langle (h(x + r) - h(x))^2\rangle^{1/2}`.

    Provenance: standard (Barabási & Stanley 1995).

    Returns
    -------
    DataFrame
        ``r`` (lag, in shells of one cell), ``G``, ``pairs`` (cell pairs
        averaged). For a self-affine surface :math:`G \propto r^\zeta`.

    Examples
    --------
    >>> import numpy as np
    >>> x = np.arange(64) + 0.5
    >>> g = height_correlation(x, 2.0 * x, bin_width=1.0)   # a tilted line: G(r) = 2r
    >>> np.allclose(g.G, 2 * g.r)
    True
    """
    x, h = _xy(x, h)
    grid = _grid_for(x, bin_width, box)
    hp, _ = grid.profile(x, h)
    return grid.structure_function(hp, max_lag)


def _packing_of(lay):
    pk = lay.transmission.packing
    if pk is None:
        raise InputError("layer roughness needs a transmission with a packing (positions)")
    return pk


def _layer_grids(lay, bin_width):
    pk = _packing_of(lay)
    grid = SurfaceGrid.for_packing(pk, bin_width)
    x = framed_packing(pk).centres[:, :-1]
    h = pk.height
    cell = grid.cell(x)
    L = lay.n_layers
    layer = np.asarray(lay.layer)
    ok = (layer >= 0) & (cell >= 0)
    nc = int(np.prod(grid.shape))
    key = layer[ok] * nc + cell[ok]
    cnt = np.bincount(key, minlength=L * nc).reshape(L, nc)
    s = np.bincount(key, weights=h[ok], minlength=L * nc).reshape(L, nc)
    with np.errstate(invalid="ignore", divide="ignore"):
        H = np.where(cnt > 0, s / np.maximum(cnt, 1), np.nan)
    kap = np.stack([grid.curvature(H[a].reshape(grid.shape)).ravel() for a in range(L)]) if L else H
    return grid, H, cnt, kap, cell


def layer_profiles(lay, bin_width=None):
    """Height profile of every layer against the horizontal coordinate(s).

    Provenance: granet's own (the paper's rough layers, Section 7, are qualitative).

    Parameters
    ----------
    lay : Layering
        From :func:`granet.layers` on a transmission with a packing.
    bin_width : float, optional
        Grid cell side (default one mean grain diameter).

    Returns
    -------
    DataFrame, one row per (layer, occupied cell)
        ``layer``, ``cell`` (flat index), ``x0`` (and ``x1`` in 3D: cell
        centre), ``height`` (mean height of the layer's grains in the cell),
        ``grains``, ``curvature`` (∇²h; NaN next to empty cells).
    """
    grid, H, cnt, kap, _ = _layer_grids(lay, bin_width)
    L, nc = H.shape
    a, c = np.nonzero(cnt > 0)
    xc = grid.centres
    df = {"layer": a, "cell": c}
    for d in range(xc.shape[1]):
        df[f"x{d}"] = xc[c, d]
    df.update(height=H[a, c], grains=cnt[a, c], curvature=kap[a, c])
    return pd.DataFrame(df)


def layer_roughness(lay, bin_width=None, r_max=None):
    """Interface width, roughness exponent and curvature of every layer.

    Provenance: standard surface measures (Barabási & Stanley 1995) applied to the paper's
    layers; granet's own.

    Returns
    -------
    DataFrame, one row per layer
        ``layer``, ``grains``, ``cells`` (occupied), ``coverage`` (occupied
        fraction of the grid), ``mean_height``, ``width``,
        ``roughness_exponent``, ``mean_abs_curvature`` (see
        :func:`surface_roughness`).
    """
    grid, H, cnt, kap, _ = _layer_grids(lay, bin_width)
    rows = []
    for a in range(H.shape[0]):
        row = {"layer": a, "grains": int(cnt[a].sum())}
        row.update(_summary(grid, H[a].reshape(grid.shape), r_max))
        row["coverage"] = row["cells"] / H.shape[1]
        rows.append(row)
    cols = ["layer", "grains", "cells", "coverage", "mean_height", "width", "roughness_exponent",
            "mean_abs_curvature"]
    return pd.DataFrame(rows, columns=cols)


def persistence_length(k, corr):
    r"""Decay length ξ of a correlation :math:`C(k) \approx e^{-k/\xi}` (granet's own fit).

    Least-squares slope of log C against k over the leading run of positive
    values (k ≥ 1, C(0) = 1 implied). Returns NaN with fewer than two positive
    points and inf when C does not decay. :func:`persistence_fit` gives the
    range and the uncertainty.

    Examples
    --------
    >>> import numpy as np
    >>> k = np.arange(1, 8)
    >>> round(persistence_length(k, np.exp(-k / 2.5)), 12)
    2.5
    """
    return float(persistence_fit(k, corr)["xi"])


def persistence_fit(k, corr, corr_se=None, k_max=None, ci=0.95):
    r"""Fit :math:`C(k) = e^{-k/\xi}` over a stated range, with the fit's own uncertainty.

    Provenance: granet's own.

    The range is k = 1 … k_fit: the leading run of k where C > 0 and, when
    standard errors are given, C > 2·SE (significantly positive), capped at
    ``k_max``. On it, log C is fitted by a line through log C(0) = 0,
    weighted by :math:`(C/\mathrm{SE})^2` when SEs are given. The interval of
    ξ comes from the slope's standard error (t quantile; with fewer than 3
    points or without SEs it uses the residual scatter). ξ beyond k_fit is an
    extrapolation: ``note`` says so and ξ is then a lower-bound-like
    statement only. A C within round-off of 1 (:math:`|\log C| \le 16\epsilon`)
    counts as exactly 1, so layers that are identical give ξ = inf whatever
    the summation order. Granet's own fit.

    Returns
    -------
    dict
        ``xi``, ``xi_lo``, ``xi_hi``, ``k_fit_min`` (1), ``k_fit_max``,
        ``points``, ``note``.

    Examples
    --------
    >>> import numpy as np
    >>> k = np.arange(1, 10)
    >>> f = persistence_fit(k, np.exp(-k / 3.0), k_max=6)
    >>> round(f["xi"], 9), f["k_fit_max"], f["note"]
    (3.0, 6, '')
    """
    k = np.asarray(k, float)
    c = np.asarray(corr, float)
    se = np.full(c.shape, np.nan) if corr_se is None else np.asarray(corr_se, float)
    sel = (k >= 1) & np.isfinite(c)
    k, c, se = k[sel], c[sel], se[sel]
    o = np.argsort(k)
    k, c, se = k[o], c[o], se[o]
    good = (c > 0) & ~(np.isfinite(se) & (c <= 2 * se))
    if k_max is not None:
        good &= k <= k_max
    bad = np.flatnonzero(~good)
    n = int(bad[0]) if bad.size else c.size
    out = {"xi": np.nan, "xi_lo": np.nan, "xi_hi": np.nan, "k_fit_min": 1,
           "k_fit_max": int(k[n - 1]) if n else 0, "points": n, "note": ""}
    if n < 1:
        out["note"] = "no significantly positive correlation at k = 1"
        return out
    kk, lc = k[:n], np.log(c[:n])
    # a correlation within round-off of 1 (a sum of products that should cancel exactly,
    # e.g. identical layers) is 1: its few-ulp log would read as a decay length of 1e16
    lc[np.abs(lc) <= 16 * np.finfo(float).eps] = 0.0
    weighted = bool(np.isfinite(se[:n]).all() and (se[:n] > 0).all())
    w = (c[:n] / se[:n]) ** 2 if weighted else np.ones(n)   # 1 / var(log C)
    sxx = np.sum(w * kk * kk)
    slope = np.sum(w * kk * lc) / sxx
    chi2 = np.sum(w * (lc - slope * kk) ** 2) / (n - 1) if n >= 2 else np.nan
    if weighted:   # the SEs, inflated when the points scatter more than they say
        var = (max(chi2, 1.0) if n >= 2 else 1.0) / sxx
    else:          # the residual scatter alone
        var = chi2 / sxx if n >= 2 else np.nan
    tq = stats.t.ppf(0.5 + ci / 2, n - 1) if n >= 2 else stats.norm.ppf(0.5 + ci / 2)
    d = tq * np.sqrt(var) if np.isfinite(var) else np.nan
    inv = lambda sl: float(-1 / sl) if sl < 0 else float("inf")  # noqa: E731
    out["xi"] = inv(slope)
    if np.isfinite(d):
        out["xi_lo"], out["xi_hi"] = inv(slope - d), inv(slope + d)
    if out["xi"] > out["k_fit_max"]:
        out["note"] = (f"ξ = {out['xi']:.3g} exceeds the fitted range k ≤ {out['k_fit_max']}: "
                       "the decay is not resolved there, do not extrapolate")
    return out


def layer_persistence(lay, quantity="height", max_k=None, bin_width=None, min_cells=5):
    r"""Correlation of roughness between layers α and α + k, and its persistence length.

    Provenance: granet's own measure of the paper's qualitative "persistence of roughness"
    (Section 7).

    For every pair of layers (α, α + k), the Pearson correlation over the grid
    cells occupied by both of the fluctuations :math:`h - \bar h` (or of the
    curvature), then averaged over α.

    Parameters
    ----------
    lay : Layering
    quantity : {"height", "curvature"}
    max_k : int, optional
        Largest separation (default half the number of layers).
    bin_width : float, optional
    min_cells : int
        Pairs of layers sharing fewer cells are skipped.

    Returns
    -------
    DataFrame, one row per k = 1 … max_k
        ``k``, ``corr`` (mean over α), ``corr_se`` (standard error over α),
        ``layer_pairs``, ``fit`` (:math:`e^{-k/\xi}` on the fitted range,
        NaN outside it: no extrapolation). ``df.attrs``:
        ``persistence_length`` (ξ of :func:`persistence_fit` on ``corr``
        with its SEs), ``persistence_lo``, ``persistence_hi``, ``fit_k_max``
        (the fitted range is k = 1 … fit_k_max), ``fit_note``.

    Granet's own measure of the paper's "persistence of roughness".
    """
    if quantity not in ("height", "curvature"):
        raise InputError(f"quantity must be 'height' or 'curvature', got {quantity!r}")
    grid, H, cnt, kap, _ = _layer_grids(lay, bin_width)
    X = H if quantity == "height" else kap
    L = X.shape[0]
    max_k = max(L // 2, 1) if max_k is None else int(max_k)
    k, r = _pair_correlations(X, max_k, min_cells)
    n = np.bincount(k, minlength=max_k + 1)[1:]
    s1 = np.bincount(k, weights=r, minlength=max_k + 1)[1:]
    s2 = np.bincount(k, weights=r * r, minlength=max_k + 1)[1:]
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.where(n > 0, s1 / np.maximum(n, 1), np.nan)
        var = np.maximum(s2 - n * mean * mean, 0.0) / (n - 1)
        se = np.where(n > 1, np.sqrt(var / n), np.nan)
    df = pd.DataFrame({"k": np.arange(1, max_k + 1), "corr": mean, "corr_se": se,
                       "layer_pairs": n}, columns=["k", "corr", "corr_se", "layer_pairs"])
    df.attrs["quantity"] = quantity
    fit = persistence_fit(df.k, df["corr"], df.corr_se)
    inside = (df.k >= 1) & (df.k <= fit["k_fit_max"])
    with np.errstate(divide="ignore"):
        df["fit"] = np.where(inside & np.isfinite(fit["xi"]), np.exp(-df.k / fit["xi"]), np.nan)
    df.attrs.update(persistence_length=fit["xi"], persistence_lo=fit["xi_lo"],
                    persistence_hi=fit["xi_hi"], fit_k_max=fit["k_fit_max"],
                    fit_note=fit["note"], quantity=quantity)
    return df


def _pair_correlations(X, max_k, min_cells, block=512):
    """Pearson correlation of rows α and α + k of X over the columns both have.

    All the sums over the common columns (count, Σx, Σy, Σx², Σy², Σxy) of a
    block of row pairs are six matrix products of the masked rows, so the
    work runs in BLAS instead of one pass over the grid per k. Rows are
    centred on their own mean first (the correlation does not change) so
    that the one-pass covariance does not cancel. Pairs with fewer than
    ``min_cells`` common columns, or without variance there (below 1e-9 of
    the typical fluctuation), are left out.

    Returns
    -------
    k, r : ndarray
        Separation and correlation of every counted pair.
    """
    L = X.shape[0]
    M = np.isfinite(X)
    mu = np.where(M, X, 0.0).sum(axis=1) / np.maximum(M.sum(axis=1), 1)
    X0 = np.where(M, X - mu[:, None], 0.0)
    Mf = M.astype(np.float64)
    X2 = X0 * X0
    scale = float(np.sqrt(X2.sum() / max(Mf.sum(), 1.0)))
    floor = (1e-9 * scale) ** 2
    ks, rs = [], []
    for a in range(0, max(L - 1, 0), block):
        b = min(a + block, L)
        lo, hi = a + 1, min(L, b + max_k)
        if lo >= hi:
            break
        A, B = slice(a, b), slice(lo, hi)
        n = Mf[A] @ Mf[B].T
        sx, sy = X0[A] @ Mf[B].T, Mf[A] @ X0[B].T
        sxx, syy = X2[A] @ Mf[B].T, Mf[A] @ X2[B].T
        sxy = X0[A] @ X0[B].T
        k = (np.arange(lo, hi)[None, :] - np.arange(a, b)[:, None])
        use = (k >= 1) & (k <= max_k) & (n >= max(min_cells, 2))
        i, j = np.nonzero(use)
        n, sx, sy = n[i, j], sx[i, j], sy[i, j]
        vx = sxx[i, j] - sx * sx / n
        vy = syy[i, j] - sy * sy / n
        cov = sxy[i, j] - sx * sy / n
        ok = (vx > floor * n) & (vy > floor * n)
        ks.append(k[i, j][ok])
        rs.append(np.clip(cov[ok] / np.sqrt(vx[ok] * vy[ok]), -1.0, 1.0))
    if not ks:
        return np.zeros(0, np.int64), np.zeros(0)
    return np.concatenate(ks).astype(np.int64), np.concatenate(rs)


def curvature_focalisation(lay, bin_width=None, level="element", n_perm=1000, seed=None, ci=0.95):
    r"""Does the force focalise on "mountains" and defocalise in "valleys"? (granet's own test)

    Per element E with :math:`n^+_E > 0` and :math:`n^-_E > 0`: its curvature
    :math:`\kappa_E` (mean of ∇²h of its layer over the cells of its grains)
    and its focalisation :math:`\log(n^-_E / n^+_E)`. The paper's picture
    (Section 7) is that mountains (κ < 0) focalise (n⁻ > n⁺): a *negative*
    correlation.

    The curvature depends on the binning scale, so the correlation does too:
    give several ``bin_width`` values and compare. Measured on a 2D
    deposition (4000 disks, 120 diameters wide): ρ = +0.08, +0.11, +0.08,
    +0.03, −0.01, +0.01 at bins of 1, 2, 3, 6, 12, 24 diameters (95 %
    intervals ±0.05): small, scale dependent, and not of the predicted sign.
    A grain-level version (n⁺, n⁻ of single grains) was removed: it measured
    the binning (ρ = −0.79 at one-diameter bins, −0.02 at 24), because a
    grain's height offset inside its layer sets both its cell curvature and
    how many grains lie above it.

    Parameters
    ----------
    lay : Layering
    bin_width : float or sequence of float, optional
        Grid cell side(s); default one mean grain diameter. A sequence gives
        one row per width.
    level : {"element"}
        Only the element level is offered (see above).
    n_perm : int
    seed : int or Generator, optional
    ci : float
        Level of the Fisher-z interval of the Spearman coefficient.

    Returns
    -------
    DataFrame, one row per bin width
        ``bin_width``, ``level``, ``units`` (elements used), ``spearman``
        (rank correlation), ``spearman_lo``, ``spearman_hi`` (Fisher-z
        interval, :math:`\tanh(\operatorname{atanh}\rho \pm z\,1.03/\sqrt{n-3})`),
        ``p_value`` (two-sided, from ``n_perm`` permutations of κ within
        layers, so the layer-to-layer drift of both quantities cannot create
        it), ``pearson``, ``sign`` (-1, 0, +1 of the Spearman coefficient),
        ``mean_log_focal_mountains`` and ``mean_log_focal_valleys`` (mean of
        log(n⁻/n⁺) where κ < 0 and κ > 0).
    """
    if level != "element":
        raise InputError(f"level must be 'element', got {level!r}: the grain level measured "
                         "the binning (a grain's height offset in its layer), not focalisation")
    pk = _packing_of(lay)
    widths = [None] if bin_width is None else list(np.atleast_1d(np.asarray(bin_width, float)))
    g = rng(seed)
    rows = []
    for bw in widths:
        row = _curvature_focalisation(lay, bw, n_perm, g, ci)
        row["bin_width"] = 2 * float(np.mean(pk.radii)) if bw is None else float(bw)
        rows.append(row)
    cols = ["bin_width", "level", "units", "spearman", "spearman_lo", "spearman_hi", "p_value",
            "pearson", "sign", "mean_log_focal_mountains", "mean_log_focal_valleys"]
    return pd.DataFrame(rows, columns=cols)


def _curvature_focalisation(lay, bin_width, n_perm, g, ci):
    grid, H, cnt, kap, cell = _layer_grids(lay, bin_width)
    el = np.asarray(lay.element)
    layer = np.asarray(lay.layer)
    ok = (el >= 0) & (cell >= 0)
    gk = np.full(el.size, np.nan)
    gk[ok] = kap[layer[ok], cell[ok]]
    fin = ok & np.isfinite(gk)
    ne = lay.n_elements
    s = np.bincount(el[fin], weights=gk[fin], minlength=ne)
    c = np.bincount(el[fin], minlength=ne)
    npl, nmi = np.asarray(lay.n_plus), np.asarray(lay.n_minus)
    use = (c > 0) & (npl > 0) & (nmi > 0)
    kE = s[use] / np.maximum(c[use], 1)
    lE = np.asarray(lay.element_layer)[use]
    fE = np.log(nmi[use] / npl[use])
    row = {"level": "element", "units": int(use.sum())}
    if use.sum() < 4 or np.ptp(kE) == 0 or np.ptp(fE) == 0:
        row.update(spearman=np.nan, spearman_lo=np.nan, spearman_hi=np.nan, p_value=np.nan,
                   pearson=np.nan, sign=0, mean_log_focal_mountains=np.nan,
                   mean_log_focal_valleys=np.nan)
        return row
    rho = stats.spearmanr(kE, fE).statistic
    z = stats.norm.ppf(0.5 + ci / 2) * 1.03 / np.sqrt(kE.size - 3)  # Fieller et al. (1957)
    zr = np.arctanh(np.clip(rho, -0.999999, 0.999999))
    rk, rf = stats.rankdata(kE), stats.rankdata(fE)
    order = np.argsort(lE, kind="stable")
    bounds = np.r_[0, np.flatnonzero(np.diff(lE[order])) + 1, lE.size]
    rkc = rk - rk.mean()
    rfc = rf - rf.mean()
    norm = np.sqrt((rkc**2).sum() * (rfc**2).sum())
    hits = 0
    chunk = max(1, min(n_perm, 2_000_000 // max(kE.size, 1)))  # bounded memory
    for c0 in range(0, n_perm, chunk):
        m = min(chunk, n_perm - c0)
        perm = np.empty((m, kE.size))
        for b0, b1 in zip(bounds[:-1], bounds[1:]):
            idx = order[b0:b1]
            perm[:, idx] = rk[idx][g.permuted(np.tile(np.arange(idx.size), (m, 1)), axis=1)]
        null = ((perm - perm.mean(axis=1, keepdims=True)) @ rfc) / norm
        hits += int(np.sum(np.abs(null) >= abs(rho) - 1e-12))
    p = (1 + hits) / (n_perm + 1)
    row.update(spearman=float(rho), spearman_lo=float(np.tanh(zr - z)),
               spearman_hi=float(np.tanh(zr + z)), p_value=float(p),
               pearson=float(np.corrcoef(kE, fE)[0, 1]),
               sign=int(np.sign(rho)),
               mean_log_focal_mountains=float(fE[kE < 0].mean()) if (kE < 0).any() else np.nan,
               mean_log_focal_valleys=float(fE[kE > 0].mean()) if (kE > 0).any() else np.nan)
    return row
