r"""Focalisation of the force on the element network.

Provenance: n⁺_E, n⁻_E and the criterion n⁻ > n⁺ (focalisation, force
chains) vs n⁻ < n⁺ (defocalisation, arches) are the paper's (Sections 7 and
9; c_α is its Eq. 19); the per-element classes, dominant-parent chains and
their products ``c_chain`` are granet's own. The recursion's scale and
location are tested in :mod:`granet.analysis._recursion`.

An element E with :math:`n^-_E > n^+_E` receives from more elements than it
transmits to: it *focalises* the force (force chains); with :math:`n^-_E <
n^+_E` it *defocalises* (uncharged regions under arches). Along a chain of
elements :math:`E_0 \to E_1 \to \dots` the path product
:math:`c = \prod_\nu n^+_{E_{\nu-1}} / n^-_{E_\nu}` is the element-level
analogue of the paper's :math:`c_\alpha` (Eq. 19).
"""

import numpy as np
import pandas as pd

from .._errors import InputError

__all__ = ["element_flows", "focalisation", "focalisation_table"]

_KINDS = np.array(["top", "bottom", "isolated", "focalising", "defocalising", "neutral"])


def _weights_of(lay, weights):
    """(w, w0 + load, forces per T edge) from a Propagation or a weight array."""
    T = lay.transmission
    if hasattr(weights, "weights"):
        T = weights.transmission
        return (np.asarray(weights.weights, float), np.asarray(weights.w0) + np.asarray(weights.load),
                np.asarray(weights.forces, float), T)
    w = np.asarray(weights, float)
    if w.shape != (T.n_grains,):
        raise InputError(f"weights must have shape ({T.n_grains},), got {w.shape}")
    return w, np.asarray(T.w0, float), w[np.asarray(T.senders)] * np.asarray(T.fractions), T


def element_flows(lay, weights):
    """Weight transmitted along every edge of the element (SSI) network.

    Provenance: the paper's element network (Section 6, Eq. 14); granet's own table.

    Parameters
    ----------
    lay : Layering
    weights : Propagation or ndarray (N,)

    Returns
    -------
    DataFrame, one row per element edge (aligned with ``lay.element_edges``)
        ``upper``, ``lower`` (element ids, layer α → α + 1), ``force`` (sum of
        :math:`w_j Q_{j,i}` over grain edges from ``upper`` to ``lower``),
        ``share`` (fraction of the upper element's outgoing flow).
    """
    w, w0, f, T = _weights_of(lay, weights)
    src, dst = np.asarray(T.senders), np.asarray(T.supporters)
    el, layer = np.asarray(lay.element), np.asarray(lay.layer)
    down = (layer[src] >= 0) & (layer[dst] == layer[src] + 1)
    ee = np.asarray(lay.element_edges, np.int64).reshape(-1, 2)
    m = max(lay.n_elements, 1)
    key_e = ee[:, 0] * m + ee[:, 1]
    key_g = el[src[down]] * m + el[dst[down]]
    pos = np.searchsorted(key_e, key_g)  # element_edges are sorted by key
    flow = np.bincount(pos, weights=f[down], minlength=ee.shape[0]) if ee.size else np.zeros(0)
    out = np.bincount(ee[:, 0], weights=flow, minlength=lay.n_elements) if ee.size else np.zeros(0)
    with np.errstate(invalid="ignore", divide="ignore"):
        share = flow / out[ee[:, 0]] if ee.size else flow
    return pd.DataFrame({"upper": ee[:, 0], "lower": ee[:, 1], "force": flow, "share": share})


def focalisation(lay, weights=None):
    r"""Per-element focalisation :math:`n^-_E / n^+_E`, its class and chain products.

    Provenance: n⁺_E, n⁻_E and the focalisation criterion are the paper's (Sections 7 and 9);
    the classes and dominant-parent chains are granet's own.

    Parameters
    ----------
    lay : Layering
    weights : Propagation or ndarray (N,), optional
        With weights, each element's *dominant parent* (the element above
        sending it the largest weight) defines a chain through it, and
        ``c_chain`` is the product :math:`\prod n^+_{\rm parent} / n^-_{\rm child}`
        along that chain from its top.

    Returns
    -------
    DataFrame, one row per element
        ``element``, ``layer``, ``grains``, ``n_plus``, ``n_minus``, ``ratio``
        (n⁻/n⁺; NaN when n⁺ = 0), ``log_ratio``, ``kind``: ``"focalising"``
        (n⁻ > n⁺), ``"defocalising"`` (n⁻ < n⁺), ``"neutral"``, ``"top"``
        (n⁻ = 0: receives from no element), ``"bottom"`` (n⁺ = 0: transmits to
        no element, e.g. to the floor), ``"isolated"`` (both 0). With weights
        also ``weight`` (:math:`W_E`), ``parent`` (dominant parent, -1 if
        none), ``chain_depth`` (elements above along the dominant chain) and
        ``c_chain``.

    Examples
    --------
    >>> import granet as gn
    >>> T = gn.Transmission.from_arrays(4, [0, 1, 2], [2, 2, 3], [1.0, 1.0, 1.0])
    >>> C = gn.Neighbours(4, [[0, 1], [0, 2], [1, 2], [2, 3]])
    >>> lay = gn.layers(C, T, load_set=[0, 1])
    >>> focalisation(lay)[["layer", "n_plus", "n_minus", "kind"]].to_numpy().tolist()
    [[0, 1, 0, 'top'], [0, 1, 0, 'top'], [1, 1, 2, 'focalising'], [2, 0, 1, 'bottom']]
    """
    npl = np.asarray(lay.n_plus, np.int64)
    nmi = np.asarray(lay.n_minus, np.int64)
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = np.where(npl > 0, nmi / np.maximum(npl, 1), np.nan)
        logr = np.where((npl > 0) & (nmi > 0), np.log(nmi / np.maximum(npl, 1)), np.nan)
    kind = np.select([(npl == 0) & (nmi == 0), nmi == 0, npl == 0, nmi > npl, nmi < npl],
                     [2, 0, 1, 3, 4], 5)
    df = pd.DataFrame({"element": np.arange(lay.n_elements), "layer": lay.element_layer,
                       "grains": lay.element_size, "n_plus": npl, "n_minus": nmi,
                       "ratio": ratio, "log_ratio": logr, "kind": _KINDS[kind]})
    if weights is None:
        return df
    df["weight"] = lay.element_weights(weights)
    fl = element_flows(lay, weights)
    ne = lay.n_elements
    parent = np.full(ne, -1, np.int64)
    if len(fl):
        o = np.lexsort((-fl.force.to_numpy(), fl.lower.to_numpy()))
        low = fl.lower.to_numpy()[o]
        first = np.r_[True, low[1:] != low[:-1]]
        parent[low[first]] = fl.upper.to_numpy()[o][first]
    # products along the dominant chains, layer by layer (parents are one layer up)
    c = np.ones(ne)
    depth = np.zeros(ne, np.int64)
    el_layer = np.asarray(lay.element_layer)
    has = parent >= 0
    for a in range(1, lay.n_layers):
        sel = np.flatnonzero(has & (el_layer == a))
        p = parent[sel]
        c[sel] = c[p] * npl[p] / nmi[sel]
        depth[sel] = depth[p] + 1
    df["parent"], df["chain_depth"], df["c_chain"] = parent, depth, c
    return df


def focalisation_table(lay):
    r"""Per-layer focalisation summary.

    Provenance: the layer ratio n⁻_α/n⁺_(α-1) and c_α are the paper's (Section 9, Eq. 19); the
    per-layer fractions are granet's own.

    Returns
    -------
    DataFrame, one row per layer α
        ``layer``, ``elements``, ``focalising``, ``defocalising``, ``neutral``
        (fractions among elements with n⁺ > 0 and n⁻ > 0), ``mean_log_ratio``,
        ``layer_ratio`` (:math:`\bar n^-_\alpha / \bar n^+_{\alpha-1}`, the
        paper's criterion: > 1 focalising) and ``c`` (:math:`c_\alpha`).
    """
    f = focalisation(lay)
    t = lay.table()
    inner = f[f.kind.isin(["focalising", "defocalising", "neutral"])]
    g = inner.groupby("layer")
    out = pd.DataFrame({"layer": t.layer, "elements": t.elements})
    for k in ("focalising", "defocalising", "neutral"):
        out[k] = out.layer.map(g.kind.apply(lambda s, k=k: float((s == k).mean()))).astype(float)
    out["mean_log_ratio"] = out.layer.map(g.log_ratio.mean()).astype(float)
    with np.errstate(invalid="ignore", divide="ignore"):
        lr = np.r_[np.nan, t.n_minus_mean.to_numpy()[1:] / t.n_plus_mean.to_numpy()[:-1]]
    out["layer_ratio"] = lr
    out["c"] = t.c
    return out
