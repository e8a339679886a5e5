"""Grains from the ATOMS block of a LAMMPS/LIGGGHTS ``dump custom`` (or ``dump atom``), with the
meanings of its ``c_``/``f_`` columns from the run's log."""

import warnings

import numpy as np
import pandas as pd

from ..._errors import FormatError, GranetWarning
from .._common import fail, to_numeric
from ..tables._normal import check_grains
from ._log import floor_axis, resolve_log, run_facts, run_meanings, wall_spec
from ._stream import _constant, _data, _pick, _refuse_float_ids, snapshots

__all__ = ["read_dump_grains"]

_POS = {"x": ("x", "xu", "xs", "xsu"), "y": ("y", "yu", "ys", "ysu"), "z": ("z", "zu", "zs", "zsu")}


def read_dump_grains(path, timestep=None, dim=None, columns=None, log="auto"):
    """Grains from a LAMMPS/LIGGGHTS ``dump custom`` (or ``dump atom``); see :func:`granet.io.read_grains`."""
    snaps = snapshots(path)
    snap = _pick(snaps, timestep, path)
    if snap.kind != "ATOMS":
        raise FormatError(f"{str(path)!r} line {snap.data_line - 1}: this is a dump local (ENTRIES); "
                          "read it with read_contacts")
    cols = snap.columns
    run, dcmd, report = resolve_log(path, log, cols)
    floor_flags = []
    if run is not None:
        meanings, log_dim, _ = run_meanings(run, dcmd, cols)
        dim = dim if dim is not None else log_dim
        fixes = run.state(dcmd)[1]
        for ident, parts in wall_spec(meanings, dim).items():
            side = floor_axis(fixes[ident][1], dim or 3)
            if side == "lo" and "flag" in parts:
                floor_flags.append(parts["flag"])
                report.setdefault("on_floor", []).append(f"{parts['flag']} (contact flag of fix {ident} "
                                                         f"{fixes[ident][0]}, the lower wall)")
        report["columns"] = {c: f"{s}: {m}" for c, (s, m) in meanings.items()}
        facts = run_facts(run, dcmd)
        if facts:
            report["run"] = facts
    df = _data(path, snap)
    mapping = dict(columns or {})
    out = pd.DataFrame(index=df.index)
    out.attrs = dict(df.attrs)
    idc = mapping.get("id", "id")
    if idc not in cols:
        fail(f"dump has no atom id column ('id'); columns are {cols}", path, snap.data_line - 1)
    if df[idc].dtype.kind == "f":  # ids printed as floats: refuse rounded (%g) ones
        out["id"] = _refuse_float_ids(df, idc, path, snap)
    else:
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
    out = check_grains(out)
    if dcmd is not None and dcmd["thresh"]:
        kept = "; ".join(f"{a} {o} {v} (line {ln})" for a, o, v, ln in dcmd["thresh"])
        warnings.warn(f"{str(path)!r}: the log's dump {dcmd['id']} keeps only the atoms with {kept} "
                      "(dump_modify thresh): the grains table may miss grains of the packing",
                      GranetWarning, stacklevel=3)
    return out
