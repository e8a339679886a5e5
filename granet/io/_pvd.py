"""A sequence of frames for ParaView: a ``.pvd`` collection of per-frame ``.vtp`` files.

ParaView opens a ``.pvd`` file (VTK's XML *Collection*) as one time-dependent dataset: each
``<DataSet timestep="…" file="…"/>`` entry is one frame, read when the time slider reaches it.
Each frame is written by :func:`granet.io.write_vtp` (grains as points with their radius and
per-grain columns, contacts as lines with their force and other per-contact columns; the
``vtk`` extra).
"""

import html
from pathlib import Path

import numpy as np
import pandas as pd

from .._errors import InputError
from ._args import file_path
from .tables import to_tables
from .vtk import write_vtp

__all__ = ["write_pvd"]


def _tables(item, k):
    """``(label, grains, contacts)`` of one item: a table triple or a Frame-like tuple."""
    if not isinstance(item, tuple) or len(item) < 2:
        raise InputError(f"write_pvd: frame {k} must be (label, grains, contacts) tables or a "
                         f"granet.io.Frame, got {type(item).__name__}")
    label, second = item[0], item[1]
    if isinstance(second, pd.DataFrame):
        contacts = item[2] if len(item) > 2 else None
        if contacts is not None and not isinstance(contacts, pd.DataFrame):
            raise InputError(f"write_pvd: frame {label!r}: contacts must be a DataFrame or None")
        return label, second, contacts
    pk, K = second, item[2] if len(item) > 2 else None
    forces = item[3] if len(item) > 3 else None
    grains, contacts = to_tables(pk, K)
    if contacts is not None and forces is not None and np.ndim(forces) == 2 and len(forces) == len(contacts):
        for a, col in zip("xyz", np.asarray(forces, float).T):
            contacts[f"f{a}"] = col
    return label, grains, contacts


def _timestep(label, k):
    try:
        v = float(label)
    except (TypeError, ValueError):
        return k
    return int(v) if v.is_integer() else v


def write_pvd(path, frames, *, folder=None):
    """Write a ParaView ``.pvd`` collection with one ``.vtp`` file per frame.

    Parameters
    ----------
    path : path
        The ``.pvd`` file. The frames go to ``folder`` (default: ``<out stem>/`` beside it) as
        ``frame=<label>.vtp``; the ``.pvd`` refers to them by relative path and is written
        last, atomically.
    frames : iterable
        Consumed once, one frame at a time. Each item is ``(label, grains, contacts)`` tables
        (``grains``: ``id, x, y [, z], r`` and per-grain result columns; ``contacts``: ``i, j``
        and per-contact columns such as ``fx fy``, ``fn``, ``chain``; as
        :func:`granet.io.write_vtp` takes them), or a :class:`granet.io.Frame` ``(label,
        packing, contacts, forces)`` (its tables by :func:`granet.io.to_tables`, the forces as
        ``fx fy [fz]``).

    Returns
    -------
    Path
        The ``.pvd`` file. Its ``timestep`` attributes are the frame labels when they are
        numbers (LAMMPS timesteps), else the frames' positions.

    Examples
    --------
    >>> import granet as gn, pandas as pd, tempfile, os
    >>> g = pd.DataFrame({"id": [1, 2], "x": [0.0, 2.0], "y": [1.0, 1.0], "r": 1.0})
    >>> c = pd.DataFrame({"i": [1], "j": [2], "fn": [0.5], "chain": [0]})
    >>> path = gn.io.write_pvd(os.path.join(tempfile.mkdtemp(), "run.pvd"),
    ...                        [(0, g, c), (100, g, c.iloc[:0])])
    >>> sorted(os.listdir(path.with_suffix("")))
    ['frame=0.vtp', 'frame=100.vtp']
    >>> print(path.read_text().splitlines()[3].strip())
    <DataSet timestep="0" group="" part="0" file="run/frame=0.vtp"/>
    """
    out = Path(file_path("write_pvd", path, "path, frames", frames))
    if out.suffix.lower() != ".pvd":
        raise InputError(f"write_pvd: {str(out)!r} should end in .pvd (a ParaView collection)")
    if not out.parent.is_dir():
        raise InputError(f"write_pvd: folder {str(out.parent)!r} does not exist")
    folder = Path(folder) if folder is not None else out.with_suffix("")
    folder.mkdir(parents=True, exist_ok=True)
    entries, seen = [], set()
    for k, item in enumerate(frames):
        label, grains, contacts = _tables(item, k)
        if str(label) in seen:
            raise InputError(f"write_pvd: frame label {label!r} is repeated")
        seen.add(str(label))
        path = folder / f"frame={label}.vtp"
        write_vtp(path, grains, contacts)
        try:
            rel = path.relative_to(out.parent)
        except ValueError:
            rel = path.absolute()
        entries.append((_timestep(label, k), rel.as_posix()))
    lines = ['<?xml version="1.0"?>',
             '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">', "  <Collection>"]
    lines += [f'    <DataSet timestep="{t}" group="" part="0" file="{html.escape(f, quote=True)}"/>'
              for t, f in entries]
    lines += ["  </Collection>", "</VTKFile>", ""]
    tmp = out.with_name(f".{out.name}.tmp")
    try:
        tmp.write_text("\n".join(lines), encoding="utf-8")
        tmp.replace(out)
    finally:
        tmp.unlink(missing_ok=True)
    return out
