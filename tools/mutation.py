#!/usr/bin/env python3
"""Mutation testing of granet's core pipeline with mutmut 3 (slow: not run in CI).

Each *group* below names the core modules to mutate and the tests that must
kill their mutants. For every group the script writes a temporary
``setup.cfg`` with a ``[mutmut]`` section (its own ``mutants_dir`` under
``build/mutation/``, so results are cached per group), runs ``mutmut run``,
and prints the surviving mutants (minus the accepted equivalent ones listed in
``EQUIVALENT``, each with its reason) and the surviving fraction.

Usage::

    pip install "mutmut>=3.3"
    python tools/mutation.py                  # every group (hours on 2 cores)
    python tools/mutation.py loads layering   # some groups
    python tools/mutation.py loads --show     # also print each survivor's diff
    python tools/mutation.py --list           # the groups

Notes
-----
* mutmut 3 does not mutate decorated functions, so the numba kernels
  (``@nb.njit``) are not mutated; their Python callers are. Tests for the
  kernels are their exact-value tests (e.g. the solvers agree, the layer
  theorem).
* mutmut forks one worker per mutant from a process that has run the tests
  once, so numba compiles each kernel once per run, not once per mutant.
* The tests run without pytest-xdist (mutmut runs them in-process), with the
  ``slow`` and ``realdata`` marks deselected.
* A survivor is a place where a bug would ship: add a test with an input that
  tells the mutant from the original, or, when no input can (an equivalent
  mutant), add it to ``EQUIVALENT`` with the reason.
"""

import argparse
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: group -> (modules to mutate, tests that cover them)
GROUPS = {
    "loads": (["granet/weights/_loads.py"],
              ["tests/weights/test_loads_values.py", "tests/weights/test_propagate.py"]),
    "weights": (["granet/weights/_propagate.py", "granet/weights/_plan.py", "granet/weights/_result.py"],
                ["tests/weights"]),
    "layering": (["granet/layering/*"], ["tests/layering"]),
    "transmissions": (["granet/transmissions/*"], ["tests/transmissions", "tests/weights"]),
    "tables": (["granet/io/_tables.py"],
               ["tests/io/test_tables.py", "tests/io/test_csv.py", "tests/io/test_write_alignment.py",
                "tests/io/test_pegs.py", "tests/io/test_pegs_tangential.py"]),
    "network": (["granet/network/*"], ["tests/network"]),
    "chains": (["granet/analysis/_chains.py"], ["tests/analysis/test_chains_focalisation.py"]),
}

#: Accepted survivors: mutant name -> why no input can tell it from the original.
#: Names are mutmut's (module.x_function__mutmut_N); they change when the
#: function changes, so re-check this list after editing a listed function.
EQUIVALENT = {
    "granet.weights._loads.x_point_load__mutmut_5":
        "np.asarray(position, dtype=None) for dtype=float: positions are numbers, and an int or "
        "bool position promotes to float in the subtraction from the centres",
    "granet.weights._loads.x_point_load__mutmut_7":
        "np.asarray(position) without dtype=float: same as x_point_load__mutmut_5",
    "granet.weights._loads.x_pressure__mutmut_9":
        ".astype(None) for .astype(float): numpy reads dtype None as float64",
    "granet.weights._loads.x_strip_load__mutmut_48":
        ".astype(None) for .astype(float): numpy reads dtype None as float64",
}

#: Mutation kinds not generated. "XX" padding and upper/lower case of a string
#: literal change how an error message looks, not what it names; tests check
#: messages by content (pytest.raises(match=...)), so these mutants only measure
#: whether a test pins the exact spelling. Other string mutations stay.
DISABLED = ["string.wrap", "string.upper", "string.lower"]

PYTEST_ARGS = ["-p", "no:cacheprovider", "-p", "no:randomly", "-m", "not realdata and not slow"]


def write_config(group, modules, tests):
    cfg = ROOT / "setup.cfg"
    if cfg.exists() and "[mutmut]" not in cfg.read_text():
        sys.exit("setup.cfg exists and is not ours: refusing to overwrite it")
    lines = ["[mutmut]",
             "source_paths = granet",
             f"mutants_dir = build/mutation/{group}",
             "also_copy =\n    granet/datasets/data\n    datasets",
             "only_mutate =" + "".join(f"\n    {m}" for m in modules),
             "pytest_add_cli_args =" + "".join(f"\n    {a}" for a in PYTEST_ARGS),
             "pytest_add_cli_args_test_selection =" + "".join(f"\n    {t}" for t in tests),
             "disable_mutation_types =" + "".join(f"\n    {t}" for t in DISABLED),
             "timeout_multiplier = 10.0", "timeout_constant = 10.0", ""]
    cfg.write_text("\n".join(lines))
    return cfg


STATUS = re.compile(r"^\s*([\w.]+__mutmut_\d+):\s*(.+?)\s*$")


def run_group(group, children, show):
    modules, tests = GROUPS[group]
    cfg = write_config(group, modules, tests)
    try:
        subprocess.run([sys.executable, "-m", "mutmut", "run", "--max-children", str(children)],
                       cwd=ROOT, check=False, stdout=subprocess.DEVNULL)
        out = subprocess.run([sys.executable, "-m", "mutmut", "results", "--all", "true"], cwd=ROOT,
                             capture_output=True, text=True, check=False).stdout
        status = {m.group(1): m.group(2) for m in map(STATUS.match, out.splitlines()) if m}
        survivors = sorted(k for k, v in status.items() if v in ("survived", "no tests", "timeout", "suspicious"))
        accepted = [k for k in survivors if k in EQUIVALENT]
        real = [k for k in survivors if k not in EQUIVALENT]
        diffs = {}
        if show:
            for k in real:
                diffs[k] = subprocess.run([sys.executable, "-m", "mutmut", "show", k], cwd=ROOT,
                                          capture_output=True, text=True, check=False).stdout
    finally:
        cfg.unlink()
    total = sum(1 for v in status.values() if v != "skipped")
    print(f"\n== {group}: {total} mutants, {len(real)} surviving, {len(accepted)} accepted as equivalent")
    for k in real:
        print(f"  SURVIVED {k} ({status[k]})")
        if k in diffs:
            print("    " + diffs[k].strip().replace("\n", "\n    "))
    for k in accepted:
        print(f"  equivalent {k}: {EQUIVALENT[k]}")
    return total, len(real), len(accepted)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("groups", nargs="*", help=f"groups to run (default all): {', '.join(GROUPS)}")
    ap.add_argument("--children", type=int, default=max(1, (os.cpu_count() or 2) // 2))
    ap.add_argument("--show", action="store_true", help="print each survivor's diff")
    ap.add_argument("--list", action="store_true")
    ap.add_argument("--clean", action="store_true", help="remove build/mutation first")
    a = ap.parse_args(argv)
    if a.list:
        for g, (mods, tests) in GROUPS.items():
            print(f"{g}: {' '.join(mods)}  <-  {' '.join(tests)}")
        return 0
    if shutil.which("mutmut") is None:
        try:
            import mutmut  # noqa: F401
        except ImportError:
            sys.exit('mutmut is not installed: pip install "mutmut>=3.3"')
    if a.clean:
        shutil.rmtree(ROOT / "build" / "mutation", ignore_errors=True)
    groups = a.groups or list(GROUPS)
    unknown = [g for g in groups if g not in GROUPS]
    if unknown:
        sys.exit(f"unknown groups {unknown}; use {', '.join(GROUPS)}")
    total = real = accepted = 0
    for g in groups:
        t, r, e = run_group(g, a.children, a.show)
        total, real, accepted = total + t, real + r, accepted + e
    if total:
        print(f"\nall groups: {total} mutants, {real} surviving ({real / total:.1%}), "
              f"{accepted} accepted equivalent ({accepted / total:.1%})")
    return 1 if real else 0


if __name__ == "__main__":
    sys.exit(main())
