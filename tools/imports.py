"""granet's import rules, checked from the source with :mod:`ast` (nothing is imported).

Usage::

    python -m tools.imports            # from the repository root; exit status 1 on a violation
    python -m tools.imports --all      # also list the known exceptions' edges

Two rules:

1. **No import circle** between granet modules: the graph of imports (one node
   per module, ``granet/io/_csv.py`` is ``granet.io._csv``; a package is its
   ``__init__``) has no directed cycle.
2. **No import from a later pipeline stage into an earlier one**: a module may
   import its own stage and the stages before it in :data:`STAGES`, never one
   after it.

What counts as an import (the same for both rules):

- every ``import`` and ``from … import`` statement anywhere in a module: at
  module level *and* inside functions, methods and ``try`` blocks. A lazy
  import inside a function avoids an import-time failure, not the
  dependency: a stage that lazily imports a later one still needs it.
  Only imports under ``if TYPE_CHECKING:`` are exempt (never executed).
- ``from .x import y`` goes to the module ``x.y`` when there is one, else to
  ``x``; ``from granet import name`` of a name the package root re-exports
  (``from .weights import propagate`` in ``granet/__init__.py``) goes to the
  module it comes from.
- Importing ``a.b.c`` also runs the parent packages ``a.b``: those are edges
  too (except the importer's own parents, which are already running).
- Only imports that Python's import statement sees: ``importlib`` calls (the
  root's lazy ``__getattr__``) are not edges.

Known exceptions are listed in :data:`KNOWN_CIRCLES` (with who removes them);
the check fails when one of them no longer exists, so that its entry is
deleted with the fix.
"""

import argparse
import ast
import sys
from dataclasses import dataclass
from pathlib import Path

ROOT = "granet"

#: The pipeline stages in dependency order, each with the modules (or packages, with all
#: their submodules) it holds. A module may import its own stage and earlier ones only.
#: ``base`` is the private plumbing every stage uses. The package root ``granet`` (its
#: ``__init__``, which imports the core stages packing … layering) comes right after the
#: core; ``forces`` comes after ``io`` (it validates measured contact tables with io's
#: checks) and like every stage after the root is loaded on first use. ``cli`` is the
#: outermost layer (it runs reports and ensembles).
STAGES = (
    ("base", ("granet._errors", "granet._jit", "granet._prefetch", "granet._progress",
              "granet._sorting", "granet._validate")),
    ("packing", ("granet.packing",)),
    ("network", ("granet.network",)),
    ("transmissions", ("granet.transmissions",)),
    ("weights", ("granet.weights",)),
    ("layering", ("granet.layering",)),
    ("root", ("granet",)),
    ("generate", ("granet.generate",)),
    ("io", ("granet.io",)),
    ("datasets", ("granet.datasets",)),
    ("forces", ("granet.forces",)),
    ("rigidity", ("granet.rigidity",)),
    ("analysis", ("granet.analysis",)),
    ("frames", ("granet.frames",)),
    ("plot", ("granet.plot",)),
    ("report", ("granet.report",)),
    ("ensembles", ("granet.ensembles",)),
    ("cli", ("granet.cli", "granet.__main__")),
)

#: Import circles known today, each removed in its owner's branch; keyed by the modules
#: involved. A circle found among a subset of an entry's modules is reported as known;
#: an entry with no circle left inside it is stale and fails the check (delete it).
KNOWN_CIRCLES = {
}


@dataclass(frozen=True)
class Edge:
    """One import: ``source`` imports ``target`` at ``path:line``."""
    source: str
    target: str
    path: str
    line: int

    def where(self):
        return f"{self.path}:{self.line}"


def module_name(path, top):
    """``granet/io/_csv.py`` → ``granet.io._csv``; ``granet/io/__init__.py`` → ``granet.io``."""
    parts = list(path.relative_to(top.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _type_checking(test):
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def _imports(tree):
    """Every import statement of a module except those under ``if TYPE_CHECKING:``."""
    stack = [tree]
    while stack:
        node = stack.pop()
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            yield node
        for field, value in ast.iter_fields(node):
            if isinstance(node, ast.If) and field == "body" and _type_checking(node.test):
                continue
            if isinstance(value, list):
                stack.extend(v for v in value if isinstance(v, ast.AST))
            elif isinstance(value, ast.AST):
                stack.append(value)


def scan(top):
    """The import edges between the modules of the package directory ``top``.

    Returns ``(modules, edges)``: the set of module names and a list of :class:`Edge`.
    """
    top = Path(top)
    files = {module_name(f, top): f for f in sorted(top.rglob("*.py"))}
    modules = set(files)
    packages = {m for m, f in files.items() if f.name == "__init__.py"}
    trees = {m: ast.parse(f.read_text(encoding="utf-8"), filename=str(f)) for m, f in files.items()}
    reexports = {}  # (package, name) -> module the package's __init__ imports it from
    for pkg in packages:
        for node in _imports(trees[pkg]):
            if isinstance(node, ast.ImportFrom) and node.col_offset == 0:
                base = _absolute(pkg, True, node)
                for a in node.names:
                    if f"{base}.{a.name}" not in modules and base in modules:
                        reexports[(pkg, a.asname or a.name)] = base
    edges = {}
    for m in sorted(modules):
        rel = files[m].relative_to(top.parent).as_posix()
        for node in _imports(trees[m]):
            for target in _targets(m, m in packages, node, modules, reexports):
                for t in _with_parents(m, target, modules):
                    if t != m:
                        edges.setdefault((m, t, node.lineno), Edge(m, t, rel, node.lineno))
    return modules, list(edges.values())


def _absolute(module, is_package, node):
    if not node.level:
        return node.module or ""
    parts = module.split(".")
    if not is_package:
        parts = parts[:-1]
    parts = parts[:len(parts) - (node.level - 1)]
    return ".".join(parts + ([node.module] if node.module else []))


def _targets(module, is_package, node, modules, reexports):
    if isinstance(node, ast.Import):
        return [a.name for a in node.names if a.name in modules]
    base = _absolute(module, is_package, node)
    if base not in modules:
        return []  # not granet's
    out = []
    for a in node.names:
        sub = f"{base}.{a.name}"
        if sub in modules:
            out.append(sub)
        else:
            out.append(reexports.get((base, a.name), base))
    return out


def _with_parents(importer, target, modules):
    """``target`` and the parent packages its import runs (not the importer's own)."""
    own = importer.split(".")
    own = {".".join(own[:k]) for k in range(1, len(own) + 1)}
    parts = target.split(".")
    chain = [".".join(parts[:k]) for k in range(1, len(parts) + 1)]
    return [t for t in chain if t in modules and (t == target or t not in own)]


def stage_of(module, stages=STAGES, root=ROOT):
    """The index of ``module``'s stage in ``stages`` (None when no stage holds it)."""
    best, best_len = None, -1
    for k, (_, prefixes) in enumerate(stages):
        for p in prefixes:
            hit = module == p or (p != root and module.startswith(p + "."))
            if hit and len(p) > best_len:
                best, best_len = k, len(p)
    return best


def circles(modules, edges):
    """The strongly connected sets of more than one module (Tarjan), each sorted."""
    succ = {m: sorted({e.target for e in edges if e.source == m}) for m in modules}
    index, low, on, stack, out = {}, {}, set(), [], []
    counter = 0
    for start in sorted(modules):
        if start in index:
            continue
        work = [(start, iter(succ[start]))]
        index[start] = low[start] = counter
        counter += 1
        stack.append(start)
        on.add(start)
        while work:
            v, it = work[-1]
            w = next(it, None)
            if w is not None:
                if w not in index:
                    index[w] = low[w] = counter
                    counter += 1
                    stack.append(w)
                    on.add(w)
                    work.append((w, iter(succ[w])))
                elif w in on:
                    low[v] = min(low[v], index[w])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[v])
            if low[v] == index[v]:
                comp = []
                while True:
                    w = stack.pop()
                    on.discard(w)
                    comp.append(w)
                    if w == v:
                        break
                if len(comp) > 1:
                    out.append(sorted(comp))
    return sorted(out)


def backward(edges, stages=STAGES, root=ROOT):
    """The edges that go from a stage to a later one, as ``(edge, from_stage, to_stage)``."""
    out = []
    for e in edges:
        a, b = stage_of(e.source, stages, root), stage_of(e.target, stages, root)
        if a is not None and b is not None and b > a:
            out.append((e, stages[a][0], stages[b][0]))
    # one message per statement: a package run as the parent of a module imported is implied
    deeper = {(e.source, e.line, p) for e, _, _ in out
              for p in (e.target.rsplit(".", k)[0] for k in range(1, e.target.count(".") + 1))}
    return [x for x in out if (x[0].source, x[0].line, x[0].target) not in deeper]


def check(top, stages=STAGES, known=None, root=ROOT):
    """All violations of the package directory ``top``.

    Returns ``(problems, allowed)``: lists of one-line messages; ``problems`` is empty
    when the rules hold (apart from the ``known`` circles, reported in ``allowed``).
    """
    known = KNOWN_CIRCLES if known is None else known
    modules, edges = scan(top)
    problems, allowed = [], []
    for m in sorted(modules):
        if stage_of(m, stages, root) is None:
            problems.append(f"{m} is in no stage: add it to STAGES in tools/imports.py")
    for e, a, b in backward(edges, stages, root):
        problems.append(f"{e.where()}: {e.source} imports {e.target}: stage {a!r} imports "
                        f"the later stage {b!r}")
    found = circles(modules, edges)
    used = set()
    for comp in found:
        inside = [e for e in edges if e.source in comp and e.target in comp]
        msg = (f"import circle between {', '.join(comp)}: "
               + "; ".join(f"{e.source} -> {e.target} ({e.where()})" for e in inside))
        owner = next((k for k in known if set(comp) <= k), None)
        if owner is None:
            problems.append(msg)
        else:
            used.add(owner)
            allowed.append(f"known, {known[owner]}: {msg}")
    for k in known:
        if k not in used:
            problems.append(f"the known circle between {', '.join(sorted(k))} is gone: delete "
                            "its entry from KNOWN_CIRCLES in tools/imports.py")
    return problems, allowed


def main(argv=None):
    p = argparse.ArgumentParser(prog="python -m tools.imports", description=__doc__.split("\n")[0])
    p.add_argument("package", nargs="?", default=str(Path(__file__).resolve().parents[1] / ROOT),
                   help="the package directory (default: granet/ next to tools/)")
    p.add_argument("--all", action="store_true", help="also print the known exceptions")
    args = p.parse_args(argv)
    problems, allowed = check(args.package)
    if args.all:
        for line in allowed:
            print(line)
    for line in problems:
        print(line)
    if problems:
        print(f"{len(problems)} import rule violations (rules: tools/imports.py)", file=sys.stderr)
        return 1
    print(f"imports ok: no circle, no stage imports a later one"
          f"{f' ({len(allowed)} known circles left)' if allowed else ''}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
