#!/usr/bin/env python3
"""Write a pip constraints file pinning every declared lower bound of ``pyproject.toml``.

CI installs granet twice: with what the resolver picks today (the README's
command) and with these constraints, so that the ranges ``pyproject.toml``
declares are the ranges that were tested. Each requirement ``name>=X`` of the
core dependencies and of the extras named on the command line (default:
``test`` and the extras it pulls in) becomes ``name==X``; requirements without
a lower bound are left to the resolver.

Usage::

    python tools/lowest.py > constraints-lowest.txt
    pip install -c constraints-lowest.txt -e ".[test]"
"""

import re
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
_REQ = re.compile(r"^\s*([A-Za-z0-9_.\-]+)(\[[^\]]*\])?\s*(.*)$")


def lower_bounds(extras=("test",), pyproject=ROOT / "pyproject.toml"):
    """``{name: version}`` of every ``>=`` bound in the dependencies and ``extras`` (recursively)."""
    meta = tomllib.loads(Path(pyproject).read_text())["project"]
    own, optional = meta["name"], meta.get("optional-dependencies", {})
    reqs, todo, seen = list(meta.get("dependencies", [])), list(extras), set()
    while todo:
        extra = todo.pop()
        if extra in seen:
            continue
        seen.add(extra)
        for req in optional.get(extra, []):
            name, sub, _ = _REQ.match(req).groups()
            if name == own:
                todo.extend(s.strip() for s in sub.strip("[]").split(","))
            else:
                reqs.append(req)
    out = {}
    for req in reqs:
        name, _, spec = _REQ.match(req.split(";")[0]).groups()
        m = re.search(r">=\s*([0-9][0-9A-Za-z.]*)", spec)
        if m:
            key = name.lower().replace("_", "-")
            out[key] = max(out.get(key, m.group(1)), m.group(1), key=_version_key)
    return out


def _version_key(v):
    return tuple(int(p) if p.isdigit() else -1 for p in re.split(r"[.]", v))


def main(argv=None):
    extras = (argv if argv is not None else sys.argv[1:]) or ["test"]
    for name, version in sorted(lower_bounds(extras).items()):
        print(f"{name}=={version}")


if __name__ == "__main__":
    main()
