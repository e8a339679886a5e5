"""The force-network ensemble: effective samples per second at ~48 and ~500 dimensions.

    python benchmarks/force_ensemble.py [--small 60] [--large 540] [--mu 1.0] [--samples 1000]
                                        [--baseline-samples 300] [--baseline-steps 10000]
                                        [--skip-large-baseline] [--only small|large]

On 2D sequential depositions of ``--small`` and ``--large`` grains (μ =
``--mu``; 48 and about 500 free directions of the polytope of admissible
networks), in the same run:

- today's method as the baseline: ``walk="hit-and-run"`` (covariance-adapted
  hit-and-run, plain Python, the sampler before the billiard walk), with 4
  chains for R-hat; at 48 dimensions with its defaults (burn-in 50·dim²
  steps, thinning = the pilot's autocorrelation time, capped at 50·dim) and
  ``--baseline-samples``; at 500 dimensions its default burn-in (1.3·10⁷
  steps per chain) does not fit a benchmark, so each chain gets
  ``--baseline-steps`` chords, half of them burn-in, thin = dim (at the
  48-dimension autocorrelation time of ~3·dim² chords, far from mixed: the
  printed ESS and R-hat say so);
- the default sampler (``walk="billiard"``: reflective flights in the
  adapted rounding, compiled, 4 chains) with its defaults.

For each: the wall-clock seconds of the whole call (set-up, burn-in and
sampling; the set-up — forced contacts, starting point, null space — is
printed apart), and the effective sample size by the multi-chain Geyer
estimator (granet.forces._chains) of three kinds of observables: every
contact's f_n (least and median over contacts), the largest f_n of each
network, and the median f_n of each network; the largest split R-hat over
the contacts' f_n; ESS/s = ESS / seconds, and ESS per CPU second of the
process (on a shared machine the wall clock mostly measures the load). The ratio of the least per-contact
ESS/s of the two methods is the issue's figure. The compiled kernel is
compiled (or read from numba's disk cache) at a warm-up, not in the timings.
"""

import argparse
import os
import sys
import time
import warnings
from pathlib import Path

os.environ.setdefault("GRANET_INTERPRET_SECONDS", "0")

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def _dim(pk, K, mu):
    """Free directions of the admissible set (null space of the balance equations; no contact
    of a deposition at μ > 0 is forced)."""
    from granet.forces._solve import system

    S = system(pk, K, mu)
    return S.n_unknowns - int(np.linalg.matrix_rank(S.A.toarray()))


def timed(f, *args, **kw):
    c = time.process_time()
    S = f(*args, **kw)
    S.diagnostics["cpu_seconds"] = time.process_time() - c
    return S


def measure(S):
    from granet.forces import _chains

    per = S._per_chain(S.fn)                                   # (chains, draws, contacts)
    moving = ~S.contacts["forced"].to_numpy() & (S.contacts["var"].to_numpy() > 0)
    per = per[:, :, moving]
    e = _chains.ess(per)
    summ = np.stack([per.max(axis=2), np.median(per, axis=2)], axis=2)
    es = _chains.ess(summ)
    d = S.diagnostics
    secs = d["seconds"]
    return {"dim": d["dim"], "walk": d["walk"], "seconds": secs, "setup": d["setup_seconds"],
            "samples": d["samples"], "thin": d["thin"], "burn_in": d["burn_in"], "steps": d["steps"],
            "ess_min": float(e.min()), "ess_median": float(np.median(e)), "ess_max_fn": float(es[0]),
            "ess_median_fn": float(es[1]), "rhat": float(_chains.rhat(per).max()),
            "ess_s_min": float(e.min()) / secs, "ess_s_median": float(np.median(e)) / secs,
            "cpu": d["cpu_seconds"], "ess_cpu_min": float(e.min()) / d["cpu_seconds"],
            "reflections": d["reflections"], "residual": d["residual"], "violation": d["violation"]}


def show(label, r):
    print(f"  {label:<12} dim {r['dim']}: {r['seconds']:.1f} s (set-up {r['setup']:.1f} s), "
          f"{r['samples']} samples, thin {r['thin']}, burn-in {r['burn_in']}/chain; ESS f_n per contact "
          f"min {r['ess_min']:.0f} / median {r['ess_median']:.0f}, of max f_n {r['ess_max_fn']:.0f}, of "
          f"median f_n {r['ess_median_fn']:.0f}; R-hat max {r['rhat']:.3f}; ESS/s min {r['ess_s_min']:.3g} / "
          f"median {r['ess_s_median']:.3g}; per CPU second ({r['cpu']:.1f} s) min {r['ess_cpu_min']:.3g}" + (f"; {r['reflections']:.0f} reflections/flight"
                                                 if r["walk"] == "billiard" else "")
          + f"; residual {r['residual']:.1e}, violation {r['violation']:.1e}", flush=True)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--small", type=int, default=60)
    p.add_argument("--large", type=int, default=540)
    p.add_argument("--mu", type=float, default=1.0)
    p.add_argument("--samples", type=int, default=1000)
    p.add_argument("--baseline-samples", type=int, default=300)
    p.add_argument("--baseline-steps", type=int, default=10000)
    p.add_argument("--only", choices=["small", "large"], default=None)
    p.add_argument("--skip-large-baseline", action="store_true")
    a = p.parse_args()
    import granet as gn
    from granet.forces._solve import system

    print(f"{time.strftime('%Y-%m-%d %H:%M')}, load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} "
          "cores", flush=True)
    import pandas as pd

    pk = gn.Packing([[0.0, 1.0]], 1.0, weights=[1.0], floor=None)
    walls = pd.DataFrame({"i": 0, "j": -1, "wall": ["a", "b", "c"], "nx": 0.0, "ny": -1.0})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        gn.forces.ensemble(pk, None, mu=0, walls=walls, samples=20, seed=0)   # warm-up: compiled
    for n in {"small": (a.small,), "large": (a.large,)}.get(a.only, (a.small, a.large)):
        pk, K = gn.generate.deposition(n, dim=2, seed=1)
        print(f"2D deposition N={n}, mu={a.mu:g}, {system(pk, K, a.mu).m} contacts", flush=True)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            if n == a.small:
                old = timed(gn.forces.ensemble, pk, K, mu=a.mu, samples=a.baseline_samples, seed=0,
                            walk="hit-and-run")
                show("hit-and-run", base := measure(old))
            elif not a.skip_large_baseline:
                # today's defaults do not fit: --baseline-steps per chain, half of them burn-in
                steps = a.baseline_steps
                k = _dim(pk, K, a.mu)
                old = timed(gn.forces.ensemble, pk, K, mu=a.mu, samples=4 * max(steps // (2 * k), 2), seed=0,
                            walk="hit-and-run", burn_in=steps // 2, thin=k)
                show("hit-and-run", base := measure(old))
            else:
                base = None
            new = timed(gn.forces.ensemble, pk, K, mu=a.mu, samples=a.samples, seed=0)
            show("billiard", r := measure(new))
        for w in caught:
            print(f"  warning: {w.message}")
        if base:
            print(f"  ESS/s ratio billiard / hit-and-run: least over contacts {r['ess_s_min'] / base['ess_s_min']:.0f}, "
                  f"median {r['ess_s_median'] / base['ess_s_median']:.0f}; per CPU second, least "
                  f"{r['ess_cpu_min'] / base['ess_cpu_min']:.0f}", flush=True)


if __name__ == "__main__":
    main()
