"""Ensemble throughput on Dask: the same realisations with 1 and 2 workers, in one run.

    python benchmarks/ensemble.py [--realisations 200] [--grains 10000] [--navigation set]

Each realisation is a 2D sequential deposition of ``--grains`` grains
(radii U[0.8, 1.2]) → K, C (set Voronoi by default) → Q (uniform) → weights →
layers → the default tables (grains, layers, elements, chains, roughness),
written to Parquet. For 1 and then 2 worker processes (a ``LocalCluster``,
one thread each, started and warmed up before the clock starts):

- wall time of :func:`granet.ensemble.ensemble` and realisations per second;
- the speed-up 2 workers / 1 worker (target ≥ 1.7 on 2 cores);
- the overhead per task: (wall × workers − Σ task compute time) / tasks,
  i.e. scheduling, transfer, the summary write and the idle tail;
- the bare scheduler cost per task: 2000 no-op tasks on the same cluster.

It also checks that both runs wrote identical datasets (run metadata aside).
The 1-minute load average before each run is printed: other processes on
the machine distort the speed-up.
"""

import argparse
import logging
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

import pandas as pd
from dask.distributed import Client, LocalCluster, wait

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from granet.ensemble import ensemble, load_spec  # noqa: E402
from granet.ensemble._realise import realise  # noqa: E402


def _noop(x):
    return x


def _warm(spec):
    realise(spec, 10**6)  # loads numba caches, imports everything
    return True


def run(workers, spec, seeds, out):
    t0 = time.perf_counter()
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                           dashboard_address=":0", silence_logs=logging.CRITICAL)
    client = Client(cluster)
    t_start = time.perf_counter() - t0
    t0 = time.perf_counter()
    client.run(_warm, spec)  # on every worker
    t_warm = time.perf_counter() - t0
    load = os.getloadavg()[0]
    t0 = time.perf_counter()
    ens = ensemble(spec, seeds=seeds, scheduler=client, out=out, progress=True)
    wall = time.perf_counter() - t0
    busy = float(ens.realisations()["seconds"].sum())
    t0 = time.perf_counter()
    futs = client.map(_noop, range(2000), pure=False)
    wait(futs)
    t_noop = (time.perf_counter() - t0) / 2000
    del futs
    client.close()
    cluster.close()
    n = len(ens.keys)
    over = (wall * workers - busy) / n
    print(f"  {workers} worker(s): load average before {load:.2f}; cluster start {t_start:.1f} s, "
          f"warm-up {t_warm:.1f} s; "
          f"{n} realisations in {wall:.1f} s ({n / wall:.2f}/s); mean compute per task "
          f"{busy / n:.3f} s; overhead per task {over * 1e3:.0f} ms; no-op task "
          f"{t_noop * 1e3:.2f} ms", flush=True)
    return ens, wall


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--realisations", type=int, default=200)
    ap.add_argument("--grains", type=int, default=10_000)
    ap.add_argument("--navigation", default="set")
    a = ap.parse_args()
    spec = load_spec({"packing": {"generator": "deposition", "n": a.grains, "radii": [0.8, 1.2]},
                      "network": {"navigation": a.navigation}})
    print(f"== {a.realisations} realisations of a {a.grains:,}-grain 2D deposition "
          f"(navigation={a.navigation})")
    tmp = Path(tempfile.mkdtemp(prefix="granet-bench-"))
    try:
        e1, w1 = run(1, spec, a.realisations, tmp / "w1")
        e2, w2 = run(2, spec, a.realisations, tmp / "w2")
        same = all(
            e1.table(t).drop(columns=["seconds", "pid"], errors="ignore").equals(
                e2.table(t).drop(columns=["seconds", "pid"], errors="ignore"))
            for t in ("summary", "grains", "layers", "chains", "roughness"))
        print(f"  speed-up 2 workers / 1 worker: {w1 / w2:.2f}x (target >= 1.7 on 2 cores); "
              f"datasets identical: {same}")
        size = sum(p.stat().st_size for p in (tmp / "w2").rglob("*.parquet"))
        print(f"  dataset size {size / 2**20:.0f} MB ({size / a.realisations / 2**10:.0f} kB per "
              "realisation)")
        sc = e2.scalars().set_index("quantity")
        cols = ["mean", "lo", "hi"]
        print(pd.DataFrame(sc.loc[["n_layers", "chains.persistence_length",
                                   "roughness.height_persistence"], cols]).to_string())
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
