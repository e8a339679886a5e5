"""Orienting contacts along gravity and applying a rule: ``granet.transmission``."""

import inspect

import numpy as np

from .._errors import InputError
from .._validate import number, seed_value
from ._rules import (balance_fractions, contact_force_vectors, measured_fractions, normalise_rows,
                     random_fractions, uniform_fractions)
from ._transmission import Transmission, TransmissionReport, _canonical_order

__all__ = ["transmission", "orient", "orient_by_force"]


def orient_by_supports(pk, contacts):
    """Orientation recorded with the contacts: ``contacts.attrs["sender"]`` is the
    grain that rests on the other (as written by :func:`granet.generate.deposition`).
    Returns the same arrays as :func:`orient`."""
    if "sender" not in contacts.attrs:
        raise InputError('orientation="supports" needs contacts with a "sender" attribute '
                         "(the grain of each pair that rests on the other), e.g. from "
                         "granet.generate.deposition")
    p = contacts.pairs
    s = np.asarray(contacts.attrs["sender"], np.int64)
    first = p[:, 0] == s
    if not np.all(first | (p[:, 1] == s)):
        k = int(np.flatnonzero(~(first | (p[:, 1] == s)))[0])
        raise InputError(f"sender of contact {p[k].tolist()} is grain {s[k]}, not one of the pair")
    dst = np.where(first, p[:, 1], p[:, 0])
    keep = ~pk.on_floor[s]
    idx = np.flatnonzero(keep)
    return s[idx], dst[idx], idx, first[idx]


def orient(pk, contacts, tol=1e-9):
    r"""Orient each contact along ``down``: the higher grain sends to the lower.

    Contacts whose centres differ in height by at most
    ``tol · (r_i + r_j)/2`` are horizontal and carry nothing; grains on the
    floor send nothing (they pass their weight to the floor).

    Returns
    -------
    src, dst : ndarray of int
        Edge *j → i* arrays.
    edge_pair : ndarray of int
        Index into ``contacts.pairs`` of each edge.
    sender_first : ndarray of bool
        True where the sender is ``pairs[:, 0]``.
    """
    p = contacts.pairs
    a, b = p[:, 0], p[:, 1]
    dz = pk.displacement(a, b) @ pk.down  # > 0: b lies below a
    thr = tol * (pk.radii[a] + pk.radii[b]) / 2.0
    down_ab = dz > thr
    down_ba = dz < -thr
    src = np.where(down_ab, a, b)
    dst = np.where(down_ab, b, a)
    keep = (down_ab | down_ba) & ~pk.on_floor[src]
    idx = np.flatnonzero(keep)
    return src[idx], dst[idx], idx, down_ab[idx]


def horizontal_pairs(pk, contacts, tol=1e-9):
    """Contacts that :func:`orient` treats as horizontal, as directed pairs both ways
    (excluding senders on the floor): side contacts that can push but carry no weight."""
    p = contacts.pairs
    a, b = p[:, 0], p[:, 1]
    dz = pk.displacement(a, b) @ pk.down
    thr = tol * (pk.radii[a] + pk.radii[b]) / 2.0
    h = np.abs(dz) <= thr
    src = np.r_[a[h], b[h]]
    dst = np.r_[b[h], a[h]]
    keep = ~pk.on_floor[src]
    return src[keep], dst[keep]


def orient_by_force(pk, contacts, forces, wall_forces=None):
    r"""Orient each contact by its measured force: from the grain that pushes down to the
    grain that is pushed.

    :math:`d_{ab} = \mathbf f_{ab}\cdot\hat g` is the downward component of the full
    force (normal + tangential) that grain *a* exerts on *b*. The contact carries
    weight *a → b* with value :math:`d_{ab}` when it is positive, *b → a* with
    :math:`-d_{ab}` otherwise. In static equilibrium every grain *j* satisfies
    :math:`w^0_j + \sum_k d_{kj} = \sum_k d_{jk} + d_{j,\text{wall}}`, so the
    fractions :math:`Q_{j,i} = d_{ji}/(\sum_i d_{ji} + d_{j,\text{wall}})`
    reproduce every grain's vertical balance (docs/model.md, "Real data").

    Returns ``src, dst, value, floor_value``: the edges, their downward force and,
    per grain, the downward push into the walls (``None`` without ``wall_forces``).
    """
    f = contact_force_vectors(pk, contacts, forces)
    p = contacts.pairs
    d = f @ np.asarray(pk.down)
    ab = d > 0
    ba = d < 0
    src = np.where(ab, p[:, 0], p[:, 1])
    dst = np.where(ab, p[:, 1], p[:, 0])
    keep = ab | ba
    src, dst, val = src[keep], dst[keep], np.abs(d[keep])
    floor_val = None
    if wall_forces is not None:
        wf = np.asarray(wall_forces, float)
        if wf.shape != (pk.n, pk.dim):
            raise InputError(f"wall_forces must have shape ({pk.n}, {pk.dim}), got {wf.shape}")
        floor_val = np.clip(-(wf @ np.asarray(pk.down)), 0.0, None)  # the grain pushes the wall down
    return src, dst, val, floor_val


def _force_transmission(pk, contacts, forces, wall_forces, w0, strict):
    n = pk.n
    if forces is None:
        forces = contacts.attrs.get("force")
        if forces is None:
            raise InputError('rule="measured" needs forces (or contacts.attrs["force"])')
    if wall_forces is None:
        wall_forces = getattr(contacts, "wall_forces", None)
    src, dst, val, floor_val = orient_by_force(pk, contacts, forces, wall_forces)
    share = None
    if floor_val is None:
        keep = ~np.asarray(pk.on_floor)[src]  # floor grains pass everything to the floor
        src, dst, val = src[keep], dst[keep], val[keep]
        q = normalise_rows(src, val, n)
    else:
        tot = np.bincount(src, weights=val, minlength=n) + floor_val
        with np.errstate(invalid="ignore", divide="ignore"):
            q = val / tot[src]
            share = np.where(tot > 0, floor_val / tot, 0.0)
    return Transmission(n, src, dst, q, w0=w0, packing=pk, contacts=contacts, rule="measured",
                        report=TransmissionReport(), strict=strict, cycles="condense",
                        floor_share=share)


def transmission(pk, contacts, rule="uniform", seed=None, forces=None, tol=1e-9,
                 nonlinear=False, w0=None, strict=False, orientation=None, wall_forces=None):
    r"""The transmission matrix Q of a packing: contacts oriented by gravity, shared by a rule.

    Parameters
    ----------
    pk : Packing
    contacts : Contacts
        The contact matrix K.
    rule : str or callable, default "uniform"
        How grain *j* shares its weight among its supports (η, docs/model.md):

        - ``"uniform"``: :math:`\eta_{j,i} = 1/s_j` (the paper's rule).
        - ``"random"``: Dirichlet(1, …, 1) fractions, uniform on the simplex
          (the q-model); ``("dirichlet", a)`` for Dirichlet(a, …, a).
        - ``"balance"``: central forces that balance the weight vector exactly;
          failures in ``T.report.balance_failures``.
        - ``"measured"``: from contact ``forces``:
          :math:`\eta_{j,i} = f^{down}_{j,i}/\sum_i f^{down}_{j,i}`.
        - a callable ``rule(senders, supporters, packing) -> values`` giving a
          non-negative value per edge, normalised per sender; with
          ``nonlinear=True`` it is called as
          ``rule(senders, supporters, w_senders, packing)`` during propagation,
          once the senders' weights are final.
    seed : int or numpy Generator, optional
        For ``"random"``.
    forces : array_like, shape (M,) or (M, D), optional
        For ``"measured"``: per contact of ``contacts.pairs``, the vector force
        exerted by ``pairs[:, 0]`` on ``pairs[:, 1]``, or the scalar normal
        force. Default ``contacts.attrs["force"]``.
    tol : float, default 1e-9
        Height difference (relative to the mean radius of the pair) below
        which a contact is horizontal and carries nothing.
    nonlinear : bool
        See ``rule``.
    w0 : array_like, optional
        Proper weights; default ``pk.weights``.
    strict : bool
        Raise :class:`granet.SupportError` for grains not on the floor with
        fewer than D supports (and for bad rows) instead of reporting them.
    orientation : {"down", "supports", "force"}, optional
        ``"force"``: by the measured forces (``rule="measured"`` only; the
        default when the forces are vectors): each contact carries weight from
        the grain that pushes down to the grain pushed, in proportion to the
        downward component of the *full* contact force (normal + tangential),
        :math:`Q_{j,i} = d_{ji}/(\sum_i d_{ji} + d_{j,\text{wall}})`. In
        static equilibrium this reproduces every grain's vertical force
        balance, so floor loads equal the wall forces up to the data's own
        imbalance (docs/model.md). Frictional grains may hang on neighbours
        that sit higher, and the oriented graph may hold directed cycles: it
        is built with ``cycles="condense"`` and solved exactly on its
        condensation. Without ``wall_forces`` the floor grains
        (``pk.on_floor``) pass their whole weight to the floor.
        ``"down"`` (docs/model.md; the default otherwise): the higher grain of each contact, along ``down``,
        passes weight to the lower one. ``"supports"``: the relation recorded
        with the contacts (``contacts.attrs["sender"]`` rests on the other),
        exact for packings made by :func:`granet.generate.deposition`, where a
        grain may rest stably on a support whose centre is slightly higher
        than its own (a few % of supports in 3D). It ignores ``down``, so use
        ``"down"`` to study tilted gravity.

    Returns
    -------
    Transmission
        ``T.matrix`` is the CSR Q with ``Q[j, i]``; ``T.report`` lists
        under-supported grains, bad rows, balance failures and negative forces.

    Examples
    --------
    >>> import granet as gn
    >>> pk = gn.Packing([[0.0, 1.0], [2.0, 1.0], [1.0, 1.0 + 3 ** 0.5]], 1.0)
    >>> T = gn.transmission(pk, gn.contacts(pk))
    >>> T.matrix.toarray()
    array([[0. , 0. , 0. ],
           [0. , 0. , 0. ],
           [0.5, 0.5, 0. ]])
    """
    if contacts.n_grains != pk.n:
        raise InputError(f"contacts are on {contacts.n_grains} grains, the packing has {pk.n}")
    seed_value(seed)
    tol = number(tol, "tol", lo=0)
    if orientation is None:
        f = forces if forces is not None else contacts.attrs.get("force")
        vec = f is not None and np.ndim(f) == 2
        orientation = "force" if rule == "measured" and vec else "down"
    if orientation == "force":
        if rule != "measured" or nonlinear:
            raise InputError('orientation="force" goes with rule="measured" (the measured forces '
                             "both orient and share the weight)")
        return _force_transmission(pk, contacts, forces, wall_forces, w0, strict)
    if wall_forces is not None:
        raise InputError('wall_forces= is used with orientation="force" only')
    if orientation == "down":
        src, dst, edge_pair, sender_first = orient(pk, contacts, tol=tol)
    elif orientation == "supports":
        src, dst, edge_pair, sender_first = orient_by_supports(pk, contacts)
    else:
        raise InputError(f'orientation must be "down", "supports" or "force", got {orientation!r}')
    n = pk.n
    # canonical (sender, supporter) order, so seeded rules draw in a fixed order
    order, _ = _canonical_order(n, src, dst)
    src, dst, edge_pair, sender_first = src[order], dst[order], edge_pair[order], sender_first[order]
    report = TransmissionReport()
    rule_fn = None
    q = None
    name = rule
    if isinstance(rule, tuple) and len(rule) == 2 and rule[0] == "dirichlet":
        q = random_fractions(src, n, seed=seed, alpha=number(rule[1], "the Dirichlet parameter a of "
                                                                     "rule=('dirichlet', a)", lo=0, lo_open=True))
    elif callable(rule):
        name = getattr(rule, "__name__", "callable")
        if nonlinear:
            rule_fn = _checked(rule, 4)
        else:
            vals = np.asarray(_checked(rule, 3)(src, dst, pk), dtype=float)
            q = normalise_rows(src, _check_values(vals, src.size), n)
    elif rule == "uniform":
        q = uniform_fractions(src, n)
    elif rule == "random":
        q = random_fractions(src, n, seed=seed)
    elif rule == "balance":
        q, report.balance_failures = _balance_with_side_contacts(pk, contacts, src, dst, tol)
    elif rule == "measured":
        if forces is None:
            forces = contacts.attrs.get("force")
            if forces is None:
                raise InputError('rule="measured" needs forces (or contacts.attrs["force"])')
        q, report.negative_forces = measured_fractions(pk, contacts, src, dst, edge_pair,
                                                       sender_first, forces)
    else:
        raise InputError(f"unknown transmission rule {rule!r}; use 'uniform', 'random', "
                         "('dirichlet', a), 'balance', 'measured' or a callable")
    if q is not None:
        keep = q > 0  # an edge of T carries weight: Q[j, i] > 0
        src, dst, q = src[keep], dst[keep], q[keep]
    return Transmission(n, src, dst, q, w0=w0, packing=pk, contacts=contacts, rule=name,
                        rule_fn=rule_fn, report=report, nonlinear=nonlinear, strict=strict)


def _balance_with_side_contacts(pk, contacts, src, dst, tol):
    """Balance including horizontal contacts: they may push sideways (and so make a
    grain stable) but carry no weight along ``down``."""
    n = pk.n
    hs, hd = horizontal_pairs(pk, contacts, tol)
    all_s, all_d = np.r_[src, hs], np.r_[dst, hd]
    order, indptr = _canonical_order(n, all_s, all_d)
    q_all, failures = balance_fractions(pk, all_s[order], all_d[order], indptr)
    q = np.empty(all_s.size)
    q[order] = q_all
    q = q[: src.size]  # the oriented (downward) edges; side contacts carry ~0
    return normalise_rows(src, q, n), failures


def _checked(fn, nargs):
    try:
        params = inspect.signature(fn).parameters.values()
    except (TypeError, ValueError):
        return fn
    pos = [p for p in params if p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD)]
    var = any(p.kind == p.VAR_POSITIONAL for p in params)
    if not var and len(pos) < nargs:
        want = ("(senders, supporters, w_senders, packing)" if nargs == 4
                else "(senders, supporters, packing)")
        raise InputError(f"rule callable {getattr(fn, '__name__', fn)!r} must accept {want}")
    return fn


def _check_values(vals, e):
    if vals.shape != (e,):
        raise InputError(f"the rule returned shape {vals.shape}, expected ({e},): one value per edge")
    if not np.all(np.isfinite(vals)) or (vals.size and vals.min() < 0):
        k = int(np.flatnonzero(~(np.isfinite(vals) & (vals >= 0)))[0])
        raise InputError(f"the rule returned {vals[k]} for edge {k}; values must be finite and >= 0")
    return vals
