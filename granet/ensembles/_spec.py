"""Ensemble specifications: SPEC.toml / dict, parameter sweeps and realisation keys."""

import copy
import hashlib
import itertools
import json
import numbers
import tomllib
from pathlib import Path

from .._errors import FormatError, InputError

__all__ = ["load_spec", "normalise_spec", "expand_params", "apply_params", "realisation_key",
           "seed_list", "DEFAULTS"]

#: Defaults of every section; a spec overrides any of them.
DEFAULTS = {
    "packing": {"generator": "deposition"},
    "network": {"navigation": "set", "contacts": "packing", "tol": 1e-6},
    "transmission": {"rule": "uniform", "orientation": "height"},
    "load": {"set": "top"},
    "analysis": {"tables": ["grains", "layers", "elements", "chains", "roughness"], "extra": []},
    "statistics": {"bins": 60, "range": [0.0, 6.0], "ci": 0.95},
    "ensemble": {},
    "params": {},
}

_SECTIONS = tuple(DEFAULTS)
_TABLES = ("grains", "layers", "elements", "chains", "roughness")
_NAVIGATION = ("set", "delaunay", "radical", "contacts")
_CONTACTS = ("packing", "geometric")
_ORIENTATION = ("height", "supports")
# keys that only steer the run or the aggregation: they do not change a realisation
_NOT_IN_KEY = ("statistics", "ensemble", "params")


def load_spec(spec):
    """Read and validate an ensemble specification.

    Parameters
    ----------
    spec : path, str or dict
        A SPEC.toml file (see :mod:`granet.ensembles` for the format) or the
        same content as a dict.

    Returns
    -------
    dict
        The complete specification, defaults filled in; relative file names
        in ``[packing]`` and ``[analysis] extra`` resolved against the
        directory of the file.

    Raises
    ------
    FormatError
        If the TOML file cannot be parsed (the message has its line).
    InputError
        For an unknown section or key, or a value of the wrong kind.
    """
    base = None
    if isinstance(spec, dict):
        raw = copy.deepcopy(spec)
    else:
        path = Path(spec)
        if not path.is_file():
            raise InputError(f"ensemble spec {str(path)!r}: no such file")
        try:
            raw = tomllib.loads(path.read_text())
        except tomllib.TOMLDecodeError as exc:
            raise FormatError(f"{str(path)!r}: {exc}") from None
        base = path.resolve().parent
    return normalise_spec(raw, base=base)


def normalise_spec(raw, base=None):
    """Fill in defaults and check a spec dict (see :func:`load_spec`)."""
    if not isinstance(raw, dict):
        raise InputError(f"an ensemble spec must be a table/dict, got {type(raw).__name__}")
    unknown = sorted(set(raw) - set(_SECTIONS))
    if unknown:
        raise InputError(f"unknown spec section(s) {unknown}; sections are {list(_SECTIONS)}")
    spec = copy.deepcopy(DEFAULTS)
    for sec, val in raw.items():
        if not isinstance(val, dict):
            raise InputError(f"spec section [{sec}] must be a table, got {val!r}")
        spec[sec].update(copy.deepcopy(val))
    pk = spec["packing"]
    if base is not None:
        for k in ("grains", "contacts"):
            if k in pk and not Path(str(pk[k]).format(seed=0)).is_absolute():
                pk[k] = str(base / pk[k])
        spec["analysis"]["extra"] = [_resolve_extra(e, base) for e in spec["analysis"]["extra"]]
        if spec["ensemble"].get("out") and not Path(spec["ensemble"]["out"]).is_absolute():
            spec["ensemble"]["out"] = str(base / spec["ensemble"]["out"])
    check_spec(spec)
    return spec


def _resolve_extra(entry, base):
    mod, sep, fn = str(entry).rpartition(":")
    if sep and mod.endswith(".py") and not Path(mod).is_absolute():
        return f"{base / mod}:{fn}"
    return entry


def _choice(value, allowed, where):
    if value not in allowed:
        raise InputError(f"{where} must be one of {list(allowed)}, got {value!r}")


def check_spec(spec):
    """Raise :class:`InputError` if a filled-in spec is inconsistent."""
    pk = spec["packing"]
    if "grains" in pk:
        if "contacts" not in pk:
            raise InputError("[packing] with 'grains' (import) also needs 'contacts'")
    elif not isinstance(pk.get("generator"), str):
        raise InputError(f"[packing] generator must be a name in granet.generate, got {pk.get('generator')!r}")
    else:
        from .. import generate

        if not callable(getattr(generate, pk["generator"], None)):
            raise InputError(f"[packing] generator {pk['generator']!r} is not a function of "
                             f"granet.generate (have {sorted(generate.__all__)})")
    net = spec["network"]
    _choice(net["navigation"], _NAVIGATION, "[network] navigation")
    _choice(net["contacts"], _CONTACTS, "[network] contacts")
    tr = spec["transmission"]
    _choice(tr["orientation"], _ORIENTATION, "[transmission] orientation")
    if tr["orientation"] == "supports" and tr["rule"] not in ("uniform", "random"):
        raise InputError("[transmission] orientation='supports' works with rule 'uniform' or "
                         f"'random', got {tr['rule']!r}")
    an = spec["analysis"]
    if not isinstance(an["tables"], list) or any(t not in _TABLES for t in an["tables"]):
        raise InputError(f"[analysis] tables must be a list drawn from {list(_TABLES)}, "
                         f"got {an['tables']!r}")
    if not isinstance(an["extra"], list) or any(":" not in str(e) for e in an["extra"]):
        raise InputError("[analysis] extra must be a list of 'module:function' or "
                         f"'file.py:function' entries, got {an['extra']!r}")
    st = spec["statistics"]
    if not (isinstance(st["bins"], numbers.Integral) and st["bins"] > 0):
        raise InputError(f"[statistics] bins must be a positive integer, got {st['bins']!r}")
    rg = st["range"]
    if not (isinstance(rg, (list, tuple)) and len(rg) == 2 and 0 <= rg[0] < rg[1]):
        raise InputError(f"[statistics] range must be [lo, hi] with 0 <= lo < hi, got {rg!r}")
    if not 0 < float(st["ci"]) < 1:
        raise InputError(f"[statistics] ci must be in (0, 1), got {st['ci']!r}")
    if not isinstance(spec["params"], dict) or any(
            not isinstance(v, list) or not v for v in spec["params"].values()):
        raise InputError("[params] maps dotted spec keys to non-empty lists of values")
    for k in spec["params"]:
        _split_key(k)


def seed_list(seeds):
    """Seeds from an int (``range(n)``), ``{start, count}`` or an explicit list.

    Examples
    --------
    >>> seed_list(3), seed_list({"start": 10, "count": 2}), seed_list([7, 1])
    ([0, 1, 2], [10, 11], [7, 1])
    """
    if isinstance(seeds, bool):
        raise InputError(f"seeds must be an int, {{start, count}} or a list of ints, got {seeds!r}")
    if isinstance(seeds, numbers.Integral):
        out = list(range(int(seeds)))
    elif isinstance(seeds, dict) and set(seeds) <= {"start", "count"} and "count" in seeds:
        s = int(seeds.get("start", 0))
        out = list(range(s, s + int(seeds["count"])))
    elif isinstance(seeds, range) or (isinstance(seeds, (list, tuple)) and all(
            isinstance(s, numbers.Integral) and not isinstance(s, bool) for s in seeds)):
        out = [int(s) for s in seeds]
    else:
        raise InputError(f"seeds must be an int, {{start, count}} or a list of ints, got {seeds!r}")
    if not out:
        raise InputError("the ensemble has no seeds")
    if any(s < 0 for s in out):
        raise InputError(f"seeds must be >= 0, got {min(out)}")
    if len(set(out)) != len(out):
        raise InputError("seeds contain duplicates")
    return out


def _split_key(dotted):
    sec, sep, key = str(dotted).partition(".")
    if not sep or sec not in _SECTIONS or sec in _NOT_IN_KEY or not key:
        raise InputError(f"parameter {dotted!r} must be 'section.key' with section one of "
                         f"{[s for s in _SECTIONS if s not in _NOT_IN_KEY]}")
    return sec, key


def expand_params(params):
    """The points of a parameter sweep, as a list of ``{dotted key: value}`` dicts.

    ``params`` is a dict of dotted keys to lists (every combination, in the
    order given) or a list of dicts (explicit points); ``None`` or ``{}`` is
    the single point ``{}``.

    Examples
    --------
    >>> expand_params({"transmission.rule": ["uniform", "random"], "packing.n": [10]})
    [{'transmission.rule': 'uniform', 'packing.n': 10}, {'transmission.rule': 'random', 'packing.n': 10}]
    """
    if not params:
        return [{}]
    if isinstance(params, dict):
        for k, v in params.items():
            _split_key(k)
            if not isinstance(v, (list, tuple)) or len(v) == 0:
                raise InputError(f"parameter {k!r} needs a non-empty list of values, got {v!r}")
        keys = list(params)
        return [dict(zip(keys, combo)) for combo in itertools.product(*(params[k] for k in keys))]
    if isinstance(params, (list, tuple)) and all(isinstance(p, dict) for p in params):
        for p in params:
            for k in p:
                _split_key(k)
        return [dict(p) for p in params]
    raise InputError(f"params must be a dict of lists or a list of dicts, got {params!r}")


def apply_params(spec, point):
    """A copy of ``spec`` with the dotted keys of ``point`` set (and re-checked)."""
    out = copy.deepcopy(spec)
    for dotted, value in point.items():
        sec, key = _split_key(dotted)
        out[sec][key] = copy.deepcopy(value)
    check_spec(out)
    return out


def _canonical(obj):
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), default=_jsonable)


def _jsonable(o):
    if isinstance(o, tuple):
        return list(o)
    if isinstance(o, Path):
        return str(o)
    if hasattr(o, "item"):
        return o.item()
    raise InputError(f"spec value {o!r} ({type(o).__name__}) is not a TOML/JSON value")


def realisation_spec(spec):
    """The part of a spec that determines a realisation (what its key hashes)."""
    return {k: v for k, v in spec.items() if k not in _NOT_IN_KEY}


def realisation_key(spec, seed):
    """Deterministic key of one realisation: a hash of its effective spec and seed.

    Two realisations with the same key are identical, so the key names its
    files in the output dataset.
    """
    text = _canonical({"spec": realisation_spec(spec), "seed": int(seed), "v": 1})
    return hashlib.sha256(text.encode()).hexdigest()[:20]


def params_json(point):
    """The sweep point as canonical JSON text (a column of the output tables)."""
    return _canonical(point)
