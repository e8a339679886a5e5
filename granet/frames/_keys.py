"""Grain ids as dense integer codes and contacts as int64 keys: the set arithmetic of tracking.

A frame's grains are named by their external ids (``packing.ids``, any hashable type, in any
row order). :class:`Codes` gives each id seen so far a dense code (0, 1, 2, … in order of first
appearance, the new ids of one frame in sorted order, so the codes do not depend on the rows'
order) that never changes; an unordered pair of codes ``a != b`` is the key
``min(a, b) * 2**32 + max(a, b)``, so that a frame's contacts are a sorted int64 array and
made/kept/broken are :func:`numpy.searchsorted` look-ups.
"""

import numpy as np
import pandas as pd

from .._errors import InputError

#: codes are below this (the high half of a key holds the smaller code)
SHIFT = np.int64(2 ** 32)


class Codes:
    """The id → dense code map of a sequence; grows as new ids appear."""

    def __init__(self):
        self._index = pd.Index([])
        self._chunks = []

    def __len__(self):
        return len(self._index)

    def codes(self, ids):
        """Codes of ``ids`` (N,) (unique), adding the new ones (in sorted order)."""
        ids = np.asarray(ids)
        code = self._index.get_indexer(ids) if len(self._index) else np.full(ids.size, -1, np.intp)
        new = code < 0
        if new.any():
            start = len(self._index)
            code = code.astype(np.int64)
            where = np.flatnonzero(new)
            try:   # new ids in their sorted order: codes do not depend on the row order
                where = where[np.argsort(ids[where], kind="stable")]
            except TypeError:
                pass
            code[where] = start + np.arange(where.size)
            self._chunks.append(ids[where])
            self._index = pd.Index(np.concatenate(self._chunks))
            if len(self._index) >= SHIFT:
                raise InputError(f"more than {int(SHIFT)} distinct grain ids in the sequence")
        return code.astype(np.int64)

    def ids(self, code):
        """External ids of ``code``."""
        return self._index.to_numpy()[np.asarray(code, np.int64)]


def pair_keys(a, b):
    """int64 keys of the unordered code pairs (a[k], b[k])."""
    a = np.asarray(a, np.int64)
    b = np.asarray(b, np.int64)
    return np.minimum(a, b) * SHIFT + np.maximum(a, b)


def split_keys(key):
    """The two codes (smaller first) of ``key``."""
    key = np.asarray(key, np.int64)
    return key // SHIFT, key % SHIFT


def compare(prev, cur):
    """Where the sorted unique keys ``cur`` are in the sorted unique ``prev``.

    Returns ``(pos, hit)``: ``hit[k]`` says ``cur[k]`` is in ``prev``, at ``prev[pos[k]]``.
    """
    if prev.size == 0:
        return np.zeros(cur.size, np.int64), np.zeros(cur.size, bool)
    pos = np.searchsorted(prev, cur)
    inside = np.minimum(pos, prev.size - 1)
    return inside, (pos < prev.size) & (prev[inside] == cur)


class Grow:
    """A 1-D numpy array that grows at the end (amortised doubling)."""

    def __init__(self, dtype):
        self._a = np.zeros(64, dtype)
        self.n = 0

    def extend(self, values):
        values = np.asarray(values, self._a.dtype)
        need = self.n + values.size
        if need > self._a.size:
            grown = np.zeros(max(need, 2 * self._a.size), self._a.dtype)
            grown[:self.n] = self._a[:self.n]
            self._a = grown
        self._a[self.n:need] = values
        self.n = need

    def __setitem__(self, k, v):
        self.view()[k] = v

    def view(self):
        return self._a[:self.n]
