"""Propagation and layering speed against their floors, in one run.

    python benchmarks/propagation.py [--n 1000000] [--nx 200000] [--big]

Prints, for a deposition-like 2D DAG (≈2 supports per grain):

- the memory floor: one vectorised scatter-add over all edges,
  ``np.bincount(dst, q * w[src])``;
- repeated propagation on the same network (new w0) / floor (target ≤ 1.5);
- transmission from edge arrays + first propagation / floor (target ≤ 10);
- a plain networkx implementation (topological_sort + loop) / granet at ``--nx``
  grains (target ≥ 100);
- layering / ``scipy.sparse.csgraph.breadth_first_order`` on the same C (target ≤ 3);
- peak resident memory; with ``--big`` the same at 10⁷ grains.
"""

import argparse
import resource
import sys
import time
from pathlib import Path

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import breadth_first_order

sys.path.insert(0, str(Path(__file__).parent))
import granet as gn  # noqa: E402
from _dags import deposition_like  # noqa: E402


def best(f, repeat=5):
    t = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        t.append(time.perf_counter() - t0)
    return min(t)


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


def run(n, n_nx, label):
    n, src, dst, q, floor = deposition_like(n)
    g = np.random.default_rng(1)
    w0s = [g.exponential(1.0, n) for _ in range(5)]
    # both the floor and granet get a fresh input array on every call
    it_floor = iter(w0s * 2)
    t_floor = best(lambda: np.bincount(dst, q * next(it_floor)[src], minlength=n))
    print(f"\n== {label}: N = {n:,} grains, E = {src.size:,} edges")
    print(f"floor (bincount scatter-add)          {t_floor * 1e3:9.2f} ms")

    def build_and_first():
        T = gn.Transmission.from_arrays(n, src, dst, q, on_floor=floor)
        gn.propagate(T)

    t_build = best(build_and_first, repeat=3)
    T = gn.Transmission.from_arrays(n, src, dst, q, on_floor=floor)
    gn.propagate(T)
    it = iter(w0s * 2)
    t_rep = best(lambda: gn.propagate(T, w0=next(it)))
    print(f"repeated propagation                  {t_rep * 1e3:9.2f} ms   ratio {t_rep / t_floor:6.2f}  (target <= 1.5)")
    print(f"from_arrays + first propagation       {t_build * 1e3:9.2f} ms   ratio {t_build / t_floor:6.2f}  (target <= 10)")
    C = neighbours_of(n, src, dst)
    S = np.arange(n - int(round(np.sqrt(n))), n)  # the top row
    t_bfs = best(lambda: breadth_first_order(C.matrix, S[0], directed=False, return_predecessors=False), 3)
    t_lay = best(lambda: gn.layers(C, T, load_set=S, check=False), 3)
    print(f"layering                              {t_lay * 1e3:9.2f} ms   ratio {t_lay / t_bfs:6.2f}  "
          f"vs breadth_first_order {t_bfs * 1e3:.2f} ms (target <= 3)")
    print(f"peak RSS so far                       {peak_mb():9.0f} MB")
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
    run(20_000, 0, "warm-up (compiles the kernels)")
    run(a.n, a.nx, "main")
    if a.big:
        run(10_000_000, 0, "10^7 grains")


if __name__ == "__main__":
    main()
