"""Grains of one frame matched to the previous frame's: by id, or by nearest position.

Position matching (granet's own procedure, for re-detected image particles whose ids are not
stable): every pair (previous grain p, current grain a) closer than ``max_shift`` is a
candidate, and the matching is the one-to-one assignment of candidates that minimises
:math:`\\sum_{matched} |x_a - x_p|^2 + c\\,(\\text{unmatched grains})` with
:math:`c = \\text{max\\_shift}^2`, so that every grain with a candidate is matched when a
one-to-one choice allows it and, among those, the total squared displacement is least. It is
solved exactly as a minimum-weight perfect matching of the candidate graph augmented with one
"unmatched" node per grain (:func:`scipy.sparse.csgraph.min_weight_full_bipartite_matching`),
without the dense N × N cost matrix of :func:`scipy.optimize.linear_sum_assignment`.
"""

import numpy as np

__all__ = []


def displacement(x_prev, x_cur, box):
    """x_cur - x_prev, minimum image along the periodic horizontal axes of ``box``."""
    d = np.asarray(x_cur, float) - np.asarray(x_prev, float)
    if box is not None:
        box = np.asarray(box, float)
        per = np.flatnonzero(np.isfinite(box))
        if per.size:
            d[:, per] -= box[per] * np.round(d[:, per] / box[per])
    return d


def by_position(x_prev, x_cur, max_shift):
    """Indices ``(p, a)`` of matched previous grains p and current grains a (see the module)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import min_weight_full_bipartite_matching
    from scipy.spatial import cKDTree

    n_p, n_c = len(x_prev), len(x_cur)
    if n_p == 0 or n_c == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    cand = cKDTree(x_prev).sparse_distance_matrix(cKDTree(x_cur), max_shift, output_type="ndarray")
    p, a, dist = (np.asarray(cand["i"], np.int64), np.asarray(cand["j"], np.int64),
                  np.asarray(cand["v"], float))
    if p.size == 0:
        return p, a
    s = float(max_shift) ** 2
    # rows: current grains, then one "unmatched" node per previous grain;
    # columns: previous grains, then one "unmatched" node per current grain.
    # Every edge carries the offset s (> 0: no explicit zeros; every perfect matching has
    # n_p + n_c edges, so a constant offset does not change which one is least).
    rows = np.concatenate([a, np.arange(n_c), n_c + np.arange(n_p), n_c + p])
    cols = np.concatenate([p, n_p + np.arange(n_c), np.arange(n_p), n_p + a])
    w = np.concatenate([dist ** 2 + s, np.full(n_c, 2 * s), np.full(n_p, 2 * s), np.full(p.size, s)])
    G = coo_matrix((w, (rows, cols)), shape=(n_c + n_p, n_c + n_p)).tocsr()
    r, c = min_weight_full_bipartite_matching(G)
    real = (r < n_c) & (c < n_p)
    return c[real].astype(np.int64), r[real].astype(np.int64)
