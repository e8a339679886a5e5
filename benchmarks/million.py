"""A 10⁶-grain 2D packing end to end, and propagation/layering at 10⁷–10⁸ grains streamed from files.

    python benchmarks/million.py [--n 1000000] [--big [N]] [--part2-only] [--float32]
                                 [--floors auto|yes|no] [--compare auto|yes|no]
                                 [--no-profile] [--top 25]

Part 1 (``--n`` grains, sequential deposition, radii uniform in [0.8, 1.2]):
the time and the peak resident memory of every stage — generate
(``gn.generate.deposition``), contacts K (``gn.contacts``), navigation map C
(``gn.navigation_map``, set Voronoi), transmission Q (``gn.transmission``,
uniform), propagation (``gn.propagate``), layers (``gn.layers``) and
statistics (``Layering.table``, ``gn.analysis``: normalised weights and
P(v), load concentration, chain statistics, layer persistence) — with the
floor baselines of ``benchmarks/propagation.py`` on the same network
(``np.bincount`` scatter-add for propagation, ``scipy.sparse.csgraph.
breadth_first_order`` for layering), then the same stages on the packing with
its grain ids randomly permuted (ratios printed), then a cProfile of the
whole pipeline (the functions where the time goes).

Part 2 (``--big N`` grains, default 10⁷; ``--big`` alone: 10⁸; 0 skips it): a
deposition-like DAG (``benchmarks/_dags.py``, about 1.95 edges per grain) is
written by chunks of rows to ``.npy`` files under /tmp (int32 ids, float64
fractions, float32 with ``--float32``) and never held in RAM; its neighbour
map C is built from them as a CSR with int32 indices
(``gn.Neighbours.from_csr``); ``Transmission.from_arrays(..., compact=True)``
reads the memory maps in place; then the first propagation, the layers and
elements, and a propagation with new proper weights. Printed: each stage's
time and peak RSS, the peak RSS over all stages in bytes per grain, and the
conservation error (with ``--float32`` also its stated bound). Up to 3·10⁷
grains (``--floors``/``--compare``) also the ratios to the floors (repeated
propagation and ``from_arrays`` + first propagation against one scatter-add,
layering against one ``breadth_first_order``) of the compact transmission and
of the default one (int64, float64, relabelled sweeps; built from the same
edges in RAM), and whether both give the same weights and layering.

Per-stage peak memory is the resident-set high-water mark (VmHWM, reset
before each stage through /proc/self/clear_refs), so it includes compiled
code, C libraries and the pages of the memory-mapped files a stage reads, not
only numpy. Before a 10⁸ run check ``free -g`` (15 GB available at least) and
run it under a limit, e.g. ``prlimit --as=$((20*1024**3)) python
benchmarks/million.py --part2-only --big`` (address space: a failed
allocation raises MemoryError rather than waking the OOM killer).
"""

import os
import argparse
import cProfile
import io
import pstats
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("GRANET_INTERPRET_SECONDS", "0")  # kernels compile at the warm-up (granet._jit)

import numpy as np
from scipy.sparse.csgraph import breadth_first_order

sys.path.insert(0, str(Path(__file__).parent))
import granet as gn  # noqa: E402
from _dags import deposition_like_files, neighbour_csr  # noqa: E402
from propagation import best  # noqa: E402


def _status(field):
    with open("/proc/self/status") as fh:
        for line in fh:
            if line.startswith(field):
                return int(line.split()[1]) / 1024  # MB
    return float("nan")


def reset_peak():
    try:
        with open("/proc/self/clear_refs", "w") as fh:
            fh.write("5")
    except OSError:
        pass


class Stages:
    """Time and peak RSS of each stage, printed as they finish."""

    def __init__(self, quiet=False):
        self.rows = []
        self.quiet = quiet
        self.base = _status("VmRSS")

    def run(self, name, f, *args, **kw):
        reset_peak()
        before = _status("VmRSS")
        t0 = time.perf_counter()
        out = f(*args, **kw)
        dt = time.perf_counter() - t0
        peak = _status("VmHWM")
        self.rows.append((name, dt, peak, _status("VmRSS") - before))
        if not self.quiet:
            print(f"  {name:38s} {dt:9.2f} s   peak RSS {peak:8.0f} MB   "
                  f"from {before:8.0f} MB, retained {self.rows[-1][3]:+8.0f} MB", flush=True)
        return out

    def total(self, names=None):
        return sum(r[1] for r in self.rows if names is None or r[0] in names)

    def peak(self):
        """Largest per-stage peak RSS (the process high-water mark is reset per stage)."""
        return max(r[2] for r in self.rows)


def statistics(pk, res, lay, st):
    A = gn.analysis
    st.run("stats: Layering.table", lay.table, weights=res)
    v = st.run("stats: normalised weights", A.normalised_weights, res.weights, lay.layer)
    st.run("stats: P(v) pooled + per layer", A.weight_histogram, res.weights, lay.layer, bins=60,
           per_layer=True)
    st.run("stats: load concentration", A.load_concentration, res.weights, lay.layer)
    st.run("stats: chain statistics", A.chain_statistics, res, lay)
    st.run("stats: layer persistence (height)", A.layer_persistence, lay, "height")
    return v


def part1(n, seed=0):
    print(f"\n== part 1: 2D deposition, N = {n:,} grains, radii U[0.8, 1.2]")
    st = Stages()
    pk, Ksup = st.run("generate (deposition)", gn.generate.deposition, n, radii=(0.8, 1.2),
                      seed=seed, progress=False)
    K = st.run("contacts K (gn.contacts)", gn.contacts, pk)
    C = st.run("navigation map C (set Voronoi)", gn.navigation_map, pk, contacts=K)
    T = st.run("transmission Q (uniform)", gn.transmission, pk, K)
    res = st.run("propagation (first, builds the plan)", gn.propagate, T)
    lay = st.run("layers + elements", gn.layers, C, T)
    statistics(pk, res, lay, st)
    main = [r[0] for r in st.rows]
    print(f"  {'total':38s} {st.total():9.2f} s   peak RSS {st.peak():8.0f} MB")
    permuted_stages(pk, st)
    print(f"  K: {K.n_pairs:,} contacts ({Ksup.n_pairs:,} deposition supports), C: {C.n_pairs:,} "
          f"neighbours, T: {T.n_edges:,} edges, {lay.n_layers} layers, {lay.n_elements:,} "
          f"elements, conservation error {res.conservation_error:.1e}")
    # floors on the same network
    src, dst, q = np.asarray(T.senders), np.asarray(T.supporters), np.asarray(T.fractions)
    w = np.asarray(res.weights)
    t_floor = best(lambda: np.bincount(dst, q * w[src], minlength=T.n_grains))
    t_rep = best(lambda: gn.propagate(T, w0=np.asarray(pk.weights) * 1.5))
    S = np.asarray(lay.load_set)
    t_bfs = best(lambda: breadth_first_order(C.matrix, int(S[0]), directed=False,
                                             return_predecessors=False), 3)
    t_lay = best(lambda: gn.layers(C, T, check=False), 3)
    t_lay_s = best(lambda: gn.layers(C, T, load_set=S, check=False), 3)
    t_top = best(lambda: gn.top_surface(pk), 3)
    print(f"  floors: scatter-add {t_floor * 1e3:.1f} ms -> repeated propagation "
          f"{t_rep * 1e3:.1f} ms (ratio {t_rep / t_floor:.2f}); breadth_first_order "
          f"{t_bfs * 1e3:.1f} ms -> layering {t_lay * 1e3:.1f} ms (ratio {t_lay / t_bfs:.2f}), "
          f"of which the default load set gn.top_surface {t_top * 1e3:.1f} ms; layering with "
          f"S given {t_lay_s * 1e3:.1f} ms (ratio {t_lay_s / t_bfs:.2f})")
    return main


def permuted_stages(pk, st, seed=7):
    """The stages after generation again with grain ids randomly permuted (as real data come)."""
    p = np.random.default_rng(seed).permutation(pk.n)
    pk2 = gn.Packing(pk.centres[p], pk.radii[p], box=pk.box, on_floor=pk.on_floor[p])
    sp = Stages(quiet=True)
    K = sp.run("contacts K (gn.contacts)", gn.contacts, pk2)
    C = sp.run("navigation map C (set Voronoi)", gn.navigation_map, pk2, contacts=K)
    T = sp.run("transmission Q (uniform)", gn.transmission, pk2, K)
    sp.run("propagation (first, builds the plan)", gn.propagate, T)
    sp.run("layers + elements", gn.layers, C, T)
    ref = {name: dt for name, dt, *_ in st.rows}
    print("  permuted ids / ids as generated: " + ", ".join(
        f"{name.split(' (')[0]} {dt / ref[name]:.2f}" for name, dt, *_ in sp.rows))


def part1_profile(n, top, seed=0):
    print(f"\n== cProfile of the part-1 pipeline (N = {n:,}), top {top} functions by own time")
    prof = cProfile.Profile()

    def pipeline():
        pk, _ = gn.generate.deposition(n, radii=(0.8, 1.2), seed=seed, progress=False)
        K = gn.contacts(pk)
        C = gn.navigation_map(pk, contacts=K)
        T = gn.transmission(pk, K)
        res = gn.propagate(T)
        lay = gn.layers(C, T)
        statistics(pk, res, lay, Stages(quiet=True))

    prof.runcall(pipeline)
    s = io.StringIO()
    ps = pstats.Stats(prof, stream=s).sort_stats("tottime")
    ps.print_stats(top)
    print("\n".join(s.getvalue().splitlines()[4:]))


def part2(n, float32=False, floors=None, compare=None, permuted=False):
    """Propagation and layering of a deposition-like DAG of ``n`` grains streamed to files."""
    floors = n <= 30_000_000 if floors is None else floors
    # (with float32 files the default transmission would hold float32-rounded fractions in
    # float64, whose rows miss 1 by more than its 1e-9 check allows: no comparison)
    compare = n <= 30_000_000 and not float32 if compare is None else compare
    print(f"\n== part 2: deposition-like DAG streamed to .npy files, N = {n:,} "
          f"({'float32' if float32 else 'float64'} fractions, compact transmission"
          f"{', grain ids permuted' if permuted else ''})")
    st = Stages()
    with tempfile.TemporaryDirectory(dir="/tmp") as d:
        m, width, paths = st.run("generate -> .npy files (setup)", deposition_like_files, n, d,
                                 float32=float32, permute=7 if permuted else None)
        inv = np.load(paths.pop("ids")) if permuted else None
        size = sum(p.stat().st_size for p in paths.values())
        mm = {k: np.load(p, mmap_mode="r") for k, p in paths.items()}
        src, dst, q, floor = mm["senders"], mm["supporters"], mm["fractions"], mm["on_floor"]
        C = st.run("C: neighbour CSR from the files", neighbour_csr, m, width, src, dst, inv=inv)
        T = st.run("Transmission.from_arrays (memory maps)", gn.Transmission.from_arrays, m, src, dst,
                   q, on_floor=floor, compact=True, float32=float32)
        E = src.size
        del mm, src, dst, q, floor
        print(f"  files {size / 2**20:.0f} MB (read in place by from_arrays, then unmapped)")
        res = st.run("propagation (first)", gn.propagate, T)
        err = res.conservation_error
        S = np.arange(m - width, m)
        if permuted:
            S = np.sort(inv[S])
            del inv
        lay = st.run("layers + elements", gn.layers, C, T, load_set=S)
        w0 = np.random.default_rng(1).exponential(1.0, m)
        weights = res.weights if compare else None
        del res  # its weights kept only for the comparison below
        res2 = st.run("propagation (new w0)", gn.propagate, T, w0=w0)
        err2 = res2.conservation_error
        del res2, w0
        peak = st.peak()
        print(f"  E = {E:,} edges, C = {C.n_pairs:,} pairs, {lay.n_layers:,} layers, "
              f"{lay.n_elements:,} elements, conservation error {err:.1e} (new w0: {err2:.1e}"
              + (f"; bound for float32 fractions {_float32_bound(T):.1e})" if float32 else ")"))
        print(f"  peak RSS {peak:.0f} MB = {peak * 2**20 / m:.0f} bytes per grain "
              f"(process high-water mark over the stages; baseline {st.base:.0f} MB of it)")
        if floors:
            ratios(T, C, S, m, "compact")
        if not compare:
            return
        # the default transmission from the same files, loaded into RAM only now
        z = {k: np.load(p) for k, p in paths.items()}
    print("  the same with the default transmission (int64, float64, relabelled sweeps), in RAM:")
    sd = Stages()
    T0 = sd.run("Transmission.from_arrays (in RAM)", gn.Transmission.from_arrays, m,
                z["senders"], z["supporters"], z["fractions"], on_floor=z["on_floor"])
    r0 = sd.run("propagation (first)", gn.propagate, T0)
    l0 = sd.run("layers + elements", gn.layers, C, T0, load_set=S)
    tol = 2.0**-24 * (T0.depth + 1) if float32 else 0.0
    same = (np.allclose(r0.weights, weights, rtol=tol, atol=0) and
            np.array_equal(l0.layer, lay.layer) and np.array_equal(l0.element_edges, lay.element_edges))
    print(f"  compact and default agree (weights {'within depth * 2**-24' if float32 else 'bit for bit'}, "
          f"layers, element network): {same}")
    if floors:
        ratios(T0, C, S, m, "default")


def _float32_bound(T):
    """The conservation tolerance of float32 fractions for w0 = 1 (granet.weights._propagate):
    1e-9 + 2**-24 * sum(w) / N, with sum(w) = N + sum over grains of their levels at most."""
    return 1e-9 + 2.0**-24 * (T.n_grains + float(np.asarray(T.levels, np.float64).sum())) / T.n_grains


def warm_part2(float32, permuted=False):
    """Compile the kernels of part 2 (compact transmission, int32 C) on a small DAG."""
    with tempfile.TemporaryDirectory(dir="/tmp") as d:
        # more than 2**16 edges: the compiled edge checks and CSR construction
        m, width, paths = deposition_like_files(60_000, d, float32=float32,
                                                permute=7 if permuted else None)
        inv = np.load(paths.pop("ids")) if permuted else None
        mm = {k: np.load(p, mmap_mode="r") for k, p in paths.items()}
        C = neighbour_csr(m, width, mm["senders"], mm["supporters"], inv=inv)
        T = gn.Transmission.from_arrays(m, mm["senders"], mm["supporters"], mm["fractions"],
                                        on_floor=mm["on_floor"], compact=True, float32=float32)
        z = {k: np.array(v) for k, v in mm.items()}
        del mm
    T0 = gn.Transmission.from_arrays(m, z["senders"], z["supporters"], z["fractions"], on_floor=z["on_floor"])
    S = np.arange(m - width, m) if inv is None else np.sort(inv[m - width:])
    gn.layers(C, T0, load_set=S)
    gn.propagate(T0)
    gn.propagate(T)
    gn.layers(C, T, load_set=S)
    gn.propagate(T, w0=np.ones(m))


def ratios(T, C, S, m, label):
    """Repeated propagation, first propagation and layering against their floors."""
    q = np.asarray(T.fractions)
    # the floor on int64 ids and float64 fractions whatever T stores (np.bincount would cast
    # int32 ids at each call): the same baseline for both transmissions
    src, dst, qf = np.asarray(T.senders, np.int64), np.asarray(T.supporters, np.int64), q.astype(np.float64)
    w = np.ones(m)
    t_floor = best(lambda: np.bincount(dst, qf * w[src], minlength=m), 3)
    del src, qf
    dst = np.asarray(T.supporters)
    g = np.random.default_rng(1)
    w0s = iter([g.exponential(1.0, m) for _ in range(3)])
    t_rep = best(lambda: gn.propagate(T, w0=next(w0s)), 3)

    def first():
        T1 = gn.Transmission.from_arrays(m, np.asarray(T.senders), dst, q, on_floor=T.on_floor,
                                         compact=T.compact, float32=q.dtype == np.float32)
        gn.propagate(T1)

    t_first = best(first, 2)
    t_bfs = best(lambda: breadth_first_order(C.matrix, int(S[0]), directed=False,
                                             return_predecessors=False), 2)
    t_lay = best(lambda: gn.layers(C, T, load_set=S, check=False), 2)
    print(f"  [{label}] floor scatter-add {t_floor * 1e3:.0f} ms; repeated propagation "
          f"{t_rep * 1e3:.0f} ms (ratio {t_rep / t_floor:.2f}, target <= 1.5); from_arrays + first "
          f"propagation {t_first:.2f} s (ratio {t_first / t_floor:.1f}, target <= 10); "
          f"breadth_first_order {t_bfs:.2f} s; layering {t_lay:.2f} s (ratio {t_lay / t_bfs:.2f}, "
          f"target <= 3)", flush=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=1_000_000)
    ap.add_argument("--big", nargs="?", type=int, const=100_000_000, default=10_000_000,
                    help="part 2 size (0 skips it; --big alone: 10^8)")
    ap.add_argument("--part2-only", action="store_true", help="skip part 1 (and its profile)")
    ap.add_argument("--float32", action="store_true", help="part 2 with float32 fractions")
    ap.add_argument("--permuted", action="store_true", help="part 2 with grain ids in random order")
    ap.add_argument("--floors", choices=("auto", "yes", "no"), default="auto",
                    help="part 2 against its floors (auto: up to 3*10^7 grains)")
    ap.add_argument("--compare", choices=("auto", "yes", "no"), default="auto",
                    help="part 2 also with the default transmission (auto: up to 3*10^7 grains, "
                         "float64 fractions)")
    ap.add_argument("--no-profile", action="store_true")
    ap.add_argument("--top", type=int, default=25)
    a = ap.parse_args()
    print("warm-up (compiles/loads the kernels) ...", flush=True)
    pk, _ = gn.generate.deposition(3000, radii=(0.8, 1.2), seed=1, progress=False)
    K = gn.contacts(pk)
    T = gn.transmission(pk, K)
    lay = gn.layers(gn.navigation_map(pk, contacts=K), T)
    statistics(pk, gn.propagate(T), lay, Stages(quiet=True))
    if not a.part2_only:
        part1(a.n)
        if not a.no_profile:
            part1_profile(a.n, a.top)
    if a.big:
        warm_part2(a.float32, a.permuted)
        pick = {"auto": None, "yes": True, "no": False}
        part2(a.big, float32=a.float32, floors=pick[a.floors], compare=pick[a.compare],
              permuted=a.permuted)


if __name__ == "__main__":
    main()
