"""A LAMMPS text dump writer: grains and their per-grain results, for OVITO and LAMMPS ``read_dump``."""

import re
import shutil
from pathlib import Path

import numpy as np
import pandas as pd

from .._errors import InputError
from ..packing import Packing
from ._args import file_path, kind_of
from ._common import atomic_path

__all__ = ["write_dump"]

#: Columns of a results table that the packing itself gives (not written twice).
_FROM_PACKING = {"id", "x", "y", "z", "r", "radius"}


def _bounds(pk, box):
    """(3, 2) box bounds and the three boundary flags of the packing (or of ``box``)."""
    lo = (pk.centres - pk.radii[:, None]).min(axis=0) if pk.n else np.zeros(pk.dim)
    hi = (pk.centres + pk.radii[:, None]).max(axis=0) if pk.n else np.ones(pk.dim)
    periods = np.full(pk.dim - 1, np.inf) if pk.box is None else np.asarray(pk.box, float)
    b = np.array([[-0.5, 0.5]] * 3)
    flags = ["pp"] * 3
    for a in range(pk.dim):
        if a < pk.dim - 1 and np.isfinite(periods[a]):
            b[a] = (0.0, periods[a])  # granet keeps periodic coordinates in [0, L)
        else:
            b[a] = (lo[a], hi[a])
            flags[a] = "ff"
    if box is not None:
        given = np.asarray(box, float)
        if given.shape != (pk.dim, 2) or not np.all(given[:, 1] > given[:, 0]):
            raise InputError(f"write_dump: box must hold (lo, hi) with lo < hi for each of the {pk.dim} axes, "
                             f"got {np.asarray(box).tolist()}")
        b[:pk.dim] = given
    return b, flags


def _result_columns(pk, results):
    """``{name: values aligned with pk}`` of the results table's per-grain columns."""
    if results is None:
        return {}
    kind_of("write_dump", "results", results, pd.DataFrame, "a pandas DataFrame (e.g. gn.io.grain_results)",
            optional=True)
    if len(results) != pk.n:
        raise InputError(f"write_dump: results has {len(results)} rows, the packing {pk.n} grains")
    if "id" in results.columns:
        ids = pd.Index(np.asarray(results["id"]))
        if ids.has_duplicates:
            raise InputError(f"write_dump: results column 'id' repeats grain {ids[ids.duplicated()][0]!r}")
        missing = pd.Index(pk.ids).difference(ids)
        if len(missing):
            raise InputError(f"write_dump: results has no row for grain id {missing[0]!r}")
        order = ids.get_indexer(pk.ids)
    else:
        order = np.arange(pk.n)
    out = {}
    for name in results.columns:
        if name in _FROM_PACKING:
            continue
        label = str(name)
        if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_\[\]]*", label):
            raise InputError(f"write_dump: column name {label!r} cannot be a dump column (letters, digits, _ and "
                             "[] only, not starting with a digit)")
        v = results[name].to_numpy()[order]
        if v.dtype.kind == "b":
            v = v.astype(np.int64)
        elif v.dtype.kind not in "iuf":
            raise InputError(f"write_dump: column {label!r} is not numeric ({v.dtype}); a dump holds numbers")
        out[label] = v
    return out


def _snapshot(pk, results, timestep, box):
    b, flags = _bounds(pk, box)
    cols = _result_columns(pk, results)
    if "type" not in cols:
        cols = {"type": np.ones(pk.n, np.int64), **cols}
    xyz = np.zeros((pk.n, 3))
    xyz[:, :pk.dim] = pk.centres
    table = pd.DataFrame({"id": np.asarray(pk.ids), "type": cols.pop("type"), "x": xyz[:, 0], "y": xyz[:, 1],
                          "z": xyz[:, 2], "radius": pk.radii, **cols})
    head = (f"ITEM: TIMESTEP\n{int(timestep)}\nITEM: NUMBER OF ATOMS\n{pk.n}\n"
            f"ITEM: BOX BOUNDS {' '.join(flags)}\n"
            + "".join(f"{lo!r} {hi!r}\n" for lo, hi in b.tolist())
            + f"ITEM: ATOMS {' '.join(table.columns)}\n")
    return head, table


def write_dump(path, pk, results=None, *, timestep=0, append=False, box=None):
    """Write a packing (and per-grain results) as a LAMMPS text dump, atomically.

    A ``dump custom`` snapshot: ``ITEM: TIMESTEP``, ``NUMBER OF ATOMS``,
    ``BOX BOUNDS`` and ``ATOMS id type x y z radius`` followed by the numeric
    columns of ``results`` (e.g. ``layer``, ``weight``, ``chain``,
    ``rattler``; booleans as 0/1). OVITO reads it (``radius`` as the particle
    radius, the rest as particle properties), so does LAMMPS ``read_dump``
    (``x y z``, ``box yes``) and :func:`granet.io.read_grains` (the result
    columns kept). Floats are written with 17 significant digits (read back
    exactly). 2D packings get ``z = 0`` and the z bounds -0.5 0.5 (LAMMPS
    wants z periodic in 2D).

    Parameters
    ----------
    path : path
    pk : Packing
    results : DataFrame, optional
        One row per grain: aligned by its ``id`` column when it has one
        (:func:`granet.io.grain_results`), else by row order. Its ``id``,
        ``x``, ``y``, ``z``, ``r`` are the packing's and are not repeated;
        a ``type`` column replaces the default type 1.
    timestep : int, default 0
    append : bool, default False
        Add this snapshot after those already in ``path`` (several frames in
        one file, as ``dump ... every N`` writes them); the file is rewritten
        to a temporary copy and renamed, so a reader never sees half a frame.
        Each append copies the file: for a long sequence, write one file per
        frame (``frame_<timestep>.dump``), which :func:`granet.io.iter_frames`
        reads back as a glob pattern.
    box : array_like, shape (D, 2), optional
        Box bounds ``(lo, hi)`` per axis. Default: periodic horizontal axes of
        ``pk.box`` as ``pp`` from 0 to the period (granet keeps periodic
        coordinates in ``[0, L)``), the other axes ``ff`` bounding the grains.

    Raises
    ------
    InputError
        Results not matching the packing (rows, ids), a non-numeric column or
        one whose name cannot be a dump column, ``append`` to a file that is
        not a LAMMPS dump or whose last timestep is not below ``timestep``.

    Examples
    --------
    >>> import granet as gn, pathlib, tempfile
    >>> pk = gn.Packing([[0.0, 1.0], [2.0, 1.0], [1.0, 1.0 + 3 ** 0.5]], 1.0, ids=[7, 8, 9])
    >>> res = gn.io.grain_results(pk, gn.propagate(gn.transmission(pk, gn.contacts(pk))))
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "grains.dump"
    >>> gn.io.write_dump(path, pk, res[["id", "weight"]], timestep=100)
    >>> print(path.read_text())
    ITEM: TIMESTEP
    100
    ITEM: NUMBER OF ATOMS
    3
    ITEM: BOX BOUNDS ff ff pp
    -1.0 3.0
    0.0 3.732050807568877
    -0.5 0.5
    ITEM: ATOMS id type x y z radius weight
    7 1 0 1 0 1 4.7123889803846897
    8 1 2 1 0 1 4.7123889803846897
    9 1 1 2.7320508075688772 0 1 3.1415926535897931
    <BLANKLINE>
    >>> gn.io.write_dump(path, pk, res[["id", "weight"]], timestep=200, append=True)
    >>> gn.io.frames(path), gn.io.read_grains(path, timestep=200)["weight"].tolist()[2]
    ([100, 200], 3.141592653589793)
    """
    path = Path(file_path("write_dump", path, "path, pk", pk))
    kind_of("write_dump", "pk", pk, Packing, "a Packing")
    if isinstance(timestep, bool) or not isinstance(timestep, (int, np.integer)) or timestep < 0:
        raise InputError(f"write_dump: timestep must be an integer >= 0, got {timestep!r}")
    if path.is_dir():
        raise InputError(f"cannot write the dump {str(path)!r}: it is a folder")
    head, table = _snapshot(pk, results, timestep, box)
    previous = path.is_file() and append
    if previous:
        from ._lammps import snapshots

        with open(path, "rb") as fh:
            start = fh.read(64).lstrip()
        if not start.startswith(b"ITEM: TIMESTEP"):
            raise InputError(f"write_dump: cannot append to {str(path)!r}: it is not a LAMMPS dump")
        last = snapshots(path)[-1].timestep
        if last >= timestep:
            raise InputError(f"write_dump: {str(path)!r} ends at timestep {last}; append a later one "
                             f"(got {timestep})")
    with atomic_path(path) as tmp:
        with open(tmp, "w", encoding="ascii", newline="\n") as fh:
            if previous:
                with open(path, encoding="ascii", newline="") as old:
                    shutil.copyfileobj(old, fh)
            fh.write(head)
            table.to_csv(fh, sep=" ", header=False, index=False, float_format="%.17g", lineterminator="\n")
