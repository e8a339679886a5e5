"""Layered (SSI) networks with prescribed n⁺ and n⁻: ``granet.generate.layered``."""

import numbers

import numpy as np

from .._errors import InputError
from .._validate import rng
from ..network import Contacts
from ..transmissions import Transmission
from ._qmodel import proper_weights

__all__ = ["layered"]

_MAX_ROUNDS = 1000


def _per_transition(value, depth, name, integer):
    v = np.asarray(value, dtype=float)
    if v.ndim == 0:
        v = np.full(depth - 1, float(v))
    if v.shape != (depth - 1,):
        raise InputError(f"{name} must be a scalar or have one value per transition "
                         f"(depth - 1 = {depth - 1}), got shape {v.shape}")
    if not np.all(v >= 1):
        k = int(np.flatnonzero(~(v >= 1))[0])
        raise InputError(f"{name}[{k}] must be >= 1, got {v[k]}")
    if integer and not np.all(v == np.round(v)):
        k = int(np.flatnonzero(v != np.round(v))[0])
        raise InputError(f"{name}[{k}] must be an integer for a regular network, got {v[k]}")
    return v


def _duplicates(src, dst, nb):
    key = src * np.int64(nb) + dst
    order = np.argsort(key, kind="stable")
    dup = np.zeros(key.size, dtype=bool)
    dup[order[1:]] = key[order[1:]] == key[order[:-1]]
    return dup


def _regular_wiring(wa, wb, npl, nmi, g):
    """Random simple bipartite graph: out-degree npl on top, in-degree nmi at the bottom."""
    src = np.repeat(np.arange(wa, dtype=np.int64), npl)
    if npl == wb:  # complete bipartite: the only simple choice
        return src, np.tile(np.arange(wb, dtype=np.int64), wa)
    dst = g.permutation(np.repeat(np.arange(wb, dtype=np.int64), nmi))
    for _ in range(_MAX_ROUNDS):  # configuration model, repaired by random stub swaps
        dup = np.flatnonzero(_duplicates(src, dst, wb))
        if dup.size == 0:
            return src, dst
        for e, f in zip(dup.tolist(), g.integers(0, dst.size, dup.size).tolist()):
            dst[e], dst[f] = dst[f], dst[e]  # a swap keeps every in-degree
    raise InputError(f"could not wire a simple regular layer ({wa} -> {wb}, n+={npl}, n-={nmi}); "
                     "use wider layers")


def _random_wiring(wa, wb, npl, g):
    """Each top element picks floor/ceil(npl) distinct random bottoms; no bottom is left empty."""
    lo = int(np.floor(npl))
    deg = lo + (g.random(wa) < npl - lo)
    deg = np.minimum(deg, wb)
    src = np.repeat(np.arange(wa, dtype=np.int64), deg)
    dst = g.integers(0, wb, src.size)
    for _ in range(_MAX_ROUNDS):
        dup = _duplicates(src, dst, wb)
        indeg = np.bincount(dst, minlength=wb)
        empty = np.flatnonzero(indeg == 0)
        if not dup.any() and empty.size == 0:
            return src, dst
        redo = np.flatnonzero(dup)
        dst[redo] = g.integers(0, wb, redo.size)
        if empty.size:
            # move edges whose bottom has spare in-degree onto the empty bottoms
            spare = np.flatnonzero(indeg[dst] > 1)
            take = g.permutation(spare)[: empty.size]
            dst[take] = empty[: take.size]
    raise InputError(f"could not wire a random layer ({wa} -> {wb}, n+={npl}); use wider layers")


def layered(n_plus, n_minus, width, depth, regular=True, seed=None, w0=None):
    r"""A layered transmission network with prescribed :math:`n^+` and :math:`n^-` per layer.

    Elements of layer ν transmit only to layer ν + 1, with equal fractions
    :math:`1/n^+` (the uniform rule). Layer 0 has ``width`` elements and layer
    ν + 1 has :math:`W_{ν+1} = W_ν\,n^+_ν/n^-_{ν+1}`.

    Parameters
    ----------
    n_plus, n_minus : float or array_like of length depth - 1
        For the transition from layer k to layer k + 1: ``n_plus[k]`` is the
        number of elements of layer k that each element of layer k transmits
        to (:math:`n^+_k`), ``n_minus[k]`` the number each element of layer
        k + 1 receives from (:math:`n^-_{k+1}`).
    width : int
        Number of elements of layer 0.
    depth : int
        Number of layers (>= 1); the last one rests on the floor.
    regular : bool, default True
        True: every element has exactly :math:`n^+` out- and :math:`n^-`
        in-transmissions (integers; :math:`W_ν n^+_ν` must be divisible by
        :math:`n^-_{ν+1}`), wired at random among such graphs without
        repeated edges (configuration model). False: a random wide network,
        each element transmitting to :math:`\lfloor n^+\rfloor` or
        :math:`\lceil n^+\rceil` distinct random elements (mean :math:`n^+`),
        in-degrees random with mean :math:`W_ν n^+/W_{ν+1} \approx n^-` and
        at least 1; :math:`W_{ν+1}` is rounded.
    seed : int or Generator, optional
    w0 : float or array_like, shape (N,), optional
        Proper weights; default 1 per element.

    Returns
    -------
    T : Transmission
        Element *e* of layer ν is grain ``offset[ν] + e`` (layers stored in
        order). ``T.contacts`` holds the undirected transmissions, a neighbour
        map C for :func:`granet.layers`.
    layer : ndarray of int, shape (N,)
        Layer index of every element.

    Examples
    --------
    >>> import numpy as np, granet as gn
    >>> T, layer = gn.generate.layered(2, 1, 4, 3, seed=0)   # widths 4, 8, 16
    >>> np.bincount(layer).tolist(), T.supports[:4].tolist()
    ([4, 8, 16], [2, 2, 2, 2])
    """
    for name, v in (("width", width), ("depth", depth)):
        if not isinstance(v, numbers.Integral) or v < 1:
            raise InputError(f"{name} must be a positive integer, got {v!r}")
    npl = _per_transition(n_plus, depth, "n_plus", regular)
    nmi = _per_transition(n_minus, depth, "n_minus", regular)
    g = rng(seed)
    widths = [int(width)]
    for k in range(depth - 1):
        wa = widths[-1]
        if regular:
            prod = wa * int(npl[k])
            if prod % int(nmi[k]):
                raise InputError(f"layer {k} has {wa} elements: {wa} * n_plus ({int(npl[k])}) is not "
                                 f"divisible by n_minus ({int(nmi[k])}), so layer {k + 1} cannot be regular")
            wb = prod // int(nmi[k])
            if npl[k] > wb or nmi[k] > wa:
                raise InputError(f"transition {k}: n_plus must be <= {wb} and n_minus <= {wa}")
        else:
            wb = max(1, int(round(wa * npl[k] / nmi[k])))
        widths.append(wb)
    offset = np.r_[0, np.cumsum(widths)].astype(np.int64)
    n = int(offset[-1])
    srcs, dsts = [], []
    for k in range(depth - 1):
        wa, wb = widths[k], widths[k + 1]
        if regular:
            s, d = _regular_wiring(wa, wb, int(npl[k]), int(nmi[k]), g)
        else:
            s, d = _random_wiring(wa, wb, npl[k], g)
        srcs.append(s + offset[k])
        dsts.append(d + offset[k + 1])
    src = np.concatenate(srcs) if srcs else np.zeros(0, np.int64)
    dst = np.concatenate(dsts) if dsts else np.zeros(0, np.int64)
    out = np.bincount(src, minlength=n)
    q = 1.0 / out[src]
    layer = np.repeat(np.arange(depth), widths)
    w = proper_weights(w0, n)
    floor = layer == depth - 1
    C = Contacts(n, np.column_stack([src, dst]))
    T = Transmission(n, src, dst, q, w0=w, on_floor=floor, contacts=C, rule="uniform")
    return T, layer
