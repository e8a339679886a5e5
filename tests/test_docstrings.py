"""Every docstring example in granet runs and prints what it says."""

import doctest
import importlib
import pkgutil

import pytest

import granet

MODULES = sorted(m.name for m in pkgutil.walk_packages(granet.__path__, "granet.")
                 if not m.name.endswith("__main__"))  # importing __main__ runs the CLI


#: modules whose public functions all show an example: a run that finds none is a failure
HAVE_EXAMPLES = {"granet.generate._deposition", "granet.generate._qmodel", "granet.generate._layered",
                 "granet.generate._perturb", "granet.weights._loads", "granet.weights._propagate",
                 "granet.io._tables", "granet.io._write", "granet.io._frames", "granet.io._dump_write"}


#: modules whose examples warn, and the start of the warning: expected of the example's input, not
#: what it shows (the ensemble examples' small depositions have a few thin layers)
WARN = {"granet.ensembles": "degenerate layering", "granet.ensembles._run": "degenerate layering"}


@pytest.mark.parametrize("name", [
    pytest.param(m, marks=pytest.mark.filterwarnings(f"ignore:{WARN[m]}:granet.GranetWarning"))
    if m in WARN else m for m in MODULES])
def test_docstring_examples(name):
    mod = importlib.import_module(name)
    finder = doctest.DocTestFinder(exclude_empty=True)
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    for test in finder.find(mod, name):  # globals: a copy of the module namespace
        runner.run(test)
    res = runner.summarize(verbose=False)
    assert res.failed == 0, f"{res.failed} docstring examples failed in {name}"
    if name in HAVE_EXAMPLES:
        assert res.attempted > 0, f"{name} lost its docstring examples"


def test_public_api_is_documented():
    missing = [n for n in granet.__all__ if not (getattr(granet, n).__doc__ or "").strip()]
    assert not missing, f"undocumented public names: {missing}"
