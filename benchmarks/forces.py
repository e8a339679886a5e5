"""Vector force balance: gn.forces.solve against one sparse direct solve of the same equations.

    python benchmarks/forces.py [--grains 10000] [--grains3 N] [--mu 1.0] [--mu3 MU]
                                [--dem 1] [--dem-mu 0.5] [--big-grains 100000] [--big-limit-gb 8]
                                [--infeasible-mu 0.5] [--lp-grains 1000] [--ensemble-grains 60]

For a 2D and a 3D sequential deposition of ``--grains`` (3D: ``--grains3``)
grains (periodic box, floor), and for a 2D and a 3D frictional LAMMPS frame
(``--dem``; benchmarks/dem_frames.py makes 10⁴-grain ones with ``lmp`` and
caches them in ~/.cache/granet-bench; without them, the committed 2100-grain
references of tests/data/lammps), each in its own process (so that each peak
RSS is its own):

- ``solve``: :func:`granet.forces.solve` with friction ``--mu`` (the DEM
  frames: ``--dem-mu``, the DEM's own, their wall rows as walls, in 3D the
  two-contact grains torque-free; the least-norm network: in 2D Clarabel made
  exact by semismooth Newton on its dual, in 3D that Newton iteration alone from
  a cold start, each step by conjugate gradients; balance checked to 1e-9);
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

``--big-grains``: a 3D deposition of that many grains solved at all, its
time and peak RSS, under an address-space limit (``--big-limit-gb``).

Then the LP alternative (``--lp-grains 0``, ``--ensemble-grains 0`` skip it and the ensemble) (``method="lp"``, HiGHS via scipy, 2D, on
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
sys.path.insert(1, str(Path(__file__).resolve().parent))   # dem_frames


def _peak_mb():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _warm(dim):
    """Warm imports and compiled code on a small deposition that solves (a failing one leaves the
    kernels after the solve to compile inside the timed run)."""
    import granet as gn

    for seed in range(2, 40):
        try:
            gn.forces.solve(*gn.generate.deposition(30, dim=dim, seed=seed), mu=5.0)
            return
        except gn.forces.ForceBalanceError:
            pass


def case(dim, grains, mu):
    import granet as gn
    from granet.forces._solve import ForceBalanceError, system

    pk, K = gn.generate.deposition(grains, dim=dim, seed=1, radii=(0.8, 1.2))
    _warm(dim)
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
    out.update(_baseline(system(pk, K, mu), mu))
    out["peak_mb"] = _peak_mb()
    return out


def _baseline(S, mu):
    """One spsolve of the balance equations of System S: the least-norm x = Aᵀ (A Aᵀ)⁻¹ b."""
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla

    out = {}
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
    return out


def _dem_frame(dim):
    """(packing, contacts table, source) of the frictional LAMMPS frame: benchmarks/dem_frames.py's
    10⁴-grain one when cached, else the committed 2100-grain reference of tests/data/lammps."""
    import granet as gn
    from dem_frames import folder, ready

    name = f"{dim}d"
    here = folder(name) if ready(name) else Path(__file__).resolve().parents[1] / "tests" / "data" / "lammps" / f"friction{name}"
    log = here / "log.lammps"
    grains = gn.io.read_grains(here / "grains.dump.gz", log=log)
    table = gn.io.read_contacts(here / "contacts.dump.gz", log=log)
    pk, _, _ = gn.io.from_tables(grains, table)
    return pk, table, str(here)


def dem_case(dim, mu):
    """gn.forces.solve on a frictional LAMMPS frame at the DEM's own mu, against one spsolve.

    In 3D the grains held by exactly two contacts are torque-free (``torque_free``): such a
    grain balances only if both forces lie along the chord of its contacts, a measure-zero
    geometry a DEM meets only to its residual (tests/forces/test_dem_friction.py). Grains
    without any contact (rattlers, or still falling in a frame not fully static) are left out
    (``rattlers="ignore"``); their count is printed.
    """
    import granet as gn
    from granet.forces._solve import ForceBalanceError, system

    pk, table, source = _dem_frame(dim)
    _warm(dim)
    free = None
    if dim == 3:
        wall = (table["j"].to_numpy() == -1) | (table["wall"].to_numpy(str) != "")
        ends = np.concatenate([pk.index(table["i"].to_numpy()), pk.index(table["j"].to_numpy()[~wall])])
        free = np.asarray(pk.ids)[np.bincount(ends, minlength=pk.n) == 2]
    out = {"dim": dim, "grains": int(pk.n), "source": source, "mu": mu,
           "torque_free": 0 if free is None else int(free.size), "tries": []}
    while True:
        t, c = time.perf_counter(), time.process_time()
        try:
            F = gn.forces.solve(pk, table, mu=mu, torque_free=free, rattlers="ignore")
        except ForceBalanceError as err:   # the DEM left grains unbalanced: report, free their torques
            named = np.asarray(err.table["id"])
            out["tries"].append({"infeasible_grains": int(named.size), "seconds": time.perf_counter() - t})
            free = named if free is None else np.union1d(free, named)
            if len(out["tries"]) > 2:
                raise
            continue
        out["solve"] = time.perf_counter() - t
        out["solve_cpu"] = time.process_time() - c
        break
    out["torque_free"] = 0 if free is None else int(np.size(free))
    out["rattlers"] = len(F.attrs["rattlers"])
    out["residual"] = F.attrs["residual"]
    out["unknowns"] = F.attrs["n_unknowns"]
    out["contacts"] = int(len(F))
    out.update(_baseline(system(pk, table, mu, rattlers="ignore", torque_free=free), mu))
    out["peak_mb"] = _peak_mb()
    return out


def big_case(grains, mu, limit_gb):
    """A 3D deposition of ``grains`` solved at all: time and peak RSS, under an address-space
    limit of ``limit_gb`` (a MemoryError is reported, not the machine swapped out)."""
    import granet as gn

    resource.setrlimit(resource.RLIMIT_AS, (int(limit_gb * 2**30), resource.RLIM_INFINITY))
    out = {"grains": grains, "mu": mu, "limit_gb": limit_gb}
    t, c = time.perf_counter(), time.process_time()
    pk, K = gn.generate.deposition(grains, dim=3, seed=1, radii=(0.8, 1.2))
    out["generate"] = time.perf_counter() - t
    t, c = time.perf_counter(), time.process_time()
    try:
        F = gn.forces.solve(pk, K, mu=mu)
        out.update(solved=True, residual=F.attrs["residual"], unknowns=F.attrs["n_unknowns"])
    except MemoryError:
        out.update(solved=False, why=f"MemoryError (limit {limit_gb} GB)")
    except Exception as err:   # e.g. infeasible at this mu: reported as is
        out.update(solved=False, why=f"{type(err).__name__}: {str(err)[:200]}")
    out["solve"] = time.perf_counter() - t
    out["solve_cpu"] = time.process_time() - c
    out["peak_mb"] = _peak_mb()
    return out


def _ratio_line(label, r):
    return (f"{label} contacts={r['contacts']} unknowns={r['unknowns']} mu={r['mu']:g}: "
            f"solve {r['solve']:.2f} s, one spsolve {r['baseline']:.2f} s, "
            f"ratio {r['solve'] / r['baseline']:.1f} (CPU time, all threads: {r['solve_cpu']:.2f} s / "
            f"{r['baseline_cpu']:.2f} s, ratio {r['solve_cpu'] / r['baseline_cpu']:.1f}); "
            f"residual {r['residual']:.1e} "
            f"(baseline {r['baseline_residual']:.1e}, {r['baseline_tensile']} tensile, "
            f"{r['baseline_outside_cone']} outside the cone); peak RSS {r['peak_mb']:.0f} MB; "
            f"load average {os.getloadavg()[0]:.1f}")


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
    p.add_argument("--grains3", type=int, default=None, help="grains of the 3D deposition (default --grains)")
    p.add_argument("--mu", type=float, default=1.0)
    p.add_argument("--infeasible-mu", type=float, default=0.5,
                   help="friction at which the 2D deposition's infeasibility report is timed (0: skip)")
    p.add_argument("--mu3", type=float, default=None, help="friction of the 3D case (default --mu)")
    p.add_argument("--lp-grains", type=int, default=1000)
    p.add_argument("--ensemble-grains", type=int, default=60)
    p.add_argument("--dem", type=int, default=1, help="solve the frictional LAMMPS frames (0: skip)")
    p.add_argument("--dem-mu", type=float, default=0.5, help="friction of the DEM frames (their own)")
    p.add_argument("--big-grains", type=int, default=0,
                   help="also a 3D deposition of this many grains (e.g. 100000), time and peak RSS")
    p.add_argument("--big-limit-gb", type=float, default=8.0, help="address-space limit of the big case")
    p.add_argument("--child", nargs="+", default=None, help=argparse.SUPPRESS)
    a = p.parse_args()
    if a.child:
        kind, *rest = a.child
        fn = {"case": lambda d, n, mu: case(int(d), int(n), float(mu)),
              "lp": lambda n, mu: lp_case(int(n), float(mu)),
              "ensemble": lambda n, mu: ensemble_case(int(n), float(mu)),
              "infeasible": lambda n, mu: infeasible_case(int(n), float(mu)),
              "dem": lambda d, mu: dem_case(int(d), float(mu)),
              "big": lambda n, mu, gb: big_case(int(n), float(mu), float(gb))}[kind]
        print(json.dumps(fn(*rest)))
        return
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores", flush=True)
    for dim in (2, 3):
        n = a.grains if dim == 2 or a.grains3 is None else a.grains3
        r = _child("case", dim, n, a.mu if dim == 2 or a.mu3 is None else a.mu3)
        for t in r["tries"]:
            print(f"{dim}D N={n}: mu={t['mu']:g} infeasible ({t['infeasible_grains']} grains "
                  f"named) in {t['seconds']:.1f} s")
        print(_ratio_line(f"{dim}D N={n}", r), flush=True)
    for dim in (2, 3) if a.dem else ():
        r = _child("dem", dim, a.dem_mu)
        for t in r["tries"]:
            print(f"{dim}D DEM frame: {t['infeasible_grains']} grain(s) named unbalanced in {t['seconds']:.1f} s; "
                  "their torques freed", flush=True)
        print(f"({r['source']}, {r['torque_free']} torque-free grains, {r['rattlers']} rattlers)", flush=True)
        print(_ratio_line(f"{dim}D DEM frame N={r['grains']}", r), flush=True)
    if a.big_grains:
        r = _child("big", a.big_grains, a.mu if a.mu3 is None else a.mu3, a.big_limit_gb)
        print(f"3D N={r['grains']} mu={r['mu']:g}: generated in {r['generate']:.0f} s; " +
              (f"solved in {r['solve']:.0f} s (CPU {r['solve_cpu']:.0f} s), residual {r['residual']:.1e}, "
               f"{r['unknowns']} unknowns" if r["solved"] else f"NOT solved after {r['solve']:.0f} s: {r['why']}")
              + f"; peak RSS {r['peak_mb'] / 1024:.2f} GB", flush=True)
    if a.infeasible_mu > 0:
        r = _child("infeasible", a.grains, a.infeasible_mu)
        print(f"2D N={a.grains} mu={r['mu']:g}: " + (f"infeasible, {r['named']} grains named in "
              if r["named"] else "feasible, solved in ") + f"{r['seconds']:.1f} s", flush=True)
    if a.lp_grains:
        r = _child("lp", a.lp_grains, a.mu)
        print(f"2D N={a.lp_grains}: conic {r['conic']:.2f} s, lp (HiGHS) {r['lp']:.2f} s, ratio "
              f"{r['lp'] / r['conic']:.1f}; residuals {r['conic_residual']:.1e} / {r['lp_residual']:.1e}; "
              f"Σfn {r['conic_sum_fn']:.6g} / {r['lp_sum_fn']:.6g}; ‖f‖ {r['conic_norm']:.6g} / {r['lp_norm']:.6g}")
    if a.ensemble_grains:
        r = _child("ensemble", a.ensemble_grains, a.mu)
        print(f"ensemble 2D N={r['grains']} dim={r['dim']} ({r['walk']}): {r['samples_per_second']:.1f} samples/s "
              f"(thin {r['thin']} = pilot tau {r['tau_pilot']:.1f} steps, {r['steps_per_second']:.0f} "
              f"steps/s, burn-in {r['burn_in']} per chain), tau_max {r['tau_max']:.1f} samples, ESS/sample "
              f"min {r['ess_min'] / r['samples']:.2f} / median {r['ess_median'] / r['samples']:.2f}, R-hat max "
              f"{r['rhat_max']:.3f}; residual {r['residual']:.1e}, violation {r['violation']:.1e} "
              "(against hit-and-run: benchmarks/force_ensemble.py)")


if __name__ == "__main__":
    main()
