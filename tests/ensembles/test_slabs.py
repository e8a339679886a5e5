"""Slab-streamed propagation (granet.ensembles.propagate_slabs): the weights of the whole
DAG, solved slab by slab, equal a direct solve; on a 2-worker LocalCluster at 10^6 grains."""

import time
import warnings

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given, settings, strategies as st
from scipy.sparse.linalg import spsolve_triangular

import granet as gn
from granet.ensembles import Slabs, propagate_slabs, slab_labels


def direct_solve(n, src, dst, q, b):
    """w = b + Qᵀw by a dense solve of (I - Qᵀ) w = b (independent of granet)."""
    A = np.eye(n)
    np.add.at(A, (dst, src), -q)
    return np.linalg.solve(A, b)


def close(a, b, rtol=1e-12):
    a, b = np.asarray(a), np.asarray(b)
    scale = max(float(np.max(np.abs(b), initial=0.0)), 1e-300)
    return np.allclose(a, b, rtol=rtol, atol=rtol * scale)


def deposition_like(n, seed=0):
    """The 2D deposition-like DAG of benchmarks/_dags.py: rows of width √n, each grain on ~2
    grains of the row below (periodic sides, 5 % single supports), floor = the bottom row."""
    g = np.random.default_rng(seed)
    width = int(round(np.sqrt(n)))
    depth = n // width
    n = width * depth
    upper = np.arange(width, n)
    col, row = upper % width, upper // width
    left = (row - 1) * width + (col + g.integers(-1, 1, col.size)) % width
    right = (row - 1) * width + (left % width + 1) % width
    single = g.random(col.size) < 0.05
    src = np.concatenate([upper, upper[~single]])
    dst = np.concatenate([left, right[~single]])
    q = g.random(src.size) + 0.1
    q = q / np.bincount(src, q, minlength=n)[src]
    floor = np.zeros(n, bool)
    floor[:width] = True
    return n, src, dst, q, floor


def permuted(n, src, dst, floor, seed=7):
    """New grain k is old grain p[k]."""
    p = np.random.default_rng(seed).permutation(n)
    inv = np.empty(n, np.int64)
    inv[p] = np.arange(n)
    return p, inv[src], inv[dst], floor[p]


# -- small cases, checkable by hand ----------------------------------------------------------

def chain(n=6):
    return gn.Transmission.from_arrays(n, np.arange(n - 1), np.arange(1, n), np.ones(n - 1))


@pytest.mark.parametrize("slabs", [1, 2, 3, 6])
def test_chain_split_across_slabs(slabs):
    # grain k carries the k grains above it and itself: w_k = k + 1, all of it to the floor at the end
    res = propagate_slabs(chain(), slabs=slabs)
    assert res.weights.tolist() == [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]
    assert res.floor.tolist() == [0, 0, 0, 0, 0, 6.0] and res.unsupported.sum() == 0
    assert res.method == "slabs" and res.conservation_error == 0


def test_chain_boundaries_carry_one_value():
    S = Slabs(chain(), 3)
    assert S.labels.tolist() == [0, 0, 1, 1, 2, 2]
    assert S.boundary.tolist() == [[0, 1, 0], [0, 0, 1], [0, 0, 0]]


def test_slab_with_no_grains():
    # labels skipping slab 1, and more slabs than levels: empty slabs pass nothing on
    T = chain(4)
    assert propagate_slabs(T, slabs=np.array([0, 0, 2, 2])).weights.tolist() == [1, 2, 3, 4]
    S = Slabs(T, 9)
    assert sum(g.size == 0 for g in S.grains) == 5
    assert S.propagate().weights.tolist() == [1, 2, 3, 4]


def test_one_slab_is_the_whole_dag():
    T = gn.Transmission.from_arrays(3, [0, 0, 1], [1, 2, 2], [0.5, 0.5, 1.0])
    S = Slabs(T, 1)
    assert S.boundary.tolist() == [[0]]
    assert S.propagate().weights.tolist() == [1.0, 1.5, 3.0]


def test_sink_floor_share_load_and_w0():
    # 0 -> 1 (0.5), 0 -> 2 (0.5); 1 passes 0.3 to the floor and 0.7 to 3; 2 is a sink; 3 on the floor
    T = gn.Transmission.from_arrays(4, [0, 0, 1], [1, 2, 3], [0.5, 0.5, 0.7],
                                    on_floor=[False, True, False, True], floor_share=[0, 0.3, 0, 1])
    with pytest.warns(gn.GranetWarning, match="33.3% of the applied weight ends unsupported"):
        res = propagate_slabs(T, slabs=np.array([0, 1, 1, 2]), w0=[2.0, 1.0, 1.0, 1.0], load=[0, 0, 0, 1.0])
    w = [2.0, 2.0, 2.0, 1.0 + 1.0 + 0.7 * 2.0]
    assert np.allclose(res.weights, w, rtol=1e-15)
    assert np.allclose(res.floor, [0, 0.6, 0, w[3]], rtol=1e-15)
    assert res.unsupported.tolist() == [0, 0, 2.0, 0]
    assert np.isclose(res.floor_total + res.unsupported_total, 6.0, rtol=1e-15)


def test_strongly_connected_sets_in_one_slab():
    # 0 -> 1 <-> 2 -> 3: the set {1, 2} shares a level, hence a slab
    T = gn.Transmission.from_arrays(4, [0, 1, 2, 2], [1, 2, 1, 3], [1.0, 1.0, 0.5, 0.5], cycles="condense")
    got = propagate_slabs(T, slabs=3).weights
    assert close(got, direct_solve(4, np.array([0, 1, 2, 2]), np.array([1, 2, 1, 3]),
                                   np.array([1.0, 1.0, 0.5, 0.5]), np.ones(4)))


def test_height_slabs_on_a_packing_with_permuted_ids():
    pk, K = gn.generate.deposition(400, seed=3)
    T = gn.transmission(pk, K)  # oriented by height: every edge goes down
    ref = gn.propagate(T)
    for T2, p in ((T, np.arange(pk.n)), permuted_transmission(T)):
        res = propagate_slabs(T2, slabs=5, by="height")
        assert close(res.weights, ref.weights[p]) and close(res.floor, ref.floor[p])
        assert close(res.unsupported, ref.unsupported[p])


def permuted_transmission(T):
    n = T.n_grains
    p, src, dst, floor = permuted(n, np.asarray(T.senders), np.asarray(T.supporters), np.asarray(T.on_floor))
    pk = T.packing
    pk2 = gn.Packing(np.asarray(pk.centres)[p], np.asarray(pk.radii)[p], weights=np.asarray(pk.weights)[p],
                     box=pk.box, down=pk.down, on_floor=np.asarray(pk.on_floor)[p])
    return gn.Transmission.from_arrays(n, src, dst, T.fractions, on_floor=floor, packing=pk2), p


def test_bad_input_is_named():
    T = chain(4)
    with pytest.raises(gn.InputError, match="edge grain 1 -> grain 2 goes from slab 1 up to slab 0"):
        Slabs(T, np.array([0, 1, 0, 1]))
    with pytest.raises(gn.InputError, match="one integer slab number per grain"):
        Slabs(T, np.array([0, 1]))
    with pytest.raises(gn.InputError, match="must be >= 0"):
        Slabs(T, np.array([-1, 0, 0, 0]))
    with pytest.raises(gn.InputError, match="slabs"):
        Slabs(T, 0)
    with pytest.raises(gn.InputError, match="by"):
        Slabs(T, 2, by="depth")
    with pytest.raises(gn.InputError, match="needs a transmission with a packing"):
        Slabs(T, 2, by="height")
    with pytest.raises(gn.InputError, match="client must be a dask.distributed.Client"):
        Slabs(T, 2, client="tcp://nowhere")
    with pytest.raises(gn.InputError, match="non-linear"):
        Slabs(gn.transmission(*gn.generate.deposition(30, seed=0), nonlinear=True,
                              rule=lambda s, d, w, pk: np.ones(len(s))), 2)


def test_empty_transmission():
    T = gn.Transmission.from_arrays(0, [], [], [])
    assert propagate_slabs(T, slabs=2).weights.size == 0


def test_slab_labels_balance_and_follow_the_levels():
    n, src, dst, q, floor = deposition_like(10_000)
    T = gn.Transmission.from_arrays(n, src, dst, q, on_floor=floor)
    lab = slab_labels(T, 4)
    assert np.all(np.diff(lab[np.argsort(T.levels, kind="stable")]) >= 0)  # monotone in level
    assert np.all(lab[src] <= lab[dst])
    sizes = np.bincount(lab, minlength=4)
    assert sizes.min() > 0.15 * n


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 40), st.integers(1, 7), st.floats(0.0, 1.0), st.integers(0, 2**31 - 1))
def test_random_dags_equal_a_dense_solve(n, slabs, density, seed):
    g = np.random.default_rng(seed)
    # edges j -> i with i > j in a hidden order, ids then permuted
    a, b = np.triu_indices(n, 1)
    keep = g.random(a.size) < density * 4 / max(n, 1)
    src, dst = a[keep], b[keep]
    share = np.where(g.random(n) < 0.3, g.random(n), 0.0)
    share[np.bincount(src, minlength=n) == 0] = np.where(g.random(n) < 0.8, 1.0, 0.0)[
        np.bincount(src, minlength=n) == 0]  # most grains without supports on the floor, some sinks
    q = g.random(src.size) + 0.05
    q = q / np.bincount(src, q, minlength=n)[src] * (1 - share[src])
    p = g.permutation(n)
    inv = np.empty(n, np.int64)
    inv[p] = np.arange(n)
    src, dst, share = inv[src], inv[dst], share[p]
    w0 = g.exponential(1.0, n)
    T = gn.Transmission.from_arrays(n, src, dst, q, on_floor=share > 0, floor_share=share)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", gn.GranetWarning)  # many sinks: the >5 % warning
        res = propagate_slabs(T, slabs=slabs, w0=w0)
    w = direct_solve(n, src, dst, q, w0)
    assert close(res.weights, w, 1e-10)
    assert close(res.floor, w * share, 1e-10)
    sink = (share == 0) & (np.bincount(src, minlength=n) == 0)
    assert close(res.unsupported, np.where(sink, w, 0.0), 1e-10)
    assert np.isclose(res.floor_total + res.unsupported_total, w0.sum(), rtol=1e-9)


def test_serial_and_triangular_solve_agree_at_2e5():
    # an independent reference: scipy's triangular solve in the DAG's row order
    n, src, dst, q, floor = deposition_like(200_000)
    T = gn.Transmission.from_arrays(n, src, dst, q, on_floor=floor)
    A = (sp.identity(n, format="csr") - sp.csr_matrix((q, (dst, src)), shape=(n, n))).tocsr()
    ref = spsolve_triangular(A, np.ones(n), lower=False)  # ids follow the geometry: dst < src
    assert close(propagate_slabs(T, slabs=4).weights, ref)


# -- on Dask: 10^6 grains, ids permuted ----------------------------------------------------------

def test_million_grains_on_two_workers_equal_direct(cluster):
    n, src, dst, q, floor = deposition_like(1_000_000)
    p, src, dst, floor = permuted(n, src, dst, floor)
    T = gn.Transmission.from_arrays(n, src, dst, q, on_floor=floor)
    ref = gn.propagate(T)
    t0 = time.perf_counter()
    S = Slabs(T, 4, client=cluster)
    assert len({w[0] for w in S._workers}) == 2  # both workers hold slabs
    res = S.propagate()
    print(f"10^6 grains, 4 slabs on 2 workers: {time.perf_counter() - t0:.1f} s")
    assert close(res.weights, ref.weights) and close(res.floor, ref.floor)
    assert close(res.unsupported, ref.unsupported)
    assert abs(res.floor_total - ref.floor_total) <= 1e-12 * ref.floor_total
    assert res.conservation_error < 1e-12
    # a second right-hand side on the same slabs, against the direct solve
    w0 = np.random.default_rng(1).exponential(1.0, n)
    assert close(S.propagate(w0=w0).weights, gn.propagate(T, w0=w0).weights)
    assert S.boundary.sum() < 0.05 * n  # only the boundary inflows travel


def test_small_cases_and_ordered_ids_on_the_cluster(cluster):
    T = chain(4)
    S = Slabs(T, 9, client=cluster)  # five empty slabs, on both workers
    assert S.propagate().weights.tolist() == [1, 2, 3, 4]
    assert propagate_slabs(T, slabs=np.array([0, 0, 2, 2]), client=cluster).weights.tolist() == [1, 2, 3, 4]
    n, src, dst, q, floor = deposition_like(200_000)  # ids as generated
    T = gn.Transmission.from_arrays(n, src, dst, q, on_floor=floor)
    ref = gn.propagate(T)
    res = propagate_slabs(T, slabs=3, client=cluster)
    assert close(res.weights, ref.weights) and close(res.floor, ref.floor)
