"""The analysis of one frame of a sequence: its measured force network, as small tables (private).

:func:`frame_tables` is what :func:`granet.ensembles.analyze_frames` runs per frame. It keeps
the per-frame cost modest: the measured-force network first (counts, coordination and
rattlers, the fit of the normal-force distribution without bootstrap p-values, stresses, the
strong and weak networks, Peters chains), and the comparison with the scalar model only when
gravity acts in the plane of the data. Every table gets a ``frame`` column (first) and fixed
column types, so that the per-frame Parquet files of a run read as one dataset.
"""

import time
import warnings

import numpy as np
import pandas as pd

from .. import analysis as an
from .._errors import GranetError, GranetWarning, InputError

__all__ = ["frame_tables", "OPTIONS", "GRAVITY_EVIDENCE", "SUMMARY"]

#: The options of :func:`frame_tables` and their defaults.
OPTIONS = {"gravity": "auto", "n_gof": 0, "n_draws": 5, "seed": 0, "chain_angle": 45.0}
#: With ``gravity="auto"``: the model comparison runs when at least this fraction of the grains
#: is pushed up by its contacts (:func:`granet.analysis.gravity_evidence`; as in granet.report).
GRAVITY_EVIDENCE = 0.75
_NAN = float("nan")
#: The columns of a frame's ``summary`` row, in order, with their value when not computed (a
#: fixed schema: a column missing from one frame's file would vanish from the dataset).
SUMMARY = {"grains": 0, "contacts": 0, "measured_forces": False, "wall_contacts": 0,
           "mean_coordination": _NAN, "mechanical_coordination": _NAN, "rattlers": 0,
           "rattler_fraction": _NAN, "mean_fn": _NAN, "strong_contacts": 0,
           "strong_stress_fraction": _NAN, "pressure": _NAN, "deviatoric": _NAN, "chains": 0,
           "chain_grains": 0, "fn_tail_decay": _NAN, "fn_power_exponent": _NAN,
           "fn_gamma_shape": _NAN, "force_fit_note": "", "gravity_evidence": _NAN,
           "best_rule": "", "best_median_rel_error": _NAN, "model_note": "", "seconds": _NAN}


def _options(options):
    unknown = sorted(set(options) - set(OPTIONS))
    if unknown:
        raise InputError(f"analyze_frames: unknown analysis option(s) {unknown}; "
                         f"known: {sorted(OPTIONS)}")
    opt = {**OPTIONS, **options}
    if opt["gravity"] not in ("auto", True, False):
        raise InputError(f"analyze_frames: gravity must be 'auto', True or False, got {opt['gravity']!r}")
    for k in ("n_gof", "n_draws", "seed"):
        v = opt[k]
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 0:
            raise InputError(f"analyze_frames: {k} must be a whole number >= 0, got {v!r}")
    return opt


def _typed(df, label):
    """``df`` with a leading ``frame`` column and Parquet-stable types (object → str)."""
    df = df.reset_index(drop=True).copy()
    df.attrs = {}
    for c in df.columns:
        s = df[c]
        if s.dtype == object or str(s.dtype) in ("string", "str", "category"):
            df[c] = s.astype(object).where(s.notna(), "").astype(str)
        elif s.dtype.kind in "iu":
            df[c] = s.astype(np.int64)
        elif s.dtype.kind == "f":
            df[c] = s.astype(np.float64)
    df.insert(0, "frame", np.full(len(df), label, dtype=np.asarray(label).dtype
                                  if np.asarray(label).dtype.kind in "iu" else object))
    if df["frame"].dtype == object:
        df["frame"] = df["frame"].astype(str)
    else:
        df["frame"] = df["frame"].astype(np.int64)
    return df


def _with_forces(pk, K, forces):
    """K with its vector forces in ``attrs["force"]`` (what the measured-network functions read)."""
    from ..network import Contacts

    if forces is None or np.ndim(forces) != 2:
        return K, False
    F = np.asarray(forces, float)
    if np.array_equal(np.asarray(K.attrs.get("force", np.nan)), F):
        return K, True
    return Contacts(K.n_grains, K.pairs, attrs=dict(K.attrs, force=F), packing=pk,
                    wall_forces=getattr(K, "wall_forces", None)), True


def frame_tables(frame, **options):
    """The per-frame tables of one frame ``(label, packing, contacts, forces)``.

    Parameters
    ----------
    frame : tuple
        A :class:`granet.io.Frame` (or any ``(label, packing, contacts, forces)``).
    **options
        ``gravity`` ("auto": compare with the scalar model when the measured forces carry the
        weights, :data:`GRAVITY_EVIDENCE`; True / False: always / never), ``n_gof`` (bootstrap
        samples of the force-law p-values, default 0), ``n_draws`` (q-model draws of the model
        comparison, default 5), ``seed``, ``chain_angle`` (Peters chains, degrees).

    Returns
    -------
    dict of DataFrame
        Each with a first column ``frame``. ``grains`` (``id``, position, ``r``,
        ``coordination`` (force-carrying contacts, walls included), ``rattler``, stresses
        ``pressure``, ``deviatoric``, Peters ``chain`` id, -1 outside chains), ``contacts``
        (``i``, ``j`` external ids of the grain-grain contacts, ``fx fy [fz]``, ``fn``,
        ``ft``, ``strong`` (f_n above the mean f_n), ``chain`` (Peters chain of both grains,
        else -1)), ``networks`` (:func:`granet.analysis.strong_weak_networks`),
        ``force_fits`` (pooled :func:`granet.analysis.force_distribution`), ``model_vs_measured``
        (when gravity applies) and ``summary`` (one row, the columns of :data:`SUMMARY`). Without
        measured forces only the counts and the contact degrees are computed (the other
        columns are NaN, -1 or False).
    """
    opt = _options(options)
    t0 = time.perf_counter()
    label, pk, K = frame[0], frame[1], frame[2]
    forces = frame[3] if len(frame) > 3 else None
    ids = np.asarray(pk.ids)
    pairs = np.asarray(K.pairs, np.int64).reshape(-1, 2)
    K, measured = _with_forces(pk, K, forces)
    grains = pd.DataFrame({"id": ids, **{a: np.asarray(pk.centres)[:, k]
                                         for k, a in enumerate("xyz"[:pk.dim])},
                           "r": np.asarray(pk.radii, float)})
    contacts = pd.DataFrame({"i": ids[pairs[:, 0]], "j": ids[pairs[:, 1]]})
    summary = dict(SUMMARY, grains=int(pk.n), contacts=int(len(pairs)), measured_forces=measured)
    tables = {}
    if not measured:  # the same columns, not computed
        grains["coordination"] = np.bincount(pairs.ravel(), minlength=pk.n).astype(np.int64)
        grains["rattler"] = np.zeros(pk.n, bool)
        grains["pressure"] = grains["deviatoric"] = np.full(pk.n, np.nan)
        grains["chain"] = np.full(pk.n, -1, np.int64)
        for c in [f"f{a}" for a in "xyz"[:pk.dim]] + ["fn", "ft"]:
            contacts[c] = np.full(len(pairs), np.nan)
        contacts["strong"] = np.zeros(len(pairs), bool)
        contacts["chain"] = np.full(len(pairs), -1, np.int64)
        summary["mean_coordination"] = float(2 * len(pairs) / pk.n) if pk.n else np.nan
    else:
        _measured(pk, K, grains, contacts, summary, tables, opt)
    summary["seconds"] = time.perf_counter() - t0
    summary = pd.DataFrame([{k: summary[k] for k in SUMMARY}])
    tables = {"grains": grains, "contacts": contacts, **tables, "summary": summary}
    out = {k: _typed(v, label) for k, v in tables.items()}
    if pk.box is not None:   # kept by Parquet: write_vtp splits the contacts across a period
        out["grains"].attrs["periods"] = [float(v) for v in pk.box]
    return out


def _measured(pk, K, grains, contacts, summary, tables, opt):
    with warnings.catch_warnings():  # a frame's degenerate pieces are in its tables, not warnings
        warnings.simplefilter("ignore", GranetWarning)
        cf = an.contact_forces(K, packing=pk)
        gg = cf[cf["j"].to_numpy() != -1].iloc[:K.n_pairs]
        for c in [f"f{a}" for a in "xyz"[:pk.dim]] + ["fn", "ft"]:
            contacts[c] = gg[c].to_numpy(float)
        fn = contacts["fn"].to_numpy()
        mean_fn = float(fn.mean()) if fn.size else np.nan
        contacts["strong"] = fn > mean_fn if fn.size else np.zeros(0, bool)
        summary["wall_contacts"] = int(len(cf) - K.n_pairs)
        summary["mean_fn"] = mean_fn
        summary["strong_contacts"] = int(contacts["strong"].sum())
        z = an.coordination(pk, K, gravity=opt["gravity"] is not False)
        col = np.zeros(pk.n, np.int64)
        col[z["grain"].to_numpy(int)] = z["z"].to_numpy()
        grains["coordination"] = col
        ratt = np.zeros(pk.n, bool)
        ratt[z["grain"].to_numpy(int)] = z["rattler"].to_numpy(bool)
        grains["rattler"] = ratt
        summary.update({"mean_coordination": float(z.attrs["z_mean"]),
                        "mechanical_coordination": float(z.attrs["z_m"]),
                        "rattlers": int(z.attrs["rattlers"]),
                        "rattler_fraction": float(z.attrs["rattler_fraction"])})
        st = an.stress_tensors(pk, K)
        for c in ("pressure", "deviatoric"):
            v = np.full(pk.n, np.nan)
            v[st["grain"].to_numpy(int)] = st[c].to_numpy(float)
            grains[c] = v
        if K.n_pairs:
            sigma = an.packing_stress(pk, K)
            dev = sigma - np.trace(sigma) / pk.dim * np.eye(pk.dim)
            summary["pressure"] = float(np.trace(sigma) / pk.dim)
            summary["deviatoric"] = float(np.sqrt(0.5 * np.sum(((dev + dev.T) / 2) ** 2)))
            sw = an.strong_weak_networks(K, packing=pk)
            tables["networks"] = sw
            strong = sw[sw["network"] == "strong"].iloc[0]
            summary["strong_stress_fraction"] = float(strong["fraction_of_stress"])
            ch = an.peters_chains(K, packing=pk, angle=opt["chain_angle"])
            chain = ch["chain"].to_numpy(np.int64)
            grains["chain"] = chain
            a, b = chain[K.pairs[:, 0]], chain[K.pairs[:, 1]]
            contacts["chain"] = np.where((a == b) & (a >= 0), a, -1)
            summary["chains"] = int(ch.attrs["chains"])
            summary["chain_grains"] = int((chain >= 0).sum())
        else:
            grains["chain"] = np.full(pk.n, -1, np.int64)
            contacts["chain"] = np.zeros(0, np.int64)
            summary.update(pressure=np.nan, deviatoric=np.nan, strong_stress_fraction=np.nan,
                           chains=0, chain_grains=0)
        _force_fits(pk, K, summary, tables, opt)
        _model(pk, K, summary, tables, opt)


def _force_fits(pk, K, summary, tables, opt):
    try:
        fits = an.force_distribution(K, packing=pk, n_gof=opt["n_gof"], seed=opt["seed"])
    except GranetError as e:
        summary["force_fit_note"] = str(e)
        return
    pooled = fits[fits["slab"] == -1] if "slab" in fits.columns else fits
    tables["force_fits"] = pooled
    for law, col, name in (("exponential_tail", "decay", "fn_tail_decay"),
                           ("power_law_below_mean", "exponent", "fn_power_exponent"),
                           ("gamma", "shape", "fn_gamma_shape")):
        row = pooled[pooled["law"] == law]
        summary[name] = float(row[col].iloc[0]) if len(row) and col in row else np.nan


def _model(pk, K, summary, tables, opt):
    """The scalar rules against the measured loads, when gravity acts in the plane."""
    if opt["gravity"] is False or K.n_pairs == 0:
        return
    ev = float(an.gravity_evidence(pk, K, np.asarray(K.attrs["force"])))
    summary["gravity_evidence"] = ev
    if opt["gravity"] == "auto" and not ev >= GRAVITY_EVIDENCE:
        return
    try:
        loads = an.model_loads(pk, K, forces=an.measured_network(pk, K, np.asarray(K.attrs["force"])),
                               n_draws=opt["n_draws"], seed=opt["seed"])
        table = an.model_vs_measured(pk, K, loads=loads)
    except GranetError as e:
        summary["model_note"] = str(e)
        return
    tables["model_vs_measured"] = table
    models = table[table["kind"] != "measurement"]
    if len(models):
        summary["best_rule"] = str(models["rule"].iloc[0])
        summary["best_median_rel_error"] = float(models["median_rel_error"].iloc[0])
