r"""Slab-streamed propagation: one huge packing cut into slabs, the weights streamed through them.

A transmission Q is a DAG (or a DAG of strongly connected sets): once the grains are cut
into slabs such that every edge goes from a slab to the same slab or a later one, the
weights solve slab by slab. Slab *k* needs only its own edges (those whose sender lies
in it) and the *inflow* :math:`\sum_j w_j Q_{j,i}` over the edges from earlier slabs
into its grains; it adds the inflow to its proper weights, sweeps its sub-DAG (granet's
own compiled sweep, :func:`granet.propagate` on the slab's sub-transmission) and emits
its outflow to the later slabs. On Dask each slab's edges are scattered once to a
worker; only the inflows travel between tasks. See docs/scale.md.

The decomposition is granet's own (block forward substitution of the triangular system
:math:`(I - Q^T) w = w^0` by blocks of grains in topological order).
"""

import warnings

import numpy as np

from .._errors import InputError
from .._validate import grain_name, number, per_grain
from ..transmissions import Transmission
from ..weights import Propagation, propagate
from ..weights._propagate import _check_conservation, _warn_unsupported

__all__ = ["Slabs", "propagate_slabs", "slab_labels"]


def slab_labels(T, slabs, by="level"):
    """The slab of every grain: ``slabs`` slabs of about equal grain counts.

    Parameters
    ----------
    T : Transmission
    slabs : int
        Number of slabs (>= 1); slabs may be empty when there are fewer levels or heights.
    by : {"level", "height"}
        ``"level"``: ranges of topological level (``T.levels``), valid for every
        orientation. ``"height"``: ranges of height along the packing's ``down``, top
        first, valid when every edge goes to a grain at the same height or lower (the
        orientation ``"height"``); it needs no topological sort of the whole packing.

    Returns
    -------
    ndarray of int, shape (N,)
        Slab numbers ``0 … slabs-1``, processed in increasing order.

    Examples
    --------
    >>> import granet as gn
    >>> from granet.ensembles import slab_labels
    >>> T = gn.Transmission.from_arrays(4, [0, 1, 2], [1, 2, 3], [1.0, 1.0, 1.0])
    >>> slab_labels(T, 2).tolist()
    [0, 0, 1, 1]
    """
    k = number(slabs, "slabs", lo=1, integer=True)
    n = T.n_grains
    if by == "level":
        key = np.asarray(T.levels, np.float64)
    elif by == "height":
        if T.packing is None:
            raise InputError('by="height" needs a transmission with a packing (use by="level")')
        key = -np.asarray(T.packing.height, np.float64)  # top first
    else:
        raise InputError(f'by must be "level" or "height", got {by!r}')
    if n == 0:
        return np.zeros(0, np.int64)
    # cuts at grain-count quantiles of the key; grains with equal keys share a slab
    srt = np.sort(key)
    cuts = srt[np.minimum((np.arange(1, k) * n) // k, n - 1)]
    return np.searchsorted(cuts, key, side="right").astype(np.int64)


class _Slab:
    """One slab: its sub-transmission (edges inside it, cross edges as a floor share) and
    its outflow edges to later slabs, grouped by receiving slab and target grain."""

    def __init__(self, n, src, dst, q, share, on_floor, cycles, out):
        self.n = n
        # the weight leaving over cross edges counts as this slab's "floor": the sub-rows then
        # sum to 1 - floor_share as granet's Transmission expects (and no grain is a false sink)
        self.T = Transmission.from_arrays(n, src, dst, q, on_floor=on_floor,
                                          floor_share=np.minimum(share, 1.0), cycles=cycles)
        self.out = out  # {slab m: (local senders, fractions, target group, targets in m)}

    def run(self, b, inflows):
        """The slab's weights for applied weights ``b`` plus the inflows ``(targets, values)``,
        and its outflows ``{m: (targets, values)}``."""
        b = np.array(b, np.float64)
        for idx, val in inflows:
            b += np.bincount(idx, val, minlength=self.n)
        with warnings.catch_warnings():  # conservation and sinks are checked on the whole
            warnings.simplefilter("ignore")
            w = np.asarray(propagate(self.T, w0=b, check=False).weights)
        out = {m: (t, np.bincount(g, w[s] * q, minlength=t.size)) for m, (s, q, g, t) in self.out.items()}
        return w, out


def _cut(T, lab, k):
    """The ``k`` slabs of ``T`` for the labels ``lab``: ``(grains per slab, slab data)``."""
    n = T.n_grains
    src, dst, q = np.asarray(T.senders), np.asarray(T.supporters), np.asarray(T.fractions)
    ls, ld = lab[src], lab[dst]
    up = np.flatnonzero(ld < ls)
    if up.size:
        e = int(up[0])
        raise InputError(f"edge {grain_name(T.packing, src[e])} -> {grain_name(T.packing, dst[e])} "
                         f"goes from slab {ls[e]} up to slab {ld[e]}: slabs must follow the "
                         'orientation (cut by="level", always valid)')
    order = np.argsort(lab, kind="stable")
    start = np.searchsorted(lab[order], np.arange(k + 1))
    grains = [order[start[s]:start[s + 1]] for s in range(k)]
    loc = np.empty(n, np.int64)
    for g in grains:
        loc[g] = np.arange(g.size)
    eorder = np.argsort(ls, kind="stable")  # edges by sender's slab (sender order kept inside)
    estart = np.searchsorted(ls[eorder], np.arange(k + 1))
    share = np.asarray(T.floor_share, np.float64)
    floor = np.asarray(T.on_floor)
    parts = []
    for s in range(k):
        e = eorder[estart[s]:estart[s + 1]]
        inside = ld[e] == s
        ei, ec = e[inside], e[~inside]
        g = grains[s]
        leave = np.bincount(loc[src[ec]], q[ec], minlength=g.size)
        out = {}
        if ec.size:
            eo = ec[np.argsort(ld[ec], kind="stable")]
            mstart = np.searchsorted(ld[eo], np.arange(k + 1))
            for m in range(s + 1, k):
                em = eo[mstart[m]:mstart[m + 1]]
                if em.size:
                    t, grp = np.unique(loc[dst[em]], return_inverse=True)
                    out[m] = (loc[src[em]], q[em], grp.ravel(), t)
        parts.append(dict(n=g.size, src=loc[src[ei]], dst=loc[dst[ei]], q=q[ei], share=share[g] + leave,
                          on_floor=floor[g], cycles=T.cycles, out=out))
    return grains, parts


def _build(part):
    slab = _Slab(**part)
    slab.run(np.zeros(slab.n), ())  # the sub-transmission's order and sweep plan made once, here
    return slab


def _run(slab, b, *inflows):
    return slab.run(b, inflows)


def _pick(res, m):
    return res[1][m]


def _weights(res):
    return res[0]


class Slabs:
    """A transmission cut into slabs, each slab's edges held by a Dask worker (or here).

    Parameters
    ----------
    T : Transmission
        Fixed fractions (a non-linear rule needs the weights of a whole row at once: not
        streamed); a DAG or ``cycles="condense"`` (a strongly connected set lies in one
        topological level, hence in one slab with ``by="level"``).
    slabs : int or array_like of int, shape (N,)
        Number of slabs (cut by :func:`slab_labels`), or every grain's slab number
        ``0 … K-1``; every edge must go from a slab to the same or a later one.
    by : {"level", "height"}
        How an int ``slabs`` is cut (see :func:`slab_labels`).
    client : dask.distributed.Client, optional
        Slab *k* lives on worker ``k mod W`` (scattered once, built there); None: every
        slab in this process (the same arithmetic, no Dask).

    Attributes
    ----------
    labels : ndarray (N,)
        The slab of each grain.
    grains : list of ndarray
        The grains of each slab (ascending).
    boundary : ndarray (K, K)
        Number of distinct grains of slab *m* that receive weight from slab *k*
        (``boundary[k, m]``): the length of the inflow passed from task *k* to task *m*.

    Examples
    --------
    >>> import granet as gn
    >>> from granet.ensembles import Slabs
    >>> T = gn.Transmission.from_arrays(4, [0, 1, 2], [1, 2, 3], [1.0, 1.0, 1.0])
    >>> S = Slabs(T, 2)
    >>> S.propagate().weights.tolist()
    [1.0, 2.0, 3.0, 4.0]
    >>> S.boundary.tolist()
    [[0, 1], [0, 0]]
    """

    def __init__(self, T, slabs=4, by="level", client=None):
        if not isinstance(T, Transmission):
            raise InputError(f"T must be a Transmission, got {type(T).__name__}")
        if T.nonlinear:
            raise InputError("a non-linear rule is not streamed through slabs (its fractions need the "
                             "sender's final weight); propagate it with gn.propagate")
        if client is not None and not (hasattr(client, "submit") and hasattr(client, "scatter")):
            raise InputError(f"client must be a dask.distributed.Client or None, got {type(client).__name__}")
        n = T.n_grains
        if np.ndim(slabs) == 0:
            lab = slab_labels(T, slabs, by)
            k = int(slabs)
        else:
            lab = np.asarray(slabs)
            if lab.shape != (n,) or lab.dtype.kind not in "iu":
                raise InputError(f"slabs must be an int or one integer slab number per grain ({n}), "
                                 f"got shape {lab.shape} dtype {lab.dtype}")
            lab = lab.astype(np.int64)
            if n and lab.min() < 0:
                g = int(np.argmin(lab))
                raise InputError(f"slab of {grain_name(T.packing, g)} must be >= 0, got {lab[g]}")
            k = int(lab.max()) + 1 if n else 1
        self.T, self.labels, self.n_slabs, self.client = T, lab, k, client
        self.grains, parts = _cut(T, lab, k)
        self.boundary = np.zeros((k, k), np.int64)
        for s, p in enumerate(parts):
            for m, o in p["out"].items():
                self.boundary[s, m] = o[3].size
        if client is None:
            self._slabs = [_build(p) for p in parts]
            self._workers = None
        else:
            ws = sorted(client.scheduler_info()["workers"])
            self._workers = [[ws[s % len(ws)]] for s in range(k)]
            # (a list: a dict is scattered value by value under its keys; hash=False: equal
            # slabs, e.g. empty ones, would share one key and be released together)
            data = [client.scatter([p], workers=w, hash=False)[0] for p, w in zip(parts, self._workers)]
            self._slabs = [client.submit(_build, d, workers=w, pure=False) for d, w in zip(data, self._workers)]
            client.gather(self._slabs)  # built (and their kernels warmed) before any timing

    def propagate(self, w0=None, load=None, check=True):
        """The weights, as :func:`granet.propagate` gives them, streamed slab by slab.

        Parameters
        ----------
        w0, load : array_like, shape (N,), optional
            As for :func:`granet.propagate` (default ``T.w0``, no load).
        check : bool, default True
            Check conservation: floor + unsupported = Σ w0 + Σ load (relative 1e-9).

        Returns
        -------
        Propagation
            Over the whole ``T`` (``method="slabs"``): ``.weights``, ``.floor``,
            ``.unsupported``, ``.forces`` as from :func:`granet.propagate`.
        """
        T = self.T
        n = T.n_grains
        base = T.w0 if w0 is None else per_grain(w0, "w0", n)
        load = None if load is None else per_grain(load, "load", n)
        for what, v in (("w0", base), ("load", load)):
            if T.packing is not None and v is not None and np.any(v < 0):
                g = int(np.flatnonzero(v < 0)[0])
                raise InputError(f"{what} of {grain_name(T.packing, g)} must be >= 0, got {v[g]}")
        b = np.asarray(base if load is None else base + load)
        inflow = [[] for _ in range(self.n_slabs)]
        results = []
        c = self.client
        for s, slab in enumerate(self._slabs):
            bs = b[self.grains[s]]
            if c is None:
                res = slab.run(bs, inflow[s])
                out = {m: res[1][m] for m in res[1]}
            else:
                w = self._workers[s]
                res = c.submit(_run, slab, bs, *inflow[s], workers=w, pure=False)
                out = {m: c.submit(_pick, res, m, workers=w, pure=False)
                       for m in np.flatnonzero(self.boundary[s])}
            for m, v in out.items():
                inflow[int(m)].append(v)
            results.append(res)
        if c is not None:
            ws = c.gather([c.submit(_weights, r, workers=w, pure=False)
                           for r, w in zip(results, self._workers)])
        else:
            ws = [r[0] for r in results]
        w = np.empty(n)
        for g, ww in zip(self.grains, ws):
            w[g] = ww
        share = np.asarray(T.floor_share)
        floor_idx = np.flatnonzero(share > 0)
        sinks = np.flatnonzero(~np.asarray(T.on_floor) & (np.asarray(T.supports) == 0) & (share == 0))
        res = Propagation(weights=w, w0=base, load=load, floor_grains=floor_idx, sink_grains=sinks,
                          transmission=T, method="slabs", floor_share=share[floor_idx])
        if check:
            _check_conservation(res)
        _warn_unsupported(res, T)
        return res


def propagate_slabs(T, slabs=4, w0=None, load=None, by="level", client=None, check=True):
    r"""The weights :math:`w = (I - Q^T)^{-1}(w^0 + \text{load})` streamed through slabs.

    The grains are cut into ``slabs`` slabs in topological order (:func:`slab_labels`);
    slab *k* holds only the edges whose sender lies in it, receives the inflow over the
    edges from earlier slabs, sweeps its own sub-DAG and passes its outflow on. The
    weights equal :func:`granet.propagate`'s up to the summation order (relative 1e-12
    in the tests). For many right-hand sides on the same cut, build :class:`Slabs` once
    and call its ``propagate``.

    Parameters
    ----------
    T : Transmission
    slabs : int or array_like of int, default 4
        See :class:`Slabs`.
    w0, load : array_like, shape (N,), optional
        As for :func:`granet.propagate`.
    by : {"level", "height"}
    client : dask.distributed.Client, optional
        Each slab on a worker; None: in this process.
    check : bool, default True

    Returns
    -------
    Propagation
        ``method="slabs"``.

    Examples
    --------
    >>> import granet as gn
    >>> from granet.ensembles import propagate_slabs
    >>> T = gn.Transmission.from_arrays(3, [0, 0, 1], [1, 2, 2], [0.5, 0.5, 1.0])
    >>> res = propagate_slabs(T, slabs=3)
    >>> res.weights.tolist(), float(res.floor.sum())
    ([1.0, 1.5, 3.0], 3.0)
    """
    return Slabs(T, slabs, by=by, client=client).propagate(w0=w0, load=load, check=check)
