"""Every docstring example in granet runs and prints what it says."""

import doctest
import importlib
import pkgutil

import pytest

import granet

MODULES = sorted(m.name for m in pkgutil.walk_packages(granet.__path__, "granet.")
                 if not m.name.endswith("__main__"))  # importing __main__ runs the CLI


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    mod = importlib.import_module(name)
    finder = doctest.DocTestFinder(exclude_empty=True)
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    for test in finder.find(mod, name):  # globals: a copy of the module namespace
        runner.run(test)
    res = runner.summarize(verbose=False)
    assert res.failed == 0, f"{res.failed} docstring examples failed in {name}"


def test_public_api_is_documented():
    missing = [n for n in granet.__all__ if not (getattr(granet, n).__doc__ or "").strip()]
    assert not missing, f"undocumented public names: {missing}"
