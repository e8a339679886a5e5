"""Compiled construction of a transmission's CSR and its topological order (private).

Before its first sweep, a transmission built from edge arrays needs the CSR by
sender with each row sorted by supporter (the canonical edge order), a
topological order with longest-path levels (Kahn), and, when its grain ids are
scattered (users' files), the rows copied into that order so that the sweep
reads them sequentially. With ids in random order every step is dominated by
random memory accesses, so the kernels here keep them few:

- an O(N + E) counting sort (int32 counters) that writes each edge's supporter and
  fraction straight into their final place (instead of a permutation and three
  gathers through it);
- Kahn's FIFO queue on an interleaved (in-degree, level) state, one cache line per
  supporter, with the CSR row pointers and rows of grains a few places ahead in
  the queue loaded early (software prefetch by plain loads: no branch depends on
  them, so they overlap the misses of the current grain);
- the row copy into topological position done inside Kahn's sweep, which reads
  the rows anyway.

Ids that follow the geometry (generated packings), where all of this is sequential
anyway, skip the prefetching and the copy: ``_order._kahn_levels`` sorts them.
"""

from .. import _jit as nb
import numpy as np

__all__ = ["sender_csr", "kahn_rows", "ids_local"]

#: Queue distances (grains ahead) at which Kahn's sweep touches row pointers and rows.
_AHEAD_PTR, _AHEAD_ROW = 16, 8


@nb.njit(cache=True)
def sender_csr(n, src, dst, q):
    """The CSR of edges ``src[e] -> dst[e]`` by sender, rows sorted by supporter.

    ``q`` holds one fraction per edge, or is empty (non-linear rules). Each edge's
    supporter and fraction are written straight into their sorted place (no
    permutation to gather through). Returns ``(ptr, senders, supporters,
    fractions, in_degree, dup)``: the sorted edge arrays, each grain's number of
    senders, and the sorted position of a repeated edge (-1 if none). O(N + E)
    for bounded out-degree (insertion sort within each row); stable.
    """
    m = src.size
    has_q = q.size == m and m > 0
    count = np.zeros(n + 1, np.int32)  # half the footprint of int64 counters: more cache hits
    deg = np.zeros(n, np.int32)
    for e in range(m):
        count[src[e] + 1] += 1
        deg[dst[e]] += 1
    ptr = np.empty(n + 1, np.int64)
    ptr[0] = 0
    indeg = np.empty(n, np.int64)
    for j in range(n):
        ptr[j + 1] = ptr[j] + count[j + 1]
        indeg[j] = deg[j]
    fill = ptr[:-1].copy()
    ss = np.empty(m, np.int64)
    sd = np.empty(m, np.int64)
    sq = np.empty(m if has_q else 0, np.float64)
    for e in range(m):
        j = src[e]
        a = fill[j]
        fill[j] = a + 1
        sd[a] = dst[e]
        if has_q:
            sq[a] = q[e]
    dup = -1
    for j in range(n):
        lo, hi = ptr[j], ptr[j + 1]
        for a in range(lo + 1, hi):  # stable insertion sort of the row by supporter
            key = sd[a]
            if key > sd[a - 1]:
                continue
            qa = sq[a] if has_q else 0.0
            b = a - 1
            while b >= lo and sd[b] > key:
                sd[b + 1] = sd[b]
                if has_q:
                    sq[b + 1] = sq[b]
                b -= 1
            sd[b + 1] = key
            if has_q:
                sq[b + 1] = qa
        for a in range(lo, hi):
            ss[a] = j
            if a > lo and dup < 0 and sd[a] == sd[a - 1]:
                dup = a
    return ptr, ss, sd, sq, indeg, dup


@nb.njit(cache=True)
def kahn_rows(ptr, sd, sq, indeg, copy):
    """Kahn's topological sort of the CSR ``(ptr, sd)`` for scattered ids; with ``copy``
    also the rows in topological order.

    ``indeg`` (consumed) is each grain's in-degree. Returns ``(level, order,
    done, rptr, rd, rq)``: the longest-path level of every grain, the grains in
    Kahn's FIFO order (each after every grain that passes weight to it; the
    same order as :func:`granet.transmissions._order._kahn_levels`), how many
    were ordered (``< N`` means a cycle; levels are then undefined), and with
    ``copy`` the CSR whose row ``p`` holds the edges of ``order[p]`` in the same
    order (supporters ``rd`` as grain indices, fractions ``rq``), else empty.
    """
    n = ptr.size - 1
    m = sd.size
    has_q = sq.size == m and m > 0
    st = np.empty(2 * n, np.int64)  # (in-degree, level) of each grain, in one cache line
    queue = np.empty(n, np.int64)
    tail = 0
    for v in range(n):
        st[2 * v] = indeg[v]
        st[2 * v + 1] = 0
        if indeg[v] == 0:
            queue[tail] = v
            tail += 1
    rptr = np.zeros(n + 1 if copy else 0, np.int64)
    rd = np.empty(m if copy else 0, np.int64)
    rq = np.empty(m if copy and has_q else 0, np.float64)
    head = 0
    k = 0
    touched = 0.0
    while head < tail:
        if head + _AHEAD_PTR < tail:
            touched += ptr[queue[head + _AHEAD_PTR]]
        if head + _AHEAD_ROW < tail:
            e2 = ptr[queue[head + _AHEAD_ROW]]
            if e2 < m:
                touched += sd[e2]
                if has_q:
                    touched += sq[e2]
        v = queue[head]
        head += 1
        lv = st[2 * v + 1] + 1
        for e in range(ptr[v], ptr[v + 1]):
            u = sd[e]
            if copy:
                rd[k] = u
                if has_q:
                    rq[k] = sq[e]
                k += 1
            if st[2 * u + 1] < lv:
                st[2 * u + 1] = lv
            d = st[2 * u] - 1
            st[2 * u] = d
            if d == 0:
                queue[tail] = u
                tail += 1
        if copy:
            rptr[head] = k
    level = np.empty(n, np.int64)
    for v in range(n):
        level[v] = st[2 * v + 1]
    if touched == -1.0:  # never: keeps the early loads from being optimised away
        level[0] = -1
    return level, queue, head, rptr, rd, rq


def ids_local(n, src, dst, sample=4096):
    """True when the edges join grains whose ids are close (ids follow the packing's
    geometry, e.g. generated row by row): median ``|src - dst|`` over a sample of
    edges within ``max(64, n / 32)``. Random ids (users' files) give about n / 3."""
    m = len(src)
    if m == 0 or n < 2:
        return True
    at = np.linspace(0, m - 1, min(m, sample)).astype(np.int64)
    gap = np.abs(np.asarray(src)[at] - np.asarray(dst)[at])
    return float(np.median(gap)) <= max(64.0, n / 32)
