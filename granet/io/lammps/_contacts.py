"""LAMMPS ``dump local`` contacts (and LIGGGHTS ``pair/gran/local``), with the wall rows of the run's
``fix wall/gran`` appended."""

import warnings

import pandas as pd

from ..._errors import FormatError, GranetWarning, InputError
from .._common import to_numeric
from ..tables._normal import check_contacts
from ._columns import (_FORCE, _check_force_parts, _evaluate, _expression, _legacy_spec, _liggghts_map,
                       _recognise_local, _user_spec)
from ._log import (LIGGGHTS_DEFAULT, LIGGGHTS_KEYWORDS, local_spec, pair_has_friction, resolve_log,
                   run_meanings)
from ._stream import _constant, _data, _pick, _refuse_float_ids, snapshots
from ._walls import _append_walls, _has_walls, _walls_for, read_dump_walls

__all__ = ["read_dump_contacts"]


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
