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


# -- a 10⁸-grain DAG streamed to files ------------------------------------------------------
# The deposition-like DAG above, written by chunks of rows to NumPy ``.npy`` files (int32
# grain ids, float64 or float32 fractions) and its neighbour map C built from them as a CSR
# with int32 indices: no step holds more than a chunk of edges besides its output.

def deposition_like_files(n, folder, seed=0, float32=False, chunk_rows=None, permute=None):
    """The DAG of :func:`deposition_like` (same rule, drawn chunk by chunk: another DAG than
    ``deposition_like(n)`` for the same seed) written to ``folder`` as ``senders.npy``,
    ``supporters.npy`` (int32), ``fractions.npy`` (float64, or float32) and ``on_floor.npy``.
    Edges come grouped by chunk of rows (each chunk: left supports, then right ones). Returns
    ``(n, width, paths)`` with ``paths`` a dict of the four file names. ``permute``: a seed
    for grain ids in random order (as users' files have them); ``paths["ids"]`` then holds
    ``inv`` (int32, ``inv[old] = new``; new grain k is old grain :func:`permutation`
    ``(n, permute)[k]``)."""
    from pathlib import Path

    g = np.random.default_rng(seed)
    width = int(round(np.sqrt(n)))
    depth = n // width
    n = width * depth
    single = g.random(n - width) < 0.05  # of each grain above the bottom row: one support
    m = int(2 * (n - width) - single.sum())
    folder = Path(folder)
    paths = {k: folder / f"{k}.npy" for k in ("senders", "supporters", "fractions", "on_floor")}
    fdt = np.float32 if float32 else np.float64
    for k, dt, size in (("senders", np.int32, m), ("supporters", np.int32, m), ("fractions", fdt, m),
                        ("on_floor", np.bool_, n)):
        del_ = np.lib.format.open_memmap(paths[k], mode="w+", dtype=dt, shape=(size,))
        del del_  # the header written; the data go in by plain writes (no mapped pages)
    inv = None
    if permute is not None:
        paths["ids"] = folder / "ids.npy"
        p = permutation(n, permute)
        inv = np.empty(n, np.int32)
        inv[p] = np.arange(n, dtype=np.int32)
        del p
        np.save(paths["ids"], inv)
    floor = np.zeros(n, bool)
    floor[:width] = True
    _write(paths["on_floor"], 0, floor if inv is None else floor[permutation(n, permute)])
    del floor
    rows = chunk_rows or max(1, (1 << 22) // width)
    at = 0
    for r0 in range(1, depth, rows):
        r1 = min(depth, r0 + rows)
        upper = np.arange(r0 * width, r1 * width, dtype=np.int64)
        col = upper % width
        row = upper // width
        left = (row - 1) * width + (col + g.integers(-1, 1, col.size)) % width
        right = (row - 1) * width + (left % width + 1) % width
        one = single[upper - width]
        src = np.concatenate([upper, upper[~one]])
        dst = np.concatenate([left, right[~one]])
        q = g.random(src.size) + 0.1
        tot = np.bincount(src - upper[0], q, minlength=upper.size)
        q = q / tot[src - upper[0]]
        if inv is not None:
            src, dst = inv[src], inv[dst]
        _write(paths["senders"], at, src.astype(np.int32))
        _write(paths["supporters"], at, dst.astype(np.int32))
        _write(paths["fractions"], at, q.astype(fdt))
        at += src.size
    assert at == m
    return n, width, paths


def _write(path, start, a):
    """Write ``a`` into the ``.npy`` file at element ``start`` of its data."""
    mm = np.load(path, mmap_mode="r")
    offset = mm.offset  # the header's length
    del mm
    with open(path, "r+b") as fh:
        fh.seek(offset + start * a.dtype.itemsize)
        a.tofile(fh)


def neighbour_csr(n, width, src, dst, chunk=1 << 24, inv=None):
    """The neighbour map C of :func:`benchmarks.propagation.neighbours_of` (the
    transmission pairs plus each grain's horizontal neighbours in its row, periodic) as a
    :class:`granet.Neighbours` holding only its CSR (int32 indices, int8 ones), built from
    the edge arrays (memory maps) read by chunks. ``inv``: the ids of
    :func:`deposition_like_files` with ``permute`` (``inv[old] = new``)."""
    import scipy.sparse as sp

    import granet as gn

    m = len(src)
    nnz = 2 * m + 2 * n
    it = np.int32 if nnz < 2**31 else np.int64
    deg = np.zeros(n + 1, it)
    for a in range(0, m, chunk):
        _count(np.asarray(src[a:a + chunk]), np.asarray(dst[a:a + chunk]), deg)
    deg[1:] += 2  # horizontal neighbours, left and right
    ptr = np.cumsum(deg, dtype=it)  # deg[0] = 0: ptr[i] is the start of row i
    del deg
    fill = ptr[:-1].copy()
    idx = np.empty(nnz, it)
    for a in range(0, m, chunk):
        _fill(np.asarray(src[a:a + chunk]), np.asarray(dst[a:a + chunk]), fill, idx)
    _fill_rows(width, fill, idx, ptr, np.zeros(0, np.int32) if inv is None else np.asarray(inv))
    del fill
    mat = sp.csr_matrix((np.ones(nnz, np.int8), idx, ptr), shape=(n, n))
    return gn.Neighbours.from_csr(mat)


def _kernels():
    import numba

    global _count, _fill, _fill_rows

    @numba.njit(cache=True)
    def _count(src, dst, deg):
        for e in range(src.size):
            deg[src[e] + 1] += 1
            deg[dst[e] + 1] += 1

    @numba.njit(cache=True)
    def _fill(src, dst, fill, idx):
        for e in range(src.size):
            j, i = src[e], dst[e]
            idx[fill[j]] = i
            fill[j] += 1
            idx[fill[i]] = j
            fill[i] += 1

    @numba.njit(cache=True)
    def _fill_rows(width, fill, idx, ptr, inv):
        n = fill.size
        for a0 in range(n):  # the horizontal pair (a, right of a), both ways
            b0 = (a0 // width) * width + (a0 % width + 1) % width
            a, b = (inv[a0], inv[b0]) if inv.size else (a0, b0)
            idx[fill[a]] = b
            fill[a] += 1
            idx[fill[b]] = a
            fill[b] += 1
        for a in range(n):  # rows sorted (insertion sort: ~6 entries)
            for k in range(ptr[a] + 1, ptr[a + 1]):
                key = idx[k]
                c = k - 1
                while c >= ptr[a] and idx[c] > key:
                    idx[c + 1] = idx[c]
                    c -= 1
                idx[c + 1] = key


_kernels()
