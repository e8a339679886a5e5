"""Ensemble throughput on Dask: the same realisations with 1 and 2 workers, in one run.

    python benchmarks/ensemble.py [--realisations 200] [--grains 10000] [--navigation set]

Each realisation is a 2D sequential deposition of ``--grains`` grains
(radii U[0.8, 1.2]) → K, C (set Voronoi by default) → Q (uniform) → weights →
layers → the default tables (grains, layers, elements, chains, roughness),
written to Parquet. For 1 and 2 worker processes (two ``LocalCluster``\ s,
one thread per worker, started and warmed up before the clock starts; the
seeds are split into ``--rounds`` rounds that alternate the two, resuming
the same output directories, so that load from other processes affects
both alike):

- wall time of :func:`granet.ensembles.ensemble` and realisations per second;
- the speed-up 2 workers / 1 worker (target ≥ 1.7 on 2 cores);
- the overhead per task: (wall × workers − Σ task compute time) / tasks,
  i.e. scheduling, transfer, the summary write and the idle tail;
- worker utilisation, Σ task compute time / (wall × workers): independent
  of how fast each task ran, so of outside load;
- the bare scheduler cost per task: 2000 no-op tasks on the same cluster.

It also checks that both runs wrote identical datasets (run metadata aside).
The 1-minute load average before each run is printed: other processes on
the machine distort the speed-up.

Then ``--permuted`` realisations are run from files, as users' data come:
each seed's deposition written as grains and contacts CSV tables, once with
the grain ids as generated and once with rows and ids randomly permuted; both
are run on 1 and 2 workers (wall times, speed-ups and the ratio permuted / as
generated printed) and the per-grain and per-layer tables are checked to be
equal after mapping ids.
"""

import argparse
import logging
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("GRANET_INTERPRET_SECONDS", "0")  # kernels compile at the warm-up (granet._jit)

import numpy as np
import pandas as pd
from dask.distributed import Client, LocalCluster, wait
from tqdm.auto import tqdm

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))
from granet.ensembles import ensemble, load_spec  # noqa: E402
from granet.ensembles._realise import realise  # noqa: E402
from _dags import permuted_packing, same  # noqa: E402


def _noop(x):
    return x


def _warm(spec):
    realise(spec, 10**6)  # loads numba caches, imports everything
    return True


class Config:
    """A warmed-up LocalCluster of ``workers`` processes and the runs made on it."""

    def __init__(self, workers, spec):
        self.workers = workers
        t0 = time.perf_counter()
        self.cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                    dashboard_address=":0", silence_logs=logging.CRITICAL)
        self.client = Client(self.cluster)
        self.t_start = time.perf_counter() - t0
        t0 = time.perf_counter()
        self.client.run(_warm, spec)  # on every worker
        self.t_warm = time.perf_counter() - t0
        self.wall = 0.0
        self.loads = []

    def run(self, spec, seeds, out):
        self.loads.append(os.getloadavg()[0])
        t0 = time.perf_counter()
        ens = ensemble(spec, seeds=seeds, scheduler=self.client, out=out, progress=False)
        self.wall += time.perf_counter() - t0
        return ens

    def noop(self, n=2000):
        t0 = time.perf_counter()
        wait(self.client.map(_noop, range(n), pure=False))
        return (time.perf_counter() - t0) / n

    def close(self):
        self.client.close()
        self.cluster.close()


def imported(configs, a, tmp):
    """The same depositions read from files, ids as generated and permuted, on 1 and 2 workers."""
    import granet as gn
    import granet.io as gio

    files = tmp / "files"
    files.mkdir()
    perms = {}
    for s in range(a.permuted):
        pk, K = gn.generate.deposition(a.grains, radii=(0.8, 1.2), seed=s, progress=False)
        p, pk2, K2 = permuted_packing(pk, K, seed=1000 + s)
        perms[s] = p
        for tag, (x, k) in (("generated", (pk, K)), ("permuted", (pk2, K2))):
            g, c = gio.to_tables(x, k)
            gio.write_grains(files / f"{tag}_grains_{s}.csv", g)
            gio.write_contacts(files / f"{tag}_contacts_{s}.csv", c)
    wall, ens = {}, {}
    for tag in ("generated", "permuted"):
        spec = load_spec({"packing": {"grains": str(files / f"{tag}_grains_{{seed}}.csv"),
                                      "contacts": str(files / f"{tag}_contacts_{{seed}}.csv")},
                          "network": {"navigation": a.navigation}})
        for c in configs:
            t0 = time.perf_counter()
            ens[tag, c.workers] = ensemble(spec, seeds=a.permuted, scheduler=c.client,
                                           out=tmp / f"{tag}{c.workers}", progress=False)
            wall[tag, c.workers] = time.perf_counter() - t0
    print(f"== {a.permuted} realisations read from grains + contacts CSV files")
    for tag in ("generated", "permuted"):
        print(f"  ids {tag:9s}: 1 worker {wall[tag, 1]:.1f} s, 2 workers {wall[tag, 2]:.1f} s, "
              f"speed-up {wall[tag, 1] / wall[tag, 2]:.2f}x")
    print("  permuted / as generated: " + ", ".join(
        f"{w} worker(s) {wall['permuted', w] / wall['generated', w]:.2f}" for w in (1, 2)))
    ok = True
    g0, g1 = ens["generated", 2].table("grains"), ens["permuted", 2].table("grains")
    l0, l1 = ens["generated", 2].table("layers"), ens["permuted", 2].table("layers")
    for s, p in perms.items():
        a0 = g0[g0.seed == s].sort_values("grain")
        a1 = g1[g1.seed == s].sort_values("grain")
        ok &= len(a0) == len(a1) == p.size and all(same(a0[c].to_numpy(), a1[c].to_numpy(), p)
                                                   for c in ("layer", "w0", "weight", "v"))
        b0, b1 = l0[l0.seed == s], l1[l1.seed == s]
        cols = [c for c in b0.columns if c not in ("key", "seed", "params") and b0[c].dtype.kind in "iufb"]
        ok &= len(b0) == len(b1) and all(same(b0[c].to_numpy(), b1[c].to_numpy()) for c in cols)
    print(f"  grains (layer, w0, weight, v) and layers tables equal after mapping ids: {ok}")


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--realisations", type=int, default=200)
    ap.add_argument("--grains", type=int, default=10_000)
    ap.add_argument("--navigation", default="set")
    ap.add_argument("--permuted", type=int, default=20,
                    help="realisations run from files with ids as generated and permuted (0: skip)")
    ap.add_argument("--rounds", type=int, default=4,
                    help="split the seeds into rounds that alternate 1 and 2 workers, so that "
                         "load from other processes hits both alike")
    a = ap.parse_args()
    logging.getLogger("distributed").setLevel(logging.ERROR)
    spec = load_spec({"packing": {"generator": "deposition", "n": a.grains, "radii": [0.8, 1.2]},
                      "network": {"navigation": a.navigation}})
    print(f"== {a.realisations} realisations of a {a.grains:,}-grain 2D deposition "
          f"(navigation={a.navigation}), {a.rounds} alternating rounds")
    tmp = Path(tempfile.mkdtemp(prefix="granet-bench-"))
    configs = [Config(1, spec), Config(2, spec)]
    try:
        chunks = [c.tolist() for c in np.array_split(np.arange(a.realisations), a.rounds)]
        done = []
        with tqdm(total=2 * a.realisations, desc="realisations", unit="real") as bar:
            for r in range(a.rounds):
                seeds = sorted(sum(chunks[: r + 1], []))
                for c in (configs if r % 2 == 0 else configs[::-1]):
                    ens = c.run(spec, seeds, tmp / f"w{c.workers}")
                    bar.update(len(chunks[r]))
                    done.append(ens)
        e1, e2 = [ensemble(spec, seeds=a.realisations, scheduler=c.client, out=tmp / f"w{c.workers}",
                           progress=False) for c in configs]  # complete: nothing left to compute
        assert e1.computed == e2.computed == 0
        for c, e in zip(configs, (e1, e2)):
            busy = float(e.realisations()["seconds"].sum())
            n = len(e.keys)
            over = (c.wall * c.workers - busy) / n
            print(f"  {c.workers} worker(s): cluster start {c.t_start:.1f} s, warm-up "
                  f"{c.t_warm:.1f} s; {n} realisations in {c.wall:.1f} s ({n / c.wall:.2f}/s); "
                  f"mean compute per task {busy / n:.3f} s; overhead per task "
                  f"{over * 1e3:.0f} ms; worker utilisation {busy / (c.wall * c.workers):.1%}; "
                  f"no-op task {c.noop() * 1e3:.2f} ms; load average "
                  f"before the rounds {', '.join(f'{x:.1f}' for x in c.loads)}", flush=True)
        same = all(
            e1.table(t).drop(columns=["seconds", "pid"], errors="ignore").equals(
                e2.table(t).drop(columns=["seconds", "pid"], errors="ignore"))
            for t in ("summary", "grains", "layers", "chains", "roughness"))
        w1, w2 = configs[0].wall, configs[1].wall
        print(f"  speed-up 2 workers / 1 worker: {w1 / w2:.2f}x (target >= 1.7 on 2 cores); "
              f"datasets identical: {same}")
        size = sum(p.stat().st_size for p in (tmp / "w2").rglob("*.parquet"))
        print(f"  dataset size {size / 2**20:.0f} MB ({size / a.realisations / 2**10:.0f} kB per "
              "realisation)")
        sc = e2.scalars().set_index("quantity")
        print(pd.DataFrame(sc.loc[["n_layers", "chains.persistence_length",
                                   "roughness.height_persistence"], ["mean", "lo", "hi"]]).to_string())
        if a.permuted:
            imported(configs, a, tmp)
    finally:
        for c in configs:
            c.close()
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
