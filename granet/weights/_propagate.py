"""Solving the weight equation ``w = w0 + Qᵀ w`` (paper Eq. 4)."""

import warnings

import numpy as np
import scipy.sparse as sp

from .._errors import ConservationError, GranetWarning, InputError
from .._validate import grain_name, per_grain
from ..transmissions._transmission import FLOAT32_U
from ._plan import level_plan_for, plan_for
from ._result import Propagation

__all__ = ["propagate"]

CONSERVATION_RTOL = 1e-9

#: Methods of :func:`propagate` that a later stage provides, by name: ``solve(T, b, layering)``
#: returning the weights for the applied weights ``b``. granet.layering adds ``"layers"`` when it
#: is imported (``import granet`` always imports it): the weights stage never imports the
#: layering, which comes after it (tools/imports.py).
SOLVERS = {}


def propagate(T, w0=None, load=None, method="topological", layering=None, check=True):
    r"""The weights :math:`w = (I - Q^T)^{-1}(w^0 + \text{load})` on a transmission DAG.

    Parameters
    ----------
    T : Transmission
    w0 : array_like, shape (N,), optional
        Proper weights; default ``T.w0``. Must be >= 0 when ``T`` has a
        packing (signed values only on abstract networks).
    load : array_like, shape (N,), optional
        External loads added to the proper weights (see :mod:`granet.weights`
        for ``pressure``, ``point_load`` and ``strip_load``); >= 0 when ``T``
        has a packing.
    method : {"topological", "sparse", "layers"}
        ``"topological"``: level-synchronous sweep in topological order,
        O(N + E), exact; the only method for non-linear rules.
        ``"sparse"``: sparse direct solve of :math:`(I - Q^T) w = w^0`.
        With strongly connected sets (``T.cycles == "condense"``, e.g.
        force-oriented measured data) ``"topological"`` sweeps the
        condensation and solves each set as one dense block, exactly.
        ``"layers"``: the paper's layer-by-layer recursion (Eq. 14): one
        sparse solve per layer for the transmissions inside it.
    layering : Layering, optional
        For ``method="layers"``; default ``granet.layers`` on the undirected
        transmission graph.
    check : bool, default True
        Check conservation: floor + unsupported = Σ w0 + Σ load (relative
        1e-9); a violation raises :class:`ConservationError` (or warns when
        ``T.report.bad_rows`` already explains it).

    Warns
    -----
    GranetWarning
        When more than 5 % of the applied weight ends unsupported (usually a
        wrong floor or a wrong ``down``); the message names the floor policy
        and ``down``.

    Returns
    -------
    Propagation
        ``.weights``, ``.floor``, ``.unsupported`` (per grain), ``.forces``
        (per edge of T, :math:`w_j Q_{j,i}`) and ``.transmission`` (the
        realised Q, which differs from T for non-linear rules).

    Examples
    --------
    >>> import granet as gn
    >>> T = gn.Transmission.from_arrays(3, [0, 0, 1], [1, 2, 2], [0.5, 0.5, 1.0])
    >>> res = gn.propagate(T)
    >>> res.weights.tolist()
    [1.0, 1.5, 3.0]
    >>> float(res.floor.sum())
    3.0
    """
    n = T.n_grains
    # the sweep's working array: a second copy of w0 made in the same pass, or b = w0 + load
    sweeps = method == "topological" and not T.nonlinear
    work = None
    if w0 is None:
        base = T.w0
    elif sweeps and load is None:
        base, work = per_grain(w0, "w0", n, twice=True)
    else:
        base = per_grain(w0, "w0", n)
    if load is not None:
        load = per_grain(load, "load", n)
    for what, v in (("w0", base), ("load", load)):  # float64 arrays (per_grain, T.w0) or None
        if T.packing is not None and v is not None and np.any(v < 0):  # physical weights only
            k = int(np.flatnonzero(v < 0)[0])
            raise InputError(f"{what} of {grain_name(T.packing, k)} must be >= 0, got {v[k]}")
    b = base if load is None else base + load
    if load is not None:
        work = b  # new, and kept nowhere else
    if T.nonlinear and method != "topological":
        raise InputError(f"method={method!r} needs fixed fractions; a non-linear rule is "
                         "solved with method='topological'")
    stuck = None
    if method == "topological":
        w, q, stuck = _topological(T, b, work)
        realised = T.with_fractions(q) if T.nonlinear else T
    elif method == "sparse":
        w, realised = _sparse(T, b), T
    elif method in SOLVERS:
        w, realised = SOLVERS[method](T, b, layering), T
    else:
        raise InputError(f"unknown propagation method {method!r}")
    p = plan_for(T)
    if stuck is None:
        sinks = p.sink_idx
    else:
        stuck[p.sink_idx] = True
        sinks = np.flatnonzero(stuck)
    res = Propagation(weights=w, w0=base, load=load, floor_grains=p.floor_idx,
                      sink_grains=sinks, transmission=realised, method=method,
                      floor_share=p.floor_share)
    if check:
        _check_conservation(res)
    _warn_unsupported(res, T)
    return res


#: Fraction of the applied weight ending unsupported above which propagate warns.
UNSUPPORTED_WARN = 0.05


def _warn_unsupported(res, T):
    """Most weight not reaching the floor almost always means a wrong floor or ``down``."""
    total = res.total
    if not total > 0:
        return
    frac = res.unsupported_total / total
    if frac > UNSUPPORTED_WARN:
        pk = T.packing
        how = ""
        if pk is not None:
            how = (f" (floor: {pk.floor_policy}, {int(np.asarray(pk.on_floor).sum())} grains; "
                   f"down={np.round(pk.down, 6).tolist()})")
        if _wedged(res, T):
            why = ("their measured forces push nothing down (grains carried by forces from above or "
                   "the side, or the data's imbalance)" if T.rule == "measured" else
                   "all their contacts are at or above their height, so the orientation by height "
                   "gives them no support (grains held by friction or wedged between neighbours, "
                   "as in frictional packings; orientation by the measured forces holds them)")
            warnings.warn(
                f"{frac:.1%} of the applied weight ends unsupported, at {len(res._sink_idx)} grains "
                f"inside the packing that touch other grains but pass weight on to none{how}: {why}. "
                "The floor is not the cause: every such grain lies above the bottom of the packing.",
                GranetWarning, stacklevel=3)
            return
        warnings.warn(
            f"{frac:.1%} of the applied weight ends unsupported, at {len(res._sink_idx)} grains that "
            f"neither rest on the floor nor pass weight on{how}. The usual causes are a wrong floor "
            "(pass on_floor= flags or wall contacts, or floor=) or a wrong down (image coordinates "
            "have y growing downward: down=(0, 1)).", GranetWarning, stacklevel=3)


def _wedged(res, T):
    """The weight stops at grains with contacts, all above the bottom layer, with a floor in place:
    wedged or force-carried grains, not a missing floor or a wrong ``down``."""
    pk, K = T.packing, T.contacts
    if pk is None or K is None or pk.n == 0 or not np.asarray(pk.on_floor).any():
        return False
    sinks = np.asarray(res._sink_idx)
    sinks = sinks[np.asarray(res.unsupported)[sinks] > 0]
    touched = np.bincount(np.asarray(K.pairs).ravel(), minlength=pk.n) > 0
    h = np.asarray(pk.height)
    above = h[sinks] - h.min() > 2.0 * float(np.max(pk.radii))
    return bool(sinks.size and np.all(touched[sinks] & above))


def _topological(T, b, work=None):
    """Compiled sweep (linear; ``work`` as for ``Plan.sweep``) or level-synchronous sweep
    (non-linear rules)."""
    if not T.nonlinear:
        return plan_for(T).sweep(b, work), None, None
    p = level_plan_for(T)
    wp = b[p.order]  # a new float64 array, in level order
    stuck = np.zeros(T.n_grains, dtype=bool)
    qin = np.zeros(T.n_edges)
    q_out = np.zeros(T.n_edges)
    src, dst = np.asarray(T.senders), np.asarray(T.supporters)
    ls, ip, isrc, iloc = p.level_start, p.in_ptr, p.in_src, p.in_local
    for lev in range(p.depth):
        a, z = ls[lev], ls[lev + 1]
        ea, ez = ip[a], ip[z]
        if ez > ea:  # every grain above level 0 has an in-edge: no empty segment
            wp[a:z] += np.add.reduceat(qin[ea:ez] * wp[isrc[ea:ez]], iloc[a:z])
        oa, oz = p.out_ptr[a], p.out_ptr[z]
        if oz == oa:
            continue
        edges = p.out_perm[oa:oz]
        js = src[edges]
        vals = np.asarray(T._rule_fn(js, dst[edges], wp[p.rank[js]], T.packing), float)
        if vals.shape != (oz - oa,) or not np.all(np.isfinite(vals)) or vals.min() < 0:
            raise InputError("the non-linear rule must return one finite value >= 0 per edge")
        counts = np.diff(p.out_ptr[a:z + 1])
        has = counts > 0
        tot = np.zeros(z - a)
        tot[has] = np.add.reduceat(vals, (p.out_ptr[a:z] - oa)[has])
        per_edge = np.repeat(tot, counts)
        with np.errstate(invalid="ignore", divide="ignore"):
            qv = np.where(per_edge > 0, vals / per_edge, 0.0)
        q_out[edges] = qv
        qin[p.out_to_in[oa:oz]] = qv
        stuck[p.order[a:z][has & (tot <= 0)]] = True
    w = np.empty_like(wp)
    w[p.order] = wp
    return w, q_out, stuck


def _system(T):
    n = T.n_grains
    return (sp.identity(n) - T.matrix.T).tocsc()


def _sparse(T, b):
    if T.n_grains == 0:
        return np.zeros(0)
    from scipy.sparse.linalg import spsolve

    return spsolve(_system(T), b)  # float64 (N,) for b of shape (N,)


def conservation_tolerance(res):
    """The relative conservation error :func:`propagate` accepts: ``CONSERVATION_RTOL``, and
    with fractions stored in float32 (``float32=True``) also u Σ|w| / |Σ(w0 + load)|,
    u = 2**-24: each row of Q then sums to 1 within 1e-9 + u, and the weight a grain creates
    or loses is its weight times its row's excess (see ``Transmission.from_arrays``)."""
    T = res.transmission
    q = T.fractions
    if q is None or q.dtype != np.float32:
        return CONSERVATION_RTOL
    total = abs(float(res.total))
    w = np.asarray(res.weights)
    return CONSERVATION_RTOL + FLOAT32_U * float(np.abs(w).sum()) / max(total, np.finfo(float).tiny)


def _check_conservation(res):
    total = float(res.total)
    out = res.floor_total + res.unsupported_total
    err = abs(out - total) / max(abs(total), np.finfo(float).tiny)
    res.conservation_error = err
    if err > conservation_tolerance(res) and total != 0:
        bad = res.transmission.report.bad_rows
        msg = (f"weight is not conserved: floor {res.floor_total:.12g} + unsupported "
               f"{res.unsupported_total:.12g} != applied {total:.12g} (relative error {err:.2e})")
        if len(bad):
            warnings.warn(msg + f"; {len(bad)} rows of Q do not sum to 1 (report.bad_rows)",
                          GranetWarning, stacklevel=3)
        else:
            raise ConservationError(msg)
