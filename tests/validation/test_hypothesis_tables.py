"""Hypothesis-generated grains tables: every one is either refused with a clear GranetError or
accepted exactly, and which of the two is decided by an independent oracle, not by granet.

The tables go through the Python API (:func:`granet.io.from_tables`) and through a CSV file
(:func:`granet.io.read_grains`), whose errors must name the file and the line of a bad row.
"""

import collections
import math

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import granet as gn

OUTCOMES = collections.Counter()

good_float = st.floats(-50, 50, allow_nan=False, allow_infinity=False)
good_radius = st.floats(0.1, 3)
BAD = {  # per column: values that make a row malformed
    0: [2 ** 64 - 1, 2.5, math.nan, "x7", None],
    1: [math.nan, math.inf, -math.inf, "abc", "", None],
    2: [math.nan, math.inf, "1,5", None],
    3: [0.0, -1.0, math.nan, math.inf, "r", None],
}


@st.composite
def tables(draw):
    """A valid table of 0-6 grains; in about half of them one cell is replaced by a bad value
    (or one id repeated)."""
    n = draw(st.integers(0, 6))
    ids = draw(st.lists(st.integers(-10 ** 6, 10 ** 6), min_size=n, max_size=n, unique=True))
    rows = [[i, draw(good_float), draw(good_float), draw(good_radius)] for i in ids]
    if n and draw(st.booleans()):
        k, c = draw(st.integers(0, n - 1)), draw(st.integers(0, 3))
        if c == 0 and n >= 2 and draw(st.booleans()):
            rows[k][0] = rows[(k + 1) % n][0]
        else:
            rows[k][c] = draw(st.sampled_from(BAD[c]))
    return [tuple(r) for r in rows]


def _number(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def oracle(rows):
    """Which row is bad (index), or None: written from the normal form's definition."""
    seen = set()
    for k, (i, x, y, r) in enumerate(rows):
        whole = _number(i) and float(i) == int(i) and -2 ** 63 <= int(i) < 2 ** 63
        if not whole or int(i) in seen or not (_number(x) and _number(y) and _number(r) and r > 0):
            return k
        seen.add(int(i))
    return None


def _frame(rows):
    cols = list(zip(*rows)) if rows else [[], [], [], []]
    return pd.DataFrame({c: pd.Series(list(v), dtype=object) for c, v in zip("id x y r".split(), cols)})


@settings(max_examples=150, deadline=None)
@given(rows=tables())
def _through_the_api(rows):
    bad = oracle(rows)
    try:
        pk, K, _ = gn.io.from_tables(_frame(rows))
    except gn.GranetError:
        OUTCOMES["api refused"] += 1
        assert bad is not None, f"a valid table was refused: {rows}"
        return
    OUTCOMES["api accepted"] += 1
    assert bad is None, f"row {bad} is malformed but the table was accepted: {rows}"
    np.testing.assert_array_equal(pk.ids, [int(r[0]) for r in rows])
    np.testing.assert_array_equal(pk.radii, [float(r[3]) for r in rows])
    np.testing.assert_array_equal(pk.centres.reshape(-1, 2), np.array([r[1:3] for r in rows], float).reshape(-1, 2))


def _text(v):
    return "" if v is None else repr(v) if isinstance(v, float) else str(v)


@settings(max_examples=100, deadline=None)
@given(rows=tables())
def _through_a_csv_file(rows):
    path = FOLDER[0] / "grains.csv"
    path.write_text("id,x,y,r\n" + "".join(",".join(map(_text, r)) + "\n" for r in rows))
    bad = oracle([tuple(_reparse(v) for v in r) for r in rows])
    try:
        pk, _, _ = gn.io.from_tables(gn.io.read_grains(path))
    except gn.FormatError as e:
        OUTCOMES["csv refused"] += 1
        assert bad is not None, f"a valid file was refused: {e}"
        assert "grains.csv" in str(e) and "line " in str(e), f"message does not say where: {e}"
        return
    OUTCOMES["csv accepted"] += 1
    assert bad is None, f"line {bad + 2} is malformed but the file was accepted: {rows}"
    np.testing.assert_array_equal(pk.ids, [int(_reparse(r[0])) for r in rows])
    np.testing.assert_array_equal(pk.radii, [float(r[3]) for r in rows])


def _reparse(v):
    """What a cell means once written as text: '' and None are missing, text stays text."""
    if v is None or v == "":
        return None
    if isinstance(v, str):
        try:
            return float(v)
        except ValueError:
            return v
    return v


FOLDER = []


@pytest.mark.filterwarnings(r"ignore:.*no grain rows \(0 grains\):granet.GranetWarning")  # rows=[]
def test_generated_tables(tmp_path, record_property):
    """Run both properties and put their outcome counts in the test log (see tests/conftest.py)."""
    OUTCOMES.clear()
    FOLDER[:] = [tmp_path]
    _through_the_api()
    _through_a_csv_file()
    record_property("hypothesis_outcomes", dict(OUTCOMES))
    assert all(OUTCOMES[k] for k in ("api accepted", "api refused", "csv accepted", "csv refused"))
