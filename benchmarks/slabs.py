"""Slab-streamed propagation on Dask against the direct sweep, at 10⁶ grains.

    python benchmarks/slabs.py [--n 1000000] [--slabs 1 2 4 8] [--workers 2]

Prints, for the deposition-like 2D DAG of ``_dags.deposition_like`` (≈2 supports per
grain), with grain ids as generated and randomly permuted:

- direct: ``Transmission.from_arrays`` + first ``gn.propagate``, and a repeated
  ``gn.propagate`` (new w0) on the same T, in this process;
- per slab count: cutting T into slabs and building each slab's sub-transmission on
  its worker (``Slabs(T, k, client=...)``, once), then one streamed
  ``Slabs.propagate`` (new w0), its ratio to the direct repeated propagation, the
  number of boundary values passed between tasks, and the maximum relative
  difference of the weights from the direct ones;
- peak resident memory of this process and of each worker.

The stream is sequential by nature (slab k waits for the inflow of slabs < k): on
one machine it is slower than the direct sweep (task round-trips, w0 and weights
shipped to and from the workers); what it buys is that no process holds more than
its slabs' edges. Read the ratios as the price of that.

Measured 2026-12-24 (branch h-slabs; 2 cores shared with ~7 other sessions, load
average 11-13, so only the orders of magnitude mean anything; 2 worker processes,
min of 3 calls; N = 10^6, E = 1.95*10^6):

===========================  ==================  ==================
                             ordered ids         permuted ids
===========================  ==================  ==================
direct from_arrays + first   394 ms              309 ms
direct repeated propagate    31.6 ms             36.1 ms
1 slab: streamed / direct    285 ms, 9.0 x       130 ms, 3.6 x
2 slabs                      395 ms, 12.5 x      317 ms, 8.8 x
4 slabs                      362 ms, 11.5 x      576 ms, 16.0 x
8 slabs                      672 ms, 21.3 x      1046 ms, 29.0 x
cut + build (once)           2.5-4.9 s           2.7-4.9 s
boundary values passed       8.6k (2), 14k (4), 20k (8 slabs)
peak RSS                     client 888 MB, workers 575 / 461 MB
max rel. diff from direct    1.7e-15             1.7e-15
===========================  ==================  ==================

Not profiled: the slabs' sweeps together do the direct sweep's work, so the rest is
shipping each slab's w0 to its worker and its weights back (8 bytes per grain each
way, serialised), one task round-trip per slab and boundary, and the client's
assembly; the boundary inflows themselves are 1-2 % of the grains.
"""

import argparse
import logging
import os
import resource
import sys
import time
from pathlib import Path

os.environ.setdefault("GRANET_INTERPRET_SECONDS", "0")  # kernels compile at the warm-up (granet._jit)

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
import granet as gn  # noqa: E402
from granet.ensembles import Slabs  # noqa: E402
from _dags import deposition_like, permuted_dag  # noqa: E402


def best(f, repeat=3):
    t = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        t.append(time.perf_counter() - t0)
    return min(t)


def peak_mb():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def run(client, n, slab_counts, permute, label, repeat=3):
    n, src, dst, q, floor = deposition_like(n)
    if permute:
        _, src, dst, floor = permuted_dag(n, src, dst, floor)
        label += ", ids permuted"
    print(f"\n== {label}: N = {n:,} grains, E = {src.size:,} edges")
    t_build = best(lambda: gn.propagate(gn.Transmission.from_arrays(n, src, dst, q, on_floor=floor)), 2)
    T = gn.Transmission.from_arrays(n, src, dst, q, on_floor=floor)
    gn.propagate(T)
    g = np.random.default_rng(1)
    w0s = [g.exponential(1.0, n) for _ in range(repeat)]
    it = iter(w0s)
    t_rep = best(lambda: gn.propagate(T, w0=next(it)), repeat)
    print(f"direct from_arrays + first        {t_build * 1e3:9.1f} ms")
    print(f"direct repeated propagate         {t_rep * 1e3:9.1f} ms")
    ref = gn.propagate(T, w0=w0s[0]).weights
    for k in slab_counts:
        t0 = time.perf_counter()
        S = Slabs(T, k, client=client)
        t_cut = time.perf_counter() - t0
        it = iter(w0s)
        t_s = best(lambda: S.propagate(w0=next(it)), repeat)
        err = float(np.max(np.abs(S.propagate(w0=w0s[0]).weights - ref) / ref))
        print(f"{k} slab{'s' if k > 1 else ' '}: cut + build {t_cut * 1e3:8.0f} ms   streamed {t_s * 1e3:8.1f} ms   "
              f"ratio to direct {t_s / t_rep:6.1f}   boundary values {int(S.boundary.sum()):>7,}   "
              f"max rel. diff {err:.1e}")
        del S
    workers = client.run(peak_mb)
    print(f"peak RSS: this process {peak_mb():.0f} MB, workers "
          + ", ".join(f"{v:.0f}" for v in workers.values()) + " MB")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=1_000_000)
    ap.add_argument("--slabs", type=int, nargs="+", default=[1, 2, 4, 8])
    ap.add_argument("--workers", type=int, default=2)
    a = ap.parse_args()
    from dask.distributed import Client, LocalCluster

    cluster = LocalCluster(n_workers=a.workers, threads_per_worker=1, processes=True,
                           dashboard_address=":0", silence_logs=logging.ERROR)
    client = Client(cluster)
    try:
        client.run(__import__, "granet.ensembles._slabs")
        run(client, 20_000, [2], True, "warm-up (imports and compiles on the workers)", repeat=1)
        run(client, a.n, a.slabs, False, "main")
        run(client, a.n, a.slabs, True, "main")
    finally:
        client.close()
        cluster.close()


if __name__ == "__main__":
    main()
