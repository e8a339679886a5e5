"""The fast CSV writer: the same numbers back, bit for bit, and pandas' layout for the rest."""

import io
import os

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from granet import io as gio
from granet.io._api import EXACT_FLOATS
from granet.io.tables._csv_write import float_text, write_csv


def _digits(t):
    """The significant digits of a decimal text (no sign, point, exponent, outer zeros)."""
    mant = t.lower().split("e")[0].lstrip("-").replace(".", "")
    return mant.strip("0")


def _bits(a):
    return np.asarray(a, np.float64).view(np.int64)


@settings(max_examples=60, deadline=None)
@given(arrays(np.float64, st.integers(1, 60), elements=st.floats(allow_nan=False, width=64)))
def test_every_double_reads_back_bit_for_bit(x):
    # the reference: Python's float() of each text (independent of Arrow and pandas)
    text = float_text(x)
    assert _bits([float(t) for t in text]).tolist() == _bits(x).tolist()
    assert [_digits(t) for t in text] == [_digits(repr(float(v))) for v in x]   # shortest digits


def test_special_values_and_subnormals():
    x = np.array([np.nan, np.inf, -np.inf, -0.0, 5e-324, 2.2250738585072014e-308,
                  1.7976931348623157e308, 0.1, 1 / 3, 2.0**60, 1e16, 123456789.123])
    text = float_text(x)
    assert text[0] == ""
    back = [float(t) for t in text[1:]]
    assert _bits(back).tolist() == _bits(x[1:]).tolist()
    assert float_text(np.float32([0.1]))[0] == repr(float(np.float32(0.1)))   # float32: exact upcast


def _frame(n=50, seed=0):
    g = np.random.default_rng(seed)
    return pd.DataFrame({
        "x": g.standard_normal(n) * 10.0 ** g.integers(-300, 300, n),
        "id": g.integers(-2**62, 2**62, n), "u": np.arange(n, dtype=np.uint32),
        "flag": g.random(n) > 0.5,
        "note": g.choice(["", "plain", 'has "quotes"', "a, comma", "line\nbreak", "tab\there"], n),
        "y": np.where(g.random(n) < 0.2, np.nan, g.random(n))})


@pytest.mark.parametrize("sep", [",", "\t"])
def test_same_table_back_as_pandas_writer(sep):
    df = _frame()
    df.loc[3, "note"] = None
    ours, theirs = io.StringIO(), io.StringIO()
    write_csv(ours, df, sep=sep)
    df.to_csv(theirs, sep=sep, index=False, float_format="%.17g")
    a = pd.read_csv(io.StringIO(ours.getvalue()), sep=sep, keep_default_na=False, na_values=[""],
                    **EXACT_FLOATS)
    b = pd.read_csv(io.StringIO(theirs.getvalue()), sep=sep, keep_default_na=False,
                    na_values=[""], **EXACT_FLOATS)
    pd.testing.assert_frame_equal(a, b, check_exact=True)
    assert _bits(a.x).tolist() == _bits(df.x).tolist()
    # without float columns the text is pandas' own, character for character
    no_float = df.drop(columns=["x", "y"])
    ours = io.StringIO()
    write_csv(ours, no_float, sep=sep)
    assert ours.getvalue() == no_float.to_csv(sep=sep, index=False, lineterminator=os.linesep)


@pytest.mark.parametrize("df", [
    pd.DataFrame({"x": [0.5, np.nan]}),                                   # one column
    pd.DataFrame({"x": [0.1, 0.2], "c": pd.Categorical(["a", "b"])}),     # categorical
    pd.DataFrame({"x": [0.1, 0.2], "m": [1.5, "text"]}),                  # mixed objects
    pd.DataFrame({"x": [0.1, 0.2], "k": pd.array([1, None], dtype="Int64")}),
    pd.DataFrame({"x": np.zeros(0), "n": np.zeros(0, int)}),              # no rows
])
def test_other_columns_fall_back_to_pandas_with_the_same_numbers(tmp_path, df):
    path = tmp_path / "t.csv"
    gio.write_table(path, df)
    ref = tmp_path / "ref.csv"
    df.to_csv(ref, index=False, float_format="%.17g")
    pd.testing.assert_frame_equal(pd.read_csv(path, **EXACT_FLOATS), pd.read_csv(ref, **EXACT_FLOATS),
                                  check_exact=True)


@pytest.mark.parametrize("rows", [1, 3, 7, 1000])
def test_rows_written_in_blocks_give_the_same_text(monkeypatch, rows):
    # the text of a table does not depend on the block size it is formatted in (the last
    # block short, blocks of one row, one block); a text column quoted in one block only
    import granet.io.tables._csv_write as cw

    df = _frame()
    df.loc[3, "note"] = None
    df.loc[5, "note"] = 'say "a,b"'
    whole = io.StringIO()
    monkeypatch.setattr(cw, "CHUNK_ROWS", 10**9)
    write_csv(whole, df)
    monkeypatch.setattr(cw, "CHUNK_ROWS", rows)
    blocks = io.StringIO()
    write_csv(blocks, df)
    assert blocks.getvalue() == whole.getvalue()
    assert whole.getvalue() == df.assign(x=float_text(df.x), y=float_text(df.y)).to_csv(
        index=False, lineterminator=os.linesep)
