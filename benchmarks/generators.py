"""Generator speed: sequential deposition in 2D and 3D against a KD-tree build, in one run.

    python benchmarks/generators.py [--n2 100000] [--n3 100000] [--big] [--qmodel 1000]

For each deposition prints the wall time, the peak memory traced by tracemalloc
(numpy allocations made by granet; the numba kernel's own work arrays are O(N)
and show in the RSS), the process peak RSS, and the ratio to the baseline
measured in the same run: building a periodic ``scipy.spatial.cKDTree`` over
the final centres (and, for reference, ``granet.contacts`` on the result).
Targets: 10⁵ 2D grains well under a minute; ``--big`` runs 10⁶ 2D grains.
``--qmodel W`` also times a W × W 2D q-model lattice against a bare
``np.bincount`` row sweep. Small sizes (e.g. ``--n2 2000 --n3 2000``) run in
seconds.

Each packing and q-model DAG is then used a second time with its grain ids
randomly permuted (rows and ids shuffled, as users' files come): contacts and
the KD-tree on the permuted packing, transmission + propagation of the permuted
q-model; both ratios are printed and the answers are checked to equal the
unpermuted ones after mapping ids.
"""

import os
import argparse
import resource
import sys
import time
import tracemalloc
from pathlib import Path

os.environ.setdefault("GRANET_INTERPRET_SECONDS", "0")  # kernels compile at the warm-up (granet._jit)

import numpy as np
from scipy.spatial import cKDTree

import granet as gn
from granet.generate import deposition, qmodel

sys.path.insert(0, str(Path(__file__).parent))
from _dags import permuted_dag, permuted_packing, same, same_pairs  # noqa: E402


def peak_rss_mb():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def traced(f):
    tracemalloc.start()
    t0, c0 = time.perf_counter(), time.process_time()
    out = f()
    dt, cpu = time.perf_counter() - t0, time.process_time() - c0
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return out, dt, cpu, peak / 2**20


def best(f, repeat=3):
    t = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        t.append(time.perf_counter() - t0)
    return min(t)


def bench_deposition(n, dim):
    (pk, K), dt, cpu, peak = traced(lambda: deposition(n, dim=dim, seed=1, progress=False))
    box = np.r_[np.asarray(pk.box, float), 0.0]
    x = np.asarray(pk.centres)
    t_tree = best(lambda: cKDTree(x, boxsize=box))
    t_cont = best(lambda: gn.contacts(pk), repeat=1)
    print(f"\n== deposition {dim}D, N = {n:,} (box {pk.box.round(1).tolist()}, "
          f"{int(pk.on_floor.sum())} on floor, {K.n_pairs:,} supports)")
    print(f"granet deposition        {dt:9.3f} s    peak traced {peak:8.1f} MB   "
          f"{dt / n * 1e6:.2f} us/grain   (cpu {cpu:.3f} s; cpu << wall: a loaded machine)")
    print(f"baseline cKDTree build   {t_tree:9.4f} s    ratio deposition / KD-tree {dt / t_tree:8.1f}")
    print(f"granet.contacts(pk)      {t_cont:9.3f} s    ratio deposition / contacts {dt / t_cont:8.1f}")
    # the same packing with ids in random order: contacts against the KD-tree on the same rows
    p, pk2, _ = permuted_packing(pk)
    x2 = np.asarray(pk2.centres)
    t_tree2 = best(lambda: cKDTree(x2, boxsize=box))
    K0 = gn.contacts(pk)
    t0 = time.perf_counter()
    K2 = gn.contacts(pk2)
    t_cont2 = time.perf_counter() - t0
    print(f"ids permuted: cKDTree {t_tree2:.4f} s, contacts {t_cont2:.3f} s; ratio contacts / KD-tree "
          f"{t_cont2 / t_tree2:.1f} (ids as generated {t_cont / t_tree:.1f}); contacts equal after "
          f"mapping ids: {same_pairs(K0.pairs, K2.pairs, p)}")
    print(f"peak RSS so far          {peak_rss_mb():9.0f} MB")


def bench_qmodel(width):
    (pk, T), dt, cpu, peak = traced(lambda: qmodel(width, width, seed=1))
    t_prop = best(lambda: gn.propagate(T), repeat=1)
    src, dst, q = np.asarray(T.senders), np.asarray(T.supporters), np.asarray(T.fractions)

    def sweep():  # bare row-by-row bincount: the floor of any q-model solver
        w = np.ones(width * width).reshape(width, width)
        for k in range(width - 1):
            sl = slice(2 * k * width, 2 * (k + 1) * width)
            w[k + 1] += np.bincount(dst[sl] - (k + 1) * width, q[sl] * w[k, src[sl] - k * width],
                                    minlength=width)
        return w

    t_sweep = best(sweep, repeat=1)
    print(f"\n== qmodel 2D N=2, {width} x {width} = {width * width:,} sites")
    print(f"granet qmodel build      {dt:9.3f} s    peak traced {peak:8.1f} MB")
    print(f"granet propagate         {t_prop:9.3f} s    ratio to row sweep {t_prop / t_sweep:6.2f}")
    print(f"baseline row sweep       {t_sweep:9.3f} s    ratio build / sweep {dt / t_sweep:6.2f}")
    # the q-model DAG with ids in random order: transmission + propagation against the floor
    n = width * width
    floor = np.asarray(T.on_floor)
    p, s2, d2, f2 = permuted_dag(n, src, dst, floor)
    w1 = np.ones(n)
    runs = {}
    for tag, (a, b, fl) in {"as generated": (src, dst, floor), "ids permuted": (s2, d2, f2)}.items():
        t_floor = best(lambda: np.bincount(b, q * w1[a], minlength=n), repeat=5)
        t_first = best(lambda: gn.propagate(gn.Transmission.from_arrays(n, a, b, q, on_floor=fl)))
        Tp = gn.Transmission.from_arrays(n, a, b, q, on_floor=fl)
        runs[tag] = gn.propagate(Tp).weights
        t_rep = best(lambda: gn.propagate(Tp, w0=w1), repeat=5)
        print(f"{tag:>12}: from_arrays + first propagation {t_first:.3f} s, ratio to the bincount floor "
              f"{t_first / t_floor:.1f}; repeated propagation ratio {t_rep / t_floor:.2f}")
    print(f"weights equal after mapping ids: {same(runs['as generated'], runs['ids permuted'], p)}")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n2", type=int, default=100_000, help="2D grains (0: skip)")
    ap.add_argument("--n3", type=int, default=100_000, help="3D spheres (0: skip)")
    ap.add_argument("--big", action="store_true", help="also 10^6 2D grains")
    ap.add_argument("--qmodel", type=int, default=0, help="also a W x W q-model lattice")
    a = ap.parse_args()
    deposition(500, dim=2, seed=0)   # warm-up: load the compiled kernels
    deposition(500, dim=3, seed=0)
    if a.n2:
        bench_deposition(a.n2, 2)
    if a.n3:
        bench_deposition(a.n3, 3)
    if a.big:
        bench_deposition(1_000_000, 2)
    if a.qmodel:
        bench_qmodel(a.qmodel)


if __name__ == "__main__":
    main()
