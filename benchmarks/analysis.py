"""granet.analysis: the issue-6 results table and speed against baselines.

Usage::

    python benchmarks/analysis.py results [--n2 5000 --n3 5000 --seeds 0 1 2]
    python benchmarks/analysis.py bench [--n 20000]

``results`` prints, for sequential depositions in 2D and 3D with the uniform
and the random (q-model, frozen per contact) rules, per seed: the per-layer
fitted Lévy exponent γ (median and quartiles over layers), the chain
persistence length (mean chain length in layers and its geometric decay
length ξ), the fraction of layers whose γ interval excludes 2 (a Gaussian), the roughness
persistence length (height and curvature), the
curvature–focalisation rank correlation (element and grain level, with
permutation p-values) and the response to a 1° tilt (layer change, Jaccard
of strong edges, relative L1 weight change), then the mean over seeds with
95% t intervals.

``bench`` times the network statistics, the stable fit and the layer
statistics against their baselines; then the same packing with its grain ids
randomly permuted (rows of positions and contacts shuffled, as users' files
come) goes through the same pipeline: the ratio permuted / as generated is
printed per stage and the answers are checked to equal after mapping ids.
"""

import os
import argparse
import resource
import sys
import time
import tracemalloc
from pathlib import Path

os.environ.setdefault("GRANET_INTERPRET_SECONDS", "0")  # kernels compile at the warm-up (granet._jit)

import numpy as np
import pandas as pd

import granet as gn
import granet.analysis as ga

sys.path.insert(0, str(Path(__file__).parent))
from _dags import permuted_packing, same, same_pairs  # noqa: E402


def one(dim, n, seed, rule):
    pk, K = gn.generate.deposition(n, dim=dim, seed=seed, radii=(0.9, 1.1))
    a = ga.fragility_state(pk, K, rule=rule, seed=seed)
    lay, res = a.layering, a.propagation
    fl = ga.fit_layers(res.weights, lay, n_boot=100, min_grains=50, seed=seed)
    g = fl.gamma.dropna()
    below2 = float((fl.gamma_hi.dropna() < 2).mean())  # layers whose 95% CI excludes gamma = 2
    cs = ga.chain_statistics(res, lay).iloc[0]
    ph = ga.layer_persistence(lay, "height")
    pc = ga.layer_persistence(lay, "curvature")
    ce = ga.curvature_focalisation(lay, level="element", seed=seed).iloc[0]
    cg = ga.curvature_focalisation(lay, level="grain", seed=seed).iloc[0]
    b = ga.fragility_state(gn.generate.tilt(pk, np.radians(1.0)), K, rule=rule, seed=seed,
                           neighbours=a.neighbours, load_set=lay.load_set)
    fr = ga.fragility(a, b).iloc[0]
    return {"dim": dim, "rule": rule, "seed": seed, "grains": pk.n, "layers": lay.n_layers,
            "gamma_median": g.median(), "gamma_q25": g.quantile(0.25), "gamma_q75": g.quantile(0.75),
            "gamma_ci_below2": below2,
            "chain_mean_layers": cs.mean_length, "chain_xi": cs.persistence_length,
            "rough_xi_height": ph.attrs["persistence_length"],
            "rough_xi_curv": pc.attrs["persistence_length"],
            "curvfocal_elem": ce.spearman, "curvfocal_elem_p": ce.p_value,
            "curvfocal_grain": cg.spearman, "curvfocal_grain_p": cg.p_value,
            "tilt1_layer_change": fr.layer_change, "tilt1_jaccard": fr.jaccard_strong,
            "tilt1_weight_l1": fr.weight_l1}


def results(n2, n3, seeds):
    rows = []
    for dim, n in ((2, n2), (3, n3)):
        for rule in ("uniform", "random"):
            for s in seeds:
                t = time.perf_counter()
                rows.append(one(dim, n, s, rule))
                print(f"# dim={dim} rule={rule} seed={s}: {time.perf_counter() - t:.1f} s", flush=True)
    df = pd.DataFrame(rows)
    pd.set_option("display.width", 250)
    pd.set_option("display.max_columns", 40)
    print(df.round(3).to_string(index=False))
    from scipy import stats

    cols = [c for c in df.columns if c not in ("dim", "rule", "seed", "grains")]
    out = []
    for (dim, rule), grp in df.groupby(["dim", "rule"]):
        row = {"dim": dim, "rule": rule}
        for c in cols:
            x = grp[c].replace([np.inf, -np.inf], np.nan).dropna().to_numpy()
            if x.size > 1:
                h = stats.t.ppf(0.975, x.size - 1) * x.std(ddof=1) / np.sqrt(x.size)
                row[c] = f"{x.mean():.3g} ± {h:.2g}"
            elif x.size:
                row[c] = f"{x.mean():.3g}"
            else:
                row[c] = "inf" if np.isinf(grp[c]).any() else "nan"
        out.append(row)
    print(pd.DataFrame(out).T.to_string(header=False))


def timed(f, *a, memory=True, **k):
    """(result, seconds, peak MiB): timed without tracing, then traced once for memory."""
    t = time.perf_counter()
    r = f(*a, **k)
    dt = time.perf_counter() - t
    peak = np.nan
    if memory:
        tracemalloc.start()
        f(*a, **k)
        peak = tracemalloc.get_traced_memory()[1] / 2**20
        tracemalloc.stop()
    return r, dt, peak


def bench(n=20000):
    import igraph as ig
    import networkx as nx
    from scipy.stats import levy_stable

    pk, K = gn.generate.deposition(n, seed=1, radii=(0.9, 1.1))
    C = gn.navigation_map(pk, contacts=K)
    print(f"packing: {pk}, C: {C}")
    # triangles and squares on C: granet sparse products vs networkx (triangles only)
    from granet.analysis._network_stats import _adjacency, _triangles_squares

    A = _adjacency(C.n_grains, C.pairs)
    _, t_g, m_g = timed(_triangles_squares, A)
    g = C.to_networkx()
    _, t_nx, _ = timed(nx.triangles, g, memory=False)
    print(f"triangles + squares per grain: granet {t_g:.3f} s ({m_g:.0f} MiB) | networkx "
          f"triangles only {t_nx:.2f} s | ratio {t_nx / t_g:.1f}")
    _, t_gs, m_gs = timed(ga.grain_statistics, C, n_pivots=64, seed=0)
    print(f"grain_statistics (all columns, 64-pivot betweenness) {t_gs:.2f} s ({m_gs:.0f} MiB)")
    # sampled betweenness: igraph subset betweenness vs networkx k-sampled and igraph exact
    _, t_b, m_b = timed(ga.sampled_betweenness, C, n_pivots=32, seed=0)
    _, t_nb, _ = timed(nx.betweenness_centrality, g, k=32, seed=0, memory=False)
    gi = ig.Graph(n=C.n_grains, edges=C.pairs.tolist())
    _, t_ie, _ = timed(gi.betweenness, memory=False)
    print(f"betweenness 32 pivots: granet {t_b:.2f} s ({m_b:.0f} MiB) | networkx k=32 {t_nb:.2f} s "
          f"(ratio {t_nb / t_b:.1f}) | igraph exact (all {C.n_grains} sources) {t_ie:.2f} s")
    # stable fit with 200 bootstrap replicates vs one scipy MLE on a small sample
    x = levy_stable.rvs(1.5, 0.5, size=5000, random_state=0)
    _, t_cf, m_cf = timed(ga.fit_stable, x, n_boot=200, seed=0)
    _, t_q, _ = timed(ga.fit_stable, x, method="quantile", n_boot=200, seed=0)
    _, t_mle, _ = timed(levy_stable.fit, x[:200], memory=False)
    print(f"fit_stable n=5000, 200 bootstraps: cf {t_cf:.2f} s ({m_cf:.0f} MiB), quantile {t_q:.2f} s | "
          f"scipy MLE on 200 values, no bootstrap {t_mle:.1f} s")
    # layer roughness and persistence
    T = gn.transmission(pk, K)
    lay = gn.layers(C, T)
    _, t_r, m_r = timed(ga.layer_roughness, lay)
    _, t_p, _ = timed(ga.layer_persistence, lay)
    res = gn.propagate(T)
    _, t_c, m_c = timed(ga.chain_statistics, res, lay)
    print(f"layer_roughness {t_r:.2f} s ({m_r:.0f} MiB), layer_persistence {t_p:.2f} s, "
          f"chain_statistics {t_c:.2f} s ({m_c:.0f} MiB), {lay.n_layers} layers")
    permuted_run(pk, K)
    print(f"max RSS {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MiB")


def pipeline(pk, K):
    """The deterministic stages of bench (no sampled pivots): {stage: (seconds, result)}."""
    from granet.analysis._network_stats import _adjacency, _triangles_squares

    out = {}

    def stage(name, f, *a, **k):
        t = time.perf_counter()
        r = f(*a, **k)
        out[name] = (time.perf_counter() - t, r)
        return r

    C = stage("navigation_map", gn.navigation_map, pk, contacts=K)
    stage("triangles + squares", _triangles_squares, _adjacency(C.n_grains, C.pairs))
    stage("grain_statistics", ga.grain_statistics, C, n_pivots=64, seed=0)
    T = stage("transmission", gn.transmission, pk, K)
    res = stage("propagate", gn.propagate, T)
    lay = stage("layers", gn.layers, C, T)
    stage("layer_roughness", ga.layer_roughness, lay)
    stage("layer_persistence", ga.layer_persistence, lay)
    stage("chain_statistics", ga.chain_statistics, res, lay)
    return out, C, res, lay


def permuted_run(pk, K):
    """The same packing with ids in random order through the same stages: time ratios and
    equality of the answers after mapping ids back."""
    small, Ks = gn.generate.deposition(500, seed=2, radii=(0.9, 1.1))
    pipeline(*permuted_packing(small, Ks)[1:])  # warm-up: kernels of the scattered-id paths
    a, C, res, lay = pipeline(pk, K)
    p, pk2, K2 = permuted_packing(pk, K)
    b, C2, res2, lay2 = pipeline(pk2, K2)
    print("ids permuted / as generated: " + ", ".join(f"{k} {b[k][0] / a[k][0]:.2f}" for k in a))
    gs, gs2 = a["grain_statistics"][1], b["grain_statistics"][1]
    cols = [c for c in gs.columns if c not in ("grain", "betweenness")]  # pivots are drawn by index
    tri = [same(x, y, p) for x, y in zip(a["triangles + squares"][1], b["triangles + squares"][1])]
    checks = {
        "C": same_pairs(np.asarray(C.pairs), np.asarray(C2.pairs), p),
        "triangles/squares": all(tri),
        "grain statistics": all(same(gs[c].to_numpy(), gs2[c].to_numpy(), p) for c in cols),
        "weights": same(res.weights, res2.weights, p),
        "layer of each grain": same(lay.layer, lay2.layer, p),
        "roughness": all(same(a["layer_roughness"][1][c].to_numpy(), b["layer_roughness"][1][c].to_numpy())
                         for c in a["layer_roughness"][1].columns if a["layer_roughness"][1][c].dtype.kind in "iuf"),
        "chains": all(same(a["chain_statistics"][1][c].to_numpy(), b["chain_statistics"][1][c].to_numpy())
                      for c in a["chain_statistics"][1].columns if a["chain_statistics"][1][c].dtype.kind in "iuf"),
    }
    print("equal after mapping ids: " + ", ".join(f"{k} {v}" for k, v in checks.items())
          + f" -> equal: {all(checks.values())}")


if __name__ == "__main__":
    p = argparse.ArgumentParser()
    p.add_argument("what", choices=["results", "bench"])
    p.add_argument("--n2", type=int, default=5000)
    p.add_argument("--n3", type=int, default=5000)
    p.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    p.add_argument("--n", type=int, default=20000, help="grains of the bench packing")
    a = p.parse_args()
    results(a.n2, a.n3, a.seeds) if a.what == "results" else bench(a.n)
