"""``granet analyze`` end to end against the pipeline alone, in one run.

    python benchmarks/analyze.py [--n 200000] [--million] [--no-permuted] [--profile]

A periodic 2D sequential deposition (``gn.generate.deposition``, radii U[0.8, 1.2]) is
written as grains + contacts CSV (setup, not timed). Then, in the same process and in
this order, with grain ids as generated and then randomly permuted (rows shuffled, as
users' files come):

- the pipeline alone (the baseline): read the two files, navigation map C, transmission
  Q, propagation w, layers;
- ``granet analyze GRAINS CONTACTS -o OUT`` (in-process ``granet.cli.main``: the same
  reading and pipeline, then the statistics, fragility, figures, HTML and tables).

Printed: both times, their ratio (target <= 3) and the peak resident memory of the analyze
run (VmHWM, reset before it through /proc/self/clear_refs; it includes the interpreter and
the compiled libraries) per grain (target <= 2 kB), with the load average of the shared
machine. ``--million``: also 10⁶ grains. ``--profile``: the top functions of analyze.

Measured 2026-12-25 (branch h-stats, 2 cores shared, load average 9-15 during the run, so
both times are inflated and noisy): N = 2·10⁵, 401 layers: pipeline 49.0 s / analyze
202 s (ratio 4.1), ids permuted 20.1 s / 106 s (ratio 5.3); peak RSS 1976 / 2263 MB
(10-12 kB per grain). Targets (3 x, 2 kB/grain) not met: the rest is the pooled fits'
bootstraps at full N, writing the CSV tables and the HTML (profile with --profile).
"""

import os
import argparse
import cProfile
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
    reset_peak()
    t = time.perf_counter()
    out = f(*a)
    return out, time.perf_counter() - t, _status("VmHWM")


def one(n, label, g, c, out, box, profile=False):
    lay, t_pipe, _ = timed(pipeline, g, c, box)
    argv = ["analyze", str(g), str(c), "-o", str(out), "-q", "--progress", "off",
            "--box", f"{float(box[0])!r}"]
    if profile:
        prof = cProfile.Profile()
        _, t_an, peak = timed(prof.runcall, cli, argv)
        pstats.Stats(prof).sort_stats("cumtime").print_stats(30)
    else:
        _, t_an, peak = timed(cli, argv)
    print(f"  {label:22s} pipeline {t_pipe:7.2f} s   analyze {t_an:7.2f} s   ratio "
          f"{t_an / t_pipe:5.2f} (target <= 3)   peak RSS {peak:7.0f} MB = "
          f"{peak * 2**20 / n / 1e3:5.2f} kB/grain (target <= 2)   {lay.n_layers} layers   "
          f"load {os.getloadavg()[0]:.1f}", flush=True)


def bench(n, permuted=True, profile=False, seed=0):
    print(f"\n== N = {n:,}: periodic 2D deposition, radii U[0.8, 1.2] "
          f"(load average {os.getloadavg()[0]:.1f})", flush=True)
    t = time.perf_counter()
    pk, K = gn.generate.deposition(n, radii=(0.8, 1.2), seed=seed, progress=False)
    print(f"  setup: generated in {time.perf_counter() - t:.0f} s, box {pk.box}", flush=True)
    with tempfile.TemporaryDirectory() as d:
        g, c = write(pk, K, d)
        one(n, "ids as generated", g, c, Path(d) / "out", pk.box, profile)
        if permuted:
            g, c = write(pk, K, d, np.random.default_rng(7).permutation(pk.n))
            one(n, "ids permuted", g, c, Path(d) / "out2", pk.box)


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=200_000)
    ap.add_argument("--million", action="store_true", help="also 10^6 grains")
    ap.add_argument("--no-permuted", action="store_true")
    ap.add_argument("--profile", action="store_true")
    a = ap.parse_args()
    print("warm-up (compiles/loads the kernels) ...", flush=True)
    with tempfile.TemporaryDirectory() as d:
        pk, K = gn.generate.deposition(3000, radii=(0.8, 1.2), seed=1, progress=False)
        g, c = write(pk, K, d)
        one(pk.n, "warm-up", g, c, Path(d) / "o", pk.box)
    bench(a.n, not a.no_permuted, a.profile)
    if a.million:
        bench(1_000_000, not a.no_permuted)


if __name__ == "__main__":
    main()
