"""Benchmark: the navigation map C against scipy.spatial.Delaunay of the centres.

Usage::

    python benchmarks/navigation_map.py                 # 10^6 grains in 2D, 10^5 in 3D
    python benchmarks/navigation_map.py --n2 100000 --n3 20000
    python benchmarks/navigation_map.py --methods delaunay,set

Each measurement runs in a fresh Python process on the same packing (a
polydisperse sequential deposition, radii uniform in [0.5, 1], periodic
sides), so that its peak memory is its own: peak = VmHWM - VmRSS before the
call (qhull's C allocations included). The baseline is
``scipy.spatial.Delaunay(pk.centres)`` (no periodic images, no floor, no
pairs), timed in the same run. Targets (issue 4): ``"delaunay"`` at most
1.5x the baseline time, ``"set"`` at most 10x.
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

TARGETS = {"delaunay": 1.5, "set": 10.0}


def _mem_kb(field):
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith(field):
                return int(line.split()[1])
    return 0


def child(path, method, resolution):
    """Run one measurement; prints a JSON line."""
    import granet as gn

    z = np.load(path)
    box = z["box"]
    pk = gn.Packing(z["centres"], z["radii"], box=box, on_floor=z["on_floor"])
    method, _, threads = method.partition(":")
    kw = {"workers": int(threads)} if threads else {}
    if method != "scipy":  # compile the numba kernels outside the timing
        small = gn.Packing(z["centres"][:200], z["radii"][:200], box=box, on_floor=z["on_floor"][:200])
        gn.navigation_map(small, method=method)
    base = _mem_kb("VmRSS")
    t = time.perf_counter()
    if method == "scipy":
        from scipy.spatial import Delaunay

        pairs = Delaunay(pk.centres).simplices.shape[0]
    else:
        if method == "set" and resolution > 0:
            kw["resolution"] = resolution
        pairs = gn.navigation_map(pk, method=method, **kw).n_pairs
    dt = time.perf_counter() - t
    peak = _mem_kb("VmHWM")
    print(json.dumps({"time": dt, "peak_mb": max(peak - base, 0) / 1024, "count": int(pairs)}))


def run_child(path, method, resolution):
    out = subprocess.run([sys.executable, __file__, "--child", path, method, str(resolution)],
                         capture_output=True, text=True)
    if out.returncode:
        sys.exit(f"{method} failed:\n{out.stderr}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n2", type=int, default=1_000_000, help="grains in 2D (0: skip)")
    ap.add_argument("--n3", type=int, default=100_000, help="grains in 3D (0: skip)")
    ap.add_argument("--methods", default="delaunay,delaunay:1,set,radical,radical:1",
                    help="comma-separated; METHOD:K runs with workers=K")
    ap.add_argument("--resolution", type=float, default=0.0,
                    help='"set" sampling resolution (default: granet\'s, 1.0 in 2D, 1.5 in 3D)')
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--child", nargs=3, help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.child:
        child(a.child[0], a.child[1], float(a.child[2]))
        return
    import granet as gn

    methods = [m for m in a.methods.split(",") if m]
    with tempfile.TemporaryDirectory() as tmp:
        for dim, n in ((2, a.n2), (3, a.n3)):
            if n <= 0:
                continue
            t = time.perf_counter()
            pk, _ = gn.generate.deposition(n, dim=dim, radii=(0.5, 1.0), seed=a.seed, progress=False)
            print(f"\n{dim}D, N = {n}: deposition packing made in {time.perf_counter() - t:.1f} s")
            path = os.path.join(tmp, f"pk{dim}.npz")
            np.savez(path, centres=pk.centres, radii=pk.radii, box=pk.box, on_floor=pk.on_floor)
            base = run_child(path, "scipy", a.resolution)
            print(f"{'method':>22} {'time s':>8} {'ratio':>7} {'peak MB':>9} {'ratio':>7} "
                  f"{'pairs':>9}  target")
            print(f"{'scipy Delaunay(centres)':>22} {base['time']:8.2f} {1.0:7.2f} "
                  f"{base['peak_mb']:9.0f} {1.0:7.2f} {base['count']:>9}  (simplices)")
            for m in methods:
                r = run_child(path, m, a.resolution)
                rt = r["time"] / base["time"]
                rm = r["peak_mb"] / max(base["peak_mb"], 1e-9)
                name, _, threads = m.partition(":")
                tgt = TARGETS.get(name)
                if threads:
                    m = f"{name} ({threads} thread{'s' if threads != '1' else ''})"
                verdict = "" if tgt is None else f"<= {tgt:g}x: {'ok' if rt <= tgt else 'MISSED'}"
                print(f"{m:>22} {r['time']:8.2f} {rt:7.2f} {r['peak_mb']:9.0f} {rm:7.2f} "
                      f"{r['count']:>9}  {verdict}")


if __name__ == "__main__":
    main()
