r"""Measured forces are the data, the scalar model is the hypothesis: how well do its rules predict?

The scalar rules (docs/model.md) are built with the geometric orientation the
paper uses (by height along ``down``) and propagated; the measured network's
loads come from the forces themselves (:func:`transmitted_load`, the
force-oriented measured transmission, equal to :func:`carried_load` for a
balanced network). Vector solutions of :mod:`granet.forces` (a solved network,
a force-network ensemble) join the comparison as further rows.

Definitions that are granet's own (the question is the paper's, its Section
10): the per-grain relative error :math:`|w_j - W_j| / W_j` (well defined:
:math:`W_j \ge w^0_j > 0`), its median and 90th percentile, the floor fraction,
the ensemble spread, the flags near_wall / arch / wedged and the slab layers.
"""

import warnings

import numpy as np
import pandas as pd
from scipy import stats

from .._errors import GranetWarning, InputError
from ._scalar_vs_vector import _pearson, _sum, arch_grains, transmitted_load

__all__ = ["model_loads", "model_vs_measured", "model_vs_measured_layers", "measured_network",
           "gravity_evidence"]

RULES = ("uniform", "random", "balance")
#: Columns of :func:`model_vs_measured`, in order.
COLUMNS = ["rule", "kind", "rank", "pearson_r", "spearman_r", "median_rel_error", "p90_rel_error",
           "floor_fraction", "spread", "n_draws", "n_grains"]
#: Grain flags of :func:`model_loads` (where a rule is worst).
FLAGS = ("near_wall", "arch", "wedged", "floor")


def _rule_name(rule):
    if isinstance(rule, str):
        return rule
    if isinstance(rule, tuple) and len(rule) == 2 and rule[0] == "dirichlet":
        return f"dirichlet:{rule[1]:g}"
    return getattr(rule, "__name__", str(rule))


def _is_ensemble(rule):
    return rule == "random" or (isinstance(rule, tuple) and len(rule) > 0 and rule[0] == "dirichlet")


def measured_network(pk, K, forces=None):
    """The measured contact forces as a normal-form force table (grain pairs, then walls).

    Parameters
    ----------
    pk : Packing
    K : Contacts
    forces : ndarray (M, D) or DataFrame, optional
        Per contact of ``K.pairs`` the full force by ``pairs[:, 0]`` on
        ``pairs[:, 1]`` (default ``K.attrs["force"]``, what :func:`granet.io.from_tables`
        stores), with the wall forces of ``K.wall_forces``; or a force table
        already in normal form (``i``, ``j``, ``fx fy [fz]``, wall rows ``j = -1``), returned as is.

    Returns
    -------
    DataFrame
        ``i``, ``j`` (ids; ``-1`` for a wall), ``wall`` (``"wall"`` or ``""``),
        ``fx fy [fz]``: the force by i on j (on the wall, for wall rows:
        minus the force of the walls on the grain).

    Examples
    --------
    >>> import numpy as np, granet as gn
    >>> pk = gn.Packing([[0.0, 1.0], [0.0, 3.0]], 1.0, weights=[1.0, 1.0])
    >>> K = gn.contacts(pk)
    >>> F = gn.analysis.measured_network(pk, K, forces=np.array([[0.0, 1.0]]))
    >>> F[["i", "j", "fy"]].values.tolist()
    [[0.0, 1.0, 1.0]]
    """
    d = pk.dim
    cols = ["f" + a for a in "xyz"[:d]]
    if isinstance(forces, pd.DataFrame):
        if not all(c in forces.columns for c in ["i", "j"] + cols):
            raise InputError(f"forces: a force table needs columns i, j and {cols}")
        return forces
    f = K.attrs.get("force") if forces is None else forces
    if f is None:
        raise InputError("the contacts carry no forces (K.attrs['force']); give forces=")
    f = np.asarray(f, float)
    if f.shape != (K.n_pairs, d):
        raise InputError(f"forces must have shape ({K.n_pairs}, {d}) (one vector per contact of K), "
                         f"got {f.shape}")
    if not np.all(np.isfinite(f)):
        k = int(np.flatnonzero(~np.isfinite(f).all(axis=1))[0])
        raise InputError(f"forces: contact {k} has a non-finite force")
    ids = np.asarray(pk.ids)
    p = np.asarray(K.pairs)
    F = pd.DataFrame({"i": ids[p[:, 0]], "j": ids[p[:, 1]], "wall": ""})
    for k, c in enumerate(cols):
        F[c] = f[:, k]
    wf = getattr(K, "wall_forces", None)
    if wf is not None:
        wf = np.asarray(wf, float)
        g = np.flatnonzero(np.abs(wf).sum(axis=1) > 0)
        W = pd.DataFrame({"i": ids[g], "j": -1, "wall": "wall"})
        for k, c in enumerate(cols):
            W[c] = -wf[g, k]
        F = pd.concat([F, W], ignore_index=True)
    return F


def _floor_fraction(pk, F):
    """The part of the total weight the walls carry: their vertical push / Σ w0 (NaN: no walls)."""
    cols = ["f" + a for a in "xyz"[:pk.dim]]
    wall = F["j"].to_numpy() == -1
    total = float(np.sum(pk.weights))
    if not wall.any() or not total > 0:
        return np.nan
    return float((F[cols].to_numpy(float)[wall] @ pk.down).sum()) / total


def gravity_evidence(pk, K, forces=None):
    r"""Whether the measured forces carry the weights along ``down`` (granet's test).

    With gravity in the plane, every grain's net measured force (contacts and
    walls) points against ``down`` and equals its weight: the fraction of
    grains with a net upward push is 1 up to the data's imbalance. A flat
    experiment (photoelastic disks on a table, forces from the boundaries)
    balances each grain by its contacts alone: the net force is fit noise,
    upward for about half of the grains.

    Returns
    -------
    float
        The fraction of grains with contacts whose net measured force along
        ``-down`` is positive (NaN without contacts).

    Examples
    --------
    >>> import numpy as np, granet as gn
    >>> pk = gn.Packing([[0.0, 1.0], [0.0, 3.0]], 1.0, weights=[1.0, 1.0], on_floor=[False, False])
    >>> K = gn.contacts(pk)
    >>> gn.analysis.gravity_evidence(pk, K, forces=np.array([[0.0, 1.0]]))   # only a contact: no gravity
    0.5
    """
    F = measured_network(pk, K, forces)
    cols = ["f" + a for a in "xyz"[:pk.dim]]
    f = F[cols].to_numpy(float) @ pk.down          # by i on j, along down
    i = pk.index(F["i"].to_numpy())
    grain = F["j"].to_numpy() != -1
    up = _sum(i, f, pk.n)                   # i pushed down on j: j pushes i up
    touched = _sum(i, None, pk.n) > 0
    if grain.any():
        j = pk.index(F["j"].to_numpy()[grain])
        up -= _sum(j, f[grain], pk.n)
        touched |= _sum(j, None, pk.n) > 0
    if not touched.any():
        return np.nan
    return float(np.mean(up[touched] > 0))


def _flags(pk, K, F):
    """near_wall, arch, wedged, floor per grain (see :func:`model_loads`)."""
    from ..transmissions import transmission

    d = pk.dim
    cols = ["f" + a for a in "xyz"[:d]]
    f = F[cols].to_numpy(float)
    wall = F["j"].to_numpy() == -1
    i = pk.index(F["i"].to_numpy())
    down = f @ pk.down
    horiz = np.linalg.norm(f - down[:, None] * pk.down[None, :], axis=1)
    # a side wall: a wall force more horizontal than vertical (floors push up)
    hw = _sum(i[wall], horiz[wall], pk.n)
    vw = _sum(i[wall], np.abs(down[wall]), pk.n)
    near_wall = (hw > vw) & (hw > 0)
    arch = arch_grains(pk, F, wall, down, horiz, i)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", GranetWarning)
        T = transmission(pk, K, rule="uniform", orientation="down")
    wedged = np.zeros(pk.n, bool)
    tab = T.report.undersupported
    if len(tab):
        wedged[tab["grain"].to_numpy(int)] = True
    return near_wall, arch, wedged, np.asarray(pk.on_floor, bool)


def _slabs(pk):
    depth = -(pk.height - pk.height.max()) if pk.n else np.zeros(0)
    r = float(pk.radii.mean()) if pk.n else 1.0
    return np.floor(depth / (2.0 * r)).astype(int)


def _propagated(pk, K, rule, seed):
    from ..transmissions import transmission
    from ..weights import propagate

    T = transmission(pk, K, rule=rule, seed=seed, orientation="down")
    res = propagate(T)
    return np.asarray(res.weights, float), float(res.floor.sum()) / res.total if res.total > 0 else np.nan


def model_loads(pk, K, rules=RULES, forces=None, solutions=None, n_draws=20, seed=0, layers=None):
    r"""Per grain, the measured load and every rule's and solution's load (granet's table).

    Parameters
    ----------
    pk : Packing
    K : Contacts
        The measured contacts (the scalar rules transmit through them).
    rules : sequence, default ("uniform", "random", "balance")
        Scalar rules (anything :func:`granet.transmission` takes), each built
        with ``orientation="down"`` (by height along ``pk.down``, as the
        paper does) and propagated. Random rules (``"random"``, the q-model,
        and ``("dirichlet", a)``) are ensembles of ``n_draws`` draws with
        seeds ``seed, seed + 1, …``: their load is the mean over the draws.
    forces : ndarray (M, D) or DataFrame, optional
        The measured forces (see :func:`measured_network`; default those
        stored with K).
    solutions : dict, optional
        Vector networks to compare as well: ``{name: F}`` with ``F`` a force
        table (:func:`granet.forces.solve`) or a
        :class:`granet.forces.ForceEnsemble` (the mean load over its
        samples, with their spread).
    n_draws : int, default 20
    seed : int, default 0
    layers : array_like of int, shape (N,), optional
        Layer per grain; default: horizontal slabs one mean diameter thick,
        counted from the top along ``down`` (granet's choice, rule-independent).

    Returns
    -------
    DataFrame
        ``id``, ``layer``, ``w0``, ``measured`` (:math:`W_j`, the load grain
        j passes down in the measured network: :func:`transmitted_load`), per
        rule or solution ``<name>`` (its load :math:`w_j`) and
        ``rel_<name>`` = :math:`(w_j - W_j)/W_j`, for ensembles ``std_<name>``
        (the standard deviation over draws or samples); flags
        ``near_wall`` (a wall force more horizontal than vertical: a side
        wall), ``arch`` (the measured downward force the grain delivers is
        inclined by more than 45° on average), ``wedged`` (off the floor with
        fewer than D contacts below it by height, yet held by the measured
        forces: by friction or by neighbours at its side), ``floor``.
        ``attrs``: ``rules`` (names, kinds, floor fractions, draws) for
        :func:`model_vs_measured`.

    Examples
    --------
    >>> import granet as gn
    >>> pk, K = gn.generate.deposition(40, seed=2)
    >>> F = gn.forces.solve(pk, K, mu=0.5)
    >>> L = gn.analysis.model_loads(pk, K, rules=("uniform",), forces=F)
    >>> bool((L["measured"] >= L["w0"] - 1e-9).all())
    True
    """
    from .._validate import number, seed_value

    seed_value(seed)
    n_draws = number(n_draws, "n_draws", lo=1, integer=True)
    F = measured_network(pk, K, forces)
    W = transmitted_load(pk, K, F)
    if layers is None:
        layers = _slabs(pk)
    layers = np.asarray(layers)
    if layers.shape != (pk.n,):
        raise InputError(f"layers must have shape ({pk.n},), got {layers.shape}")
    tab = pd.DataFrame({"id": np.asarray(pk.ids), "layer": layers, "w0": np.asarray(pk.weights, float),
                        "measured": W})
    meta = {"measured": {"kind": "measurement", "floor_fraction": _floor_fraction(pk, F),
                         "n_draws": 1}}
    Wpos = np.where(W > 0, W, np.nan)
    seen = {}   # one warning per rule (the first draw's), not one per draw
    for rule in rules:
        name = _rule_name(rule)
        draws = n_draws if _is_ensemble(rule) else 1
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", GranetWarning)
            out = [_propagated(pk, K, rule, seed + k) for k in range(draws)]
        if caught:
            seen[f"rule {name!r}" + (f" (draw 1 of {draws})" if draws > 1 else "")
                 + f": {caught[0].message}"] = caught[0].category
        ws = np.array([o[0] for o in out])
        tab[name] = ws.mean(axis=0)
        if draws > 1:
            tab["std_" + name] = ws.std(axis=0, ddof=1)
        meta[name] = {"kind": "scalar", "floor_fraction": float(np.mean([o[1] for o in out])),
                      "n_draws": draws}
    for name, sol in (solutions or {}).items():
        if hasattr(sol, "network") and hasattr(sol, "fn"):
            nets = [sol.network(k) for k in range(len(sol))]
        else:
            nets = [measured_network(pk, K, sol)]
        if not nets:
            raise InputError(f"solution {name!r} has no samples")
        ws = np.array([transmitted_load(pk, K, G) for G in nets])
        tab[name] = ws.mean(axis=0)
        if len(nets) > 1:
            tab["std_" + name] = ws.std(axis=0, ddof=1)
        meta[name] = {"kind": "vector", "floor_fraction": float(np.mean([_floor_fraction(pk, G)
                                                                         for G in nets])),
                      "n_draws": len(nets)}
    for name in meta:
        if name != "measured":
            tab["rel_" + name] = (tab[name].to_numpy() - W) / Wpos
    for msg, cat in seen.items():
        warnings.warn(msg, cat, stacklevel=2)
    tab["near_wall"], tab["arch"], tab["wedged"], tab["floor"] = _flags(pk, K, F)
    tab.attrs["rules"] = meta
    return tab


def _row(tab, name, meta):
    W = tab["measured"].to_numpy()
    w = tab[name].to_numpy()
    e = np.abs(tab["rel_" + name].to_numpy()) if name != "measured" else np.zeros(W.size)
    e = e[np.isfinite(e)]
    std = tab.get("std_" + name)
    spread = (float(np.nanmedian(std.to_numpy() / np.where(W > 0, W, np.nan)))
              if std is not None and np.isfinite(W).any() and (W > 0).any() else 0.0)
    return {"rule": name, "kind": meta["kind"],
            "pearson_r": _pearson(W, w),
            "spearman_r": _pearson(stats.rankdata(W), stats.rankdata(w)) if W.size else np.nan,
            "median_rel_error": float(np.median(e)) if e.size else np.nan,
            "p90_rel_error": float(np.quantile(e, 0.9)) if e.size else np.nan,
            "floor_fraction": meta["floor_fraction"], "spread": spread,
            "n_draws": int(meta["n_draws"]), "n_grains": int(W.size)}


def _ranked(rows):
    df = pd.DataFrame(rows)
    first = df[df["kind"] == "measurement"]
    rest = df[df["kind"] != "measurement"].sort_values("median_rel_error", kind="stable",
                                                       na_position="last")
    rest = rest.assign(rank=np.arange(1, len(rest) + 1))
    out = pd.concat([first.assign(rank=0), rest], ignore_index=True)
    return out[COLUMNS]


def model_vs_measured(pk, K, rules=RULES, forces=None, solutions=None, n_draws=20, seed=0,
                      layers=None, loads=None):
    r"""How well each scalar rule (and vector solution) predicts the measured loads, one row each.

    The measured forces are the data, the scalar model the hypothesis
    (granet's comparison; the question is the paper's, Section 10). Per grain,
    a rule's transmitted weight :math:`w_j` (``orientation="down"``, as in the
    paper) against the load :math:`W_j` the grain passes down in the measured
    network (its weight plus what it receives from above, along ``down``:
    :func:`transmitted_load`); see :func:`model_loads` for the table behind
    it.

    Parameters
    ----------
    pk, K, rules, forces, solutions, n_draws, seed, layers
        See :func:`model_loads`.
    loads : DataFrame, optional
        A :func:`model_loads` table to summarise instead of computing it.

    Returns
    -------
    DataFrame
        One row per rule or solution, the measurement first, then the models
        from best to worst median error: ``rule`` (name), ``kind``
        (``measurement``, ``scalar``, ``vector``), ``rank`` (0 for the
        measurement), ``pearson_r`` and ``spearman_r`` (correlation of
        :math:`w` with :math:`W` over grains), ``median_rel_error`` and
        ``p90_rel_error`` (of :math:`|w_j - W_j|/W_j`), ``floor_fraction``
        (the fraction of the total weight that reaches the floor: for a
        scalar rule its floor total over the applied weight, the rest ends
        at unsupported grains; for the measurement and vector networks the
        walls' vertical push over :math:`\sum w^0`, i.e. 1 minus the data's
        net imbalance; NaN without wall forces), ``spread`` (ensembles: the
        median over grains of the standard deviation over draws, relative to
        :math:`W_j`; 0 otherwise), ``n_draws``, ``n_grains``.

    Examples
    --------
    >>> import granet as gn
    >>> pk, K = gn.generate.deposition(40, seed=2)
    >>> F = gn.forces.solve(pk, K, mu=0.5)
    >>> t = gn.analysis.model_vs_measured(pk, K, forces=F, n_draws=5)
    >>> t["rule"].iloc[0], sorted(t["rule"])
    ('measured', ['balance', 'measured', 'random', 'uniform'])
    """
    tab = loads if loads is not None else model_loads(pk, K, rules, forces, solutions, n_draws,
                                                      seed, layers)
    meta = tab.attrs.get("rules")
    if not meta:
        raise InputError("loads must be a table of gn.analysis.model_loads (attrs['rules'] is missing)")
    return _ranked([_row(tab, name, m) for name, m in meta.items()])


def model_vs_measured_layers(pk, K, rules=RULES, forces=None, solutions=None, n_draws=20, seed=0,
                             layers=None, loads=None):
    r"""The comparison of :func:`model_vs_measured` per layer (granet's table).

    Returns
    -------
    DataFrame
        One row per layer and rule or solution: ``layer``, ``rule``, ``n``
        (grains), ``measured`` (mean :math:`W`), ``model`` (mean :math:`w`),
        ``ratio`` (model / measured mean), ``pearson_r`` inside the layer,
        ``median_rel_error``.

    Examples
    --------
    >>> import granet as gn
    >>> pk, K = gn.generate.deposition(60, seed=2)
    >>> F = gn.forces.solve(pk, K, mu=0.5)
    >>> t = gn.analysis.model_vs_measured_layers(pk, K, rules=("uniform",), forces=F)
    >>> list(t.columns)
    ['layer', 'rule', 'n', 'measured', 'model', 'ratio', 'pearson_r', 'median_rel_error']
    """
    tab = loads if loads is not None else model_loads(pk, K, rules, forces, solutions, n_draws,
                                                      seed, layers)
    meta = tab.attrs.get("rules")
    if not meta:
        raise InputError("loads must be a table of gn.analysis.model_loads (attrs['rules'] is missing)")
    names = [n for n in meta if n != "measured"]
    cols = ["layer", "rule", "n", "measured", "model", "ratio", "pearson_r", "median_rel_error"]
    if not names or tab.empty:
        return pd.DataFrame(columns=cols)
    parts = []
    lay = tab["layer"].to_numpy()
    order = np.argsort(lay, kind="stable")
    keys, start = np.unique(lay[order], return_index=True)
    bounds = np.r_[start, lay.size]
    W = tab["measured"].to_numpy()[order]
    for name in names:
        w = tab[name].to_numpy()[order]
        e = np.abs(tab["rel_" + name].to_numpy()[order])
        for k, key in enumerate(keys):
            a, b = bounds[k], bounds[k + 1]
            Wm, wm = float(W[a:b].mean()), float(w[a:b].mean())
            ek = e[a:b][np.isfinite(e[a:b])]
            parts.append((key, name, b - a, Wm, wm, wm / Wm if Wm > 0 else np.nan,
                          _pearson(W[a:b], w[a:b]), float(np.median(ek)) if ek.size else np.nan))
    return pd.DataFrame(parts, columns=cols)

