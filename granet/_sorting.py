"""Sort-based set operations on large integer arrays (private).

numpy ≥ 2.3 answers ``np.unique`` on large integer arrays through a hash
table that is an order of magnitude slower than sorting here (4 s against
0.1 s for 3·10⁶ keys), so granet's hot paths use these instead.
"""

from . import _jit as nb
import numpy as np

__all__ = ["unique", "unique_first", "present", "group_by_key", "groups", "pair_first", "writable"]


def unique(a):
    """Sorted unique values of an integer array."""
    a = np.asarray(a).ravel()
    if a.size == 0:
        return a.copy()
    s = np.sort(a)
    keep = np.empty(s.size, dtype=bool)
    keep[0] = True
    np.not_equal(s[1:], s[:-1], out=keep[1:])
    return s[keep]


def unique_first(a):
    """Sorted unique values and the smallest index at which each occurs."""
    a = np.asarray(a).ravel()
    if a.size == 0:
        return a.copy(), np.zeros(0, np.int64)
    order = np.argsort(a)
    s = a[order]
    head = np.empty(s.size, dtype=bool)
    head[0] = True
    np.not_equal(s[1:], s[:-1], out=head[1:])
    starts = np.flatnonzero(head)
    return s[head], np.minimum.reduceat(order, starts)


def groups(keys, where=None):
    """Distinct values of an integer array and the positions holding each.

    One stable sort instead of a ``keys == value`` pass per value.

    Parameters
    ----------
    keys : array_like of int
    where : array_like of bool, optional
        Only these positions.

    Returns
    -------
    list of (value, positions)
        Values in increasing order; positions (into ``keys``) increasing.
    """
    keys = np.asarray(keys).ravel()
    pos = np.arange(keys.size) if where is None else np.flatnonzero(where)
    order = pos[np.argsort(keys[pos], kind="stable")]
    s = keys[order]
    if s.size == 0:
        return []
    starts = np.flatnonzero(np.r_[True, s[1:] != s[:-1]])
    return list(zip(s[starts].tolist(), np.split(order, starts[1:])))


def writable(a):
    """``a`` as a writable array for a kernel that only reads it: a view when ``a`` is a
    read-only view of writable memory, else a copy (numba compiles a kernel again for
    read-only arrays)."""
    if a.flags.writeable:
        return a
    v = a.view()
    try:
        v.flags.writeable = True
    except ValueError:
        return a.copy()
    return v


def present(n, idx):
    """Sorted unique grain indices in [0, n) listed in ``idx`` (via a bitmap)."""
    return np.flatnonzero(np.bincount(np.asarray(idx, np.int64).ravel(), minlength=n))


@nb.njit(cache=True)
def group_by_key(n, keys):
    """Counting sort: ``(perm, ptr)`` with ``perm[ptr[k]:ptr[k+1]]`` the positions of
    key ``k`` in increasing order (stable), for integer keys in [0, n); O(n + len)."""
    # allocations as np.empty / np.full with an int64 class, as in granet's other kernels:
    # each other form (np.zeros, .copy(), a dtype argument) compiles numba's overload again
    ptr = np.full(n + 1, 0, np.int64)
    for k in keys:
        ptr[k + 1] += 1
    fill = np.empty(n, np.int64)
    for i in range(n):
        fill[i] = ptr[i]
        ptr[i + 1] += ptr[i]
    perm = np.empty(keys.size, np.int64)
    for e in range(keys.size):
        k = keys[e]
        perm[fill[k]] = e
        fill[k] += 1
    return perm, ptr


# pairs from which the compiled counting sort beats numpy's sort of the keys (about equal
# from 10⁶ to 10⁷ pairs on a 2-core machine; 4 times faster at 10⁵): below, nothing is compiled
PAIR_KERNEL_FROM = 1 << 22


def pair_first(lo, hi, n):
    """For pairs ``(lo, hi)`` of grains in [0, n): where each distinct pair first occurs.

    The same as ``unique_first(lo * n + hi)[1]`` (positions ordered by
    ``(lo, hi)``). From :data:`PAIR_KERNEL_FROM` pairs on, by a counting sort
    on ``lo`` and a small sort of each grain's partners, O(n + M) instead of
    sorting M keys; below (or when n is much larger than the number of
    pairs), numpy's sort of the keys.
    """
    lo = np.asarray(lo, np.int64).ravel()
    hi = np.asarray(hi, np.int64).ravel()
    if lo.size < PAIR_KERNEL_FROM or n > 8 * lo.size + 1024:
        return unique_first(lo * np.int64(n) + hi)[1]
    return _pair_first(lo, hi, int(n))


@nb.njit(cache=True)
def _merge_sort(items, key):
    """Stable in-place sort of int64 ``items`` by ``key[items]``: bottom-up merges.

    Written out because numba's ``np.argsort(kind="mergesort")`` took more
    compile time (~2 s) than the rest of the module.
    """
    n = items.size
    buf = np.empty(n, np.int64)  # items are int64 (grain indices)
    width = 1
    while width < n:
        for lo in range(0, n, 2 * width):
            mid, end = min(lo + width, n), min(lo + 2 * width, n)
            i, j = lo, mid
            for k in range(lo, end):
                if j >= end or (i < mid and key[items[i]] <= key[items[j]]):
                    buf[k] = items[i]
                    i += 1
                else:
                    buf[k] = items[j]
                    j += 1
        for k in range(n):  # not items[:] = buf: its shape check compiles for ~0.5 s
            items[k] = buf[k]
        width *= 2


@nb.njit(cache=True)
def _pair_first(lo, hi, n):
    perm, ptr = group_by_key(n, lo)  # stable: positions increase within each grain
    for i in range(n):
        a, b = ptr[i], ptr[i + 1]
        if b - a > 32:  # many partners: a stable sort of this grain's block
            _merge_sort(perm[a:b], hi)
            continue
        for x in range(a + 1, b):  # few partners: insertion sort, stable
            v = perm[x]
            hv = hi[v]
            y = x - 1
            while y >= a and hi[perm[y]] > hv:
                perm[y + 1] = perm[y]
                y -= 1
            perm[y + 1] = v
    out = np.empty(lo.size, np.int64)
    c = 0
    for i in range(n):
        for x in range(ptr[i], ptr[i + 1]):
            if x == ptr[i] or hi[perm[x]] != hi[perm[x - 1]]:
                out[c] = perm[x]
                c += 1
    return out[:c]

