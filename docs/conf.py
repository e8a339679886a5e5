"""Sphinx configuration of granet's documentation (``sphinx-build -W docs docs/_build/html``).

The API pages are generated here from each subpackage's ``__all__`` (every public
object is documented once: names re-exported at the top level live on the
``granet`` page), the notebooks are copied in and rendered by myst-nb without
executing them (their test runs them), and ``granet --help`` of every command is
written to ``cli-help.txt``.
"""

import importlib
import shutil
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT))

import granet  # noqa: E402

project = "granet"
author = "granet developers"
copyright = "2026, granet developers (BSD-3-Clause)"
release = version = granet.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.mathjax",
    "numpydoc",
    "myst_nb",
]
source_suffix = {".rst": "restructuredtext", ".md": "myst-nb", ".ipynb": "myst-nb"}
exclude_patterns = ["_build", "**.ipynb_checkpoints"]
myst_enable_extensions = ["dollarmath"]
nb_execution_mode = "off"          # tests/notebooks runs them; the site shows them as committed
numpydoc_show_class_members = False
numpydoc_xref_param_type = False
autodoc_default_options = {"member-order": "bysource"}
autodoc_typehints = "none"
html_theme = "alabaster"
html_title = f"granet {release}"
html_static_path = []
suppress_warnings = ["myst.header"]

SUBPACKAGES = ["packing", "network", "transmissions", "weights", "layering", "generate", "io",
               "analysis", "datasets", "plot", "report", "ensembles", "cli"]


def _kind(obj):
    return "autoclass" if isinstance(obj, type) else "autofunction" if callable(obj) else "autodata"


def _entries(module, names):
    out = []
    for name in names:
        obj = getattr(module, name)
        if isinstance(obj, type(granet)):
            continue  # a submodule: it has its own page
        opts = "\n   :members:\n" if isinstance(obj, type) else "\n"
        if _kind(obj) == "autodata":
            opts = "\n   :no-value:\n"
        out.append(f".. {_kind(obj)}:: {module.__name__}.{name}{opts}")
    return out


def _write_api():
    api = HERE / "api"
    api.mkdir(exist_ok=True)
    top = {id(getattr(granet, n)) for n in granet.__all__}
    pages = []
    for sub in SUBPACKAGES:
        mod = importlib.import_module(f"granet.{sub}")
        names = [n for n in getattr(mod, "__all__", []) if id(getattr(mod, n)) not in top]
        title = f"granet.{sub}"
        body = [title, "=" * len(title), "", f".. automodule:: granet.{sub}", "   :no-members:", ""]
        shown = [n for n in getattr(mod, "__all__", []) if id(getattr(mod, n)) in top]
        if shown:
            body += ["Also here, documented on the :doc:`granet page <granet>`: "
                     + ", ".join(f":obj:`granet.{n}`" for n in shown) + ".", ""]
        body += _entries(mod, names)
        (api / f"{sub}.rst").write_text("\n".join(body) + "\n")
        pages.append(sub)
    mods = {n for n in granet.__all__ if isinstance(getattr(granet, n), type(granet))}
    body = ["granet", "======", "", ".. automodule:: granet", "   :no-members:", "",
            "The names of the top level (``import granet as gn``; ``gn.Packing`` …).", ""]
    body += _entries(granet, [n for n in granet.__all__ if n not in mods])
    (api / "granet.rst").write_text("\n".join(body) + "\n")
    index = ["API reference", "=============", "",
             "Generated from the docstrings. Every object is documented once, where",
             "``import granet as gn`` reaches it first.", "", ".. toctree::", "   :maxdepth: 1", "",
             "   granet"] + [f"   {p}" for p in pages]
    (api / "index.rst").write_text("\n".join(index) + "\n")


def _copy_notebooks():
    dst = HERE / "notebooks"
    dst.mkdir(exist_ok=True)
    for nb in sorted((ROOT / "notebooks").glob("*.ipynb")):
        shutil.copyfile(nb, dst / nb.name)


def _cli_help():
    from granet.cli import build_parser

    parser = build_parser()
    chunks = [parser.format_help()]
    sub = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
    for name, p in sub.choices.items():
        chunks.append(p.format_help())
        for a in p._actions:
            if a.__class__.__name__ == "_SubParsersAction":
                chunks += [q.format_help() for q in a.choices.values()]
    (HERE / "cli-help.txt").write_text("\n\n".join(chunks))


_write_api()
_copy_notebooks()
_cli_help()
