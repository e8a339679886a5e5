"""Compiled construction of a transmission's CSR and its topological order (private).

Before its first sweep, a transmission built from edge arrays needs the CSR by
sender with each row sorted by supporter (the canonical edge order) and a
topological order with longest-path levels (Kahn); when its grain ids are
scattered (users' files), Kahn's sort also does the first sweep with the
transmission's own ``w0``. With ids in random order every step is dominated by
random memory accesses, so the kernels here keep them few:

- an O(N + E) counting sort (int32 counters) that writes each edge's supporter and
  fraction into its final place (instead of a permutation and three gathers through
  it), in two cache-friendly passes from 2**16 grains on (edges to buckets of 1024
  senders, counted per bucket, then each bucket's rows counted and filled in cache: no
  counter per sender is touched at random);
- Kahn's FIFO queue on an interleaved int32 (in-degree, level) state, one cache line
  per supporter, with the CSR row pointers, rows and supporters' states of grains a
  few places ahead in the queue prefetched (:func:`granet._prefetch.prefetch`), so
  that their cache misses overlap those of the current grain;
- the first propagation sweep done inside Kahn's sort, which reads the rows
  anyway (each grain's weight is final when it is popped);
- every big array allocated by numpy, not inside the kernels
  (:func:`granet._jit.empty`: numba's allocator gets no huge pages).

Ids that follow the geometry (generated packings), where all of this is sequential
anyway, skip the prefetching and the fused sweep: ``_order.kahn_levels`` sorts them.
"""

from .. import _jit as nb
import numpy as np

from .._prefetch import prefetch
from .._jit import empty

__all__ = ["sender_csr", "kahn_rows", "ids_local", "edge_arrays", "valid_edges", "bucket_shift"]

#: Queue distances (grains ahead) at which Kahn's sweep prefetches row pointers, rows and
#: the supporters' states.
_AHEAD_PTR, _AHEAD_ROW, _AHEAD_STATE = 24, 12, 6


#: Senders per bucket of :func:`sender_csr`'s first scatter (2**10: about 2000 edges, 50 kB).
_BUCKET_SHIFT = 10
#: Below this many grains every array fits in the caches: one direct scatter.
_BUCKET_MIN = 1 << 16


#: Edges from which :func:`valid_edges` checks the edge arrays in one compiled pass (below,
#: numpy's reductions are as fast and nothing is compiled).
_VALID_MIN = 1 << 16


def edge_arrays(senders, supporters, fractions, at_least=_VALID_MIN, compact=False):
    """``(src, dst, q)`` as 1-D int64, int64 and float64 (or None) arrays without copying,
    when they may take :func:`valid_edges`' compiled check: integer senders and
    supporters of one shape, ``fractions`` None or float64 of that shape, at least
    ``at_least`` edges (fewer: numpy's reductions are as fast, and nothing is
    compiled); else None. Checks no value. ``compact``: int32 senders and supporters
    and float32 fractions are taken as they are too (no int64 or float64 copy: a
    memory map is read in place)."""
    src, dst = np.asarray(senders), np.asarray(supporters)
    if (src.dtype.kind not in "iu" or dst.dtype.kind not in "iu" or src.shape != dst.shape
            or src.size < max(at_least, 1) or src.size >= 2**31):
        return None
    q = None
    if fractions is not None:
        q = np.asarray(fractions)
        if (q.dtype != np.float64 and not (compact and q.dtype == np.float32)) or q.shape != src.shape:
            return None
        q = q.ravel()
    keep = (np.int32, np.int64) if compact else (np.int64,)
    src, dst = (a if a.dtype in keep else a.astype(np.int64) for a in (src, dst))
    return src.ravel(), dst.ravel(), q


def bucket_shift(n, bucket_min=_BUCKET_MIN, shift=_BUCKET_SHIFT):
    """log2 of the senders per bucket of :func:`sender_csr` for ``n`` grains: ``shift``
    from ``bucket_min`` grains on, else 0 (each sender its own bucket: one direct scatter)."""
    return shift if n >= bucket_min else 0


def valid_edges(n, src, dst, q, count=True, shift=None):
    """Whether the edges of :func:`edge_arrays` are valid, checked in one compiled pass:
    every sender and supporter in ``0 .. n - 1``, no self-loop, every fraction finite
    and non-negative. Returns False, or True, or with ``count`` the ``(count, deg)``
    counters of :func:`sender_csr` counted in the same pass (int32: ``count[b + 1]``
    edges of the senders of bucket ``b``, ``j >> shift == b``, default
    :func:`bucket_shift`; ``deg[i]`` in-degree of ``i``)."""
    shift = bucket_shift(n) if shift is None else shift
    counts = (np.zeros((n >> shift) + 2 if count else 0, np.int32), np.zeros(n if count else 0, np.int32))
    ok = _valid_edges(n, src, dst, _EMPTY_Q if q is None else q, q is not None, count, shift, *counts)
    return (counts if count else True) if ok else False


_EMPTY_Q = np.zeros(0)


@nb.njit(cache=True)
def _valid_edges(n, src, dst, q, has_q, counting, shift, count, deg):
    """:func:`valid_edges`' pass: whether every edge is valid; with ``counting`` the counts
    (of the edges up to the first invalid one)."""
    ok = True
    for e in range(src.size):
        j = src[e]
        i = dst[e]
        good = 0 <= j and j < n and 0 <= i and i < n and i != j
        if has_q:
            x = q[e]
            good = good and x - x == 0.0 and x >= 0.0  # x - x: nan for inf and nan
        if not good:
            ok = False
            break
        if counting:
            count[(j >> shift) + 1] += 1
            deg[i] += 1
    return ok


def sender_csr(n, src, dst, q, bucket_min=_BUCKET_MIN, shift=_BUCKET_SHIFT, counts=None, senders=True,
               direct=False, index=np.int64, fraction=np.float64):
    """The CSR of edges ``src[e] -> dst[e]`` by sender, rows sorted by supporter.

    ``q`` holds one fraction per edge, or is empty (non-linear rules). Returns
    ``(ptr, senders, supporters, fractions, in_degree, dup)``: the sorted edge
    arrays (``senders`` empty unless asked for: it is ``ptr``'s row of each
    edge), each grain's number of senders (int32), and the sorted position of a
    repeated edge (-1 if none). O(N + E) for bounded out-degree; stable (the
    edges of a sender keep their input order until the row sort).

    With scattered ids, writing each edge straight into its row misses the
    cache two or three times per edge; from ``bucket_min`` grains on the
    edges are first scattered into buckets of ``2**shift`` consecutive
    senders (a few hundred write streams, each filling its cache line), whose
    rows are contiguous in the CSR, then each bucket, now small enough to stay
    in cache, has its rows counted, is scattered into them and the rows sorted
    (a cache-conscious two-pass radix sort: no counter per grain is touched at
    random). The arrays are allocated here, by numpy (see
    :func:`granet._jit.empty`). ``counts``: the ``(count, deg)`` counters from
    :func:`valid_edges` with the same shift (:func:`bucket_shift`), already
    counted (consumed: ``deg`` is returned as the in-degrees). ``direct``: each edge
    straight into its row whatever ``n`` (ids that follow the geometry, whose rows are
    filled in sequence anyway; ``counts`` then counted with shift 0). ``index`` and
    ``fraction``: the dtypes of the returned row pointer, senders, supporters and
    fractions (int32 and float32 for a compact transmission; the direct scatter's row
    cursors then int32 too).
    """
    m = len(src)
    has_q = len(q) == m and m > 0
    buckets = n >= bucket_min and not direct
    s = shift if buckets else 0
    out = (empty(n + 1, index), empty(m if senders else 0, index), empty(m, index),
           empty(m if has_q else 0, fraction))
    counted = counts is not None
    if not counted:
        counts = (np.zeros((n >> s) + 2, np.int32), np.zeros(n, np.int32))
    elif len(counts[0]) != (n >> s) + 2:
        raise ValueError("counts were counted with another bucket shift")
    work = counts + (empty(n if not buckets else 0, index), empty(2 * m if buckets else 0, np.int64))
    dup = _sender_csr(n, src, dst, q, *out, *work, buckets, s, counted)
    return out + (counts[1], dup)


@nb.njit(cache=True)
def _sender_csr(n, src, dst, q, ptr, ss, sd, sq, count, deg, fill, rec, buckets, shift, counted):
    """:func:`sender_csr` into the given arrays (``count``, ``deg`` zeros, or already counted if
    ``counted``; ``ss`` empty: no senders; ``fill`` the direct scatter's row cursors, ``rec``
    the buckets' records); returns ``dup``."""
    m = src.size
    has_q = sq.size == m and m > 0
    if not counted:
        for e in range(m):
            count[(src[e] >> shift) + 1] += 1
            deg[dst[e]] += 1
    nb_ = (n >> shift) + 1  # buckets (without buckets: one per sender, the last one empty)
    if not buckets:  # each edge straight into its row
        ptr[0] = 0
        for j in range(n):
            ptr[j + 1] = ptr[j] + count[j + 1]
            fill[j] = ptr[j]
        for e in range(m):
            j = src[e]
            a = fill[j]
            fill[j] = a + 1
            sd[a] = dst[e]
            if has_q:
                sq[a] = q[e]
        return _sort_rows(ptr, ss, sd, sq, 0, n, -1)
    bstart = np.empty(nb_ + 1, np.int64)  # small (a few thousand buckets)
    bstart[0] = 0
    for b in range(nb_):
        bstart[b + 1] = bstart[b] + count[b + 1]
    bfill = bstart[:-1].copy()
    # bucket records of 16 bytes: the supporter and the sender's place in its bucket in one
    # int64, the fraction's bits
    mask = (1 << shift) - 1
    recq = rec.view(np.float64)
    for e in range(m):
        j = src[e]
        b = j >> shift
        a = bfill[b]
        bfill[b] = a + 1
        rec[2 * a] = (dst[e] << shift) | (j & mask)
        if has_q:
            recq[2 * a + 1] = q[e]
    rows = np.empty(1 << shift, np.int64)  # a bucket's row counts, then its row cursors
    dup = -1
    ptr[0] = 0
    for b in range(nb_):
        lo, hi = min(b << shift, n), min((b + 1) << shift, n)
        a0, a1 = bstart[b], bstart[b + 1]
        for t in range(hi - lo):
            rows[t] = 0
        for a in range(a0, a1):  # the bucket's rows counted, in cache
            rows[rec[2 * a] & mask] += 1
        at = a0
        for t in range(hi - lo):
            c = rows[t]
            rows[t] = at
            at += c
            ptr[lo + t + 1] = at
        for a in range(a0, a1):  # the bucket's edges into their rows
            r = rec[2 * a]
            t = r & mask
            z = rows[t]
            rows[t] = z + 1
            sd[z] = r >> shift
            if has_q:
                sq[z] = recq[2 * a + 1]
        dup = _sort_rows(ptr, ss, sd, sq, lo, hi, dup)
    return dup


@nb.njit(cache=True)
def _sort_rows(ptr, ss, sd, sq, lo, hi, dup):
    """Sort rows ``lo .. hi - 1`` by supporter (stable insertion sort), write their senders
    into ``ss`` (if not empty); returns ``dup``, or the first repeated edge's place if
    ``dup < 0``."""
    m = sd.size
    has_q = sq.size == m and m > 0
    has_ss = ss.size == m and m > 0
    for j in range(lo, hi):
        r0, r1 = ptr[j], ptr[j + 1]
        if r1 - r0 == 2:  # the usual row (two supports in 2D): no branch to mispredict
            x, y = sd[r0], sd[r0 + 1]
            swap = y < x
            sd[r0], sd[r0 + 1] = (y, x) if swap else (x, y)
            if has_q:
                qx, qy = sq[r0], sq[r0 + 1]
                sq[r0], sq[r0 + 1] = (qy, qx) if swap else (qx, qy)
        else:
            for a in range(r0 + 1, r1):
                key = sd[a]
                if key > sd[a - 1]:
                    continue
                qa = sq[a] if has_q else 0.0
                c = a - 1
                while c >= r0 and sd[c] > key:
                    sd[c + 1] = sd[c]
                    if has_q:
                        sq[c + 1] = sq[c]
                    c -= 1
                sd[c + 1] = key
                if has_q:
                    sq[c + 1] = qa
        if has_ss:
            for a in range(r0, r1):
                ss[a] = j
        for a in range(r0 + 1, r1):
            if dup < 0 and sd[a] == sd[a - 1]:
                dup = a
    return dup


def kahn_rows(ptr, sd, sq, indeg, b=None, wide=False, index=np.int64):
    """Kahn's topological sort of the CSR ``(ptr, sd)`` for scattered ids; with ``b``
    also the first sweep ``w = b + Q^T w``, done as each grain is popped.

    ``indeg`` (consumed) is each grain's in-degree. Returns ``(level, order,
    done, w)``: the longest-path level of every grain, the grains in Kahn's FIFO
    order (each after every grain that passes weight to it; the same order as
    :func:`granet.transmissions._order.kahn_levels`), how many were ordered
    (``< N`` means a cycle; levels and weights are then undefined), and with
    ``b`` (and fractions ``sq``) the weights, else an empty array.

    When a grain is popped every grain that passes weight to it has been popped
    and has pushed, so its weight is final and is pushed on to its supporters:
    the additions into each weight happen in the order of the pops, row by
    row, as in the sweeps over the relabelled CSR (``granet.weights._plan``),
    so the weights are bit for bit those of every later sweep with the same
    ``b``. ``wide``: int64 records, as from 2**31 grains on (for tests). ``index``: the
    dtype of the levels and the order.
    """
    n = len(ptr) - 1
    m = len(sd)
    sweep = b is not None and len(sq) == m and m > 0
    level, queue = empty(n, index), empty(n, index)
    w = empty(n if sweep else 0, np.float64)
    # each grain's (in-degree, level[, weight]) side by side: one cache line per supporter
    # for all three; int32 counters halve the record (more of the array stays in cache).
    # Records of r integers; the weight is sw[rw * v + ow] of the float64 view
    small = n < 2**31 and not wide
    r, rw, ow = (4, 2, 1) if small else (3, 3, 2)
    if not sweep:
        r = 2
    st = empty(r * n, np.int32 if small else np.int64)
    sw = st.view(np.float64) if sweep else w
    done = _kahn_rows(ptr, sd, sq, indeg, b if sweep else w, sweep, st, sw, r, rw, ow, level, queue, w)
    return level, queue, done, w


@nb.njit(cache=True)
def _kahn_rows(ptr, sd, sq, indeg, b, sweep, st, sw, r, rw, ow, level, queue, w):
    """:func:`kahn_rows` into the given arrays: grain ``v``'s in-degree ``st[r * v]``, level
    ``st[r * v + 1]`` and, if ``sweep``, weight ``sw[rw * v + ow]`` (``sw`` a float64 view of
    ``st``; the weights are copied into ``w`` at the end); returns how many grains were
    ordered."""
    n = ptr.size - 1
    tail = 0
    for v in range(n):
        st[r * v] = indeg[v]
        st[r * v + 1] = 0
        if sweep:
            sw[rw * v + ow] = b[v]
        queue[tail] = v  # kept if it is a source (tail <= v: never past the end)
        tail += indeg[v] == 0
    head = 0
    while head < tail:
        # prefetch in three stages, each reading what the previous one brought in: the row
        # pointers of a grain far ahead in the queue, the row of a nearer one, and the
        # records of the supporters of a grain just ahead
        if head + _AHEAD_PTR < tail:
            prefetch(ptr, queue[head + _AHEAD_PTR])
        if head + _AHEAD_ROW < tail:
            e2 = ptr[queue[head + _AHEAD_ROW]]
            prefetch(sd, e2)
            if sweep:
                prefetch(sq, e2)
        if head + _AHEAD_STATE < tail:
            v3 = queue[head + _AHEAD_STATE]
            for e in range(ptr[v3], ptr[v3 + 1]):
                prefetch(st, r * sd[e])
        v = queue[head]
        head += 1
        lv = st[r * v + 1] + 1
        wv = sw[rw * v + ow] if sweep else 0.0
        for e in range(ptr[v], ptr[v + 1]):
            u = sd[e]
            if sweep:
                sw[rw * u + ow] += sq[e] * wv
            # no branches on the level and the queue (both go either way at random:
            # mispredictions cost more than the stores): u is written at the tail and
            # kept there once its last sender is popped. tail < N here: u is not queued yet
            st[r * u + 1] = max(st[r * u + 1], lv)
            d = st[r * u] - 1
            st[r * u] = d
            queue[tail] = u
            tail += d == 0
    for v in range(n):
        level[v] = st[r * v + 1]
        if sweep:
            w[v] = sw[rw * v + ow]
    return head


@nb.njit(cache=True)
def receive_rows(indptr, dst, ptr, senders):
    """The CSR of Qᵀ's pattern into ``ptr`` (zeros, N + 1) and ``senders`` (E): row *i* lists
    the grains *j → i* in increasing order (a counting sort of the sender rows)."""
    n = indptr.size - 1
    for e in range(dst.size):
        ptr[dst[e] + 1] += 1
    for i in range(n):
        ptr[i + 1] += ptr[i]
    for j in range(n):  # rows in sender order: each row filled in increasing sender order
        for e in range(indptr[j], indptr[j + 1]):
            i = dst[e]
            senders[ptr[i]] = j
            ptr[i] += 1
    for i in range(n, 0, -1):  # the cursors stand at the next row's start: shift back
        ptr[i] = ptr[i - 1]
    ptr[0] = 0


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
