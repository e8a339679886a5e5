"""``granet analyze`` end to end against the pipeline alone, in one run.

    python benchmarks/analyze.py [--n 200000] [--dims 2,3] [--million | --only-million]
                                 [--no-permuted] [--n-boot auto|N] [--profile]

A periodic sequential deposition (``gn.generate.deposition``, radii U[0.8, 1.2]; 2D and 3D)
is written as grains + contacts CSV with its grain ids randomly permuted (rows shuffled, as
users' files come; ``--no-permuted``: as generated), setup not timed. Then, in the same
process and in this order:

- the pipeline alone (the baseline): read the two files, navigation map C, transmission
  Q, propagation w, layers;
- ``granet analyze GRAINS CONTACTS -o OUT --n-boot auto`` (in-process ``granet.cli.main``: the
  same reading and pipeline, then the statistics, fragility, figures, HTML and tables).

Printed: both wall times and CPU times (all threads), their ratios (target <= 3) and the
peak resident memory of the analyze run (VmHWM, reset before it through
/proc/self/clear_refs; it includes the interpreter, the compiled libraries and what the
process held before, printed as "before it") per grain (target <= 2 kB), with the load
average of the shared machine. ``--million``: also 10⁶ grains. ``--profile``: the top
functions of analyze (cProfile: the main thread only).

Measured 2026-12-25 13:35-14:40 UTC (``nice -n 10``; ``--dims 2``, ``--dims 3`` and
``--only-million --dims 2`` run at once on the 2 shared cores, load average 17-25, so wall
times are 3-10x the CPU times; the CPU-time ratio is the steadier number), ids permuted:

==================  ========================  ====================  ==========================
N, dimension        before (last round)       after: wall ratio     after: peak RSS
                    wall (CPU), RSS (above)   (CPU ratio)           (above the process before)
==================  ========================  ====================  ==========================
2·10⁵, 2D           3.64 (4.67), 5.9 (2.6)    5.64 (4.28)           5.30 kB/grain (1.98)
2·10⁵, 3D           1.73 (2.27), 20.3 (15.8)  1.63 (2.29)           10.41 kB/grain (7.25)
10⁶, 2D             2.93 (4.07), 3.1 (2.2)    2.35 (4.19)           2.92 kB/grain (1.91)
==================  ========================  ====================  ==========================

What changed (see docs/performance.md): the fragility's second navigation map runs while the
per-layer fits do (other thread); the stable references' two powers are one exponential (log
cos V, log W precomputed); the 3D curved-face measures (``vertex_faces``, the 3D map's peak)
in blocks of whole faces; 2D slabs of 50 000 samples; ``malloc_trim`` between stages, CSV
rows formatted in blocks, Parquet from a shallow copy. Left (2·10⁵ disks, CPU): the per-layer
fits ~17 s (three quarters the own-null bootstraps, a 10⁴-value stable reference per
replicate), the fragility's whole second navigation map ~9 s (a quarter of the grains
re-settle, from mid-height up), figures and HTML ~4 s, against a pipeline of ~10 s; the peak
is reached while the per-layer fits and that map run together.
"""

import argparse
import cProfile
import gc
import os
import pstats
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("GRANET_INTERPRET_SECONDS", "0")  # kernels compile at the warm-up

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
import granet as gn  # noqa: E402
from granet.cli import main as cli  # noqa: E402
from granet.cli._inputs import read_packing  # noqa: E402
from million import _status, reset_peak  # noqa: E402


def write(pk, K, d, perm=None):
    if perm is not None:
        inv = np.empty_like(perm)
        inv[perm] = np.arange(perm.size)
        pk = gn.Packing(pk.centres[perm], pk.radii[perm], box=pk.box, on_floor=pk.on_floor[perm])
        K = gn.Contacts(pk.n, np.sort(inv[np.asarray(K.pairs)], axis=1), packing=pk)
    g, c = Path(d) / "grains.csv", Path(d) / "contacts.csv"
    gn.io.write_grains(g, pk)
    gn.io.write_contacts(c, K)
    return g, c


def pipeline(g, c, box):
    pk, K, _, _ = read_packing([str(g), str(c)], box=box)   # as granet analyze reads them
    C = gn.navigation_map(pk, contacts=K, progress=False)
    T = gn.transmission(pk, K)
    res = gn.propagate(T)
    return gn.layers(C, T)


def timed(f, *a):
    gc.collect()
    reset_peak()
    t, c = time.perf_counter(), time.process_time()
    out = f(*a)
    return out, time.perf_counter() - t, time.process_time() - c, _status("VmHWM")


def one(n, label, g, c, out, box, profile=False, n_boot="auto"):
    lay, t_pipe, c_pipe, _ = timed(pipeline, g, c, box)
    del lay
    base = _status("VmRSS")
    argv = ["analyze", str(g), str(c), "-o", str(out), "-q", "--progress", "off",
            "--box", ",".join(f"{float(b)!r}" for b in box), "--n-boot", str(n_boot)]
    if profile:
        prof = cProfile.Profile()
        _, t_an, c_an, peak = timed(prof.runcall, cli, argv)
        pstats.Stats(prof).sort_stats("cumtime").print_stats(40)
    else:
        _, t_an, c_an, peak = timed(cli, argv)
    print(f"  {label:16s} pipeline {t_pipe:6.1f} s (cpu {c_pipe:6.1f})  analyze {t_an:6.1f} s "
          f"(cpu {c_an:6.1f})  ratio {t_an / t_pipe:4.2f}, cpu {c_an / c_pipe:4.2f} (target <= 3)"
          f"  peak RSS {peak:5.0f} MB = {peak * 2**20 / n / 1e3:5.2f} kB/grain (target <= 2; "
          f"{base:.0f} MB before it, {(peak - base) * 2**20 / n / 1e3:.2f} kB/grain above)  "
          f"load {os.getloadavg()[0]:.1f}", flush=True)


def bench(n, dim=2, permuted=True, profile=False, seed=0, n_boot="auto"):
    print(f"\n== N = {n:,}: periodic {dim}D deposition, radii U[0.8, 1.2], --n-boot {n_boot} "
          f"(load average {os.getloadavg()[0]:.1f})", flush=True)
    t = time.perf_counter()
    pk, K = gn.generate.deposition(n, dim=dim, radii=(0.8, 1.2), seed=seed, progress=False)
    print(f"  setup: generated in {time.perf_counter() - t:.0f} s, box {pk.box}", flush=True)
    box = pk.box
    with tempfile.TemporaryDirectory() as d:
        perm = np.random.default_rng(7).permutation(pk.n)
        g, c = write(pk, K, d, perm if permuted else None)
        del pk, K
        one(n, "ids permuted" if permuted else "ids as generated", g, c, Path(d) / "out", box,
            profile, n_boot)


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=200_000)
    ap.add_argument("--dims", default="2,3", help="dimensions to run, e.g. 2 or 2,3")
    ap.add_argument("--million", action="store_true", help="also 10^6 grains (2D; --dims for 3D)")
    ap.add_argument("--only-million", action="store_true", help="10^6 grains only")
    ap.add_argument("--no-permuted", action="store_true", help="ids as generated")
    ap.add_argument("--n-boot", default="auto", help="--n-boot of granet analyze (auto or a number)")
    ap.add_argument("--profile", action="store_true")
    a = ap.parse_args()
    dims = [int(v) for v in a.dims.split(",")]
    print("warm-up (compiles/loads the kernels) ...", flush=True)
    with tempfile.TemporaryDirectory() as d:
        for dim in dims:
            pk, K = gn.generate.deposition(3000 if dim == 2 else 2000, dim=dim, radii=(0.8, 1.2),
                                           seed=1, progress=False)
            g, c = write(pk, K, d)
            one(pk.n, f"warm-up {dim}D", g, c, Path(d) / "o", pk.box)
    if not a.only_million:
        for dim in dims:
            bench(a.n, dim, not a.no_permuted, a.profile, n_boot=a.n_boot)
    if a.million or a.only_million:
        for dim in dims:
            bench(1_000_000, dim, not a.no_permuted, n_boot=a.n_boot)


if __name__ == "__main__":
    main()
