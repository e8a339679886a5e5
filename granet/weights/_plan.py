"""Propagation plans of a transmission (private).

Linear rules: the senders' rows are put once into topological order (the
plan keeps that CSR), so that one compiled sweep reads them sequentially,
pushing each grain's final weight to its supporters,
:math:`w_i = w^0_i + \\sum_j Q_{j,i} w_j`, O(N + E). With scattered ids the
grains are relabelled too (supporters as ranks: ``w0`` is gathered and ``w``
scattered once); ids that follow the geometry stay the targets (their weights
are near each other in memory anyway, and the gather and scatter would cost
more than they save). With strongly connected sets (``cycles="condense"``)
the sweep goes over the condensation: a set of m > 1 grains is one dense
m×m solve of :math:`(I - Q_{CC}^T) w_C = w^0_C + \\text{inflow}_C` before its
outgoing edges push on. (The CSR of Qᵀ, rows = supporters, which layering
walks, is the transmission's own: ``Transmission.receive_csr``.)

When does which sweep run: with scattered ids (users' files) the
transmission's topological sort has already done the first sweep with its
own ``w0`` (:func:`granet.transmissions._csr.kahn_rows`), which a first
:func:`granet.propagate` without ``w0`` or ``load`` returns; any other sweep
relabels first (once, prefetching). With ids that follow the geometry the
first sweep pushes over the transmission's own CSR and the second relabels.
All of them make the same additions in the same order: the weights agree
bit for bit.

Non-linear rules: grains are grouped by topological level; one level is one
slice whose senders' weights are final once the lower levels are done, so
the user's vectorised rule is called once per level (level-synchronous).
"""

from .. import _jit as nb
import numpy as np

from .._jit import empty
from .._prefetch import prefetch
from .._sorting import group_by_key as _group

__all__ = ["Plan", "LevelPlan", "plan_for", "level_plan_for"]

#: Places ahead in the topological order at which :func:`relabel` prefetches, on scattered
#: ids, the row pointers, the rows and the supporters' ranks of a grain.
_AHEAD_PTR, _AHEAD_ROW, _AHEAD = 24, 12, 6


def relabel(order, indptr, dst, q, scattered=False, ranks=True):
    """The CSR of the sender rows in topological order: ``(ptr, rd, rq)``, row ``p``
    holding the edges of grain ``order[p]`` in their order, supporters as ranks (their
    places in ``order``), or with ``ranks=False`` as grain ids. With ``scattered`` ids
    the rows and ranks of grains a few places ahead in the order are prefetched. The
    arrays are allocated here (see :func:`granet._jit.empty`)."""
    n, m = order.size, dst.size
    out = (empty(n if ranks else 0, np.int64), empty(n + 1, np.int64), empty(m, np.int64),
           empty(m, np.float64))
    _relabel(order, indptr, dst, q, scattered, ranks, *out)
    return out[1:]


@nb.njit(cache=True)
def _relabel(order, indptr, dst, q, scattered, ranks, rank, ptr, rd, rq):
    """:func:`relabel` into the given arrays (``rank`` a work array, empty without ``ranks``)."""
    n = order.size
    if ranks:
        for p in range(n):
            rank[order[p]] = p
    ptr[0] = 0
    a = 0
    for p in range(n):
        if scattered and p + _AHEAD_ROW < n:
            if p + _AHEAD_PTR < n:
                prefetch(indptr, order[p + _AHEAD_PTR])
            e2 = indptr[order[p + _AHEAD_ROW]]
            prefetch(dst, e2)
            prefetch(q, e2)
            if ranks and p + _AHEAD < n:
                j3 = order[p + _AHEAD]
                for e in range(indptr[j3], indptr[j3 + 1]):
                    prefetch(rank, dst[e])
        j = order[p]
        for e in range(indptr[j], indptr[j + 1]):
            rd[a] = rank[dst[e]] if ranks else dst[e]
            rq[a] = q[e]
            a += 1
        ptr[p + 1] = a


def sweep_ranked(order, ptr, rd, rq, b, out=None):
    """w = b + Qᵀ w on the relabelled CSR (grains in topological order), into ``out`` if
    given (a new array; it may be ``b``: b is read before out is written)."""
    n = order.size
    return _ranked(order, ptr, rd, rq, b, empty(n), empty(n) if out is None else out)


@nb.njit(cache=True)
def _ranked(order, ptr, rd, rq, b, w, out):
    """:func:`sweep_ranked` with its work array ``w`` and result ``out`` given (the weights
    are scattered to ``out`` in a pass of their own: random stores inside the sweep cost
    more, measured)."""
    n = order.size
    for p in range(n):
        w[p] = b[order[p]]
    for p in range(n):
        wp = w[p]
        for e in range(ptr[p], ptr[p + 1]):
            w[rd[e]] += rq[e] * wp
    for p in range(n):
        out[order[p]] = w[p]
    return out


@nb.njit(cache=True, interpret=0)  # always compiled: numba's and numpy's LAPACK may differ
def sweep_blocks(order, ptr, rd, rq, start, b):
    """w = b + Qᵀ w over the condensation: sets ``start[c]:start[c+1]`` (in ranks) in
    topological order; a set of m > 1 grains is solved as one dense block."""
    n = order.size
    w = np.empty(n)
    for p in range(n):
        w[p] = b[order[p]]
    for c in range(start.size - 1):
        a, z = start[c], start[c + 1]
        m = z - a
        if m > 1:
            A = np.eye(m)
            for p in range(a, z):
                for e in range(ptr[p], ptr[p + 1]):
                    i = rd[e]
                    if i < z:  # inside the set (edges never go to earlier sets)
                        A[i - a, p - a] -= rq[e]
            w[a:z] = np.linalg.solve(A, w[a:z].copy())
        for p in range(a, z):
            wp = w[p]
            for e in range(ptr[p], ptr[p + 1]):
                i = rd[e]
                if i >= z:
                    w[i] += rq[e] * wp
    out = np.empty(n)
    for p in range(n):
        out[order[p]] = w[p]
    return out


def sweep_push(order, indptr, dst, q, b, in_order=False, work=None, scattered=False):
    """w = b + Qᵀ w by one pass in topological order (push formulation, CSR by sender).

    When grain j is reached, every grain that passes weight to it has already
    pushed, so w_j is final and is pushed on to j's supporters. ``in_order``: the
    rows are already in topological order (:func:`relabel` with ``ranks=False``),
    row ``p`` that of grain ``order[p]``, and are read sequentially. ``work``: a
    new array holding b's values, swept in place (else b is copied). ``scattered``: rows read
    in topological order of scattered ids (a compact transmission's repeated sweeps): the
    row pointers, rows and weights of grains a few places ahead are prefetched (the same
    additions in the same order).
    """
    if work is None:
        work = empty(b.size)
        work[:] = b
    if scattered and not in_order:
        return _push_ahead(order, indptr, dst, q, work)
    return _push(order, indptr, dst, q, in_order, work)


@nb.njit(cache=True)
def _push_ahead(order, indptr, dst, q, w):
    """:func:`_push` over the rows of grains ``order[p]``, prefetching as :func:`_relabel` does."""
    n = order.size
    for p in range(n):
        if p + _AHEAD_ROW < n:
            if p + _AHEAD_PTR < n:
                prefetch(indptr, order[p + _AHEAD_PTR])
            e2 = indptr[order[p + _AHEAD_ROW]]
            prefetch(dst, e2)
            prefetch(q, e2)
            prefetch(w, order[p + _AHEAD_ROW])
            if p + _AHEAD < n:
                j3 = order[p + _AHEAD]
                for e in range(indptr[j3], indptr[j3 + 1]):
                    prefetch(w, dst[e])
        j = order[p]
        wj = w[j]
        for e in range(indptr[j], indptr[j + 1]):
            w[dst[e]] += q[e] * wj
    return w


@nb.njit(cache=True)
def _push(order, indptr, dst, q, in_order, w):
    """:func:`sweep_push` in place on ``w`` (holding b)."""
    for p in range(order.size):
        j = order[p]
        r = p if in_order else j
        wj = w[j]
        for e in range(indptr[r], indptr[r + 1]):
            w[dst[e]] += q[e] * wj
    return w


class Plan:
    """The topological order, the transmission's own CSR (by sender) and the floor
    and sink grains, for linear sweeps."""

    def __init__(self, T):
        # int64, or int32 for a compact transmission (read as they are: no copies)
        self.order = np.asarray(T.topological_order)
        self.indptr = np.asarray(T.indptr)
        self.dst = np.asarray(T.supporters)
        self.q = T.fractions  # float64 or float32 (None for a non-linear rule, whose plan never sweeps)
        # compact: one copy of the edges, every sweep over the transmission's own rows
        self.one_copy = bool(getattr(T, "compact", False))
        s = np.asarray(T.supports)
        fl = np.asarray(T.on_floor)
        share = np.asarray(T.floor_share)
        self.floor_idx = np.flatnonzero(share > 0)
        self.floor_share = share[self.floor_idx]
        self.sink_idx = np.flatnonzero(~fl & (s == 0) & (share == 0))
        self._ranked = None
        self._swept = False
        # ids in (or against) topological order: consecutive grains of the order are near
        # in memory, and the plain push sweep is as sequential as a relabelled one
        n = self.order.size
        at = np.linspace(0, n - 2, min(n - 1, 4096)).astype(np.int64) if n > 1 else None
        self.local = n < 2 or float(np.median(np.abs(self.order[at + 1] - self.order[at]))) <= 8.0
        # scattered ids: the transmission's topological sort did the first sweep with its own
        # w0 (the same additions in the same order as every sweep here); taken over here
        first = getattr(T, "_first", None)
        self._first = None if self.local or self.q is None else first
        T._first = None
        start = getattr(T, "_set_start", None)
        # sets of more than one grain, if any (a DAG condensed has only singletons)
        self.blocks = None if start is None or start.size - 1 == T.n_grains else np.asarray(start)

    def sweep(self, b, work=None):
        """w = b + Qᵀ w. ``work``: a new array holding b's values that the sweep may
        overwrite (returned as the weights; saves a copy), or None."""
        first, self._first = self._first, None
        if first is not None and b is first[0] and self.blocks is None:
            self._swept = True
            return first[1]  # b is the transmission's own (read-only) w0: its weights
        b = np.ascontiguousarray(b)  # float64 (propagate builds it)
        if self._ranked is None and self.blocks is None and (self.one_copy or not self._swept and self.local):
            # the transmission's own CSR: putting the rows in order costs as much as it saves
            # once and pays from the second sweep on (repeated loads, ensembles), also for ids
            # that follow the geometry (generated packings): Kahn's order interleaves their
            # rows level by level, so rows in that order are read more sequentially
            self._swept = True
            return sweep_push(self.order, self.indptr, self.dst, self.q, b, work=work,
                              scattered=not self.local)
        if self._ranked is None:
            # scattered ids: the push sweep would jump through memory as much as relabelling
            # (which prefetches) does, and the relabelled CSR then serves every later sweep.
            # Ids that follow the geometry keep them as targets (the weights by id are near
            # each other anyway, and no gather or scatter through the order is needed)
            ranks = not self.local or self.blocks is not None
            self._ranked = relabel(self.order, self.indptr, self.dst, self.q, not self.local, ranks)
        self._swept = True
        ptr, rd, rq = self._ranked
        if self.blocks is not None:
            return sweep_blocks(self.order, ptr, rd, rq, self.blocks, b)
        if self.local:
            return sweep_push(self.order, ptr, rd, rq, b, in_order=True, work=work)
        return sweep_ranked(self.order, ptr, rd, rq, b, out=work)


class LevelPlan:
    """Per-level slices (grains relabelled by level) for non-linear rules."""

    def __init__(self, T):
        # T is a DAG: Transmission refuses a non-linear rule with cycles="condense"
        n, e = T.n_grains, T.n_edges
        level = np.asarray(T.levels, np.int64)
        depth = int(level.max()) + 1 if n else 0
        self.order, self.level_start = _group(depth, level)
        rank = np.empty(n, np.int64)
        rank[self.order] = np.arange(n)
        self.rank = rank
        src, dst = np.asarray(T.senders, np.int64), np.asarray(T.supporters, np.int64)
        self.in_perm, self.in_ptr = _group(n, rank[dst])      # in-edges by supporter rank
        self.in_src = rank[src][self.in_perm]                  # sender rank per in-edge
        lev_of_rank = np.repeat(np.arange(depth), np.diff(self.level_start))
        self.in_local = self.in_ptr[:-1] - self.in_ptr[self.level_start[lev_of_rank]]
        self.out_perm, self.out_ptr = _group(n, rank[src])    # out-edges by sender rank
        pos = np.empty(e, np.int64)
        pos[self.in_perm] = np.arange(e)
        self.out_to_in = pos[self.out_perm]
        self.depth = depth


def plan_for(T):
    """The cached linear plan of ``T``."""
    if T._plan is None:
        T._plan = Plan(T)
    return T._plan


def level_plan_for(T):
    """The cached level plan of ``T`` (non-linear rules)."""
    p = getattr(T, "_level_plan", None)
    if p is None:
        p = T._level_plan = LevelPlan(T)
    return p
