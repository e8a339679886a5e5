"""Start-up costs: ``import granet`` and the first ``granet analyze`` (numba compilation).

    python benchmarks/startup.py [--repeat 5] [--top 15] [--no-compile-all]

Prints, each measured in fresh processes in the same run:

- ``import granet`` against ``import numpy, scipy.sparse, pandas`` (target <= 1.5x);
- ``granet analyze --out DIR`` (the README's main command) with an empty numba
  cache (a new temporary ``NUMBA_CACHE_DIR``: "cold") against the same command
  once that cache is filled ("warm"), wall and CPU time (target <= 2x);
- the kernels compiled in the cold run and the kernels run as plain Python
  (granet._jit: small calls are interpreted, see its docstring), with the
  elements they were given and their time;
- the same cold run with every kernel compiled on its first call
  (``granet._jit.INTERPRET_SECONDS = 0``, what a large input pays once), and
  the kernels whose compilation dominates it: their own compile time (CPU
  time of this process, so that a shared machine's load does not inflate it;
  the time of the kernels they call, compiled with them, excluded), the
  number of signatures compiled, and the signatures when there are several.

The machine may be shared: every figure is a minimum (and a range) over
``--repeat`` runs, and the ratios compare runs made back to back.
"""

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time

BASE = "import numpy, scipy.sparse, pandas"


def timed(cmd, env=None):
    """(wall, cpu) seconds of a child process (cpu: user + system of the child)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    out = subprocess.run(cmd, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if out.returncode:
        sys.exit(f"{' '.join(cmd)} failed:\n{out.stderr[-3000:]}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu, out.stdout


def child_profile(out_dir, report, mode):
    """Run ``granet analyze`` in this process, recording every numba compilation
    (``mode`` "all": every kernel compiled on its first call)."""
    from numba.core import event

    from granet import _jit

    if mode == "all":
        _jit.INTERPRET_SECONDS = 0.0

    stack, own, count, sigs = [], {}, {}, {}

    class Recorder(event.Listener):
        def on_start(self, ev):
            stack.append([time.process_time(), 0.0])

        def on_end(self, ev):
            t0, inner = stack.pop()
            dt = time.process_time() - t0
            if stack:
                stack[-1][1] += dt
            f = ev.data["dispatcher"].py_func
            name = f"{f.__module__}.{f.__qualname__}"
            own[name] = own.get(name, 0.0) + dt - inner
            count[name] = count.get(name, 0) + 1
            sigs.setdefault(name, []).append(str(ev.data["args"]))

    event.register("numba:compile", Recorder())
    from granet.cli import main

    main(["analyze", "--out", out_dir, "--quiet"])
    plain = {f"{k.py_func.__module__}.{k.py_func.__qualname__}": [k.work, k.spent]
             for k in _jit._kernels if k.work}
    with open(report, "w") as f:
        json.dump({"own": own, "count": count, "sigs": sigs, "plain": plain}, f)


def compile_table(rec, top):
    own, count, sigs = rec["own"], rec["count"], rec["sigs"]
    total = sum(own.values())
    print(f"compiled: {total:.1f} s CPU over {len(own)} functions "
          f"(own time; numba's own overloads included)")
    for name in sorted(own, key=own.get, reverse=True)[:top]:
        extra = f"  {sigs[name]}" if count[name] > 1 and name.startswith("granet") else ""
        print(f"{own[name]:7.2f} s {100 * own[name] / total:5.1f} %  {count[name]}x  {name}{extra}")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--top", type=int, default=15)
    ap.add_argument("--no-compile-all", action="store_true",
                    help="skip the cold run with every kernel compiled")
    ap.add_argument("--child", nargs=3, help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.child:
        child_profile(*a.child)
        return
    py = sys.executable

    print("== import time (fresh interpreter each)")
    runs = {BASE: [], "import granet": []}
    for _ in range(a.repeat):  # interleaved, so that a load spike hits both
        for code in runs:
            runs[code].append(timed([py, "-c", code])[0])
    b, g = runs[BASE], runs["import granet"]
    print(f"{BASE:38s} {min(b):6.3f} s  (range {min(b):.3f}-{max(b):.3f})")
    print(f"{'import granet':38s} {min(g):6.3f} s  (range {min(g):.3f}-{max(g):.3f})")
    print(f"ratio (minima)                          {min(g) / min(b):6.2f}   (target <= 1.5)")

    print("\n== granet analyze --out DIR: empty numba cache (cold) against a filled one (warm)")
    cold, warm = [], []
    with tempfile.TemporaryDirectory() as tmp:
        report = os.path.join(tmp, "compile.json")
        for k in range(max(1, a.repeat // 2)):
            env = dict(os.environ, NUMBA_CACHE_DIR=os.path.join(tmp, f"cache{k}"))
            args = [py, __file__, "--child", os.path.join(tmp, f"out{k}c"),
                    report if k == 0 else os.path.join(tmp, "x.json"), "auto"]
            cold.append(timed(args, env)[:2])
            for j in range(2):
                warm.append(timed([py, "-m", "granet.cli", "analyze", "--quiet", "--out",
                                   os.path.join(tmp, f"out{k}w{j}")], env)[:2])
        with open(report) as f:
            rec = json.load(f)
        if not a.no_compile_all:
            env = dict(os.environ, NUMBA_CACHE_DIR=os.path.join(tmp, "cache-all"))
            report_all = os.path.join(tmp, "compile-all.json")
            every = timed([py, __file__, "--child", os.path.join(tmp, "out-all"), report_all,
                           "all"], env)[:2]
            with open(report_all) as f:
                rec_all = json.load(f)
    cw, cc = min(t[0] for t in cold), min(t[1] for t in cold)
    ww, wc = min(t[0] for t in warm), min(t[1] for t in warm)
    print(f"cold   wall {cw:6.2f} s  cpu {cc:6.2f} s   (runs: {', '.join(f'{w:.1f}' for w, _ in cold)})")
    print(f"warm   wall {ww:6.2f} s  cpu {wc:6.2f} s   (runs: {', '.join(f'{w:.1f}' for w, _ in warm)})")
    print(f"ratio  wall {cw / ww:6.2f}    cpu {cc / wc:6.2f}     (target <= 2)")

    print("\n== the cold run")
    compile_table(rec, a.top)
    plain = rec["plain"]
    print(f"run as plain Python: {sum(t for _, t in plain.values()):.2f} s over {len(plain)} kernels")
    for name in sorted(plain, key=lambda n: -plain[n][1])[: a.top]:
        print(f"{plain[name][1]:7.3f} s  {plain[name][0]:8d} elements  {name}")
    if not a.no_compile_all:
        print(f"\n== the cold run with every kernel compiled on its first call: wall {every[0]:.2f} s"
              f"  cpu {every[1]:.2f} s  ({every[0] / ww:.2f} x / {every[1] / wc:.2f} x the warm run)")
        compile_table(rec_all, a.top)


if __name__ == "__main__":
    main()
