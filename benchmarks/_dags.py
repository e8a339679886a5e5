"""Synthetic transmission DAGs and permuted-id copies of DAGs and packings for benchmarks
(shared by the benchmark scripts)."""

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


# -- grain ids in random order (as users' files have them) ---------------------------------
# A permuted run shuffles the grains (rows) of a packing or DAG, keeps each grain's id, runs
# the same pipeline and checks, with ``same``, that the answers equal the unpermuted ones once
# mapped back: new grain k is old grain p[k].

def permutation(n, seed=7):
    """The random order of the permuted runs: new grain ``k`` is old grain ``p[k]``."""
    return np.random.default_rng(seed).permutation(n)


def inverse(p):
    """``inv[old] = new`` for a permutation ``p`` (new -> old)."""
    inv = np.empty(p.size, np.int64)
    inv[p] = np.arange(p.size)
    return inv


def permuted_dag(n, src, dst, floor, seed=7):
    """The same DAG with grain ids in random order; returns ``(p, src, dst, floor)``."""
    p = permutation(n, seed)
    inv = inverse(p)
    return p, inv[src], inv[dst], floor[p]


def permuted_packing(pk, K=None, seed=7):
    """``pk`` (and its contacts ``K``) with grain rows and contact rows in random order.

    Each grain keeps its id (its original index when ``pk`` had none); a contact's grains
    are renumbered, its attributes travel with it (``"sender"`` renumbered too; vectors
    are flipped by :class:`granet.Contacts` where a pair's order flips). Returns
    ``(p, pk2, K2)``: new grain ``k`` is old grain ``p[k]``.
    """
    import granet as gn

    p = permutation(pk.n, seed)
    inv = inverse(p)
    ids = np.arange(pk.n) if pk.ids is None else np.asarray(pk.ids)
    pk2 = gn.Packing(np.asarray(pk.centres)[p], np.asarray(pk.radii)[p], weights=np.asarray(pk.weights)[p],
                     ids=ids[p], box=pk.box, down=pk.down, on_floor=np.asarray(pk.on_floor)[p])
    if K is None:
        return p, pk2, None
    rows = permutation(K.n_pairs, seed + 1)
    attrs = {k: (inv[np.asarray(v)[rows]] if k == "sender" else np.asarray(v)[rows]) for k, v in K.attrs.items()}
    K2 = type(K)(pk.n, inv[np.asarray(K.pairs)[rows]], attrs=attrs, packing=pk2)
    return p, pk2, K2


def same_pairs(a, b, p):
    """True when the (M, 2) pair sets ``a`` (old ids) and ``b`` (new ids) agree after mapping."""
    def keys(x, n):
        x = np.sort(np.asarray(x, np.int64), axis=1)
        return np.sort(x[:, 0] * n + x[:, 1])
    n = p.size
    return a.shape == b.shape and np.array_equal(keys(a, n), keys(p[np.asarray(b, np.int64)], n))


def same(a, b, p=None, rtol=1e-12):
    """True when ``b`` (per new grain) equals ``a`` (per old grain) mapped through ``p``:
    exactly for integers and booleans, to ``rtol`` for floats (a different summation
    order changes the last bits)."""
    a, b = np.asarray(a), np.asarray(b)
    if p is not None:
        a = a[p]
    if a.shape != b.shape:
        return False
    if a.dtype.kind == "f" or b.dtype.kind == "f":
        return bool(np.allclose(b, a, rtol=rtol, atol=rtol * max(float(np.nanmax(np.abs(a), initial=0)), 1e-300),
                                equal_nan=True))
    return bool(np.array_equal(a, b))
