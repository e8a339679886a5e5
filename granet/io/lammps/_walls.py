"""Grain-wall contacts of ``fix wall/gran ... contacts`` from the per-atom columns of a ``dump custom``,
and their rows appended to a contacts table."""

import warnings
from pathlib import Path

import numpy as np
import pandas as pd

from ..._errors import FormatError, GranetWarning, InputError
from .._common import fail, to_numeric
from ..tables._normal import check_contacts
from ._log import RunLog, flag_threshold, resolve_log, run_meanings, wall_spec
from ._stream import _data, _pick, snapshots

__all__ = ["read_dump_walls"]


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
