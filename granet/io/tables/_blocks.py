"""Text tables with comments, a preamble, or several blocks (a count line, then its rows).

A *multi-block* file holds tables one after the other, each introduced by a
line with its row count, e.g. a nodes table then an edges table::

    # packing exported by my DEM code
    3 grains
    1 0.0 1.0 1.0
    2 2.0 1.0 1.0
    3 1.0 2.73 1.0
    2 contacts
    3 1 0.5
    3 2 0.5

``block=0`` is the first table, ``block=1`` the second. The count line's first
field is the number of rows (a whole number); any other fields on it must be
words. A block may start with a header line (not counted), recognised as
for a whole file (``header="auto"``). Blank and comment lines are skipped
everywhere and not counted.
"""

import re
from pathlib import Path

import numpy as np

from ..._errors import FormatError, InputError
from .._common import content_lines, read_delimited

__all__ = ["read_text_table", "block_starts"]


def _count(text):
    toks = re.split(r"[\s,;]+", text.strip())
    if not toks or not re.fullmatch(r"\d+", toks[0]):
        return None
    for t in toks[1:]:
        try:
            float(t)
            return None          # a number after the count: a data row, not a count line
        except ValueError:
            pass
    return int(toks[0])


def block_starts(path, comment=None, skiprows=0):
    """``[(count line, row count), …]`` of a multi-block file (1-based lines), in order.

    Walks from count line to count line (one step per block, not per line).
    ``comment`` as in :func:`granet.io._common.read_delimited`.
    """
    trailing = bool(comment)
    comment = "#" if comment is None else (comment or None)
    data, lines, starts, ends = content_lines(path, comment)
    lines = lines[lines > skiprows]
    out = []
    k = 0
    while k < len(lines):
        ln = int(lines[k])
        text = data[starts[ln - 1]:ends[ln - 1]].decode("utf-8", "replace")
        if trailing and comment in text:
            text = text[:text.index(comment)]
        n = _count(text)
        if n is None:
            raise FormatError(f"{str(path)!r} line {ln}: expected the row count of block {len(out)} (a "
                              f"line such as '250' or '250 grains'), found {text.strip()[:60]!r}")
        out.append((ln, n))
        nxt = k + 1 + n
        if nxt < len(lines) + 1 and k + 1 < len(lines):  # a header line in the block is not counted
            first = data[starts[lines[k + 1] - 1]:ends[lines[k + 1] - 1]].decode("utf-8", "replace")
            toks = [t for t in re.split(r"[\s,;]+", first.strip()) if t]
            if toks and not all(_is_num(t) for t in toks):
                nxt += 1
        if nxt > len(lines):
            raise FormatError(f"{str(path)!r} line {ln}: block {len(out) - 1} announces {n} rows, the file "
                              f"ends after {len(lines) - k - 1}")
        k = nxt
    return out


def _is_num(t):
    try:
        float(t)
        return True
    except ValueError:
        return False


def read_text_table(path, delimiter=None, header="auto", comment=None, skiprows=0, block=None):
    """A text table (see :func:`granet.io._common.read_delimited`), or block ``block`` of a
    multi-block file (module notes)."""
    if block is None:
        return read_delimited(path, delimiter=delimiter, header=header, comment=comment, skiprows=skiprows)
    if not isinstance(block, (int, np.integer)) or isinstance(block, bool) or block < 0:
        raise InputError(f"block must be the 0-based number of a table in the file, got {block!r}")
    if not isinstance(header, (bool, str)):
        raise InputError("header= with block= is 'auto', True or False (a block's header follows its count line)")
    if not Path(path).is_file():
        raise FormatError(f"{str(path)!r}: no such file")
    blocks = block_starts(path, comment, skiprows)
    if block >= len(blocks):
        raise InputError(f"{str(path)!r} has {len(blocks)} block(s) (count lines at "
                         f"{[b[0] for b in blocks]}); there is no block {block}")
    line, n = blocks[block]
    df = read_delimited(path, delimiter=delimiter, header=header, comment=comment, skiprows=line, nrows=n)
    if len(df) < n:
        raise FormatError(f"{str(path)!r} line {line}: block {block} announces {n} rows, found {len(df)}")
    df.attrs["block"] = {"block": int(block), "count_line": int(line), "rows": int(n)}
    return df
