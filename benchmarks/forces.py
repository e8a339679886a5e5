"""Vector force balance: gn.forces.solve against one sparse direct solve of the same equations.

    python benchmarks/forces.py [--grains 10000] [--mu 1.0] [--mu3 MU] [--infeasible-mu 0.5]
                                [--lp-grains 1000] [--ensemble-grains 60]

For a 2D and a 3D sequential deposition of ``--grains`` grains (periodic
box, floor), in separate processes (so that each peak RSS is its own):

- ``solve``: :func:`granet.forces.solve` with friction ``--mu`` (Clarabel,
  least-norm network, active-set polish; balance checked to 1e-9);
- baseline: the least-norm solution of the same balance equations without
  the cones, ``Aᵀ (A Aᵀ)⁻¹ b`` by one ``scipy.sparse.linalg.spsolve`` —
  the cost of one sparse direct solve of the system;
- the ratio, in wall-clock and in CPU time (summed over threads: on a
  shared machine the wall-clock ratio mostly measures the load), the
  balance residual of both, how many contacts the baseline
  leaves in tension or outside the Coulomb cone (why the cones are needed),
  and the peak RSS of the process.

Why μ = 1 by default: a sequential deposition is built grain by grain on
its supports without regard to friction, and at μ = 0.5 a few of its grains
cannot be balanced by any network (the solver names them). Near that edge
the interior point needs two to three times the iterations (3D, 2000
grains: 36 at μ = 0.5 against 15 at μ = 1), and an infeasible 10⁴-grain 3D
deposition followed by the grain-by-grain diagnosis (a second, larger
conic program) and μ doubling is what made the 3D run last beyond 45
minutes. So the scale runs use a comfortably feasible μ, and the time to
*report* infeasibility is measured separately, in 2D at
``--infeasible-mu`` (detection plus diagnosis, the grains named).

Then the LP alternative (``method="lp"``, HiGHS via scipy, 2D, on
``--lp-grains`` grains) against ``method="conic"`` on the same packing, and
the force-network ensemble on a ``--ensemble-grains`` deposition with its
default walk (billiard): samples per second, steps (flights) per second,
the pilot autocorrelation time (its default thinning), the effective sample
size per sample and R-hat. Effective samples per second against the former
sampler (hit-and-run) at 48 and 500 dimensions: ``benchmarks/force_ensemble.py``.
"""

import argparse
import json
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

os.environ.setdefault("GRANET_INTERPRET_SECONDS", "0")  # kernels compile at the warm-up (granet._jit)

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def _peak_mb():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def case(dim, grains, mu):
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla

    import granet as gn
    from granet.forces._solve import ForceBalanceError, system

    pk, K = gn.generate.deposition(grains, dim=dim, seed=1, radii=(0.8, 1.2))
    try:  # warm imports and compiled code
        gn.forces.solve(*gn.generate.deposition(30, dim=dim, seed=2), mu=mu)
    except ForceBalanceError:
        pass
    out = {"dim": dim, "grains": grains, "contacts": int(K.n_pairs), "tries": []}
    while True:
        t, c = time.perf_counter(), time.process_time()
        try:
            F = gn.forces.solve(pk, K, mu=mu)
        except ForceBalanceError as err:
            out["tries"].append({"mu": mu, "infeasible_grains": int(len(err.table)),
                                 "seconds": time.perf_counter() - t})
            mu *= 2
            continue
        out["solve"] = time.perf_counter() - t
        out["solve_cpu"] = time.process_time() - c
        break
    out["mu"] = mu
    out["residual"] = F.attrs["residual"]
    out["unknowns"] = F.attrs["n_unknowns"]
    S = system(pk, K, mu)
    A, b = S.A.tocsc(), S.b
    t, c = time.perf_counter(), time.process_time()
    M = (A @ A.T).tocsc()   # singular in 3D (e.g. the torque rows of a grain on one contact):
    M = M + 1e-12 * float(M.diagonal().max()) * sp.identity(M.shape[0], format="csc")   # regularised
    y = spla.spsolve(M, b)
    x = A.T @ y
    out["baseline"] = time.perf_counter() - t
    out["baseline_cpu"] = time.process_time() - c
    out["baseline_residual"] = float(np.abs(A @ x - b).max())
    X = x.reshape(S.m, S.v)
    out["baseline_tensile"] = int((X[:, 0] < 0).sum())
    out["baseline_outside_cone"] = int((np.linalg.norm(X[:, 1:], axis=1) > mu * X[:, 0]).sum())
    out["peak_mb"] = _peak_mb()
    return out


def lp_case(grains, mu):
    import granet as gn

    pk, K = gn.generate.deposition(grains, dim=2, seed=1, radii=(0.8, 1.2))
    gn.forces.solve(*gn.generate.deposition(30, dim=2, seed=2), mu=mu, method="lp")
    res = {"grains": grains}
    for m in ("conic", "lp"):
        t = time.perf_counter()
        F = gn.forces.solve(pk, K, mu=mu, method=m)
        res[m] = time.perf_counter() - t
        res[m + "_residual"] = F.attrs["residual"]
        res[m + "_sum_fn"] = float(F["fn"].sum())
        res[m + "_norm"] = float(np.sqrt((F[["fx", "fy"]].to_numpy() ** 2).sum()))
    return res


def ensemble_case(grains, mu):
    import granet as gn

    pk, K = gn.generate.deposition(grains, dim=2, seed=1)
    out = {"grains": grains}
    S = gn.forces.ensemble(pk, K, mu=mu, samples=1000, seed=0)
    d = S.diagnostics
    out.update({k: d[k] for k in ("dim", "walk", "burn_in", "thin", "samples", "steps", "seconds", "tau_pilot",
                                  "samples_per_second", "tau_max", "ess_min", "ess_median", "rhat_max",
                                  "residual", "violation")})
    out["steps_per_second"] = d["steps"] / d["seconds"]
    return out


def infeasible_case(grains, mu):
    import granet as gn
    from granet.forces._solve import ForceBalanceError

    pk, K = gn.generate.deposition(grains, dim=2, seed=1, radii=(0.8, 1.2))
    t = time.perf_counter()
    try:
        gn.forces.solve(pk, K, mu=mu)
        named = 0
    except ForceBalanceError as err:
        named = int(len(err.table))
    return {"grains": grains, "mu": mu, "named": named, "seconds": time.perf_counter() - t}


def _child(kind, *args):
    cmd = [sys.executable, __file__, "--child", kind] + [str(a) for a in args]
    r = subprocess.run(cmd, capture_output=True, text=True, check=True)
    return json.loads(r.stdout.strip().splitlines()[-1])


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--grains", type=int, default=10000)
    p.add_argument("--mu", type=float, default=1.0)
    p.add_argument("--infeasible-mu", type=float, default=0.5,
                   help="friction at which the 2D deposition's infeasibility report is timed (0: skip)")
    p.add_argument("--mu3", type=float, default=None, help="friction of the 3D case (default --mu)")
    p.add_argument("--lp-grains", type=int, default=1000)
    p.add_argument("--ensemble-grains", type=int, default=60)
    p.add_argument("--child", nargs="+", default=None, help=argparse.SUPPRESS)
    a = p.parse_args()
    if a.child:
        kind, *rest = a.child
        fn = {"case": lambda d, n, mu: case(int(d), int(n), float(mu)),
              "lp": lambda n, mu: lp_case(int(n), float(mu)),
              "ensemble": lambda n, mu: ensemble_case(int(n), float(mu)),
              "infeasible": lambda n, mu: infeasible_case(int(n), float(mu))}[kind]
        print(json.dumps(fn(*rest)))
        return
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores", flush=True)
    for dim in (2, 3):
        r = _child("case", dim, a.grains, a.mu if dim == 2 or a.mu3 is None else a.mu3)
        for t in r["tries"]:
            print(f"{dim}D N={a.grains}: mu={t['mu']:g} infeasible ({t['infeasible_grains']} grains "
                  f"named) in {t['seconds']:.1f} s")
        print(f"{dim}D N={a.grains} contacts={r['contacts']} unknowns={r['unknowns']} mu={r['mu']:g}: "
              f"solve {r['solve']:.2f} s, one spsolve {r['baseline']:.2f} s, "
              f"ratio {r['solve'] / r['baseline']:.1f} (CPU time, all threads: {r['solve_cpu']:.2f} s / "
              f"{r['baseline_cpu']:.2f} s, ratio {r['solve_cpu'] / r['baseline_cpu']:.1f}); "
              f"residual {r['residual']:.1e} "
              f"(baseline {r['baseline_residual']:.1e}, {r['baseline_tensile']} tensile, "
              f"{r['baseline_outside_cone']} outside the cone); peak RSS {r['peak_mb']:.0f} MB", flush=True)
    if a.infeasible_mu > 0:
        r = _child("infeasible", a.grains, a.infeasible_mu)
        print(f"2D N={a.grains} mu={r['mu']:g}: " + (f"infeasible, {r['named']} grains named in "
              if r["named"] else "feasible, solved in ") + f"{r['seconds']:.1f} s", flush=True)
    r = _child("lp", a.lp_grains, a.mu)
    print(f"2D N={a.lp_grains}: conic {r['conic']:.2f} s, lp (HiGHS) {r['lp']:.2f} s, ratio "
          f"{r['lp'] / r['conic']:.1f}; residuals {r['conic_residual']:.1e} / {r['lp_residual']:.1e}; "
          f"Σfn {r['conic_sum_fn']:.6g} / {r['lp_sum_fn']:.6g}; ‖f‖ {r['conic_norm']:.6g} / {r['lp_norm']:.6g}")
    r = _child("ensemble", a.ensemble_grains, a.mu)
    print(f"ensemble 2D N={r['grains']} dim={r['dim']} ({r['walk']}): {r['samples_per_second']:.1f} samples/s "
          f"(thin {r['thin']} = pilot tau {r['tau_pilot']:.1f} steps, {r['steps_per_second']:.0f} "
          f"steps/s, burn-in {r['burn_in']} per chain), tau_max {r['tau_max']:.1f} samples, ESS/sample "
          f"min {r['ess_min'] / r['samples']:.2f} / median {r['ess_median'] / r['samples']:.2f}, R-hat max "
          f"{r['rhat_max']:.3f}; residual {r['residual']:.1e}, violation {r['violation']:.1e} "
          "(against hit-and-run: benchmarks/force_ensemble.py)")


if __name__ == "__main__":
    main()
