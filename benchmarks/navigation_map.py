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

Every packing is measured twice: grains as generated (numbered bottom-up)
and with their ids randomly permuted (as LAMMPS or CSV data come); both
ratios are printed. With ``--scaling`` the time per grain at ``--n2`` /
``--n3`` grains is compared with that at 2·10⁴ (target <= 1.3, issue 17),
and with freud installed (``pip install -e ".[bench]"``), 3D ``"radical"``
and ``"delaunay"`` against voro++ through ``freud.locality.Voronoi`` (one
thread, target <= 1.0x) together with the neighbour sets: freud's Voronoi
neighbours of the centres against granet's ``"delaunay"`` with
``max_gap=np.inf``, for pairs of bulk grains (more than 4 above the floor and
8 below the highest centre: freud's box is periodic vertically too). Wall time on a shared machine is noisy: the CPU time
of each call is printed as well.
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

os.environ.setdefault("GRANET_INTERPRET_SECONDS", "0")  # kernels compile at the warm-up (granet._jit)

import numpy as np

TARGETS = {"delaunay": 1.5, "set": 10.0}


def _mem_kb(field):
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith(field):
                return int(line.split()[1])
    return 0


def permuted(z, seed=7):
    """The packing's arrays with grain ids randomly permuted."""
    p = np.random.default_rng(seed).permutation(z["centres"].shape[0])
    return {"centres": z["centres"][p], "radii": z["radii"][p], "box": z["box"],
            "on_floor": z["on_floor"][p]}


def freud_voronoi(pk):
    """voro++ through freud on the centres: (seconds, cpu seconds, sorted neighbour pairs).

    freud's box is periodic along every axis: the vertical one is made twice the
    height of the packing plus a margin, so nothing wraps there.
    """
    import freud

    x = np.asarray(pk.centres, float)
    top = float(x[:, -1].max())
    if pk.dim == 2:
        box = freud.box.Box(Lx=float(pk.box[0]), Ly=2 * top + 10, is2D=True)
        pts = np.column_stack([x[:, 0] - pk.box[0] / 2, x[:, 1] - top / 2, np.zeros(len(x))])
    else:
        box = freud.box.Box(Lx=float(pk.box[0]), Ly=float(pk.box[1]), Lz=2 * top + 10)
        pts = x - np.array([pk.box[0] / 2, pk.box[1] / 2, top / 2])
    v = freud.locality.Voronoi()
    t, c = time.perf_counter(), time.process_time()
    v.compute((box, pts))
    dt, dc = time.perf_counter() - t, time.process_time() - c
    nl = v.nlist
    i = np.asarray(nl.query_point_indices, np.int64)  # freud's are uint32: i * n overflows
    j = np.asarray(nl.point_indices, np.int64)
    keep = i != j
    keys = np.unique(np.minimum(i[keep], j[keep]) * len(x) + np.maximum(i[keep], j[keep]))
    return dt, dc, keys


def child(path, method, resolution):
    """Run one measurement; prints a JSON line."""
    import granet as gn

    z = dict(np.load(path))
    if method.endswith("+perm"):
        method, z = method[: -len("+perm")], permuted(z)
    box = z["box"]
    pk = gn.Packing(z["centres"], z["radii"], box=box, on_floor=z["on_floor"])
    if method == "freud":
        dt, dc, keys = freud_voronoi(pk)
        C = gn.navigation_map(pk, method="delaunay", max_gap=np.inf)
        mine = C.pairs[:, 0].astype(np.int64) * pk.n + C.pairs[:, 1]
        # compare the bulk: freud's box also joins the top surface to the floor through
        # the vertical period, and the unbounded hull differs by construction
        z = pk.centres[:, -1]
        bulk = (z > 4.0) & (z < z.max() - 8.0)

        def inner(k):
            return k[bulk[k // pk.n] & bulk[k % pk.n]]

        print(json.dumps({"time": dt, "cpu": dc, "peak_mb": 0.0, "count": int(keys.size),
                          "only_freud": int(np.setdiff1d(inner(keys), mine).size),
                          "only_granet": int(np.setdiff1d(inner(mine), keys).size)}))
        return
    method, _, threads = method.partition(":")
    kw = {"workers": int(threads)} if threads else {}
    if method != "scipy":  # compile the numba kernels outside the timing
        small = gn.Packing(z["centres"][:200], z["radii"][:200], box=box, on_floor=z["on_floor"][:200])
        gn.navigation_map(small, method=method)
    base = _mem_kb("VmRSS")
    t, c = time.perf_counter(), time.process_time()
    if method == "scipy":
        from scipy.spatial import Delaunay

        pairs = Delaunay(pk.centres).simplices.shape[0]
    else:
        if method == "set" and resolution > 0:
            kw["resolution"] = resolution
        pairs = gn.navigation_map(pk, method=method, **kw).n_pairs
    dt, dc = time.perf_counter() - t, time.process_time() - c
    peak = _mem_kb("VmHWM")
    print(json.dumps({"time": dt, "cpu": dc, "peak_mb": max(peak - base, 0) / 1024,
                      "count": int(pairs)}))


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
    ap.add_argument("--scaling", type=int, default=20_000,
                    help="also time every method at this many grains: time per grain ratio (0: skip)")
    ap.add_argument("--child", nargs=3, help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.child:
        child(a.child[0], a.child[1], float(a.child[2]))
        return
    import granet as gn

    try:
        import freud  # noqa: F401

        has_freud = True
    except ImportError:
        has_freud = False
        print('freud is not installed (pip install -e ".[bench]"): no voro++ comparison')
    methods = [m for m in a.methods.split(",") if m]
    per_grain = {}
    with tempfile.TemporaryDirectory() as tmp:
        for dim, n in ((2, a.n2), (3, a.n3)):
            if n <= 0:
                continue
            sizes = [a.scaling, n] if 0 < a.scaling < n else [n]
            for size in sizes:
                per_grain.update(measure(gn, tmp, dim, size, methods, a, has_freud))
            if len(sizes) == 2:
                print(f"\n{dim}D: time per grain at N = {n} / at N = {sizes[0]} (target <= 1.3)")
                for m in methods:
                    for tag in ("", "+perm"):
                        big, small = per_grain[dim, n, m + tag], per_grain[dim, sizes[0], m + tag]
                        print(f"{m + tag:>22}  wall {big[0] / small[0]:5.2f}  cpu {big[1] / small[1]:5.2f}")


def measure(gn, tmp, dim, n, methods, a, has_freud):
    """One packing: every method, ids as generated and permuted; returns per-grain times."""
    t = time.perf_counter()
    pk, _ = gn.generate.deposition(n, dim=dim, radii=(0.5, 1.0), seed=a.seed, progress=False)
    print(f"\n{dim}D, N = {n}: deposition packing made in {time.perf_counter() - t:.1f} s")
    path = os.path.join(tmp, f"pk{dim}_{n}.npz")
    np.savez(path, centres=pk.centres, radii=pk.radii, box=pk.box, on_floor=pk.on_floor)
    base = run_child(path, "scipy", a.resolution)
    print(f"{'method':>22} {'time s':>8} {'cpu s':>7} {'ratio':>7} {'peak MB':>9} {'ratio':>7} "
          f"{'pairs':>9}  target")
    print(f"{'scipy Delaunay(centres)':>22} {base['time']:8.2f} {base['cpu']:7.2f} {1.0:7.2f} "
          f"{base['peak_mb']:9.0f} {1.0:7.2f} {base['count']:>9}  (simplices)")
    fr = None
    if has_freud and dim == 3:  # the target is 3D (freud's 2D Voronoi is much slower)
        fr = run_child(path, "freud", a.resolution)
        print(f"{'voro++ (freud)':>22} {fr['time']:8.2f} {fr['cpu']:7.2f} "
              f"{fr['time'] / base['time']:7.2f} {'':>9} {'':>7} {fr['count']:>9}  "
              f"bulk neighbours: {fr['only_freud']} only in voro++, {fr['only_granet']} "
              f"only in granet's delaunay (max_gap=inf)")
    out = {}
    for m in methods:
        for tag in ("", "+perm"):
            r = run_child(path, m + tag, a.resolution)
            out[dim, n, m + tag] = (r["time"] / n, r["cpu"] / n)
            rt = r["time"] / base["time"]
            rm = r["peak_mb"] / max(base["peak_mb"], 1e-9)
            name, _, threads = m.partition(":")
            tgt = TARGETS.get(name)
            label = f"{name} ({threads} thread{'s' if threads != '1' else ''})" if threads else name
            verdict = "" if tgt is None else f"<= {tgt:g}x: {'ok' if rt <= tgt else 'MISSED'}"
            if fr is not None and dim == 3 and name in ("radical", "delaunay"):
                verdict += f"; / voro++ {r['time'] / fr['time']:.2f} (cpu {r['cpu'] / fr['cpu']:.2f})"
            print(f"{label + (' perm. ids' if tag else ''):>22} {r['time']:8.2f} {r['cpu']:7.2f} "
                  f"{rt:7.2f} {r['peak_mb']:9.0f} {rm:7.2f} {r['count']:>9}  {verdict}")
    return out


if __name__ == "__main__":
    main()
