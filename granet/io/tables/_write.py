"""Writers: per-grain and per-contact results to CSV or Parquet, atomically."""

from pathlib import Path

import numpy as np
import pandas as pd

from ..._errors import InputError
from ...layering import Layering
from ...network import GrainGraph
from ...packing import Packing
from ...transmissions import Transmission
from ...weights import Propagation
from .._args import file_path, kind_of
from .._common import atomic_path
from ._csv_write import write_csv
from ._meta import header_lines, meta_of, packing_meta
from ._normal import contact_columns, with_wall_rows

__all__ = ["write_table", "grain_results", "contact_results", "transmission_table", "write_grains",
           "write_contacts"]

_CSV = {".csv": ",", ".tsv": "\t", ".txt": ","}
_PARQUET = (".parquet", ".pq")


def write_table(path, table, format=None):
    """Write a DataFrame to CSV (``.csv``/``.tsv``/``.txt``) or Parquet (``.parquet``), atomically.

    The file is written to a temporary file in the same folder and renamed
    over ``path`` (``os.replace``), so readers never see a partial file and an
    error leaves any previous file untouched. CSV floats are written with the
    shortest digits that read back as the same double (``repr``'s;
    :mod:`granet.io.tables._csv_write`), so reading gives back the same numbers. The
    periodic box of a grains table (``table.attrs["periods"]``, as
    :func:`to_tables` sets it) is kept: in Parquet metadata, or as a first
    line ``# granet periods: L1 [L2]`` of CSV/TSV, which :func:`read_grains`
    reads back. So are the metadata of :mod:`granet.io.tables._meta` (``down``,
    floor height and policy, integer columns of a table with wall rows), as
    a ``# granet meta: {json}`` line or Parquet metadata.

    Parameters
    ----------
    path : path
    table : DataFrame
    format : {"csv", "tsv", "parquet"}, optional
        Default from the file extension.
    """
    path = Path(file_path("write_table", path, "path, table", table))
    kind_of("write_table", "table", table, pd.DataFrame, "a pandas DataFrame")
    kind_of("write_table", "format", format, str, "'csv', 'tsv' or 'parquet'", optional=True)
    ext = path.suffix.lower()
    if format is None:
        format = "parquet" if ext in _PARQUET else ("tsv" if ext == ".tsv" else "csv" if ext in _CSV else None)
    if format not in ("csv", "tsv", "parquet"):
        raise InputError(f"cannot tell the format of {str(path)!r}; use .csv, .tsv or .parquet, or format=")
    if path.is_dir():
        raise InputError(f"cannot write the table {str(path)!r}: it is a folder")
    if format == "parquet":
        _check_parquet_columns(table, path)
    with atomic_path(path) as tmp:
        if format == "parquet":
            out = table.copy(deep=False)   # (only its attrs change: no copy of the columns)
            out.attrs = {k: v for k, v in table.attrs.items() if k == "periods"} | meta_of(table.attrs)
            out.to_parquet(tmp, engine="pyarrow", index=False)
        else:
            with open(tmp, "w", encoding="utf-8", newline="") as fh:
                fh.writelines(header_lines(table.attrs))
                write_csv(fh, table, sep="\t" if format == "tsv" else ",")


def _check_parquet_columns(table, path):
    """Parquet columns have one type: refuse an object column mixing numbers and text, naming it."""
    for col in table.columns:
        s = table[col]
        if s.dtype.kind != "O":
            continue
        kinds = {("number" if isinstance(v, (int, float, np.number)) and not isinstance(v, bool) else
                  type(v).__name__) for v in s.dropna().tolist()}
        if len(kinds) > 1:
            raise InputError(f"cannot write {str(path)!r} as Parquet: column {col!r} mixes "
                             f"{' and '.join(sorted(kinds))} values (a Parquet column has one type); "
                             "convert it, e.g. table[col].astype(str), or write CSV")


def grain_results(pk, propagation=None, layering=None, **columns):
    """A per-grain results table.

    Parameters
    ----------
    pk : Packing
    propagation : Propagation, optional
        Adds ``weight`` (:math:`w_i`), ``floor`` (weight passed to the floor)
        and ``unsupported``.
    layering : Layering, optional
        Adds ``layer`` (-1 unreached) and ``element``.
    **columns : array_like, shape (N,)
        More per-grain columns (e.g. ``chain=mask`` for force-chain membership).

    Returns
    -------
    DataFrame
        ``id, x, y[, z], r, w0, on_floor`` and the columns above.

    Examples
    --------
    >>> import granet as gn
    >>> pk = gn.Packing([[0.0, 1.0], [2.0, 1.0], [1.0, 1.0 + 3 ** 0.5]], 1.0, weights=1.0)
    >>> res = gn.propagate(gn.transmission(pk, gn.contacts(pk)))
    >>> gn.io.grain_results(pk, res)["floor"].tolist()
    [1.5, 1.5, 0.0]
    """
    return _grain_results("grain_results", pk, propagation, layering, columns)


def _grain_results(fn, pk, propagation, layering, columns):
    kind_of(fn, "pk", pk, Packing, "a Packing")
    kind_of(fn, "propagation", propagation, Propagation, "a Propagation", optional=True)
    kind_of(fn, "layering", layering, Layering, "a Layering", optional=True)
    n = pk.n
    for name, res, field in (("propagation", propagation, "weights"), ("layering", layering, "layer")):
        if res is not None and len(getattr(res, field)) != n:
            raise InputError(f"{fn}: argument {name} has {len(getattr(res, field))} grains, the packing {n}")
    out = {"id": np.asarray(pk.ids)}
    for k in range(pk.dim):
        out["xyz"[k]] = pk.centres[:, k]
    out["r"] = pk.radii
    out["w0"] = pk.weights
    out["on_floor"] = np.asarray(pk.on_floor)
    if propagation is not None:
        out["weight"] = np.asarray(propagation.weights)
        out["floor"] = np.asarray(propagation.floor)
        out["unsupported"] = np.asarray(propagation.unsupported)
    if layering is not None:
        out["layer"] = np.asarray(layering.layer)
        out["element"] = np.asarray(layering.element)
    for name, val in columns.items():
        v = np.asarray(val)
        if v.shape != (n,):
            raise InputError(f"column {name!r} must have shape ({n},), got {v.shape}")
        out[name] = v
    return pd.DataFrame(out)


def contact_results(K, transmission=None, propagation=None, **columns):
    """A per-contact results table: the pairs of K with what each transmits.

    Parameters
    ----------
    K : Contacts
        With a packing (for external ids).
    transmission : Transmission, optional
        Adds ``sender`` (external id of the grain passing weight through the
        contact, or -1 when the contact carries nothing) and ``q`` (its
        fraction :math:`Q_{j,i}`, 0 when none).
    propagation : Propagation, optional
        Adds ``transmitted``: the weight :math:`w_j Q_{j,i}` passed through
        the contact (0 when none).
    **columns : array_like, shape (M,)
        More per-contact columns.

    Returns
    -------
    DataFrame
        ``i, j`` (external ids), the scalar ``K.attrs`` (``fn``, ``ft``, ``gap`` …)
        and the columns above.
    """
    return _contact_results("contact_results", K, transmission, propagation, columns)


def _contact_results(fn, K, transmission, propagation, columns):
    kind_of(fn, "K", K, GrainGraph, "a Contacts graph")
    kind_of(fn, "transmission", transmission, Transmission, "a Transmission", optional=True)
    kind_of(fn, "propagation", propagation, Propagation, "a Propagation", optional=True)
    pk = K.packing
    ids = np.asarray(pk.ids) if pk is not None else np.arange(K.n_grains)
    p = K.pairs
    dim = pk.dim if pk is not None else None
    out = contact_columns(K, ids, dim)
    m = K.n_pairs
    if transmission is None and propagation is not None:
        transmission = propagation.transmission
    if transmission is not None:
        T = transmission
        src = np.asarray(T.senders)
        dst = np.asarray(T.supporters)
        n = np.int64(max(K.n_grains, 1))
        kc = p[:, 0].astype(np.int64) * n + p[:, 1]
        ke = np.minimum(src, dst).astype(np.int64) * n + np.maximum(src, dst)
        pos = np.searchsorted(kc, ke)  # K.pairs are sorted (i, j)
        ok = (pos < m) & (kc[np.minimum(pos, m - 1)] == ke) if m else np.zeros(ke.size, bool)
        if not ok.all():
            raise InputError(f"{int((~ok).sum())} transmission edges are not contacts of K")
        sender = np.full(m, -1, dtype=np.int64)
        has = np.zeros(m, dtype=bool)
        has[pos] = True
        q = np.zeros(m)
        q[pos] = np.asarray(T.fractions) if T.fractions is not None else np.nan
        sender_idx = np.zeros(m, dtype=np.int64)
        sender_idx[pos] = src
        out["sender"] = np.where(has, ids[sender_idx], -1) if ids.dtype.kind in "iu" else \
            np.where(has, ids[sender_idx].astype(object), None)
        out["q"] = q
        if propagation is not None:
            t = np.zeros(m)
            t[pos] = np.asarray(propagation.forces)
            out["transmitted"] = t
    for name, val in columns.items():
        v = np.asarray(val)
        if v.shape[0] != m:
            raise InputError(f"column {name!r} must have {m} rows, got {v.shape}")
        out[name] = v
    return pd.DataFrame(out)


def transmission_table(T, propagation=None):
    """The edges of a transmission as a table: ``i`` (sender id) passes ``q`` of its weight to ``j``.

    Parameters
    ----------
    T : Transmission
    propagation : Propagation, optional
        Adds ``transmitted`` (:math:`w_i Q_{i,j}`, the weight passed along the edge).

    Returns
    -------
    DataFrame
        ``i, j`` (external ids of sender and supporter), ``q`` [, ``transmitted``];
        with the per-grain table of :func:`grain_results` it is the directed
        network for ``write_graphml(path, grains, edges, directed=True)``.

    Examples
    --------
    >>> import granet as gn
    >>> T = gn.Transmission.from_arrays(3, [2, 2], [0, 1], [0.25, 0.75])
    >>> gn.io.transmission_table(T).values.tolist()
    [[2.0, 0.0, 0.25], [2.0, 1.0, 0.75]]
    """
    kind_of("transmission_table", "T", T, Transmission, "a Transmission")
    kind_of("transmission_table", "propagation", propagation, Propagation, "a Propagation", optional=True)
    if propagation is not None and len(propagation.forces) != T.n_edges:
        raise InputError(f"transmission_table: argument propagation has {len(propagation.forces)} edge "
                         f"forces, T has {T.n_edges} edges")
    pk = T.packing
    ids = np.asarray(pk.ids) if pk is not None else np.arange(T.n_grains)
    out = {"i": ids[np.asarray(T.senders)], "j": ids[np.asarray(T.supporters)],
           "q": np.asarray(T.fractions) if T.fractions is not None else np.full(T.n_edges, np.nan)}
    if propagation is not None:
        out["transmitted"] = np.asarray(propagation.forces)
    return pd.DataFrame(out)


def write_grains(path, pk, propagation=None, layering=None, **columns):
    """Write per-grain results (:func:`grain_results`, or a DataFrame) to CSV/Parquet atomically.

    Examples
    --------
    >>> import granet as gn, tempfile, os
    >>> pk = gn.Packing([[0.0, 1.0], [2.0, 1.0]], 1.0, ids=[7, 9])
    >>> path = os.path.join(tempfile.mkdtemp(), "grains.csv")
    >>> gn.io.write_grains(path, pk)["id"].tolist()
    [7, 9]
    >>> gn.io.write_grains(pk, path)
    Traceback (most recent call last):
    ...
    granet._errors.InputError: write_grains: argument path must be a file path ... got a Packing; ... swapped?
    """
    file_path("write_grains", path, "path, pk, ...", pk)
    kind_of("write_grains", "pk", pk, (Packing, pd.DataFrame), "a Packing or a DataFrame")
    if isinstance(pk, pd.DataFrame) and (propagation is not None or layering is not None or columns):
        raise InputError("write_grains: propagation, layering and extra columns need a Packing; pk is "
                         "already a table (add the columns to it)")
    if isinstance(pk, pd.DataFrame):
        table = pk
    else:  # the file keeps the box, gravity and floor (metadata), which read_grains gives back
        table = _grain_results("write_grains", pk, propagation, layering, columns)
        table.attrs = packing_meta(pk)
    write_table(path, table)
    return table


def write_contacts(path, K, transmission=None, propagation=None, **columns):
    """Write per-contact results (:func:`contact_results`, or a DataFrame) to CSV/Parquet atomically.

    Examples
    --------
    >>> import granet as gn, tempfile, os
    >>> pk = gn.Packing([[0.0, 1.0], [2.0, 1.0]], 1.0, ids=[7, 9])
    >>> path = os.path.join(tempfile.mkdtemp(), "contacts.csv")
    >>> gn.io.write_contacts(path, gn.contacts(pk))[["i", "j"]].values.tolist()
    [[7, 9]]
    """
    file_path("write_contacts", path, "path, K, ...", K)
    kind_of("write_contacts", "K", K, (GrainGraph, pd.DataFrame), "a Contacts graph or a DataFrame")
    if isinstance(K, pd.DataFrame) and (transmission is not None or propagation is not None or columns):
        raise InputError("write_contacts: transmission, propagation and extra columns need a Contacts "
                         "graph; K is already a table (add the columns to it)")
    if isinstance(K, pd.DataFrame):
        table = K
    else:  # with one wall row per grain that K.wall_forces pushes, which from_tables gives back
        table = _contact_results("write_contacts", K, transmission, propagation, columns)
        if K.packing is not None:
            table = with_wall_rows(table, K, np.asarray(K.packing.ids), K.packing.dim)
    write_table(path, table)
    return table
