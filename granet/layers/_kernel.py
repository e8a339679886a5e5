"""Compiled kernel of the layer construction (paper Section 5)."""

import numba as nb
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
def build_layers(n, c_ptr, c_idx, t_ptr, t_idx, seeds):
    """Layers L_α: returns (layer per grain, grains in classification order, layer bounds).

    ``c_ptr/c_idx``: CSR of the neighbour matrix C. ``t_ptr/t_idx``: CSR of the
    transposed transmission graph (row i lists the grains j with j → i).
    """
    layer = np.full(n, -1, np.int64)
    order = np.empty(n, np.int64)
    bounds = np.empty(n + 2, np.int64)
    cnt = 0
    for s in seeds:
        if layer[s] == -1:
            layer[s] = 0
            order[cnt] = s
            cnt += 1
    bounds[0] = 0
    if cnt == 0:
        bounds[1] = 0
        return layer, order[:0], bounds[:1]
    cnt = _closure(order, cnt, 0, layer, 0, t_ptr, t_idx)
    bounds[1] = cnt
    alpha = 0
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
