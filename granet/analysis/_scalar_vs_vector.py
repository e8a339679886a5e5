"""How good is the scalar model? Scalar weights against the loads of a vector force network."""

from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy import stats

from .._errors import InputError

__all__ = ["ScalarVsVector", "carried_load", "transmitted_load", "scalar_vs_vector"]

RULES = ("uniform", "random", "balance")


def carried_load(pk, F):
    r"""The vertical load each grain carries in a vector force network (granet's definition).

    :math:`W_g = \sum_c \max(0, \mathbf f_{g \to c} \cdot \hat g)`: the part
    along ``pk.down`` of the forces grain *g* exerts on the grains, walls and
    floor below it. By the balance of *g* along ``down`` this equals its own
    weight plus the downward load it receives, the vector counterpart of the
    scalar :math:`w_i = w^0_i + \sum_j w_j Q_{ji}` (paper Eq. 4). It is what
    the force-oriented measured transmission propagates.

    Parameters
    ----------
    pk : Packing
    F : DataFrame
        A force network (:func:`granet.forces.solve`, a sample of
        :func:`granet.forces.ensemble`, or imported forces in normal form):
        ``i``, ``j`` (ids, ``-1`` for walls), ``fx fy [fz]`` (force by i on j).

    Returns
    -------
    ndarray, shape (N,)
    """
    d = pk.dim
    cols = ["f" + a for a in "xyz"[:d]]
    if not all(c in F.columns for c in cols + ["i", "j"]):
        raise InputError(f"F needs columns i, j and {cols}")
    f_down = F[cols].to_numpy(float) @ pk.down        # by i on j, along down
    i = pk.index(F["i"].to_numpy())
    grain = F["j"].to_numpy() != -1
    if "wall" in F.columns:
        grain &= F["wall"].fillna("").astype(str).to_numpy() == ""
    load = _sum(i, np.maximum(f_down, 0.0), pk.n)
    if grain.any():
        j = pk.index(F["j"].to_numpy()[grain])
        load += _sum(j, np.maximum(-f_down[grain], 0.0), pk.n)
    return load


def transmitted_load(pk, K, F):
    r"""The weights propagated by the force-oriented measured transmission of a vector network.

    ``gn.propagate(gn.transmission(pk, K, rule="measured", forces=f,
    orientation="force", wall_forces=fw))`` with ``f`` the grain-pair forces
    of ``F`` aligned to ``K.pairs`` and ``fw`` the total wall (and floor)
    force on each grain. For a balanced network it equals
    :func:`carried_load` (tested): the scalar pipeline run on vector forces.

    Returns
    -------
    ndarray, shape (N,)
    """
    from ..transmissions import transmission
    from ..weights import propagate

    d = pk.dim
    cols = ["f" + a for a in "xyz"[:d]]
    f = F[cols].to_numpy(float)
    wall = F["j"].to_numpy() == -1
    i = pk.index(F["i"].to_numpy())
    wf = np.zeros((pk.n, d))
    for k in range(d):
        wf[:, k] = -_sum(i[wall], f[wall, k], pk.n)
    a, b = i[~wall], pk.index(F["j"].to_numpy()[~wall])
    n = np.int64(pk.n)
    key = np.minimum(a, b) * n + np.maximum(a, b)
    pairs = np.asarray(K.pairs, np.int64)
    have = pairs[:, 0] * n + pairs[:, 1]
    order = np.argsort(key)
    pos = np.searchsorted(key[order], have)
    pos = np.minimum(pos, max(key.size - 1, 0))
    found = key.size > 0
    if not found or not np.array_equal(key[order][pos], have):
        raise InputError("F must hold one row for every contact of K")
    row = order[pos]
    fk = f[~wall][row] * np.where(a[row] == pairs[:, 0], 1.0, -1.0)[:, None]
    # no wall rows: the floor grains pass their weight to the floor (not zero wall forces: sinks)
    T = transmission(pk, K, rule="measured", forces=fk, orientation="force",
                     wall_forces=wf if wall.any() else None)
    return propagate(T).weights


@dataclass
class ScalarVsVector:
    """The comparison of :func:`scalar_vs_vector` (tables documented there)."""

    grains: pd.DataFrame
    layers: pd.DataFrame
    summary: pd.DataFrame


def _categories(pk, K, F, T):
    d = pk.dim
    ids = np.asarray(pk.ids)
    wall = F["j"].to_numpy() == -1
    names = F["wall"].fillna("").astype(str).str.lower().to_numpy() if "wall" in F.columns else np.full(len(F), "")
    side = wall & ~np.isin(names, ("floor", "bottom", "base"))
    near_wall = np.zeros(pk.n, bool)
    near_wall[pk.index(F["i"].to_numpy()[side])] = True
    under = np.zeros(pk.n, bool)
    tab = getattr(getattr(T, "report", None), "undersupported", None)
    if tab is not None and len(tab):
        under[tab["grain"].to_numpy(int)] = True
    # arch: the downward force a grain delivers is inclined by more than 45° on average
    cols = ["f" + a for a in "xyz"[:d]]
    f = F[cols].to_numpy(float)
    down = f @ pk.down
    horiz = np.linalg.norm(f - down[:, None] * pk.down[None, :], axis=1)
    arch = arch_grains(pk, F, wall, down, horiz, pk.index(F["i"].to_numpy()))
    return near_wall, under, arch, np.asarray(pk.on_floor, bool), ids


def arch_grains(pk, F, wall, down, horiz, i):
    """Grains whose delivered downward force is inclined by more than 45° on average.

    Per grain, the vertical ``v`` and horizontal ``h`` parts of the forces by
    which it pushes down on grains and walls (``down``, ``horiz``: the parts of
    each row of ``F`` along and across ``pk.down``; ``i``: the rows' first
    grains as indices; ``wall``: the wall rows); an arch grain has ``h > v > 0``
    (granet's definition).
    """
    push = down > 0
    v = _sum(i[push], down[push], pk.n)
    h = _sum(i[push], horiz[push], pk.n)
    grain = ~wall
    if grain.any():
        j = pk.index(F["j"].to_numpy()[grain])
        pj = down[grain] < 0
        v += _sum(j[pj], -down[grain][pj], pk.n)
        h += _sum(j[pj], horiz[grain][pj], pk.n)
    return (h > v) & (v > 0)


def scalar_vs_vector(pk, K, F, rules=RULES, layers=None, seed=0):
    r"""Per grain and per layer, the scalar rules' weights against the vector network's loads.

    granet's own comparison (the question is the paper's, Section 10; the
    rules are those of docs/model.md; the flags and error measures are granet's).

    The paper (Section 10) says the vector nature of the forces "has been
    completely neglected. Nevertheless ... the scalar description is very
    powerful". This measures it on one packing: each scalar rule's weights
    :math:`w` (:func:`granet.transmission` + :func:`granet.propagate`)
    against the vertical load :math:`W` each grain carries in the vector
    network ``F``: the weights of the force-oriented measured transmission
    (:func:`transmitted_load`, equal to :func:`carried_load` when ``F``
    balances).

    Parameters
    ----------
    pk : Packing
    K : Contacts
        The contacts the scalar rules transmit through (those of ``F``).
    F : DataFrame
        A vector force network (solved, sampled or imported).
    rules : sequence, default ("uniform", "random", "balance")
        Transmission rules (anything :func:`granet.transmission` takes);
        ``"random"`` is seeded with ``seed``.
    layers : array_like of int, shape (N,), optional
        Layer index per grain (e.g. ``gn.layers(C, T).layer``). Default:
        horizontal slabs one mean diameter thick, counted from the top
        (depth along ``down``) — granet's choice, cheap and rule-independent.
    seed : int, default 0

    Returns
    -------
    ScalarVsVector
        ``grains``: ``id``, ``layer``, ``vector`` (W), one column per rule
        (w), ``err_<rule>`` = (w − W) / mean W, and flags ``near_wall`` (a
        wall contact other than the floor), ``under_supported`` (fewer than
        D supports in the scalar transmission, not on the floor), ``arch``
        (the downward force it delivers is inclined by more than 45° on
        average: a sideways, arching load path), ``floor``.
        ``layers``: per layer ``layer``, ``n``, mean ``vector`` and mean per
        rule, and ``r_<rule>`` the Pearson correlation inside the layer.
        ``summary``: per rule ``pearson``, ``spearman``, ``mae`` and ``rmse``
        of the relative error, its ``p05``/``p95`` quantiles, ``layer_r``
        (correlation of the layer means) and the ``mae`` on the flagged
        grains (``mae_near_wall``, ``mae_arch``, ``mae_under_supported``)
        and on the rest (``mae_bulk``).

    Examples
    --------
    >>> import granet as gn
    >>> pk, K = gn.generate.deposition(40, seed=2)
    >>> F = gn.forces.solve(pk, K, mu=0.5)
    >>> cmp = gn.analysis.scalar_vs_vector(pk, K, F, rules=("uniform",))
    >>> float(cmp.summary.loc["uniform", "pearson"]) > 0.5
    True
    """
    from ..transmissions import transmission
    from ..weights import propagate

    W = transmitted_load(pk, K, F)
    scale = float(W.mean()) if W.size and W.mean() > 0 else 1.0
    if layers is None:
        depth = -(pk.height - pk.height.max())
        layers = np.floor(depth / (2.0 * float(pk.radii.mean()))).astype(int)
    layers = np.asarray(layers)
    if layers.shape != (pk.n,):
        raise InputError(f"layers must have shape ({pk.n},), got {layers.shape}")
    tab = pd.DataFrame({"id": np.asarray(pk.ids), "layer": layers, "vector": W})
    first_T = None
    for rule in rules:
        name = rule if isinstance(rule, str) else str(rule)
        kw = {"seed": seed} if rule == "random" else {}
        T = transmission(pk, K, rule=rule, **kw)
        first_T = first_T or T
        w = propagate(T).weights
        tab[name] = w
        tab["err_" + name] = (w - W) / scale
    near, under, arch, floor, _ = _categories(pk, K, F, first_T)
    tab["near_wall"], tab["under_supported"], tab["arch"], tab["floor"] = near, under, arch, floor
    names = [r if isinstance(r, str) else str(r) for r in rules]
    g = tab.groupby("layer", sort=True)
    lay = g[["vector"] + names].mean()
    lay.insert(0, "n", g.size())
    for nm in names:
        lay["r_" + nm] = pd.Series({a: _pearson(s["vector"], s[nm]) for a, s in g[["vector", nm]]})
    lay = lay.reset_index()
    rows = {}
    for nm in names:
        e = tab["err_" + nm].to_numpy()
        bulk = ~(near | under | arch)
        rows[nm] = {
            "pearson": _pearson(tab["vector"], tab[nm]),
            "spearman": _pearson(stats.rankdata(tab["vector"]), stats.rankdata(tab[nm])),
            "mae": float(np.mean(np.abs(e))), "rmse": float(np.sqrt(np.mean(e**2))),
            "p05": float(np.quantile(e, 0.05)), "p95": float(np.quantile(e, 0.95)),
            "layer_r": _pearson(lay["vector"], lay[nm]),
            "mae_near_wall": _mae(e, near), "mae_arch": _mae(e, arch),
            "mae_under_supported": _mae(e, under), "mae_bulk": _mae(e, bulk),
        }
    summary = pd.DataFrame.from_dict(rows, orient="index")
    return ScalarVsVector(grains=tab, layers=lay, summary=summary)


def _pearson(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    if a.size < 2 or a.std() == 0 or b.std() == 0:
        return np.nan
    return float(np.corrcoef(a, b)[0, 1])


def _mae(e, mask):
    return float(np.mean(np.abs(e[mask]))) if mask.any() else np.nan


def _sum(index, values, n):
    """``np.bincount(index, values, n)`` as floats also when ``index`` is empty."""
    return np.bincount(index, values, n).astype(float, copy=False)
