"""Layers L_α and elements of a packing (paper Section 5, docs/model.md exactly)."""

import warnings

import numpy as np
import pandas as pd

from .._errors import GranetWarning, InputError, LayeringError
from .._sorting import unique
from .._validate import as_index_array, readonly
from ..packing import top_surface
from .._jit import empty
from ._kernel import (build_elements, build_layers, count_into, crossing_count, element_edges,
                      fill_element_edges, layer_steps)

__all__ = ["Layering", "layers", "shells", "load_set"]


def load_set(T, spec=None):
    """The load set S (grains where the external force is applied), as indices.

    Parameters
    ----------
    T : Transmission
    spec : None, array_like of int, bool mask, (lo, hi) tuple or callable
        ``None``: grains exposed at the top surface (:func:`granet.top_surface`),
        or, without a packing, the grains that carry nobody. An integer array
        lists grain indices; a bool array of length N is a mask; a tuple
        ``(lo, hi)`` is a horizontal interval (along the first axis): the
        grains whose top surface lies over it, as for
        :func:`granet.weights.strip_load` (``lo == hi`` is a point load); a callable ``f(packing) -> mask or indices`` is a predicate.
    """
    n = T.n_grains
    pk = T.packing
    if spec is None:
        if pk is not None:
            return top_surface(pk)
        return np.flatnonzero(T.carried == 0)
    if callable(spec):
        if pk is None:
            raise InputError("a load-set predicate needs a transmission with a packing")
        spec = spec(pk)
    if isinstance(spec, tuple) and len(spec) == 2 and np.ndim(spec[0]) == 0:
        if pk is None:
            raise InputError("a horizontal load interval needs a transmission with a packing")
        lo, hi = float(spec[0]), float(spec[1])
        from ..weights import strip_load

        return np.flatnonzero(strip_load(pk, (lo, hi)) > 0)
    a = np.asarray(spec)
    if a.dtype == bool:
        if a.shape != (n,):
            raise InputError(f"a load-set mask must have shape ({n},), got {a.shape}")
        return np.flatnonzero(a)
    idx = unique(as_index_array(a, "load_set", n=n))
    if idx.size == 0:
        raise InputError("the load set is empty")
    return idx


_resolve_load_set = load_set  # layers() takes a parameter of the same name


class Layering:
    r"""Layers :math:`\mathcal{L}_\alpha`, elements and their n⁺/n⁻ (result of :func:`granet.layers`).

    Attributes
    ----------
    layer : ndarray (N,)
        Layer index α of each grain; -1 for grains not reached from S.
    element : ndarray (N,)
        Element id (0 … n_elements-1, in the order the layering reached them,
        so ordered by layer); -1 for unreached grains.
    element_layer : ndarray (n_elements,)
        Layer of each element.
    element_size : ndarray (n_elements,)
        Number of grains in each element.
    n_plus : ndarray (n_elements,)
        :math:`n^+_E`: elements of the layer below to which E transmits.
    n_minus : ndarray (n_elements,)
        :math:`n^-_E`: elements of the layer above from which E receives.
    element_edges : ndarray (k, 2)
        Edges of the element (SSI) network: upper element → lower element.
    load_set : ndarray of int
        The grains S that seed layer 0.
    unreached : ndarray of int
        Grains not C-connected to S (reported, never dropped).
    n_layers, n_elements : int
    """

    def __init__(self, T, layer, element, element_edges, load_set):
        self.transmission = T
        self.layer = readonly(layer)
        self.element = readonly(element)
        n_el = int(element.max()) + 1 if element.size and element.max() >= 0 else 0
        reached = element >= 0
        it = layer.dtype  # int64, or int32 on a compact transmission
        el_layer = np.zeros(n_el, it)
        el_layer[element[reached]] = layer[reached]
        self.element_layer = readonly(el_layer)
        self.element_size = readonly(_count(element[reached], n_el, it))
        self.element_edges = readonly(element_edges)
        self.n_plus = readonly(_count(element_edges[:, 0], n_el, it))
        self.n_minus = readonly(_count(element_edges[:, 1], n_el, it))
        self.load_set = readonly(load_set)
        self.unreached = readonly(np.flatnonzero(layer < 0))
        self.n_elements = n_el
        self.n_layers = int(layer.max()) + 1 if layer.size and layer.max() >= 0 else 0

    def __repr__(self):
        return (f"<Layering layers={self.n_layers} elements={self.n_elements} "
                f"unreached={self.unreached.size}>")

    # -- weights at the element level ---------------------------------------
    def element_weights(self, weights, w0=None):
        r"""Element weights :math:`W_E`: proper weight of E plus what E receives from the layer above.

        Parameters
        ----------
        weights : ndarray (N,) or Propagation
            Grain weights :math:`w`; with a Propagation its ``w0 + load`` is used
            as proper weight.
        w0 : ndarray (N,), optional
            Proper weights (plus loads); default ``T.w0``.
        """
        T = self.transmission
        if hasattr(weights, "weights"):
            w0 = np.asarray(weights.w0) + np.asarray(weights.load)
            T = weights.transmission
            weights = weights.weights
        w = np.asarray(weights, float)
        w0 = np.asarray(T.w0 if w0 is None else w0, float)
        src, dst, q = np.asarray(T.senders), np.asarray(T.supporters), np.asarray(T.fractions)
        lay, el = np.asarray(self.layer), np.asarray(self.element)
        down = (lay[src] >= 0) & (lay[dst] == lay[src] + 1)
        reached = el >= 0
        W = np.bincount(el[reached], weights=w0[reached], minlength=self.n_elements)
        W += np.bincount(el[dst[down]], weights=(w[src] * q)[down], minlength=self.n_elements)
        return W

    def elements(self, weights=None):
        """Per-element DataFrame: ``element``, ``layer``, ``grains`` (size),
        ``n_plus``, ``n_minus``, ``focalisation`` (n⁻/n⁺), and ``weight``
        (:math:`W_E`) when weights are given."""
        df = pd.DataFrame({"element": np.arange(self.n_elements), "layer": self.element_layer,
                           "grains": self.element_size, "n_plus": self.n_plus,
                           "n_minus": self.n_minus})
        with np.errstate(divide="ignore", invalid="ignore"):
            df["focalisation"] = self.n_minus / self.n_plus
        if weights is not None:
            df["weight"] = self.element_weights(weights)
        return df

    def table(self, weights=None, gamma=1.0):
        r"""Per-layer statistics (one row per layer α).

        Columns: ``layer``, ``grains``, ``elements``, ``n_plus_mean``,
        ``n_plus_var``, ``n_minus_mean``, ``n_minus_var`` (over the layer's
        elements, zeros included), ``c`` (paper Eq. 19, :math:`c_\alpha =
        \prod_{\nu=1}^{\alpha} n^+_{\nu-1}/n^-_\nu`), ``sigma`` (Eq. 18,
        :math:`\sigma_\alpha = \prod_{\nu=1}^{\alpha} n^-_\nu (n^+_{\nu-1})^{-\gamma}`),
        and, when ``weights`` are given, ``w0_mean`` (mean element proper
        weight), ``location`` (the recursion's location formula
        :math:`\sum_{\lambda\le\alpha} c_\lambda w^0_\lambda / c_\alpha`),
        ``W_mean``, ``W_std`` (element weights), ``w_mean``, ``w_std`` (grain
        weights).

        ``location`` is not a prediction: with means that include the
        elements with n⁺ = 0 or n⁻ = 0, :math:`c_\alpha` is the element count
        of L_α over that of L_0, and ``location`` equals ``W_mean`` by weight
        conservation whenever no weight has left the layers above α for the
        floor or stayed unsupported (:func:`granet.analysis.conservation_check`).
        The content of the recursion is the scale ``sigma`` and the shape,
        tested by :func:`granet.analysis.scale_recursion`; σ_α grows with
        depth only where :math:`n^-_\alpha > (n^+_{\alpha-1})^\gamma`.
        Degenerate layers (one element, most transmissions inside layers) are
        listed in :attr:`report`.
        """
        L = self.n_layers
        el_l = np.asarray(self.element_layer)
        cnt = np.bincount(el_l, minlength=L).astype(float)

        def mean_var(v):
            m = np.bincount(el_l, weights=v, minlength=L) / cnt
            m2 = np.bincount(el_l, weights=v.astype(float) ** 2, minlength=L) / cnt
            return m, m2 - m**2

        npm, npv = mean_var(self.n_plus.astype(float))
        nmm, nmv = mean_var(self.n_minus.astype(float))
        ratio = np.ones(L)
        scale = np.ones(L)
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio[1:] = npm[:-1] / nmm[1:]
            scale[1:] = nmm[1:] * npm[:-1] ** (-gamma)
        c = np.cumprod(ratio)
        sigma = np.cumprod(scale)
        gl = np.asarray(self.layer)
        df = pd.DataFrame({
            "layer": np.arange(L),
            "grains": np.bincount(gl[gl >= 0], minlength=L),
            "elements": cnt.astype(np.int64),
            "n_plus_mean": npm, "n_plus_var": npv,
            "n_minus_mean": nmm, "n_minus_var": nmv,
            "c": c, "sigma": sigma,
        })
        if weights is not None:
            T = self.transmission
            if hasattr(weights, "weights"):
                w0 = np.asarray(weights.w0) + np.asarray(weights.load)
                w = np.asarray(weights.weights)
            else:
                w0, w = np.asarray(T.w0), np.asarray(weights, float)
            W = self.element_weights(w, w0)
            reached = np.asarray(self.element) >= 0
            w0_el = np.bincount(np.asarray(self.element)[reached], weights=w0[reached],
                                minlength=self.n_elements)
            w0m, _ = mean_var(w0_el)
            with np.errstate(divide="ignore", invalid="ignore"):
                df["w0_mean"] = w0m
                df["location"] = np.cumsum(c * w0m) / c
            Wm, Wv = mean_var(W)
            df["W_mean"], df["W_std"] = Wm, np.sqrt(np.maximum(Wv, 0))
            gc = np.bincount(gl[gl >= 0], minlength=L).astype(float)
            wm = np.bincount(gl[gl >= 0], weights=w[gl >= 0], minlength=L) / gc
            wm2 = np.bincount(gl[gl >= 0], weights=w[gl >= 0] ** 2, minlength=L) / gc
            df["w_mean"], df["w_std"] = wm, np.sqrt(np.maximum(wm2 - wm**2, 0))
        return df

    @property
    def report(self):
        """Where the layer/element reduction degenerates (granet's own checks), as a DataFrame.

        One row per check: ``check``, ``value``, ``layers`` (the layers
        concerned), ``warn`` (True when :func:`granet.layers` raised a
        :class:`~granet.GranetWarning` for it) and ``message``. The checks:

        - ``single_element_layers``: layers that are one element. n⁺, n⁻,
          c_α, σ_α and element curvature say nothing there.
        - ``few_element_layers``: layers with fewer than 3 elements (no
          spread of n⁺/n⁻, no per-layer statistics).
        - ``intra_layer_transmissions``: the fraction of transmissions that
          stay inside a layer. Above one half the closure rule (every grain
          transmitting into L_α joins L_α) has merged most of the packing
          into few thick layers.

        A warning is raised (on layerings of at least 100 reached grains;
        smaller graphs are only listed) when single-element or few-element
        layers number at least 3 and at least 10 % of the layers, or when most
        transmissions stay inside layers. Typical of 3D depositions (2000 spheres: 9 layers, 6
        of them one element, 64 % of transmissions inside layers; a 2D
        deposition of 2000 disks: 45 layers, none below 6 elements, 24 %).
        Alternatives, and what they change:

        - ``gn.layers(K, T)``: the layering on the contacts K instead of the
          navigation map C. Fewer neighbours join a layer, so layers are
          thinner and more numerous (3D example: 13 layers, 2 of one element,
          50 % inside layers); the layers are no longer the paper's.
        - ``gn.shells(C, load_set)``: topological shells (BFS over C, no
          closure): never merge, but a transmission may then go up or skip
          shells, so there are no elements and no n⁺/n⁻.
        - ``gn.transmission(pk, K, orientation="supports")``: orient contacts
          by the recorded supports instead of centre height; it corrects
          reversed contacts but hardly changes the layers of a deposition.

        Examples
        --------
        >>> import numpy as np, granet as gn
        >>> T, layer = gn.generate.layered(2, 2, 8, 3, seed=0)
        >>> lay = gn.layers(T.contacts, T, load_set=np.flatnonzero(layer == 0))
        >>> lay.report[["check", "value", "warn"]].to_numpy().tolist()
        [['single_element_layers', 0.0, False], ['few_element_layers', 0.0, False], ['intra_layer_transmissions', 0.0, False]]
        """
        return _degeneracy(self)

    def grains(self):
        """Per-grain DataFrame: ``grain``, ``id``, ``layer``, ``element``."""
        T = self.transmission
        ids = T.packing.ids if T.packing is not None else np.arange(T.n_grains)
        return pd.DataFrame({"grain": np.arange(T.n_grains), "id": ids,
                             "layer": self.layer, "element": self.element})


_MIN_WARN_GRAINS = 100
_ALTERNATIVES = ("alternatives: gn.layers(K, T) (layers on the contacts K instead of C: thinner, "
                 "more layers), gn.shells(C, seeds) (BFS shells, no closure, no elements), "
                 "rule='measured' in gn.transmission on measured (DEM) forces, orientation='supports' on gn.generate depositions only; see Layering.report")


def _degeneracy(lay):
    """The rows of :attr:`Layering.report`."""
    L = lay.n_layers
    el = np.bincount(np.asarray(lay.element_layer), minlength=L)
    one = np.flatnonzero(el == 1)
    few = np.flatnonzero(el < 3)
    T = lay.transmission
    layer = np.asarray(lay.layer)
    _, _, inside, reached = layer_steps(np.asarray(T.indptr), np.asarray(T.supporters), layer)
    intra = float(inside / reached) if reached else 0.0
    big = max(3.0, 0.1 * L)   # at least 3 layers and 10 % of them
    sized = int(np.sum(layer >= 0)) >= _MIN_WARN_GRAINS  # toy graphs are listed, not warned
    rows = [
        ("single_element_layers", float(one.size), one.tolist(), sized and one.size >= big,
         f"{one.size} of {L} layers are a single element (layers {one.tolist()[:10]}"
         f"{'…' if one.size > 10 else ''}): n⁺, n⁻, c_α, σ_α say nothing there"),
        ("few_element_layers", float(few.size), few.tolist(), sized and few.size >= big,
         f"{few.size} of {L} layers hold fewer than 3 elements"),
        ("intra_layer_transmissions", intra, [], sized and intra > 0.5,
         f"{intra:.0%} of the transmissions stay inside a layer"
         + (": the closure merged most grains into few thick layers" if intra > 0.5 else "")),
    ]
    return pd.DataFrame(rows, columns=["check", "value", "layers", "warn", "message"])


def _warn_degenerate(lay):
    rep = _degeneracy(lay)
    bad = rep[rep.warn]
    if len(bad):
        warnings.warn("degenerate layering: " + "; ".join(bad.message) + ". " + _ALTERNATIVES,
                      GranetWarning, stacklevel=3)


def layers(C, T, load_set=None, check=True):
    r"""Layers :math:`\mathcal{L}_\alpha` and elements of a packing (paper Section 5).

    :math:`\mathcal{L}_0` is the load set S plus, recursively, every
    unclassified grain that transmits weight to a grain already in
    :math:`\mathcal{L}_0`. For α ≥ 1, the unclassified C-neighbours of
    :math:`\mathcal{L}_{\alpha-1}` plus, recursively, every unclassified grain
    transmitting to a grain already in :math:`\mathcal{L}_\alpha`. Elements
    are the connected components of the transmissions inside one layer.

    Parameters
    ----------
    C : GrainGraph
        The neighbour matrix (it must contain the contacts that carry weight).
    T : Transmission
    load_set : optional
        See :func:`granet.layering.load_set`; default the grains exposed at the
        top surface.
    check : bool, default True
        Check the theorem that every transmission stays inside a layer or
        goes to the next one.

    Returns
    -------
    Layering

    Raises
    ------
    LayeringError
        If a transmission skips layers (C does not contain K).

    Warns
    -----
    GranetWarning
        When the reduction degenerates (many single-element or < 3-element
        layers, or most transmissions inside layers; typical in 3D); see
        :attr:`Layering.report` for the checks and the alternatives.

    Examples
    --------
    >>> import granet as gn
    >>> pk = gn.Packing([[0.0, 1.0], [2.0, 1.0], [1.0, 1.0 + 3 ** 0.5]], 1.0)
    >>> K = gn.contacts(pk)
    >>> lay = gn.layers(gn.navigation_map(pk, contacts=K), gn.transmission(pk, K))
    >>> lay.layer.tolist(), lay.n_layers
    ([0, 0, 0], 1)
    """
    n = T.n_grains
    if C.n_grains != n:
        raise InputError(f"C is on {C.n_grains} grains, the transmission on {n}")
    seeds = _resolve_load_set(T, load_set)
    cm = C.matrix
    it = index_dtype(T)
    indptr, dst = np.asarray(T.indptr), np.asarray(T.supporters)
    t_ptr, t_idx = T.receive_csr()
    layer, order = np.full(n, -1, it), empty(n, it)
    done = build_layers(_index(cm.indptr), _index(cm.indices), t_ptr, t_idx,
                        np.asarray(seeds, np.int64), layer, order)
    del t_ptr, t_idx  # a compact transmission's are made for this call only
    classified = order[:done]
    if check:
        _check_theorem(T, layer)
    element = np.full(n, -1, it)
    n_el = build_elements(indptr, dst, layer, classified, empty(n, it), element)
    del order, classified  # the work arrays go before the element network's are made
    lower = empty(crossing_count(indptr, dst, layer), it)
    ptr = np.zeros(n_el + 1, it)
    k = element_edges(indptr, dst, layer, element, n_el, ptr, empty(n_el, it), lower)
    ee = empty((k, 2), it)
    fill_element_edges(ptr, lower, ee)
    del lower, ptr
    lay = Layering(T, layer, element, ee, seeds)
    _warn_degenerate(lay)
    return lay


def _count(values, n, dtype):
    """``np.bincount(values, minlength=n)`` in ``dtype`` (int32 counts of int32 ids)."""
    out = np.zeros(n, dtype)
    count_into(values, out)
    return out


def index_dtype(T):
    """The dtype of the layering's per-grain arrays: the transmission's index dtype (int32
    for a compact transmission, else int64)."""
    return np.int32 if np.asarray(T.supporters).dtype == np.int32 else np.int64


def _index(a):
    """An index array of C's CSR as a kernel reads it: int32 or int64 as stored (no copy)."""
    a = np.asarray(a)
    return a if a.dtype in (np.int32, np.int64) else a.astype(np.int64)


def _check_theorem(T, layer):
    bad, first, _, _ = layer_steps(np.asarray(T.indptr), np.asarray(T.supporters), layer)
    if bad:
        ids = T.packing.ids if T.packing is not None else np.arange(T.n_grains)
        e = int(first)
        j = int(np.searchsorted(np.asarray(T.indptr), e, side="right")) - 1  # the row of edge e
        i = int(T.supporters[e])
        raise LayeringError(
            f"transmission {np.asarray(ids)[j].item()!r} -> {np.asarray(ids)[i].item()!r} goes from layer {layer[j]} to layer "
            f"{layer[i]} ({bad} such edges): every transmission must stay in its layer "
            "or go to the next one, so the neighbour map C must contain the contacts K"
        )


def shells(C, seeds):
    """Topological shells: BFS distance over C from a seed set (Aste's shells).

    Parameters
    ----------
    C : GrainGraph
    seeds : array_like of int
        Grain indices of shell 0.

    Returns
    -------
    ndarray of int (N,)
        Shell index of every grain; -1 where C does not connect it to the seeds.

    Examples
    --------
    >>> import granet as gn, numpy as np
    >>> C = gn.Neighbours(4, [[0, 1], [1, 2], [2, 3]])
    >>> gn.shells(C, [0]).tolist()
    [0, 1, 2, 3]
    """
    s = unique(as_index_array(seeds, "seeds", n=C.n_grains))
    if s.size == 0:
        raise InputError("shells need at least one seed grain")
    from scipy.sparse.csgraph import dijkstra

    d = dijkstra(C.matrix, directed=False, indices=s, unweighted=True, min_only=True)
    out = np.full(C.n_grains, -1, np.int64)
    ok = np.isfinite(d)
    out[ok] = d[ok].astype(np.int64)
    return out
