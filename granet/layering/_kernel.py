"""Compiled kernels of the layer construction (paper Section 5).

Every array is allocated by the callers (``granet.layering._layers``) in the index dtype
of the transmission (int64, or int32 for a compact one), so that the kernels hold no
N- or E-sized array of their own beyond what they return, and read the transmission's
own CSR (by sender) instead of an edge list.
"""

from .. import _jit as nb
import numpy as np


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
def build_layers(c_ptr, c_idx, t_ptr, t_idx, seeds, layer, order):
    """Layers L_α into ``layer`` (all -1 on entry): returns how many grains were classified,
    in ``order[:count]`` (classification order).

    ``c_ptr/c_idx``: CSR of the neighbour matrix C. ``t_ptr/t_idx``: CSR of the
    transposed transmission graph (row i lists the grains j with j → i).
    """
    # counters start as np.int64, not the literal 0: numba would also compile the kernels
    # they are passed to (and those kernels' callees) for Literal[int](0)
    cnt = np.int64(0)
    alpha = np.int64(0)
    for s in seeds:
        if layer[s] == -1:
            layer[s] = 0
            order[cnt] = s
            cnt += 1
    if cnt == 0:
        return cnt
    cnt = _closure(order, cnt, alpha, layer, alpha, t_ptr, t_idx)
    prev_a = np.int64(0)
    prev_b = cnt
    while True:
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
        prev_a, prev_b = start, cnt
    return cnt


@nb.njit(cache=True)
def layer_steps(indptr, dst, layer):
    """Over the transmissions j → i of the CSR ``(indptr, dst)``: how many skip layers or join
    a reached grain to an unreached one (the theorem's violations), the first of them (edge
    index, -1 if none), and how many of the edges from reached grains stay in a layer and
    how many leave one."""
    n = indptr.size - 1
    bad = np.int64(0)
    first = np.int64(-1)
    intra = np.int64(0)
    reached = np.int64(0)
    for j in range(n):
        ls = layer[j]
        for e in range(indptr[j], indptr[j + 1]):
            ld = layer[dst[e]]
            if ls >= 0:
                reached += 1
                intra += ld == ls
            if (ls >= 0) != (ld >= 0) or (ls >= 0 and (ld < ls or ld > ls + 1)):
                if bad == 0:
                    first = e
                bad += 1
    return bad, first, intra, reached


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
def build_elements(indptr, dst, layer, classified, parent, element):
    """Elements: union-find over the intra-layer transmissions of the CSR ``(indptr, dst)``,
    numbered in classification order, into ``element`` (all -1 on entry; ``parent`` a work
    array of N). Returns the number of elements."""
    n = indptr.size - 1
    for g in range(n):
        parent[g] = g
    for a in range(n):
        la = layer[a]
        if la < 0:
            continue
        for e in range(indptr[a], indptr[a + 1]):
            b = dst[e]
            if la == layer[b]:
                ra, rb = _find(parent, a), _find(parent, b)
                if ra != rb:
                    if ra < rb:
                        parent[rb] = ra
                    else:
                        parent[ra] = rb
    nxt = np.int64(0)  # not a literal 0 (see build_layers)
    for g in classified:
        # the root's slot of ``element`` holds its set's number once given (roots are
        # classified grains of the same set: their own number is that one)
        c = _find(parent, g)
        if element[c] == -1:
            element[c] = nxt
            nxt += 1
        element[g] = element[c]
    return nxt


@nb.njit(cache=True)
def element_edges(indptr, dst, layer, element, n_el, ptr, mark, lower):
    """The element network: unique (upper, lower) element pairs of the transmissions between
    consecutive layers, grouped by upper element in increasing order, each group's lower
    elements in the order of their first transmission (CSR order). ``ptr`` (zeros,
    n_el + 1), ``mark`` (n_el) are work arrays, ``lower`` of at least the number of such
    transmissions. Returns k: ``lower[:k]`` the lower elements and ``ptr[u]`` the end of
    upper element u's group in them."""
    n = indptr.size - 1
    for j in range(n):
        lj = layer[j]
        if lj < 0:
            continue
        for e in range(indptr[j], indptr[j + 1]):
            if layer[dst[e]] == lj + 1:
                ptr[element[j] + 1] += 1
    for u in range(n_el):
        ptr[u + 1] += ptr[u]
        mark[u] = -1
    for j in range(n):  # the lower element of each such transmission, by upper element
        lj = layer[j]
        if lj < 0:
            continue
        for e in range(indptr[j], indptr[j + 1]):
            i = dst[e]
            if layer[i] == lj + 1:
                u = element[j]
                lower[ptr[u]] = element[i]
                ptr[u] += 1
    m = np.int64(0)
    a = np.int64(0)
    for u in range(n_el):  # ptr[u] is now the end of u's group: repeats dropped in place
        end = ptr[u]
        for k in range(a, end):
            t = lower[k]
            if mark[t] != u:
                mark[t] = u
                lower[m] = t
                m += 1
        a = end
        ptr[u] = m
    return m


@nb.njit(cache=True)
def crossing_count(indptr, dst, layer):
    """Transmissions from a reached grain to the next layer."""
    n = indptr.size - 1
    m = np.int64(0)
    for j in range(n):
        lj = layer[j]
        if lj < 0:
            continue
        for e in range(indptr[j], indptr[j + 1]):
            m += layer[dst[e]] == lj + 1
    return m


@nb.njit(cache=True)
def count_into(values, out):
    """``out[v] += 1`` for each value (``np.bincount`` without its int64 copy of int32 ids)."""
    for k in range(values.size):
        out[values[k]] += 1


@nb.njit(cache=True)
def fill_element_edges(ptr, lower, out):
    """``out[:, 0]`` the upper element and ``out[:, 1]`` the lower one of each pair that
    :func:`element_edges` left in ``lower`` (upper element u's end in ``ptr[u]``)."""
    a = 0
    for u in range(ptr.size - 1):
        for k in range(a, ptr[u]):
            out[k, 0] = u
            out[k, 1] = lower[k]
        a = ptr[u]
