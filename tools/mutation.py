#!/usr/bin/env python3
"""Mutation testing of granet's core pipeline with mutmut 3 (slow: not run in CI).

Each *group* below names the core modules to mutate and the tests that must
kill their mutants. For every group the script writes a temporary
``setup.cfg`` with a ``[mutmut]`` section (its own ``mutants_dir`` under
``build/mutation/``, so results are cached per group), runs ``mutmut run``,
and prints the surviving mutants (minus the accepted equivalent ones listed in
``EQUIVALENT``, each with its reason) and the surviving fraction.

Usage::

    pip install -e ".[mutation]"             # mutmut 3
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
* mutmut caches which tests call which function. A function added to a module
  (or renamed) is not seen by unchanged tests until the stats are collected
  again: after such a change run the group with ``--clean``, or its mutants
  survive for want of the tests that would kill them.
* Under mutmut every function of the mutated modules is wrapped in a
  trampoline, which adds stack frames: the stack level of a warning (the line
  it names) can only be checked in the plain test run.
* Each output line per module gives total, killed, timeouts and survived
  (equivalent ones included); the surviving fraction is the non-equivalent
  survivors over the total.
* After adding tests, ``--survivors`` runs only the cached survivors, timeouts
  and unchecked mutants again (a new test cannot un-kill a mutant), and every
  mutant of a function edited since the cached run (mutmut numbers its new
  mutants afresh, so the old verdicts do not apply).
* ``--survivors --only GLOB`` (repeatable) restricts that run to the mutants whose names match,
  e.g. ``'granet.network._setvoronoi_faces.*'``: the modules of a group stopped for time can be
  finished one at a time (the others keep their verdicts, "not checked" included).
  ``--only GLOB`` alone runs only the matching mutants (a first run of some functions of a
  group; the others are "not checked").
* A timeout (the mutant hangs, e.g. a pointer-doubling loop that never ends) is
  counted as detected, apart from the kills.

What the runs measured (before/after tables per group) is in ``tools/mutation.md``;
the accepted equivalent mutants, each with its reason, in ``tools/mutation_equivalents.toml``.
"""

import argparse
import ast
import difflib
import fnmatch
import json
import os
import re
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: group -> (modules to mutate, tests that cover them)
# the weights tests without the DEM references (data files; their cycles are also planted
# in test_cycles) and without the 30 s gravity-frame packings: every weights mutant is killed
# by these in seconds
WEIGHTS_TESTS = ["tests/weights/test_propagate.py", "tests/weights/test_propagation_result.py",
                 "tests/weights/test_conservation_check.py", "tests/weights/test_cycles.py",
                 "tests/weights/test_propagate_values.py", "tests/weights/test_plan.py"]
# the navigation-map tests without the 60 s periodic set-Voronoi copies and the 16 s threaded
# certification; navmap also without the 2-9 s 3D set-Voronoi and compiled-kernel cases (their
# 2D or smaller twins stay): a survivor reruns every test that covers it
NAV_TESTS = ["tests/network/test_navigation.py", "tests/network/test_nav_bw.py",
             "tests/network/test_nav_periodic.py", "tests/network/test_setvoronoi_slabs.py",
             "tests/network/test_nav_helpers.py", "tests/network/test_nav_surface.py",
             "tests/network/test_navigation_options.py", "tests/network/test_nav_boundary.py",
             "tests/network/test_setvoronoi_values.py",
             "--deselect", "tests/network/test_nav_periodic.py::test_one_periodic_axis_in_3d_equals_copies_along_it[set]",
             "--deselect", "tests/network/test_setvoronoi_slabs.py::test_certification_in_chunks_on_threads_changes_nothing"]
NAVMAP_TESTS = NAV_TESTS + [
    a for t in (
        "test_navigation.py::test_set_voronoi_matches_brute_force_grid[3-125-0.09]",
        "test_navigation.py::test_converged_in_resolution[3-250-resolutions1]",
        "test_nav_bw.py::test_delaunay_equals_qhull[0]",
        "test_setvoronoi_slabs.py::test_slabs_give_the_cross_simplices_of_one_triangulation[3-1500]",
        "test_setvoronoi_slabs.py::test_navigation_map_does_not_depend_on_the_slabs[3-1200]")
    for a in ("--deselect", f"tests/network/{t}")]
GROUPS = {
    "loads": (["granet/weights/_loads.py"],
              ["tests/weights/test_loads_values.py", "tests/weights/test_loads_tilted.py",
               "tests/weights/test_propagate.py::test_loads",
               "tests/packing/test_gravity_frame.py::test_point_load_takes_the_first_grain_along_a_tilted_ray"]),
    "propagate": (["granet/weights/_propagate.py"], WEIGHTS_TESTS),
    "plan": (["granet/weights/_plan.py"], WEIGHTS_TESTS),
    "result": (["granet/weights/_result.py"],
               ["tests/weights/test_propagation_result.py", "tests/weights/test_propagate.py",
                "tests/weights/test_propagate_values.py"]),
    "layering": (["granet/layering/_layers.py"], ["tests/layering"]),
    # propagate(method="layers") (moved from weights/_propagate.py: x__by_layers before)
    "layer_solve": (["granet/layering/_solve.py"], [*WEIGHTS_TESTS, "tests/layering"]),
    "transmissions": (["granet/transmissions/*"], ["tests/transmissions", "tests/weights"]),
    # orienting, the rules, the topological order and the CSR's Python callers (not _transmission.py)
    "build": (["granet/transmissions/_build.py", "granet/transmissions/_rules.py",
               "granet/transmissions/_order.py", "granet/transmissions/_csr.py"],
              ["tests/transmissions", *WEIGHTS_TESTS]),
    # Transmission itself; without the 3D deposition (26 s) and the planted cycles (14 s), whose
    # kills the small exact cases make too, and the seeded random rule (a _rules test)
    "transmission": (["granet/transmissions/_transmission.py"],
                     ["tests/transmissions", "tests/weights/test_propagate.py",
                      "tests/weights/test_propagation_result.py", "tests/weights/test_conservation_check.py",
                      "tests/weights/test_cycles.py", "tests/weights/test_propagate_values.py",
                      "tests/weights/test_plan.py",
                      "--deselect", "tests/transmissions/test_transmission.py::"
                      "test_supports_orientation_on_3d_deposition_conserves_and_has_D_supports",
                      "--deselect", "tests/transmissions/test_transmission.py::test_random_rule_is_seeded_dirichlet",
                      "--deselect", "tests/weights/test_cycles.py::test_planted_cycles_solve_to_the_sparse_direct_solution"]),
    # (the slowest tests of these files add no kill the synthetic tables do not make: deselected)
    "tables": (["granet/io/tables/_normal.py"],
               ["tests/io/test_tables.py", "tests/io/test_tables_vectors.py", "tests/io/test_csv.py", "tests/io/test_write_alignment.py",
                "tests/io/test_pegs.py", "tests/io/test_pegs_tangential.py", "tests/io/test_tables_helpers.py",
                "tests/io/test_from_tables_options.py", "tests/io/test_tables_locations.py",
                "--deselect", "tests/io/test_tables.py::test_measured_fractions_follow_vertical_force_components",
                "--deselect", "tests/io/test_csv.py::test_any_float_survives_a_round_trip",
                "--deselect", "tests/io/test_write_alignment.py::test_graphml_keeps_each_edge_with_its_attributes"]),
    "network": (["granet/network/*"], ["tests/network"]),
    # the navigation map and its point tessellations
    "navmap": (["granet/network/_navigation.py", "granet/network/_nav_*.py"], NAVMAP_TESTS),
    # navmap one module at a time (the same tests), for runs that cannot do all of it at once
    **{"navmap_" + m.removeprefix("_nav_").removeprefix("_"): ([f"granet/network/{m}.py"], NAVMAP_TESTS)
       for m in ("_navigation", "_nav_bw", "_nav_images", "_nav_points", "_nav_slabs", "_nav_surface",
                 "_nav_tess", "_nav_verify")},
    # the set Voronoi tessellation (surface samples, certification, slabs)
    "setvoronoi": (["granet/network/_setvoronoi*.py"], NAV_TESTS),
    # the graph types and the geometric contacts alone (the navigation map is most of "network")
    "graph": (["granet/network/_graph.py", "granet/network/_contacts.py"],
              ["tests/network/test_contacts.py", "tests/network/test_contacts_values.py", "tests/network/test_graph.py",
               "tests/transmissions/test_transmission.py"]),
    "chains": (["granet/analysis/_chains.py"],
               ["tests/analysis/test_chains_focalisation.py", "tests/analysis/test_chains_values.py"]),
}

#: Accepted survivors (equivalent mutants), kept as data: tools/mutation_equivalents.toml (its
#: header says how an entry matches a survivor). Each is (function, line regex, reason[, was regex]).
EQUIVALENTS_FILE = Path(__file__).with_name("mutation_equivalents.toml")


def load_equivalents(path=EQUIVALENTS_FILE):
    """The accepted equivalent mutants of ``path``: a list of (function, pattern, reason[, was])."""
    data = tomllib.loads(Path(path).read_text(encoding="utf-8"))
    reasons = data.get("reasons", {})
    out = []
    for k, e in enumerate(data.get("equivalent", [])):
        why = e["reason"]
        if why.startswith("@"):
            if why[1:] not in reasons:
                raise SystemExit(f"{path}: entry {k + 1} ({e['function']}) names an unknown reason {why!r}")
            why = reasons[why[1:]]
        row = (e["function"], re.compile(e["line"]), why)
        out.append(row + ((re.compile(e["was"]),) if "was" in e else ()))
    return out


EQUIVALENT = load_equivalents()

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
             "timeout_multiplier = 3.0", "timeout_constant = 3.0", ""]
    cfg.write_text("\n".join(lines))
    return cfg


STATUS = re.compile(r"^\s*([\w.]+__mutmut_\d+):\s*(.+?)\s*$")


def mutated_lines(mutants_dir, keys):
    """{mutant name: the lines it changes, as '- old' / '+ new'} from mutmut's mutated sources."""
    out = {}
    by_module = {}
    for k in keys:
        mod, _, fn = k.rpartition(".")
        by_module.setdefault(mod, []).append((k, fn))
    for mod, items in by_module.items():
        path = mutants_dir / (mod.replace(".", "/") + ".py")
        if not path.exists():
            continue
        src = path.read_text()
        lines = src.splitlines()
        funcs = {n.name: lines[n.lineno - 1:n.end_lineno] for n in ast.walk(ast.parse(src))
                 if isinstance(n, ast.FunctionDef)}
        for k, fn in items:
            base = fn.rsplit("__mutmut_", 1)[0]
            orig, mut = funcs.get(base + "__mutmut_orig"), funcs.get(fn)
            if orig is None or mut is None:
                continue
            # the def line differs by the function's name; compare it without (defaults mutate)
            orig = [orig[0].replace(base + "__mutmut_orig", base)] + orig[1:]
            mut = [mut[0].replace(fn, base)] + mut[1:]
            diff = difflib.unified_diff(orig, mut, lineterm="", n=0)
            out[k] = [f"{d[0]} {d[1:].strip()}" for d in diff
                      if d[:1] in "+-" and not d.startswith(("+++", "---"))]
    return out


def equivalent(key, changed):
    """The reason a survivor is accepted, or None."""
    fn = _function(key)
    new = [c[2:] for c in changed if c.startswith("+ ")]
    removed = [c[2:] for c in changed if c.startswith("- ")]
    if not new:
        return None
    for func, pattern, why, *was in EQUIVALENT:
        if func in ("*", fn) and all(pattern.search(line) for line in new) and \
                all(was[0].search(line) for line in removed[:1] if was):
            return why
    return None


def _function(key):
    """The mutated function of a mutant name (``x_f`` of ``pkg.mod.x_f__mutmut_3``)."""
    return key.rpartition(".")[2].rsplit("__mutmut_", 1)[0]


def _exit_codes(mutants_dir):
    """{meta file: {mutant: exit code}} of a group's cached results."""
    return {m: json.loads(m.read_text())["exit_code_by_key"] for m in mutants_dir.rglob("*.meta")}


#: mutmut exit codes of the mutants that --survivors runs again: survived, no tests, timeouts and
#: not yet checked (an interrupted run)
RETRY = {None, 0, 5, 33, 36, -24, 24, 152, 255}
#: exit codes of a test process killed by SIGABRT (-6 as a signal, 134 through a shell)
CRASH = {-6, 134}


def _mutmut_env(mdir):
    """The environment of a mutmut run: numba kernels compiled with bounds checks.

    A mutant that allocates a kernel's array too small (e.g. the bucket records of
    ``sender_csr``) makes the compiled kernel write past its end, silently: without bounds
    checks the tests can pass on corrupted memory. With ``NUMBA_BOUNDSCHECK=1`` such a
    write raises. The kernels of this run are cached apart (``NUMBA_CACHE_DIR``) so that
    code compiled without the checks is never loaded.
    """
    return dict(os.environ, NUMBA_BOUNDSCHECK="1", NUMBA_CACHE_DIR=str(mdir / "numba-cache"))


def run_group(group, children, show, survivors_only=False, only=()):
    modules, tests = GROUPS[group]
    mdir = ROOT / "build" / "mutation" / group
    old, names = {}, []
    if survivors_only:
        # a new test cannot un-kill a mutant: run only the previous survivors (with the current
        # tests), keep every other verdict. mutmut resets all verdicts when the test selection
        # changes, so the old ones are put back afterwards.
        old = _exit_codes(mdir)
        old_hashes = {m: json.loads(m.read_text())["hash_by_function_name"] for m in old}
        names = sorted(k for codes in old.values() for k, v in codes.items() if v in RETRY
                       and (not only or any(fnmatch.fnmatchcase(k, p) for p in only)))
        # kept on disk too: an interrupted run must not lose the verdicts mutmut resets
        (mdir / "verdicts-before-survivors.json").write_text(json.dumps({str(m): c for m, c in old.items()}))
    elif only:  # a first run restricted to some functions: mutmut takes the globs as names
        names = list(only)
    cfg = write_config(group, modules, tests)
    try:
        log = ROOT / "build" / "mutation" / f"{group}.log"
        log.parent.mkdir(parents=True, exist_ok=True)
        if not survivors_only or names:
            with open(log, "w") as fh:
                run = subprocess.run([sys.executable, "-m", "mutmut", "run", "--max-children", str(children),
                                      *names], cwd=ROOT, check=False, stdout=fh, stderr=subprocess.STDOUT,
                                     env=_mutmut_env(mdir))
            if run.returncode != 0 and not old:  # e.g. the tests fail without mutants: no result is meaningful
                tail = log.read_text(errors="replace").splitlines()[-15:]
                sys.exit(f"mutmut run failed for group {group} (see {log}):\n" + "\n".join(tail))
        again = []
        for meta, codes in old.items():
            data = json.loads(meta.read_text())
            new = data["exit_code_by_key"]
            # a function edited since the cached run has new mutants under the old names: its
            # verdicts are not put back, its mutants are run again below
            edited = {f for f, h in data["hash_by_function_name"].items() if old_hashes[meta].get(f) != h}
            for k, v in codes.items():
                if k not in names and new.get(k) is None and _function(k) not in edited:
                    new[k] = v
            again += [k for k, v in new.items() if v is None and _function(k) in edited]
            meta.write_text(json.dumps(data, indent=4))
        if again:
            with open(log, "a") as fh:
                subprocess.run([sys.executable, "-m", "mutmut", "run", "--max-children", str(children),
                                *sorted(again)], cwd=ROOT, check=False, stdout=fh, stderr=subprocess.STDOUT,
                               env=_mutmut_env(mdir))
        out = subprocess.run([sys.executable, "-m", "mutmut", "results", "--all", "true"], cwd=ROOT,
                             capture_output=True, text=True, check=False).stdout
        status = {m.group(1): m.group(2) for m in map(STATUS.match, out.splitlines()) if m}
        # mutmut names any exit code it does not know "suspicious": SIGABRT (a test process that
        # aborts, e.g. scipy's nnls given a matrix without columns) fails a test run as surely as a
        # failed assertion, so it counts as detected (listed for review, like the timeouts)
        codes = {k: v for c in _exit_codes(mdir).values() for k, v in c.items()}
        for k, v in status.items():
            if v == "suspicious" and codes.get(k) in CRASH:
                status[k] = "crashed"
        survivors = sorted(k for k, v in status.items() if v in ("survived", "no tests", "suspicious"))
        timeouts = sorted(k for k, v in status.items() if v == "timeout")
        crashed = sorted(k for k, v in status.items() if v == "crashed")
    finally:
        cfg.unlink()
    changed = mutated_lines(mdir, survivors)
    accepted, real = {}, []
    for k in survivors:
        why = equivalent(k, changed.get(k, []))
        if why:
            accepted[k] = why
        else:
            real.append(k)
    diffs = {k: "\n".join(changed.get(k, [])) for k in real} if show else {}
    counts = module_counts(status, accepted)
    total = sum(c["total"] for c in counts.values())
    unchecked = sum(1 for v in status.values() if v == "not checked")
    print(f"\n== {group}: {total} mutants, {len(real)} surviving, {len(accepted)} accepted as equivalent"
          + (f", {unchecked} NOT CHECKED (fractions below count them as survivors)" if unchecked else ""))
    for mod, c in counts.items():
        print(f"  {mod}: {c['total']} mutants, {c['killed']} killed, {c['timeout']} timeouts, "
              f"{c['survived']} survived ({c['equivalent']} equivalent), surviving fraction "
              f"{(c['survived'] - c['equivalent']) / max(c['total'], 1):.1%}")
    for k in real:
        print(f"  SURVIVED {k} ({status[k]})")
        if k in diffs:
            print("    " + diffs[k].strip().replace("\n", "\n    "))
    for k in timeouts:
        print(f"  timeout {k} (counted as killed; re-run it alone if the machine was busy)")
    for k in crashed:
        print(f"  crashed {k} (the test process aborted: counted as killed)")
    for k, why in accepted.items():
        print(f"  equivalent {k}: {why}")
    return total, len(real), len(accepted), unchecked


def module_counts(status, accepted):
    """{module: counts of its mutants by outcome}; "survived" includes the equivalent ones,
    "timeout" counts as killed (the mutant hangs the tests) but is listed for review."""
    out = {}
    for k, v in status.items():
        if v == "skipped":
            continue
        c = out.setdefault(k.rsplit(".", 1)[0], dict(total=0, killed=0, timeout=0, survived=0, equivalent=0))
        c["total"] += 1
        if v in ("killed", "caught by type check", "segfault", "crashed"):
            c["killed"] += 1
        elif v == "timeout":
            c["timeout"] += 1
        else:
            c["survived"] += 1
            c["equivalent"] += k in accepted
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("groups", nargs="*", help=f"groups to run (default all): {', '.join(GROUPS)}")
    ap.add_argument("--children", type=int, default=max(1, (os.cpu_count() or 2) // 2))
    ap.add_argument("--show", action="store_true", help="print each survivor's diff")
    ap.add_argument("--list", action="store_true")
    ap.add_argument("--clean", action="store_true",
                    help="forget the groups' cached results first (build/mutation/GROUP)")
    ap.add_argument("--survivors", action="store_true",
                    help="run again only the cached survivors, timeouts and unchecked mutants (after adding tests)")
    ap.add_argument("--only", action="append", default=[], metavar="GLOB",
                    help="only the mutants whose names match (repeatable), e.g. "
                         "'granet.network._setvoronoi.x_set_edges*'; with --survivors, only those of the "
                         "cached survivors (a module of a group stopped for time)")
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
    groups = a.groups or list(GROUPS)
    unknown = [g for g in groups if g not in GROUPS]
    if unknown:
        sys.exit(f"unknown groups {unknown}; use {', '.join(GROUPS)}")
    if a.clean:  # mutmut keeps which test covers which function; a new function needs fresh stats
        for g in groups:
            shutil.rmtree(ROOT / "build" / "mutation" / g, ignore_errors=True)
    total = real = accepted = unchecked = 0
    for g in groups:
        t, r, e, u = run_group(g, a.children, a.show, a.survivors, tuple(a.only))
        total, real, accepted, unchecked = total + t, real + r, accepted + e, unchecked + u
    if total:
        checked = max(total - unchecked, 1)
        print(f"\nall groups: {total} mutants, {real} surviving ({real / checked:.1%} of the checked), "
              f"{accepted} accepted equivalent ({accepted / checked:.1%})"
              + (f", {unchecked} NOT CHECKED" if unchecked else ""))
    return 1 if real else 0


if __name__ == "__main__":
    sys.exit(main())
