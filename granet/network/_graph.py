"""Undirected grain graphs: the contact matrix K and the neighbour matrix C."""

import numpy as np
import scipy.sparse as sp

from .. import _jit as nb
from .._errors import InputError
from .._sorting import pair_first
from .._validate import as_index_array, readonly

__all__ = ["GrainGraph", "Contacts", "Neighbours"]


def _canonical_pairs(pairs, n, name):
    """Sorted unique (i < j) pairs, with the permutation applied to attributes."""
    p = as_index_array(pairs, name, n=n)
    if p.size == 0:
        p = p.reshape(0, 2)
    if p.ndim != 2 or p.shape[1] != 2:
        raise InputError(f"{name} must have shape (M, 2), got {p.shape}")
    self_loop = p[:, 0] == p[:, 1]
    if self_loop.any():
        k = int(np.flatnonzero(self_loop)[0])
        raise InputError(f"{name} row {k} joins grain {p[k, 0]} to itself")
    lo = np.minimum(p[:, 0], p[:, 1])
    hi = np.maximum(p[:, 0], p[:, 1])
    key = lo * np.int64(n) + hi
    if key.size == 0 or (np.all(p[:, 0] < p[:, 1]) and np.all(key[1:] > key[:-1])):
        first = np.arange(key.size)  # already canonical: no sort needed
    else:
        first = pair_first(lo, hi, n)
    return np.column_stack([lo[first], hi[first]]), first, p[first, 0] != lo[first]


class GrainGraph:
    """An undirected graph on the N grains of a packing (base of K and C).

    Parameters
    ----------
    n_grains : int
        Number of grains N.
    pairs : array_like, shape (M, 2)
        Grain index pairs; stored sorted with ``i < j`` and without repeats.
    attrs : dict of str to array_like, optional
        Per-pair attributes (length M, in the order of ``pairs`` as given).
        Vector attributes whose name is in ``oriented`` flip sign when a pair
        is stored reversed.
    packing : Packing, optional
        The packing the graph belongs to (kept for geometry-aware analyses).
    oriented : tuple of str
        Names of attributes that are vectors from the first to the second
        grain of a pair (e.g. forces, normals).

    Attributes
    ----------
    pairs : ndarray, shape (M, 2)
        Sorted unique pairs with ``i < j``.
    attrs : dict
        Per-pair attribute arrays aligned with ``pairs``.
    """

    def __init__(self, n_grains, pairs, attrs=None, packing=None, oriented=()):
        n = int(n_grains)
        if n < 0:
            raise InputError(f"n_grains must be >= 0, got {n_grains}")
        cls = type(self).__name__
        p, keep, flipped = _canonical_pairs(pairs, n, f"{cls} pairs")
        self._n = n
        self._pairs = readonly(p)
        m_in = np.asarray(pairs).reshape(-1, 2).shape[0]
        out = {}
        for key, val in (attrs or {}).items():
            a = np.asarray(val)
            if a.ndim == 0 or a.shape[0] != m_in:
                raise InputError(f"{cls} attribute {key!r} has shape {a.shape} for {m_in} pairs")
            a = a[keep].copy()
            if key in oriented and a.dtype.kind == "f":
                a[flipped] *= -1
            out[key] = readonly(a)
        self._attrs = out
        self._packing = packing
        self._matrix = None

    @property
    def n_grains(self):
        """Number of grains N."""
        return self._n

    @property
    def pairs(self):
        """(M, 2) int array of pairs with ``i < j``."""
        if self._pairs is None:  # a graph given by its matrix (from_csr): made when asked for
            m = self._matrix
            rows = np.repeat(np.arange(self._n, dtype=m.indices.dtype), np.diff(m.indptr))
            up = rows < m.indices
            self._pairs = readonly(np.column_stack([rows[up], m.indices[up]]).astype(np.int64))
        return self._pairs

    @property
    def attrs(self):
        """Dict of per-pair attribute arrays aligned with :attr:`pairs`."""
        return self._attrs

    @property
    def packing(self):
        """The packing this graph was built on, or None."""
        return self._packing

    @property
    def n_pairs(self):
        """Number of undirected pairs M."""
        if self._pairs is None:
            return int(self._matrix.nnz) // 2
        return self._pairs.shape[0]

    @property
    def matrix(self):
        """Symmetric (N, N) CSR adjacency matrix (ones)."""
        if self._matrix is None:
            i, j = self._pairs[:, 0], self._pairs[:, 1]
            m = sp.coo_matrix(
                (np.ones(2 * i.size, dtype=np.int8), (np.r_[i, j], np.r_[j, i])),
                shape=(self._n, self._n),
            ).tocsr()
            m.sort_indices()
            self._matrix = m
        return self._matrix

    @property
    def degree(self):
        """(N,) number of pairs at each grain (contact number z_i for K)."""
        if self._pairs is None:
            return np.diff(np.asarray(self._matrix.indptr)).astype(np.int64)
        return np.bincount(self._pairs.ravel(), minlength=self._n)

    def __len__(self):
        return self.n_pairs

    def __repr__(self):
        return f"<{type(self).__name__} N={self._n} pairs={self.n_pairs}>"

    def contains(self, other):
        """True if every pair of ``other`` is a pair of this graph."""
        return missing_pairs(self, other).shape[0] == 0

    def union(self, other):
        """The graph with the pairs of both (attributes are dropped)."""
        if other.n_grains != self._n:
            raise InputError(f"cannot join graphs on {self._n} and {other.n_grains} grains")
        return type(self)(self._n, np.vstack([self.pairs, other.pairs]), packing=self._packing)

    # -- interop ------------------------------------------------------------
    def to_networkx(self):
        """A ``networkx.Graph`` with node attributes from the packing and pair attributes.

        Vector attributes are stored as tuples.
        """
        import networkx as nx

        g = nx.Graph()
        g.add_nodes_from(range(self._n))
        _node_attrs_nx(g, self._packing)
        cols = {k: _py(v) for k, v in self._attrs.items()}
        g.add_edges_from(
            (int(i), int(j), {k: c[e] for k, c in cols.items()})
            for e, (i, j) in enumerate(self.pairs)
        )
        return g

    def to_igraph(self):
        """An undirected ``igraph.Graph`` with the pair attributes as edge attributes."""
        import igraph as ig

        g = ig.Graph(n=self._n, edges=self.pairs.tolist(), directed=False)
        for k, v in self._attrs.items():
            g.es[k] = _py(v)
        _node_attrs_ig(g, self._packing)
        return g

    @classmethod
    def from_csr(cls, matrix, packing=None):
        """The graph of a symmetric sparse adjacency pattern, kept as it is (no pairs array).

        For graphs too large to hold as pairs (10⁸ grains): ``matrix`` (any scipy
        sparse matrix in CSR form, int32 or int64 indices, any data) becomes
        :attr:`matrix` without a copy; :attr:`pairs` is made from it when first
        asked for. Each row's columns must be sorted and distinct, with no diagonal
        entry, and the pattern symmetric (checked, in one compiled pass that holds
        no copy). No pair attributes.

        Examples
        --------
        >>> import numpy as np, scipy.sparse as sp, granet as gn
        >>> m = sp.csr_matrix((np.ones(4, np.int8), [1, 0, 2, 1], [0, 1, 3, 4]), shape=(3, 3))
        >>> C = gn.Neighbours.from_csr(m)
        >>> C.n_pairs, C.pairs.tolist()
        (2, [[0, 1], [1, 2]])
        """
        if not sp.issparse(matrix) or matrix.format != "csr":
            raise InputError("from_csr needs a scipy sparse matrix in CSR format")
        n = matrix.shape[0]
        if matrix.shape != (n, n):
            raise InputError(f"the adjacency matrix must be square, got shape {matrix.shape}")
        if packing is not None and packing.n != n:
            raise InputError(f"the adjacency matrix is on {n} grains, the packing has {packing.n}")
        bad = _csr_pattern_fault(np.asarray(matrix.indptr), np.asarray(matrix.indices))
        if bad >= 0:
            raise InputError(f"row {bad} of the adjacency matrix is unsorted, repeats a column, holds "
                             "its diagonal or has an entry whose mirror entry is missing")
        g = object.__new__(cls)
        g._n, g._pairs, g._attrs, g._packing = n, None, {}, packing
        g._matrix = matrix
        if cls is Contacts:
            g.wall_forces = None
        return g

    @classmethod
    def from_networkx(cls, graph, packing=None):
        """Build from a ``networkx.Graph`` whose nodes are ``0 … N-1``.

        Edge attributes that every edge has become pair attributes.
        """
        n = graph.number_of_nodes()
        if set(graph.nodes) != set(range(n)):
            raise InputError("graph nodes must be the integers 0 … N-1 (relabel first)")
        edges = list(graph.edges(data=True))
        pairs = np.array([(u, v) for u, v, _ in edges], dtype=np.int64).reshape(-1, 2)
        keys = set.intersection(*(set(d) for _, _, d in edges)) if edges else set()
        attrs = {k: np.array([d[k] for _, _, d in edges]) for k in sorted(keys)}
        return cls(n, pairs, attrs=attrs, packing=packing)

    @classmethod
    def from_igraph(cls, graph, packing=None):
        """Build from an undirected ``igraph.Graph`` (edge attributes kept)."""
        pairs = np.array(graph.get_edgelist(), dtype=np.int64).reshape(-1, 2)
        attrs = {k: np.array(graph.es[k]) for k in graph.es.attributes()}
        return cls(graph.vcount(), pairs, attrs=attrs, packing=packing)


class Contacts(GrainGraph):
    """The contact ("kissing") matrix K: grains that touch.

    See :func:`granet.contacts` to build it from geometry. ``attrs`` may hold
    ``"gap"`` (surface separation, negative for overlap), ``"force"``
    (vector force exerted by ``pairs[:, 0]`` on ``pairs[:, 1]``) and
    ``"normal"`` (unit vector from ``pairs[:, 0]`` to ``pairs[:, 1]``).

    ``wall_forces`` (optional, shape (N, D)): the total force that walls
    (floor, side walls, any fixed body) exert on each grain, as measured;
    :func:`granet.io.from_tables` fills it from wall-contact rows with
    forces. ``gn.transmission(..., orientation="force")`` sends the weight a
    grain pushes into the walls to the floor.
    """

    def __init__(self, n_grains, pairs, attrs=None, packing=None,
                 oriented=("force", "normal", "branch"), wall_forces=None):
        super().__init__(n_grains, pairs, attrs=attrs, packing=packing, oriented=oriented)
        if wall_forces is not None:
            from .._validate import as_float_array

            wf = as_float_array(wall_forces, "wall_forces", shape=(self.n_grains, None))
            if packing is not None and wf.shape[1] != packing.dim:
                raise InputError(f"wall_forces must have shape ({self.n_grains}, {packing.dim}), got {wf.shape}")
            wall_forces = readonly(wf)
        self.wall_forces = wall_forces


class Neighbours(GrainGraph):
    """The neighbour matrix C (navigation map): first neighbours of each grain.

    See :func:`granet.navigation_map`. It always contains the contacts K.
    """


@nb.njit(cache=True)
def _csr_pattern_fault(indptr, indices):
    """The first row of a CSR pattern that is unsorted, repeats a column, holds its diagonal
    or has an entry (i, j) without (j, i) (binary search in row j); -1 if none."""
    n = indptr.size - 1
    for i in range(n):
        for e in range(indptr[i], indptr[i + 1]):
            j = indices[e]
            if j == i or j < 0 or j >= n or (e > indptr[i] and indices[e - 1] >= j):
                return i
            lo, hi = indptr[j], indptr[j + 1]
            while lo < hi:
                mid = (lo + hi) // 2
                if indices[mid] < i:
                    lo = mid + 1
                else:
                    hi = mid
            if lo == indptr[j + 1] or indices[lo] != i:
                return i
    return -1


def missing_pairs(big, small):
    """Pairs of ``small`` that are not pairs of ``big`` (as an (k, 2) array)."""
    n = max(big.n_grains, small.n_grains, 1)
    kb = big.pairs[:, 0] * np.int64(n) + big.pairs[:, 1]  # canonical pairs: sorted keys
    ks = small.pairs[:, 0] * np.int64(n) + small.pairs[:, 1]
    if kb.size == 0:
        return small.pairs
    pos = np.minimum(np.searchsorted(kb, ks), kb.size - 1)
    return small.pairs[kb[pos] != ks]


def _py(a):
    a = np.asarray(a)
    if a.ndim == 1:
        return a.tolist()
    return [tuple(row) for row in a.tolist()]


def _node_table(pk):
    if pk is None:
        return {}
    return {
        "id": _py(pk.ids),
        "radius": _py(pk.radii),
        "w0": _py(pk.weights),
        "on_floor": _py(pk.on_floor),
        **{f"x{a}": _py(pk.centres[:, a]) for a in range(pk.dim)},
    }


def _node_attrs_nx(g, pk):
    for key, col in _node_table(pk).items():
        for i, v in enumerate(col):
            g.nodes[i][key] = v


def _node_attrs_ig(g, pk):
    for key, col in _node_table(pk).items():
        g.vs[key] = col
