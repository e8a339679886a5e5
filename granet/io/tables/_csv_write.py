"""CSV text of a DataFrame, fast and lossless: what ``write_table`` writes.

``DataFrame.to_csv(float_format="%.17g")`` formats every float in Python (about 5 µs a value:
11 s of a 2·10⁵-grain report). Here float columns are formatted by Arrow's compiled cast to
text, which writes the shortest decimal that reads back as the same double (the digits of
Python's ``repr``; e.g. ``0.1`` where ``%.17g`` wrote ``0.10000000000000001``), integers and
booleans by numpy, and the rows are joined in one pass. The file reads back to the same numbers
as before, bit for bit, with the same layout as pandas': ``index=False``, empty cells for NaN
and None, ``True``/``False``, text quoted as Python's ``csv`` module quotes it (QUOTE_MINIMAL),
rows ended by ``os.linesep``. Tables with other kinds of columns (mixed objects, categoricals,
dates, nullable integers) are written by pandas, their float columns still formatted here.
"""

import csv
import io
import os

import numpy as np
import pandas as pd

__all__ = ["write_csv", "float_text"]

#: rows formatted at a time
CHUNK_ROWS = 20_000


def float_text(values):
    """Shortest round-trip text of float values (float64 upcast), ``""`` for NaN, as a list.

    Examples
    --------
    >>> float_text([0.1, 1e-05, -0.0, float("nan"), 1e22])
    ['0.1', '0.00001', '-0', '', '1e+22']
    """
    import pyarrow as pa
    import pyarrow.compute as pc

    a = np.asarray(values, dtype=np.float64).ravel()
    text = pc.cast(pa.array(a, from_pandas=True), pa.string())
    return pc.fill_null(text, "").to_pylist()


def _field(value, sep):
    """One text field quoted as pandas' writer (Python's csv module, QUOTE_MINIMAL) quotes it."""
    if value == "":
        return ""
    buf = io.StringIO()
    csv.writer(buf, delimiter=sep, lineterminator="\n").writerow([value])
    return buf.getvalue()[:-1]


def _text_column(s, sep, check=False):
    """The cells of one column as a list of str, or None when pandas must write it
    (``check``: only whether it can be written here)."""
    dt = s.dtype
    if check:
        if isinstance(dt, np.dtype) and dt.kind in "fiub":
            return True
        if isinstance(dt, np.dtype) and dt.kind == "O":
            vals = s.to_numpy()
            return all(isinstance(v, str) for v in vals[~pd.isna(vals)])
        return False
    if isinstance(dt, np.dtype) and dt.kind == "f":
        return float_text(s.to_numpy())
    if isinstance(dt, np.dtype) and dt.kind in "iu":
        return s.to_numpy().astype(str).tolist()
    if isinstance(dt, np.dtype) and dt.kind == "b":
        return np.where(s.to_numpy(), "True", "False").tolist()
    if isinstance(dt, np.dtype) and dt.kind == "O":
        vals = s.to_numpy()
        na = pd.isna(vals)
        if not all(isinstance(v, str) for v in vals[~na]):
            return None
        quoted = {v: _field(v, sep) for v in set(vals[~na].tolist())}
        return ["" if m else quoted[v] for v, m in zip(vals.tolist(), na.tolist())]
    return None


def write_csv(fh, table, sep=","):
    """Write ``table`` (no index) to the open text file ``fh`` as CSV/TSV.

    Examples
    --------
    >>> import io, pandas as pd
    >>> buf = io.StringIO()
    >>> write_csv(buf, pd.DataFrame({"x": [0.1, float("nan")], "n": [1, 2], "s": ["a,b", None]}))
    >>> buf.getvalue().splitlines()
    ['x,n,s', '0.1,1,"a,b"', ',2,']
    """
    nl = os.linesep
    n = len(table)
    fast = table.shape[1] >= 2 and table.columns.is_unique and all(
        _text_column(table.iloc[:, j], sep, check=True) for j in range(table.shape[1]))
    if not fast:
        out = table.copy(deep=False)
        for j in range(table.shape[1]):
            s = table.iloc[:, j]
            if isinstance(s.dtype, np.dtype) and s.dtype.kind == "f":
                out.isetitem(j, np.array(float_text(s.to_numpy()), dtype=object))
        out.to_csv(fh, sep=sep, index=False, lineterminator=nl)
        return
    fh.write(sep.join(_field(str(c), sep) for c in table.columns) + nl)
    # in blocks of rows: the cells of one block as Python strings (~60 bytes each), not the
    # whole table's (a 2·10⁵-grain report's contacts table held ~200 MB of them)
    for start in range(0, n, CHUNK_ROWS):
        cols = [_text_column(table.iloc[start:start + CHUNK_ROWS, j], sep)
                for j in range(table.shape[1])]
        fh.write(nl.join(map(sep.join, zip(*cols))) + nl)
        del cols
