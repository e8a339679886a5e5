"""The level-synchronous propagation plan of a transmission DAG (private).

Grains are relabelled by topological level; the in-edges of every grain are
stored contiguously in that order, so that one level is one slice: its
weights are final once every lower level is done. Building the plan is
O(N + E) (counting sorts via CSR conversion); each propagation is then a few
vectorised operations per level.
"""

import numpy as np
import scipy.sparse as sp

__all__ = ["Plan", "plan_for"]


def _stable_order(keys, n_keys):
    """Stable argsort of small non-negative integer keys (radix for int16 keys)."""
    if n_keys < np.iinfo(np.int16).max:
        return np.argsort(keys.astype(np.int16), kind="stable")
    return np.argsort(keys, kind="stable")


def _group_by(n, keys, e):
    """Permutation of ``e`` edges sorted (stably) by integer ``keys`` in [0, n)."""
    if e == 0:
        return np.zeros(0, np.int64), np.zeros(n + 1, np.int64)
    tag = np.arange(1, e + 1, dtype=np.float64)
    # one column per edge, so that no entries are summed; CSR rows = groups
    m = sp.csr_matrix((tag, (keys, np.arange(e))), shape=(n, e))
    return (m.data - 1).astype(np.int64), m.indptr


class Plan:
    """Precomputed per-level slices for one transmission DAG."""

    def __init__(self, T):
        n, e = T.n_grains, T.n_edges
        level = np.asarray(T.levels)
        depth = int(level.max()) + 1 if n else 0
        self.order = _stable_order(level, depth)          # rank -> grain
        rank = np.empty(n, np.int64)
        rank[self.order] = np.arange(n)
        self.rank = rank
        self.level_start = np.searchsorted(level[self.order], np.arange(depth + 1))
        src, dst = np.asarray(T.senders), np.asarray(T.supporters)
        # in-edges grouped by the rank of their supporter (pull formulation)
        self.in_perm, in_ptr = _group_by(n, rank[dst], e)
        self.in_ptr = in_ptr                                # per rank
        self.in_src = rank[src][self.in_perm]               # sender rank per in-edge
        # local segment start of each grain inside its level's edge block
        self.in_local = in_ptr[:-1] - in_ptr[self.level_start[np.repeat(np.arange(depth), np.diff(self.level_start))]]
        # out-edges grouped by the rank of their sender (for non-linear rules)
        self.out_perm, out_ptr = _group_by(n, rank[src], e)
        self.out_ptr = out_ptr
        pos = np.empty(e, np.int64)
        pos[self.in_perm] = np.arange(e)
        self.out_to_in = pos[self.out_perm]
        self.depth = depth
        self.n = n

    def fractions_in(self, q):
        """Edge fractions in in-edge order."""
        return np.asarray(q)[self.in_perm]


def plan_for(T):
    """The cached plan of ``T``."""
    if T._plan is None:
        T._plan = Plan(T)
    return T._plan
