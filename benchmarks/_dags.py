"""Synthetic transmission DAGs for benchmarks (shared by the benchmark scripts)."""

import numpy as np


def deposition_like(n, supports=2, seed=0):
    """A 2D deposition-like DAG: rows of width √n, each grain resting on ~2 grains of
    the row below (random offsets, periodic sides, occasional single support).

    Returns ``(senders, supporters, fractions, on_floor)``.
    """
    g = np.random.default_rng(seed)
    width = int(round(np.sqrt(n)))
    depth = n // width
    n = width * depth
    idx = np.arange(n).reshape(depth, width)  # row 0 is the bottom
    upper = idx[1:].ravel()
    col = upper % width
    row = upper // width
    left = (row - 1) * width + (col + g.integers(-1, 1, col.size)) % width
    right = (row - 1) * width + (left % width + 1) % width
    single = g.random(col.size) < 0.05
    src = np.concatenate([upper, upper[~single]])
    dst = np.concatenate([left, right[~single]])
    q = g.random(src.size) + 0.1
    tot = np.bincount(src, q, minlength=n)
    q = q / tot[src]
    on_floor = np.zeros(n, bool)
    on_floor[idx[0]] = True
    return n, src, dst, q, on_floor
