"""The transmission matrix Q: who passes which fraction of its weight to whom."""

from functools import partial

from .. import _jit as nb
import numpy as np
import pandas as pd
import scipy.sparse as sp

from .._errors import CycleError, InputError, SupportError
from .._sorting import group_by_key
from .._validate import (as_bool_array, as_float_array, as_index_array, grain_name, number, per_grain,
                         readonly)
from .._jit import empty
from ._csr import edge_arrays, ids_local, kahn_rows, receive_rows, sender_csr, valid_edges
from ._order import condensation, find_cycle, kahn_levels

__all__ = ["Transmission", "TransmissionReport"]

ROW_TOL = 1e-9
#: Unit roundoff of float32 (fractions stored in float32 are within a relative 2**-24 of
#: the float64 ones).
FLOAT32_U = 2.0**-24


def row_tolerance(dtype):
    """How far a row of Q plus its floor share may differ from 1: ``ROW_TOL``, plus, for
    fractions stored in float32, ``FLOAT32_U`` (each fraction rounded by a relative
    2**-24 at most, so a row summing to 1 sums to within 2**-24 of it: Σ q u ≤ u)."""
    return ROW_TOL + (FLOAT32_U if np.dtype(dtype) == np.float32 else 0.0)


_NO_Q = np.zeros(0)  # fractions of a non-linear rule: none until propagated


@nb.njit(cache=True)
def _sort_edges(n, src, dst):
    """Counting sort by sender, insertion sort by supporter within each row.

    Returns (permutation, indptr, index of a repeated edge or -1); O(N + E)
    for bounded out-degree.
    """
    perm, ptr = group_by_key(n, src)
    dup = -1
    for j in range(n):
        for a in range(ptr[j] + 1, ptr[j + 1]):
            e = perm[a]
            key = dst[e]
            b = a - 1
            while b >= ptr[j] and dst[perm[b]] > key:
                perm[b + 1] = perm[b]
                b -= 1
            perm[b + 1] = e
            if b >= ptr[j] and dst[perm[b]] == key:
                dup = e
    return perm, ptr, dup


@nb.njit(cache=True)
def _rows_off_one(indptr, q, share, tol):
    """Grains with supports or a floor share whose row sum plus floor share differs
    from 1 by more than ``tol``, and the row sums (with the share)."""
    bad = []
    sums = []
    for j in range(indptr.size - 1):
        a, b = indptr[j], indptr[j + 1]
        if b > a or (share[j] > 0 and share[j] < 1):
            t = share[j]
            for e in range(a, b):
                t += q[e]
            if abs(t - 1.0) > tol:
                bad.append(j)
                sums.append(t)
    return np.array(bad, dtype=np.int64), np.array(sums, dtype=np.float64)


def _canonical_order(n, src, dst, packing=None):
    """Permutation sorting edges by (sender, supporter) and the CSR row pointer.

    Raises InputError on a repeated edge (naming its grains' ids with a packing).
    """
    perm, ptr, dup = _sort_edges(n, np.asarray(src, np.int64), np.asarray(dst, np.int64))
    if dup >= 0:
        raise InputError(f"edge {grain_name(packing, src[dup])} -> {grain_name(packing, dst[dup])} "
                         "is given more than once")
    return perm, ptr


def _id_of(packing, k):
    """The external id of grain ``k`` as a Python value (for CycleError.cycle)."""
    return _py(np.asarray(packing.ids)[k]) if packing is not None else int(k)


def _py(v):
    return v.item() if hasattr(v, "item") else v


def _ranges(sizes):
    """Concatenated ``arange(s)`` for each s in ``sizes``."""
    sizes = np.asarray(sizes, np.int64)
    if sizes.size == 0:
        return np.zeros(0, np.int64)
    off = np.repeat(np.cumsum(sizes) - sizes, sizes)
    return np.arange(int(sizes.sum()), dtype=np.int64) - off


def _ids_of(packing, grains):
    """The external ids of ``grains`` (the grain numbers without a packing)."""
    return np.asarray(packing.ids)[grains] if packing is not None else grains


def _undersupported_table(floor, indptr, packing):
    """``TransmissionReport.undersupported``: grains off the floor with fewer than D supports
    (1 without a packing)."""
    supports = np.diff(indptr)
    dim = packing.dim if packing is not None else None
    need = dim if dim is not None else 1
    g = np.flatnonzero(~floor & (supports < need))
    if packing is not None:
        h = -(np.asarray(packing.centres)[g] @ np.asarray(packing.down))
    else:
        h = np.full(g.size, np.nan)
    return pd.DataFrame({"grain": g, "id": _ids_of(packing, g), "supports": supports[g], "height": h})


def _bad_rows_table(indptr, q, share, packing):
    """``TransmissionReport.bad_rows``: rows whose sum with the floor share is not 1
    (``share`` may be the floor flags: a share of 1 on the floor)."""
    share = np.asarray(share, np.float64)
    g, rs = _rows_off_one(indptr, q, share, row_tolerance(q.dtype))
    return pd.DataFrame({"grain": g, "id": _ids_of(packing, g), "row_sum": rs})


class TransmissionReport:
    """What validation found in a transmission; never hidden, never fatal by default.

    Attributes
    ----------
    undersupported : DataFrame
        Grains not on the floor with fewer than D supports. Columns: ``grain``
        (index), ``id`` (external id), ``supports`` (:math:`s_j`), ``height``.
        Grains with 0 supports are sinks: their weight is reported as
        unsupported by :func:`granet.propagate`.
    bad_rows : DataFrame
        Supported grains whose row of Q does not sum to 1 (within 1e-9).
        Columns: ``grain``, ``id``, ``row_sum``.
    balance_failures : DataFrame
        ``rule="balance"`` only: grains for which no non-negative central
        forces balance the weight; columns ``grain``, ``id``, ``supports``,
        ``residual`` (norm of the unbalanced part, per unit weight). Their
        fractions come from the non-negative least-squares forces, normalised.
    negative_forces : DataFrame
        ``rule="measured"`` only: supports through which the measured force
        pulls the sender down (:math:`f^{down}_{j,i} < 0`); these carry 0.
        Columns ``sender``, ``supporter``, ``f_down``.
    cycles : DataFrame
        Transmissions built with ``cycles="condense"`` (force orientation):
        the grains of every strongly connected set of two or more grains,
        columns ``set`` (numbered in topological order of the condensation),
        ``grain``, ``id``. Each set is solved as one block.
    """

    _empty = {
        "undersupported": ["grain", "id", "supports", "height"],
        "bad_rows": ["grain", "id", "row_sum"],
        "balance_failures": ["grain", "id", "supports", "residual"],
        "negative_forces": ["sender", "supporter", "f_down"],
        "cycles": ["set", "grain", "id"],
    }

    def __init__(self, **tables):
        self._make = {}  # tables made on first access (building them costs ~5 ms at 10^6 grains)
        for key, table in tables.items():
            setattr(self, key, table)

    def _defer(self, key, make):
        """Table ``key`` is ``make()``, made when first read."""
        self.__dict__.pop(key, None)
        self._make[key] = make

    def __getattr__(self, name):
        # only for tables not made yet (attributes set on the instance are found first)
        cols = TransmissionReport._empty.get(name)
        make = self.__dict__.get("_make", {}).pop(name, None)
        if cols is None:
            raise AttributeError(f"'TransmissionReport' object has no attribute {name!r}")
        table = make() if make is not None else pd.DataFrame(columns=cols)
        setattr(self, name, table)
        return table

    def _copy(self):
        """A report with the same tables (those not made yet are made when read)."""
        r = TransmissionReport()
        r.__dict__.update({k: v for k, v in self.__dict__.items() if k != "_make"})
        r._make = dict(self._make)
        return r

    @property
    def ok(self):
        """True when every table is empty (strongly connected sets are not a defect)."""
        return all(len(getattr(self, k)) == 0 for k in self._empty if k != "cycles")

    def __repr__(self):
        parts = [f"{k}={len(getattr(self, k))}" for k in self._empty]
        return "<TransmissionReport " + " ".join(parts) + ">"


class Transmission:
    r"""The oriented transmission matrix Q, a DAG (paper Eq. 4), or with ``cycles="condense"``
    a graph whose strongly connected sets are solved as blocks.

    ``Q[j, i] = q > 0`` means grain *j* passes the fraction *q* of its weight
    to grain *i* (*i* supports *j*). Rows of supported grains sum to 1
    (docs/model.md, erratum 1); grains with an empty row pass their weight to the
    floor (``on_floor``) or are unsupported sinks. With ``floor_share`` a
    grain passes the fraction ``floor_share[j]`` to the floor (or walls)
    and the rest along its row: :math:`\sum_i Q_{j,i} + 	ext{floor\_share}_j = 1`.

    Build it with :func:`granet.transmission` from a packing and its
    contacts, or with :meth:`from_arrays` from any edge list.

    Attributes
    ----------
    n_grains : int
    senders, supporters : ndarray of int, shape (E,)
        The edges *j → i*, sorted by sender then supporter.
    fractions : ndarray of float, shape (E,) or None
        :math:`Q_{j,i}` per edge; None for a non-linear rule until propagated.
    w0 : ndarray, shape (N,)
        Proper weights :math:`w^0` used by default in propagation.
    on_floor : ndarray of bool, shape (N,)
    packing : Packing or None
    contacts : Contacts or None
        The K the transmission was oriented from.
    report : TransmissionReport
    rule : str or callable
    nonlinear : bool
        True when fractions depend on the sender's weight (see
        :func:`granet.transmission`).
    floor_share : ndarray, shape (N,)
        Fraction of each grain's weight that goes to the floor/walls (1 for
        grains on the floor unless given otherwise).
    cycles : {"raise", "condense"}
    """

    def __init__(self, n_grains, senders, supporters, fractions, w0=None, on_floor=None,
                 packing=None, contacts=None, rule="given", rule_fn=None, report=None,
                 nonlinear=False, check=True, strict=False, cycles="raise", floor_share=None,
                 compact=False, float32=False):
        n = number(n_grains, "n_grains", lo=0, integer=True)
        if float32 and (fractions is None or nonlinear):
            raise InputError("float32=True stores given fractions; a non-linear rule has none")
        name = lambda k: grain_name(packing, k)  # noqa: E731
        # large edge arrays: one compiled pass checks them (and counts the CSR's rows); anything
        # it does not accept goes through the checks that name the problem
        fast = (None if fractions is None and not nonlinear else
                edge_arrays(senders, supporters, fractions, compact=bool(compact or float32)))
        counts = None
        if fast is not None:
            local = ids_local(n, fast[0], fast[1])
            # ids that follow the geometry: rows filled directly, in one sequential pass
            counts = valid_edges(n, *fast, shift=0 if local else None)
            if counts is False:
                fast = None
        if fast is not None:
            src, dst, q = fast
        else:
            src, dst, q = self._checked_edges(n, senders, supporters, fractions, nonlinear, packing)
            local = ids_local(n, src, dst)
            counts = None
        # canonical order: by sender, then supporter, in O(N + E) (CSR conversion): each edge
        # written straight into its place (see _csr), counted by the compiled check for large
        # arrays; small arrays with ids that follow the geometry are sorted through a
        # permutation (sequential enough there)
        # compact: int32 indices where N and E fit (the row pointer, supporters, levels and
        # order), float32 fractions with float32
        it = np.int32 if compact and n < 2**31 and len(src) < 2**31 else np.int64
        ft = np.float32 if float32 else np.float64
        if local and counts is None:
            order, indptr = _canonical_order(n, src, dst, packing)
            dst, indeg = dst[order].astype(it, copy=False), None
            indptr = indptr.astype(it, copy=False)
            q = None if q is None else q[order].astype(ft, copy=False)
        else:
            indptr, _, dst, qs, indeg, dup = sender_csr(n, src, dst, _NO_Q if q is None else q,
                                                        counts=counts, senders=False, direct=local,
                                                        index=it, fraction=ft)
            if dup >= 0:
                j = int(np.searchsorted(indptr, dup, side="right")) - 1  # the row of edge dup
                raise InputError(f"edge {grain_name(packing, j)} -> {grain_name(packing, dst[dup])} "
                                 "is given more than once")
            q = None if q is None else qs
        if packing is not None and packing.n != n:
            raise InputError(f"packing has {packing.n} grains, the transmission {n}")
        if w0 is None and packing is None:
            w0 = np.ones(n)  # new and finite: no copy and check needed
        else:
            w0 = per_grain(packing.weights if w0 is None else w0, "w0", n)
        if packing is not None and np.any(w0 < 0):  # physical weights; abstract networks may be signed
            k = int(np.flatnonzero(w0 < 0)[0])
            raise InputError(f"w0 (proper weight) of {grain_name(packing, k)} must be >= 0, got {w0[k]}")
        s = np.diff(indptr)
        self._supports = readonly(s)  # the constructor, report and plan read it
        if cycles not in ("raise", "condense"):
            raise InputError(f'cycles must be "raise" or "condense", got {cycles!r}')
        if nonlinear and cycles == "condense":
            raise InputError("a non-linear rule needs a DAG (each sender's weight final before it "
                             'shares it); use cycles="raise"')
        if floor_share is not None:
            share = per_grain(floor_share, "floor_share", n)
            if np.any((share < 0) | (share > 1)):
                k = int(np.flatnonzero((share < 0) | (share > 1))[0])
                raise InputError(f"floor_share of {grain_name(packing, k)} must lie in [0, 1], got {share[k]}")
            floor = share > 0 if on_floor is None else as_bool_array(on_floor, "on_floor", name)
            if floor.shape != (n,):
                raise InputError(f"on_floor must have shape ({n},), got {floor.shape}")
        else:
            if on_floor is None:
                floor = packing.on_floor if packing is not None else (s == 0)
            else:
                floor = as_bool_array(on_floor, "on_floor", name)
                if floor.shape != (n,):
                    raise InputError(f"on_floor must have shape ({n},), got {floor.shape}")
            bad = floor & (s > 0)
            if bad.any():
                k = int(np.flatnonzero(bad)[0])
                raise InputError(
                    f"{grain_name(packing, k)} rests on the floor but has supports; a floor grain "
                    "passes its whole weight to the floor (its row of Q must be empty; give "
                    "floor_share= to split a grain's weight between the floor and grains)"
                )
            # compact: the shares are the floor flags, made when asked for (not kept)
            share = None if it == np.int32 else floor.astype(np.float64)
        self._share = None if share is None else readonly(share)
        del share
        self._cycles = cycles
        self._comp = None
        self._n = n
        self._src = None  # the senders, sorted, are the CSR's row numbers: made when asked for
        self._dst = readonly(dst)
        self._q = None if q is None else readonly(q)
        self._w0 = readonly(w0)
        self._floor = readonly(floor)
        self._packing = packing
        self._contacts = contacts
        self._rule = rule
        self._rule_fn = rule_fn
        self._nonlinear = bool(nonlinear)
        self._indptr = readonly(indptr)
        self._matrix = None
        self._levels = None
        self._topo = None
        self._plan = None
        self._indeg = indeg  # consumed by the first topological sort
        self._local = local
        self._first = None
        self._compact = it == np.int32
        self.report = report if report is not None else TransmissionReport()
        if check or cycles == "condense":
            self.levels  # raises CycleError with the grains (ids) of one cycle
        self.report._defer("undersupported", self._undersupported_maker())
        if q is not None:
            self.report._defer("bad_rows", self._bad_rows_maker())
        if strict:
            self.check_strict()
        if self._compact:
            self._supports = None  # compact: one diff of indptr when asked for, not kept

    @staticmethod
    def _checked_edges(n, senders, supporters, fractions, nonlinear, packing):
        """``(src, dst, q)`` as int64, int64 and float64 (or None) 1-D arrays, or the
        :class:`InputError` or :class:`CycleError` naming the first problem."""
        src = as_index_array(senders, "senders", n=n).ravel()
        dst = as_index_array(supporters, "supporters", n=n).ravel()
        if src.shape != dst.shape:
            raise InputError(f"senders ({src.size}) and supporters ({dst.size}) differ in length")
        q = None
        if fractions is None and not nonlinear:
            raise InputError("fractions are required unless the rule is non-linear")
        if fractions is not None:
            q = as_float_array(fractions, "fractions").ravel()
            if q.shape != src.shape:
                raise InputError(f"fractions ({q.size}) and edges ({src.size}) differ in length")
            if q.size and q.min() < 0:
                k = int(np.argmin(q))
                raise InputError(f"fractions must be >= 0; edge {grain_name(packing, src[k])} -> "
                                 f"{grain_name(packing, dst[k])} is negative ({q[k]})")
        loops = src == dst
        if loops.any():
            k = int(np.flatnonzero(loops)[0])
            raise CycleError(f"{grain_name(packing, src[k])} transmits to itself",
                             cycle=[_id_of(packing, int(src[k]))], grains=[int(src[k])])
        return src, dst, q

    # -- construction -------------------------------------------------------
    @classmethod
    def from_arrays(cls, n_grains, senders, supporters, fractions, w0=None, on_floor=None,
                    packing=None, strict=False, cycles="raise", floor_share=None, compact=False,
                    float32=False):
        r"""A transmission from edge arrays (any DAG).

        Parameters
        ----------
        n_grains : int
        senders, supporters : array_like of int, shape (E,)
            Edge *j → i*: ``senders[e]`` passes weight to ``supporters[e]``.
        fractions : array_like of float, shape (E,)
            :math:`Q_{j,i}` (non-negative).
        w0 : array_like, shape (N,), optional
            Proper weights; default the packing's, or 1 per grain. With a
            packing they must be >= 0; an abstract network (no packing) may
            carry signed values (e.g. Lévy-stable weights in tests of the
            recursive solution).
        on_floor : array_like of bool, optional
            Grains resting on the floor; default the packing's flags, or every
            grain with no supports.
        packing : Packing, optional
        strict : bool
            Raise :class:`SupportError` for under-supported grains or bad rows
            instead of only reporting them.
        cycles : {"raise", "condense"}
            ``"raise"``: the edges must form a DAG. ``"condense"``: directed
            cycles are allowed; each strongly connected set is solved as one
            block in topological order of the condensation (it must pass
            some weight out of itself).
        floor_share : array_like, shape (N,), optional
            Fraction of each grain's weight passed to the floor/walls; rows
            then sum to ``1 - floor_share``.
        compact : bool, default False
            Store the indices (row pointer, supporters, senders, levels,
            topological order) as int32 when N and E are below 2**31, read
            int32 edge arrays (e.g. NumPy memory maps) in place, and keep one
            copy of the edges: later propagations sweep the transmission's own
            rows instead of a relabelled copy, and the layering reads them
            too (docs/performance.md, "10⁷ and 10⁸ grains on one machine").
            Results are the same as without it (indices as int32).
        float32 : bool, default False
            Store the fractions as float32 (implies reading float32 edge
            arrays in place). Each fraction then differs from the float64 one
            by a relative :math:`u = 2^{-24}` at most, and the weights
            (computed in float64) by
            :math:`|w^{32}_i - w_i| \le ((1 + u)^{h_i} - 1)\,w_i \approx h_i u\, w_i`,
            with :math:`h_i` = ``levels[i]`` the longest path from a source to
            *i*, for non-negative weights (granet's own bound: induction along
            the topological order, each path's product of at most h_i fractions
            rounded by at most (1 + u) each). Rows sum to 1 within
            :math:`10^{-9} + u`, so the conservation error is at most
            :math:`10^{-9} + u\,\sum_i |w_i| / |\sum_i (w^0 + \text{load})_i|`
            (at most ``depth`` u), the tolerance :func:`granet.propagate` checks.

        Raises
        ------
        CycleError
            If the edges contain an oriented cycle (its grains are named) and
            ``cycles="raise"``, or a strongly connected set passes no weight on.

        Examples
        --------
        >>> import granet as gn
        >>> T = gn.Transmission.from_arrays(3, [0, 0, 1], [1, 2, 2], [0.5, 0.5, 1.0])
        >>> T.matrix.toarray()
        array([[0. , 0.5, 0.5],
               [0. , 0. , 1. ],
               [0. , 0. , 0. ]])
        """
        # n_grains is checked by the constructor (a whole number >= 0; not a bool)
        return cls(n_grains, senders, supporters, fractions, w0=w0, on_floor=on_floor,
                   packing=packing, strict=strict, cycles=cycles, floor_share=floor_share,
                   compact=compact, float32=float32)

    def _clone(self):
        t = object.__new__(Transmission)
        t.__dict__.update(self.__dict__)
        t._indeg = t._first = None  # consumed by the first sort / sweep: not shared
        t.report = self.report._copy()
        return t

    def with_fractions(self, fractions, rule=None):
        """The same DAG with other fractions (e.g. the realised non-linear ones)."""
        q = as_float_array(fractions, "fractions").ravel().astype(self.fraction_dtype)
        if q.shape != self._dst.shape:
            raise InputError(f"fractions must have one value per edge ({self.n_edges}), got {q.size}")
        t = self._clone()
        t._q = readonly(q)
        t._rule = self._rule if rule is None else rule
        t._rule_fn, t._nonlinear = None, False
        t._matrix, t._plan, t._first = None, None, None
        t.report._defer("bad_rows", t._bad_rows_maker())
        return t

    def with_w0(self, w0):
        """The same transmission with other proper weights."""
        t = self._clone()
        t._w0 = readonly(per_grain(w0, "w0", self._n))
        return t

    # -- properties ---------------------------------------------------------
    @property
    def n_grains(self):
        """Number of grains N."""
        return self._n

    @property
    def packing(self):
        """The packing, or None for a transmission built from bare arrays."""
        return self._packing

    @property
    def contacts(self):
        """The contacts K it was oriented from, or None."""
        return self._contacts

    @property
    def rule(self):
        """The rule's name (or the callable)."""
        return self._rule

    @property
    def nonlinear(self):
        """True when the fractions depend on the sender's weight."""
        return self._nonlinear

    @property
    def n_edges(self):
        """Number of transmission edges E."""
        return self._dst.size

    @property
    def senders(self):
        """(E,) grain *j* of each edge *j → i*."""
        if self._src is None:  # the rows of the CSR (edges sorted by sender)
            self._src = readonly(np.repeat(np.arange(self._n, dtype=self._dst.dtype), np.diff(self._indptr)))
        return self._src

    @property
    def supporters(self):
        """(E,) grain *i* of each edge *j → i*."""
        return self._dst

    @property
    def compact(self):
        """True when indices are stored as int32 (``compact=True`` and N, E < 2**31)."""
        return self._compact

    @property
    def fraction_dtype(self):
        """The dtype of :attr:`fractions`: float64, or float32 with ``float32=True``."""
        return np.float32 if self._q is not None and self._q.dtype == np.float32 else np.float64

    @property
    def fractions(self):
        r"""(E,) :math:`Q_{j,i}` per edge, or None for a non-linear rule."""
        return self._q

    @property
    def w0(self):
        """(N,) proper weights."""
        return self._w0

    @property
    def on_floor(self):
        """(N,) bool: grains whose weight goes to the floor."""
        return self._floor

    @property
    def indptr(self):
        """(N+1,) CSR row pointer: edges of sender j are ``indptr[j]:indptr[j+1]``."""
        return self._indptr

    @property
    def supports(self):
        r"""(N,) number of supports :math:`s_j` of each grain (read-only)."""
        if getattr(self, "_supports", None) is None:
            s = readonly(np.diff(self._indptr))
            if getattr(self, "_compact", False):
                return s
            self._supports = s
        return self._supports

    @property
    def carried(self):
        r"""(N,) number of grains :math:`m_i` that each grain carries."""
        return np.bincount(self._dst, minlength=self._n)

    @property
    def matrix(self):
        """(N, N) CSR matrix Q with ``Q[j, i]``."""
        if self._q is None:
            raise InputError("a non-linear transmission has no fixed Q; propagate it first "
                             "and use result.transmission.matrix")
        if self._matrix is None:
            m = sp.csr_matrix((np.asarray(self._q), np.asarray(self._dst), np.asarray(self._indptr)),
                              shape=(self._n, self._n))
            self._matrix = m
        return self._matrix

    @property
    def levels(self):
        """(N,) topological level (0 for grains that carry nobody); with strongly connected
        sets, the level of each grain's set in the condensed DAG."""
        if self._levels is None:
            if self._cycles == "condense":
                self._condense()
            else:
                self._kahn()
        return self._levels

    def _kahn(self):
        """Topological order and levels of a DAG; with scattered ids and fixed fractions, also
        the first sweep with ``w0`` (see ``granet.weights._plan``)."""
        indeg, self._indeg = self._indeg, None
        sweep = not self._local and self._q is not None
        if self._local:  # sequential access already: the plain FIFO sort (in-degrees counted with
            # the CSR, or by the sort)
            lev, done, order = kahn_levels(self._n, np.asarray(self._indptr), np.asarray(self._dst), indeg,
                                           index=self._dst.dtype)
            w = None
        else:
            if indeg is None:
                indeg = np.bincount(self._dst, minlength=self._n).astype(np.int32)
            q = _NO_Q if self._q is None else np.asarray(self._q)
            lev, order, done, w = kahn_rows(np.asarray(self._indptr), np.asarray(self._dst), q, indeg,
                                            np.asarray(self._w0) if sweep else None, index=self._dst.dtype)
        if done == self._n:
            self._levels, self._topo = readonly(lev), readonly(order)
            self._first = (self._w0, w) if sweep else None  # the weights for b = w0
            return
        remaining = np.ones(self._n, bool)  # grains on or below a cycle
        remaining[order[:done]] = False
        cyc = find_cycle(self._n, np.asarray(self._indptr), np.asarray(self._dst), remaining)
        ids = [_py(v) for v in self._ids(np.asarray(cyc, np.int64))]
        raise CycleError(f"the transmission graph has an oriented cycle through grains (ids) {ids}; "
                         "Q must be a DAG for geometric orientations (measured forces: "
                         'orientation="force" solves cycles)', cycle=ids, grains=cyc)

    def _condense(self):
        comp, lev, order, start = condensation(self._n, self._indptr, self._dst)
        size = np.diff(start)
        big = np.flatnonzero(size > 1)
        members = order[np.repeat(start[big], size[big]) + _ranges(size[big])]
        sets = np.repeat(big, size[big])
        if big.size:
            # a set that passes no weight out of itself (no edge leaving it, no floor share)
            # would hold its weight forever: (I - Q_CC^T) is singular
            out = np.zeros(start.size - 1)
            src = np.asarray(self.senders)
            cross = comp[src] != comp[self._dst]
            # (fractions are known here: a non-linear rule is refused with cycles="condense")
            np.add.at(out, comp[src[cross]], self._q[cross])
            np.add.at(out, comp, np.asarray(self.floor_share))
            closed = big[out[big] <= 0]
            if closed.size:
                c = int(closed[0])
                ids = [_py(v) for v in self._ids(order[start[c]:start[c + 1]])][:20]
                raise CycleError(f"{closed.size} strongly connected sets of grains pass no weight out of "
                                 f"themselves (no transmission leaves them, none rests on the floor), "
                                 f"e.g. grains (ids) {ids}: their weights are undefined", cycle=ids,
                                 grains=order[start[c]:start[c + 1]].tolist())
        self._comp = readonly(comp)
        self._levels, self._topo = readonly(lev), readonly(order)
        self._set_start = readonly(start)
        self.report.cycles = pd.DataFrame({"set": sets, "grain": members, "id": self._ids(members)})

    def receive_csr(self):
        """CSR of Qᵀ's pattern: ``(ptr, senders)``, row *i* lists the grains *j → i* (in
        increasing order), in the transmission's index dtype; kept, except for a compact
        transmission (made at each call: one copy of the edges is kept)."""
        if getattr(self, "_recv", None) is None:
            # in the transmission's index dtype; compact: made at each call, not kept (one
            # copy of the edges)
            ptr = np.zeros(self._n + 1, self._indptr.dtype)
            senders = empty(self._dst.size, self._dst.dtype)
            receive_rows(np.asarray(self._indptr), np.asarray(self._dst), ptr, senders)
            if self._compact:
                return ptr, senders
            self._recv = (ptr, senders)
        return self._recv

    @property
    def floor_share(self):
        """(N,) fraction of each grain's weight passed to the floor/walls."""
        if self._share is None:  # compact: not kept (1 on the floor, else 0)
            return readonly(self._floor.astype(np.float64))
        return self._share

    @property
    def cycles(self):
        """"raise" (a DAG is required) or "condense" (strongly connected sets solved as blocks)."""
        return self._cycles

    @property
    def strongly_connected(self):
        """(N,) label of each grain's strongly connected set, numbered in topological order
        of the condensation (for a DAG: one grain per set); ``None`` for ``cycles="raise"``."""
        self.levels
        return self._comp

    @property
    def topological_order(self):
        """(N,) grains in a topological order: each after every grain it carries."""
        self.levels
        return self._topo

    @property
    def depth(self):
        """Number of topological levels."""
        return int(self.levels.max()) + 1 if self._n else 0

    def __repr__(self):
        return (f"<Transmission N={self._n} edges={self.n_edges} rule={getattr(self.rule, '__name__', self.rule)!s}"
                f"{' non-linear' if self.nonlinear else ''}>")

    # -- validation ---------------------------------------------------------
    def _ids(self, grains):
        return _ids_of(self.packing, grains)

    def _undersupported_maker(self):
        """The maker of ``report.undersupported`` (holding the arrays it needs, not self: a
        report that held its transmission would keep both alive until the cyclic GC)."""
        return partial(_undersupported_table, np.asarray(self._floor), np.asarray(self._indptr), self.packing)

    def _bad_rows_maker(self):
        """The maker of ``report.bad_rows`` (see :meth:`_undersupported_maker`)."""
        share = self._floor if self._share is None else self._share
        return partial(_bad_rows_table, np.asarray(self._indptr), np.asarray(self._q),
                       np.asarray(share), self.packing)

    def check_strict(self):
        """Raise :class:`SupportError` if the report lists under-supported grains or bad rows."""
        r = self.report
        if len(r.undersupported):
            ids = r.undersupported["id"].tolist()[:5]
            raise SupportError(
                f"{len(r.undersupported)} grains not on the floor have fewer supports than "
                f"needed, e.g. ids {ids} (see report.undersupported)"
            )
        if len(r.bad_rows):
            # by column: a row of the table would turn an int id into a float
            ident, total = r.bad_rows["id"].iloc[0], r.bad_rows["row_sum"].iloc[0]
            raise SupportError(
                f"{len(r.bad_rows)} rows of Q do not sum to 1, e.g. grain id {_py(ident)!r} "
                f"sums to {total:.12g} (see report.bad_rows)"
            )

    # -- interop ------------------------------------------------------------
    def to_networkx(self):
        """A ``networkx.DiGraph``: edge *j → i* with attribute ``q``; node attributes
        ``w0``, ``on_floor`` and, with a packing, ``id``, ``radius``, ``x0``…"""
        import networkx as nx

        from ..network._graph import _node_attrs_nx

        g = nx.DiGraph()
        g.add_nodes_from(range(self._n))
        _node_attrs_nx(g, self.packing)  # first: the transmission's own w0 and flags win
        for i, (w, f) in enumerate(zip(self._w0.tolist(), self._floor.tolist())):
            g.nodes[i]["w0"] = w
            g.nodes[i]["on_floor"] = f
        q = self._q.tolist() if self._q is not None else [None] * self.n_edges
        g.add_edges_from((j, i, {"q": v}) for j, i, v in zip(self.senders.tolist(), self._dst.tolist(), q))
        return g

    def to_igraph(self):
        """A directed ``igraph.Graph`` with edge attribute ``q`` and node attributes."""
        import igraph as ig

        from ..network._graph import _node_attrs_ig

        g = ig.Graph(n=self._n, edges=np.column_stack([self.senders, self._dst]).tolist(), directed=True)
        if self._q is not None:
            g.es["q"] = self._q.tolist()
        _node_attrs_ig(g, self.packing)  # first: the transmission's own w0 and flags win
        g.vs["w0"] = self._w0.tolist()
        g.vs["on_floor"] = self._floor.tolist()
        return g

    @classmethod
    def from_networkx(cls, graph, fraction="q", w0="w0", packing=None):
        """Build from a ``networkx.DiGraph`` on nodes ``0 … N-1`` (edge attribute ``fraction``)."""
        n = graph.number_of_nodes()
        if set(graph.nodes) != set(range(n)):
            raise InputError("graph nodes must be the integers 0 … N-1 (relabel first)")
        e = [(j, i, d.get(fraction)) for j, i, d in graph.edges(data=True)]
        if any(v is None for _, _, v in e):
            raise InputError(f"every edge needs the attribute {fraction!r}")
        # plain lists: the constructor converts and checks them, naming the grain (a flag read
        # as text, e.g. "false", is parsed there; numpy's bool conversion makes any text True)
        wv = [graph.nodes[i].get(w0, 1.0) for i in range(n)]
        fl = [graph.nodes[i].get("on_floor") for i in range(n)]
        fl = None if any(f is None for f in fl) else fl
        return cls(n, [a for a, _, _ in e], [b for _, b, _ in e], [c for _, _, c in e], w0=wv, on_floor=fl,
                   packing=packing)

    @classmethod
    def from_igraph(cls, graph, fraction="q", w0="w0", packing=None):
        """Build from a directed ``igraph.Graph`` (edge attribute ``fraction``)."""
        if not graph.is_directed():
            raise InputError("the igraph graph must be directed")
        e = np.array(graph.get_edgelist(), dtype=np.int64).reshape(-1, 2)
        if e.size and fraction not in graph.es.attributes():
            raise InputError(f"every edge needs the attribute {fraction!r}")
        # plain lists, converted and checked by the constructor (see from_networkx)
        q = graph.es[fraction] if e.size else []
        attrs = graph.vs.attributes()
        wv = graph.vs[w0] if w0 in attrs else None
        fl = graph.vs["on_floor"] if "on_floor" in attrs else None
        return cls(graph.vcount(), e[:, 0], e[:, 1], q, w0=wv, on_floor=fl, packing=packing)
