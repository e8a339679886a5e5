"""The examples in the generators' docstrings run and give what they show."""

import doctest

import pytest

from granet.generate import _deposition, _layered, _perturb, _qmodel


@pytest.mark.parametrize("module", [_deposition, _qmodel, _layered, _perturb])
def test_docstring_examples(module):
    res = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert res.attempted > 0 and res.failed == 0
