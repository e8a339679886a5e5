"""Shared pieces of the readers and writers: errors with file and line, delimited text, atomic files."""

import contextlib
import csv
import mmap
import os
import re
import tempfile
import warnings
from pathlib import Path

import numpy as np
import pandas as pd

from .._errors import FormatError, InputError

__all__ = ["fail", "line_of", "read_delimited", "to_numeric", "atomic_path", "where",
           "PERIODS_TAG", "read_periods", "content_lines", "EXACT_FLOATS"]

#: First line of a CSV/TSV grains table that records the horizontal periods.
PERIODS_TAG = "# granet periods:"

#: ``pd.read_csv`` options that parse every float exactly (correctly rounded): pandas < 3's
#: default C parser is off by an ulp on some 17-digit numbers ("0.69999999999999996" ->
#: 0.6999999999999998); pandas 3 parses exactly and deprecates the option.
EXACT_FLOATS = {"float_precision": "round_trip"} if int(pd.__version__.split(".")[0]) < 3 else {}


def read_periods(path):
    """Periods from a leading ``# granet periods: L1 [L2]`` comment, or None.

    Raises :class:`FormatError` when the comment is there but not numbers.
    """
    with open(path, encoding="utf-8", errors="replace") as fh:
        for k in range(1, 6):
            line = fh.readline()
            if line.startswith(PERIODS_TAG):
                text = line[len(PERIODS_TAG):].split()
                try:
                    per = [float(v) for v in text]
                except ValueError:
                    per = []
                if not per or not all(v > 0 for v in per):
                    raise FormatError(f"{str(path)!r} line {k}: periods must be positive numbers "
                                      f"(inf for an open axis), got {' '.join(text)!r}")
                return per
            if not line.startswith("#"):
                return None
    return None


def where(source, line=None, row=None):
    """Human-readable location: ``'file.csv' line 12`` / ``contacts row 3``."""
    if source is None:
        return "" if row is None else f"row {row}"
    out = f"{str(source)!r}"
    if line is not None:
        out += f" line {int(line)}"
    elif row is not None:
        out += f" row {row}"
    return out


def fail(message, source=None, line=None, row=None):
    """Raise :class:`FormatError` (a file is known) or :class:`InputError` (a table was given)."""
    loc = where(source, line, row)
    text = f"{loc}: {message}" if loc else message
    if source is not None:
        raise FormatError(text)
    raise InputError(text)


def line_of(df, label):
    """File line of the row with index ``label`` (None when the table does not come from a file)."""
    off = df.attrs.get("line_offset")
    if off is None:
        return None
    try:
        return int(off) + int(label)
    except (TypeError, ValueError):
        return None


def _lead_lines(path, comment, start=0):
    """Lines to skip (``start`` plus leading blank/comment lines) and the first content line (text)."""
    skip = 0
    with open(path, "r", errors="replace") as fh:
        for raw in fh:
            if skip < start:
                skip += 1
                continue
            s = raw.strip()
            if s == "" or (comment and s.startswith(comment)):
                skip += 1
                continue
            return skip, s
    return skip, None


def _is_number(tok):
    try:
        float(tok)
        return True
    except ValueError:
        return False


def sniff(path, delimiter=None, header="auto", comment="#", start=0, trailing=False):
    """Delimiter (or ``r"\\s+"``), whether the first content line is a header, lines to skip."""
    skip, first = _lead_lines(path, comment, start)
    if first is None:
        raise FormatError(f"{str(path)!r}: the file is empty" + (f" after line {start}" if start else ""))
    if delimiter is None:
        for d in (",", "\t", ";"):
            if d in first:
                delimiter = d
                break
        else:
            delimiter = r"\s+"
    if trailing and comment in first:
        first = first[:first.index(comment)].strip()
    toks = first.split() if delimiter == r"\s+" else [t.strip() for t in first.split(delimiter)]
    if header == "auto":
        header = not all(_is_number(t) for t in toks if t != "")
    return delimiter, bool(header), skip, len(toks)


def _start_line(header, skiprows):
    """(lines skipped before sniffing, header flag) from ``header`` (a 1-based line number,
    True/False/"auto") and ``skiprows`` (lines skipped at the top)."""
    if not isinstance(skiprows, (int, np.integer)) or isinstance(skiprows, bool) or skiprows < 0:
        raise InputError(f"skiprows must be a number of lines >= 0, got {skiprows!r}")
    if isinstance(header, (int, np.integer)) and not isinstance(header, bool):
        if header < 1:
            raise InputError(f"header= is the 1-based line number of the header line, got {header}")
        if skiprows:
            raise InputError("give header= (the header's line number) or skiprows=, not both")
        return int(header) - 1, True
    if header not in ("auto", True, False):
        raise InputError(f"header must be 'auto', True, False or a line number, got {header!r}")
    return int(skiprows), header


def content_lines(path, comment="#"):
    """``(bytes, lines, starts, ends)``: the file, the 1-based numbers of its lines that are neither
    blank nor comments, and the byte span of every line (vectorised, no loop per line)."""
    data = Path(path).read_bytes()
    if data.startswith(b"\xef\xbb\xbf"):
        data = b"   " + data[3:]
    a = np.frombuffer(data, np.uint8)
    nl = np.flatnonzero(a == 10)
    starts = np.r_[0, nl + 1]
    ends = np.r_[nl, len(a)]
    keep = starts < len(a)
    starts, ends = starts[keep], ends[keep]
    pos = np.r_[np.flatnonzero(~np.isin(a, (9, 10, 13, 32))), len(a)]  # non-blank bytes, sentinel
    k = pos[np.searchsorted(pos, starts)]          # first non-blank byte at or after each line start
    ok = k < ends
    if comment:
        ok &= np.r_[a, 0][k] != ord(comment[0])
    return data, np.flatnonzero(ok) + 1, starts, ends


def _comment_lines(path, comment):
    """1-based numbers of the lines whose first non-blank character is ``comment`` (vectorised)."""
    data = Path(path).read_bytes()
    a = np.frombuffer(data, np.uint8)
    nl = np.flatnonzero(a == 10)
    starts = np.r_[0, nl + 1]
    starts = starts[starts < len(a)]
    ends = np.r_[nl, len(a)][: len(starts)]
    pos = np.r_[np.flatnonzero(~np.isin(a, (9, 10, 13, 32))), len(a)]
    k = pos[np.searchsorted(pos, starts)]
    return np.flatnonzero((k < ends) & (np.r_[a, 0][k] == ord(comment[0]))) + 1


def _data_lines(path, first, comment):
    """1-based file lines of the data rows from line ``first`` on (blank and comment lines left out)."""
    lines = content_lines(path, comment)[1]
    return lines[lines >= first]


def _comment_below(path, line, comment):
    """Whether ``comment`` occurs at or after the 1-based ``line`` (memory-mapped, no copy)."""
    with open(path, "rb") as fh, mmap.mmap(fh.fileno(), 0, access=mmap.ACCESS_READ) as mm:
        pos = 0
        for _ in range(line - 1):
            pos = mm.find(b"\n", pos) + 1
            if pos == 0:
                return False
        return mm.find(comment.encode(), pos) >= 0


def _check_first_row(path, delim, comment, skip, ntok, trailing=False):
    """The first row after a header has the header's field count (pandas would otherwise take
    the extra leading fields for an index, or drop them)."""
    line, text = _lead_lines(path, comment, skip + 1)
    if text is None:
        return
    if trailing and comment in text:
        text = text[:text.index(comment)].strip()
    n = len(text.split()) if delim == r"\s+" else len(next(csv.reader([text], delimiter=delim)))
    if n > ntok:
        _, head = _lead_lines(path, comment, skip)
        block = ""
        if re.fullmatch(r"\d+(\s+[A-Za-z_]\w*)*", head or ""):
            block = f"; line {skip + 1} looks like the row count of a block: read it with block=0"
        raise FormatError(f"{str(path)!r} line {line + 1}: expected {ntok} fields (as the header on line "
                          f"{skip + 1}), found {n} (wrong column count; if line {skip + 1} is not the "
                          "table's header, pass skiprows=<lines above the table> or header=<line number "
                          f"of the header>{block})")


def read_delimited(path, delimiter=None, header="auto", comment=None, names=None, skiprows=0, nrows=None):
    """Read a delimited text table with pandas' C parser; errors name the file and line.

    Parameters
    ----------
    header : "auto", bool or int
        ``"auto"``: the first content line is a header unless it is all
        numbers; an int is the 1-based file line of the header (lines
        above it are skipped, whatever they hold).
    comment : str, None or False
        ``None`` (default): lines whose first non-blank character is ``#``
        are comments, skipped anywhere (a ``#`` inside a row is data, e.g.
        a colour ``#ff0000``). A character: lines starting with it are
        skipped and text after it on a data line is ignored too. ``False``:
        no comments.
    skiprows : int
        File lines skipped at the top before anything else (e.g. a
        parameter line).
    nrows : int, optional
        Read at most this many data rows.

    Returns
    -------
    df : DataFrame
        Columns are the header names (stripped) or ``0 … k-1``; blank and
        comment lines are dropped; ``df.attrs`` holds ``source`` and
        ``line_offset`` such that the file line of the row labelled ``k`` is
        ``line_offset + k``.
    """
    path = Path(path)
    if not path.is_file():
        raise FormatError(f"{str(path)!r}: no such file")
    start, header = _start_line(header, skiprows)
    trailing = bool(comment)
    comment = "#" if comment is None else (comment or None)
    delim, has_header, skip, ntok = sniff(path, delimiter, header, comment, start, trailing)
    # Without comments below the skipped lines (the usual big file), blank lines come back as
    # NaN rows and row labels stay file lines; with comments (or a block) pandas skips both
    # kinds and the file lines are found by a vectorised scan.
    mapped = nrows is not None or bool(comment and _comment_below(path, skip + 1, comment))
    rows_skipped = skip
    if mapped and comment and not trailing:  # whole-line comments: skip exactly those lines
        below = _comment_lines(path, comment)
        rows_skipped = np.r_[np.arange(skip), below[below > skip] - 1].tolist()
    kw = dict(sep=delim, skiprows=rows_skipped, skip_blank_lines=mapped, engine="c",
              comment=comment if mapped and trailing else None, nrows=nrows, index_col=False,
              **EXACT_FLOATS)
    if has_header:
        kw["header"] = 0
    else:
        kw["header"] = None
    if names is not None:
        kw["names"] = names
        kw["header"] = 0 if has_header else None
    first_data = skip + (2 if has_header else 1)
    if has_header and names is None:
        _check_first_row(path, delim, comment, skip, ntok, trailing)
        _check_header(path, delim, skip)
    # index_col=False: a first data row longer than the header must not turn column 1 into the index
    kw["index_col"] = False
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", pd.errors.ParserWarning)
            df = pd.read_csv(path, **kw)
    except pd.errors.ParserWarning:
        first = skip + (2 if has_header else 1)
        raise FormatError(f"{str(path)!r} line {first}: more fields than the {ntok} columns of the "
                          "header (wrong column count)") from None
    except pd.errors.ParserError as exc:
        msg = str(exc)
        m = re.search(r"Expected (\d+) fields in line (\d+), saw (\d+)", msg)
        if m:
            exp, line, saw = int(m.group(1)), int(m.group(2)), int(m.group(3))
            if mapped:  # pandas counts the lines it kept; name the file line
                lines = _data_lines(path, first_data, comment)
                line = int(lines[min(max(line - first_data, 0), len(lines) - 1)])
            hint = ""
            if line <= first_data + 1:
                hint = (f"; if line {skip + 1} is not the table's first line (header), pass "
                        "skiprows=<lines above the table> or header=<line number of the header>")
            raise FormatError(f"{str(path)!r} line {line}: expected {exp} fields, found {saw} "
                              f"(wrong column count{hint})") from None
        raise FormatError(f"{str(path)!r}: cannot parse the table ({msg})") from None
    except (UnicodeDecodeError, ValueError, pd.errors.ParserWarning) as exc:
        raise FormatError(f"{str(path)!r}: cannot parse the table ({exc})") from None
    if has_header and names is None:
        df.columns = [str(c).strip() for c in df.columns]
    if delim == r"\s+" and df.shape[1] and df.iloc[:, -1].isna().all() and df.shape[1] > ntok:
        df = df.iloc[:, :-1]  # trailing blank at the end of each line
    if mapped:  # blank/comment lines left out by pandas: labels keep the file lines
        df.index = pd.Index(_data_lines(path, first_data, comment)[:len(df)] - first_data)
    if not has_header and names is None and len(df) > 2 and df.shape[1] > 1:
        last = df.iloc[:, -1].isna().to_numpy()
        if not last[0] and last[1:].all():  # the first line sets the width and is the odd one
            tail = df.iloc[1].isna().to_numpy()[::-1]
            n_other = df.shape[1] - int(np.argmin(tail)) if not tail.all() else 0
            raise FormatError(f"{str(path)!r} line {skip + 1}: {df.shape[1]} fields, but the other lines "
                              f"have {n_other} (wrong column count)")
    blank = df.isna().all(axis=1).to_numpy()
    if blank.any():
        df = df[~blank]
    df = _keep_exponent_text(path, df, kw)
    df.attrs["source"] = str(path)
    df.attrs["line_offset"] = first_data
    return df


def _keep_exponent_text(path, df, kw):
    """Whole-number float columns written with an exponent (``1.23457e+06``, printf ``%g``), or
    holding values of 2**53 or more (``30.0`` beside ``9223372036854775809``), keep their text, so
    that an id column can be refused as rounded (to_numeric) or read exactly instead of read wrong."""
    cand = [k for k, c in enumerate(df.columns) if df[c].dtype.kind == "f"
            and np.all(np.mod(df[c].to_numpy()[np.isfinite(df[c].to_numpy())], 1) == 0)
            and np.isfinite(df[c].to_numpy()).any()]
    if not cand:
        return df
    raw = pd.read_csv(path, **{**kw, "usecols": cand, "dtype": str})
    raw = raw.loc[df.index] if len(raw) != len(df) else raw.set_axis(df.index)
    df = df.copy()
    for k in cand:
        col = raw.iloc[:, cand.index(k)]
        v = df[df.columns[k]].to_numpy()
        if col.str.contains(r"[eE]", regex=True, na=False).any() or np.any(np.abs(v[np.isfinite(v)]) >= 2.0 ** 53):
            df[df.columns[k]] = col.str.strip().where(col.notna(), None).to_numpy(dtype=object)
    return df


def _check_header(path, delim, skip):
    """Refuse a header naming a column twice (pandas would rename the second ``r`` to ``r.1``)."""
    with open(path, encoding="utf-8-sig", errors="replace") as fh:
        for _ in range(skip):
            fh.readline()
        head = fh.readline().strip()
    toks = head.split() if delim == r"\s+" else [t.strip().strip('"') for t in head.split(delim)]
    seen = set()
    for k, t in enumerate(toks):
        if t in seen and t != "":
            raise FormatError(f"{str(path)!r} line {skip + 1}: column {t!r} appears twice in the header "
                              f"(columns {k + 1} and {toks.index(t) + 1})")
        seen.add(t)


def integer_text(text):
    """Exact int64 values of integers written as text (vectorised, no float round trip).

    ``text`` is a Series of str. Plain integers (``-12``, ``+0012``) are checked
    against the int64 range by their digits; others (``12.0``) go through
    float64 and must be whole and below 2**53 in size (where every integer is
    exact).

    Returns
    -------
    values : ndarray of int64
    bad : int
        Position of the first refused entry, or -1.
    why : str
        ``"range"`` (beyond 64 bits), ``"fraction"`` (not a whole number or not
        finite) or ``"inexact"`` (a float of 2**53 or more); ``""`` when none.
    """
    text = text.astype(str).str.strip()
    plain = text.str.fullmatch(r"[+-]?\d+").fillna(False).to_numpy(bool)
    digits = text.str.lstrip("+-").str.lstrip("0").fillna("").to_numpy(str)
    limit = np.where(text.str.startswith("-").fillna(False).to_numpy(bool), str(2 ** 63), str(2 ** 63 - 1))
    size = np.char.str_len(digits)
    values = np.zeros(len(text), dtype=np.int64)
    over = plain & ((size > 19) | ((size == 19) & (digits > limit)))
    if over.any():
        return values, int(np.flatnonzero(over)[0]), "range"
    if plain.any():
        values[plain] = pd.to_numeric(text[plain]).to_numpy(np.int64)
    v = np.zeros(len(text))
    v[~plain] = pd.to_numeric(text[~plain], errors="coerce").to_numpy(float)
    for why, bad in (("fraction", ~np.isfinite(v) | (v != np.round(v))), ("inexact", np.abs(v) >= 2.0 ** 53)):
        bad &= ~plain
        if bad.any():
            return values, int(np.flatnonzero(bad)[0]), why
    values[~plain] = v[~plain].astype(np.int64)
    return values, -1, ""


def to_numeric(df, col, what, integer=False, source=None, required=True):
    """Column ``col`` of ``df`` as a float64 (or int64) array; names the first bad row's line.

    Missing values (a truncated line, an empty field) and non-numeric text
    raise :class:`FormatError` (file known) or :class:`InputError`.
    """
    s = df[col]
    if source is None:
        source = df.attrs.get("source")
    if s.dtype.kind in "biuf":
        v = s.to_numpy()
    elif integer and s.dtype.kind == "O" and s.map(type).eq(int).all():
        v = np.array(s.tolist(), dtype=object)  # Python ints: keep them exact, check the range below
        big = np.array([not -2 ** 63 <= int(t) < 2 ** 63 for t in v], dtype=bool)
        if big.any():
            k = int(np.flatnonzero(big)[0])
            fail(f"{what} ({col!r}) {v[k]} does not fit a 64-bit signed integer", source,
                 line_of(df, df.index[k]), df.index[k])
        v = v.astype(np.int64)
    else:
        if integer:
            text = s.astype(str).str.strip()
            expo = (text.str.contains(r"^[-+]?[0-9.]+[eE][-+]?[0-9]+$", regex=True) & s.notna()).to_numpy()
            if expo.any():
                k = int(np.flatnonzero(expo)[0])
                lab = df.index[k]
                fail(f"{what} ({col!r}) {text.iloc[k]!r} is written with an exponent, so it may be "
                     "rounded; write ids as plain integers", source, line_of(df, lab), lab)
        v = pd.to_numeric(s, errors="coerce").to_numpy()
        bad = np.isnan(v) & s.notna().to_numpy()
        if bad.any():
            k = int(np.flatnonzero(bad)[0])
            lab = df.index[k]
            fail(f"{what} ({col!r}) is not a number: {s.iloc[k]!r}", source, line_of(df, lab), lab)
    if v.dtype.kind == "b":
        v = v.astype(np.int64)
    if v.dtype.kind == "u" and v.size and v.max() > np.iinfo(np.int64).max:
        k = int(np.argmax(v))
        fail(f"{what} ({col!r}) {v[k]} does not fit a 64-bit signed integer", source,
             line_of(df, df.index[k]), df.index[k])
    if v.dtype.kind == "f":
        nan = np.isnan(v)
        if nan.any() and required:
            k = int(np.flatnonzero(nan)[0])
            lab = df.index[k]
            fail(f"{what} ({col!r}) is missing or NaN (truncated line?)", source, line_of(df, lab), lab)
    if integer and s.dtype.kind == "O" and v.dtype.kind == "f" and s.map(type).eq(str).all():
        exact, k, why = integer_text(s)  # e.g. "30.0" beside "9223372036854775808": not via float
        if why:
            lab = df.index[k]
            text = s.iloc[k].strip()
            fail({"range": f"{what} ({col!r}) {text} does not fit a 64-bit signed integer",
                  "fraction": f"{what} ({col!r}) must be an integer, got {text!r}",
                  "inexact": f"{what} ({col!r}) is too large to be an exact id: {text!r}"}[why],
                 source, line_of(df, lab), lab)
        v = exact
    if integer:
        if v.dtype.kind == "f":
            fin = np.isfinite(v)
            frac = fin & (v != np.round(v))
            if frac.any():
                k = int(np.flatnonzero(frac)[0])
                lab = df.index[k]
                fail(f"{what} ({col!r}) must be an integer, got {float(v[k])!r}", source, line_of(df, lab), lab)
            if np.any(np.abs(v[fin]) >= 2.0 ** 53):
                k = int(np.flatnonzero(fin & (np.abs(v) >= 2.0 ** 53))[0])
                fail(f"{what} ({col!r}) is too large to be an exact id: {float(v[k])!r}", source,
                     line_of(df, df.index[k]), df.index[k])
            v = v.astype(np.int64)
        else:
            v = v.astype(np.int64, copy=False)
    else:
        v = v.astype(np.float64, copy=False)
    return v


def usual_mode(directory=False):
    """The mode a plain ``open``/``mkdir`` would give under the current umask
    (mkstemp/mkdtemp make private 0600/0700 entries)."""
    mask = os.umask(0)
    os.umask(mask)
    return (0o777 if directory else 0o666) & ~mask


#: Temporary entries are named ``.<target>.<pid>-<random>.tmp`` beside their target.
_TMP = re.compile(r"^\.(?P<target>.+)\.(?P<pid>\d+)-[A-Za-z0-9_]+\.tmp$")
#: A temporary entry without a live owner process counts as stale after this many seconds
#: when its owner cannot be told (another host on a shared file system, an old naming).
STALE_AFTER = 24 * 3600


def temp_prefix(target):
    """Prefix of the temporary entries made for ``target`` by this process."""
    return f".{Path(target).name}.{os.getpid()}-"


def _alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OSError):
        return True  # exists (another user's) or cannot tell: keep it
    return True


def clean_stale(target):
    """Remove temporary files/folders that killed earlier writes of ``target`` left beside it.

    An entry ``.<name>.<pid>-<random>.tmp`` is stale when process ``pid`` no
    longer runs on this machine (or, for entries of the older
    ``.<name>.<random>.tmp`` naming, when it is more than a day old); a
    concurrent writer's live entry is never touched. Returns the removed paths.
    """
    import shutil
    import time

    target = Path(target)
    folder = target.parent if str(target.parent) else Path(".")
    removed = []
    try:
        entries = list(folder.iterdir())
    except OSError:
        return removed
    for e in entries:
        name = e.name
        if not (name.startswith(f".{target.name}.") and name.endswith((".tmp", ".old"))):
            continue
        m = _TMP.match(name)
        if m and m.group("target") == target.name:
            stale = int(m.group("pid")) != os.getpid() and not _alive(int(m.group("pid")))
        else:
            try:
                stale = time.time() - e.lstat().st_mtime > STALE_AFTER
            except OSError:
                continue
        if stale:
            if e.is_dir() and not e.is_symlink():
                shutil.rmtree(e, ignore_errors=True)
            else:
                with contextlib.suppress(OSError):
                    e.unlink()
            removed.append(e)
    return removed


@contextlib.contextmanager
def atomic_path(path):
    """Yield a temporary path in the target's folder; on success it replaces ``path`` atomically.

    On any error the temporary file is removed and ``path`` is left as it was.
    Temporary files left by killed earlier runs are removed first
    (:func:`clean_stale`).
    """
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise InputError(f"cannot write {str(path)!r}: folder {str(folder)!r} does not exist")
    clean_stale(path)
    fd, tmp = tempfile.mkstemp(prefix=temp_prefix(path), suffix=".tmp", dir=folder)
    os.close(fd)
    try:
        yield Path(tmp)
        os.chmod(tmp, usual_mode())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
