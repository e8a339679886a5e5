"""CSV/TSV (any delimiter, header or not) and Parquet tables in or near the normal form."""

from pathlib import Path

import numpy as np
import pandas as pd

from .._errors import FormatError, InputError
from ._common import fail, read_delimited, read_periods
from ._tables import check_contacts, check_grains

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
            fail(f"headerless {kind} file with {len(cols)} columns: give columns={{name: position}} "
                 f"(normal-form names {sorted(aliases)})", path)
        out = df.set_axis(names, axis=1)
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
    return check_grains(df)


def _read_table(path, kind, columns, delimiter, header):
    path = Path(path)
    if path.suffix.lower() in (".parquet", ".pq"):
        try:
            df = pd.read_parquet(path)
        except FileNotFoundError:
            raise FormatError(f"{str(path)!r}: no such file") from None
        except Exception as exc:  # pyarrow raises many types for corrupt files
            raise FormatError(f"{str(path)!r}: not a readable Parquet file ({exc})") from None
        per = df.attrs.get("periods")  # written by write_table into the Parquet metadata
        df.attrs = {"source": str(path)}
        if kind == "grains" and per:
            df.attrs["periods"] = [float(v) for v in per]
        df = df.reset_index(drop=True)
    else:
        df = read_delimited(path, delimiter=delimiter, header=header)
        if kind == "grains":
            per = read_periods(path)
            if per:
                df.attrs["periods"] = per
    return _apply_columns(df, kind, columns, str(path))


def read_grains_csv(path, columns=None, delimiter=None, header="auto", id_base=0):
    """Grains from a CSV/TSV/whitespace/Parquet table; see :func:`granet.io.read_grains`."""
    df = _read_table(path, "grains", columns, delimiter, header)
    return _finish_grains(df, id_base)


def read_contacts_csv(path, columns=None, delimiter=None, header="auto"):
    """Contacts from a CSV/TSV/whitespace/Parquet table; see :func:`granet.io.read_contacts`."""
    df = _read_table(path, "contacts", columns, delimiter, header)
    return check_contacts(df)
