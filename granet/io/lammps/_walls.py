"""LAMMPS ``dump local`` contacts (and LIGGGHTS ``pair/gran/local``), and wall rows of ``fix wall/gran``."""

import re
import warnings
from pathlib import Path

import numpy as np
import pandas as pd

from .._errors import FormatError, GranetWarning, InputError
from ._common import fail, to_numeric
from ._lammps import _constant, _data, _pick, _refuse_float_ids, snapshots
from ._lammps_log import (LIGGGHTS_DEFAULT, LIGGGHTS_KEYWORDS, RunLog, flag_threshold, local_spec,
                          pair_has_friction, resolve_log, run_meanings, wall_spec)
from ._tables import check_contacts

__all__ = ["read_dump_contacts", "read_dump_walls", "CONTACT_KEYS"]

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


def read_dump_contacts(path, timestep=None, columns=None, dim=None, force_on="i", liggghts=False,
                       keywords=None, log="auto", wall_contacts="auto", wall_flag="auto"):
    """Contacts from a LAMMPS ``dump local`` or LIGGGHTS ``pair/gran/local`` dump; see :func:`granet.io.read_contacts`."""
    if force_on not in ("i", "j"):
        raise InputError(f"force_on must be 'i' or 'j', got {force_on!r}")
    snaps = snapshots(path)
    snap = _pick(snaps, timestep, path)
    cols = snap.columns
    run, dcmd, report = resolve_log(path, log, cols)
    if snap.kind != "ENTRIES":
        if run is not None and columns is None and _has_walls(run, dcmd, cols):
            walls = read_dump_walls(path, timestep=snap.timestep, dim=dim, log=run, wall_flag=wall_flag,
                                    _dump=dcmd)
            walls.attrs["report"] = {**report, **walls.attrs["report"]}
            return walls
        raise FormatError(f"{str(path)!r} line {snap.data_line - 1}: this is an atom dump (ATOMS) without "
                          "fix wall/gran contact columns the log explains; read it with read_grains")
    df = _data(path, snap)
    meanings, unused, notes = {}, {}, []
    if run is not None:
        meanings, log_dim, pair = run_meanings(run, dcmd, cols)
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
        walls = _walls_for(path, snap, run, wall_contacts, dim, report, wall_flag)
        if walls is not None and len(walls):
            contacts = _append_walls(contacts, walls)
    elif wall_contacts not in ("auto", None, False):
        walls = read_dump_walls(wall_contacts, timestep=snap.timestep, dim=dim, log=log, wall_flag=wall_flag)
        report["wall_contacts"] = walls.attrs["report"].get("wall_contacts")
        contacts = _append_walls(contacts, walls)
    contacts.attrs["report"] = report
    return contacts


def _has_walls(run, dump, cols):
    return bool(wall_spec(run_meanings(run, dump, cols)[0], None))


def _append_walls(contacts, walls):
    attrs = dict(contacts.attrs)
    c = contacts.assign(wall="") if "wall" not in contacts.columns else contacts
    ncols = [k for k in ("nx", "ny", "nz") if k in walls.columns]
    if ncols and not all(k in c.columns for k in ncols):
        # wall rows know their normal: grain rows take theirs from the branch vector (i to j),
        # or, without one, the wall normals are left out (normal form: all rows or none)
        bcols = ["b" + k[1] for k in ncols]
        if all(k in c.columns for k in bcols) and len(c):
            b = c[bcols].to_numpy(float)
            norm = np.linalg.norm(b, axis=1)
            if np.all(norm > 0):
                c = c.assign(**{k: b[:, q] / norm for q, k in enumerate(ncols)})
        if not all(k in c.columns for k in ncols):
            walls = walls.drop(columns=ncols)
    out = pd.concat([c, walls], ignore_index=True)
    out["wall"] = out["wall"].fillna("").astype(str)
    out.attrs = attrs
    out.attrs.pop("line_offset", None)  # rows now come from two files
    return check_contacts(out)


def _walls_for(path, snap, run, wall_contacts, dim, report, wall_flag="auto"):
    """Wall rows for a dump local: from ``wall_contacts`` (a file) or the log's per-atom wall dump."""
    if wall_contacts != "auto":
        walls = read_dump_walls(wall_contacts, timestep=snap.timestep, dim=dim, log=run, wall_flag=wall_flag)
        report["wall_contacts"] = walls.attrs["report"].get("wall_contacts")
        return walls
    for d in reversed(run.dumps):
        if not d["style"].startswith("custom") or not _has_walls(run, d, d["columns"]):
            continue
        base = Path(path).parent / Path(d["file"]).name
        cands = [base, base.with_name(base.name + ".gz")] if "*" not in base.name else \
            sorted(base.parent.glob(base.name.replace("*", "[0-9]*")))
        found = [p for p in cands if p.is_file()]
        if not found:
            report["wall_contacts"] = f"the log's dump {d['id']} ({d['file']}) holds the wall contacts, " \
                                      "but the file is not beside the dump; pass wall_contacts="
            warnings.warn(f"{str(path)!r}: {report['wall_contacts']}", GranetWarning, stacklevel=4)
            return None
        walls = read_dump_walls(found[0], timestep=snap.timestep, dim=dim, log=run, wall_flag=wall_flag,
                                _dump=d, _every=_every_of(run, path, snap))
        report["wall_contacts"] = walls.attrs["report"].get("wall_contacts")
        if "wall_rows" in walls.attrs["report"]:
            report["wall_rows"] = walls.attrs["report"]["wall_rows"]
        return walls
    return None


def _every_of(run, path, snap):
    d = run.dump_for(path, snap.columns)
    return None if d is None else (d["id"], d["every"])


_WALL_FLAGS = ("auto", "all", "force")


def read_dump_walls(path, timestep=None, dim=None, log="auto", wall_flag="auto", _dump=None, _every=None):
    """Grain-wall contacts from the per-atom columns of ``fix wall/gran ... contacts`` in a ``dump custom``.

    Which atoms touch a wall: ``wall_flag="auto"`` takes the contact flag
    column ``f_ID[1]`` when dumped, else the log's ``dump_modify ID thresh
    f_ID[1] > 0.5`` (or any threshold keeping flag 1 and dropping 0), which
    makes every dumped row a contact; ``"all"``: every row is a contact (a
    dump filtered some other way); ``"force"``: the rows whose wall force is
    not zero. Without the flag and such a threshold, ``"auto"`` is an error
    that names these options. One row per touching atom: ``i`` (atom id),
    ``j = -1``, ``wall`` (the fix ID), ``fx fy [fz]`` the force **by the
    grain on the wall** (the negative of the fix's force on the atom,
    ``f_ID[2..4]``), ``cx cy [cz]`` the contact point (``f_ID[5..7]``) when
    dumped, and ``nx ny [nz]`` the unit normal from the grain towards the
    wall, from the fix's wall style (:func:`_wall_normals`). The log (or
    input script) must define the fix.
    """
    if wall_flag not in _WALL_FLAGS:
        raise InputError(f"wall_flag must be one of {_WALL_FLAGS}, got {wall_flag!r}")
    snaps = snapshots(path)
    if _every is not None and timestep is not None and all(s.timestep != timestep for s in snaps):
        cols0 = snaps[-1].columns
        run0 = log if isinstance(log, RunLog) else None
        d = (_dump or run0.dump_for(path, cols0)) if run0 is not None else None
        if d is not None:
            raise FormatError(f"{str(path)!r} has no timestep {timestep} of the contacts: its dump {d['id']} "
                              f"writes every {d['every']} steps, the contacts' dump {_every[0]} every "
                              f"{_every[1]}; its timesteps are {[s.timestep for s in snaps][:10]}. Dump "
                              "both at the same steps, or pass --frame/timestep= a step in both")
    snap = _pick(snaps, timestep, path)
    cols = snap.columns
    if isinstance(log, RunLog):
        run, dcmd, report = log, (_dump or log.dump_for(path, cols)), {"log": str(log.path)}
    else:
        run, dcmd, report = resolve_log(path, log, cols)
    if run is None:
        raise InputError(f"{str(path)!r}: reading wall contacts needs the run's log.lammps or input script "
                         "(log=) to know which f_ID[k] columns are fix wall/gran contact data")
    if snap.kind != "ATOMS":
        raise FormatError(f"{str(path)!r} line {snap.data_line - 1}: wall contacts are per-atom data of a "
                          "dump custom, this is a dump local")
    meanings, log_dim, _ = run_meanings(run, dcmd, cols)
    fixes = run.state(dcmd)[1]
    dim = dim if dim is not None else log_dim
    spec = wall_spec(meanings, dim)
    if not spec:
        raise FormatError(f"{str(path)!r} line {snap.data_line - 1}: no column of {cols} is per-atom data of "
                          f"a 'fix ID wall/gran ... contacts' defined in {str(run.path)!r}")
    if dim is None:
        dim = 3 if any("fz" in parts for parts in spec.values()) else 2
    axes = "xyz"[:dim]
    if "id" not in cols:
        fail(f"dump has no atom id column ('id'); columns are {cols}", path, snap.data_line - 1)
    df = _data(path, snap)
    frames_, mapped = [], {}
    for ident, parts in spec.items():
        on, why = _touching(df, ident, parts, wall_flag, dcmd, path, snap)
        if why:
            report.setdefault("wall_rows", {})[ident] = why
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
        normal = _wall_normals(fixes.get(ident), dim, df, on, rows, path, snap)
        if normal is not None:
            for k, a in enumerate(axes):
                rows["n" + a] = normal[:, k]
        frames_.append(rows)
        report.setdefault("wall_contacts", {})[ident] = int(on.sum())
    out = pd.concat(frames_, ignore_index=True) if frames_ else pd.DataFrame(columns=["i", "j", "wall"])
    out.attrs = {"source": str(path), "timestep": snap.timestep, "report": {**report, "columns": mapped}}
    return out


def _touching(df, ident, parts, wall_flag, dump, path, snap):
    """(mask of the rows touching wall ``ident``, how it was decided or None for the flag column)."""
    if wall_flag == "auto" and "flag" in parts:
        return to_numeric(df, parts["flag"], parts["flag"]) > 0.5, None
    if wall_flag == "all":
        return np.ones(len(df), bool), "every row (wall_flag='all')"
    if wall_flag == "force":
        fcols = [parts["f" + a] for a in "xyz" if "f" + a in parts]
        if not fcols:
            fail(f"wall_flag='force' needs the wall force columns f_{ident}[2..4]; columns are "
                 f"{snap.columns}", path, snap.data_line - 1)
        on = np.zeros(len(df), bool)
        for c in fcols:
            on |= to_numeric(df, c, c) != 0
        return on, f"rows with a non-zero wall force {'/'.join(fcols)} (wall_flag='force')"
    rule = flag_threshold(dump, ident)
    if rule is not None:
        return np.ones(len(df), bool), f"every row: the dump holds only the atoms touching it ({rule})"
    cmd = f" (dump {dump['id']}, line {dump['line']})" if dump is not None else ""
    raise FormatError(
        f"{str(path)!r} line {snap.data_line - 1}: fix {ident} wall columns without the contact flag "
        f"f_{ident}[1], and the log has no 'dump_modify ... thresh f_{ident}[1] > 0.5' for this dump{cmd}: "
        "cannot tell which atoms touch the wall. If every row touches it (the dump was filtered), pass "
        "wall_flag='all' (--wall-flag all); to take the atoms with a non-zero wall force, "
        "wall_flag='force' (--wall-flag force); or dump f_" + ident + "[1] too")


def _wall_normals(fix, dim, df, on, rows, path, snap):
    """(n_on, D) unit normals from each touching grain towards the wall of a ``fix wall/gran``, or None.

    From the wall style of the fix's arguments (LAMMPS ``fix wall/gran``):
    ``xplane|yplane|zplane lo hi`` — the axis, pointing to the ``lo`` wall
    (−e) or the ``hi`` wall (+e); with both walls, the one the grain's
    contact point (or, without it, its centre) is nearer; ``zcylinder R`` —
    radially outwards from the z axis. Otherwise (``wall/gran/region``, or
    wall positions given by variables) the direction from the grain's
    centre to its dumped contact point. None when neither is known.
    """
    n_on = int(on.sum())
    axes = "xyz"[:dim]
    pos = None
    for cand in (("x", "y", "z"), ("xu", "yu", "zu")):
        if all(c in df.columns for c in cand[:dim]):
            pos = np.column_stack([to_numeric(df, c, c)[on] for c in cand[:dim]]).astype(float)
            break
    point = rows[["c" + a for a in axes]].to_numpy(float) if all("c" + a in rows for a in axes) else None
    style, args = (fix[0], list(fix[1])) if fix is not None else ("", [])
    out = np.zeros((n_on, dim))
    if style == "wall/gran":
        for k, a in enumerate("xyz"):
            key = a + "plane"
            if key not in args or k >= dim:
                continue
            lo, hi = (args[args.index(key) + 1:args.index(key) + 3] + ["NULL", "NULL"])[:2]
            if lo == "NULL" and hi == "NULL":
                return None
            if hi == "NULL" or lo == "NULL":
                out[:, k] = -1.0 if hi == "NULL" else 1.0
                return out
            where = point if point is not None else pos
            try:
                mid = 0.5 * (float(lo) + float(hi))
            except ValueError:  # positions by variables: only the contact points tell
                mid = None
            if where is not None and mid is not None:
                out[:, k] = np.where(where[:, k] < mid, -1.0, 1.0)
                return out
            break
        if "zcylinder" in args and dim == 3 and pos is not None:
            rho = np.hypot(pos[:, 0], pos[:, 1])
            if np.all(rho > 0):
                out[:, 0], out[:, 1] = pos[:, 0] / rho, pos[:, 1] / rho
                return out
    if point is None or pos is None:
        return None
    v = point - pos
    norm = np.linalg.norm(v, axis=1)
    if not np.all(norm > 0):
        k = int(np.flatnonzero(~(norm > 0))[0])
        fail(f"fix wall contact of atom {rows['i'].iloc[k]}: the contact point is the atom's centre, "
             "so the wall normal is unknown", path, snap.data_line - 1)
    return v / norm[:, None]
