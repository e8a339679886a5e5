"""Static force balance from geometry: one force network balancing every grain."""

import math
import time

import numpy as np
import pandas as pd
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .._errors import GranetError, InputError
from ._conic import (ACTIVE, active_set_least_norm, active_set_newton, clarabel_solve, cone_rows,
                     dual_newton, polish)
from ._dual_cg import dual_newton_cg
from ._network import network
from ._qp2d import ROUNDS, STALL, TWO_CONTACTS, DualNewton
from ._residual import residual

__all__ = ["solve", "ForceBalanceError", "System", "system"]

METHODS = ("auto", "linear", "conic", "lp")
#: Up to this many unknowns the rank of the equations (attrs "null_dim") is computed densely.
DENSE_RANK = 3000
#: Interior-point tolerance (gap and feasibility, scaled units) and iterative refinement
#: (relative tolerance, steps) of the least-norm conic solve; the active-set step after it
#: makes the network exact.
IP_TOL = 1e-12
IP_REFINE = None


class ForceBalanceError(GranetError):
    """No force network balances the packing: some grains cannot be balanced.

    Attributes
    ----------
    table : DataFrame
        One row per grain that cannot be balanced: ``id``, ``contacts`` (its
        number of contacts, walls included), ``fx fy [fz]`` and ``m…``: the
        part of its load that no admissible network balances (the slack of
        the least-L1 relaxation, see :func:`solve`).
    """

    def __init__(self, message, table=None):
        super().__init__(message)
        self.table = table


class System:
    """The balance equations ``A x = b`` of a network, scaled by the largest load (private)."""

    def __init__(self, net, mu, rattlers="error", fixed=(), torque_free=()):
        self.net = net
        self.mu = float(mu)
        self.friction = self.mu > 0
        self.dim = net.dim
        self.m = net.m
        self.v = self.dim if self.friction else 1
        A, b, self.nr = net.matrix(self.friction)
        loads = np.linalg.norm(net.load, axis=1)
        self.scale = float(loads.max()) if loads.size and loads.max() > 0 else 1.0
        pk = net.pk
        ncont = np.bincount(net.i, minlength=pk.n) + np.bincount(net.j[net.j >= 0], minlength=pk.n)
        self.contacts = ncont
        self.fixed = np.asarray(fixed, np.int64)
        lonely = (ncont == 0) & (loads > 0)
        lonely[self.fixed] = False
        self.rattlers = np.flatnonzero(lonely) if rattlers == "ignore" else np.zeros(0, np.int64)
        if rattlers not in ("error", "ignore"):
            raise InputError(f"rattlers must be 'error' or 'ignore', got {rattlers!r}")
        keep_rows = np.ones(A.shape[0], bool)
        if self.rattlers.size or self.fixed.size:
            keep_rows.reshape(pk.n, self.nr)[np.concatenate([self.rattlers, self.fixed])] = False
        self.torque_free = np.asarray(torque_free, np.int64)
        if self.torque_free.size and self.nr > self.dim:
            keep_rows.reshape(pk.n, self.nr)[self.torque_free, self.dim:] = False
        nnz_row = np.diff(A.indptr) > 0
        empty = ~nnz_row & (b == 0)
        self.rows = np.flatnonzero(keep_rows & ~empty)
        self.A = A[self.rows]
        self.b = b[self.rows] / self.scale
        self.n_unknowns = A.shape[1]

    def grains_of_rows(self, rows):
        return np.unique(self.rows[rows] // self.nr)

    def frame(self, x):
        """The per-contact DataFrame of a scaled solution, with its residual."""
        F = self.net.table(x * self.scale, self.friction)
        return F


def system(pk, K, mu, walls=None, floor=True, loads=None, rattlers="error", fixed=None, torque_free=None):
    """Build the scaled balance equations (private; shared by solve and ensemble)."""
    if not (isinstance(mu, (int, float, np.floating)) and math.isfinite(mu) and mu >= 0):
        raise InputError(f"mu must be a finite number >= 0, got {mu!r}")
    fixed = np.zeros(0, np.int64) if fixed is None else pk.index(fixed)
    free = np.zeros(0, np.int64) if torque_free is None else pk.index(torque_free)
    net = network(pk, K, walls=walls, floor=floor, loads=loads, skip_floor=fixed)
    return System(net, mu, rattlers, fixed, free)


def solve(pk, K, mu=0.5, method="auto", *, walls=None, floor=True, loads=None, rattlers="error",
          fixed=None, torque_free=None, tol=1e-9):
    r"""A static force network balancing every grain of a packing (granet's).

    Unknowns per contact: the normal force :math:`f_n \ge 0` and the
    tangential force (a scalar in 2D, a 2-vector in the tangent plane in 3D),
    with Coulomb's :math:`|f_t| \le \mu f_n` (in 3D the exact second-order
    cone). Equations per grain: D force components and the torque (1 in 2D,
    3 in 3D; none when frictionless: central forces exert no torque) under
    its proper weight along ``pk.down`` and the optional external ``loads``.
    Walls and the floor are fixed bodies.

    Parameters
    ----------
    pk : Packing
    K : Contacts, GrainGraph or DataFrame
        The contacts: a :class:`~granet.Contacts` (its ``attrs["normal"]``
        is used when present, else the minimum-image line of centres), or a
        normal-form contacts table (:mod:`granet.io`) whose wall rows
        (``j = -1``, ``wall`` name, normal ``nx ny [nz]`` from the grain
        towards the wall, optional contact point ``cx cy [cz]``) are wall
        contacts.
    mu : float, default 0.5
        Friction coefficient; 0 = frictionless (central forces).
    method : {"auto", "linear", "conic", "lp"}
        ``"linear"`` (μ = 0 only): one sparse LU of the equilibrium matrix;
        requires a unique solution (full column rank, checked) and raises
        otherwise. ``"conic"``: the minimum-norm network, minimise
        :math:`\sum_c |f_c|^2` subject to balance and the cones, an interior
        point solve by Clarabel (exact second-order cones), then made exact
        by semismooth Newton steps on its dual (the network is the projection
        onto the cones of ``Aᵀy``, optimal by construction; active-set and
        alternating-projection polishing as fallbacks). The Newton steps run
        first from ``y = 0``, without the interior point: in 2D, where the
        cones are polyhedral, each step a sparse factorisation on a fixed
        pattern; in 3D with friction, each solved by conjugate gradients (no
        factorisation: memory linear in the contacts). The interior point is
        used only when they stall (in 2D many grains on two contacts, a
        packing near its friction limit, or an infeasible one); the network
        is the same. ``"lp"``: minimise the total normal force
        :math:`\sum_c f_n` by HiGHS (μ = 0 or 2D, where the cones are
        polyhedral); a vertex of the feasible set. ``"auto"``: ``"linear"``
        when μ = 0 and the solution is unique, else ``"conic"`` (the
        least-norm network is unique, unlike an LP vertex, and Clarabel
        handles 3D cones exactly; see README, benchmarks/forces.py).
    walls : DataFrame, optional
        More wall contacts in normal form (as in ``K``).
    floor : bool, default True
        Grains with ``pk.on_floor`` touch the floor, a plane perpendicular
        to ``pk.down``, at their lowest point along ``down`` (wall
        ``"floor"``), unless the contacts (``K`` or ``walls``) hold a floor:
        wall rows named ``floor``/``bottom``/``base``, or of a plane under the
        grain perpendicular to ``down`` (normal ``down``, whatever its name,
        e.g. a LAMMPS wall named by its fix id). A wall in the data is then
        the floor, and no grain gets a second one (a
        :class:`~granet.GranetWarning` names the ``on_floor`` grains that
        touch none of its walls).
    loads : array_like, shape (N, D), optional
        External forces on the grains, at their centres.
    rattlers : {"error", "ignore"}
        Grains without any contact: infeasible (``"error"``) or left out of
        the balance and listed in ``attrs["rattlers"]``.
    fixed : array_like of ids, optional
        Grains held in place (e.g. the wall or floor particles of a DEM,
        held by ``fix setforce 0``): fixed bodies, without balance
        equations and without floor contacts.
    torque_free : array_like of ids, optional
        Grains whose torque balance is not imposed, only their force
        balance (with friction; e.g. a DEM grain still rolling on two
        contacts in 3D, a balance that only a measure-zero geometry allows
        exactly). Listed in ``attrs["torque_free"]``; their ``residual``
        counts the force only.
    tol : float, default 1e-9
        Required balance, relative to the largest load (weight); checked.

    Returns
    -------
    DataFrame
        One row per contact: ``i``, ``j`` (external ids; ``j = -1`` for a
        wall), ``wall`` (its name, ``""`` for grain pairs), ``fn``; ``ft``
        (2D, along :math:`t = (-n_y, n_x)`) or ``ftx fty ftz`` (3D, the
        tangential vector); ``fx fy [fz]`` the force **by i on j**;
        ``nx ny [nz]`` the normal from i to j; ``cx cy [cz]`` the contact
        point. ``attrs``: ``"residual"`` (largest per-grain imbalance
        relative to the largest weight, :func:`residual`), ``"method"``,
        ``"mu"``, ``"unique"`` (True when the balance has exactly one
        solution, i.e. the network is isostatic and frictionless; False when
        there are more unknowns than independent equations; None when not
        determined), ``"null_dim"`` (dimension of the solution space of the
        balance equations, without the cones; computed for up to 3000
        unknowns, and by the linear solve), ``"n_unknowns"``, ``"n_equations"``,
        ``"rattlers"``, ``"fixed"``, ``"torque_free"``, ``"seconds"``.

    Raises
    ------
    ForceBalanceError
        When no admissible network exists; its ``table`` names the grains
        that cannot be balanced (never a least-squares answer).

    Examples
    --------
    A disk of weight 1 in a frictionless 90° V-groove: each wall pushes
    with :math:`1/\sqrt 2`.

    >>> import numpy as np, pandas as pd, granet as gn
    >>> pk = gn.Packing([[0.0, 1.0]], 1.0, weights=[1.0], floor=None)
    >>> s = np.sqrt(0.5)
    >>> walls = pd.DataFrame({"i": [0, 0], "j": [-1, -1], "wall": ["left", "right"],
    ...                       "nx": [-s, s], "ny": [-s, -s]})
    >>> F = gn.forces.solve(pk, None, mu=0, walls=walls)
    >>> F["fn"].round(6).tolist(), F.attrs["unique"]
    ([0.707107, 0.707107], True)
    """
    if method not in METHODS:
        raise InputError(f"method must be one of {METHODS}, got {method!r}")
    t0 = time.perf_counter()
    S = system(pk, K, mu, walls=walls, floor=floor, loads=loads, rattlers=rattlers, fixed=fixed,
               torque_free=torque_free)
    # scaled-row target: torques count divided by the radius in the residual
    S.tol = 0.5 * float(tol) * min(1.0, float(pk.radii.min()) if pk.n else 1.0)
    _precheck(S)
    if method == "lp" and S.friction and S.dim == 3:
        raise InputError("method='lp' needs polyhedral constraints (mu=0 or 2D); 3D Coulomb cones are "
                         "second-order cones: use method='conic'")
    unique, null_dim = None, None
    x = None
    used = method
    if method in ("auto", "linear") and not S.friction:
        x, unique, null_dim = _linear(S, strict=(method == "linear"))
        used = "linear"
    if x is None:
        if method == "linear":
            raise InputError("method='linear' is for frictionless networks (mu=0); use 'conic'")
        used = "lp" if method == "lp" else "conic"
        x = _lp(S) if used == "lp" else _least_norm_network(S)
        if S.n_unknowns <= DENSE_RANK:
            null_dim = int(S.n_unknowns - np.linalg.matrix_rank(S.A.toarray()))
            unique = null_dim == 0
        elif S.n_unknowns > S.A.shape[0]:
            unique = False  # more unknowns than equations: a family of solutions
    F = S.frame(x)
    res = residual(pk, None, F, loads=loads)
    if S.torque_free.size and S.friction:  # only their force balance is imposed
        res.loc[res.index[S.torque_free], "relative"] = res["force"].to_numpy()[S.torque_free] / \
            (float(pk.weights.max()) if pk.n and pk.weights.max() > 0 else 1.0)
    if S.rattlers.size or S.fixed.size:
        res = res.drop(index=np.concatenate([S.rattlers, S.fixed]))
    F.attrs.update({
        "residual": float(res["relative"].max()) if len(res) else 0.0,
        "method": used, "mu": S.mu, "unique": unique, "null_dim": null_dim,
        "n_unknowns": int(S.n_unknowns), "n_equations": int(S.A.shape[0]),
        "rattlers": np.asarray(pk.ids)[S.rattlers].tolist(), "fixed": int(S.fixed.size),
        "torque_free": np.asarray(pk.ids)[S.torque_free].tolist(),
        "seconds": time.perf_counter() - t0,
    })
    if not F.attrs["residual"] <= tol:
        raise GranetError(f"internal: the force network misses balance ({F.attrs['residual']:.2e} > {tol})")
    return F


def _precheck(S):
    """Grains that no network can balance for a structural reason: no contact at all."""
    loads = np.linalg.norm(S.net.load, axis=1)
    bad = np.flatnonzero((S.contacts == 0) & (loads > 0))
    bad = np.setdiff1d(bad, np.concatenate([S.rattlers, S.fixed]))
    if bad.size:
        _raise(S, bad, "has no contact", slack=S.net.load[bad] / S.scale)


def _raise(S, grains, why, slack=None, torque=None):
    pk = S.net.pk
    ids = np.asarray(pk.ids)
    d = S.dim
    tab = {"id": ids[grains], "contacts": S.contacts[grains]}
    if slack is not None:
        for k in range(d):
            tab["f" + "xyz"[k]] = slack[:, k] * S.scale
    if torque is not None:
        for k in range(torque.shape[1]):
            tab["m" + ("z" if d == 2 else "xyz"[k])] = torque[:, k] * S.scale
    table = pd.DataFrame(tab)
    shown = ", ".join(repr(v.item() if hasattr(v, "item") else v) for v in ids[grains[:10]])
    more = f" and {grains.size - 10} more" if grains.size > 10 else ""
    raise ForceBalanceError(f"{grains.size} grain(s) cannot be balanced ({why}): ids {shown}{more}; "
                            "see the error's .table", table)


def _linear(S, strict):
    """Unique frictionless solution by one sparse LU, or (None, False, null_dim) if not unique."""
    A, b = S.A.tocsc(), S.b
    e, u = A.shape
    if u > e:
        if strict:
            raise InputError(f"method='linear': {u} unknowns for {e} equations, the solution is not "
                             "unique; use method='conic'")
        return None, False, None
    try:
        if u == e:
            lu = spla.splu(A)
            x = lu.solve(b)
        else:
            lu = spla.splu((A.T @ A).tocsc())
            x = lu.solve(A.T @ b)
        d = np.abs(lu.U.diagonal())
        singular = d.size and d.min() <= 1e-13 * d.max()
    except RuntimeError:  # SuperLU: exactly singular
        singular = True
    if singular or not np.all(np.isfinite(x)):
        if strict:
            raise InputError("method='linear': the equilibrium matrix is rank deficient (the network is "
                             "not isostatic); use method='conic'")
        return None, False, None
    res = np.abs(A @ x - b).max() if b.size else 0.0
    if res > 1e-9 or (x < -ACTIVE).any():
        _diagnose(S)  # unique but unbalanceable or tensile: no admissible network
    x = np.maximum(x, 0.0)
    x = polish(A, b, x, S.m, S.dim, S.mu, False, S.tol)
    return x, True, 0


def _least_norm_network(S):
    """Minimum ‖f‖² subject to balance and the cones, exact: dual Newton from y = 0 (2D: factorised
    steps; 3D with friction: conjugate-gradient steps), else Clarabel, then made exact."""
    newton = None
    if S.dim == 2:   # polyhedral cones: semismooth Newton from y = 0, no interior point
        newton = DualNewton(S.A, S.b, S.m, S.mu, S.friction, S.tol)
        balanced = np.ones(S.net.pk.n, bool)
        balanced[np.concatenate([S.rattlers, S.fixed])] = False
        if S.friction and balanced.any() and (S.contacts[balanced] == 2).mean() > TWO_CONTACTS:
            pass   # many near-mechanisms: the cold start's steps stay short (docs/performance.md)
        else:
            x = newton.run(rounds=ROUNDS, stall=STALL)
            if x is not None:
                return x
    elif S.dim == 3 and S.friction:   # 3D: Newton on the dual by conjugate gradients, no factorisation
        x = dual_newton_cg(S.A, S.b, np.zeros(S.A.shape[0]), S.m, S.dim, S.mu, S.friction, S.tol,
                           S.rows // S.nr)
        if x is not None:
            return x
    G, kinds = cone_rows(S.m, S.dim, S.mu, S.friction, wedge_only=True)
    n = S.n_unknowns
    x, z, status = clarabel_solve(sp.identity(n, format="csc"), np.zeros(n),
                                  [(S.A, -S.b, [("zero", S.A.shape[0])]), (G, np.zeros(G.shape[0]), kinds)],
                                  dim=S.dim, tol=IP_TOL, refine=IP_REFINE, dual=True)
    if status not in ("Solved", "AlmostSolved"):
        _diagnose(S)
        raise GranetError(f"the conic solver stopped with status {status}")
    A = S.A.tocsr()
    # 2D / frictionless: the least-norm solve on the active set read off x, kept if its
    # multipliers certify it optimal (one factorisation of the smaller face system; in 3D a cone
    # contact's fixed tangential direction fails that), else Newton on the dual
    exact = None
    if newton is not None:   # 2D: the same Newton from the interior point's multipliers
        exact = newton.run(z[:A.shape[0]], rounds=25)
    if exact is None and (S.dim == 2 or not S.friction):
        exact = active_set_least_norm(A, S.b, x, S.m, S.dim, S.mu, S.friction, S.tol, certify=True)
    if exact is None:
        exact = dual_newton(A, S.b, z[:A.shape[0]], S.m, S.dim, S.mu, S.friction, S.tol)
    if exact is not None:
        return exact
    exact = active_set_least_norm(A, S.b, x, S.m, S.dim, S.mu, S.friction, S.tol)
    if exact is None:
        exact = active_set_newton(A, S.b, x, S.m, S.dim, S.mu, S.friction, S.tol)
    return exact if exact is not None else _polished(S, x)


def _polished(S, x):
    try:
        return polish(S.A.tocsr(), S.b, x, S.m, S.dim, S.mu, S.friction, S.tol)
    except GranetError:
        _diagnose(S)
        raise


def _lp(S):
    """Minimum total normal force by HiGHS (polyhedral constraints only)."""
    from scipy.optimize import linprog

    v, m = S.v, S.m
    c = np.zeros(S.n_unknowns)
    c[::v] = 1.0
    bounds = np.full((S.n_unknowns, 2), np.nan)
    bounds[:, 0], bounds[:, 1] = -np.inf, np.inf
    bounds[::v, 0] = 0.0
    A_ub = b_ub = None
    if S.friction:
        G, _ = cone_rows(m, 2, S.mu, True)
        keep = np.ones(G.shape[0], bool)
        keep[::3] = False  # f_n >= 0 is a bound
        A_ub, b_ub = -G[keep], np.zeros(int(keep.sum()))
    r = linprog(c, A_ub=A_ub, b_ub=b_ub, A_eq=S.A, b_eq=S.b, bounds=bounds, method="highs")
    if r.status == 2:
        _diagnose(S)
    if r.status != 0:
        raise GranetError(f"HiGHS stopped: {r.message}")
    return _polished(S, r.x)


def _diagnose(S):
    """Raise ForceBalanceError naming the grains left unbalanced by the least-L1 relaxation.

    Minimise ``Σ |s|`` over ``A x + s = b`` with ``x`` admissible: the grains
    whose rows need slack cannot be balanced together with the others (a
    documented choice: among several such sets, the one needing the least
    total slack).
    """
    e, n = S.A.shape
    G, kinds = cone_rows(S.m, S.dim, S.mu, S.friction)
    I = sp.identity(e, format="csr")
    Aeq = sp.hstack([S.A, I, -I]).tocsr()
    Gx = sp.hstack([G, sp.csr_matrix((G.shape[0], 2 * e))]).tocsr()
    Gs = sp.hstack([sp.csr_matrix((2 * e, n)), sp.identity(2 * e, format="csr")]).tocsr()
    q = np.concatenate([np.zeros(n), np.ones(2 * e)])
    P = sp.block_diag([1e-6 * sp.identity(n), sp.csr_matrix((2 * e, 2 * e))]).tocsc()
    z, status = clarabel_solve(P, q, [(Aeq, -S.b, [("zero", e)]), (Gx, np.zeros(G.shape[0]), kinds),
                                      (Gs, np.zeros(2 * e), [("nonneg", 2 * e)])], dim=S.dim)
    s = z[n:n + e] - z[n + e:]
    bad_rows = np.flatnonzero(np.abs(s) > 1e-7)
    pk = S.net.pk
    if not bad_rows.size:
        raise ForceBalanceError("no admissible force network found, but the relaxation names no grain "
                                f"(solver status {status})")
    grains = S.grains_of_rows(bad_rows)
    full = np.zeros(pk.n * S.nr)
    full[S.rows] = s
    full = full.reshape(pk.n, S.nr)[grains]
    _raise(S, grains, "no admissible contact forces balance them",
           slack=full[:, :S.dim], torque=full[:, S.dim:] if S.nr > S.dim else None)
