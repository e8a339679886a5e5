"""Compact transmissions (``compact=True``: int32 indices, one copy of the edges; ``float32=True``
fractions) give the default transmission's results: the same edges, order, levels, weights
(bit for bit with float64 fractions) and layering, on ids as generated and permuted."""

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import granet as gn


def rows_dag(width, depth, seed=0, permute=False, with_map=False):
    """Grains in rows of ``width`` (row 0 on the floor); each grain above rests on one or two
    grains of the row below (periodic); random fractions summing to 1 per row. With
    ``permute`` grain ids and edges in random order. ``with_map``: also the neighbour map C
    (the edges and each grain's right neighbour in its row) and the top row."""
    g = np.random.default_rng(seed)
    n = width * depth
    up = np.arange(width, n)
    col, row = up % width, up // width
    left = (row - 1) * width + (col + g.integers(-1, 1, up.size)) % width
    right = (row - 1) * width + (left % width + 1) % width
    two = g.random(up.size) < 0.9
    src, dst = np.r_[up, up[two]], np.r_[left, right[two]]
    q = g.random(src.size) + 0.1
    q /= np.bincount(src, q, minlength=n)[src]
    floor = np.zeros(n, bool)
    floor[:width] = True
    inv = np.arange(n)
    if permute:
        p = g.permutation(n)
        inv = np.empty(n, np.int64)
        inv[p] = np.arange(n)  # old grain -> new id
        src, dst, floor = inv[src], inv[dst], floor[p]
        e = g.permutation(src.size)
        src, dst, q = src[e], dst[e], q[e]
    if not with_map:
        return n, src, dst, q, floor
    a = np.arange(n)
    side = (a // width) * width + (a % width + 1) % width
    pairs = np.vstack([np.column_stack([src, dst]), np.column_stack([inv[a], inv[side]])])
    return n, src, dst, q, floor, gn.Neighbours(n, pairs), inv[np.arange(n - width, n)]


SIZES = [(12, 9), (250, 200)]  # the second: more than 2**16 edges (the compiled checks and CSR)


@pytest.mark.parametrize("width,depth", SIZES)
@pytest.mark.parametrize("permute", [False, True])
@pytest.mark.parametrize("ids", [np.int64, np.int32])
def test_compact_transmission_equals_the_default_one(width, depth, permute, ids):
    n, src, dst, q, floor = rows_dag(width, depth, seed=width, permute=permute)
    T0 = gn.Transmission.from_arrays(n, src, dst, q, on_floor=floor)
    T1 = gn.Transmission.from_arrays(n, src.astype(ids), dst.astype(ids), q, on_floor=floor, compact=True)
    assert T1.compact and not T0.compact
    for name in ("indptr", "supporters", "senders", "levels", "topological_order"):
        a, b = np.asarray(getattr(T0, name)), np.asarray(getattr(T1, name))
        assert b.dtype == np.int32 and a.dtype == np.int64, name
        np.testing.assert_array_equal(b, a, err_msg=name)
    np.testing.assert_array_equal(T1.fractions, T0.fractions)
    assert T1.fractions.dtype == np.float64 and T1.fraction_dtype == np.float64
    np.testing.assert_array_equal(T1.supports, T0.supports)
    ptr0, s0 = T0.receive_csr()
    ptr1, s1 = T1.receive_csr()
    assert s1.dtype == np.int32
    np.testing.assert_array_equal(ptr1, ptr0)
    np.testing.assert_array_equal(s1, s0)
    g = np.random.default_rng(3)
    for w0 in (None, g.exponential(1.0, n), g.exponential(1.0, n)):  # first, repeated sweeps
        r0, r1 = gn.propagate(T0, w0=w0), gn.propagate(T1, w0=w0)
        np.testing.assert_array_equal(r1.weights, r0.weights)  # bit for bit
        np.testing.assert_array_equal(r1.forces, r0.forces)
    # the weights against an independent sparse solve of (I - Q^T) w = w0
    import scipy.sparse as sp
    from scipy.sparse.linalg import spsolve

    Q = sp.csr_matrix((q, (src, dst)), shape=(n, n))
    ref = spsolve((sp.identity(n) - Q.T).tocsc(), np.ones(n))
    np.testing.assert_allclose(gn.propagate(T1).weights, ref, rtol=1e-10)


@pytest.mark.parametrize("width,depth", SIZES)
def test_compact_layering_equals_the_default_one(width, depth):
    for permute in (False, True):
        n, src, dst, q, floor, C, S = rows_dag(width, depth, seed=depth, permute=permute, with_map=True)
        T0 = gn.Transmission.from_arrays(n, src, dst, q, on_floor=floor)
        T1 = gn.Transmission.from_arrays(n, src, dst, q, on_floor=floor, compact=True)
        l0, l1 = gn.layers(C, T0, load_set=S), gn.layers(C, T1, load_set=S)
        assert l1.layer.dtype == l1.element.dtype == l1.element_edges.dtype == np.int32
        for name in ("layer", "element", "element_edges", "n_plus", "n_minus", "element_size",
                     "element_layer", "unreached"):
            np.testing.assert_array_equal(getattr(l1, name), getattr(l0, name), err_msg=name)
        assert l1.report.equals(l0.report)


@settings(max_examples=30, deadline=None)
@given(st.integers(2, 9), st.integers(1, 9), st.integers(0, 2**31 - 1), st.booleans())
def test_compact_equals_default_on_small_random_dags(width, depth, seed, permute):
    n, src, dst, q, floor, C, S = rows_dag(width, depth, seed=seed, permute=permute, with_map=True)
    src, dst = src.astype(np.int64), dst.astype(np.int64)
    T0 = gn.Transmission.from_arrays(n, src, dst, q, on_floor=floor)
    T1 = gn.Transmission.from_arrays(n, src, dst, q, on_floor=floor, compact=True)
    np.testing.assert_array_equal(T1.topological_order, T0.topological_order)
    np.testing.assert_array_equal(gn.propagate(T1).weights, gn.propagate(T0).weights)
    np.testing.assert_array_equal(gn.layers(C, T1, load_set=S).element, gn.layers(C, T0, load_set=S).element)


def test_compact_transmission_reads_int32_memory_maps_in_place(tmp_path):
    n, src, dst, q, floor = rows_dag(250, 200, seed=5)
    arrays = {"s": src.astype(np.int32), "d": dst.astype(np.int32), "q": q.astype(np.float32)}
    mm = {}
    for k, a in arrays.items():
        np.save(tmp_path / f"{k}.npy", a)
        mm[k] = np.load(tmp_path / f"{k}.npy", mmap_mode="r")
    from granet.transmissions._csr import edge_arrays

    got = edge_arrays(mm["s"], mm["d"], mm["q"], compact=True)
    assert all(np.shares_memory(a, b) for a, b in zip(got, (mm["s"], mm["d"], mm["q"])))
    T = gn.Transmission.from_arrays(n, mm["s"], mm["d"], mm["q"], on_floor=floor, compact=True, float32=True)
    T0 = gn.Transmission.from_arrays(n, src, dst, q.astype(np.float32).astype(np.float64), on_floor=floor)
    np.testing.assert_array_equal(T.fractions, T0.fractions.astype(np.float32))
    # float32 fractions are swept in float64: the weights of the float64 transmission holding
    # the same (rounded) values, bit for bit (T0's rows are off 1 by the rounding, which its
    # float64 conservation check, unlike T's, does not allow for)
    np.testing.assert_array_equal(gn.propagate(T).weights, gn.propagate(T0, check=False).weights)


def test_compact_keeps_the_checks():
    with pytest.raises(gn.InputError, match="more than once"):
        gn.Transmission.from_arrays(3, [2, 2], [1, 1], [0.5, 0.5], compact=True)
    with pytest.raises(gn.CycleError):
        gn.Transmission.from_arrays(2, [0, 1], [1, 0], [1.0, 1.0], compact=True)
    with pytest.raises(gn.InputError, match="float32"):
        gn.Transmission(2, [1], [0], None, nonlinear=True, float32=True)


def test_compact_layering_still_refuses_a_map_without_the_transmissions():
    n, src, dst, q, floor, C, S = rows_dag(12, 9, seed=2, with_map=True)
    T = gn.Transmission.from_arrays(n, src, dst, q, on_floor=floor, compact=True)
    # C without the transmissions (each row's horizontal pairs only): the top row is layer 0,
    # nothing else is reached, and its transmissions go to unreached grains
    a = np.arange(n)
    rows = gn.Neighbours(n, np.column_stack([a, (a // 12) * 12 + (a % 12 + 1) % 12]))
    with pytest.raises(gn.LayeringError, match="goes from layer"):
        gn.layers(rows, T, load_set=S)
