"""Reading the command line's input files into a packing, its contacts and forces."""

from pathlib import Path

import numpy as np

from .. import io as gio
from .._errors import FormatError, InputError

__all__ = ["read_tables", "read_packing", "detect"]

def detect(path, fmt="auto"):
    """The format of a file (``--format auto`` resolved)."""
    if fmt != "auto":
        return fmt
    return gio.detect_format(path)


def read_tables(paths, fmt="auto", frame=None):
    """Normal-form (grains, contacts) tables from one or two files.

    One file: a grains file (GraphML, LAMMPS grains dump, CSV …); GraphML
    also gives the contacts. Two files: grains, then contacts.
    """
    paths = [Path(p) for p in paths]
    if not 1 <= len(paths) <= 2:
        raise InputError(f"give one grains file and optionally one contacts file, got {len(paths)} files")
    for p in paths:
        if not p.is_file():
            raise FormatError(f"{str(p)!r}: no such file")
    kinds = [detect(p, fmt) for p in paths]
    opt = {}
    if frame is not None:
        if kinds[0] in ("lammps", "liggghts"):
            opt["timestep"] = frame
        elif kinds[0] == "pegs":
            opt["frame"] = frame
        else:
            raise InputError(f"--frame applies to LAMMPS/LIGGGHTS dumps and PeGS files, not {kinds[0]}")
    grains = gio.read_grains(paths[0], format=kinds[0], **opt)
    contacts = None
    if len(paths) == 2:
        copt = dict(opt)
        if kinds[1] == "pegs" and kinds[0] == "pegs":
            copt["grains"] = grains
        contacts = gio.read_contacts(paths[1], format=kinds[1], **copt)
    elif kinds[0] == "graphml":
        contacts = gio.read_contacts(paths[0], format="graphml")
        if len(contacts) == 0:
            contacts = None
    return grains, contacts


def read_packing(paths, fmt="auto", frame=None, box=None):
    """``(pk, K or None, forces or None, source)`` from the input files.

    K is None when no contacts file was given (the caller finds contacts
    geometrically).
    """
    grains, contacts = read_tables(paths, fmt, frame)
    kw = {} if box is None else {"box": box}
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
