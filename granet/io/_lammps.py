"""LAMMPS and LIGGGHTS text dumps: ``dump custom`` atoms and ``dump local`` contacts."""

import mmap
import re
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
    with open(path, "rb") as fh:
        if path.stat().st_size == 0:
            raise FormatError(f"{str(path)!r}: the file is empty")
        mm = mmap.mmap(fh.fileno(), 0, access=mmap.ACCESS_READ)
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
            mm.close()
    return out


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
    with open(path, "rb") as fh:
        fh.seek(snap.data_offset)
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


def read_dump_grains(path, timestep=None, dim=None, columns=None):
    """Grains from a LAMMPS/LIGGGHTS ``dump custom`` (or ``dump atom``); see :func:`granet.io.read_grains`."""
    snaps = snapshots(path)
    snap = _pick(snaps, timestep, path)
    if snap.kind != "ATOMS":
        raise FormatError(f"{str(path)!r} line {snap.data_line - 1}: this is a dump local (ENTRIES); "
                          "read it with read_contacts")
    df = _data(path, snap)
    cols = snap.columns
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
    out.attrs = dict(df.attrs)
    per = snap.periods(dim)
    if per is not None:
        out.attrs["periods"] = per
    out.attrs["box_bounds"] = snap.bounds.tolist()
    return check_grains(out)


def _refuse_float_ids(df, col, path, snap):
    """LAMMPS prints per-contact ids of ``property/local`` as floats (%g): refuse when lossy."""
    s = df[col]
    if s.dtype.kind in "iu":
        return s.to_numpy(np.int64)
    with open(path, "rb") as fh:
        fh.seek(snap.data_offset)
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
        "otherwise pass columns={'i': ..., 'j': ..., 'fx': ..., 'fy': ..., 'fz': ...}")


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


def read_dump_contacts(path, timestep=None, columns=None, dim=None, force_on="i", liggghts=False,
                       keywords=LIGGGHTS_DEFAULT):
    """Contacts from a LAMMPS ``dump local`` or LIGGGHTS ``pair/gran/local`` dump; see :func:`granet.io.read_contacts`."""
    if force_on not in ("i", "j"):
        raise InputError(f"force_on must be 'i' or 'j', got {force_on!r}")
    snaps = snapshots(path)
    snap = _pick(snaps, timestep, path)
    if snap.kind != "ENTRIES":
        raise FormatError(f"{str(path)!r} line {snap.data_line - 1}: this is an atom dump (ATOMS); "
                          "read it with read_grains")
    df = _data(path, snap)
    cols = snap.columns
    if columns is not None:
        m = dict(columns)
        for k, v in m.items():
            if v not in cols:
                if isinstance(v, (int, np.integer)) and 0 <= v < len(cols):
                    m[k] = cols[v]
                else:
                    raise InputError(f"column {v!r} (for {k!r}) is not in the dump; columns are {cols}")
    elif liggghts:
        m = _liggghts_map(cols, keywords, path, snap)
    else:
        m = _recognise_local(cols, df, path, snap)
    for need in ("i", "j"):
        if need not in m:
            raise InputError(f"columns= must name the atom id columns 'i' and 'j'; got {sorted(m)}")
    out = pd.DataFrame(index=df.index)
    out["i"] = _refuse_float_ids(df, m["i"], path, snap)
    out["j"] = _refuse_float_ids(df, m["j"], path, snap)
    if dim is None:  # 2D when every z-valued column present is constant
        zcols = [m[k] for k in ("fz", "_z1", "_z2", "cz", "nz") if k in m]
        flat = [_constant(to_numeric(df, c, c)) and (c != m.get("fz") or not df[c].any()) for c in zcols]
        dim = 2 if zcols and all(flat) else 3
    axes = "xyz"[:dim]
    sign = -1.0 if force_on == "i" else 1.0
    if all(("f" + a) in m for a in axes):
        for a in axes:
            out["f" + a] = sign * pd.to_numeric(df[m["f" + a]], errors="coerce")
    for key in ("fn", "ft"):
        if key in m:
            out[key] = df[m[key]]
    for a in axes:
        if "n" + a in m:
            out["n" + a] = df[m["n" + a]]
        if "c" + a in m:
            out["c" + a] = df[m["c" + a]]
    if "_x1" in m:
        for a in axes:
            out["b" + a] = df[m[f"_{a}2"]].to_numpy(float) - df[m[f"_{a}1"]].to_numpy(float)
    for k in ("dist", "periodic"):
        if k in m:
            out[k] = df[m[k]]
    out.attrs = dict(df.attrs)
    return check_contacts(out)
