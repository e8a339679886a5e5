"""Force chains of consecutive frames matched by the overlap of their grains.

granet's own rule: a chain of frame t continues a chain of frame t-1 when the Jaccard index of
their grain sets (grains named by id), :math:`|A\\cap B| / |A\\cup B|`, is at least the
threshold (default :data:`OVERLAP` = 0.5). The chains of one frame are disjoint, so above 0.5
a chain has at most one partner; at exactly 0.5 two halves may tie, and the pairs are taken
greedily by decreasing overlap (ties by the older chain, then by the new chain's number), each
chain used at most once. An unmatched new chain is born; an unmatched old chain dies.
"""

import numpy as np

__all__ = []

#: default Jaccard threshold of chain matching
OVERLAP = 0.5


def match_chains(prev_grain, prev_chain, cur_grain, cur_chain, n_prev, n_cur, overlap=OVERLAP):
    """Pairs ``(old, new)`` of matched chains.

    ``prev_grain``/``prev_chain``: grain codes in chains of the previous frame and their chain
    numbers 0..n_prev-1 (the same for the current frame).
    """
    if n_prev == 0 or n_cur == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    _, ip, ic = np.intersect1d(prev_grain, cur_grain, assume_unique=True, return_indices=True)
    size_p = np.bincount(prev_chain, minlength=n_prev)
    size_c = np.bincount(cur_chain, minlength=n_cur)
    pair = prev_chain[ip].astype(np.int64) * n_cur + cur_chain[ic]
    key, inter = np.unique(pair, return_counts=True)
    old, new = key // n_cur, key % n_cur
    jac = inter / (size_p[old] + size_c[new] - inter)
    ok = jac >= overlap
    old, new, jac = old[ok], new[ok], jac[ok]
    order = np.lexsort((new, old, -jac))
    used_o, used_n, out_o, out_n = set(), set(), [], []
    for o, n in zip(old[order].tolist(), new[order].tolist()):   # a few chains, not contacts
        if o not in used_o and n not in used_n:
            used_o.add(o)
            used_n.add(n)
            out_o.append(o)
            out_n.append(n)
    return np.array(out_o, np.int64), np.array(out_n, np.int64)
