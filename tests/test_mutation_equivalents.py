"""The table of accepted equivalent mutants (tools/mutation_equivalents.toml) is well-formed data.

tools/mutation.py reads it at start-up; a broken entry would only show hours into a mutation run.
"""

import importlib.util
import re
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("_mutation_tool", REPO / "tools" / "mutation.py")
mutation = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(mutation)


def test_every_entry_has_a_function_a_compiled_line_pattern_and_a_reason():
    rows = mutation.load_equivalents()
    assert len(rows) > 200
    for func, pattern, why, *was in rows:
        assert func == "*" or re.fullmatch(r"x[\wǁ]*", func), func
        assert isinstance(pattern, re.Pattern) and pattern.pattern
        assert len(why) > 15 and not why.startswith("@"), (func, why)
        assert all(isinstance(w, re.Pattern) for w in was)


def test_shared_reasons_are_resolved_and_an_unknown_one_is_named(tmp_path):
    path = tmp_path / "eq.toml"
    path.write_text('[reasons]\nspeed = "speed only, the same result"\n\n'
                    '[[equivalent]]\nfunction = "x_f"\nline = \'^a = 1$\'\nreason = "@speed"\n\n'
                    '[[equivalent]]\nfunction = "x_g"\nline = \'^b\'\nwas = \'^c\'\nreason = "said here"\n')
    rows = mutation.load_equivalents(path)
    assert [(f, p.pattern, w, [x.pattern for x in was]) for f, p, w, *was in rows] == [
        ("x_f", "^a = 1$", "speed only, the same result", []), ("x_g", "^b", "said here", ["^c"])]
    path.write_text('[[equivalent]]\nfunction = "x_f"\nline = "a"\nreason = "@nowhere"\n')
    with pytest.raises(SystemExit, match="entry 1 .x_f. names an unknown reason '@nowhere'"):
        mutation.load_equivalents(path)


def test_a_survivor_is_accepted_by_function_and_line():
    # the first entry of the table accepts astype(None) anywhere, and nothing else
    assert mutation.equivalent("granet.weights._loads.x_point_load__mutmut_3", ["+ w = v.astype(None)"])
    assert mutation.equivalent("granet.weights._loads.x_point_load__mutmut_3", ["+ w = v.astype(int)"]) is None
