"""CSV/TSV (any delimiter, header or not) and Parquet tables in or near the normal form."""

from pathlib import Path

import numpy as np
import pandas as pd

from ..._errors import FormatError, InputError
from .._common import fail, read_periods
from ._blocks import read_text_table
from ._meta import from_json, meta_of, read_meta, to_json
from ._normal import check_contacts, check_grains

__all__ = ["read_grains_csv", "read_contacts_csv", "GRAIN_ALIASES", "CONTACT_ALIASES"]

#: Header names recognised (case-insensitive) for each normal-form grains column.
GRAIN_ALIASES = {
    "id": ("id", "grain", "particle", "atom", "pid", "index"),
    "x": ("x", "x0", "xc", "pos_x"),
    "y": ("y", "x1", "yc", "pos_y"),
    "z": ("z", "x2", "zc", "pos_z"),
    "r": ("r", "radius", "rad"),
    "diameter": ("d", "diameter", "diam"),
    "mass": ("mass", "m", "w0", "weight"),
    "on_floor": ("on_floor", "floor"),
    "edge": ("edge", "boundary"),
}

#: Header names recognised (case-insensitive) for each normal-form contacts column.
CONTACT_ALIASES = {
    "i": ("i", "id1", "i1", "p1", "particle1", "atom1", "grain1", "patom1", "a"),
    "j": ("j", "id2", "i2", "p2", "particle2", "atom2", "grain2", "patom2", "b"),
    "fn": ("fn", "f_normal", "fnormal", "normal_force", "force_normal"),
    "ft": ("ft", "f_tangential", "ftangential", "tangential_force", "force_tangential"),
    "wall": ("wall",),
    **{c: (c,) for c in ("nx", "ny", "nz", "fx", "fy", "fz", "cx", "cy", "cz", "bx", "by", "bz")},
}

#: Default meanings of the columns of a headerless file, by column count.
HEADERLESS = {
    "grains": {4: ["id", "x", "y", "r"], 5: ["id", "x", "y", "z", "r"]},
    "contacts": {2: ["i", "j"], 3: ["i", "j", "fn"], 4: ["i", "j", "fn", "ft"]},
}


def _apply_columns(df, kind, columns, path):
    """Rename file columns to normal-form names (user mapping, header aliases or headerless default)."""
    aliases = GRAIN_ALIASES if kind == "grains" else CONTACT_ALIASES
    cols = list(df.columns)
    headerless = all(isinstance(c, (int, np.integer)) for c in cols)
    if columns is not None:
        if not isinstance(columns, dict):
            raise InputError("columns must map normal-form names to file columns (names or 0-based positions)")
        unknown = set(columns) - set(aliases) - {"id"}
        if unknown:
            raise InputError(f"unknown {kind} column name(s) {sorted(unknown)}; use {sorted(aliases)}")
        ren = {}
        for name, col in columns.items():
            if isinstance(col, (int, np.integer)) and not headerless:
                if not 0 <= col < len(cols):
                    fail(f"column position {col} for {name!r} is outside 0..{len(cols) - 1}", path)
                col = cols[col]
            if col not in cols:
                fail(f"column {col!r} (for {name!r}) is not in the file; it has {cols}", path)
            ren[col] = name
        keep = list(ren)
        extra = [c for c in cols if c not in ren and not headerless]
        out = df[keep + extra].rename(columns=ren)
    elif headerless:
        names = HEADERLESS[kind].get(len(cols))
        if names is None:
            known = "; ".join(f"{k}: {' '.join(v)}" for k, v in HEADERLESS[kind].items())
            fail(f"headerless {kind} file with {len(cols)} columns matches no documented layout ({known}); "
                 f"give columns={{name: position}} (normal-form names {sorted(aliases)})", path)
        out = df.set_axis(names, axis=1)
        out.attrs = dict(df.attrs)
        out.attrs["layout"] = (f"headerless {len(cols)}-column {kind} file read by the documented layout "
                               f"{' '.join(names)}")
        return out
    else:
        low = {str(c).lower(): c for c in cols}
        ren = {}
        for name, al in aliases.items():
            for a in al:
                if a in low and low[a] not in ren:
                    ren[low[a]] = name
                    break
        out = df.rename(columns=ren)
    out.attrs = dict(df.attrs)
    return out


def _finish_grains(df, id_base):
    if "id" not in df.columns:
        df = df.copy()
        df.insert(0, "id", np.arange(len(df), dtype=np.int64) + int(id_base))
    if "r" not in df.columns and "diameter" in df.columns:
        df = df.copy()
        d = pd.to_numeric(df["diameter"], errors="coerce")
        df["r"] = d / 2.0
        bad = d.isna() & df["diameter"].notna()
        if bad.any():
            df["r"] = df["diameter"]  # let check_grains name the bad field
        df = df.drop(columns="diameter")
    return _checked(check_grains, df, "id, x, y[, z], r")


def _checked(check, df, need):
    """``check(df)``; a file read by a headerless layout gets the layout and the columns granet
    needs named in the error, and the layout in ``attrs["report"]``."""
    layout = df.attrs.get("layout")
    try:
        out = check(df)
    except FormatError as exc:
        if layout is None:
            raise
        raise FormatError(f"{exc} [{layout}; if these are not its columns, pass "
                          f"columns={{name: position}}: granet needs {need}]") from None
    if layout is not None:
        out.attrs.pop("layout", None)
        out.attrs["report"] = {**out.attrs.get("report", {}), "columns": layout}
    return out


def _read_table(path, kind, columns, delimiter, header, text=None):
    path = Path(path)
    if path.suffix.lower() in (".parquet", ".pq"):
        try:
            df = pd.read_parquet(path)
        except FileNotFoundError:
            raise FormatError(f"{str(path)!r}: no such file") from None
        except Exception as exc:  # pyarrow raises many types for corrupt files
            raise FormatError(f"{str(path)!r}: not a readable Parquet file ({exc})") from None
        per = df.attrs.get("periods")  # written by write_table into the Parquet metadata
        meta = from_json(to_json(meta_of(df.attrs)), repr(str(path))) if df.attrs else {}
        df.attrs = {"source": str(path), **meta}
        if kind == "grains" and per:
            df.attrs["periods"] = [float(v) for v in per]
        df = df.reset_index(drop=True)
    else:
        df = read_text_table(path, delimiter=delimiter, header=header, **(text or {}))
        df.attrs.update(read_meta(path))
        if kind == "grains":
            per = read_periods(path)
            if per:
                df.attrs["periods"] = per
    return _apply_columns(df, kind, columns, str(path))


def read_grains_csv(path, columns=None, delimiter=None, header="auto", id_base=0, comment=None,
                    skiprows=0, block=None):
    """Grains from a CSV/TSV/whitespace/Parquet table; see :func:`granet.io.read_grains`."""
    text = dict(comment=comment, skiprows=skiprows, block=block)
    df = _read_table(path, "grains", columns, delimiter, header, text)
    return _finish_grains(df, id_base)


def read_contacts_csv(path, columns=None, delimiter=None, header="auto", comment=None, skiprows=0,
                      block=None):
    """Contacts from a CSV/TSV/whitespace/Parquet table; see :func:`granet.io.read_contacts`."""
    text = dict(comment=comment, skiprows=skiprows, block=block)
    df = _read_table(path, "contacts", columns, delimiter, header, text)
    return _checked(check_contacts, df, "i, j [, fn [, ft]] or named force columns")
