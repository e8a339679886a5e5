"""Propagation and layering speed against their floors, in one run.

    python benchmarks/propagation.py [--n 1000000] [--nx 200000] [--big]

Prints, for a deposition-like 2D DAG (≈2 supports per grain):

- the memory floor: one vectorised scatter-add over all edges,
  ``np.bincount(dst, q * w[src])``;
- repeated propagation on the same network (new w0) / floor (target ≤ 1.0);
- transmission from edge arrays + first propagation / floor (target ≤ 10; ≤ 8 with
  permuted ids);
- a plain networkx implementation (topological_sort + loop) / granet at ``--nx``
  grains (target ≥ 100);
- layering / ``scipy.sparse.csgraph.breadth_first_order`` on the same C (target ≤ 3);
- peak resident memory; with ``--big`` the same at 10⁷ grains.

Every measurement runs twice: grain ids as generated (row by row, almost in
topological order) and randomly permuted (as in users' files: LAMMPS atom ids,
photoelastic ids, CSV rows). Then a DAG with planted strongly connected sets
(force-oriented data: ~1 % of the grains in 2- and 3-grain cycles) is timed
against the acyclic sweep of the same size (targets, issue 17: repeated
propagation <= 1.0 x its floor with ids ordered or permuted; from_arrays + first
on permuted ids <= 8 x).

Measured (2026-12-22, branch propspeed; 2 cores shared with other jobs, load
average 6-9, so the CPU-time ratios are the figures to read; --nx 0; N = 10^6,
E = 1.95*10^6; min over repeats, floor and granet interleaved in one process):

==============================  ==================  ====================
                                before (main)       after
==============================  ==================  ====================
repeated, ordered ids           1.63-1.79 x (CPU)   0.92-1.10 x (CPU)
repeated, permuted ids          0.64-1.00 x         0.60-0.70 x
from_arrays + first, permuted   12.9-18.9 x         7.8-8.7 x
from_arrays + first, ordered    9.5-10.0 x          9.3-14 x (noisy)
==============================  ==================  ====================

Where the time goes after (permuted, CPU, one call at load ~6): sender_csr
50-60 ms, kahn_rows 65-75 ms, first sweep (sweep_rows) 12-15 ms, Python-side
checks, report tables and plan ~20 ms, against a floor of 15-19 ms. Each compiled
stage is bound by random memory accesses over ~2 edges per grain: the CSR scatter
(bucketed two-pass, 16-byte records) by its in-degree counters, Kahn's FIFO sort by
one state line per edge (prefetched a few grains ahead with llvm.prefetch). The
ordered repeated sweep is at about 0.9 x the floor by itself (the summation order
of Kahn's topological order, interleaving the rows level by level, must be kept for
bit-identical weights; a sweep by descending id would take ~0.7 x but rounds
differently); w0's copy and finiteness check (one compiled pass) and the
conservation sum add ~0.13 x.

Re-measured quiet (2026-12-22 01:18, load ~1, this script, before = 15f1fd8, after =
the merge of propspeed; floors 7.2-7.5 ms ordered, 14-16 ms permuted, both faster on
this machine than the 32 ms of earlier sessions, so older ratios are not comparable):

==============================  =================  =================
                                before             after
==============================  =================  =================
repeated, ordered ids           12.4 ms, 1.72 x    7.45 ms, 0.99 x
repeated, permuted ids          13.0 ms, 0.82 x    11.2 ms, 0.79 x
from_arrays + first, permuted   306 ms, 19.3 x     158 ms, 11.2 x
from_arrays + first, ordered    81 ms, 11.3 x      101 ms, 13.5 x
==============================  =================  =================

The ordered build's 81 -> 101 ms is the benchmark's noise, not a regression: in
isolation (7 repeats, CPU) it is 70.3 ms before and 67.7 ms after. The permuted build
is 1.9 x faster but, against this machine's faster floor, 11.2 x rather than <= 8 x.

The largest single gain: kernels no longer allocate their big arrays in numba (whose
allocator gets no transparent huge pages: ~0.7 ms of page faults per MB at first
touch, against ~0.1 ms for numpy's), see ``granet._jit.empty``.

Re-measured 2026-12-23 (branch buildspeed; 2 cores shared with a mutation run and
test jobs, load average 4-6: read the CPU-time ratios; this script, --nx 0, two
alternating runs of each; before = main at 1d8e036, after = buildspeed):

==============================  ==================  ==================
CPU-time ratio to the floor     before              after
==============================  ==================  ==================
repeated, ordered ids           1.05, 1.05 x        1.07, 1.08 x
repeated, permuted ids          0.69, 0.77 x        0.70, 0.73 x
from_arrays + first, permuted   10.0, 10.7 x        7.9, 8.4 x
from_arrays + first, ordered    13.0, 15.3 x        12.1, 12.8 x
==============================  ==================  ==================

(floors in those runs: 7-11 ms ordered, 19-24 ms permuted; the ordered repeated sweep
is the same code before and after, 7.4-7.6 ms when its floor was 6.9-7.6 ms.) In CPU
time, min of 12 calls alternating with the floor (min 14-17 ms) in one process per
version, permuted: 141-162 ms before (min/min ratio 9.7-10.4 x), 120-122 ms after
(8.2-8.6 x). Where it goes after (``benchmarks/stages.py``, median of 7, load 4.5-7):
Kahn's sort with the first sweep 57-70 ms, sender_csr 45-47 ms, the compiled edge
check with the CSR's counting 8-18 ms, Python-side report, plan and checks ~10 ms
(before: Kahn's sort with the row copy 64-78 ms, sender_csr 63-81 ms, first sweep
8-17 ms, numpy checks ~6 ms). What changed, each measured on its own (commit messages):

- the first sweep is done inside Kahn's sort (a grain's weight is final when it is
  popped; the additions are those of every later sweep, in the same order, so the
  weights agree bit for bit), and the rows are no longer copied into topological
  order: the relabelled CSR is built, prefetching, by the first sweep that needs it
  (the sort's weights serve a first ``propagate(T)`` with T's own w0 and no load);
- one compiled pass checks large edge arrays (range, self-loops, finite non-negative
  fractions) and counts the CSR's rows and in-degrees, instead of seven numpy passes
  and a counting pass (whatever it refuses goes through the old checks and messages);
- Kahn's sorts (both) without branches on the level and the queue;
- in-degree, level and weight of a grain in one 16-byte record;
- senders made only when asked for (the CSR's row numbers), supports computed once.

Tried and dropped: other prefetch distances in Kahn's sort (flat within 2 ms);
interleaving each edge's supporter and fraction in one record for Kahn (-4 ms there,
+4 ms to write it in the CSR build). Still above 8 x on a quiet machine, where the
floor is faster (14-16 ms: 8 x is ~120 ms): both compiled stages are bound by random
accesses and memory traffic (the CSR build moves ~300 MB; Kahn's sort touches a row
pointer, a row, its fractions and ~2 records per grain at random).

Quiet, after the merge (2026-12-23 15:24, load ~0.8, every other job paused; this
script, --nx 0, two runs; floors 6.4-6.5 ms ordered, 14.7 ms permuted):

==============================  ===================================
                                two runs
==============================  ===================================
repeated, ordered ids           7.62 ms, 1.19 x; 7.42 ms, 1.15 x
repeated, permuted ids          11.2 ms, 0.76 x; 10.4 ms, 0.71 x
from_arrays + first, permuted   124 ms, 8.43 x; 127 ms, 8.68 x
from_arrays + first, ordered    76 ms, 11.9 x; 81 ms, 12.5 x
layering, permuted ids          1.04 x breadth_first_order
==============================  ===================================

Neither issue-17 bound holds quietly: permuted from_arrays + first is 8.4-8.7 x (<= 8
wanted), and the ordered repeated sweep, unchanged code at 7.4-7.6 ms as on 22
December, is 1.15-1.19 x because this run's ordered floor was faster (6.4 ms against
7.2-7.5 ms then; 0.99 x on 22 December).

2026-12-23 evening (commits dc309cc..f7aad0a), each change measured against the code
before it in alternating processes with every other job paused (min of 9 CPU times):

- ids that follow the geometry keep ids as the targets of the rows put in topological
  order (``_plan.relabel(ranks=False)``, one push pass: no gather of w0 and scatter of w
  through the order): the ordered repeated sweep 1.06-1.15 x -> 0.88-0.92 x. Tried and
  dropped: int32 rows and ranks (slower here: 6.9-7.6 ms against 6.4-7.0 ms), writing
  the weights out inside the ranked sweep (random stores among the pushes: permuted
  9.9-10.9 -> 11.2-13.4 ms), a 32-byte Kahn record holding the row bounds (no gain:
  the row pointers are prefetched well already);
- ``TransmissionReport`` tables made when first read (~5 ms of DataFrames and the
  row-sum check per build): 107 -> 101 ms permuted;
- ``sender_csr`` counts each bucket's rows in cache after the bucket scatter, and the
  edge check counts per bucket, instead of one counter per sender touched at random:
  valid_edges + sender_csr 47-52 -> 34 ms, from_arrays + first 107-110 -> 94 ms;
- ordered ids take the compiled check's counts and the direct row fill too (no
  permutation and two gathers), Kahn's sort reusing the in-degrees: ordered
  from_arrays + first 69-80 -> 47-62 ms (this process's allocation history moves it:
  after the 2*10^4-grain warm-up it is 10-20 ms slower than in a fresh process);
- the sweep overwrites a second copy of w0 made in the same pass as the first.

Quiet (other jobs paused), this script, --nx 0, three runs on f7aad0a (floors 7.4-7.8
ms ordered, 16.4-19.8 ms permuted):

==============================  =================================================
                                three runs
==============================  =================================================
repeated, ordered ids           6.43 ms 0.87 x; 6.56 ms 0.84 x; 6.43 ms 0.85 x
repeated, permuted ids          11.4 ms 0.70 x; 11.6 ms 0.71 x; 12.6 ms 0.64 x
from_arrays + first, permuted   115 ms 7.00 x; 117 ms 7.13 x; 122 ms 6.14 x
from_arrays + first, ordered    66.7 ms 8.99 x; 71.2 ms 9.13 x; 72.1 ms 9.54 x
layering, permuted ids          1.14, 1.28, 1.28 x breadth_first_order
layering, ordered ids           2.35, 2.06, 2.00 x
==============================  =================================================

Two earlier quiet runs on d081022 (before the last change): ordered repeated 0.90 and
1.00 x, permuted from_arrays + first 7.42 and 7.37 x; the ordered repeated ratio is
the tightest (a 6-7 ms measure that moves by 10 % between runs).
"""

import os
import argparse
import resource
import sys
import time
import warnings
from pathlib import Path

os.environ.setdefault("GRANET_INTERPRET_SECONDS", "0")  # kernels compile at the warm-up (granet._jit)

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import breadth_first_order

sys.path.insert(0, str(Path(__file__).parent))
import granet as gn  # noqa: E402
from _dags import deposition_like, permuted_dag, same  # noqa: E402


def best(f, repeat=5):
    return best_both(f, repeat)[0]


def best_both(f, repeat=5):
    """Best wall and best thread (CPU) time of ``repeat`` calls: on a loaded machine the
    CPU times of this process are the steadier measure."""
    t, c = [], []
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.thread_time()
        f()
        t.append(time.perf_counter() - t0)
        c.append(time.thread_time() - c0)
    return min(t), min(c)


def peak_mb():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def networkx_propagate(n, src, dst, q, w0):
    import networkx as nx

    g = nx.DiGraph()
    g.add_nodes_from(range(n))
    g.add_weighted_edges_from(zip(src.tolist(), dst.tolist(), q.tolist()))
    w = dict(enumerate(w0.tolist()))
    for j in nx.topological_sort(g):
        for i, d in g[j].items():
            w[i] += d["weight"] * w[j]
    return w


def neighbours_of(n, src, dst):
    """C: the transmission pairs plus horizontal neighbours in each row."""
    width = int(round(np.sqrt(n)))
    a = np.arange(n)
    horiz = np.column_stack([a, (a // width) * width + (a % width + 1) % width])
    return gn.Neighbours(n, np.vstack([np.column_stack([src, dst]), horiz]))


def with_cycles(n, src, dst, frac=0.01, seed=3):
    """Plant 2-grain cycles: for a fraction of the edges j -> i add i -> j (j having another
    support), fractions renormalised per row."""
    g = np.random.default_rng(seed)
    # only edges whose sender has another support, so that every planted set passes weight on
    # (a sender resting on its own supporter alone would close a 2-cycle with no way out)
    open_ = np.flatnonzero(np.bincount(src, minlength=n)[src] >= 2)
    pick = open_[g.choice(open_.size, int(frac * n), replace=False)]
    a, b = dst[pick], src[pick]
    keep = np.unique(a, return_index=True)[1]  # one planted edge per sender
    a, b = a[keep], b[keep]
    s2, d2 = np.r_[src, a], np.r_[dst, b]
    key = np.unique(s2.astype(np.int64) * n + d2, return_index=True)[1]
    s2, d2 = s2[key], d2[key]
    q2 = np.ones(s2.size)
    tot = np.bincount(s2, q2, minlength=n)
    return s2, d2, q2 / tot[s2]


def cycles_run(n, src, dst, q, floor):
    s2, d2, q2 = with_cycles(n, src, dst)
    fl = floor & (np.bincount(s2, minlength=n) == 0)
    T0 = gn.Transmission.from_arrays(n, src, dst, q, on_floor=floor)
    T1 = gn.Transmission.from_arrays(n, s2, d2, q2, on_floor=fl, cycles="condense")
    gn.propagate(T0), gn.propagate(T1)
    w = np.random.default_rng(2).exponential(1.0, n)
    t0 = best(lambda: gn.propagate(T0, w0=w))
    t1 = best(lambda: gn.propagate(T1, w0=w))
    tb = best(lambda: gn.propagate(gn.Transmission.from_arrays(n, s2, d2, q2, on_floor=fl,
                                                               cycles="condense")), 3)
    sets = T1.report.cycles["set"].nunique()
    print(f"planted cycles: {sets:,} strongly connected sets ({len(T1.report.cycles):,} grains)")
    print(f"  repeated propagation                {t1 * 1e3:9.2f} ms   ratio to the acyclic sweep {t1 / t0:6.2f}")
    print(f"  from_arrays (condensation) + first  {tb * 1e3:9.2f} ms")


def breakdown(f, top=6):
    """Own (thread) time of the functions that dominate one call of ``f``."""
    import cProfile
    import pstats

    prof = cProfile.Profile(time.thread_time)
    prof.runcall(f)
    st = pstats.Stats(prof).stats
    rows = sorted(((v[2], k[2], Path(k[0]).stem) for k, v in st.items()), reverse=True)[:top]
    total = sum(v[2] for v in st.values())
    return ", ".join(f"{name} ({mod}) {t * 1e3:.0f} ms" for t, name, mod in rows) + f"; total {total * 1e3:.0f} ms"


def run(n, n_nx, label, permute=False):
    n, src, dst, q, floor = deposition_like(n)
    if permute:
        ref = gn.propagate(gn.Transmission.from_arrays(n, src, dst, q, on_floor=floor)).weights
        p, src, dst, floor = permuted_dag(n, src, dst, floor)
        label += ", ids permuted"
    g = np.random.default_rng(1)
    w0s = [g.exponential(1.0, n) for _ in range(5)]
    # both the floor and granet get a fresh input array on every call
    it_floor = iter(w0s * 4)
    t_floor, c_floor = best_both(lambda: np.bincount(dst, q * next(it_floor)[src], minlength=n), 10)
    print(f"\n== {label}: N = {n:,} grains, E = {src.size:,} edges")
    print(f"floor (bincount scatter-add)          {t_floor * 1e3:9.2f} ms")

    def build_and_first():
        T = gn.Transmission.from_arrays(n, src, dst, q, on_floor=floor)
        gn.propagate(T)

    t_build, c_build = best_both(build_and_first, repeat=5)
    T = gn.Transmission.from_arrays(n, src, dst, q, on_floor=floor)
    gn.propagate(T)
    it = iter(w0s * 4)
    t_rep, c_rep = best_both(lambda: gn.propagate(T, w0=next(it)), 10)
    print(f"repeated propagation                  {t_rep * 1e3:9.2f} ms   ratio {t_rep / t_floor:6.2f}  "
          f"(target <= 1.0; CPU-time ratio {c_rep / c_floor:.2f})")
    print(f"from_arrays + first propagation       {t_build * 1e3:9.2f} ms   ratio {t_build / t_floor:6.2f}  "
          f"(target <= {8 if permute else 10}; CPU-time ratio {c_build / c_floor:.2f})")
    print(f"  breakdown (thread time, one call): {breakdown(build_and_first)}")
    if permute:
        print(f"  weights equal to the ordered-id run after mapping ids (rtol 1e-12): "
              f"{same(ref, gn.propagate(T).weights, p)}")
    C = neighbours_of(n, src, dst)
    S = np.arange(n - int(round(np.sqrt(n))), n)  # the top row
    t_bfs = best(lambda: breadth_first_order(C.matrix, S[0], directed=False, return_predecessors=False), 3)
    with warnings.catch_warnings():  # this synthetic C makes thick layers; only the time matters
        warnings.simplefilter("ignore", gn.GranetWarning)
        t_lay = best(lambda: gn.layers(C, T, load_set=S, check=False), 3)
    print(f"layering                              {t_lay * 1e3:9.2f} ms   ratio {t_lay / t_bfs:6.2f}  "
          f"vs breadth_first_order {t_bfs * 1e3:.2f} ms (target <= 3)")
    print(f"peak RSS so far                       {peak_mb():9.0f} MB")
    if permute:
        cycles_run(n, src, dst, q, floor)
    if n_nx:
        m, s2, d2, q2, f2 = deposition_like(n_nx)
        T2 = gn.Transmission.from_arrays(m, s2, d2, q2, on_floor=f2)
        gn.propagate(T2)
        t_g = best(lambda: gn.propagate(T2, w0=np.ones(m)))
        t0 = time.perf_counter()
        ref = networkx_propagate(m, s2, d2, q2, np.ones(m))
        t_nx = time.perf_counter() - t0
        got = gn.propagate(T2, w0=np.ones(m)).weights
        err = np.max(np.abs(np.array([ref[i] for i in range(m)]) - got) / got)
        print(f"networkx at N = {m:,}: {t_nx:.2f} s, granet {t_g * 1e3:.2f} ms, speed-up {t_nx / t_g:,.0f}x "
              f"(target >= 100), max rel. difference {err:.1e}")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=1_000_000)
    ap.add_argument("--nx", type=int, default=200_000)
    ap.add_argument("--big", action="store_true", help="also run at 10^7 grains")
    a = ap.parse_args()
    run(20_000, 0, "warm-up (compiles the kernels)", permute=True)
    run(a.n, a.nx, "main")
    run(a.n, 0, "main", permute=True)
    if a.big:
        run(10_000_000, 0, "10^7 grains")
        run(10_000_000, 0, "10^7 grains", permute=True)


if __name__ == "__main__":
    main()
