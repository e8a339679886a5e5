"""Topological order of the transmission DAG (compiled, O(N + E))."""

from .. import _jit as nb
import numpy as np

from .._jit import empty

__all__ = ["kahn_levels", "find_cycle", "condensation"]


def kahn_levels(n, indptr, indices, indeg=None, index=np.int64):
    """``(level, done, order)``: the longest-path level of every grain (sources are 0; -1 for
    grains on or below a cycle), how many grains Kahn's FIFO sort ordered, and that order.
    ``indeg``: each grain's in-degree if already counted (consumed), else counted here.
    The arrays are allocated here by numpy (see :func:`granet._jit.empty`)."""
    level, queue = empty(n, index), empty(n, index)  # ``index``: int32 for compact transmissions
    counted = indeg is not None
    if not counted:
        indeg = np.zeros(n, np.int32)  # as sender_csr's (one compiled signature)
    done = _kahn_levels(n, indptr, indices, indeg, counted, level, queue)
    return level, done, queue


@nb.njit(cache=True)
def _kahn_levels(n, indptr, indices, indeg, counted, level, queue):
    """:func:`kahn_levels` into the given arrays (``indeg`` zeros, the in-degrees counted into
    it, unless ``counted``; consumed); returns how many grains were ordered."""
    if not counted:
        for e in range(indices.size):
            indeg[indices[e]] += 1
    head = 0
    tail = 0
    for v in range(n):
        level[v] = -1
        queue[tail] = v  # kept if it is a source (tail <= v: never past the end)
        if indeg[v] == 0:
            level[v] = 0
        tail += indeg[v] == 0
    while head < tail:
        v = queue[head]
        head += 1
        lv = level[v] + 1
        for e in range(indptr[v], indptr[v + 1]):
            u = indices[e]
            # no branches on the level and the queue (mispredictions cost more than the
            # stores): u is written at the tail and kept there once its last sender is
            # popped; u is not queued yet, so tail < N
            level[u] = max(level[u], lv)
            d = indeg[u] - 1
            indeg[u] = d
            queue[tail] = u
            tail += d == 0
    for v in range(n):
        if indeg[v] > 0:
            level[v] = -1
    return tail


def condensation(n, indptr, indices):
    """Strongly connected sets of the graph and a topological order of their condensation.

    Returns
    -------
    comp : ndarray (N,)
        Label of each grain's strongly connected set, numbered in a
        topological order of the condensed DAG (every set after every set
        that passes weight to it).
    level : ndarray (N,)
        Longest-path level of each grain's set in the condensed DAG.
    order : ndarray (N,)
        Grains sorted by ``comp`` (stable): a topological order in which the
        members of each set are contiguous.
    start : ndarray (n_sets + 1,)
        ``order[start[c]:start[c + 1]]`` are the members of set ``c``.
    """
    import scipy.sparse as sp
    from scipy.sparse.csgraph import connected_components

    indptr = np.asarray(indptr, np.int64)
    indices = np.asarray(indices, np.int64)
    g = sp.csr_matrix((np.ones(indices.size, np.int8), indices, indptr), shape=(n, n))
    ncomp, lab = connected_components(g, directed=True, connection="strong")
    lab = lab.astype(np.int64)
    src = np.repeat(np.arange(n, dtype=np.int64), np.diff(indptr))
    cross = lab[src] != lab[indices]
    cs, cd = lab[src[cross]], lab[indices[cross]]
    from .._sorting import group_by_key

    perm, cptr = group_by_key(ncomp, cs)
    clevel, done, corder = kahn_levels(ncomp, cptr, cd[perm])
    rank = np.empty(ncomp, np.int64)
    rank[corder] = np.arange(ncomp)
    comp = rank[lab]
    order, start = group_by_key(ncomp, comp)
    return comp, clevel[lab], order, start


def find_cycle(n, indptr, indices, remaining):
    """One oriented cycle among the ``remaining`` (unordered) grains."""
    # every remaining grain has a remaining predecessor: walk back until a repeat
    senders = np.repeat(np.arange(n), np.diff(indptr))
    mask = remaining[senders] & remaining[indices]
    pred = np.full(n, -1, np.int64)
    pred[indices[mask]] = senders[mask]
    v = int(np.flatnonzero(remaining)[0])
    seen = {}
    path = []
    while v not in seen:
        seen[v] = len(path)
        path.append(v)
        v = int(pred[v])
    cyc = path[seen[v]:][::-1]  # predecessors walked backwards: reverse to j -> i order
    return cyc
