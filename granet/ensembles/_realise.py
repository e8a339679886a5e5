"""One realisation of an ensemble: packing → C, K, Q → weights → layers → tables."""

import hashlib
import importlib
import importlib.util
import inspect
import os
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

from .._errors import GranetError, InputError
from ._store import summary_exists, write_table

__all__ = ["Realisation", "realise", "run_realisation", "TABLES"]


class Realisation:
    """One realisation of an ensemble, as the analyses see it.

    Attributes
    ----------
    seed : int
    spec : dict
        The effective specification (sweep parameters applied).
    packing : Packing
    contacts : Contacts
        K.
    neighbours : GrainGraph
        C.
    transmission : Transmission
        Q.
    propagation : Propagation
        The weights.
    layering : Layering
        Layers and elements.
    """

    def __init__(self, seed, spec, packing, contacts, neighbours, transmission, propagation,
                 layering):
        self.seed = seed
        self.spec = spec
        self.packing = packing
        self.contacts = contacts
        self.neighbours = neighbours
        self.transmission = transmission
        self.propagation = propagation
        self.layering = layering

    def __repr__(self):
        return (f"<Realisation seed={self.seed} N={self.packing.n} "
                f"layers={self.layering.n_layers}>")


def _grains(r):
    from ..analysis import normalised_weights

    lay, res = r.layering, r.propagation
    return pd.DataFrame({"grain": np.arange(r.packing.n, dtype=np.int64),
                         "layer": np.asarray(lay.layer), "element": np.asarray(lay.element),
                         "w0": np.asarray(res.w0), "weight": np.asarray(res.weights),
                         "v": normalised_weights(res.weights, lay.layer)})


def _layers(r):
    return r.layering.table(weights=r.propagation)


def _elements(r):
    return r.layering.elements(weights=r.propagation)


def _chains(r):
    from ..analysis import chain_statistics

    return chain_statistics(r.propagation, r.layering)


def _roughness(r):
    from ..analysis import layer_persistence

    df = layer_persistence(r.layering, "height")
    curv = layer_persistence(r.layering, "curvature")
    df["curvature_corr"] = curv["corr"].to_numpy()
    df.attrs = {"height_persistence": df.attrs["persistence_length"],
                "curvature_persistence": curv.attrs["persistence_length"]}
    return df


#: Built-in per-realisation tables: name -> function(Realisation) -> DataFrame. Numeric
#: values of a one-row table, and numeric scalars in ``df.attrs``, also go to the summary
#: as ``<name>.<column>``.
TABLES = {"grains": _grains, "layers": _layers, "elements": _elements, "chains": _chains,
          "roughness": _roughness}


def _seeds(seed):
    """Independent streams for the packing and the transmission rule, from one seed."""
    ss = np.random.SeedSequence(int(seed))
    a, b = ss.spawn(2)
    return np.random.default_rng(a), np.random.default_rng(b)


def _tuples(v):
    return tuple(_tuples(x) for x in v) if isinstance(v, list) else v


def _packing(spec, seed, g):
    from .. import generate, io
    from ..network import Contacts
    from ..transmissions import Transmission

    pk_spec = dict(spec["packing"])
    forces = None
    T = None
    if "grains" in pk_spec:
        grains = io.read_grains(str(pk_spec["grains"]).format(seed=seed))
        contacts = io.read_contacts(str(pk_spec["contacts"]).format(seed=seed))
        options = {k: v for k, v in pk_spec.items() if k not in ("grains", "contacts", "generator")}
        pk, K, forces = io.from_tables(grains, contacts, **options)
        return pk, K, T, forces
    gen = getattr(generate, pk_spec.pop("generator"))
    kwargs = {k: _tuples(v) for k, v in pk_spec.items()}
    if "progress" in inspect.signature(gen).parameters:
        kwargs.setdefault("progress", False)
    out = gen(seed=g, **kwargs)
    if not (isinstance(out, tuple) and len(out) == 2):
        raise InputError(f"generator {gen.__name__!r} must return (Packing, Contacts) or "
                         f"(Packing, Transmission), got {type(out).__name__}")
    pk, second = out
    if isinstance(second, Transmission):
        T = second
        K = Contacts(pk.n, np.column_stack([T.senders, T.supporters]), packing=pk)
    else:
        K = second
    return pk, K, T, forces


def _support_transmission(pk, K, rule, g):
    """Q from the exact (grain, support) orientation recorded by the generator."""
    from ..transmissions import Transmission

    if "sender" not in K.attrs:
        raise InputError("[transmission] orientation='supports' needs contacts with a 'sender' "
                         "attribute (from granet.generate.deposition)")
    p = np.asarray(K.pairs)
    s = np.asarray(K.attrs["sender"], np.int64)
    t = np.where(p[:, 0] == s, p[:, 1], p[:, 0])
    x = np.ones(s.size) if rule == "uniform" else g.standard_exponential(s.size)
    q = x / np.bincount(s, weights=x, minlength=pk.n)[s]
    return Transmission.from_arrays(pk.n, s, t, q, w0=pk.weights, on_floor=pk.on_floor,
                                    packing=pk)


def _load_set(spec):
    s = spec["load"]["set"]
    if s == "top" or s is None:
        return None
    if isinstance(s, list) and len(s) == 2 and all(isinstance(v, float) for v in s):
        return (s[0], s[1])
    if isinstance(s, list):
        return np.asarray(s, np.int64)
    raise InputError(f"[load] set must be 'top', [lo, hi] (floats: a horizontal interval) or "
                     f"a list of grain indices, got {s!r}")


def realise(spec, seed):
    """Build one realisation: deterministic in ``(spec, seed)``.

    Parameters
    ----------
    spec : dict
        An effective spec (from :func:`granet.ensembles.load_spec`, sweep
        parameters applied).
    seed : int
        Seeds the packing generator and the transmission rule (independent
        streams spawned from it), or fills ``{seed}`` in imported file names.

    Returns
    -------
    Realisation
    """
    import granet as gn

    g_pack, g_rule = _seeds(seed)
    pk, K, T, forces = _packing(spec, seed, g_pack)
    net, tr = spec["network"], spec["transmission"]
    if net["contacts"] == "geometric":
        K = gn.contacts(pk, tol=float(net["tol"]))
    # one thread: the ensemble already runs a realisation per core
    C = gn.navigation_map(pk, contacts=K, method=net["navigation"], progress=False, workers=1)
    if T is None:
        if tr["orientation"] == "supports":
            T = _support_transmission(pk, K, tr["rule"], g_rule)
        else:
            T = gn.transmission(pk, K, rule=_tuples(tr["rule"]), seed=g_rule, forces=forces)
    res = gn.propagate(T)
    lay = gn.layers(C, T, load_set=_load_set(spec))
    return Realisation(int(seed), spec, pk, K, C, T, res, lay)


def _extra(entry):
    """The function named by 'module:function' or 'path/file.py:function'."""
    mod, _, fn = str(entry).rpartition(":")
    if mod.endswith(".py"):
        name = "granet_extra_" + hashlib.sha1(mod.encode()).hexdigest()[:12]
        module = sys.modules.get(name)
        if module is None:
            if not Path(mod).is_file():
                raise InputError(f"[analysis] extra {entry!r}: no such file {mod!r}")
            spec = importlib.util.spec_from_file_location(name, mod)
            module = importlib.util.module_from_spec(spec)
            spec.loader.exec_module(module)
            sys.modules[name] = module
    else:
        try:
            module = importlib.import_module(mod)
        except ImportError as exc:
            raise InputError(f"[analysis] extra {entry!r}: cannot import {mod!r} ({exc})") from None
    f = getattr(module, fn, None)
    if not callable(f):
        raise InputError(f"[analysis] extra {entry!r}: {mod!r} has no function {fn!r}")
    return fn, f


def _as_frame(value, entry):
    if isinstance(value, pd.DataFrame):
        return value.reset_index(drop=True)
    if isinstance(value, dict):
        return pd.DataFrame({k: [v] for k, v in value.items()})
    raise InputError(f"[analysis] extra {entry!r} must return a DataFrame or a dict of scalars, "
                     f"got {type(value).__name__}")


def _tag(df, key, seed, params):
    df = df.copy()
    df.insert(0, "params", params)
    df.insert(0, "seed", np.int64(seed))
    df.insert(0, "key", key)
    return df


def run_realisation(spec, seed, key, params, out):
    """The task of one realisation: compute it and write its files into ``out``.

    Every table goes to ``out/<table>/<key>.parquet`` (atomically); the
    one-row ``summary`` file is written last and marks the realisation done.
    A realisation already done is not recomputed.

    Returns
    -------
    dict
        The summary row.
    """
    out = Path(out)
    if summary_exists(out, key):
        return {"key": key, "seed": int(seed), "params": params, "skipped": True}
    t0 = time.perf_counter()
    r = realise(spec, seed)
    extras = {}

    def keep(name, df):
        if len(df) == 1:
            extras.update({f"{name}.{c}": df[c].iloc[0] for c in df.columns
                           if pd.api.types.is_numeric_dtype(df[c])})
        extras.update({f"{name}.{k}": float(v) for k, v in df.attrs.items()
                       if isinstance(v, (int, float, np.number)) and not isinstance(v, bool)})
        df.attrs = {}
        write_table(_tag(df, key, seed, params), out, name, key)

    for name in spec["analysis"]["tables"]:
        keep(name, TABLES[name](r))
    for entry in spec["analysis"]["extra"]:
        fn, f = _extra(entry)
        keep(fn, _as_frame(f(r), entry))
    res, lay, T = r.propagation, r.layering, r.transmission
    from ..analysis import normalised_weights

    v = normalised_weights(res.weights, lay.layer)
    row = {
        "n_grains": r.packing.n, "n_contacts": r.contacts.n_pairs,
        "n_neighbours": r.neighbours.n_pairs, "n_edges": T.n_edges,
        "n_layers": lay.n_layers, "n_elements": lay.n_elements,
        "n_unreached": int(lay.unreached.size),
        "n_undersupported": int(len(T.report.undersupported)),
        "total": res.total, "floor": float(res.floor.sum()),
        "unsupported": float(res.unsupported.sum()),
        "conservation_error": float(res.conservation_error),
        "v_max": float(np.nanmax(v)) if np.isfinite(v).any() else float("nan"),
        **extras,
        "seconds": time.perf_counter() - t0, "pid": os.getpid(),
    }
    summary = _tag(pd.DataFrame({k: [v] for k, v in row.items()}), key, seed, params)
    write_table(summary, out, "summary", key)
    return {"key": key, "seed": int(seed), "params": params, "skipped": False,
            "seconds": row["seconds"]}


def describe_failure(exc, seed, params):
    """A one-line description of a failed realisation."""
    kind = "granet" if isinstance(exc, GranetError) else type(exc).__name__
    return f"seed {seed} params {params}: {kind}: {exc}"
