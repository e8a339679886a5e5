"""Where from_arrays + first propagation spends its time on permuted ids (per function, CPU).

    python benchmarks/stages.py [--n 1000000] [--repeat 7] [--ordered]

Runs the build + first propagation ``--repeat`` times under cProfile (thread time),
interleaved with the floor (one ``np.bincount`` scatter-add over the same edges), and
prints the median own time of the functions that dominate, the median total CPU time
of an unprofiled call and its ratio to the median floor.
"""

import argparse
import cProfile
import os
import pstats
import sys
import time
from pathlib import Path

os.environ.setdefault("GRANET_INTERPRET_SECONDS", "0")
import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
import granet as gn  # noqa: E402
from _dags import deposition_like, permuted_dag  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=1_000_000)
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--ordered", action="store_true")
    ap.add_argument("--top", type=int, default=12)
    a = ap.parse_args()
    for m in (20_000, a.n):
        n, src, dst, q, floor = deposition_like(m)
        if not a.ordered:
            _, src, dst, floor = permuted_dag(n, src, dst, floor)
        w = np.random.default_rng(1).exponential(1.0, n)

        def build_and_first():
            T = gn.Transmission.from_arrays(n, src, dst, q, on_floor=floor)
            return gn.propagate(T)

        build_and_first()
    fl, tot, per = [], [], {}
    for _ in range(a.repeat):
        for _ in range(3):  # the floor is short: more samples of it
            c0 = time.thread_time()
            np.bincount(dst, q * w[src], minlength=n)
            fl.append(time.thread_time() - c0)
        c0 = time.thread_time()
        build_and_first()
        tot.append(time.thread_time() - c0)
        prof = cProfile.Profile(time.thread_time)
        prof.runcall(build_and_first)
        for k, v in pstats.Stats(prof).stats.items():
            per.setdefault((Path(k[0]).stem, k[2]), []).append(v[2])
    med = {k: float(np.median(v + [0.0] * (a.repeat - len(v)))) for k, v in per.items()}
    rows = sorted(med.items(), key=lambda kv: -kv[1])[: a.top]
    f, t = np.median(fl), np.median(tot)
    print(f"N = {n:,}, E = {src.size:,}, {'ordered' if a.ordered else 'permuted'} ids, "
          f"load {os.getloadavg()[0]:.1f}")
    print(f"floor {f * 1e3:.1f} ms (min {min(fl) * 1e3:.1f}); build+first {t * 1e3:.1f} ms "
          f"(min {min(tot) * 1e3:.1f}); CPU ratio {t / f:.2f} (min/min {min(tot) / min(fl):.2f})")
    for (mod, name), v in rows:
        print(f"  {v * 1e3:7.2f} ms  {name} ({mod})")
    print(f"  {sum(med.values()) * 1e3:7.2f} ms  total profiled")


if __name__ == "__main__":
    main()
