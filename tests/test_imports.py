"""granet's import rules (tools/imports.py): no import circle, no stage importing a later one.

The check on granet itself runs ``python -m tools.imports`` as anyone would; the rules are
tested on small packages written here, each with the answer known by construction.
"""

import ast
import importlib.util
import subprocess
import sys
import textwrap
import warnings
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("_imports_tool", REPO / "tools" / "imports.py")
imports = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(imports)


def test_granet_keeps_the_import_rules():
    """Exit status 0: no circle and no backward import except the known circles, each of which
    still exists (a fixed one must leave KNOWN_CIRCLES, see tools/imports.py)."""
    out = subprocess.run([sys.executable, "-m", "tools.imports"], cwd=REPO, capture_output=True,
                         text=True)
    assert out.returncode == 0, out.stdout + out.stderr
    assert out.stdout.startswith("imports ok")


def test_every_granet_module_has_a_stage():
    modules, _ = imports.scan(REPO / "granet")
    assert {m for m in modules if imports.stage_of(m) is None} == set()
    names = [name for name, _ in imports.STAGES]
    assert len(set(names)) == len(names)
    core = ["packing", "network", "transmissions", "weights", "layering"]
    assert [n for n in names if n in core] == core  # the README's pipeline order
    for later in ("io", "datasets", "plot", "report", "cli", "ensembles", "analysis", "generate"):
        assert names.index(later) > names.index("layering")


def test_the_layering_solver_is_no_weights_import():
    """propagate(method="layers") stays available while weights imports nothing of layering."""
    _, edges = imports.scan(REPO / "granet")
    assert not [e for e in edges if e.source.startswith("granet.weights")
                and e.target.startswith("granet.layering")]
    code = ("import granet as gn\n"
            "T = gn.Transmission.from_arrays(3, [0, 0, 1], [1, 2, 2], [0.5, 0.5, 1.0])\n"
            "print(gn.propagate(T, method='layers').weights.tolist())")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         cwd=REPO)
    assert out.stdout.strip() == "[1.0, 1.5, 3.0]"



#: the io modules anything outside granet/io (and tests/io) may import: the package and its private
#: helpers' one place (issue 30 §2), never a format subpackage or module
IO_ENTRIES = {"granet.io", "granet.io._api"}


def _io_imports(path, module=None, is_package=False):
    """The granet.io modules an import statement of ``path`` names (``from granet.io import
    lammps`` names ``granet.io.lammps``; ``from ..io import read_grains`` names ``granet.io``)."""
    with warnings.catch_warnings():  # a file's invalid escape sequence is not this test's business
        warnings.simplefilter("ignore", DeprecationWarning)
        tree = ast.parse(path.read_text(encoding="utf-8"))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            yield from ((node.lineno, a.name) for a in node.names if a.name.startswith("granet.io"))
        elif isinstance(node, ast.ImportFrom):
            if node.level and module is None:
                continue  # a test's relative import: not granet's
            base = imports._absolute(module, is_package, node) if node.level else node.module or ""
            if base == "granet.io":
                subs = [f"granet.io.{a.name}" for a in node.names
                        if (REPO / "granet" / "io" / a.name).is_dir()
                        or (REPO / "granet" / "io" / f"{a.name}.py").is_file()]
                yield from ((node.lineno, s) for s in subs or [base])
            elif base.startswith("granet.io."):
                yield node.lineno, base


def test_outside_io_only_granet_io_and_its_api_are_imported():
    """granet's other subpackages, the tools, the benchmarks and the tests of other stages take io's
    names from granet.io or granet.io._api, so io's modules can move without touching them."""
    top = REPO / "granet"
    files = [(f, imports.module_name(f, top), f.name == "__init__.py") for f in sorted(top.rglob("*.py"))
             if (top / "io") not in f.parents]
    files += [(f, None, False) for d in ("tests", "tools", "benchmarks") for f in sorted((REPO / d).rglob("*.py"))
              if (REPO / "tests" / "io") not in f.parents]
    bad = [f"{f.relative_to(REPO)}:{line}: {target}" for f, mod, pkg in files
           for line, target in _io_imports(f, mod, pkg) if target not in IO_ENTRIES]
    assert not bad, "import these from granet.io or granet.io._api:\n" + "\n".join(bad)


def test_the_lammps_modules_import_in_one_direction():
    """Each module of granet.io.lammps imports only those before it in this order (its __init__'s
    docstring): the log's meanings and the dump stream know no reader."""
    order = ["_log", "_stream", "_atoms", "_columns", "_walls", "_contacts", "_data", "_gravity", "_write"]
    _, edges = imports.scan(REPO / "granet")
    pkg = "granet.io.lammps."
    inside = {(e.source[len(pkg):], e.target[len(pkg):]) for e in edges
              if e.source.startswith(pkg) and e.target.startswith(pkg)}
    assert {m for pair in inside for m in pair} <= set(order)
    assert [(a, b) for a, b in sorted(inside) if order.index(b) >= order.index(a)] == []
    assert {b for a, b in inside if a == "_contacts"} == {"_log", "_stream", "_columns", "_walls"}


# -- the rules on small packages -------------------------------------------------------------
def write(tmp_path, files):
    top = tmp_path / "pkg"
    for name, text in files.items():
        f = top / name
        f.parent.mkdir(parents=True, exist_ok=True)
        f.write_text(textwrap.dedent(text))
    for d in [top, *[p for p in top.rglob("*") if p.is_dir()]]:
        (d / "__init__.py").touch()
    return top


STAGES = (("a", ("pkg.a",)), ("root", ("pkg",)), ("b", ("pkg.b",)))


def check(top, known=None):
    return imports.check(top, stages=STAGES, known=known or {}, root="pkg")


def test_a_circle_through_a_function_level_import_is_reported(tmp_path):
    top = write(tmp_path, {"a/x.py": "from . import y\n",
                           "a/y.py": "def f():\n    from .x import g\n"})
    problems, allowed = check(top)
    assert allowed == []
    assert len(problems) == 1
    assert problems[0].startswith("import circle between pkg.a.x, pkg.a.y:")
    assert "pkg.a.y -> pkg.a.x (pkg/a/y.py:2)" in problems[0]


def test_a_backward_import_is_reported_at_module_and_function_level(tmp_path):
    top = write(tmp_path, {"a/x.py": "import os\n\ndef f():\n    import pkg.b.z\n",
                           "a/w.py": "from ..b import z\n",
                           "a/v.py": "\n",
                           "b/z.py": "from ..a import v\n"})  # forward: allowed
    problems, _ = check(top)
    assert sorted(p.split(":")[0] + ":" + p.split(":")[1] for p in problems) == [
        "pkg/a/w.py:1", "pkg/a/x.py:4"]
    assert all("stage 'a' imports the later stage 'b'" in p for p in problems)


def test_forward_imports_and_type_checking_imports_pass(tmp_path):
    top = write(tmp_path, {"a/x.py": "import typing\nif typing.TYPE_CHECKING:\n    from ..b import z\n",
                           "b/z.py": "from ..a.x import typing\nfrom .. import a\n"})
    assert check(top) == ([], [])


def test_names_reexported_by_the_root_go_to_their_stage(tmp_path):
    """``from pkg import f`` where pkg/__init__ re-exports a's f is an import of pkg.a.x (stage
    a), not of the root; the root itself sits after a."""
    top = write(tmp_path, {"__init__.py": "from .a.x import f\n",
                           "a/x.py": "def f():\n    pass\n",
                           "a/y.py": "def g():\n    from pkg import f\n",
                           "a/v.py": "import pkg\n",
                           "b/z.py": "from .. import f\nimport pkg\n"})
    problems, _ = check(top)
    assert len(problems) == 1 and problems[0].startswith("pkg/a/v.py:1: pkg.a.v imports pkg:")
    _, edges = imports.scan(top)
    assert {(e.source, e.target) for e in edges if e.source == "pkg.a.y"} == {("pkg.a.y", "pkg.a.x")}


def test_importing_a_submodule_runs_its_parent_package(tmp_path):
    """pkg.a.x imports pkg.a.sub.m, which runs pkg/a/sub/__init__, which imports pkg.a.x: a
    circle, although no module names the other directly."""
    top = write(tmp_path, {"a/x.py": "def f():\n    from .sub.m import g\n",
                           "a/sub/__init__.py": "from ..x import f\n",
                           "a/sub/m.py": "g = 1\n"})
    problems, _ = check(top)
    assert len(problems) == 1 and "pkg.a.sub, pkg.a.x" in problems[0]


def test_a_module_outside_every_stage_is_reported(tmp_path):
    top = write(tmp_path, {"c/x.py": "\n"})
    problems, _ = check(top)
    assert problems == ["pkg.c is in no stage: add it to STAGES in tools/imports.py",
                        "pkg.c.x is in no stage: add it to STAGES in tools/imports.py"]


def test_known_circles_are_allowed_until_they_are_gone(tmp_path):
    files = {"a/x.py": "from . import y\n", "a/y.py": "from . import x\n"}
    known = {frozenset({"pkg.a.x", "pkg.a.y", "pkg.a.w"}): "the x/y circle (being removed)"}
    problems, allowed = check(write(tmp_path, files), known)
    assert problems == [] and len(allowed) == 1
    assert allowed[0].startswith("known, the x/y circle (being removed): import circle")
    (tmp_path / "pkg" / "a" / "y.py").write_text("\n")
    problems, allowed = check(tmp_path / "pkg", known)
    assert allowed == [] and problems == [
        "the known circle between pkg.a.w, pkg.a.x, pkg.a.y is gone: delete its entry from "
        "KNOWN_CIRCLES in tools/imports.py"]


@pytest.mark.parametrize("n", [2, 3, 7])
def test_circles_are_the_strongly_connected_sets(n):
    """A ring of n modules plus a tail: one circle, the ring, whatever the names' order."""
    ring = [f"m{k}" for k in range(n)]
    edges = [imports.Edge(a, b, "f", 1) for a, b in zip(ring, ring[1:] + ring[:1])]
    edges += [imports.Edge("m0", "tail", "f", 1), imports.Edge("tail", "end", "f", 1)]
    assert imports.circles(set(ring) | {"tail", "end"}, edges) == [sorted(ring)]
