"""What a packing holds beyond its columns, kept by granet's writers and given back by its readers.

A grains table carries in ``attrs``: ``periods`` (the periodic box), ``down``
(gravity), ``floor`` (the base height, or None), ``floor_policy`` (how the
floor grains were found) and ``given`` (which of ``weights``/``ids`` were
given rather than defaults); a contacts table ``int_columns`` (integer
columns that the empty cells of wall rows would turn into floats) and
``wall_forces`` (True when the contacts had ``K.wall_forces``, even all
zero). CSV/TSV keep them as leading comment lines (``# granet periods: L1
[L2]``, then ``# granet meta: {json}``), Parquet in its schema metadata
(pandas ``attrs``), GraphML as graph attributes and VTK as field data.
"""

import json

from ..._errors import FormatError
from .._common import PERIODS_TAG

__all__ = ["META_TAG", "GRAIN_META", "CONTACT_META", "packing_meta", "meta_of", "header_lines",
           "read_meta", "to_json", "from_json"]

#: Comment line of a CSV/TSV table holding the metadata as JSON.
META_TAG = "# granet meta:"

#: Metadata keys of a grains table (besides ``periods``) and of a contacts table.
GRAIN_META = ("down", "floor", "floor_policy", "given")
CONTACT_META = ("int_columns", "wall_forces")


def packing_meta(pk):
    """``attrs`` of the grains table of ``pk``: periods, down, floor, floor policy, given fields."""
    out = {}
    if pk.box is not None:
        out["periods"] = [float(v) for v in pk.box]
    out["down"] = [float(v) for v in pk.down]
    out["floor"] = None if pk.floor is None else float(pk.floor)
    out["floor_policy"] = str(pk.floor_policy)
    out["given"] = sorted(pk._given)
    return out


def meta_of(attrs):
    """The metadata entries of a table's ``attrs`` (without ``periods``)."""
    return {k: attrs[k] for k in GRAIN_META + CONTACT_META if k in attrs}


def to_json(meta):
    """JSON text of the metadata (floats exactly: Python writes the shortest repr)."""
    return json.dumps(meta, sort_keys=True, allow_nan=True)


def from_json(text, source):
    """Metadata from JSON text, checked; FormatError naming ``source`` otherwise."""
    try:
        meta = json.loads(text)
    except ValueError as exc:
        raise FormatError(f"{source}: the granet metadata is not valid JSON ({exc})") from None
    if not isinstance(meta, dict):
        raise FormatError(f"{source}: the granet metadata must be a JSON object, got {text[:60]!r}")
    checks = {"down": lambda v: isinstance(v, list) and all(isinstance(x, (int, float)) for x in v),
              "floor": lambda v: v is None or isinstance(v, (int, float)),
              "floor_policy": lambda v: isinstance(v, str),
              "given": lambda v: isinstance(v, list) and set(v) <= {"weights", "ids"},
              "int_columns": lambda v: isinstance(v, list) and all(isinstance(x, str) for x in v),
              "wall_forces": lambda v: isinstance(v, bool)}
    out = {}
    for k, v in meta.items():
        if k in checks:
            if not checks[k](v):
                raise FormatError(f"{source}: granet metadata {k!r} has an invalid value {v!r}")
            out[k] = v
    return out


def header_lines(attrs):
    """The leading comment lines of a CSV/TSV table with these ``attrs``."""
    lines = []
    if attrs.get("periods"):
        lines.append(f"{PERIODS_TAG} {' '.join(repr(float(v)) for v in attrs['periods'])}\n")
    meta = meta_of(attrs)
    if meta:
        lines.append(f"{META_TAG} {to_json(meta)}\n")
    return lines


def read_meta(path):
    """Metadata of a ``# granet meta:`` line among the leading comment lines of a text file."""
    with open(path, encoding="utf-8", errors="replace") as fh:
        for k in range(1, 11):
            line = fh.readline()
            if line.startswith(META_TAG):
                return from_json(line[len(META_TAG):].strip(), f"{str(path)!r} line {k}")
            if not line.startswith("#"):
                return {}
    return {}
