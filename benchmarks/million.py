"""A 10⁶-grain 2D packing end to end, and propagation/layering at 10⁷ from a stored network.

    python benchmarks/million.py [--n 1000000] [--big 10000000] [--no-profile] [--top 25]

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

Part 2 (``--big`` grains, 0 to skip): a deposition-like DAG
(``benchmarks/_dags.py``) and its neighbour map saved to ``.npz``, loaded
back, then ``Transmission.from_arrays`` + propagation, repeated propagation
and layering against the same floors.

Per-stage peak memory is the resident-set high-water mark (VmHWM, reset
before each stage through /proc/self/clear_refs), so it includes compiled
code and C libraries, not only numpy.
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
from _dags import deposition_like  # noqa: E402
from propagation import best, neighbours_of  # noqa: E402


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
                  f"retained {self.rows[-1][3]:+8.0f} MB", flush=True)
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


def part2(n):
    print(f"\n== part 2: stored deposition-like network, N = {n:,}")
    st = Stages()
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "network.npz"

        def make_and_save():
            m, src, dst, q, floor = deposition_like(n)
            C = neighbours_of(m, src, dst)
            np.savez(path, senders=src, supporters=dst, fractions=q, on_floor=floor,
                     neighbours=np.asarray(C.pairs))
            return m

        m = st.run("build + save .npz (benchmark setup)", make_and_save)
        print(f"  file size {path.stat().st_size / 2**20:.0f} MB")
        z = st.run("load .npz", lambda: dict(np.load(path)))
    src, dst, q, floor = z["senders"], z["supporters"], z["fractions"], z["on_floor"]
    T = st.run("Transmission.from_arrays", gn.Transmission.from_arrays, m, src, dst, q,
               on_floor=floor)
    res = st.run("propagation (first, builds the plan)", gn.propagate, T)
    C = st.run("Neighbours from pairs", gn.Neighbours, m, z["neighbours"])
    width = int(round(np.sqrt(m)))
    S = np.arange(m - width, m)
    lay = st.run("layers + elements", gn.layers, C, T, load_set=S)
    w = np.ones(m)
    t_floor = best(lambda: np.bincount(dst, q * w[src], minlength=m), 3)
    g = np.random.default_rng(1)
    w0s = iter([g.exponential(1.0, m) for _ in range(3)])
    t_rep = best(lambda: gn.propagate(T, w0=next(w0s)), 3)
    t_bfs = best(lambda: breadth_first_order(C.matrix, int(S[0]), directed=False,
                                             return_predecessors=False), 2)
    t_lay = best(lambda: gn.layers(C, T, load_set=S, check=False), 2)
    first = st.rows[2][1] + st.rows[3][1]
    print(f"  E = {src.size:,} edges, C = {C.n_pairs:,} pairs, {lay.n_layers:,} layers, "
          f"conservation error {res.conservation_error:.1e}")
    print(f"  floor scatter-add {t_floor * 1e3:.0f} ms; repeated propagation {t_rep * 1e3:.0f} ms "
          f"(ratio {t_rep / t_floor:.2f}, target <= 1.5); from_arrays + first propagation "
          f"{first:.2f} s (ratio {first / t_floor:.1f}, target <= 10)")
    print(f"  breadth_first_order {t_bfs:.2f} s; layering {t_lay:.2f} s (ratio {t_lay / t_bfs:.2f}, "
          f"target <= 3)")
    print(f"  peak RSS of the stages {st.peak():.0f} MB")


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=1_000_000)
    ap.add_argument("--big", type=int, default=10_000_000, help="part 2 size (0 skips it)")
    ap.add_argument("--no-profile", action="store_true")
    ap.add_argument("--top", type=int, default=25)
    a = ap.parse_args()
    print("warm-up (compiles/loads the kernels) ...", flush=True)
    pk, _ = gn.generate.deposition(3000, radii=(0.8, 1.2), seed=1, progress=False)
    K = gn.contacts(pk)
    T = gn.transmission(pk, K)
    lay = gn.layers(gn.navigation_map(pk, contacts=K), T)
    statistics(pk, gn.propagate(T), lay, Stages(quiet=True))
    part1(a.n)
    if not a.no_profile:
        part1_profile(a.n, a.top)
    if a.big:
        part2(a.big)


if __name__ == "__main__":
    main()
