"""Every name a reader is sent to resolves, and help() of every public name shows its own text.

Issue 16: names in the README, in docstrings' ``See Also`` sections and in their
``:func:``/``:class:``/``:mod:``/… roles must be importable the way they are written
(relative names resolve against the module or class that holds the docstring, as
Sphinx and numpydoc resolve them); ``help(gn.X)`` must show X's own docstring, not a
module's or another object's.
"""

import importlib
import inspect
import pydoc
import re
from pathlib import Path

import pytest

import granet

ROOT = Path(__file__).resolve().parents[1]
SUBPACKAGES = ["packing", "network", "transmissions", "weights", "layering", "generate", "io",
               "analysis", "frames", "datasets", "plot", "report", "ensembles", "cli"]
ROLE = re.compile(r":(?:py:)?(func|class|mod|meth|attr|data|obj|exc|const):`([^`]+)`")


def locate(dotted):
    """The object a dotted name denotes (longest importable module prefix, then attributes)."""
    parts = dotted.split(".")
    for k in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:k]))
        except ImportError:
            continue
        try:
            for p in parts[k:]:
                obj = getattr(obj, p)
        except AttributeError:
            return None
        return obj
    return None


def _documented_attributes(cls):
    """Names listed in a class docstring's ``Attributes`` section (instance attributes)."""
    doc = inspect.getdoc(cls) or ""
    m = re.search(r"\nAttributes\n-+\n(.*?)(?:\n\n[A-Z][A-Za-z ]+\n-+\n|\Z)", doc, re.S)
    return set(re.findall(r"^(\w+)\s*:", m.group(1), re.M)) if m else set()


def resolves(target, module, cls=None):
    target = target.strip().lstrip("~").lstrip(".")
    if "<" in target and target.endswith(">"):        # "title <target>"
        target = target[target.index("<") + 1:-1].lstrip("~")
    target = target.removesuffix("()")
    contexts = []
    if cls is not None:
        contexts.append(f"{cls.__module__}.{cls.__qualname__}")
        if target in _documented_attributes(cls):
            return True
    parts = module.split(".")
    contexts += [".".join(parts[:k]) for k in range(len(parts), 0, -1)]
    for ctx in ["", *contexts]:
        name = f"{ctx}.{target}" if ctx else target
        if locate(name) is not None:
            return True
        owner, _, attr = name.rpartition(".")    # an instance attribute another class documents
        if owner and inspect.isclass(locate(owner)) and attr in _documented_attributes(locate(owner)):
            return True
    return False


def public_objects():
    """(where, object, module name, class or None) for every public module, name and member."""
    seen = set()
    mods = [granet] + [importlib.import_module(f"granet.{s}") for s in SUBPACKAGES]
    for mod in mods:
        yield mod.__name__, mod, mod.__name__, None
        for name in getattr(mod, "__all__", []):
            obj = getattr(mod, name)
            if inspect.ismodule(obj) or id(obj) in seen:
                continue
            seen.add(id(obj))
            home = getattr(obj, "__module__", None) or mod.__name__
            yield f"{mod.__name__}.{name}", obj, home, obj if inspect.isclass(obj) else None
            if inspect.isclass(obj):
                for mname, member in vars(obj).items():
                    if mname.startswith("_") and mname != "__init__":
                        continue
                    fn = member.fget if isinstance(member, property) else member
                    if isinstance(fn, (staticmethod, classmethod)):
                        fn = fn.__func__
                    if callable(fn) or isinstance(member, property):
                        yield f"{mod.__name__}.{name}.{mname}", fn, home, obj


def see_also(doc):
    """Names of a numpydoc ``See Also`` section."""
    m = re.search(r"\nSee Also\n-+\n(.*?)(?:\n\n[A-Z][A-Za-z ]+\n-+\n|\Z)", "\n" + doc, re.S)
    if not m:
        return []
    names = []
    for line in m.group(1).splitlines():
        if not line.strip() or line.startswith((" ", "\t")):
            continue
        head = line.split(" : ")[0]
        names += [n.strip() for n in head.split(",") if n.strip()]
    return names


def references():
    for where, obj, home, cls in public_objects():
        doc = inspect.getdoc(obj) if not inspect.ismodule(obj) else obj.__doc__
        if not doc:
            continue
        for _, target in ROLE.findall(doc):
            yield where, target, home, cls
        for target in see_also(doc):
            yield where, ROLE.sub(lambda m: m.group(2), target), home, cls


REFS = sorted(set(references()), key=lambda r: (r[0], r[1]))


def test_there_are_many_cross_references():
    assert len(REFS) > 150


@pytest.mark.parametrize("where,target,home,cls", REFS, ids=[f"{r[0]}->{r[1]}" for r in REFS])
def test_docstring_cross_reference_resolves(where, target, home, cls):
    assert resolves(target, home, cls), f"{where} refers to {target!r}, which does not resolve"


def readme_names():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    names = set(re.findall(r"\b(?:granet|gn)(?:\.[A-Za-z_]\w*)+", text))
    names = {("granet" + n[2:]) if n.startswith("gn.") else n for n in names}
    return sorted(names)


def readme_table():
    """The pipeline table: ``| stage | `granet.module` | `name`, `name` |`` → (modules, name)."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    out = []
    for row in re.findall(r"^\|[^|\n]*\|\s*(`granet[^|]*)\|([^|\n]*)\|", text, re.M):
        mods = tuple(re.findall(r"`(granet[\w.]*)`", row[0]))
        out += [(mods, item) for item in re.findall(r"`(\w+)`", row[1])]
    return out


@pytest.mark.parametrize("mods,item", readme_table())
def test_readme_table_names_live_in_their_module(mods, item):
    assert any(locate(f"{m}.{item}") is not None for m in mods), \
        f"the README lists {item!r} under {mods}, where it does not exist"


def test_the_checks_can_fail():
    """The resolver and the See Also parser on names that do (not) exist."""
    assert not resolves("granet.layers.shells", "granet")          # the broken route
    assert not resolves("no_such_name", "granet.io")
    assert resolves("load_set", "granet.layering") and resolves("~granet.Packing.replace", "granet")
    assert resolves("numpy.ndarray", "granet") and resolves("title <granet.propagate>", "granet")
    assert resolves("granet.TransmissionReport.undersupported", "granet.report")  # documented attr
    assert not resolves("granet.TransmissionReport.oversupported", "granet.report")
    doc = "Text.\n\nSee Also\n--------\npropagate : the sweep.\n    More.\nlayers, shells\n\nNotes\n-----\nx : y\n"
    assert see_also(doc) == ["propagate", "layers", "shells"]
    assert len(readme_table()) > 20


@pytest.mark.parametrize("name", readme_names())
def test_readme_name_resolves(name):
    if name.split(".")[-1] in ("csv", "html", "parquet", "toml", "json"):
        pytest.skip("a file name")
    assert locate(name) is not None, f"the README names {name}, which does not resolve"


def help_targets():
    out = []
    for mod in [granet] + [importlib.import_module(f"granet.{s}") for s in SUBPACKAGES]:
        for name in getattr(mod, "__all__", []):
            obj = getattr(mod, name)
            if inspect.ismodule(obj) or inspect.isclass(obj) or inspect.isroutine(obj):
                out.append(f"{mod.__name__}.{name}")
    return out


@pytest.mark.parametrize("dotted", help_targets())
def test_help_shows_the_objects_own_docstring(dotted):
    """``help(granet.X)`` / ``python -m pydoc granet.X`` reach X and show X's docstring."""
    obj = locate(dotted)
    assert pydoc.locate(dotted) is obj, f"pydoc {dotted} finds {pydoc.locate(dotted)!r}"
    doc = inspect.getdoc(obj)
    assert doc, f"{dotted} has no docstring"
    text = pydoc.render_doc(obj, renderer=pydoc.plaintext)
    first = doc.strip().splitlines()[0].strip()
    assert first in text, f"help({dotted}) does not show its own first line {first!r}"


def test_functions_and_subpackages_of_similar_names_are_distinct():
    """networkx's rule: gn.layers / gn.transmission / gn.ensemble are functions, the
    subpackages granet.layering / transmissions / ensembles; the README's routes work."""
    import granet as gn

    for fn, mod in (("layers", "layering"), ("transmission", "transmissions"), ("ensemble", "ensembles")):
        assert inspect.isfunction(getattr(gn, fn)) and inspect.ismodule(getattr(gn, mod))
        assert pydoc.locate(f"granet.{mod}") is importlib.import_module(f"granet.{mod}")
    assert gn.layering.shells is gn.shells and gn.layering.load_set is not None
    # `granet ensemble --help` sends the reader to help(granet.ensembles) for SPEC.toml
    assert "[ensemble]" in gn.ensembles.__doc__ or "SPEC" in gn.ensembles.__doc__
