"""Propagation plans of a transmission DAG (private).

Linear rules: one compiled sweep in topological order over the
transmission's own CSR (rows = senders) pushes each grain's final weight to
its supporters, :math:`w_i = w^0_i + \\sum_j Q_{j,i} w_j`, O(N + E). The CSR
of Qᵀ (rows = supporters), which layering walks, is built on demand.

Non-linear rules: grains are grouped by topological level; one level is one
slice whose senders' weights are final once the lower levels are done, so
the user's vectorised rule is called once per level (level-synchronous).
"""

import numba as nb
import numpy as np

from .._sorting import group_by_key as _group

__all__ = ["Plan", "LevelPlan", "plan_for", "level_plan_for"]


@nb.njit(cache=True)
def sweep_push(order, indptr, dst, q, b):
    """w = b + Qᵀ w by one pass in topological order (push formulation, CSR by sender).

    When grain j is reached, every grain that passes weight to it has already
    pushed, so w_j is final and is pushed on to j's supporters.
    """
    w = b.copy()
    for j in order:
        wj = w[j]
        for e in range(indptr[j], indptr[j + 1]):
            w[dst[e]] += q[e] * wj
    return w


class Plan:
    """The topological order, the transmission's own CSR (by sender) and the floor
    and sink grains, for linear sweeps; the in-edge CSR (by supporter) on demand."""

    def __init__(self, T):
        self.order = np.asarray(T.topological_order, np.int64)
        self.indptr = np.asarray(T.indptr, np.int64)
        self.dst = np.asarray(T.supporters, np.int64)
        self.q = None if T.fractions is None else np.asarray(T.fractions, np.float64)
        s = np.asarray(T.supports)
        fl = np.asarray(T.on_floor)
        self.floor_idx = np.flatnonzero(fl)
        self.sink_idx = np.flatnonzero(~fl & (s == 0))
        self._receive = None
        self._senders = T.senders

    def sweep(self, b):
        return sweep_push(self.order, self.indptr, self.dst, self.q,
                          np.ascontiguousarray(b, np.float64))

    @property
    def in_ptr(self):
        return self._receive_csr()[0]

    @property
    def in_src(self):
        return self._receive_csr()[1]

    def _receive_csr(self):
        if self._receive is None:
            perm, ptr = _group(self.order.size, self.dst)
            self._receive = (ptr, np.asarray(self._senders, np.int64)[perm])
        return self._receive


class LevelPlan:
    """Per-level slices (grains relabelled by level) for non-linear rules."""

    def __init__(self, T):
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
