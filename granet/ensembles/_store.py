"""The output dataset of an ensemble: one Parquet file per realisation and table.

Layout of ``DIR``::

    manifest.json              the spec, the sweep points and the seeds of the last run
    summary/<key>.parquet      one row per realisation: written last, marks it done
    grains/<key>.parquet       per-grain table
    layers/<key>.parquet       per-layer table
    elements/<key>.parquet     per-element table
    <extra>/<key>.parquet      tables of user analyses

Files are written to a hidden temporary name in the same directory and
renamed (``os.replace``), so a reader never sees a partial file and an
interrupted run leaves at most hidden ``.*.tmp`` files, which readers
(pyarrow datasets included) ignore.
"""

import json
import os
import uuid
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq

from .._errors import FormatError

__all__ = ["write_table", "write_json", "read_json", "summary_exists", "done_keys", "table_path",
           "read_tables", "remove_temporaries"]


def table_path(out, name, key):
    return Path(out) / name / f"{key}.parquet"


def _atomic(path, write):
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.parent / f".{path.name}.{os.getpid()}.{uuid.uuid4().hex[:8]}.tmp"
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def write_table(df, out, name, key):
    """Write ``df`` to ``out/name/key.parquet`` atomically, ``df.attrs`` with it.

    Through pandas' writer: it stores ``attrs`` (e.g. a frame's ``periods``) in the file's metadata
    for :func:`pandas.read_parquet` under every pyarrow; ``pyarrow.Table.from_pandas`` drops them
    before pyarrow 15.
    """
    _atomic(table_path(out, name, key), lambda p: df.to_parquet(p, engine="pyarrow", index=False))


def write_json(obj, path):
    """Write ``obj`` as JSON to ``path`` atomically."""
    text = json.dumps(obj, indent=1, sort_keys=True)
    _atomic(Path(path), lambda p: p.write_text(text))


def read_json(path):
    try:
        return json.loads(Path(path).read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise FormatError(f"{str(path)!r}: not a granet ensemble manifest ({exc})") from None


def summary_exists(out, key):
    return table_path(out, "summary", key).is_file()


def done_keys(out):
    """Keys of the realisations whose summary file exists (the finished ones)."""
    d = Path(out) / "summary"
    return {p.stem for p in d.glob("*.parquet")} if d.is_dir() else set()


def read_tables(out, name, keys, columns=None):
    """The ``name`` tables of ``keys``, concatenated in the order of ``keys`` (a pyarrow Table)."""
    paths = [table_path(out, name, k) for k in keys]
    missing = [str(p) for p in paths if not p.is_file()]
    if missing:
        raise FormatError(f"{len(missing)} '{name}' file(s) missing from the dataset, e.g. "
                          f"{missing[0]!r}; re-run the ensemble to complete it")
    if not paths:
        return None
    tables = [pq.read_table(p, columns=columns) for p in paths]
    return pa.concat_tables(tables, promote_options="default")


def remove_temporaries(out):
    """Delete hidden temporaries left by interrupted writes."""
    for p in Path(out).glob("*/.*.tmp"):
        try:
            p.unlink()
        except OSError:
            pass
