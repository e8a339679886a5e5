r"""Fragility: how much a small perturbation changes the layers, the force chains
and the weight field.

Provenance: the paper (Section 7) argues qualitatively that a local change
re-routes the layers and the chain network; every measure below is granet's
own definition. Strong edges use the local threshold by default
(:func:`granet.analysis.strong_edges`).

A *state* is everything computed on one packing (:func:`fragility_state`).
Two states are compared grain by grain through the grains' external ids (so
grains removed or re-settled are matched correctly):

- the fraction of grains that change layer (a grain reached in one state
  only counts as changed),
- the Jaccard overlap of the strong-chain edge sets (edges as id pairs),
- the relative L1 change of the weight field :math:`\sum|w'-w| / \sum|w|`,
- the same changes as a function of the distance from the perturbation.

An unperturbed state compared with itself gives exactly 0, 1 and 0.

With ``rule="random"`` the fractions are *frozen disorder*: each contact
(sender id, supporter id) gets its own Exp(1) variate from a hash of the seed
and the two ids, normalised per sender (Dirichlet(1,…,1), the q-model), so
that a perturbation changes only the contacts it changes.
"""

import math

import numpy as np
import pandas as pd
from scipy import stats

from .._errors import InputError
from .._progress import bar as progress_bar
from .._validate import rng
from ._chains import _edge_threshold, _threshold_label
from .._sorting import unique

__all__ = ["FragilityState", "fragility_state", "frozen_random_rule", "fragility",
           "fragility_profile", "fragility_experiment", "perturbation"]


def _hash_ids(ids):
    return pd.util.hash_array(np.asarray(ids)).astype(np.uint64)


def _splitmix(x):
    x = (x + np.uint64(0x9E3779B97F4A7C15)) & np.uint64(0xFFFFFFFFFFFFFFFF)
    x = (x ^ (x >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    x = (x ^ (x >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return x ^ (x >> np.uint64(31))


def frozen_random_rule(seed=0):
    """A q-model transmission rule whose fractions are fixed per contact identity.

    Provenance: the q-model's Dirichlet(1, …, 1) fractions (Coppersmith et al. 1996), frozen per
    contact by granet.

    Returns a callable for :func:`granet.transmission` (``rule=``): the value
    of edge j → i is an Exp(1) variate determined by ``seed`` and the ids of j
    and i; normalised per sender this is Dirichlet(1, …, 1).

    Examples
    --------
    >>> import granet as gn
    >>> pk, K = gn.generate.deposition(200, seed=1)
    >>> T1 = gn.transmission(pk, K, rule=frozen_random_rule(5))
    >>> T2 = gn.transmission(pk, K, rule=frozen_random_rule(5))
    >>> bool((T1.fractions == T2.fractions).all())
    True
    """
    s = np.uint64(int(seed) & 0xFFFFFFFFFFFFFFFF)

    def frozen_random(senders, supporters, packing):
        hid = _hash_ids(packing.ids)
        with np.errstate(over="ignore"):
            h = _splitmix(_splitmix(hid[senders] ^ s) + hid[supporters] * np.uint64(0x632BE59BD9B4E019))
        u = ((h >> np.uint64(11)).astype(np.float64) + 0.5) / float(1 << 53)
        return -np.log(u)

    return frozen_random


class FragilityState:
    """Everything granet computes on one packing, for comparisons.

    Provenance: granet's own.

    Attributes
    ----------
    packing, contacts, neighbours, transmission, propagation, layering
    ids : ndarray (N,)
        External grain ids.
    strong : ndarray of bool (E,)
        Strong transmissions (force above the threshold; by default the
        local one, see :func:`granet.analysis.strong_edges`).
    threshold_kind : str
        Description of the threshold.
    strong_keys : ndarray of uint64
        Sorted hashes of the strong edges as (sender id, supporter id).
    """

    def __init__(self, packing, contacts, neighbours, transmission, propagation, layering,
                 threshold):
        self.packing = packing
        self.contacts = contacts
        self.neighbours = neighbours
        self.transmission = transmission
        self.propagation = propagation
        self.layering = layering
        self.ids = np.asarray(packing.ids)
        f = np.asarray(propagation.forces, float)
        T = transmission
        self.threshold_kind = _threshold_label(threshold)
        self.strong = f > _edge_threshold(f, np.asarray(T.senders, np.int64), T, threshold,
                                          layering)
        h = _hash_ids(self.ids)
        with np.errstate(over="ignore"):
            key = _splitmix(h[np.asarray(T.senders)[self.strong]]) ^ h[np.asarray(T.supporters)[self.strong]]
        self.strong_keys = unique(key)

    def __repr__(self):
        return (f"<FragilityState N={self.packing.n} layers={self.layering.n_layers} "
                f"strong={int(self.strong.sum())}>")


def fragility_state(pk, K, rule="uniform", seed=0, load_at=None, load_total=None,
                    threshold="local", neighbours=None, load_set=None):
    """Transmission, weights, layers and strong network of one packing.

    Provenance: granet's own (the paper's fragility, Section 7, is qualitative).

    Parameters
    ----------
    pk : Packing
    K : Contacts
    rule : str or callable
        As in :func:`granet.transmission`; ``"random"`` means
        :func:`frozen_random_rule` (``seed``).
    seed : int
    load_at : float or sequence, optional
        Horizontal position of a point load (:func:`granet.weights.point_load`);
        the layers then start from the loaded grain. Default: no external load,
        layers from the exposed top surface.
    load_total : float, optional
        Size of the point load (default: the total proper weight).
    threshold
        Strong-edge threshold (see :func:`strong_edges`): default the local
        mean force of each layer; ``"mean"`` is the global split of Radjai et
        al. (1998), under which a perturbation that shifts weight between
        depths changes the strong set wholesale.
    neighbours : Neighbours, optional
        Reuse a navigation map (when the geometry did not change).
    load_set : optional
        Load set of the layers (see :func:`granet.layers`) when there is no
        point load; default the exposed top surface.

    Returns
    -------
    FragilityState
    """
    from .. import layers, navigation_map, propagate, transmission
    from ..weights import point_load

    C = neighbours if neighbours is not None else navigation_map(pk, contacts=K, progress=False)
    r = frozen_random_rule(seed) if isinstance(rule, str) and rule == "random" else rule
    T = transmission(pk, K, rule=r, seed=seed)
    load, ls = None, load_set
    if load_at is not None:
        total = float(np.sum(pk.weights)) if load_total is None else float(load_total)
        load = point_load(pk, load_at, total=total)
        ls = np.flatnonzero(load > 0)
    res = propagate(T, load=load)
    lay = layers(C, T, load_set=ls)
    return FragilityState(pk, K, C, T, res, lay, threshold)


def _match(a, b):
    """Indices (ia, ib) of the grains present in both states, matched by id."""
    ka, kb = _hash_ids(a.ids), _hash_ids(b.ids)
    if unique(ka).size != ka.size or unique(kb).size != kb.size:
        raise InputError("grain ids must be unique to compare two states")
    common, ia, ib = np.intersect1d(ka, kb, assume_unique=True, return_indices=True)
    return ia, ib


def _changes(a, b):
    ia, ib = _match(a, b)
    la, lb = np.asarray(a.layering.layer)[ia], np.asarray(b.layering.layer)[ib]
    wa, wb = np.asarray(a.propagation.weights)[ia], np.asarray(b.propagation.weights)[ib]
    return ia, ib, la != lb, np.abs(wb - wa), wa


def fragility(a, b):
    r"""Change between two states (e.g. before and after a perturbation).

    Provenance: granet's own measures of the paper's qualitative fragility (Section 7).

    Parameters
    ----------
    a, b : FragilityState

    Returns
    -------
    DataFrame, one row
        ``grains`` (matched by id), ``only_a``, ``only_b`` (grains in one
        state only), ``layer_change`` (fraction of matched grains whose layer
        differs), ``jaccard_strong`` (:math:`|S_a ∩ S_b| / |S_a ∪ S_b|` of the strong
        edge sets; 1 when both are empty), ``weight_l1``
        (:math:`\sum|w_b - w_a| / \sum|w_a|` over matched grains),
        ``layers_a``, ``layers_b``.

    Examples
    --------
    >>> import granet as gn
    >>> pk, K = gn.generate.deposition(300, seed=1)
    >>> s = fragility_state(pk, K)
    >>> fragility(s, s)[["layer_change", "jaccard_strong", "weight_l1"]].to_numpy().tolist()
    [[0.0, 1.0, 0.0]]
    """
    ia, ib, changed, dw, wa = _changes(a, b)
    sa, sb = a.strong_keys, b.strong_keys
    inter = np.intersect1d(sa, sb, assume_unique=True).size
    union = sa.size + sb.size - inter
    tot = np.abs(wa).sum()
    return pd.DataFrame([{
        "grains": ia.size, "only_a": a.ids.size - ia.size, "only_b": b.ids.size - ib.size,
        "layer_change": float(changed.mean()) if ia.size else np.nan,
        "jaccard_strong": float(inter / union) if union else 1.0,
        "weight_l1": float(dw.sum() / tot) if tot > 0 else np.nan,
        "layers_a": a.layering.n_layers, "layers_b": b.layering.n_layers}])


def fragility_profile(a, b, site, bins=10, max_distance=None):
    """Changes as a function of the distance from the perturbation site.

    Provenance: granet's own.

    Parameters
    ----------
    a, b : FragilityState
    site : array_like, shape (D,) or (k, D)
        Where the perturbation acted (distance to the nearest site, minimum
        image along periodic axes of ``a.packing``).
    bins : int or array_like
        Distance bins (count, or edges).
    max_distance : float, optional

    Returns
    -------
    DataFrame, one row per bin
        ``distance_lo``, ``distance_hi``, ``grains``, ``layer_change``
        (fraction), ``weight_change`` (mean :math:`|Δw|` / mean w of the matched
        grains in the bin).
    """
    pk = a.packing
    s = np.atleast_2d(np.asarray(site, float))
    if s.shape[1] != pk.dim:
        raise InputError(f"site needs {pk.dim} coordinates, got {s.shape[1]}")
    ia, ib, changed, dw, wa = _changes(a, b)
    x = pk.centres[ia]
    d = x[:, None, :] - s[None, :, :]
    if pk.box is not None:
        per = np.r_[np.isfinite(pk.box), False]
        L = np.r_[np.where(np.isfinite(pk.box), pk.box, 1.0), 1.0]
        d = np.where(per, d - L * np.round(d / L), d)
    dist = np.sqrt((d**2).sum(-1)).min(axis=1)
    hi = float(dist.max()) if max_distance is None else float(max_distance)
    edges = np.linspace(0, hi, int(bins) + 1) if np.ndim(bins) == 0 else np.asarray(bins, float)
    k = np.clip(np.searchsorted(edges, dist, side="right") - 1, 0, edges.size - 2)
    inside = dist <= edges[-1]
    nb = edges.size - 1
    cnt = np.bincount(k[inside], minlength=nb)
    lc = np.bincount(k[inside], weights=changed[inside].astype(float), minlength=nb)
    dws = np.bincount(k[inside], weights=dw[inside], minlength=nb)
    was = np.bincount(k[inside], weights=np.abs(wa[inside]), minlength=nb)
    with np.errstate(invalid="ignore", divide="ignore"):
        return pd.DataFrame({"distance_lo": edges[:-1], "distance_hi": edges[1:], "grains": cnt,
                             "layer_change": lc / cnt, "weight_change": dws / was})


# -- perturbations: callables (pk, K, load_at, g) -> (pk, K, load_at, site, same_geometry) --
def perturbation(kind, **params):
    """A perturbation for :func:`fragility_experiment`.

    Provenance: granet's own.

    Parameters
    ----------
    kind : {"tilt", "displace", "remove", "move_load"}
        - ``"tilt"``, ``degrees`` (and ``axis=0``): gravity tilted, contacts
          and geometry unchanged (:func:`granet.generate.tilt`);
        - ``"displace"``, ``k``, ``delta``: k random grains displaced by δ and
          re-settled (:func:`granet.generate.displace`);
        - ``"remove"`` (optional ``grain``): one grain (random, not on the
          floor) removed, what rested on it re-settles
          (:func:`granet.generate.remove`);
        - ``"move_load"``, ``dx``: the point load moved by dx along axis 0.

    Returns
    -------
    callable
        ``f(pk, K, load_at, rng) -> (pk, K, load_at, site, same_geometry)``;
        ``site`` (D,) or (k, D) or None is where it acted.

    Examples
    --------
    >>> perturbation("tilt", degrees=1.0).__name__
    'tilt(1 deg)'
    """
    from .. import generate

    if kind == "tilt":
        deg, axis = float(params.get("degrees", 1.0)), int(params.get("axis", 0))

        def f(pk, K, load_at, g):
            return generate.tilt(pk, math.radians(deg), axis=axis), K, load_at, None, True
        name = f"tilt({deg:g} deg)"
    elif kind == "displace":
        k, delta = int(params["k"]), float(params["delta"])

        def f(pk, K, load_at, g):
            new, K2, moved = generate.displace(pk, k, delta, seed=g, K=K)
            return new, K2, load_at, pk.centres[moved], False
        name = f"displace({k}, {delta:g})"
    elif kind == "remove":
        grain = params.get("grain")

        def f(pk, K, load_at, g):
            cand = np.flatnonzero(~np.asarray(pk.on_floor))
            i = int(g.choice(cand)) if grain is None else int(grain)
            new, K2 = generate.remove(pk, i, K, seed=g)
            return new, K2, load_at, pk.centres[i], False
        name = "remove"
    elif kind == "move_load":
        dx = float(params["dx"])

        def f(pk, K, load_at, g):
            if load_at is None:
                raise InputError("move_load needs a point load (load_at=...)")
            p = np.atleast_1d(np.asarray(load_at, float)).copy()
            p[0] += dx
            return pk, K, p, np.r_[p, pk.height.max()], True
        name = f"move_load({dx:g})"
    else:
        raise InputError(f"unknown perturbation {kind!r}; use 'tilt', 'displace', 'remove' "
                         "or 'move_load'")
    f.__name__ = name
    return f


def _ci(x, ci):
    x = np.asarray(x, float)
    x = x[np.isfinite(x)]
    if x.size < 2:
        return (x.mean() if x.size else np.nan), np.nan, np.nan
    m, se = x.mean(), x.std(ddof=1) / np.sqrt(x.size)
    if se == 0:
        return m, m, m
    t = stats.t.ppf(0.5 + ci / 2, x.size - 1)
    return m, m - t * se, m + t * se


def fragility_experiment(make, perturb, seeds, rule="uniform", load_at=None, threshold="local",
                         fixed_load_set=True, ci=0.95, progress=None):
    """Repeat a perturbation over seeds and summarise with confidence intervals.

    Provenance: granet's own.

    Parameters
    ----------
    make : callable
        ``make(seed) -> (Packing, Contacts)``, e.g.
        ``lambda s: gn.generate.deposition(2000, seed=s)``.
    perturb : callable
        From :func:`perturbation`, or any ``f(pk, K, load_at, rng) -> (pk,
        K, load_at, site, same_geometry)``.
    seeds : sequence of int
        One packing (and one frozen disorder, and one perturbation draw) per seed.
    rule, load_at, threshold
        As in :func:`fragility_state`.
    fixed_load_set : bool, default True
        Without a point load, seed the layers of the perturbed packing from
        the same grains (by id) as the unperturbed one, so that the measures
        show how the perturbation changes the transmission and not only
        which grains the top-surface detection calls exposed (which moves
        with ``down``: even a 0.01° tilt changes it and, through the L0
        closure, renumbers most layers).
    ci : float
        Level of the t confidence intervals over seeds.
    progress : bool, optional
        A tqdm bar of the seeds done, on stderr.
        Default: only when stderr is a terminal; the environment variable
        ``GRANET_PROGRESS=1`` or ``0`` forces bars on or off.

    Returns
    -------
    per_seed : DataFrame
        ``seed`` and the columns of :func:`fragility`.
    summary : DataFrame
        One row per measure (``layer_change``, ``jaccard_strong``,
        ``weight_l1``): ``measure``, ``mean``, ``ci_lo``, ``ci_hi``, ``n``.
    """
    rows = []
    for s in progress_bar(progress, iterable=list(seeds), desc="fragility"):
        pk, K = make(s)
        a = fragility_state(pk, K, rule=rule, seed=s, load_at=load_at, threshold=threshold)
        pk2, K2, load2, site, same = perturb(pk, K, load_at, rng(s))
        ls = None
        if fixed_load_set and load2 is None:
            _, ib = np.intersect1d(_hash_ids(a.ids[a.layering.load_set]), _hash_ids(pk2.ids),
                                   return_indices=True)[1:]
            ls = np.sort(ib)
        b = fragility_state(pk2, K2, rule=rule, seed=s, load_at=load2, threshold=threshold,
                            neighbours=a.neighbours if same else None, load_set=ls)
        r = fragility(a, b).iloc[0].to_dict()
        r["seed"] = s
        rows.append(r)
    per = pd.DataFrame(rows)
    per = per[["seed"] + [c for c in per.columns if c != "seed"]]
    summ = []
    for m in ("layer_change", "jaccard_strong", "weight_l1"):
        mean, lo, hi = _ci(per[m], ci)
        summ.append({"measure": m, "mean": mean, "ci_lo": lo, "ci_hi": hi,
                     "n": int(per[m].notna().sum())})
    return per, pd.DataFrame(summ)
