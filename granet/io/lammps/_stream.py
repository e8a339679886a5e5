"""The stream of a LAMMPS/LIGGGHTS text dump: its snapshots (timestep headers) and the ATOMS or
ENTRIES block of one snapshot as a DataFrame, from plain or gzipped files.

What the columns mean is the readers' business (:mod:`granet.io.lammps._atoms`,
:mod:`granet.io.lammps._contacts`, :mod:`granet.io.lammps._walls`); this module knows only the
dump's layout."""

import contextlib
import gzip
import mmap
import re
import shutil
import tempfile
import threading
import zlib
from pathlib import Path

import numpy as np
import pandas as pd

from ..._errors import FormatError, InputError
from .._common import EXACT_FLOATS, integer_text

__all__ = ["snapshots", "is_gzip"]


class Snapshot:
    """One timestep of a dump: header facts and where its data lines are."""

    __slots__ = ("timestep", "count", "kind", "columns", "bounds", "bflags", "tilt", "data_offset",
                 "data_line")

    def periods(self, dim):
        """Periods of the horizontal axes (inf where not periodic); None for a tilted box."""
        if self.tilt is not None and np.any(self.tilt != 0):
            return None
        lengths = self.bounds[:, 1] - self.bounds[:, 0]
        per = [float(lengths[a]) if self.bflags[a] == "pp" else np.inf for a in range(dim - 1)]
        return per if np.isfinite(per).any() else None


def _readline(mm, pos):
    end = mm.find(b"\n", pos)
    if end < 0:
        end = len(mm)
    return mm[pos:end].decode("ascii", "replace").strip(), end + 1


_SNAP_CACHE = {}


def snapshots(path):
    """All snapshots of a LAMMPS/LIGGGHTS text dump (header only; data is read on demand).

    The index of the last few files is kept (keyed by path, size and modification time), so reading
    frame after frame of one dump seeks to each instead of rescanning the file.

    Returns
    -------
    list of Snapshot
        ``.timestep``, ``.count`` (atoms or entries), ``.kind`` (``"ATOMS"`` or
        ``"ENTRIES"``), ``.columns``, ``.bounds`` (3, 2) box bounds with any
        tilt removed, ``.bflags``, ``.tilt`` (xy, xz, yz) or None.
    """
    path = Path(path)
    if not path.is_file():
        raise FormatError(f"{str(path)!r}: no such file")
    st = path.stat()
    key = (str(path.resolve()), st.st_mtime_ns, st.st_size)
    if key not in _SNAP_CACHE:
        if len(_SNAP_CACHE) >= 8:
            _SNAP_CACHE.pop(next(iter(_SNAP_CACHE), None), None)  # (another thread may have)
        _SNAP_CACHE[key] = _scan(path)
    return list(_SNAP_CACHE[key])


def _scan(path):
    out = []
    with _bytes(path) as mm:
        buf = None
        try:
            at = mm.find(b"ITEM: TIMESTEP")
            if at < 0 or mm[:at].strip() not in (b"", b"\xef\xbb\xbf"):  # a UTF-8 BOM may lead
                raise FormatError(f"{str(path)!r} line 1: not a LAMMPS dump (it must start with 'ITEM: TIMESTEP')")
            buf = np.frombuffer(mm, dtype=np.uint8)
            line = 1 + int(np.count_nonzero(buf[:at] == 10))
            # every "ITEM: TIMESTEP", by the C search of the map (no array the size of the file:
            # the memory of an index stays that of the headers, whatever the size of the dump)
            key, starts, p = b"ITEM: TIMESTEP", [], at
            while p >= 0:
                starts.append(p)
                p = mm.find(key, p + 1)
            starts = np.array(starts + [len(mm)], dtype=np.int64)
            while at >= 0:
                snap = _header(mm, at, path, line)
                k = int(np.searchsorted(starts, snap.data_offset))
                nxt = int(starts[k]) if starts[k] < len(mm) else -1
                stop = len(mm) if nxt < 0 else nxt
                newlines = int(np.count_nonzero(buf[snap.data_offset:stop] == 10))
                end, trailing = stop, 0  # ignore trailing blank space (and a missing final newline)
                while end > snap.data_offset and buf[end - 1] in (9, 10, 13, 32):
                    trailing += buf[end - 1] == 10
                    end -= 1
                nlines = 0 if end == snap.data_offset else newlines - int(trailing) + 1
                if nlines < snap.count:
                    raise FormatError(f"{str(path)!r} line {snap.data_line + nlines}: timestep {snap.timestep} "
                                      f"announces {snap.count} {snap.kind.lower()} but has only {nlines} lines "
                                      "(truncated file?)")
                if nlines > snap.count:
                    raise FormatError(f"{str(path)!r} line {snap.data_line + snap.count}: timestep "
                                      f"{snap.timestep} has {nlines} data lines, more than the {snap.count} "
                                      "announced")
                out.append(snap)
                line = snap.data_line + newlines
                at = nxt
        finally:
            buf = None  # release the exported buffer before closing the map
    return out


def is_gzip(path):
    """True when ``path`` starts with the gzip magic bytes (``dump custom/gz``, ``gzip``)."""
    with open(path, "rb") as fh:
        return fh.read(2) == b"\x1f\x8b"


#: decompressed .gz files: key -> (temporary file, read-only map of it), the last _GZ_KEEP kept
_GZ_CACHE = {}
_GZ_KEEP = 4
_GZ_LOCK = threading.Lock()


def _gunzip_file(path):
    """``(temporary file, its memory map)`` holding a gzip file's decompressed content.

    Decompressed in chunks to a temporary file on disk and mapped, so that a large ``.gz`` dump
    costs disk, not memory (a frame is then read from the map like a plain dump); the last
    ``_GZ_KEEP`` files are kept (readers revisit a grains and a contacts file in turn).
    """
    st = Path(path).stat()
    key = (str(Path(path).resolve()), st.st_mtime_ns, st.st_size)
    with _GZ_LOCK:
        hit = _GZ_CACHE.get(key)
        if hit is not None:
            return hit
        tmp = tempfile.NamedTemporaryFile(prefix="granet-", suffix=".dump")
        try:
            with gzip.open(path, "rb") as fh:
                shutil.copyfileobj(fh, tmp, 1 << 20)
            tmp.flush()
        except (OSError, EOFError, zlib.error) as exc:
            tmp.close()
            raise FormatError(f"{str(path)!r}: not a readable gzip file ({exc})") from None
        mm = mmap.mmap(tmp.fileno(), 0, access=mmap.ACCESS_READ) if tmp.tell() else b""
        while len(_GZ_CACHE) >= _GZ_KEEP:   # the oldest goes (its map stays valid while used)
            old_tmp, _ = _GZ_CACHE.pop(next(iter(_GZ_CACHE)))
            old_tmp.close()
        _GZ_CACHE[key] = hit = (tmp, mm)
        return hit


def _gunzip(path):
    """The decompressed content of a gzip file, as a read-only map (see :func:`_gunzip_file`)."""
    return _gunzip_file(path)[1]


@contextlib.contextmanager
def _bytes(path):
    """The file's bytes: a read-only memory map, or the decompressed content of a .gz file."""
    if Path(path).stat().st_size == 0:
        raise FormatError(f"{str(path)!r}: the file is empty")
    if is_gzip(path):
        data = _gunzip(path)
        if not data:
            raise FormatError(f"{str(path)!r}: the file is empty")
        yield data
        return
    with open(path, "rb") as fh:
        mm = mmap.mmap(fh.fileno(), 0, access=mmap.ACCESS_READ)
        try:
            yield mm
        finally:
            mm.close()


@contextlib.contextmanager
def _stream(path, offset):
    """A binary stream positioned at ``offset`` (of the decompressed content for .gz)."""
    if is_gzip(path):
        tmp, _ = _gunzip_file(path)
        with open(tmp.name, "rb") as fh:   # the decompressed copy, read from offset like a dump
            fh.seek(offset)
            yield fh
        return
    with open(path, "rb") as fh:
        fh.seek(offset)
        yield fh


def _header(mm, at, path, line_no):
    s = Snapshot()
    pos = at
    _, pos = _readline(mm, pos)
    text, pos = _readline(mm, pos)
    ln = line_no + 1
    try:
        s.timestep = int(text.split()[0])
    except (ValueError, IndexError):
        raise FormatError(f"{str(path)!r} line {ln}: timestep {text!r} is not an integer") from None
    item, pos = _readline(mm, pos)
    ln += 1
    m = re.match(r"ITEM: NUMBER OF (ATOMS|ENTRIES)", item)
    if not m:
        raise FormatError(f"{str(path)!r} line {ln}: expected 'ITEM: NUMBER OF ATOMS/ENTRIES', got {item!r}")
    text, pos = _readline(mm, pos)
    ln += 1
    try:
        s.count = int(text)
    except ValueError:
        raise FormatError(f"{str(path)!r} line {ln}: count {text!r} is not an integer") from None
    item, pos = _readline(mm, pos)
    ln += 1
    if not item.startswith("ITEM: BOX BOUNDS"):
        raise FormatError(f"{str(path)!r} line {ln}: expected 'ITEM: BOX BOUNDS', got {item!r}")
    words = item.split()[3:]
    tilt = "xy" in words
    s.bflags = [w for w in words if w not in ("xy", "xz", "yz")] + ["pp"] * 3
    s.bflags = s.bflags[:3]
    rows = []
    for _ in range(3):
        text, pos = _readline(mm, pos)
        ln += 1
        try:
            vals = [float(v) for v in text.split()]
        except ValueError:
            vals = []
        if len(vals) != (3 if tilt else 2):
            raise FormatError(f"{str(path)!r} line {ln}: box bounds line {text!r} should hold "
                              f"{3 if tilt else 2} numbers")
        rows.append(vals)
    b = np.array(rows)
    if tilt:
        xy, xz, yz = b[0, 2], b[1, 2], b[2, 2]
        s.tilt = np.array([xy, xz, yz])
        lo = b[:, 0].copy()
        hi = b[:, 1].copy()
        lo[0] -= min(0.0, xy, xz, xy + xz)
        hi[0] -= max(0.0, xy, xz, xy + xz)
        lo[1] -= min(0.0, yz)
        hi[1] -= max(0.0, yz)
        s.bounds = np.column_stack([lo, hi])
    else:
        s.tilt = None
        s.bounds = b[:, :2]
    item, pos = _readline(mm, pos)
    ln += 1
    m = re.match(r"ITEM: (ATOMS|ENTRIES)\s*(.*)", item)
    if not m:
        raise FormatError(f"{str(path)!r} line {ln}: expected 'ITEM: ATOMS ...' or 'ITEM: ENTRIES ...', got {item!r}")
    s.kind = m.group(1)
    s.columns = m.group(2).split()
    if not s.columns:
        raise FormatError(f"{str(path)!r} line {ln}: the {s.kind} line names no columns")
    if len(set(s.columns)) != len(s.columns):
        raise FormatError(f"{str(path)!r} line {ln}: a column name is repeated in {s.columns}")
    s.data_offset = pos
    s.data_line = ln + 1
    return s


def _constant(v):
    return v.size == 0 or bool(np.ptp(v) == 0)


def _pick(snaps, timestep, path):
    if timestep is None or timestep == "last":
        return snaps[-1]
    if timestep == "first":
        return snaps[0]
    for s in snaps:
        if s.timestep == timestep:
            return s
    have = [s.timestep for s in snaps]
    raise InputError(f"{str(path)!r} has no timestep {timestep!r}; it has {have[:10]}"
                     f"{' …' if len(have) > 10 else ''}")


def _missing_value(path, snap, k):
    """Why data line ``k`` of a snapshot has a missing value: too few fields, or a 'nan' written."""
    with _stream(path, snap.data_offset) as fh:
        for _ in range(k):
            fh.readline()
        line = fh.readline()
    toks = (line.decode("ascii", "replace") if isinstance(line, bytes) else line).split()
    if len(toks) < len(snap.columns):
        return (f"fewer values than the {len(snap.columns)} columns {snap.columns} (truncated line? "
                f"it has {len(toks)})")
    c = next((c for c, t in zip(snap.columns, toks) if t.lower() in ("nan", "-nan", "+nan")), snap.columns[0])
    return f"column {c!r} is {toks[snap.columns.index(c)]!r}, not a number"


def _data(path, snap):
    """The data lines of one snapshot as a DataFrame (pandas C parser)."""
    with _stream(path, snap.data_offset) as fh:
        try:
            # one spare column catches lines with more values than the header names
            df = pd.read_csv(fh, sep=r"\s+", header=None, nrows=snap.count, engine="c",
                             names=[*snap.columns, "\0extra"], index_col=False, skip_blank_lines=False,
                             **EXACT_FLOATS)
        except pd.errors.ParserError as exc:
            m = re.search(r"line (\d+)", str(exc))
            line = snap.data_line + int(m.group(1)) - 1 if m else snap.data_line
            raise FormatError(f"{str(path)!r} line {line}: wrong number of columns for "
                              f"{snap.columns} ({exc})") from None
        except pd.errors.EmptyDataError:
            df = pd.DataFrame(columns=snap.columns)
    if len(df) != snap.count:
        raise FormatError(f"{str(path)!r} line {snap.data_line + len(df)}: timestep {snap.timestep} "
                          f"has {len(df)} data lines, {snap.count} announced (truncated?)")
    extra = df.pop("\0extra").notna().to_numpy() if "\0extra" in df.columns else np.zeros(len(df), bool)
    if extra.any():
        k = int(np.flatnonzero(extra)[0])
        raise FormatError(f"{str(path)!r} line {snap.data_line + k}: more values than the "
                          f"{len(snap.columns)} columns {snap.columns}")
    short = df.isna().any(axis=1).to_numpy()
    if short.any():
        k = int(np.flatnonzero(short)[0])
        raise FormatError(f"{str(path)!r} line {snap.data_line + k}: {_missing_value(path, snap, k)}")
    df.attrs = {"source": str(path), "line_offset": snap.data_line, "timestep": snap.timestep}
    return df


def _refuse_float_ids(df, col, path, snap):
    """Column ``col`` of atom ids as int64. Ids printed as floats (LAMMPS writes ``property/local``
    values with %g) are refused when lossy; ids beyond 64 bits are refused."""
    s = df[col]
    if s.dtype.kind == "u" and s.size and s.max() > np.iinfo(np.int64).max:
        k = int(np.argmax(s.to_numpy()))
        raise FormatError(f"{str(path)!r} line {snap.data_line + k}: atom id {s.iloc[k]} in column {col!r} "
                          "does not fit a 64-bit signed integer")
    if s.dtype.kind in "iu":
        return s.to_numpy(np.int64)
    with _stream(path, snap.data_offset) as fh:
        raw = pd.read_csv(fh, sep=r"\s+", header=None, nrows=snap.count, names=snap.columns,
                          usecols=[col], dtype=str, index_col=False)[col]
    expo = raw.str.contains(r"[eE]", regex=True).to_numpy()
    if expo.any():
        k = int(np.flatnonzero(expo)[0])
        raise FormatError(
            f"{str(path)!r} line {snap.data_line + k}: atom id {raw.iloc[k]!r} in column {col!r} is printed "
            "as a float with 6 significant digits, so ids above 999999 are rounded and cannot be matched "
            "to atoms. LAMMPS writes compute property/local values with %g; add e.g. "
            "'dump_modify <ID> format float %.0f' (or a 'format line') and rerun the dump")
    ids, k, why = integer_text(raw)
    if why:
        raise FormatError(f"{str(path)!r} line {snap.data_line + k}: atom id " + {
            "range": f"{raw.iloc[k].strip()} in column {col!r} does not fit a 64-bit signed integer",
            "fraction": f"{raw.iloc[k]!r} in column {col!r} is not an integer",
            "inexact": f"{raw.iloc[k]!r} in column {col!r} is printed as a float too large to be an exact id; "
                       "print ids as integers"}[why])
    return ids
