"""The packing subpackage imports in one direction: _packing (the Packing) <- _frame (the gravity frame)."""

import ast
from pathlib import Path

import granet.packing

PKG = Path(granet.packing.__file__).parent


def imported_modules(name):
    """The sibling modules ``name`` imports (anywhere in it, lazily inside functions too)."""
    tree = ast.parse((PKG / f"{name}.py").read_text())
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.level == 1 and node.module:
            out.add(node.module)
    return out


def test_packing_does_not_import_the_frame():
    """The frame uses Packing; Packing does not use the frame (no import circle, no lazy import)."""
    assert "_frame" not in imported_modules("_packing")
    assert "_packing" in imported_modules("_frame")
    # every sibling import of the subpackage's modules forms no cycle
    graph = {p.stem: imported_modules(p.stem) for p in PKG.glob("_*.py") if p.stem != "__init__"}

    def reach(a, seen):
        for b in graph.get(a, ()):
            if b not in seen:
                seen.add(b)
                reach(b, seen)
        return seen

    assert all(m not in reach(m, set()) for m in graph)
