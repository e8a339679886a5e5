"""Compiled kernel of the layer construction (paper Section 5)."""

from .. import _jit as nb
import numpy as np

from .._sorting import group_by_key


@nb.njit(cache=True)
def _closure(order, cnt, start, layer, alpha, t_ptr, t_idx):
    """Add to layer ``alpha`` every unclassified T-ancestor of order[start:cnt]."""
    k = start
    while k < cnt:
        g = order[k]
        k += 1
        for e in range(t_ptr[g], t_ptr[g + 1]):
            j = t_idx[e]
            if layer[j] == -1:
                layer[j] = alpha
                order[cnt] = j
                cnt += 1
    return cnt


@nb.njit(cache=True)
def build_layers(n, c_ptr, c_idx, t_ptr, t_idx, seeds):
    """Layers L_α: returns (layer per grain, grains in classification order, layer bounds).

    ``c_ptr/c_idx``: CSR of the neighbour matrix C. ``t_ptr/t_idx``: CSR of the
    transposed transmission graph (row i lists the grains j with j → i).
    """
    layer = np.full(n, -1, np.int64)
    order = np.empty(n, np.int64)
    bounds = np.empty(n + 2, np.int64)
    # counters start as np.int64, not the literal 0: numba would also compile the kernels
    # they are passed to (and those kernels' callees) for Literal[int](0)
    cnt = np.int64(0)
    alpha = np.int64(0)
    for s in seeds:
        if layer[s] == -1:
            layer[s] = 0
            order[cnt] = s
            cnt += 1
    bounds[0] = 0
    if cnt == 0:
        bounds[1] = 0
        return layer, order[:0], bounds[:1]
    cnt = _closure(order, cnt, alpha, layer, alpha, t_ptr, t_idx)
    bounds[1] = cnt
    while True:
        prev_a = bounds[alpha]
        prev_b = bounds[alpha + 1]
        alpha += 1
        start = cnt
        for k in range(prev_a, prev_b):
            g = order[k]
            for e in range(c_ptr[g], c_ptr[g + 1]):
                u = c_idx[e]
                if layer[u] == -1:
                    layer[u] = alpha
                    order[cnt] = u
                    cnt += 1
        if cnt == start:
            break
        cnt = _closure(order, cnt, start, layer, alpha, t_ptr, t_idx)
        bounds[alpha + 1] = cnt
    return layer, order[:cnt], bounds[: alpha + 1]


@nb.njit(cache=True)
def element_edges(n_el, upper, lower):
    """Unique (upper, lower) element pairs, grouped by upper element; O(E)."""
    perm, ptr = group_by_key(n_el, upper)
    targets = np.empty(perm.size, np.int64)
    for k in range(perm.size):  # not lower[perm]: numba's fancy indexing compiles for ~0.1 s
        targets[k] = lower[perm[k]]
    mark = np.full(n_el, -1, np.int64)
    out = np.empty((upper.size, 2), np.int64)
    m = 0
    for u in range(n_el):
        for k in range(ptr[u], ptr[u + 1]):
            t = targets[k]
            if mark[t] != u:
                mark[t] = u
                out[m, 0] = u
                out[m, 1] = t
                m += 1
    return out[:m]


@nb.njit(cache=True)
def _find(parent, a):
    root = a
    while parent[root] != root:
        root = parent[root]
    while parent[a] != root:  # path compression
        nxt = parent[a]
        parent[a] = root
        a = nxt
    return root


@nb.njit(cache=True)
def build_elements(n, layer, classified, src, dst):
    """Elements (union-find over intra-layer transmissions) and the element network.

    Returns (element per grain, -1 if unreached; (k, 2) unique element edges
    upper → lower between consecutive layers).
    """
    parent = np.empty(n, np.int64)
    for g in range(n):
        parent[g] = g
    for e in range(src.size):
        a, b = src[e], dst[e]
        if layer[a] >= 0 and layer[a] == layer[b]:
            ra, rb = _find(parent, a), _find(parent, b)
            if ra != rb:
                if ra < rb:
                    parent[rb] = ra
                else:
                    parent[ra] = rb
    element = np.full(n, -1, np.int64)
    lut = np.full(n, -1, np.int64)
    nxt = np.int64(0)  # not a literal 0 (see build_layers)
    for g in classified:
        c = _find(parent, g)
        if lut[c] == -1:
            lut[c] = nxt
            nxt += 1
        element[g] = lut[c]
    m = 0
    for e in range(src.size):
        if layer[src[e]] >= 0 and layer[dst[e]] == layer[src[e]] + 1:
            m += 1
    upper = np.empty(m, np.int64)
    lower = np.empty(m, np.int64)
    m = 0
    for e in range(src.size):
        if layer[src[e]] >= 0 and layer[dst[e]] == layer[src[e]] + 1:
            upper[m] = element[src[e]]
            lower[m] = element[dst[e]]
            m += 1
    return element, element_edges(nxt, upper, lower)
