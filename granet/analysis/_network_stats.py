"""Network statistics of the contact, neighbour, transmission and element networks.

The measures of the granular-networks literature (Papadopoulos, Porter,
Daniels & Bassett, J. Complex Netw. 2018): contact numbers with rattlers,
force-weighted strength, clustering, triangles and squares, betweenness,
assortativity, k-core and force-network communities with the geographical
null model of Bassett et al. (Soft Matter 2015). :func:`kissing_bound` is the
geometric upper bound on the contacts of a grain (literature: the kissing
numbers 6 in 2D and 12 in 3D, Schütte & van der Waerden 1953; the angular
and spherical-cap bounds for unequal radii are elementary geometry).
"""

import numpy as np
import pandas as pd
import scipy.sparse as sp

from .._errors import InputError
from .._validate import as_float_array, rng
from .._sorting import unique

__all__ = ["edge_forces", "degree_distribution", "grain_statistics", "network_summary",
           "force_communities", "modularity", "sampled_betweenness", "kissing_bound"]


def _as_pairs(G):
    """(n, pairs (M,2) i<j, dim or None) of a GrainGraph, Transmission or Layering."""
    if hasattr(G, "element_edges"):  # Layering: the element (SSI) network
        n = int(G.n_elements)
        p = np.asarray(G.element_edges, np.int64).reshape(-1, 2)
        pk = G.transmission.packing
    elif hasattr(G, "senders"):  # Transmission, undirected view
        n = G.n_grains
        p = np.column_stack([G.senders, G.supporters]).astype(np.int64)
        pk = G.packing
    elif hasattr(G, "pairs"):
        return G.n_grains, np.asarray(G.pairs, np.int64), (G.packing.dim if G.packing is not None else None)
    else:
        raise InputError(f"expected a GrainGraph, Transmission or Layering, got {type(G).__name__}")
    lo, hi = np.minimum(p[:, 0], p[:, 1]), np.maximum(p[:, 0], p[:, 1])
    key = unique(lo * np.int64(max(n, 1)) + hi)
    p = np.column_stack([key // max(n, 1), key % max(n, 1)])
    return n, p, (pk.dim if pk is not None else None)


def edge_forces(G, result):
    r"""The transmitted weight :math:`w_j Q_{j,i}` on every pair of an undirected graph.

    Provenance: granet's own helper: the forces f = w_j Q_{j,i} of the paper's weight equation
    (Eq. 4) on graph edges.

    Parameters
    ----------
    G : GrainGraph or Transmission
        Pairs to report on (e.g. the contacts K).
    result : Propagation
        Weights on a transmission whose edges are pairs of ``G``.

    Returns
    -------
    ndarray (M,)
        Force per pair of ``G`` (aligned with ``G.pairs``, or with the sorted
        undirected edges of a Transmission); 0 where nothing is transmitted.

    Examples
    --------
    >>> import granet as gn
    >>> T = gn.Transmission.from_arrays(3, [0, 0, 1], [1, 2, 2], [0.5, 0.5, 1.0])
    >>> K = gn.Contacts(3, [[0, 1], [0, 2], [1, 2]])
    >>> edge_forces(K, gn.propagate(T)).tolist()
    [0.5, 0.5, 1.5]
    """
    n, pairs, _ = _as_pairs(G)
    T = result.transmission
    if T.n_grains != n:
        raise InputError(f"the graph has {n} nodes, the propagation {T.n_grains} grains")
    s, d = np.asarray(T.senders, np.int64), np.asarray(T.supporters, np.int64)
    kt = np.minimum(s, d) * np.int64(n) + np.maximum(s, d)
    kg = pairs[:, 0] * np.int64(n) + pairs[:, 1]
    order = np.argsort(kg)
    pos = np.searchsorted(kg[order], kt)
    pos = np.minimum(pos, max(kg.size - 1, 0))
    hit = (kg.size > 0) & (kg[order][pos] == kt) if kg.size else np.zeros(kt.size, bool)
    if not np.all(hit):
        e = int(np.flatnonzero(~hit)[0])
        raise InputError(f"transmission {s[e]} -> {d[e]} is not a pair of the graph "
                         f"({int((~hit).sum())} such edges)")
    out = np.zeros(pairs.shape[0])
    np.add.at(out, order[pos], np.asarray(result.forces, float))
    return out


def _pair_weights(G, pairs, weights):
    if weights is None:
        return None
    if hasattr(weights, "forces"):
        return edge_forces(G, weights)
    w = as_float_array(weights, "weights").ravel()
    if w.shape[0] != pairs.shape[0]:
        raise InputError(f"weights must have one value per pair ({pairs.shape[0]}), got {w.size}")
    return w


def _adjacency(n, pairs, data=None):
    i, j = pairs[:, 0], pairs[:, 1]
    v = np.ones(i.size) if data is None else np.asarray(data, float)
    return sp.csr_matrix((np.r_[v, v], (np.r_[i, j], np.r_[j, i])), shape=(n, n))


def _min_contacts(dim, min_contacts):
    if min_contacts is not None:
        return int(min_contacts)
    return (dim if dim is not None else 2) + 1


def degree_distribution(G, min_contacts=None):
    """Distribution of the degree (the contact number z for K), with rattlers marked.

    Provenance: standard network measure (Papadopoulos et al., J. Complex Netw. 6, 485 (2018));
    rattlers as usual in granular physics.

    Parameters
    ----------
    G : GrainGraph, Transmission or Layering
    min_contacts : int, optional
        Grains with fewer neighbours are rattlers; default D + 1 (the
        frictionless mechanical-stability minimum; D = 2 without a packing).

    Returns
    -------
    DataFrame, one row per degree value
        ``degree``, ``count``, ``fraction`` (of all grains), ``rattler``
        (bool: degree < min_contacts), ``fraction_no_rattlers`` (fraction
        among non-rattlers; NaN for rattler rows).

    Examples
    --------
    >>> import granet as gn
    >>> K = gn.Contacts(4, [[0, 1], [1, 2], [0, 2]])
    >>> degree_distribution(K)[["degree", "count", "rattler"]].to_numpy().tolist()
    [[0, 1, True], [2, 3, True]]
    """
    n, pairs, dim = _as_pairs(G)
    z = np.bincount(pairs.ravel(), minlength=n)
    zmin = _min_contacts(dim, min_contacts)
    vals, cnt = np.unique(z, return_counts=True)
    ratt = vals < zmin
    n_ok = cnt[~ratt].sum()
    frac_ok = np.where(ratt, np.nan, cnt / n_ok if n_ok else np.nan)
    return pd.DataFrame({"degree": vals, "count": cnt, "fraction": cnt / max(n, 1),
                         "rattler": ratt, "fraction_no_rattlers": frac_ok})


def _triangles_squares(A):
    """Per-node triangles and 4-cycles of a simple undirected graph (0/1 CSR)."""
    A2 = A @ A
    d = np.asarray(A.sum(axis=1)).ravel()
    tri = np.asarray(A2.multiply(A).sum(axis=1)).ravel() / 2
    a4 = np.asarray(A2.multiply(A2).sum(axis=1)).ravel()  # (A^4)_ii = sum_k (A^2)_ik^2
    # closed 4-walks at i: d_i^2 (i-j-i-k-i) + sum_{j~i}(d_j - 1) (i-j-k-j-i) + 2 per 4-cycle
    sq = (a4 - d**2 - A @ d + d) / 2
    return tri, np.rint(sq)


def sampled_betweenness(G, n_pivots=None, seed=None):
    """Shortest-path betweenness (unweighted, undirected), exact or pivot-sampled.

    Provenance: literature (Brandes 2001; pivot sampling, Brandes & Pich 2007).

    igraph's C implementation; with ``n_pivots`` random source grains it is
    igraph's subset betweenness from those sources, rescaled by N / n_pivots:
    an unbiased estimate of the exact value (Brandes & Pich 2007).

    Parameters
    ----------
    G : GrainGraph, Transmission or Layering
    n_pivots : int, optional
        Number of random sources; None or ≥ N: all sources (exact).
    seed : int or Generator, optional

    Returns
    -------
    ndarray (N,)
        Betweenness: the number of shortest paths between pairs of other
        grains through each grain, each unordered pair counted once (as
        networkx's ``betweenness_centrality(normalized=False)``).

    Examples
    --------
    >>> import granet as gn
    >>> sampled_betweenness(gn.Neighbours(3, [[0, 1], [1, 2]])).tolist()
    [0.0, 1.0, 0.0]
    """
    import igraph as ig

    n, pairs, _ = _as_pairs(G)
    g = ig.Graph(n=n, edges=pairs.tolist(), directed=False)
    if n_pivots is None or n_pivots >= n:
        return np.array(g.betweenness(directed=False), float)
    k = int(n_pivots)
    if k < 1:
        raise InputError(f"n_pivots must be >= 1, got {n_pivots}")
    src = rng(seed).choice(n, size=k, replace=False)
    return np.array(g.betweenness(directed=False, sources=src.tolist()), float) * (n / k)


def grain_statistics(G, weights=None, min_contacts=None, n_pivots="auto", seed=None):
    """Per-grain network statistics.

    Provenance: standard network measures (Papadopoulos et al. 2018).

    Parameters
    ----------
    G : GrainGraph, Transmission or Layering
    weights : array_like (M,) or Propagation, optional
        Force per pair (aligned with the pairs) or a propagation whose
        transmitted forces are used (:func:`edge_forces`).
    min_contacts : int, optional
        Rattler threshold (see :func:`degree_distribution`).
    n_pivots : int, "auto" or None
        Betweenness sources: None = exact; "auto" = exact up to 5000 grains,
        else 256 random pivots.
    seed : int or Generator, optional

    Returns
    -------
    DataFrame, one row per grain (node)
        ``grain``, ``degree``, ``rattler``, ``strength`` (sum of incident
        forces; NaN without weights), ``clustering`` (local, 0 for degree <
        2), ``weighted_clustering`` (Barrat; NaN without weights),
        ``triangles``, ``squares`` (4-cycles through the grain),
        ``betweenness``, ``coreness`` (k-core index).

    Examples
    --------
    >>> import granet as gn
    >>> K = gn.Contacts(4, [[0, 1], [1, 2], [2, 3], [0, 3], [0, 2]])
    >>> grain_statistics(K)[["triangles", "squares"]].to_numpy().tolist()
    [[2.0, 1.0], [1.0, 1.0], [2.0, 1.0], [1.0, 1.0]]
    """
    import igraph as ig

    n, pairs, dim = _as_pairs(G)
    w = _pair_weights(G, pairs, weights)
    g = ig.Graph(n=n, edges=pairs.tolist(), directed=False)
    A = _adjacency(n, pairs)
    z = np.bincount(pairs.ravel(), minlength=n)
    tri, sq = _triangles_squares(A)
    clus = np.nan_to_num(np.array(g.transitivity_local_undirected(mode="zero"), float))
    if w is not None:
        strength = np.bincount(pairs.ravel(), weights=np.repeat(w, 2), minlength=n)
        wcl = np.array(g.transitivity_local_undirected(mode="zero", weights=w.tolist()), float)
    else:
        strength = np.full(n, np.nan)
        wcl = np.full(n, np.nan)
    if n_pivots == "auto":
        n_pivots = None if n <= 5000 else 256
    bc = sampled_betweenness(G, n_pivots=n_pivots, seed=seed)
    return pd.DataFrame({"grain": np.arange(n), "degree": z,
                         "rattler": z < _min_contacts(dim, min_contacts), "strength": strength,
                         "clustering": clus, "weighted_clustering": wcl, "triangles": tri,
                         "squares": sq, "betweenness": bc,
                         "coreness": np.array(g.coreness(), np.int64)})


def network_summary(G, weights=None, min_contacts=None, seed=None):
    """One-row summary of a network.

    Provenance: standard network measures (Papadopoulos et al. 2018).

    Returns
    -------
    DataFrame, one row
        ``nodes``, ``edges``, ``mean_degree``, ``mean_degree_no_rattlers``,
        ``rattler_fraction``, ``transitivity`` (global clustering),
        ``mean_clustering``, ``triangles``, ``squares`` (totals),
        ``assortativity`` (degree), ``max_core``, ``components``,
        ``mean_strength`` (NaN without weights).

    Examples
    --------
    >>> import granet as gn
    >>> K = gn.Contacts(3, [[0, 1], [1, 2], [0, 2]])
    >>> network_summary(K)[["triangles", "transitivity", "max_core"]].to_numpy().tolist()
    [[1.0, 1.0, 2.0]]
    """
    import igraph as ig

    n, pairs, dim = _as_pairs(G)
    w = _pair_weights(G, pairs, weights)
    g = ig.Graph(n=n, edges=pairs.tolist(), directed=False)
    z = np.bincount(pairs.ravel(), minlength=n)
    ratt = z < _min_contacts(dim, min_contacts)
    A = _adjacency(n, pairs)
    tri, sq = _triangles_squares(A)
    with np.errstate(invalid="ignore"):
        assort = g.assortativity_degree(directed=False) if pairs.shape[0] else np.nan
    return pd.DataFrame([{
        "nodes": n, "edges": pairs.shape[0], "mean_degree": z.mean() if n else np.nan,
        "mean_degree_no_rattlers": z[~ratt].mean() if (~ratt).any() else np.nan,
        "rattler_fraction": ratt.mean() if n else np.nan,
        "transitivity": g.transitivity_undirected(), "mean_clustering":
            float(np.mean(np.nan_to_num(g.transitivity_local_undirected(mode="zero")))) if n
            else np.nan,
        "triangles": tri.sum() / 3, "squares": sq.sum() / 4,
        "assortativity": float(assort) if assort is not None else np.nan,
        "max_core": max(g.coreness()) if n else 0,
        "components": len(g.connected_components()),
        "mean_strength": (2 * w.sum() / n) if w is not None and n else np.nan}])


def modularity(G, weights, community, gamma=1.0, null="geographical"):
    r"""Modularity of a partition of a force-weighted network.

    Provenance: literature (Newman 2006; geographical null model of Bassett et al. 2015).

    .. math:: Q = \frac{1}{2m}\sum_{ij}(W_{ij} - \gamma P_{ij})\,\delta(c_i, c_j),
              \quad 2m = \sum_{ij} W_{ij},

    with :math:`P_{ij} = \rho A_{ij}`, ρ the mean force over the edges
    (``null="geographical"``, Bassett et al. 2015), or :math:`P_{ij} = s_i
    s_j / 2m` with strengths s (``null="newman"``).

    Examples
    --------
    >>> import granet as gn
    >>> K = gn.Contacts(4, [[0, 1], [1, 2], [2, 3]])
    >>> round(float(modularity(K, [2.0, 1.0, 2.0], [0, 0, 1, 1])), 12)  # (2-5/3 + 2-5/3)/5
    0.133333333333
    """
    n, pairs, _ = _as_pairs(G)
    w = _pair_weights(G, pairs, weights)
    if w is None:
        raise InputError("modularity needs weights")
    c = np.asarray(community).ravel()
    if c.shape != (n,):
        raise InputError(f"community must have one label per node ({n}), got {c.size}")
    tot = w.sum()
    if tot <= 0:
        raise InputError("modularity needs a positive total force")
    same = c[pairs[:, 0]] == c[pairs[:, 1]]
    if null == "geographical":
        rho = w.mean()
        return float((w[same] - gamma * rho).sum() / tot)
    if null == "newman":
        s = np.bincount(pairs.ravel(), weights=np.repeat(w, 2), minlength=n)
        _, inv = np.unique(c, return_inverse=True)
        sc = np.bincount(inv, weights=s)
        return float(w[same].sum() / tot - gamma * np.sum(sc**2) / (2 * tot) ** 2)
    raise InputError(f"null must be 'geographical' or 'newman', got {null!r}")


def force_communities(G, weights, gamma=1.0, null="geographical", seed=None, n_iterations=-1):
    """Communities of a force-weighted network by modularity maximisation (Leiden).

    Provenance: literature (Bassett et al., Soft Matter 11, 2731 (2015); Leiden algorithm, Traag
    et al. 2019).

    With the geographical null model the modularity matrix :math:`B = W -
    \\gamma\\rho A` lives on the edges only, so maximising Q is maximising the
    sum of B over intra-community edges: igraph's Leiden with the CPM
    objective, signed edge weights B and resolution 0 does exactly that. The
    Newman–Girvan null model uses Leiden's modularity objective.

    Parameters
    ----------
    G : GrainGraph, Transmission or Layering
    weights : array_like (M,) or Propagation
        Force per pair, aligned with ``G.pairs`` (sorted, i < j), or a
        propagation (:func:`edge_forces`).
    gamma : float
        Resolution γ.
    null : {"geographical", "newman"}
    seed : int, optional
        Seeds igraph's random generator (restored afterwards).
    n_iterations : int
        Leiden iterations (-1: until stable).

    Returns
    -------
    DataFrame, one row per node
        ``grain``, ``community`` (labels 0…k-1, largest first). ``df.attrs``
        holds ``modularity`` (Q, :func:`modularity`), ``n_communities``,
        ``gamma`` and ``null``.

    Examples
    --------
    >>> import granet as gn
    >>> K = gn.Contacts(6, [[0, 1], [0, 2], [1, 2], [2, 3], [3, 4], [3, 5], [4, 5]])
    >>> df = force_communities(K, [5, 5, 5, 0.1, 5, 5, 5], seed=1)  # aligned with K.pairs
    >>> df.community.tolist()
    [0, 0, 0, 1, 1, 1]
    """
    import random

    import igraph as ig

    n, pairs, _ = _as_pairs(G)
    w = _pair_weights(G, pairs, weights)
    if w is None:
        raise InputError("force_communities needs weights")
    if np.any(w < 0):
        raise InputError("forces must be non-negative")
    g = ig.Graph(n=n, edges=pairs.tolist(), directed=False)
    state = random.getstate()
    try:
        if seed is not None:
            ig.set_random_number_generator(random)
            random.seed(seed)
        if null == "geographical":
            b = w - gamma * w.mean()
            part = g.community_leiden(objective_function="CPM", weights=b.tolist(),
                                      resolution=0.0, n_iterations=n_iterations)
        elif null == "newman":
            part = g.community_leiden(objective_function="modularity", weights=w.tolist(),
                                      resolution=gamma, n_iterations=n_iterations)
        else:
            raise InputError(f"null must be 'geographical' or 'newman', got {null!r}")
    finally:
        random.setstate(state)
    memb = np.asarray(part.membership)
    _, inv, cnt = np.unique(memb, return_inverse=True, return_counts=True)
    rank = np.empty(cnt.size, np.int64)
    rank[np.lexsort((np.arange(cnt.size), -cnt))] = np.arange(cnt.size)
    lab = rank[inv]
    df = pd.DataFrame({"grain": np.arange(n), "community": lab})
    df.attrs.update(modularity=modularity(G, w, lab, gamma, null), n_communities=int(cnt.size),
                    gamma=gamma, null=null)
    return df


def kissing_bound(pk, r_min=None):
    r"""Largest number of non-overlapping grains that can touch each grain.

    Provenance: literature (kissing numbers: 6 in 2D, 12 in 3D, Schütte & van der Waerden 1953)
    and elementary geometry for unequal radii.

    With every neighbour at least as large as ``r_min`` (default the
    smallest radius of the packing), a neighbour of grain i subtends at
    least the half-angle :math:`\theta_i = \arcsin\bigl(r_{min}/(r_i + r_{min})\bigr)`
    seen from i's centre, so

    - 2D: at most :math:`\lfloor \pi / \theta_i \rfloor` contacts (exact
      kissing number: 6 for equal disks);
    - 3D: for equal spheres (:math:`r_i = r_{min}`) the kissing number 12
      (Schütte & van der Waerden 1953); otherwise the spherical-cap bound
      :math:`\lfloor 2 / (1 - \cos\theta_i) \rfloor` (non-overlapping caps
      of half-angle θ on the unit sphere; 14 for equal spheres, so the
      polydisperse bound is not tight).

    Parameters
    ----------
    pk : Packing
    r_min : float, optional
        Smallest neighbour radius; default ``pk.radii.min()``.

    Returns
    -------
    ndarray of int, shape (N,)

    Examples
    --------
    >>> import granet as gn
    >>> pk = gn.Packing([[0.0, 0.0], [5.0, 0.0]], [1.0, 1.0])
    >>> kissing_bound(pk).tolist()
    [6, 6]
    >>> kissing_bound(gn.Packing([[0.0, 0, 0], [5.0, 0, 0]], [1.0, 2.0])).tolist()
    [12, 34]
    """
    r = np.asarray(pk.radii, float)
    rm = float(r.min()) if r_min is None else float(r_min)
    if not rm > 0:
        raise InputError(f"r_min must be > 0, got {rm}")
    theta = np.arcsin(rm / (r + rm))
    if pk.dim == 2:
        # floor with a small slack so that exactly 6 equal disks give 6
        return np.floor(np.pi / theta + 1e-9).astype(np.int64)
    cap = np.floor(2 / (1 - np.cos(theta)) + 1e-9).astype(np.int64)
    return np.where(np.isclose(r, rm, rtol=1e-12, atol=0), 12, cap)
