"""LAMMPS data files (``write_data`` / ``read_data``) of finite-size spheres: grains, box, velocities.

A data file is a title line, a header (``N atoms``, ``xlo xhi``, ``ylo yhi``,
``zlo zhi``, optionally ``xy xz yz``) and sections (``Atoms # style``,
``Velocities``, ``Masses``, ``Bonds``...). The ``Atoms`` columns depend on
the atom style (LAMMPS ``read_data`` documentation); granet reads the
styles of granular spheres:

- ``sphere`` (also LIGGGHTS ``granular``): ``atom-ID atom-type diameter
  density x y z``;
- ``bpm/sphere``: ``atom-ID molecule-ID atom-type diameter density x y z``;

each optionally followed by the three image flags ``ix iy iz``.

The mass is LAMMPS' own: ``density * 4/3 pi r^3`` — the *sphere* volume
also in a ``dimension 2`` run, because ``AtomVecSphere::data_atom_post``
multiplies the density by ``4/3 pi r^3`` whatever the dimension (and
``write_data`` divides by it), so a data file written by a 2D run whose
disks were given ``set density/disc`` holds ``mass / (4/3 pi r^3)``, and
this reader gives back the run's masses. A diameter of 0 (a point particle)
makes the density column the mass; granet refuses it (no radius).
"""

import re
from pathlib import Path

import numpy as np
import pandas as pd

from ..._errors import FormatError, InputError
from .._common import EXACT_FLOATS
from ..tables._normal import check_grains
from ._log import find_log, read_log, run_facts
from ._stream import _gunzip, is_gzip

__all__ = ["read_data_grains", "is_data_file", "ATOM_STYLES"]

#: Leading Atoms columns of the atom styles granet reads (then optionally ix iy iz).
ATOM_STYLES = {
    "sphere": ("id", "type", "diameter", "density", "x", "y", "z"),
    "granular": ("id", "type", "diameter", "density", "x", "y", "z"),
    "bpm/sphere": ("id", "molecule", "type", "diameter", "density", "x", "y", "z"),
}

_HEADER = re.compile(r"^\s*(\S+)\s+(\S+)\s+(xlo xhi|ylo yhi|zlo zhi)\s*$|"
                     r"^\s*(\S+)\s+(\S+)\s+(\S+)\s+xy xz yz\s*$|^\s*(\d+)\s+atoms\s*$")
_SECTION = re.compile(r"^\s*([A-Z][A-Za-z]*(?: [A-Z][A-Za-z]*)?)\s*(?:#\s*(.*))?$")


def is_data_file(head):
    """Whether the first bytes of a file look like a LAMMPS data file (an ``N atoms`` line and ``xlo xhi``)."""
    return (re.search(rb"(?m)^\s*\d+\s+atoms\s*(#.*)?\r?$", head) is not None
            and re.search(rb"(?m)xlo\s+xhi", head) is not None)


def _text(path):
    path = Path(path)
    if not path.is_file():
        raise FormatError(f"{str(path)!r}: no such file")
    if path.stat().st_size == 0:
        raise FormatError(f"{str(path)!r}: the file is empty")
    data = _gunzip(path)[:] if is_gzip(path) else path.read_bytes()
    return data.decode("utf-8", "replace").removeprefix("\ufeff").splitlines()


def _parse(path, lines):
    """(header dict, {section: (first line number, style comment, [lines])})."""
    head = {"bounds": np.zeros((3, 2)), "tilt": None, "atoms": None, "have": set()}
    sections, current = {}, None
    for k, raw in enumerate(lines[1:], 2):  # line 1 is the title
        text = raw.split("#", 1)[0].strip() if current is not None else raw.strip()
        if not raw.strip():
            continue
        m = _SECTION.match(raw)
        if m and not re.match(r"^\s*[-+.\d]", raw):
            current = m.group(1)
            sections[current] = (k + 1, (m.group(2) or "").strip(), [])
            continue
        if current is not None:
            if text:
                sections[current][2].append((k, text))
            continue
        body = raw.split("#", 1)[0].strip()
        h = _HEADER.match(body)
        if h is None:
            continue  # other header lines (bonds, atom types, extra/...) are not needed
        try:
            if h.group(3):
                axis = "xyz".index(h.group(3)[0])
                head["bounds"][axis] = [float(h.group(1)), float(h.group(2))]
                head["have"].add(axis)
            elif h.group(6):
                head["tilt"] = np.array([float(h.group(4)), float(h.group(5)), float(h.group(6))])
            else:
                head["atoms"] = int(h.group(7))
        except ValueError:
            raise FormatError(f"{str(path)!r} line {k}: {body!r} is not a number pair of the box") from None
    return head, sections


def _table(path, rows, names, what, first):
    """A section's rows as a DataFrame of ``names`` (then any extra columns), numbers only."""
    widths = {len(t.split()) for _, t in rows}
    if len(widths) > 1:
        w0 = len(rows[0][1].split())
        k = next(n for n, t in rows if len(t.split()) != w0)
        raise FormatError(f"{str(path)!r} line {k}: the {what} rows have different numbers of columns "
                          f"({sorted(widths)})")
    width = widths.pop() if rows else len(names)
    if width < len(names):
        raise FormatError(f"{str(path)!r} line {rows[0][0]}: {what} rows have {width} columns, "
                          f"{len(names)} needed ({' '.join(names)})")
    cols = list(names) + [f"_extra{q}" for q in range(width - len(names))]
    import io

    df = pd.read_csv(io.StringIO("\n".join(t for _, t in rows)), sep=r"\s+", header=None, names=cols,
                     engine="c", **EXACT_FLOATS)
    bad = df.apply(lambda s: pd.to_numeric(s, errors="coerce")).isna().to_numpy()
    if bad.any():
        r, c = np.argwhere(bad)[0]
        raise FormatError(f"{str(path)!r} line {rows[r][0]}: {what} column {cols[c]!r} is "
                          f"{str(df.iat[r, c])!r}, not a number")
    return df.apply(pd.to_numeric), first


def read_data_grains(path, atom_style=None, dim=None, images="wrap", log="auto"):
    """Grains from a LAMMPS data file (``write_data``); see :func:`granet.io.read_grains`.

    Parameters
    ----------
    path : path
        The data file (gzip-compressed or not).
    atom_style : str, optional
        ``"sphere"``, ``"granular"`` or ``"bpm/sphere"`` (:data:`ATOM_STYLES`);
        default the comment of the ``Atoms`` line (``Atoms # sphere``,
        which ``write_data`` writes).
    dim : {2, 3}, optional
        Default: the log's ``dimension``, else 2 when every z is the same.
    images : {"wrap", "unwrap"}
        ``"wrap"`` (default): the positions as written (inside the box, as a
        dump's ``x y z``), the periodic axes as ``attrs["periods"]``;
        ``"unwrap"``: ``x + ix * Lx`` (and y, z) from the image flags, no
        periods (the positions of a dump's ``xu yu zu``).
    log : "auto", path or None
        The run's ``log.lammps`` or input script: its ``boundary`` says which
        axes are periodic (a data file does not), its ``dimension`` the
        dimension, and its ``units`` and ``fix gravity`` go to
        ``attrs["report"]["run"]``. ``"auto"``: a ``log.lammps`` beside the
        file, used when its ``write_data`` (or ``read_data``) names the
        file. Without a log an axis is periodic when an image flag on it is
        not zero (reported), else open.

    Returns
    -------
    DataFrame
        ``id x y [z] r mass type density`` (``molecule`` for bpm/sphere),
        ``vx vy [vz]`` and ``wx wy wz`` from ``Velocities``, ``ix iy iz``
        with ``images="wrap"``. ``attrs``: ``periods``, ``box_bounds``,
        ``report`` (atom style, mass rule, periodic axes and where they come
        from).

    Examples
    --------
    >>> import granet as gn, pathlib, tempfile
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "final.data"
    >>> _ = path.write_text("LAMMPS data file via write_data\\n\\n2 atoms\\n1 atom types\\n\\n"
    ...     "0 4 xlo xhi\\n0 10 ylo yhi\\n-0.5 0.5 zlo zhi\\n\\nAtoms # sphere\\n\\n"
    ...     "1 1 1.0 1.0 0.5 0.5 0.0 0 0 0\\n2 1 1.0 1.0 3.9 0.5 0.0 -1 0 0\\n")
    >>> g = gn.io.read_grains(path, log=None)
    >>> g[["id", "x", "y", "r"]].values.tolist()
    [[1.0, 0.5, 0.5, 0.5], [2.0, 3.9, 0.5, 0.5]]
    >>> bool(abs(g["mass"].iloc[0] - 4 / 3 * 3.141592653589793 * 0.5 ** 3) < 1e-15)  # density 1
    True
    >>> g.attrs["periods"]  # the image flag -1 on x says x is periodic
    [4.0]
    """
    if images not in ("wrap", "unwrap"):
        raise InputError(f"images must be 'wrap' or 'unwrap', got {images!r}")
    lines = _text(path)
    head, sections = _parse(path, lines)
    if "Atoms" not in sections:
        raise FormatError(f"{str(path)!r}: no 'Atoms' section; a LAMMPS data file lists its atoms "
                          "under an 'Atoms # style' line")
    first, comment, rows = sections["Atoms"]
    style = atom_style or (comment.split()[0] if comment else None)
    if style is None:
        raise InputError(f"{str(path)!r} line {first - 1}: the Atoms line does not name its atom style "
                         f"('Atoms # sphere'); pass atom_style= one of {sorted(ATOM_STYLES)}")
    if style not in ATOM_STYLES:
        raise FormatError(f"{str(path)!r} line {first - 1}: atom style {style!r} has no diameter column; "
                          f"granet reads the granular sphere styles {sorted(ATOM_STYLES)}")
    names = ATOM_STYLES[style]
    if head["atoms"] is not None and head["atoms"] != len(rows):
        raise FormatError(f"{str(path)!r}: the header announces {head['atoms']} atoms, the Atoms section "
                          f"has {len(rows)} rows (truncated file?)")
    df, _ = _table(path, rows, names, "Atoms", first)
    extra = [c for c in df.columns if c.startswith("_extra")]
    if len(extra) not in (0, 3):
        raise FormatError(f"{str(path)!r} line {rows[0][0]}: atom style {style} has {len(names)} columns "
                          f"and optionally the 3 image flags; these rows have {len(df.columns)}")
    df = df.rename(columns=dict(zip(extra, ("ix", "iy", "iz"))))
    if len(df) and (df["diameter"] <= 0).any():
        k = int(np.flatnonzero(df["diameter"].to_numpy() <= 0)[0])
        raise FormatError(f"{str(path)!r} line {rows[k][0]}: atom {int(df['id'].iloc[k])} has diameter "
                          f"{df['diameter'].iloc[k]:g}: a point particle, not a grain")
    report = {"atom_style": style + (" (atom_style=)" if atom_style else " (the Atoms line)"),
              "mass": "density * 4/3 pi r^3 (LAMMPS atom_style sphere: the sphere volume, also in 2D)"}
    run = _log(path, log, report)
    if dim is None and run is not None:
        dim = run.dimension
    if dim is None:
        dim = 2 if len(df) == 0 or np.ptp(df["z"].to_numpy()) == 0 else 3
    bounds = head["bounds"]
    L = bounds[:, 1] - bounds[:, 0]
    periodic = _periodic(run, df, dim, report)
    out = pd.DataFrame({"id": df["id"].astype(np.int64)})
    for a, ax in enumerate("xyz"[:dim]):
        v = df[ax].to_numpy(float)
        if images == "unwrap" and "i" + ax in df.columns:
            v = v + df["i" + ax].to_numpy(float) * L[a]
        out[ax] = v
    r = df["diameter"].to_numpy(float) / 2.0
    out["r"] = r
    out["mass"] = df["density"].to_numpy(float) * (4.0 / 3.0 * np.pi * r ** 3)
    for c in ("type", "molecule", "density"):
        if c in df.columns:
            out[c] = df[c].to_numpy()
    if "Velocities" in sections:
        _velocities(path, sections["Velocities"], out, dim)
    if images == "wrap":
        for ax in "xyz":
            if "i" + ax in df.columns:
                out["i" + ax] = df["i" + ax].astype(np.int64).to_numpy()
    out.attrs = {"source": str(path), "line_offset": rows[0][0] if rows else first}
    tilted = head["tilt"] is not None and np.any(head["tilt"] != 0)
    if tilted:
        report["box"] = f"tilted (xy xz yz = {head['tilt'].tolist()}): no periods"
    elif images == "wrap":
        per = [float(L[a]) if periodic[a] else np.inf for a in range(dim - 1)]
        if np.isfinite(per).any():
            out.attrs["periods"] = per
    out.attrs["box_bounds"] = bounds.tolist()
    out.attrs["report"] = report
    return check_grains(out)


def _log(path, log, report):
    """The run's log (a RunLog) or None; notes in ``report``."""
    if log is None or log is False:
        return None
    auto = isinstance(log, str) and log == "auto"
    where = find_log(path) if auto else Path(log)
    if where is None:
        return None
    run = read_log(where)
    if auto and not run.writes_data(path):
        report["log_ignored"] = f"{str(where)!r} has no write_data or read_data of {Path(path).name!r}"
        return None
    report["log"] = str(where)
    facts = run_facts(run)
    if facts:
        report["run"] = facts
    return run


def _periodic(run, df, dim, report):
    """Periodic flags of x, y, z: the log's ``boundary``, else non-zero image flags."""
    if run is not None and run.boundary:
        flags = (run.boundary.split() + ["p", "p", "p"])[:3]
        report["periodic_from"] = f"the log's boundary {run.boundary}"
        return [f == "p" for f in flags]
    per = [bool(("i" + ax) in df.columns and (df["i" + ax] != 0).any()) for ax in "xyz"]
    report["periodic_from"] = ("image flags (no log: an axis whose flags are all 0 is taken as open; "
                               "pass log= the run's log.lammps for its boundary)")
    return per


def _velocities(path, section, out, dim):
    first, _, rows = section
    names = ("id", "vx", "vy", "vz")
    v, _ = _table(path, rows, names, "Velocities", first)
    v = v.rename(columns=dict(zip([c for c in v.columns if c.startswith("_extra")], ("wx", "wy", "wz"))))
    idx = pd.Index(v["id"].astype(np.int64)).get_indexer(out["id"])
    if len(v) != len(out) or (idx < 0).any():
        raise FormatError(f"{str(path)!r} line {first}: the Velocities rows do not list the atoms of the "
                          "Atoms section")
    for c in ["vx", "vy", "vz"][:dim] + [c for c in ("wx", "wy", "wz") if c in v.columns]:
        out[c] = v[c].to_numpy()[idx]
