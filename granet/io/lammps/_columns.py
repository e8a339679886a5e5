"""Which columns of a ``dump local`` are the two atom ids, the force and the other contact vectors:
the documented compute pattern, LIGGGHTS ``pair/gran/local`` keywords, or a user column map.

Each way gives a *spec* ``{normal-form name: [(sign, column)]}`` (a list of columns is their sum)
that :func:`granet.io.lammps._contacts.read_dump_contacts` evaluates."""

import re

import numpy as np
import pandas as pd

from ..._errors import FormatError, InputError
from .._common import fail, to_numeric
from ._log import LIGGGHTS_KEYWORDS

__all__ = ["CONTACT_KEYS"]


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
