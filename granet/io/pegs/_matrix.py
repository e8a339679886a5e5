"""PeGS dense adjacency matrices (``*_NormWeightedAdjacencyMatrix.dlm`` …) and ``*_ParticleData.dlm``.

The photoelastic grain solver (PeGS, Kollmer & Daniels 2017) fits the
contact forces of each disk separately. Its post-processing writes, per
image, N x N comma-separated matrices whose row ``k`` belongs to the k-th
disk (the disk whose fringe pattern was fitted) and whose column ``m`` is
the neighbour: entry ``[k, m]`` is the force that disk ``m`` exerts on disk
``k`` *as fitted on disk k*. The two fits of one contact differ, and weak
contacts are often found from one side only, so the matrices are not
symmetric. Wall contacts are not in the matrices (PeGS keeps only positive
neighbour ids there).

``*_ParticleData.dlm`` holds one row per disk, in matrix order, with five
unlabelled columns. What granet knows of them comes from the one public
reader of these files (Henkes' RigidLibrary, ``Configuration.ReadExpdata``,
which takes columns 2-4 as ``x, y, r``) and from the files themselves:
column 1 is the disk number ``1 … N`` (row k of the matrices is disk k),
columns 2-3 the centre in image pixels (y down), column 4 the radius in
pixels. Column 5 is not documented upstream (it is zero for disks without
any fitted contact); granet keeps it as ``pegs_col5`` and gives it no meaning.
"""

import re
import warnings
from pathlib import Path

import numpy as np
import pandas as pd

from ..._errors import FormatError, GranetWarning, InputError
from .._common import EXACT_FLOATS, read_delimited
from ..tables._normal import check_contacts, check_grains

__all__ = ["MATRIX_SUFFIXES", "matrix_files", "read_pegs_matrix_contacts", "read_pegs_matrix_grains",
           "is_dense_matrix", "is_particle_data"]

#: File-name endings of the PeGS matrices and the normal-form column each gives.
MATRIX_SUFFIXES = {
    "NormWeightedAdjacencyMatrix.dlm": "fn",
    "TanWeightedAdjacencyMatrix.dlm": "ft",
    "AbsWeightedAdjacencyMatrix.dlm": "fabs",
    "BinaryAdjacencyMatrix.dlm": "binary",
}
PARTICLE_SUFFIX = "ParticleData.dlm"
_KINDS = {"norm": "fn", "tan": "ft", "abs": "fabs", "binary": "binary"}
#: Smallest N for which a square numeric table is taken for a matrix by content
#: (smaller squares are ambiguous with headerless tables: pass format="pegs-matrix").
MIN_DETECT_N = 7


def _prefix(path):
    """(folder, prefix, kind) when the name follows the PeGS convention, else (folder, None, None)."""
    p = Path(path)
    for suf, kind in list(MATRIX_SUFFIXES.items()) + [(PARTICLE_SUFFIX, "particles")]:
        if p.name.endswith(suf):
            return p.parent, p.name[: -len(suf)], kind
    return p.parent, None, None


def matrix_files(path):
    """``{kind: path}`` of the PeGS files sharing ``path``'s prefix (``fn``, ``ft``, ``fabs``,
    ``binary``, ``particles``); a file not named by the convention gives ``{}``."""
    folder, prefix, _ = _prefix(path)
    if prefix is None:
        return {}
    out = {}
    for suf, kind in list(MATRIX_SUFFIXES.items()) + [(PARTICLE_SUFFIX, "particles")]:
        q = folder / (prefix + suf)
        if q.is_file():
            out[kind] = q
    return out


def _first_line(path, limit=1 << 20):
    with open(path, "rb") as fh:
        return fh.readline(limit).decode("utf-8", "replace").strip()


def _fields(line):
    sep = "," if "," in line else None
    return [t.strip() for t in line.split(sep)] if sep else line.split()


def _numbers(tokens):
    try:
        return [float(t) for t in tokens]
    except ValueError:
        return None


def is_dense_matrix(path, min_n=MIN_DETECT_N):
    """Whether ``path`` looks like a dense N x N matrix: numeric, square, zero first diagonal entry.

    Reads the first line and counts lines (only when the file size is
    compatible with a square table), never the whole table.
    """
    first = _first_line(path)
    vals = _numbers(_fields(first)) if first else None
    if not vals or len(vals) < min_n or vals[0] != 0.0:
        return False
    n = len(vals)
    if Path(path).stat().st_size < 2 * n * n - 1:  # n lines of n fields need >= 2n - 1 bytes each
        return False
    with open(path, "rb") as fh:
        lines = 0
        tail = b"\n"
        for chunk in iter(lambda: fh.read(1 << 22), b""):
            lines += chunk.count(b"\n")
            tail = chunk[-1:]
            if lines > n + 1:
                return False
    lines += tail != b"\n"
    return lines == n


def is_particle_data(path):
    """Whether ``path`` is a 5-column headerless table with PeGS matrices of the same N beside it."""
    first = _first_line(path)
    vals = _numbers(_fields(first)) if first else None
    if not vals or len(vals) != 5:
        return False
    files = matrix_files(path)
    return any(k in files for k in MATRIX_SUFFIXES.values())


def _read_matrix(path, n=None):
    """A dense matrix file as float64 (vectorised: pandas' C parser); errors name line and column."""
    path = Path(path)
    if not path.is_file():
        raise FormatError(f"{str(path)!r}: no such file")
    first = _first_line(path)
    if not first:
        raise FormatError(f"{str(path)!r}: the file is empty")
    sep = "," if "," in first else r"\s+"
    ncol = len(_fields(first))
    try:
        df = pd.read_csv(path, sep=sep, header=None, engine="c", dtype=np.float64,
                         skip_blank_lines=True, names=range(ncol), **EXACT_FLOATS)
    except ValueError as exc:  # non-numeric field or wrong field count
        m = re.search(r"Expected (\d+) fields in line (\d+), saw (\d+)", str(exc))
        if m:
            raise FormatError(f"{str(path)!r} line {m.group(2)}: a PeGS matrix row has {m.group(1)} "
                              f"entries, this one {m.group(3)}") from None
        bad = pd.read_csv(path, sep=sep, header=None, engine="c", dtype=str, names=range(ncol))
        num = bad.apply(pd.to_numeric, errors="coerce")
        k, c = np.argwhere(num.isna().to_numpy() & bad.notna().to_numpy())[0]
        raise FormatError(f"{str(path)!r} line {k + 1} column {c + 1}: matrix entry "
                          f"{bad.iat[k, c]!r} is not a number") from None
    a = df.to_numpy()
    if np.isnan(a).any():
        k, c = np.argwhere(np.isnan(a))[0]
        raise FormatError(f"{str(path)!r} line {k + 1} column {c + 1}: matrix entry is missing or NaN "
                          f"(row shorter than the first, {ncol} entries?)")
    if a.shape[0] != a.shape[1]:
        raise FormatError(f"{str(path)!r}: a PeGS adjacency matrix is N x N, this one is "
                          f"{a.shape[0]} x {a.shape[1]}")
    if n is not None and a.shape[0] != n:
        raise FormatError(f"{str(path)!r}: {a.shape[0]} x {a.shape[0]} matrix, but the other files "
                          f"describe {n} disks")
    d = np.flatnonzero(np.diag(a) != 0)
    if len(d):
        raise FormatError(f"{str(path)!r} line {d[0] + 1} column {d[0] + 1}: disk {d[0] + 1} is in contact "
                          "with itself (non-zero diagonal entry)")
    return a


def _sources(path, files):
    """``{column: path}`` of the matrices to read, from the given file and its siblings."""
    files = {} if files is None else dict(files)
    unknown = set(files) - set(_KINDS) - {"particles"}
    if unknown:
        raise InputError(f"unknown PeGS file kind(s) {sorted(unknown)}; use {sorted(_KINDS)} and 'particles'")
    out = {_KINDS[k]: Path(v) for k, v in files.items() if k != "particles"}
    parts = files.get("particles")
    found = matrix_files(path)
    _, _, kind = _prefix(path)
    for k, v in found.items():
        if k == "particles":
            parts = parts or v
        else:
            out.setdefault(k, v)
    if kind is None and not out:
        raise InputError(f"{str(path)!r} is not named like a PeGS matrix (…_NormWeightedAdjacencyMatrix.dlm, "
                         "…_TanWeightedAdjacencyMatrix.dlm, …_BinaryAdjacencyMatrix.dlm); say what it "
                         "holds with files={'norm': path} (or 'tan', 'abs', 'binary')")
    return out, (None if parts is None else Path(parts))


def read_pegs_matrix_grains(path, files=None):
    """Grains from ``*_ParticleData.dlm`` (or the one beside a PeGS matrix); see the module notes.

    Columns: ``id`` (column 1), ``x``, ``y``, ``r`` (columns 2-4, pixels,
    image coordinates) and ``pegs_col5`` (column 5, kept without a meaning).
    """
    p = Path(path)
    _, _, kind = _prefix(p)
    if kind != "particles":
        found = dict(files or {}).get("particles") or matrix_files(p).get("particles")
        if found is None:
            raise FormatError(f"{str(p)!r}: no …{PARTICLE_SUFFIX} beside this PeGS matrix; read the "
                              "positions from their own file")
        p = Path(found)
    df = read_delimited(p, delimiter=",", header=False)
    if df.shape[1] != 5:
        raise FormatError(f"{str(p)!r} line {df.attrs['line_offset']}: a PeGS ParticleData file has 5 "
                          f"columns (id, x, y, r, a fifth kept as pegs_col5), this one has {df.shape[1]}")
    df = df.set_axis(["id", "x", "y", "r", "pegs_col5"], axis=1)
    out = check_grains(df)
    ids = out["id"].to_numpy()
    if not np.array_equal(ids, np.arange(1, len(ids) + 1)):
        k = int(np.flatnonzero(ids != np.arange(1, len(ids) + 1))[0])
        raise FormatError(f"{str(p)!r} line {k + 1}: PeGS numbers disks 1 … N in matrix order; row {k + 1} "
                          f"has id {ids[k]}")
    out.attrs["report"] = {"format": "PeGS ParticleData", "columns": "id x y r pegs_col5 (pegs_col5: "
                           "undocumented upstream, kept without meaning)"}
    return out


def _entries(a):
    """Row, column and value of the non-zero entries (vectorised)."""
    r, c = np.nonzero(a)
    return r.astype(np.int64), c.astype(np.int64), a[r, c]


def read_pegs_matrix_contacts(path, files=None, one_sided="keep", grains=None):
    """Contacts from PeGS dense adjacency matrices (normal, tangential, binary; any subset).

    Parameters
    ----------
    path : path
        Any of the matrices (or the ParticleData file); the others with the
        same prefix are found beside it.
    files : dict, optional
        ``{"norm"|"tan"|"abs"|"binary"|"particles": path}`` for files not
        named by the PeGS convention (these win over the ones found).
    one_sided : {"keep", "drop", "error"}
        Contacts fitted on one disk only (entry ``[i, j]`` without ``[j, i]``)
        are kept with their single value (default), dropped (what PeGS's own
        post-processing does before symmetrising), or refused.
    grains : DataFrame, optional
        A grains table whose ``id`` column, in matrix order, replaces PeGS'
        disk numbers ``1 … N``.

    Returns
    -------
    DataFrame
        One row per undirected contact, ``i < j`` (disk numbers): ``fn``, ``ft``
        [, ``fabs``] are the **mean of the two fits** when both disks saw the
        contact, else the single fit; ``fn_ij`` (fitted on disk ``i``, row
        ``i`` of the matrix), ``fn_ji`` (fitted on ``j``; NaN when absent),
        likewise ``ft_ij``/``ft_ji``, and ``sides`` (1 or 2). Wall contacts
        are not in PeGS matrices. The sign convention of the tangential
        force is PeGS's own (each disk's fit; the two fits of one contact
        agree in sign), kept as given.

    Notes
    -----
    A contact exists where the binary matrix is non-zero when it is given,
    else where any force matrix is. ``attrs["report"]``: ``files`` (what was
    read), ``disks``, ``entries`` (directed), ``contacts``, ``one_sided``
    (DataFrame ``i, j, fitted_on``) and ``negative`` (entries with ``fn < 0``).
    """
    if one_sided not in ("keep", "drop", "error"):
        raise InputError(f"one_sided must be 'keep', 'drop' or 'error', got {one_sided!r}")
    src, parts = _sources(path, files)
    if not src:
        raise FormatError(f"{str(path)!r}: no PeGS adjacency matrix found (…_NormWeightedAdjacencyMatrix.dlm "
                          "and friends)")
    n = None
    mats = {}
    for col in ("binary", "fn", "ft", "fabs"):
        if col in src:
            mats[col] = _read_matrix(src[col], n)
            n = mats[col].shape[0]
    if "binary" in mats:
        b = mats["binary"]
        bad = (b != 0) & (b != 1)
        if bad.any():
            k, c = np.argwhere(bad)[0]
            raise FormatError(f"{str(src['binary'])!r} line {k + 1} column {c + 1}: a binary adjacency "
                              f"matrix holds 0 or 1, found {b[k, c]!r}")
        support = b != 0
    else:
        support = np.zeros((n, n), dtype=bool)
        for col in ("fn", "ft", "fabs"):
            if col in mats:
                support |= mats[col] != 0
    r, c = np.nonzero(support)
    r = r.astype(np.int64)
    c = c.astype(np.int64)
    vals = {col: mats[col][r, c] for col in ("fn", "ft", "fabs") if col in mats}
    # pair the two directions: key of the undirected contact, direction flag
    a, bb = np.minimum(r, c), np.maximum(r, c)
    key = a * n + bb
    fwd = r < c  # fitted on the disk with the smaller number
    order = np.lexsort((~fwd, key))
    key, fwd, r, c = key[order], fwd[order], r[order], c[order]
    vals = {k: v[order] for k, v in vals.items()}
    uk, start, count = np.unique(key, return_index=True, return_counts=True)
    i = uk // n
    j = uk % n
    has_ij = fwd[start]                       # first of each group is the forward fit when it exists
    second = np.minimum(start + 1, len(key) - 1)
    two = count == 2
    out = {"i": i, "j": j}
    for col, v in vals.items():
        v_ij = np.where(has_ij, v[start], np.nan)
        v_ji = np.where(two, v[second], np.where(has_ij, np.nan, v[start]))
        out[col] = np.where(two, 0.5 * (v[start] + v[second]), v[start])
        if col in ("fn", "ft"):
            out[col + "_ij"], out[col + "_ji"] = v_ij, v_ji
    out["sides"] = count.astype(np.int64)
    tab = pd.DataFrame(out)
    if grains is not None:
        ids = np.asarray(grains["id"])
        if len(ids) != n:
            raise InputError(f"grains has {len(ids)} rows but the PeGS matrices describe {n} disks")
    else:
        ids = np.arange(1, n + 1)
    lone = ~two
    fit = np.where(has_ij, i, j)[lone]              # matrix index of the disk that saw the contact
    other = np.where(has_ij, j, i)[lone]
    one_rep = pd.DataFrame({"i": ids[i[lone]], "j": ids[j[lone]], "fitted_on": ids[fit]})
    first = next(iter(src.values()))
    if lone.any():
        if one_sided == "error":
            raise FormatError(f"{str(first)!r} line {fit[0] + 1} column {other[0] + 1}: {int(lone.sum())} "
                              f"contacts are fitted on one disk only, e.g. disks {ids[fit[0]]} and "
                              f"{ids[other[0]]}")
        act = "dropped" if one_sided == "drop" else "kept with their single fit"
        warnings.warn(f"{str(first)!r}: {int(lone.sum())} contacts are fitted on one disk only ({act}; see "
                      "attrs['report']['one_sided'])", GranetWarning, stacklevel=3)
        if one_sided == "drop":
            tab = tab[two]
    neg = pd.DataFrame(columns=["i", "j", "fitted_on", "fn"])
    if "fn" in mats:
        m = vals["fn"] < 0
        neg = pd.DataFrame({"i": ids[np.minimum(r, c)[m]], "j": ids[np.maximum(r, c)[m]],
                            "fitted_on": ids[r[m]], "fn": vals["fn"][m]})
        if m.any():
            warnings.warn(f"{str(src['fn'])!r}: {int(m.sum())} fitted normal forces are negative (kept; "
                          "see attrs['report']['negative'])", GranetWarning, stacklevel=3)
    tab = tab.assign(i=ids[tab["i"].to_numpy()], j=ids[tab["j"].to_numpy()], wall="")
    tab = tab.reset_index(drop=True)
    tab.attrs = {"source": str(first)}
    tab.attrs["report"] = {
        "format": "PeGS dense adjacency matrices",
        "files": {k: str(v) for k, v in src.items()} | ({} if parts is None else {"particles": str(parts)}),
        "disks": int(n), "entries": int(len(r)), "contacts": int(len(tab)),
        "merge": "mean of the two fits; one-sided contacts: " + one_sided,
        "one_sided": one_rep, "negative": neg,
    }
    return check_contacts(tab)
