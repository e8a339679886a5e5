"""Reading the command line's input files into a packing, its contacts and forces."""

import warnings
from pathlib import Path

import numpy as np

from .. import io as gio
from .._errors import FormatError, GranetWarning, InputError
from ..io._log_gravity import lammps_gravity  # shared with gn.io.iter_frames

__all__ = ["read_tables", "read_packing", "detect", "lammps_options", "lammps_gravity", "parse_columns",
           "text_options"]

#: Formats whose one file holds both the grains and the contacts.
_BOTH = ("graphml", "pegs-matrix", "vtk")


def text_options(args):
    """Reader options of text tables from ``--skiprows``, ``--header``, ``--comment``, ``--blocks``."""
    opt = {k: getattr(args, k) for k in ("skiprows", "header", "comment") if getattr(args, k, None) is not None}
    if getattr(args, "blocks", False):
        opt["blocks"] = True
    return opt

def detect(path, fmt="auto"):
    """The format of a file (``--format auto`` resolved)."""
    if fmt != "auto":
        return fmt
    return gio.detect_format(path)


def parse_columns(text):
    """``--columns i=c_pl[1],j=c_pl[2],fx=c_a[3]+c_a[6]`` -> ``{"i": "c_pl[1]", ..., "fx": [...]}``."""
    if text is None:
        return None
    out = {}
    for item in text.split(","):
        key, eq, val = item.partition("=")
        key, val = key.strip(), val.strip()
        if not eq or not key or not val:
            raise InputError(f"--columns needs NAME=COLUMN[+COLUMN...] items separated by commas, got {item!r}")
        if key in out:
            raise InputError(f"--columns names {key!r} twice")
        parts = [v.strip() for v in val.split("+")]
        if not all(parts):
            raise InputError(f"--columns: {item!r} has an empty term")
        out[key] = parts if len(parts) > 1 else parts[0]
    return out


def lammps_options(args):
    """``read_contacts``/``read_grains`` options from ``--log``, ``--columns``, ``--wall-contacts``, ``--wall-flag``."""
    opt = {}
    for name in ("log", "wall_contacts"):
        v = getattr(args, name, None)
        if v is not None:
            if not Path(v).is_file():
                raise FormatError(f"{v!r} (--{name.replace('_', '-')}): no such file")
            opt[name] = v
    if getattr(args, "wall_flag", None) is not None:
        opt["wall_flag"] = args.wall_flag
    cols = parse_columns(getattr(args, "columns", None))
    if cols is not None:
        opt["columns"] = cols
    return opt


def read_tables(paths, fmt="auto", frame=None, log=None, columns=None, wall_contacts=None, text=None,
                wall_flag=None):
    """Normal-form (grains, contacts) tables from one or two files.

    One file: a grains file (GraphML, LAMMPS grains dump, CSV …); GraphML,
    PeGS matrices (with their ParticleData), VTK files and multi-block text
    files (``text={"blocks": True}``: block 0 grains, block 1 contacts) also
    give the contacts. Two files: grains, then contacts. ``log``,
    ``columns`` (contacts) and ``wall_contacts`` go to the readers of LAMMPS
    dumps (``columns`` also to CSV contacts), ``wall_flag`` to the LAMMPS
    wall contacts (which rows touch the wall); ``text`` holds the options of
    text tables (``skiprows``, ``header``, ``comment``).
    """
    paths = [Path(p) for p in paths]
    text = dict(text or {})
    blocks = text.pop("blocks", False)
    if not 1 <= len(paths) <= 2:
        raise InputError(f"give one grains file and optionally one contacts file, got {len(paths)} files")
    for p in paths:
        if not p.is_file():
            raise FormatError(f"{str(p)!r}: no such file")
    kinds = [detect(p, fmt) for p in paths]
    if blocks and (len(paths) != 1 or kinds[0] != "csv"):
        raise InputError("--blocks reads grains (block 0) and contacts (block 1) from one text file")
    opt = {}
    if frame is not None:
        if kinds[0] in ("lammps", "liggghts"):
            opt["timestep"] = frame
        elif kinds[0] == "pegs":
            opt["frame"] = frame
        else:
            raise InputError(f"--frame applies to LAMMPS/LIGGGHTS dumps and PeGS files, not {kinds[0]}")
    lammps = ("lammps", "liggghts", "lammps-data")
    if (log is not None or wall_contacts is not None) and not any(k in lammps for k in kinds):
        raise InputError("--log and --wall-contacts apply to LAMMPS/LIGGGHTS dumps and data files")
    if wall_flag is not None and not any(k in lammps for k in kinds):
        raise InputError("--wall-flag applies to LAMMPS dumps")

    def options(kind):
        return {**opt, **text} if kind == "csv" else dict(opt)

    gopt = dict(options(kinds[0]), **({"log": log} if log is not None and kinds[0] in lammps else {}))
    grains = gio.read_grains(paths[0], format=kinds[0], **gopt, **({"block": 0} if blocks else {}))
    contacts = None
    if len(paths) == 2:
        copt = options(kinds[1])
        if kinds[1] == "pegs" and kinds[0] == "pegs":
            copt["grains"] = grains
        if kinds[1] in lammps:
            copt.update({k: v for k, v in (("log", log), ("wall_contacts", wall_contacts),
                                           ("wall_flag", wall_flag)) if v is not None})
        if columns is not None:
            copt["columns"] = columns
        contacts = gio.read_contacts(paths[1], format=kinds[1], **copt)
    elif columns is not None or wall_contacts is not None:
        raise InputError("--columns and --wall-contacts need a contacts file (the second INPUT)")
    elif blocks:
        contacts = gio.read_contacts(paths[0], format="csv", block=1, **text)
    elif kinds[0] in _BOTH:
        with warnings.catch_warnings():  # no edges here means "find them", not "no contacts"
            warnings.filterwarnings("ignore", r".*no contact rows", GranetWarning)
            contacts = gio.read_contacts(paths[0], format=kinds[0])
        if len(contacts) == 0:
            contacts = None
    return grains, contacts


def read_packing(paths, fmt="auto", frame=None, box=None, text=None, down=None, notes=None, **lammps):
    """``(pk, K or None, forces or None, source)`` from the input files.

    K is None when no contacts file was given (the caller finds contacts
    geometrically). ``lammps``: ``log``, ``columns``, ``wall_contacts``, ``wall_flag`` (see
    :func:`read_tables`); ``text``: options of text tables. ``down`` (a vector, ``--down``) must have one
    component per axis of the grains file. Without ``--down``, a LAMMPS
    run's ``fix gravity`` (from its log) gives the direction of gravity and
    its magnitude the weights (``mass * magnitude``); :func:`lammps_gravity`.
    What was taken from where is appended to ``notes`` (a list) when given.
    A ``sender`` column (external
    ids, as written by ``granet generate``) becomes grain indices in
    ``K.attrs["sender"]`` (-1 stays -1: the pair carries nothing).
    """
    grains, contacts = read_tables(paths, fmt, frame, text=text, **lammps)
    kw = {} if box is None else {"box": box}
    dim = 3 if "z" in grains.columns else 2
    if down is not None:
        if np.size(down) != dim:
            raise InputError(f"--down has {np.size(down)} component(s) but {paths[0]} holds a {dim}D "
                             f"packing; give {dim} (e.g. {'0,1' if dim == 2 else '0,0,1'})")
        kw["down"] = down
    kw.update(lammps_gravity(grains, dim, user_down=down is not None, notes=notes))
    pk, K, forces = gio.from_tables(grains, contacts, **kw)
    if contacts is None:
        K, forces = None, None
    source = " + ".join(str(p) for p in paths)
    return pk, K, forces, source


def parse_box(text):
    """``--box`` periods: ``W`` or ``W1,W2`` (``inf`` for an open axis)."""
    if text is None:
        return None
    try:
        vals = [float(v) for v in text.split(",")]
    except ValueError:
        raise InputError(f"--box needs numbers such as 40 or 40,40, got {text!r}") from None
    if not all(v > 0 for v in vals):
        raise InputError(f"--box periods must be > 0, got {text!r}")
    return np.array(vals)
