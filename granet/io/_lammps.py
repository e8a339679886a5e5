"""LAMMPS and LIGGGHTS text dumps: ``dump custom`` atoms and ``dump local`` contacts."""

import contextlib
import gzip
import io
import mmap
import re
import zlib
from pathlib import Path

import numpy as np
import pandas as pd

from .._errors import FormatError, InputError
from ._common import fail, to_numeric
from ._tables import check_contacts, check_grains

__all__ = ["snapshots", "read_dump_grains", "read_dump_contacts", "LIGGGHTS_KEYWORDS"]

#: LIGGGHTS ``compute pair/gran/local`` writes its keywords in this fixed order
#: whatever order the command gives them; (name, number of columns).
LIGGGHTS_KEYWORDS = (("pos", 6), ("vel", 6), ("id", 3), ("force", 3), ("force_normal", 3),
                     ("force_tangential", 3), ("torque", 3), ("history", None), ("contactArea", 1),
                     ("contactPoint", 3), ("delta", 1), ("heatFlux", 1))
LIGGGHTS_DEFAULT = ("pos", "vel", "id", "force", "torque", "history", "contactArea")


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


def snapshots(path):
    """All snapshots of a LAMMPS/LIGGGHTS text dump (header only; data is read on demand).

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
    out = []
    with _bytes(path) as mm:
        buf = None
        try:
            at = mm.find(b"ITEM: TIMESTEP")
            if at < 0 or mm[:at].strip():
                raise FormatError(f"{str(path)!r} line 1: not a LAMMPS dump (it must start with 'ITEM: TIMESTEP')")
            buf = np.frombuffer(mm, dtype=np.uint8)
            line = 1 + int(np.count_nonzero(buf[:at] == 10))
            # every "ITEM: TIMESTEP" in one vectorised pass: 'I' is rare in numeric data
            key = b"ITEM: TIMESTEP"
            starts = [int(p) for p in np.flatnonzero(buf == 73) if mm[p:p + len(key)] == key]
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


_GZ_CACHE = {}


def _gunzip(path):
    """The decompressed bytes of a gzip file (the last one is cached: readers revisit it)."""
    st = Path(path).stat()
    key = (str(Path(path).resolve()), st.st_mtime_ns, st.st_size)
    if key not in _GZ_CACHE:
        try:
            with gzip.open(path, "rb") as fh:
                data = fh.read()
        except (OSError, EOFError, zlib.error) as exc:
            raise FormatError(f"{str(path)!r}: not a readable gzip file ({exc})") from None
        _GZ_CACHE.clear()
        _GZ_CACHE[key] = data
    return _GZ_CACHE[key]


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
        yield io.BytesIO(memoryview(_gunzip(path))[offset:])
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


def _data(path, snap):
    """The data lines of one snapshot as a DataFrame (pandas C parser)."""
    with _stream(path, snap.data_offset) as fh:
        try:
            df = pd.read_csv(fh, sep=r"\s+", header=None, nrows=snap.count, engine="c",
                             names=snap.columns, index_col=False, skip_blank_lines=False)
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
    short = df.isna().any(axis=1).to_numpy()
    if short.any():
        k = int(np.flatnonzero(short)[0])
        raise FormatError(f"{str(path)!r} line {snap.data_line + k}: fewer values than the "
                          f"{len(snap.columns)} columns {snap.columns} (truncated line?)")
    df.attrs = {"source": str(path), "line_offset": snap.data_line, "timestep": snap.timestep}
    return df


_POS = {"x": ("x", "xu", "xs", "xsu"), "y": ("y", "yu", "ys", "ysu"), "z": ("z", "zu", "zs", "zsu")}


def read_dump_grains(path, timestep=None, dim=None, columns=None, log="auto"):
    """Grains from a LAMMPS/LIGGGHTS ``dump custom`` (or ``dump atom``); see :func:`granet.io.read_grains`."""
    snaps = snapshots(path)
    snap = _pick(snaps, timestep, path)
    if snap.kind != "ATOMS":
        raise FormatError(f"{str(path)!r} line {snap.data_line - 1}: this is a dump local (ENTRIES); "
                          "read it with read_contacts")
    cols = snap.columns
    run, dcmd, report = _resolve_log(path, log, cols)
    floor_flags = []
    if run is not None:
        from ._lammps_log import floor_axis, wall_spec

        meanings, log_dim, _ = _meanings(run, dcmd, cols)
        dim = dim if dim is not None else log_dim
        fixes = run.state(dcmd)[1]
        for ident, parts in wall_spec(meanings, dim).items():
            side = floor_axis(fixes[ident][1], dim or 3)
            if side == "lo" and "flag" in parts:
                floor_flags.append(parts["flag"])
                report.setdefault("on_floor", []).append(f"{parts['flag']} (contact flag of fix {ident} "
                                                         f"{fixes[ident][0]}, the lower wall)")
        report["columns"] = {c: f"{s}: {m}" for c, (s, m) in meanings.items()}
    df = _data(path, snap)
    mapping = dict(columns or {})
    out = pd.DataFrame(index=df.index)
    out.attrs = dict(df.attrs)
    idc = mapping.get("id", "id")
    if idc not in cols:
        fail(f"dump has no atom id column ('id'); columns are {cols}", path, snap.data_line - 1)
    out["id"] = df[idc]
    lo, hi = snap.bounds[:, 0], snap.bounds[:, 1]
    L = hi - lo
    scaled = {}
    for a, ax in enumerate("xyz"):
        name = mapping.get(ax)
        if name is None:
            name = next((c for c in _POS[ax] if c in cols), None)
        if name is None:
            if ax == "z":
                continue
            fail(f"dump has no {ax} coordinate column; columns are {cols}", path, snap.data_line - 1)
        if name.endswith("s") or name.endswith("su"):
            scaled[ax] = to_numeric(df, name, f"coordinate {ax}")
        else:
            out[ax] = df[name]
    if scaled:
        t = snap.tilt if snap.tilt is not None else np.zeros(3)
        xs, ys, zs = (scaled.get(a, np.zeros(len(df))) for a in "xyz")
        if "x" in scaled:
            out["x"] = lo[0] + xs * L[0] + ys * t[0] + zs * t[1]
        if "y" in scaled:
            out["y"] = lo[1] + ys * L[1] + zs * t[2]
        if "z" in scaled:
            out["z"] = lo[2] + zs * L[2]
    if dim is None:
        dim = 2 if "z" not in out.columns or _constant(to_numeric(out, "z", "coordinate z")) else 3
    if dim == 2 and "z" in out.columns:
        out = out.drop(columns="z")
    out = out[["id"] + list("xyz"[:dim])]
    rc = mapping.get("r")
    if rc is None:
        rc = "radius" if "radius" in cols else None
    if rc is not None:
        out["r"] = df[rc]
    elif "diameter" in cols:
        out["r"] = to_numeric(df, "diameter", "diameter") / 2.0
    else:
        fail(f"dump has no 'radius' or 'diameter' column; columns are {cols} (pass columns={{'r': name}})",
             path, snap.data_line - 1)
    mc = mapping.get("mass", "mass")
    if mc in cols:
        out["mass"] = df[mc]
    used = {idc, rc, mc, "diameter", *(mapping.values())} | {c for p in _POS.values() for c in p}
    for c in cols:
        if c not in used and c not in out.columns:
            out[c] = df[c]
    if floor_flags and "on_floor" not in out.columns:
        flag = np.zeros(len(df), dtype=bool)
        for c in floor_flags:
            flag |= to_numeric(df, c, c) > 0.5
        out["on_floor"] = flag
    out.attrs = dict(df.attrs)
    per = snap.periods(dim)
    if per is not None:
        out.attrs["periods"] = per
    out.attrs["box_bounds"] = snap.bounds.tolist()
    if run is not None or report:
        out.attrs["report"] = report
    return check_grains(out)


def _refuse_float_ids(df, col, path, snap):
    """LAMMPS prints per-contact ids of ``property/local`` as floats (%g): refuse when lossy."""
    s = df[col]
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
    v = pd.to_numeric(raw, errors="coerce").to_numpy()
    bad = ~np.isfinite(v) | (v != np.round(v))
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        raise FormatError(f"{str(path)!r} line {snap.data_line + k}: atom id {raw.iloc[k]!r} in column "
                          f"{col!r} is not an integer")
    return v.astype(np.int64)


def _recognise_local(cols, df, path, snap):
    """The documented pattern: property/local patom1 patom2 + pair/local [dist] fx fy fz."""
    groups = {}
    order = []
    for c in cols:
        m = re.fullmatch(r"c_(\w+)\[(\d+)\]", c)
        if m:
            if m.group(1) not in groups:
                order.append(m.group(1))
            groups.setdefault(m.group(1), []).append(c)
    named = {c.lower(): c for c in cols}
    if "patom1" in named and "patom2" in named:
        ij = (named["patom1"], named["patom2"])
        rest = [c for c in cols if c.lower() in ("fx", "fy", "fz")]
        if len(rest) == 3:
            return {"i": ij[0], "j": ij[1], "fx": rest[0], "fy": rest[1], "fz": rest[2]}
    if len(order) == 2 and len(groups[order[0]]) == 2 and len(groups[order[1]]) in (3, 4):
        a, b = groups[order[0]], groups[order[1]]
        m = {"i": a[0], "j": a[1]}
        f = b[-3:]
        if len(b) == 4 and len(df) and (pd.to_numeric(df[b[0]], errors="coerce") < 0).any():
            raise FormatError(f"{str(path)!r} line {snap.data_line - 1}: column {b[0]} has negative values, "
                              "so it is not pair/local 'dist'; pass columns= to say what each column means")
        m.update(fx=f[0], fy=f[1], fz=f[2])
        if len(b) == 4:
            m["dist"] = b[0]
        return m
    raise FormatError(
        f"{str(path)!r} line {snap.data_line - 1}: cannot tell which columns of {cols} are the two atom ids "
        "and the force. granet recognises 'compute A all property/local patom1 patom2' followed by "
        "'compute B all pair/local dist fx fy fz' (or 'fx fy fz') dumped as c_A[1] c_A[2] c_B[1] ...; "
        "otherwise pass log= (the run's log.lammps or input script, whose compute commands say what "
        "each column is) or columns={'i': ..., 'j': ..., 'fx': ..., 'fy': ..., 'fz': ...}")


def _liggghts_map(cols, keywords, path, snap):
    keys = [k for k, _ in LIGGGHTS_KEYWORDS if k in set(keywords)]
    unknown = set(keywords) - {k for k, _ in LIGGGHTS_KEYWORDS}
    if unknown:
        raise InputError(f"unknown pair/gran/local keywords {sorted(unknown)}")
    fixed = sum(n for k, n in LIGGGHTS_KEYWORDS if k in keys and n is not None)
    hist = len(cols) - fixed if "history" in keys else 0
    if hist < 0 or (hist and "history" not in keys) or ("history" not in keys and len(cols) != fixed):
        raise FormatError(f"{str(path)!r} line {snap.data_line - 1}: {len(cols)} columns do not fit the "
                          f"pair/gran/local keywords {keys} ({fixed} columns + history)")
    pos = 0
    where = {}
    for k, n in LIGGGHTS_KEYWORDS:
        if k not in keys:
            continue
        n = hist if n is None else n
        where[k] = cols[pos:pos + n]
        pos += n
    if "id" not in where:
        raise InputError("pair/gran/local output without the 'id' keyword has no particle ids")
    m = {"i": where["id"][0], "j": where["id"][1], "periodic": where["id"][2]}
    if "force" in where:
        m.update(fx=where["force"][0], fy=where["force"][1], fz=where["force"][2])
    elif "force_normal" in where:
        m.update(fx=where["force_normal"][0], fy=where["force_normal"][1], fz=where["force_normal"][2])
    if "pos" in where:
        p = where["pos"]
        m.update(_x1=p[0], _y1=p[1], _z1=p[2], _x2=p[3], _y2=p[4], _z2=p[5])
    if "contactPoint" in where:
        m.update(cx=where["contactPoint"][0], cy=where["contactPoint"][1], cz=where["contactPoint"][2])
    return m


#: Normal-form contact columns a user column map may name (``columns=``).
CONTACT_KEYS = ("i", "j", "fx", "fy", "fz", "fn", "ft", "nx", "ny", "nz", "cx", "cy", "cz",
                "bx", "by", "bz", "dist", "periodic")
_FORCE = ("fx", "fy", "fz")


def _user_spec(columns, cols, force_on):
    """``{name: [(sign, column)]}`` from a user column map (a list of columns is their sum)."""
    spec = {}
    for key, val in dict(columns).items():
        if key not in CONTACT_KEYS:
            raise InputError(f"columns= names {key!r}, which granet does not use; the contact columns "
                             f"it reads are {', '.join(CONTACT_KEYS)}")
        parts = list(val) if isinstance(val, (list, tuple)) else [val]
        if not parts:
            raise InputError(f"columns={{{key!r}: []}} names no column")
        if key in ("i", "j") and len(parts) != 1:
            raise InputError(f"the atom ids ({key!r}) are one column, not a sum of {parts}")
        names = []
        for v in parts:
            if v not in cols:
                if isinstance(v, (int, np.integer)) and 0 <= v < len(cols):
                    v = cols[v]
                else:
                    raise InputError(f"column {v!r} (for {key!r}) is not in the dump; columns are {cols}")
            names.append(v)
        sign = -1.0 if key in _FORCE and force_on == "i" else 1.0
        spec[key] = [(sign, c) for c in names]
    return spec


def _legacy_spec(m, force_on):
    """The spec of the name-to-column maps of :func:`_recognise_local` / :func:`_liggghts_map`."""
    sign = -1.0 if force_on == "i" else 1.0
    spec = {}
    for key, col in m.items():
        if key.startswith("_"):
            continue
        spec[key] = [(sign if key in _FORCE else 1.0, col)]
    if "_x1" in m:
        for a in "xyz":
            spec["b" + a] = [(1.0, m[f"_{a}2"]), (-1.0, m[f"_{a}1"])]
    return spec


def _expression(parts):
    terms = " + ".join(c for _, c in parts)
    if all(sg < 0 for sg, _ in parts):
        return f"-({terms})" if len(parts) > 1 else f"-{terms}"
    return " ".join(("- " if sg < 0 else ("+ " if k else "")) + c for k, (sg, c) in enumerate(parts))


def _evaluate(df, parts):
    v = np.zeros(len(df))
    for sign, col in parts:
        v = v + sign * to_numeric(df, col, col)
    return v


def _resolve_log(path, log, cols):
    """(RunLog or None, the dump command or None, report notes) for a dump file."""
    from ._lammps_log import find_log, read_log

    if log is None or log is False:
        return None, None, {}
    explicit = not (isinstance(log, str) and log == "auto")
    where_ = Path(log) if explicit else find_log(path)
    if where_ is None:
        return None, None, {}
    run = read_log(where_)
    dump = run.dump_for(path, cols)
    if dump is None and not explicit:
        return None, None, {"log_ignored": f"{str(where_)!r} has no dump command writing "
                                           f"{Path(path).name!r} or these columns"}
    rep = {"log": str(where_)}
    if dump is not None:
        rep["dump_command"] = f"{dump['text']} ... (line {dump['line']} of {where_.name})"
    return run, dump, rep


def _meanings(run, dump, cols):
    from ._lammps_log import column_meanings

    computes, fixes, pair, dimension = run.state(dump)
    return column_meanings(cols, computes, fixes, pair), dimension, pair


def _check_force_parts(spec, dim, path, line):
    have = [k for k in _FORCE if k in spec]
    if not have:
        return
    if dim is None:
        if have == ["fx", "fy"]:
            raise InputError(f"{str(path)!r}: the column map gives fx and fy but not fz; pass dim=2 "
                             "(or log= the run's log.lammps, which says 'dimension 2') for a 2D run, or "
                             "map fz")
        dim = 3
    need = list(_FORCE[:dim])
    miss = [k for k in need if k not in spec]
    if miss:
        fail(f"the force has components {have} but a {dim}D force needs {need} (missing {miss}); "
             "map every component or none", path, line)


def read_dump_contacts(path, timestep=None, columns=None, dim=None, force_on="i", liggghts=False,
                       keywords=None, log="auto", wall_contacts="auto"):
    """Contacts from a LAMMPS ``dump local`` or LIGGGHTS ``pair/gran/local`` dump; see :func:`granet.io.read_contacts`."""
    import warnings

    from .._errors import GranetWarning
    from ._lammps_log import local_spec, pair_has_friction

    if force_on not in ("i", "j"):
        raise InputError(f"force_on must be 'i' or 'j', got {force_on!r}")
    snaps = snapshots(path)
    snap = _pick(snaps, timestep, path)
    cols = snap.columns
    run, dcmd, report = _resolve_log(path, log, cols)
    if snap.kind != "ENTRIES":
        if run is not None and columns is None:
            walls = read_dump_walls(path, timestep=snap.timestep, dim=dim, log=run, _dump=dcmd)
            if len(walls):
                walls.attrs["report"] = {**report, **walls.attrs.get("report", {})}
                return walls
        raise FormatError(f"{str(path)!r} line {snap.data_line - 1}: this is an atom dump (ATOMS) without "
                          "fix wall/gran contact columns the log explains; read it with read_grains")
    df = _data(path, snap)
    meanings, unused, notes = {}, {}, []
    if run is not None:
        meanings, log_dim, pair = _meanings(run, dcmd, cols)
        dim = dim if dim is not None else log_dim
    ligg = liggghts or any(m.startswith("liggghts:") for _, m in meanings.values() if isinstance(m, str))
    if columns is not None:
        spec = _user_spec(columns, cols, force_on)
        report["columns_from"] = "columns="
    elif ligg:
        if keywords is None and run is not None:
            computes = run.state(dcmd)[0]
            ids = {_c.split("[")[0][2:] for _c in cols if _c.startswith("c_")}
            gran = [computes[i] for i in ids if i in computes and computes[i][0] == "pair/gran/local"]
            if gran:
                keywords = tuple(a for a in gran[0][1] if a in {k for k, _ in LIGGGHTS_KEYWORDS}) or None
        spec = _legacy_spec(_liggghts_map(cols, keywords or LIGGGHTS_DEFAULT, path, snap), force_on)
        report["columns_from"] = "LIGGGHTS pair/gran/local keywords"
    elif meanings:
        spec, unused, notes = local_spec(meanings, dim)
        report["columns_from"] = "log"
        odd = {c: f"{s}: {m}" for c, (s, m) in meanings.items() if m.startswith("unknown:")}
        for c, text in odd.items():
            unused.pop(c, None)
            warnings.warn(f"{str(path)!r}: column {c} ({text}) has no meaning granet knows; not read",
                          GranetWarning, stacklevel=3)
        if (pair is not None and pair_has_friction(pair) and any(k in spec for k in _FORCE)
                and not any(m.startswith("ft") and m != "ft_mag" for _, m in meanings.values())):
            warnings.warn(f"{str(path)!r}: pair/local fx fy fz of pair_style {pair[0]} are the normal part "
                          "of the contact force only; add p1 p2 p3 (the tangential force) to the compute "
                          "to get the full force", GranetWarning, stacklevel=3)
        for need in ("i", "j"):
            if need not in spec:
                raise FormatError(f"{str(path)!r} line {snap.data_line - 1}: the log "
                                  f"{report.get('log')!r} does not say which columns of {cols} are the atom "
                                  "ids (compute property/local patom1 patom2); pass columns={'i': ..., "
                                  "'j': ...}")
    else:
        spec = _legacy_spec(_recognise_local(cols, df, path, snap), force_on)
        report["columns_from"] = "column pattern"
    for need in ("i", "j"):
        if need not in spec:
            raise InputError(f"columns= must name the atom id columns 'i' and 'j'; got {sorted(spec)}")
    _check_force_parts(spec, dim, path, snap.data_line - 1)
    out = pd.DataFrame(index=df.index)
    out["i"] = _refuse_float_ids(df, spec["i"][0][1], path, snap)
    out["j"] = _refuse_float_ids(df, spec["j"][0][1], path, snap)
    if dim is None:  # 2D when every z-valued column present is constant (fz: zero)
        zcols = [c for k in ("fz", "bz", "cz", "nz") if k in spec for _, c in spec[k]]
        flat = [_constant(to_numeric(df, c, c)) and (not k.startswith("f") or not df[c].any())
                for k in ("fz", "bz", "cz", "nz") if k in spec for _, c in spec[k]]
        dim = 2 if zcols and all(flat) else 3
    axes = "xyz"[:dim]
    mapped = {}
    for prefix in ("f", "n", "c", "b"):
        if all(prefix + a in spec for a in axes):
            for a in axes:
                out[prefix + a] = _evaluate(df, spec[prefix + a])
                mapped[prefix + a] = _expression(spec[prefix + a])
    for key in ("fn", "ft", "dist", "periodic"):
        if key in spec:
            out[key] = _evaluate(df, spec[key]) if key != "periodic" else df[spec[key][0][1]]
            mapped[key] = _expression(spec[key])
    if columns is not None:
        left = [k for k in spec if k not in mapped and k not in ("i", "j")
                and not (k[1:] == "z" and dim == 2)]
        if left:
            raise InputError(f"columns= maps {left}, but a {dim}D table needs whole vectors "
                             f"({', '.join(p + '{' + ','.join(axes) + '}' for p in 'fncb')})")
    mapped = {"i": spec["i"][0][1], "j": spec["j"][0][1], **mapped}
    out.attrs = dict(df.attrs)
    report.update(columns=mapped, dim=dim)
    if unused:
        report["unused"] = unused
    if notes:
        report["notes"] = notes
    contacts = check_contacts(out)
    if run is not None and snap.kind == "ENTRIES" and wall_contacts is not None and wall_contacts is not False:
        walls = _walls_for(path, snap, run, wall_contacts, dim, report)
        if walls is not None and len(walls):
            contacts = _append_walls(contacts, walls)
    elif wall_contacts not in ("auto", None, False):
        walls = read_dump_walls(wall_contacts, timestep=snap.timestep, dim=dim, log=log)
        report["wall_contacts"] = walls.attrs["report"].get("wall_contacts")
        contacts = _append_walls(contacts, walls)
    contacts.attrs["report"] = report
    return contacts


def _append_walls(contacts, walls):
    attrs = dict(contacts.attrs)
    c = contacts.assign(wall="") if "wall" not in contacts.columns else contacts
    out = pd.concat([c, walls], ignore_index=True)
    out["wall"] = out["wall"].fillna("").astype(str)
    out.attrs = attrs
    out.attrs.pop("line_offset", None)  # rows now come from two files
    return check_contacts(out)


def _walls_for(path, snap, run, wall_contacts, dim, report):
    """Wall rows for a dump local: from ``wall_contacts`` (a file) or the log's per-atom wall dump."""
    if wall_contacts != "auto":
        walls = read_dump_walls(wall_contacts, timestep=snap.timestep, dim=dim, log=run)
        report["wall_contacts"] = walls.attrs["report"].get("wall_contacts")
        return walls
    from ._lammps_log import column_meanings, wall_spec

    for d in reversed(run.dumps):
        if not d["style"].startswith("custom"):
            continue
        computes, fixes, pair, dimension = run.state(d)
        if not wall_spec(column_meanings(d["columns"], computes, fixes, pair), dim):
            continue
        base = Path(path).parent / Path(d["file"]).name
        cands = [base, base.with_name(base.name + ".gz")] if "*" not in base.name else \
            sorted(base.parent.glob(base.name.replace("*", "[0-9]*")))
        found = [p for p in cands if p.is_file()]
        if not found:
            report["wall_contacts"] = f"the log's dump {d['id']} ({d['file']}) holds the wall contacts, " \
                                      "but the file is not beside the dump; pass wall_contacts="
            import warnings

            from .._errors import GranetWarning

            warnings.warn(f"{str(path)!r}: {report['wall_contacts']}", GranetWarning, stacklevel=4)
            return None
        walls = read_dump_walls(found[0], timestep=snap.timestep, dim=dim, log=run, _dump=d)
        report["wall_contacts"] = walls.attrs["report"].get("wall_contacts")
        return walls
    return None


def read_dump_walls(path, timestep=None, dim=None, log="auto", _dump=None):
    """Grain-wall contacts from the per-atom columns of ``fix wall/gran ... contacts`` in a ``dump custom``.

    One row per atom whose contact flag (``f_ID[1]``) is set: ``i`` (atom id),
    ``j = -1``, ``wall`` (the fix ID), ``fx fy [fz]`` the force **by the
    grain on the wall** (the negative of the fix's force on the atom,
    ``f_ID[2..4]``), ``cx cy [cz]`` the contact point (``f_ID[5..7]``) when
    dumped. The log (or input script) must define the fix.
    """
    from ._lammps_log import RunLog, wall_spec

    snap = _pick(snapshots(path), timestep, path)
    cols = snap.columns
    if isinstance(log, RunLog):
        run, dcmd, report = log, (_dump or log.dump_for(path, cols)), {"log": str(log.path)}
    else:
        run, dcmd, report = _resolve_log(path, log, cols)
    if run is None:
        raise InputError(f"{str(path)!r}: reading wall contacts needs the run's log.lammps or input script "
                         "(log=) to know which f_ID[k] columns are fix wall/gran contact data")
    if snap.kind != "ATOMS":
        raise FormatError(f"{str(path)!r} line {snap.data_line - 1}: wall contacts are per-atom data of a "
                          "dump custom, this is a dump local")
    meanings, log_dim, _ = _meanings(run, dcmd, cols)
    dim = dim if dim is not None else log_dim
    spec = wall_spec(meanings, dim)
    if dim is None:
        dim = 3 if any("fz" in parts for parts in spec.values()) else 2
    axes = "xyz"[:dim]
    if "id" not in cols:
        fail(f"dump has no atom id column ('id'); columns are {cols}", path, snap.data_line - 1)
    df = _data(path, snap)
    frames_, mapped = [], {}
    for ident, parts in spec.items():
        if "flag" not in parts:
            raise FormatError(f"{str(path)!r} line {snap.data_line - 1}: fix {ident} wall columns without "
                              f"the contact flag f_{ident}[1]: cannot tell which atoms touch the wall")
        on = to_numeric(df, parts["flag"], parts["flag"]) > 0.5
        rows = pd.DataFrame({"i": to_numeric(df, "id", "atom id", integer=True)[on], "j": -1, "wall": ident})
        have = [a for a in "xyz" if "f" + a in parts]
        if have and have[:dim] != list(axes):
            fail(f"fix {ident} wall force columns give components {have}, a {dim}D force needs "
                 f"{list(axes)}", path, snap.data_line - 1)
        for a in axes if have else ():
            rows["f" + a] = -to_numeric(df, parts["f" + a], parts["f" + a])[on]
            mapped[f"{ident}: f{a}"] = "-" + parts["f" + a]
        if all("c" + a in parts for a in axes):
            for a in axes:
                rows["c" + a] = to_numeric(df, parts["c" + a], parts["c" + a])[on]
        frames_.append(rows)
        report.setdefault("wall_contacts", {})[ident] = int(on.sum())
    out = pd.concat(frames_, ignore_index=True) if frames_ else pd.DataFrame(columns=["i", "j", "wall"])
    out.attrs = {"source": str(path), "timestep": snap.timestep, "report": {**report, "columns": mapped}}
    return out
