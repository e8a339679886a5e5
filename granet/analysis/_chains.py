r"""Force chains: the strong network, chains along the dominant transmission,
their lengths in layers (the chain persistence length), directions and arches.

Provenance. The strong/weak split of the contact network at the mean force is
from the literature (Radjai, Wolf, Jean & Moreau, PRL 80, 61 (1998));
:func:`peters_chains` is the principal-stress criterion of Peters et al.,
Phys. Rev. E 72, 041307 (2005). Everything else here (chains as paths of
dominant transmissions, the *local* threshold, lengths in layers, merges and
splits) is granet's own definition; the paper (Aste, Di Matteo & Galleani
d'Agliano 2002) speaks of force chains qualitatively but does not define them.

The transmitted force on an edge j → i is :math:`f_{ji} = w_j Q_{j,i}`
(:attr:`granet.Propagation.forces`). An edge is *strong* when f exceeds a
threshold. The default threshold is **local**: the mean force of the
transmissions leaving the same layer :math:`\mathcal L_\alpha` as the edge
(or, without a layering, the same topological level of the transmission DAG).
Under gravity the weight grows with depth, so one global mean makes "strong"
mean "deep" (measured on a 2D deposition: strong fraction 0.00, 0.01, 0.51,
0.98, 0.99 by depth fifth with the global mean, 0.36–0.42 everywhere with
the local one). The global mean, Radjai's split, stays available as
``threshold="mean"``.

A *chain link* is the dominant (largest-force) transmission of a grain when
it is strong; where several links arrive at one grain the chain continues
from the strongest of them and the others end there. Chains are the maximal
paths of links, so every grain belongs to at most one chain. A grain where
two or more strong edges arrive is a *merge*, one from which two or more
strong edges leave a *split*; these junctions are where chains meet into
arches.
"""

import numpy as np
import pandas as pd

from .._errors import InputError
from .._sorting import unique

__all__ = ["strong_edges", "force_chains", "chain_length_distribution", "chain_statistics",
           "strong_fraction_by_depth", "peters_chains"]


def _forces(result):
    T = result.transmission
    return (np.asarray(T.senders, np.int64), np.asarray(T.supporters, np.int64),
            np.asarray(result.forces, float), T)


def strong_edges(result, threshold="local", layering=None):
    """Mask of the strong transmissions.

    Provenance: the global split at the mean force is Radjai et al., PRL 80, 61 (1998); the
    local (per-layer) threshold is granet's own.

    Parameters
    ----------
    result : Propagation
    threshold : "local", "mean", float, (kind, factor) or ("quantile", q)
        Strong means f > threshold.

        - ``"local"`` (default, granet's own): the mean force of the
          transmissions whose sender lies in the same layer (with
          ``layering``) or, without one, on the same topological level of the
          transmission DAG (:attr:`granet.Transmission.levels`). The strong
          fraction then does not drift with depth.
        - ``"mean"``: the mean force over all edges, the strong/weak split
          of Radjai et al., PRL 80, 61 (1998). Under gravity it selects the
          deep part of a pile.
        - a number: that force.
        - ``("local", factor)`` or ``("mean", factor)``: factor times the
          local or global mean.
        - ``("quantile", q)``: the global q-quantile of the forces.
    layering : Layering, optional
        Defines the layers of the local threshold.

    Returns
    -------
    ndarray of bool, shape (E,)
        Aligned with the transmission's edges.

    Examples
    --------
    >>> import granet as gn
    >>> T = gn.Transmission.from_arrays(3, [0, 0, 1], [1, 2, 2], [0.5, 0.5, 1.0])
    >>> res = gn.propagate(T)     # forces 0.5, 0.5 (level 0) and 1.5 (level 1)
    >>> strong_edges(res, "mean").tolist()     # global mean 0.833
    [False, False, True]
    >>> strong_edges(res).tolist()             # each level against its own mean
    [False, False, False]
    """
    src, _, f, T = _forces(result)
    return f > _edge_threshold(f, src, T, threshold, layering)


_KINDS = "'local', 'mean', a number, ('local'|'mean', factor) or ('quantile', q)"


def _parse_threshold(threshold):
    """(kind, value): kind in {"local", "mean", "quantile", "value"}."""
    if isinstance(threshold, str):
        if threshold not in ("local", "mean"):
            raise InputError(f"threshold must be {_KINDS}, got {threshold!r}")
        return threshold, 1.0
    if isinstance(threshold, tuple) and len(threshold) == 2:
        kind, v = threshold
        if kind not in ("local", "mean", "quantile"):
            raise InputError(f"threshold kind must be 'local', 'mean' or 'quantile', got {kind!r}")
        try:
            v = float(v)
        except (TypeError, ValueError):
            raise InputError(f"threshold {threshold!r}: the value must be a number") from None
        if kind == "quantile" and not 0 <= v <= 1:
            raise InputError(f"quantile must be in [0, 1], got {v}")
        return kind, v
    try:
        return "value", float(threshold)
    except (TypeError, ValueError):
        raise InputError(f"threshold must be {_KINDS}, got {threshold!r}") from None


def _depth_groups(src, T, layering):
    """Group (layer, or DAG level) of every edge's sender; -1 for unreached senders."""
    if layering is not None:
        return np.asarray(layering.layer, np.int64)[src]
    return np.asarray(T.levels, np.int64)[src]


def _edge_threshold(f, src, T, threshold, layering=None):
    """The threshold of every edge, shape (E,) (a constant for the global kinds)."""
    kind, v = _parse_threshold(threshold)
    if kind == "value":
        return np.full(f.size, v)
    if f.size == 0:
        return np.zeros(0)
    if kind == "quantile":
        return np.full(f.size, float(np.quantile(f, v)))
    if kind == "mean":
        return np.full(f.size, v * f.mean())
    g = _depth_groups(src, T, layering)
    g = g - g.min()
    tot = np.bincount(g, weights=f)
    cnt = np.bincount(g)
    return v * tot[g] / cnt[g]


def _threshold_label(threshold):
    kind, v = _parse_threshold(threshold)
    return {"local": f"local mean ×{v:g}", "mean": f"global mean ×{v:g}",
            "quantile": f"global {v:g}-quantile", "value": f"f > {v:g}"}[kind]


def _argmax_per_group(group, value, n, tie):
    """Index (into the edge arrays) of the largest value per group; -1 for empty groups.
    Equal values are decided by the smaller ``tie`` key."""
    best = np.full(n, -1, np.int64)
    if group.size == 0:
        return best
    o = np.lexsort((tie, -value, group))
    g = group[o]
    first = np.r_[True, g[1:] != g[:-1]]
    best[g[first]] = o[first]
    return best


def _id_rank(T):
    """Rank of every grain's external id: ties between equal forces are decided by ids,
    not by the order of the grains in the user's file."""
    pk = T.packing
    if pk is None or pk.ids is None:
        return np.arange(T.n_grains)
    return np.unique(np.asarray(pk.ids), return_inverse=True)[1]  # (Packing's ids sort: all
    # integers or all text)


def _chain_links(src, dst, f, strong, n, rank):
    """succ/pred pointers of the chain links and the link edge per sender."""
    dom = _argmax_per_group(src, f, n, rank[dst])    # dominant out-edge per grain
    cand = dom[dom >= 0]
    cand = cand[strong[cand]]
    # at a grain receiving several candidate links, the strongest continues the chain
    win = _argmax_per_group(dst[cand], f[cand], n, rank[src[cand]])
    link = cand[win[win >= 0]]
    succ = np.full(n, -1, np.int64)
    pred = np.full(n, -1, np.int64)
    succ[src[link]] = dst[link]
    pred[dst[link]] = src[link]
    return succ, pred, link


def _heads(pred):
    """Head (first grain) of the chain of every grain, by pointer doubling."""
    n = pred.size
    anc = np.where(pred >= 0, pred, np.arange(n))
    while True:
        nxt = anc[anc]
        if np.array_equal(nxt, anc):
            return anc
        anc = nxt


_CHAIN_COLUMNS = ["chain", "start", "end", "grains", "links", "layers", "length", "extent",
                  "angle", "mean_force", "max_force"]


def _empty_chains(n, reason, label):
    out = pd.DataFrame({c: pd.Series(dtype=float if c in ("layers", "length", "extent", "angle",
                                                        "mean_force", "max_force") else np.int64)
                        for c in _CHAIN_COLUMNS})
    out.attrs.update(grain_chain=np.full(n, -1, np.int64), reason=reason, threshold_kind=label,
                     threshold=np.nan)
    return out


def _no_strong_reason(f, label):
    if f.size == 0:
        return "the transmission has no edges"
    return (f"no transmission is strong ({label}): every force is at or below its threshold, "
            "e.g. all forces are equal")


def force_chains(result, layering=None, threshold="local", min_grains=2):
    """Force chains as paths of strong dominant transmissions (granet's own definition).

    Provenance: granet's own definition (the paper describes chains qualitatively, Section 7);
    the global threshold is Radjai et al. (1998).

    Parameters
    ----------
    result : Propagation
    layering : Layering, optional
        Adds chain lengths in layers, and defines the layers of the local
        threshold.
    threshold
        See :func:`strong_edges`; default ``"local"`` (the mean force of the
        sender's layer). ``"mean"`` is the global split of Radjai et al. (1998).
    min_grains : int
        Shortest chain reported (in grains; 2 = a single strong link).

    Returns
    -------
    DataFrame, one row per chain (longest first)
        ``chain``, ``start`` and ``end`` (first and last grain, top to
        bottom), ``grains`` (number of grains), ``links`` (= grains - 1),
        ``layers`` (number of distinct layers it crosses; NaN without a
        layering), ``length`` (sum of centre-to-centre distances; NaN
        without a packing), ``extent`` (end-to-end distance), ``angle``
        (degrees between the end-to-end vector and gravity), ``mean_force``,
        ``max_force``. ``df.attrs["grain_chain"]`` is the (N,) chain id of
        every grain (-1 outside chains), ``attrs["threshold_kind"]``
        describes the threshold, ``attrs["threshold"]`` is its value when it
        is global (NaN for the local one), and ``attrs["reason"]`` says why
        the table is empty ("" otherwise): with no strong edge the result is
        an empty table, not an error.

    Notes
    -----
    Each grain's dominant transmission is its strongest out-edge; a chain link
    is a dominant transmission that is strong, and where several links reach
    one grain the strongest continues the chain. Equal forces (every grain's
    edges are equal under the uniform rule) are decided by the smaller
    external id (``packing.ids``) of the other grain, so the chains do not
    depend on the order of the grains in the input.

    Examples
    --------
    >>> import granet as gn
    >>> T = gn.Transmission.from_arrays(4, [0, 0, 1, 2], [1, 2, 3, 3], [0.9, 0.1, 1.0, 1.0])
    >>> ch = force_chains(gn.propagate(T), threshold=0.5)   # forces 0.9, 0.1, 1.9, 1.1
    >>> ch[["start", "end", "grains"]].to_numpy().tolist()
    [[0, 3, 3]]
    >>> T2 = gn.Transmission.from_arrays(3, [0, 0], [1, 2], [0.5, 0.5])
    >>> e = force_chains(gn.propagate(T2))                  # two equal forces
    >>> len(e), e.attrs["reason"].startswith("no transmission is strong")
    (0, True)
    """
    src, dst, f, T = _forces(result)
    n = T.n_grains
    label = _threshold_label(threshold)
    thr = _edge_threshold(f, src, T, threshold, layering)
    strong = f > thr
    if not strong.any():
        return _empty_chains(n, _no_strong_reason(f, label), label)
    succ, pred, link = _chain_links(src, dst, f, strong, n, _id_rank(T))
    in_chain = (succ >= 0) | (pred >= 0)
    head = _heads(pred)
    heads = np.flatnonzero(in_chain & (pred < 0))
    gid = np.full(n, -1, np.int64)
    gid[in_chain] = np.searchsorted(heads, head[in_chain])
    nc = heads.size
    size = np.bincount(gid[in_chain], minlength=nc)
    # tail = member without successor
    tails = np.flatnonzero(in_chain & (succ < 0))
    tail = np.empty(nc, np.int64)
    tail[gid[tails]] = tails
    fsum = np.bincount(gid[src[link]], weights=f[link], minlength=nc)
    fmax = np.zeros(nc)
    np.maximum.at(fmax, gid[src[link]], f[link])
    df = {"chain": np.arange(nc), "start": heads, "end": tail, "grains": size,
          "links": size - 1}
    if layering is not None:
        lay = np.asarray(layering.layer)
        key = unique(gid[in_chain] * np.int64(max(int(lay.max(initial=-1)) + 2, 1)) + (lay[in_chain] + 1))
        df["layers"] = np.bincount(key // max(int(lay.max(initial=-1)) + 2, 1), minlength=nc).astype(float)
    else:
        df["layers"] = np.full(nc, np.nan)
    pk = T.packing
    if pk is not None:
        step = np.linalg.norm(pk.displacement(src[link], dst[link]), axis=1)
        df["length"] = np.bincount(gid[src[link]], weights=step, minlength=nc)
        # end-to-end vector as the sum of minimum-image steps (periodic-safe)
        vec = np.zeros((nc, pk.dim))
        dv = pk.displacement(src[link], dst[link])
        for a in range(pk.dim):
            vec[:, a] = np.bincount(gid[src[link]], weights=dv[:, a], minlength=nc)
        ext = np.linalg.norm(vec, axis=1)
        df["extent"] = ext
        with np.errstate(invalid="ignore", divide="ignore"):
            cosang = np.clip(vec @ np.asarray(pk.down) / ext, -1, 1)
        df["angle"] = np.degrees(np.arccos(cosang))
    else:
        df["length"] = df["extent"] = df["angle"] = np.full(nc, np.nan)
    with np.errstate(invalid="ignore", divide="ignore"):
        df["mean_force"] = fsum / np.maximum(size - 1, 1)
    df["max_force"] = fmax
    out = pd.DataFrame(df)
    keep = out.grains >= min_grains
    out = out[keep].sort_values(["grains", "chain"], ascending=[False, True])
    # renumber 0..k-1 in the reported order and map grains accordingly
    new = np.full(max(nc, 1), -1, np.int64)  # (size >= 1: no chain at all leaves every grain at -1)
    new[out.chain.to_numpy()] = np.arange(len(out))
    out = out.assign(chain=np.arange(len(out))).reset_index(drop=True)
    gchain = np.where(gid >= 0, new[np.maximum(gid, 0)], -1)
    glob = _parse_threshold(threshold)[0] != "local"
    out.attrs.update(grain_chain=gchain, threshold_kind=label,
                     threshold=float(thr[0]) if glob else np.nan,
                     reason="" if len(out) else f"no chain has at least {min_grains} grains")
    return out


def chain_length_distribution(result, layering=None, threshold="local", min_grains=2):
    """Distribution of chain lengths, in layers (or in links without a layering).

    Provenance: granet's own.

    Granet's own measure, on the chains of :func:`force_chains`.

    Returns
    -------
    DataFrame, one row per length
        ``length``, ``chains`` (count), ``fraction``, ``survival`` (fraction of
        chains at least this long). Empty (with ``attrs["reason"]``) when
        there is no chain.

    Examples
    --------
    >>> import granet as gn
    >>> T = gn.Transmission.from_arrays(4, [0, 0, 1, 2], [1, 2, 3, 3], [0.9, 0.1, 1.0, 1.0])
    >>> chain_length_distribution(gn.propagate(T), threshold=0.5).to_numpy().tolist()
    [[2.0, 1.0, 1.0, 1.0]]
    """
    ch = force_chains(result, layering, threshold, min_grains)
    lengths = ch.layers.to_numpy() if layering is not None else ch.links.to_numpy().astype(float)
    vals, cnt = np.unique(lengths, return_counts=True)
    tot = max(cnt.sum(), 1)
    surv = np.cumsum(cnt[::-1])[::-1] / tot
    out = pd.DataFrame({"length": vals.astype(float), "chains": cnt.astype(float),
                        "fraction": cnt / tot, "survival": surv})
    out.attrs["reason"] = ch.attrs["reason"]
    return out


def chain_statistics(result, layering=None, threshold="local", min_grains=2):
    r"""Summary of the force-chain network: persistence length, directions, arches.

    Provenance: granet's own.

    Granet's own summary of :func:`force_chains`. The chain persistence
    length is the mean chain length in layers (in links without a layering);
    ``persistence_length`` is also given as the decay length
    :math:`\xi = -1/\ln(1 - 1/\bar\ell)` of the geometric law with that mean
    (P(ℓ) ∝ e^{-ℓ/ξ}).

    Returns
    -------
    DataFrame, one row
        ``chains``, ``strong_fraction`` (fraction of edges that are strong),
        ``load_fraction`` (share of the total transmitted force on strong
        edges), ``chain_grain_fraction``, ``mean_length`` (layers, or links),
        ``max_length``, ``persistence_length`` (ξ), ``mean_angle`` and
        ``std_angle`` (degrees from gravity of each link, weighted by force),
        ``merges``, ``splits`` (grains where ≥ 2 strong edges arrive/leave),
        ``threshold`` (its value when global, NaN when local),
        ``threshold_kind`` and ``reason`` (why there are no chains; "" when
        there are). With no strong edge the row has ``chains`` = 0 and NaN
        lengths.

    Examples
    --------
    >>> import granet as gn
    >>> T = gn.Transmission.from_arrays(4, [0, 0, 1, 2], [1, 2, 3, 3], [0.9, 0.1, 1.0, 1.0])
    >>> s = chain_statistics(gn.propagate(T), threshold=0.5).iloc[0]
    >>> int(s.chains), float(s.mean_length), int(s.merges)
    (1, 2.0, 1)
    """
    src, dst, f, T = _forces(result)
    n = T.n_grains
    strong = f > _edge_threshold(f, src, T, threshold, layering)
    ch = force_chains(result, layering, threshold, min_grains)
    lengths = ch.layers.to_numpy() if layering is not None else ch.links.to_numpy().astype(float)
    mean = float(lengths.mean()) if lengths.size else np.nan
    xi = -1 / np.log(1 - 1 / mean) if lengths.size and mean > 1 else (0.0 if lengths.size else np.nan)
    pk = T.packing
    if pk is not None and strong.any():
        dv = pk.displacement(src[strong], dst[strong])
        cosang = np.clip(dv @ np.asarray(pk.down) / np.linalg.norm(dv, axis=1), -1, 1)
        ang = np.degrees(np.arccos(cosang))
        wts = f[strong]
        ma = float(np.average(ang, weights=wts))
        sa = float(np.sqrt(np.average((ang - ma) ** 2, weights=wts)))
    else:
        ma = sa = np.nan
    merges = int(np.sum(np.bincount(dst[strong], minlength=n) >= 2))
    splits = int(np.sum(np.bincount(src[strong], minlength=n) >= 2))
    return pd.DataFrame([{
        "chains": len(ch), "strong_fraction": float(strong.mean()) if f.size else np.nan,
        "load_fraction": float(f[strong].sum() / f.sum()) if f.sum() > 0 else np.nan,
        "chain_grain_fraction": float((ch.attrs["grain_chain"] >= 0).mean()) if n else np.nan,
        "mean_length": mean, "max_length": float(lengths.max()) if lengths.size else np.nan,
        "persistence_length": float(xi), "mean_angle": ma, "std_angle": sa,
        "merges": merges, "splits": splits, "threshold": ch.attrs["threshold"],
        "threshold_kind": ch.attrs["threshold_kind"], "reason": ch.attrs["reason"]}])


def strong_fraction_by_depth(result, layering=None, threshold="local", bins=5):
    """Fraction of strong transmissions in depth bins of the sender (a check of the threshold).

    Provenance: granet's own diagnostic.

    Granet's own diagnostic. Depth is the sender's layer (with ``layering``)
    or its topological level; the range of depths is cut into ``bins``
    equal parts. A threshold that measures depth rather than force gives a
    fraction that climbs from 0 to 1; the local threshold keeps it flat.

    Returns
    -------
    DataFrame, one row per bin
        ``bin``, ``depth_lo``, ``depth_hi`` (layer or level range, inclusive),
        ``edges``, ``strong_fraction``.

    Examples
    --------
    >>> import granet as gn
    >>> pk, T = gn.generate.qmodel(16, 20, seed=0)
    >>> res = gn.propagate(T)
    >>> glob = strong_fraction_by_depth(res, threshold="mean").strong_fraction
    >>> loc = strong_fraction_by_depth(res).strong_fraction
    >>> bool(glob.iloc[0] < 0.1 and glob.iloc[-1] > 0.4), bool(loc.max() - loc.min() < 0.15)
    (True, True)
    """
    src, _, f, T = _forces(result)
    strong = f > _edge_threshold(f, src, T, threshold, layering)
    d = _depth_groups(src, T, layering)
    ok = d >= 0
    lo, hi = (int(d[ok].min()), int(d[ok].max())) if ok.any() else (0, 0)
    edges = np.linspace(lo, hi + 1, int(bins) + 1)
    k = np.clip(np.searchsorted(edges, d, side="right") - 1, 0, int(bins) - 1)
    cnt = np.bincount(k[ok], minlength=int(bins))
    st = np.bincount(k[ok], weights=strong[ok].astype(float), minlength=int(bins))
    with np.errstate(invalid="ignore", divide="ignore"):
        frac = st / cnt
    return pd.DataFrame({"bin": np.arange(int(bins)), "depth_lo": np.ceil(edges[:-1]).astype(int),
                         "depth_hi": np.ceil(edges[1:]).astype(int) - 1, "edges": cnt,
                         "strong_fraction": frac})


def peters_chains(contacts, packing=None, angle=45.0, min_grains=3):
    r"""Force chains by the principal-stress criterion of Peters et al. (2005).

    Provenance: literature (Peters, Muthuswamy, Wibowo & Tordesillas, PRE 72, 041307 (2005)).

    Needs vector contact forces (``contacts.attrs["force"]``, the force exerted
    by ``pairs[:, 0]`` on ``pairs[:, 1]``). The grain stress is
    :math:`\sigma_i = \sum_c \mathbf{r}_c \otimes \mathbf{f}_c` over its
    contacts (branch vector r from the centre to the contact point, f the
    force on i; the volume factor is omitted). A grain is *chain-capable* when
    its most compressive principal stress exceeds the mean of those over all
    grains; two touching chain-capable grains are linked when the branch
    vector between them lies within ``angle`` of the major principal direction
    of both. Chains are the connected sets of linked grains with at least
    ``min_grains`` grains.

    Returns
    -------
    DataFrame, one row per grain
        ``grain``, ``major_stress`` (most compressive principal value, > 0 in
        compression), ``capable``, ``chain`` (-1 outside chains).
        ``df.attrs["chains"]`` is the number of chains.
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    pk = packing if packing is not None else contacts.packing
    if pk is None:
        raise InputError("peters_chains needs the packing (grain centres and radii)")
    if "force" not in contacts.attrs:
        raise InputError("peters_chains needs vector contact forces (contacts.attrs['force']); "
                         "import them with the contacts")
    F = np.asarray(contacts.attrs["force"], float)
    p = np.asarray(contacts.pairs, np.int64)
    n, d = pk.n, pk.dim
    if F.shape != (p.shape[0], d):
        raise InputError(f"contact forces must have shape ({p.shape[0]}, {d}), got {F.shape}")
    bvec = pk.displacement(p[:, 0], p[:, 1])  # centre i -> centre j
    dist = np.linalg.norm(bvec, axis=1)
    u = bvec / np.where(dist > 0, dist, 1)[:, None]
    ri, rj = pk.radii[p[:, 0]], pk.radii[p[:, 1]]
    # contact point at the radius ratio along the branch
    t = ri / (ri + rj)
    r_i = bvec * t[:, None]             # from centre i to contact
    r_j = -bvec * (1 - t)[:, None]      # from centre j to contact
    # force on j is F (by i on j); on i it is -F. Compression: -(r x f) is positive
    S = np.zeros((n, d, d))
    np.add.at(S, p[:, 0], -np.einsum("ka,kb->kab", r_i, -F))
    np.add.at(S, p[:, 1], -np.einsum("ka,kb->kab", r_j, F))
    S = 0.5 * (S + np.transpose(S, (0, 2, 1)))
    vals, vecs = np.linalg.eigh(S)
    major = vals[:, -1]
    mdir = vecs[:, :, -1]
    capable = major > major.mean()
    cth = np.cos(np.radians(angle))
    ok = (capable[p[:, 0]] & capable[p[:, 1]]
          & (np.abs(np.sum(u * mdir[p[:, 0]], axis=1)) >= cth)
          & (np.abs(np.sum(u * mdir[p[:, 1]], axis=1)) >= cth))
    e = p[ok]
    A = coo_matrix((np.ones(e.shape[0]), (e[:, 0], e[:, 1])), shape=(n, n))
    _, comp = connected_components(A, directed=False)
    size = np.bincount(comp, minlength=n)
    big = size[comp] >= min_grains
    labels = np.full(n, -1, np.int64)
    if big.any():  # components numbered 0, 1, ... in order (a bitmap, not np.unique's hash)
        kept = np.flatnonzero(np.bincount(comp[big], minlength=n))
        rank = np.full(n, -1, np.int64)
        rank[kept] = np.arange(kept.size)
        labels[big] = rank[comp[big]]
    df = pd.DataFrame({"grain": np.arange(n), "major_stress": major, "capable": capable,
                       "chain": labels})
    df.attrs["chains"] = int(labels.max() + 1) if big.any() else 0
    return df
