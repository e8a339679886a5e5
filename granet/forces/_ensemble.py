"""The force-network ensemble: uniform samples of every admissible force network (billiard walk
or hit-and-run, several chains, ESS and R-hat)."""

import time
import warnings

import numpy as np
import pandas as pd
import scipy.sparse as sp

from .._errors import GranetWarning, InputError
from .._validate import rng as as_rng
from ._conic import CONE_TOL, clarabel_solve, cone_rows
from ._solve import system
from ._walks import billiard_block
from . import _chains

__all__ = ["ensemble", "ForceEnsemble"]

#: Dense null-space bases above this many unknowns would not fit the purpose (small packings).
MAX_UNKNOWNS = 6000


class ForceEnsemble:
    r"""Samples of the force-network ensemble and their chain diagnostics.

    Attributes
    ----------
    fn : ndarray, shape (S, M)
        Normal force of each contact in each sample (contacts in the order
        of :attr:`contacts`), chain after chain.
    chain : ndarray of int, shape (S,)
        The chain of each sample.
    ft : ndarray, shape (S, M) (2D) or (S, M, 3) (3D), or None
        Tangential force (2D: along :math:`t = (-n_y, n_x)`; 3D: the
        vector); None when frictionless.
    contacts : DataFrame
        Per contact: ``i``, ``j``, ``wall``; ``mean`` and ``var`` of f_n over
        the samples; ``se`` the standard error of the mean by batch means
        (20 batches); ``ess`` the multi-chain effective sample size of f_n
        (Geyer's initial monotone sequence; all chains cut to the shortest),
        ``tau`` = S / ess (in samples), ``rhat`` the split R-hat of f_n;
        ``forced`` (f_n = 0 in every admissible network).
    diagnostics : dict
        ``dim`` (dimension of the sampled set), ``walk``, ``chains``,
        ``burn_in`` (per chain) and ``thin`` (in steps: flights or chords),
        ``samples``, ``steps`` (all chains), ``forced`` (contacts fixed at
        0), ``adapted``, ``tau_pilot`` (the pilot's largest autocorrelation
        time, in steps), ``margin`` (interior margin of the starting point,
        relative to the largest weight), ``tau_max``, ``ess_min``,
        ``ess_median`` and ``rhat_max`` (over the contacts that move),
        ``reflections`` (mean per flight; 0 for hit-and-run), ``rejected``
        (flights over the reflection cap), ``residual`` (largest balance
        error of any sample, relative to the largest weight), ``violation``
        (largest f_n < 0 or Coulomb excess of any sample, same units; 0 when
        all satisfy them), ``seconds``, ``setup_seconds`` (before the chains
        start), ``samples_per_second``.
    """

    def __init__(self, S, X, diagnostics, forced, chain=None):
        self._S = S
        v = S.v
        X = X.reshape(X.shape[0], S.m, v) * S.scale
        self._X = X
        self.fn = X[:, :, 0]
        if not S.friction:
            self.ft = None
        elif S.dim == 2:
            self.ft = X[:, :, 1]
        else:
            self.ft = np.einsum("smk,mkd->smd", X[:, :, 1:], S.net.tangents)
        n = self.fn.shape[0]
        self.chain = np.zeros(n, np.int64) if chain is None else np.asarray(chain, np.int64)
        self.diagnostics = diagnostics
        base = S.frame(np.zeros(S.m * v))[["i", "j", "wall"]]
        fn = self.fn
        per = self._per_chain(fn)
        ess = _chains.ess(per)
        base["mean"] = fn.mean(axis=0)
        base["var"] = fn.var(axis=0, ddof=1) if n > 1 else np.zeros(S.m)
        base["se"] = batch_means_se(fn)
        base["ess"] = ess
        base["tau"] = n / ess
        base["rhat"] = _chains.rhat(per)
        base["forced"] = forced
        self.contacts = base
        # contacts that move (a constant's variance is a rounding error of its mean, ~1e-30)
        top = float(np.abs(fn).max()) if fn.size else 0.0
        moving = ~forced & (np.sqrt(base["var"].to_numpy()) > 1e-9 * top)
        self._moving = bool(moving.any())
        rh = base["rhat"].to_numpy()[moving]
        diagnostics.update({
            "tau_max": float((n / ess[moving]).max()) if moving.any() else 1.0,
            "ess_min": float(ess[moving].min()) if moving.any() else float(n),
            "ess_median": float(np.median(ess[moving])) if moving.any() else float(n),
            "rhat_max": float(rh.max()) if moving.any() and np.isfinite(rh).all() else
            (1.0 if not moving.any() else float("nan")),
        })

    def _per_chain(self, x):
        """(chains, draws, ...) of ``x`` (S, ...): each chain's draws, cut to the shortest chain."""
        ids, counts = np.unique(self.chain, return_counts=True)
        n = int(counts.min())
        return np.stack([x[self.chain == c][:n] for c in ids])

    def _warn(self, min_ess, max_rhat):
        d = self.diagnostics
        bad = []
        if not self._moving:   # a single network (dim 0): nothing to mix
            return
        if min_ess and d["ess_min"] < min_ess:
            bad.append(f"the least effective sample size over the contacts' f_n is {d['ess_min']:.0f} "
                       f"(< {min_ess})")
        if max_rhat and np.isfinite(d["rhat_max"]) and d["rhat_max"] > max_rhat:
            bad.append(f"the largest split R-hat over the contacts' f_n is {d['rhat_max']:.3f} "
                       f"(> {max_rhat}) across {d['chains']} chains")
        if bad:
            warnings.warn("ensemble: the chain may not have mixed: " + "; ".join(bad) + " (take more "
                          "samples, a longer thin or burn_in)", GranetWarning, stacklevel=3)

    def __len__(self):
        return self.fn.shape[0]

    def __repr__(self):
        d = self.diagnostics
        return (f"<ForceEnsemble {len(self)} samples of {self.fn.shape[1]} contacts, dim {d['dim']}, "
                f"min ESS {d['ess_min']:.0f}>")

    def network(self, k):
        """Sample ``k`` as a per-contact DataFrame with the columns of :func:`solve`."""
        F = self._S.frame(self._X[k].ravel() / self._S.scale)
        F.attrs.update({"method": "ensemble", "sample": int(k), "mu": self._S.mu})
        return F

    def autocorrelation(self, max_lag=50):
        """(max_lag + 1, M) normalised autocorrelation of each contact's f_n along the chain."""
        return _acf(self._per_chain(self.fn).transpose(1, 0, 2)).mean(axis=1)[: max_lag + 1]

    def pdf(self, bins=40):
        r"""Histogram of :math:`f_n / \langle f_n \rangle` over contacts and samples.

        Each contact is normalised by its ensemble mean (forced contacts are
        left out). Returns a DataFrame ``f`` (bin centre), ``p`` (density).
        """
        keep = ~self.contacts["forced"].to_numpy() & (self.contacts["mean"].to_numpy() > 0)
        f = (self.fn[:, keep] / self.contacts["mean"].to_numpy()[keep]).ravel()
        p, edges = np.histogram(f, bins=bins, density=True)
        return pd.DataFrame({"f": 0.5 * (edges[1:] + edges[:-1]), "p": p})


def _acf(x):
    n = x.shape[0]
    y = x - x.mean(axis=0)
    f = np.fft.rfft(y, n=2 * n, axis=0)
    ac = np.fft.irfft(f * np.conj(f), axis=0)[:n]
    var = ac[0].copy()
    var[var == 0] = 1.0
    return ac / var


def batch_means_se(x, batches=20):
    """Standard error of each column's mean by non-overlapping batch means."""
    n = x.shape[0]
    if n < 2 * batches:
        return np.full(x.shape[1], np.nan)
    size = n // batches
    means = x[: size * batches].reshape(batches, size, -1).mean(axis=1)
    return means.std(axis=0, ddof=1) / np.sqrt(batches)


def ensemble(pk, K, mu=0.5, samples=1000, seed=0, *, burn_in=None, thin=None, adapt=True, walls=None,
             floor=True, loads=None, fmax=None, rattlers="error", fixed=None, walk=None, chains=4,
             flight=10.0, min_ess=100, max_rhat=1.01):
    r"""Uniform samples of all force networks balancing a fixed contact geometry.

    The force-network ensemble of Snoeijer, Vlugt, van Hecke & van Saarloos
    (PRL 92, 054302, 2004): the geometry is fixed, and every network that
    satisfies the balance equations of :func:`solve` (force and torque per
    grain, f_n ≥ 0, Coulomb's cone |f_t| ≤ μ f_n) is equally likely, i.e.
    the uniform (Lebesgue) measure on that convex set within the affine
    space of solutions of the balance equations.

    The chains run in an orthonormal basis of the null space of the
    equilibrium matrix (dense SVD), in ``chains`` independent copies (chain 0
    from the max-margin network — the largest common distance from f_n = 0
    and from the cones, by Clarabel —, the others from points halfway from it
    to the boundary along random directions, so that R-hat can see a chain
    that has not forgotten its start). Two walks:

    - ``"billiard"`` (default where every constraint is a flat facet: 2D, or
      frictionless): reflective Hamiltonian Monte Carlo for the uniform law
      (the billiard walk of Gryazina & Polyak, Autom. Remote Control 75,
      2014; reflective HMC, Chalkis et al., ACM TOMS 49, 2023): a momentum
      drawn from N(0, I), a travel time uniform on [0, ``flight``], the
      straight flight reflected specularly at every facet it meets; volume
      preserving and reversible, so the uniform law is exact (a flight
      needing more than 100·dim + 1000 reflections is rejected, the chain
      stays put). It runs compiled (numba), in rounded coordinates ``z = B w``
      shared by the chains: ``B`` is the Cholesky factor of the pooled
      covariance of all chains (each centred on its own mean) over the
      first eighth, the second eighth and the second quarter of the
      burn-in, fixed from then on (``adapt``; before that a multiple of the
      identity scaled by the chords through the start). One step is one
      flight.
    - ``"hit-and-run"`` (Smith 1984; the only walk for 3D Coulomb cones):
      a random direction, the chord of the set along it (linear bounds; in
      3D the exact quadratic bounds of the second-order cones), a uniform
      point on the chord; directions ``B u`` with ``B`` adapted per chain
      on the same schedule (granet's choice; any fixed symmetric direction
      law leaves the uniform measure invariant). One step is one chord.

    The second half of the burn-in is a pilot: its autocorrelation time of
    f_n (largest over the contacts, multi-chain estimate, in steps) sets the
    default thinning. Measured by ``benchmarks/force_ensemble.py`` on a
    60-grain 2D deposition (μ = 1, 48 dimensions), where hit-and-run is
    slowed by the set's narrow corners (autocorrelation time ~6600 steps):
    the billiard walk decorrelates in 1-2 flights of ~60 reflections, about
    1000 times the least per-contact effective samples per second (see
    docs/performance.md).
    Contacts with f_n = 0 in every admissible network are found first
    (least-slack relaxations) and fixed; an unbounded set (a self-stress
    that grows freely, e.g. a wedge) is refused unless ``fmax`` caps every
    f_n.

    Diagnostics (Vehtari, Gelman, Simpson, Carpenter & Bürkner, Bayesian
    Analysis 16, 2021, on raw values): per contact, the multi-chain
    effective sample size of f_n with Geyer's initial monotone sequence, and
    the split R-hat; a :class:`~granet.GranetWarning` when the largest R-hat
    exceeds ``max_rhat`` or the least ESS is below ``min_ess`` (their
    recommended 1.01 and 100: a few hundred samples per chain are needed
    for either to be trusted).

    Parameters
    ----------
    pk, K, mu, walls, floor, loads, rattlers, fixed
        As in :func:`solve`.
    samples : int, default 1000
        Number of networks returned.
    seed : int or Generator, default 0
    burn_in : int, optional
        Steps of each chain discarded first (adaptation and pilot). Default:
        billiard ``max(250, ⌈max(4000, 16 · dim) / chains⌉)`` flights;
        hit-and-run ``max(400, 50 · dim²)`` chords.
    thin : int, optional
        Steps between returned samples. Default: the pilot's largest
        autocorrelation time, rounded up (at most ``10 · dim`` flights or
        ``50 · dim`` chords).
    adapt : bool, default True
        Adapt the rounding to the set's covariance during the burn-in
        (False: the initial metric throughout; for hit-and-run, isotropic
        directions, plain hit-and-run).
    fmax : float, optional
        Upper bound on every normal force (in force units).
    walk : {"billiard", "hit-and-run"}, optional
        Default ``"billiard"`` when every constraint is linear, else
        ``"hit-and-run"`` (3D with friction); ``"billiard"`` on 3D cones
        raises InputError.
    chains : int, default 4
        Independent chains; ``samples`` is split among them (the first
        ``samples % chains`` get one more), returned chain after chain.
    flight : float, default 10.0
        Longest travel time of a billiard flight, in the rounded coordinates
        (where the set's covariance is about the identity and a momentum
        has length about √dim).
    min_ess, max_rhat : float, default 100, 1.01
        Thresholds of the mixing warning (0 switches either off).

    Returns
    -------
    ForceEnsemble

    Raises
    ------
    ForceBalanceError
        When no admissible network exists (as :func:`solve`).
    InputError
        When the set is unbounded and ``fmax`` is not given, or a contact is
        pinned to its Coulomb cone with f_n > 0 in every network (a
        lower-dimensional set this sampler does not handle), or the network
        has more than 6000 unknowns.

    Examples
    --------
    A disk of weight 1 resting on two stacked floor contacts (the same point
    and normal) without friction: :math:`f_1 + f_2 = 1`, so f_1 is uniform
    on [0, 1].

    >>> import pandas as pd, granet as gn
    >>> pk = gn.Packing([[0.0, 1.0]], 1.0, weights=[1.0], floor=None)
    >>> walls = pd.DataFrame({"i": [0, 0], "j": [-1, -1], "wall": ["a", "b"],
    ...                       "nx": [0.0, 0.0], "ny": [-1.0, -1.0]})
    >>> S = gn.forces.ensemble(pk, None, mu=0, walls=walls, samples=2000, seed=1)
    >>> S.diagnostics["dim"], round(float(S.fn[:, 0].mean()), 1)
    (1, 0.5)
    """
    samples = int(samples)
    if samples < 1:
        raise InputError(f"samples must be >= 1, got {samples}")
    chains = int(chains)
    if chains < 1:
        raise InputError(f"chains must be >= 1, got {chains}")
    if not (np.isfinite(flight) and flight > 0):
        raise InputError(f"flight must be a finite number > 0, got {flight!r}")
    chains = min(chains, samples)
    t0 = time.perf_counter()
    S = system(pk, K, mu, walls=walls, floor=floor, loads=loads, rattlers=rattlers, fixed=fixed)
    if S.n_unknowns > MAX_UNKNOWNS:
        raise InputError(f"ensemble: {S.n_unknowns} unknowns; the dense null-space sampler takes at most "
                         f"{MAX_UNKNOWNS} (a few hundred grains)")
    cap = None if fmax is None else float(fmax) / S.scale
    if cap is not None and not cap > 0:
        raise InputError(f"fmax must be > 0, got {fmax!r}")
    lin, soc = _constraints(S, cap)
    walk = _walk_name(walk, soc)
    forced = _forced(S, lin, soc)
    x0, margin = _interior(S, lin, soc, forced)
    if cap is None:
        _check_bounded(S, forced)
    free_cols = np.flatnonzero(np.repeat(~forced, S.v))
    A = S.A[:, free_cols].toarray()
    x0f = x0[free_cols]
    U, sv, Vt = np.linalg.svd(A, full_matrices=True)
    rank = int((sv > sv.max() * max(A.shape) * np.finfo(float).eps).sum()) if sv.size else 0
    N = Vt[rank:].T
    if rank:  # project the start exactly onto the equations
        r = S.b - A @ x0f
        x0f = x0f + Vt[:rank].T @ ((U[:, :rank].T @ r) / sv[:rank])
    k = N.shape[1]
    t_setup = time.perf_counter() - t0
    if burn_in is None:
        burn_in = max(400, 50 * k * k) if walk == "hit-and-run" else _billiard_burn_in(k, chains)
    burn_in = int(burn_in)
    if (thin is not None and int(thin) < 1) or burn_in < 0:
        raise InputError(f"thin must be >= 1 and burn_in >= 0, got {thin}, {burn_in}")
    gens = _spawn(seed, chains)
    sub = _Chord(S, lin, soc, forced, free_cols)
    fn_cols = np.flatnonzero(free_cols % S.v == 0)
    starts = _starts(x0f, N, sub, gens[0], chains)
    per = [samples // chains + (c < samples % chains) for c in range(chains)]
    if walk == "billiard":
        run = _Billiard(starts, x0f, N, sub, gens, flight)
    else:
        run = _Chains([_HitAndRun(s, N, sub, g) for s, g in zip(starts, gens)], x0f)
    pilot = run.burn(burn_in, adapt=adapt)                       # (chains, recorded steps, k)
    if k and pilot.shape[1] >= 4:
        fp = pilot @ N[fn_cols].T
        tau_pilot = float((fp.shape[0] * fp.shape[1] / _chains.ess(fp)).max()) * run.stride
    else:
        tau_pilot = 1.0
    cap_thin = 50 * max(k, 1) if walk == "hit-and-run" else 10 * max(k, 1)
    thin = int(min(max(1, np.ceil(tau_pilot)), cap_thin)) if thin is None else int(thin)
    Xf = np.concatenate([run.sample(c, n, thin) for c, n in enumerate(per)])
    chain = np.repeat(np.arange(chains), per)
    X = np.zeros((samples, S.n_unknowns))
    X[:, free_cols] = Xf
    res = float(np.abs(Xf @ A.T - S.b).max()) if S.b.size else 0.0
    viol = _violation(S, X, cap)
    secs = time.perf_counter() - t0
    steps = burn_in * chains + samples * thin
    diag = {"dim": k, "walk": walk, "chains": chains, "burn_in": burn_in, "thin": thin, "samples": samples,
            "adapted": bool(adapt), "tau_pilot": tau_pilot, "steps": steps, "forced": int(forced.sum()),
            "margin": margin, "residual": res, "violation": viol, "seconds": secs, "setup_seconds": t_setup,
            "samples_per_second": samples / secs}
    diag.update(run.stats())
    out = ForceEnsemble(S, X, diag, forced, chain=chain)
    out._warn(min_ess, max_rhat)
    return out


def _walk_name(walk, soc):
    if walk is None:
        return "hit-and-run" if soc else "billiard"
    if walk not in ("billiard", "hit-and-run"):
        raise InputError(f"walk must be 'billiard' or 'hit-and-run', got {walk!r}")
    if walk == "billiard" and soc:
        raise InputError("walk='billiard' reflects at flat facets only; 3D Coulomb cones (mu > 0 in 3D) "
                         "need walk='hit-and-run'")
    return walk


def _billiard_burn_in(k, chains):
    """Default burn-in of each billiard chain, in flights: ~4000 flights over all chains at 48
    dimensions, ~8000 at 500 (enough to estimate the covariance the walk is rounded by)."""
    return int(max(250, np.ceil(max(4000, 16 * k) / chains)))


def _spawn(seed, chains):
    """One generator per chain, all from ``seed``."""
    gen = as_rng(seed)
    if chains == 1:
        return [gen]
    return [np.random.default_rng(s) for s in gen.integers(0, 2**63 - 1, size=chains)]


def _starts(x0f, N, sub, gen, chains):
    """Chain 0 at the max-margin network, the others halfway from it to the boundary along
    random directions (dispersed starts, so that R-hat can see a chain that has not mixed)."""
    out = [x0f.copy()]
    k = N.shape[1]
    for _ in range(chains - 1):
        if not k:
            out.append(x0f.copy())
            continue
        u = gen.standard_normal(k)
        d = N @ (u / np.linalg.norm(u))
        lo, hi = sub(x0f, d)
        out.append(x0f + 0.5 * (hi if np.isfinite(hi) else 0.0) * d)
    return out


def _constraints(S, cap):
    """Linear rows (G, h: G x + h ≥ 0) and, in 3D with friction, the cone rows (μ f_n, f_t)."""
    m, v = S.m, S.v
    if S.friction and S.dim == 3:
        G = sp.csr_matrix((np.ones(m), (np.arange(m), np.arange(m) * v)), shape=(m, m * v))
        soc = True
    else:
        G, _ = cone_rows(m, S.dim, S.mu, S.friction)
        soc = False
    h = np.zeros(G.shape[0])
    if cap is not None:
        Gc = sp.csr_matrix((-np.ones(m), (np.arange(m), np.arange(m) * v)), shape=(m, m * v))
        G = sp.vstack([G, Gc]).tocsr()
        h = np.concatenate([h, np.full(m, cap)])
    return (G, h), soc


def _contact_of_rows(S, G):
    """Contact of each linear row (by its first nonzero column)."""
    G = G.tocsr()
    return G.indices[G.indptr[:-1]] // S.v


def _margin_problem(S, lin, soc, forced, weights):
    """Maximise Σ_c weights_c y_c with margins y_c ≥ 0 per group (y ≤ 1): returns (x, y, status).

    ``weights`` is (Y, M) boolean: which contacts share margin y_k. Every
    constraint row of a contact in group k is shifted by y_k (in 3D the cone
    by (μ f_n − y, f_t) ∈ SOC).
    """
    G, h = lin
    n = S.n_unknowns
    ny = weights.shape[0]
    row_c = _contact_of_rows(S, G)
    W = sp.csr_matrix(weights.T.astype(float))      # (M, Y)
    Gy = -W[row_c]                                   # row shifted by -y of its contact's group
    blocks = [(sp.hstack([S.A, sp.csr_matrix((S.A.shape[0], ny))]).tocsr(), -S.b, [("zero", S.A.shape[0])]),
              (sp.hstack([G, Gy]).tocsr(), h, [("nonneg", G.shape[0])])]
    if soc:
        m, v = S.m, S.v
        r = np.arange(3 * m).reshape(m, 3)
        c = np.arange(m) * v
        Gs = sp.csr_matrix((np.concatenate([np.full(m, S.mu), np.ones(m), np.ones(m)]),
                            (np.concatenate([r[:, 0], r[:, 1], r[:, 2]]),
                             np.concatenate([c, c + 1, c + 2]))), shape=(3 * m, n))
        pick = sp.csr_matrix((np.ones(m), (r[:, 0], np.arange(m))), shape=(3 * m, m))
        Ys = -(pick @ W)
        blocks.append((sp.hstack([Gs, Ys]).tocsr(), np.zeros(3 * m), [("soc", 3, m)]))
    fz = np.flatnonzero(np.repeat(forced, S.v))
    if fz.size:
        E = sp.csr_matrix((np.ones(fz.size), (np.arange(fz.size), fz)), shape=(fz.size, n + ny))
        blocks.append((E, np.zeros(fz.size), [("zero", fz.size)]))
    Ycap = sp.hstack([sp.csr_matrix((ny, n)), -sp.identity(ny)]).tocsr()
    blocks.append((Ycap, np.ones(ny), [("nonneg", ny)]))
    q = np.concatenate([np.zeros(n), -weights.sum(axis=1).astype(float)])
    z, status = clarabel_solve(None, q, blocks, tol=1e-9)
    return z[:n], z[n:], status


def _forced(S, lin, soc):
    """Contacts whose f_n is 0 in every admissible network (iterated least-slack relaxations)."""
    m = S.m
    undecided = np.ones(m, bool)
    forced = np.zeros(m, bool)
    if not m:
        return forced
    x, y, status = _margin_problem(S, lin, soc, forced, np.ones((1, m), bool))
    if status in ("Solved", "AlmostSolved") and y[0] > 1e-7:
        return forced  # one network is strictly inside every constraint: nothing is forced
    for _ in range(m + 1):
        x, y, status = _margin_problem(S, lin, soc, forced, _one_each(undecided))
        if status not in ("Solved", "AlmostSolved"):
            from ._solve import _diagnose
            _diagnose(S)
            raise InputError(f"ensemble: the margin problem stopped with status {status}")
        got = np.zeros(m, bool)
        got[undecided] = y > 1e-7
        if not got.any():
            forced = undecided
            break
        undecided &= ~got
        if not undecided.any():
            break
    if forced.any():
        fn = _max_fn(S, lin, soc, forced)
        if fn > 1e-7:
            raise InputError("ensemble: some contacts are pinned to their Coulomb cone with f_n > 0 in "
                             "every admissible network; this sampler needs a full-dimensional set")
    return forced


def _one_each(undecided):
    """One margin variable per undecided contact."""
    idx = np.flatnonzero(undecided)
    w = np.zeros((idx.size, undecided.size), bool)
    w[np.arange(idx.size), idx] = True
    return w


def _max_fn(S, lin, soc, group):
    """max Σ_{c ∈ group} f_n over admissible networks (capped at 1 per contact)."""
    G, h = lin
    n = S.n_unknowns
    cols = np.flatnonzero(group) * S.v
    q = np.zeros(n)
    q[cols] = -1.0
    m = S.m
    blocks = [(S.A, -S.b, [("zero", S.A.shape[0])]), (G, h, [("nonneg", G.shape[0])]),
              (sp.csr_matrix((-np.ones(cols.size), (np.arange(cols.size), cols)), shape=(cols.size, n)),
               np.ones(cols.size), [("nonneg", cols.size)])]
    if soc:
        Gs, kinds = cone_rows(m, S.dim, S.mu, True)
        blocks.append((Gs, np.zeros(Gs.shape[0]), kinds))
    z, status = clarabel_solve(None, q, blocks, tol=1e-9)
    return float(z[cols].sum())


def _interior(S, lin, soc, forced):
    """The max-margin admissible network among the free contacts: (x, margin)."""
    group = (~forced)[None, :]
    x, y, status = _margin_problem(S, lin, soc, forced, group)
    if status not in ("Solved", "AlmostSolved") or not (y[0] > 1e-9 or not group.any()):
        raise InputError(f"ensemble: found no interior starting network (status {status})")
    x = np.array(x)
    x[np.repeat(forced, S.v)] = 0.0
    return x, float(y[0]) if y.size else 0.0


def _check_bounded(S, forced):
    """Refuse a set that contains a ray: max Σ f_n over A d = 0, d in the cones, Σ f_n ≤ 1."""
    n = S.n_unknowns
    m, v = S.m, S.v
    G, kinds = cone_rows(m, S.dim, S.mu, S.friction)
    q = np.zeros(n)
    q[::v] = -1.0
    tot = sp.csr_matrix(-q[None, :])
    blocks = [(S.A, np.zeros(S.A.shape[0]), [("zero", S.A.shape[0])]),
              (G, np.zeros(G.shape[0]), kinds), (-tot, np.ones(1), [("nonneg", 1)])]
    fz = np.flatnonzero(np.repeat(forced, v))
    if fz.size:
        blocks.append((sp.csr_matrix((np.ones(fz.size), (np.arange(fz.size), fz)), shape=(fz.size, n)),
                       np.zeros(fz.size), [("zero", fz.size)]))
    z, status = clarabel_solve(None, q, blocks, tol=1e-9)
    if float(-q @ z) > 1e-6:
        c = int(np.argmax(z[::v]))
        ids = np.asarray(S.net.pk.ids)
        jj = S.net.j[c]
        other = "a wall" if jj < 0 else f"grain {ids[jj]!r}"
        raise InputError("ensemble: the admissible forces are unbounded (a self-stress can grow without "
                         f"limit, e.g. at the contact of grain {ids[S.net.i[c]]!r} with {other}); "
                         "pass fmax= to cap the normal forces")


class _Chord:
    """The chord of the admissible set through x along d (free unknowns only)."""

    def __init__(self, S, lin, soc, forced, free_cols):
        G, h = lin
        self.G = G[:, free_cols].tocsr()
        live = np.diff(self.G.indptr) > 0
        self.G, self.h = self.G[live], h[live]
        self.soc = soc
        self.mu2 = S.mu ** 2
        self.v = S.v
        self.mf = int((~forced).sum())

    def __call__(self, x, d):
        g0 = self.G @ x + self.h
        g1 = self.G @ d
        with np.errstate(divide="ignore", invalid="ignore"):
            t = -g0 / g1
        lo = np.max(t[g1 > 0], initial=-np.inf)
        hi = np.min(t[g1 < 0], initial=np.inf)
        if self.soc:
            X = x.reshape(self.mf, 3)
            D = d.reshape(self.mf, 3)
            a = self.mu2 * D[:, 0] ** 2 - (D[:, 1:] ** 2).sum(axis=1)
            b = 2.0 * (self.mu2 * X[:, 0] * D[:, 0] - (X[:, 1:] * D[:, 1:]).sum(axis=1))
            c = np.maximum(self.mu2 * X[:, 0] ** 2 - (X[:, 1:] ** 2).sum(axis=1), 0.0)
            disc = b * b - 4.0 * a * c
            real = disc > 0
            sq = np.sqrt(np.where(real, disc, 0.0))
            qq = -0.5 * (b + np.where(b >= 0, sq, -sq))
            with np.errstate(divide="ignore", invalid="ignore"):
                r1 = np.where(a != 0, qq / a, np.inf)
                r2 = np.where(qq != 0, c / qq, np.inf)
            rlo, rhi = np.minimum(r1, r2), np.maximum(r1, r2)
            neg = a < 0                      # the chord stays between the two roots
            lo = max(lo, np.max(rlo[neg], initial=-np.inf))
            hi = min(hi, np.min(rhi[neg], initial=np.inf))
            pos = (a > 0) & real             # the line meets the double cone's other nappe
            hi = min(hi, np.min(rlo[pos & (rlo >= 0)], initial=np.inf))
            lo = max(lo, np.max(rhi[pos & (rhi <= 0)], initial=-np.inf))
            lin0 = (a == 0) & (b != 0)
            with np.errstate(divide="ignore", invalid="ignore"):
                tl = -c / b
            hi = min(hi, np.min(tl[lin0 & (b < 0)], initial=np.inf))
            lo = max(lo, np.max(tl[lin0 & (b > 0)], initial=-np.inf))
        return min(lo, 0.0), max(hi, 0.0)


class _HitAndRun:
    """Hit-and-run in the span of ``N`` from ``x0`` (private).

    Directions are ``N B u`` with ``u`` uniform on the sphere; ``B`` is the
    identity until :meth:`burn` adapts it: the Cholesky factor of the
    covariance of the chain's null-space coordinates over the burn-in's
    first eighth, then the second eighth, then the second quarter, each
    estimated with the previous metric (regularised by 1e-6 of its trace), an
    affine change of variables that makes the set roughly isotropic, so that
    hit-and-run mixes in far fewer steps on elongated polytopes. ``B`` is
    fixed from half the burn-in on; with a fixed symmetric direction law the
    chain is reversible with respect to the uniform measure, so the samples
    after the burn-in are exact.
    """

    def __init__(self, x0, N, chord, gen):
        self.x0, self.N, self.chord, self.gen = x0, N, chord, gen
        self.k = N.shape[1]
        self.B = np.eye(self.k)
        self.z = np.zeros(self.k)
        self.x = x0.copy()
        self.steps = 0
        # linear constraints only: track the slacks g = G x + h in null-space coordinates
        self.linear = not chord.soc
        if self.linear:
            self.GN = np.asarray(chord.G @ N)
            self.g = chord.G @ x0 + chord.h

    def _draws(self):
        """Blocks of random numbers (one generator call per 1024 steps)."""
        if not getattr(self, "_left", 0):
            self._u = self.gen.standard_normal((1024, self.k))
            self._r = self.gen.random(1024)
            self._left = 1024
        self._left -= 1
        return self._u[self._left], self._r[self._left]

    def _step(self):
        u, r = self._draws()
        dz = self.B @ (u / np.sqrt(u @ u))
        if self.linear:
            gd = self.GN @ dz
            up, down = gd > 0, gd < 0
            lo = min(float(np.max(-self.g[up] / gd[up], initial=-np.inf)), 0.0)
            hi = max(float(np.min(-self.g[down] / gd[down], initial=np.inf)), 0.0)
        else:
            d = self.N @ dz
            lo, hi = self.chord(self.x, d)
        if not (np.isfinite(lo) and np.isfinite(hi)):
            raise InputError("ensemble: an unbounded chord; pass fmax= to cap the normal forces")
        t = lo + r * (hi - lo)
        self.z += t * dz
        self.steps += 1
        # recomputed from the coordinates now and then: no drift off the balance equations
        exact = self.steps % 500 == 0
        if self.linear:
            self.g = self.chord.G @ (self.x0 + self.N @ self.z) + self.chord.h if exact else self.g + t * gd
        else:
            self.x = self.x0 + self.N @ self.z if exact else self.x + t * d

    def position(self):
        return self.x0 + self.N @ self.z if self.linear else self.x

    def burn(self, steps, adapt=True, stride=1):
        """Run ``steps`` steps, adapting ``B``; returns the coordinates of the second half (the
        pilot), every ``stride``-th step (the covariance is estimated from those too)."""
        k = self.k
        trace = np.empty((steps // stride, k))
        stops = (steps // 8, steps // 4, steps // 2) if adapt and k and steps >= 16 * k * stride else ()
        start = 0
        for s in range(steps):
            if k:
                self._step()
            if (s + 1) % stride == 0:
                trace[(s + 1) // stride - 1] = self.z
            if s + 1 in stops:
                C = np.atleast_2d(np.cov(trace[start:(s + 1) // stride].T))
                start = (s + 1) // stride
                C = C + 1e-6 * max(np.trace(C) / k, 1e-300) * np.eye(k)
                try:
                    self.B = np.linalg.cholesky(C)
                except np.linalg.LinAlgError:  # pragma: no cover - regularised: positive definite
                    pass
        return trace[(steps // 2) // stride:]

    def sample(self, samples, thin):
        out = np.empty((samples, self.x0.size))
        for q in range(samples):
            for _ in range(thin if self.k else 0):
                self._step()
            out[q] = self.position()
        return out


class _Billiard:
    """Reflective flights (:func:`granet.forces._walks.billiard_block`) of several chains that
    share one rounding (private).

    Coordinates: ``z = B w`` in the null space (network ``x0 + N z``), ``w`` the rounded
    coordinates the flights run in, with momenta ``N(0, I)`` and travel times uniform on
    [0, ``flight``]. ``B`` starts as a multiple of the identity scaled by the chords through
    the start and is re-estimated, as for hit-and-run, from the covariance of all chains'
    positions over the first eighth, the second eighth and the second quarter of the burn-in
    (each chain centred on its own mean), fixed from then on.
    """

    block = 256  # flights per kernel call; the slacks are recomputed exactly between calls

    def __init__(self, starts, x0, N, chord, gens, flight):
        self.x0, self.N, self.gens, self.flight = x0, N, gens, float(flight)
        self.k = k = N.shape[1]
        self.G, self.h = chord.G, chord.h
        self.GN = np.asarray(self.G @ N) if k else np.zeros((self.G.shape[0], 0))
        self.g0 = self.G @ x0 + self.h
        Z = np.array([N.T @ (s - x0) for s in starts]) if k else np.zeros((len(starts), 0))
        self.Z = Z                                   # null-space coordinates of each chain
        self.max_reflections = 100 * k + 1000
        self.counts = np.zeros(2)
        self.flights = 0
        self.stride = 1
        scale = 1.0
        if k:
            u = gens[0].standard_normal((2 * k + 10, k))
            u /= np.linalg.norm(u, axis=1, keepdims=True)
            gd = u @ self.GN.T
            with np.errstate(divide="ignore"):
                t = np.where(gd < 0, -self.g0 / np.where(gd < 0, gd, -1.0), np.inf)
                t2 = np.where(gd > 0, self.g0 / np.where(gd > 0, gd, 1.0), np.inf)
            chords = t.min(axis=1) + t2.min(axis=1)
            scale = float(np.median(chords[np.isfinite(chords)])) / (2.0 * np.sqrt(k + 2.0))
        self._set_B(scale * np.eye(k))

    def _set_B(self, B):
        self.B = B
        self.GW = np.ascontiguousarray(self.GN @ B)
        rows = self.GW.shape[0]
        self.M = self.GW @ self.GW.T if rows <= 4000 else np.zeros((0, 0))

    def _run(self, c, flights, every):
        """``flights`` flights of chain ``c``; its null-space coordinates every ``every`` flights."""
        k = self.k
        out = np.empty((flights // every, k))
        if not k or not flights:
            out[:] = self.Z[c]
            return out
        gen = self.gens[c]
        w = np.linalg.solve(self.B, self.Z[c])
        done = written = 0
        while done < flights:
            n = min(self.block * every, flights - done)
            g = self.GN @ (self.B @ w) + self.g0
            P = gen.standard_normal((n, k))
            T = gen.random(n) * self.flight
            got = billiard_block(w, g, self.GW, self.M, P, T, self.max_reflections, every,
                                 out[written:], self.counts)
            written += got
            done += n
        self.flights += flights
        self.Z[c] = self.B @ w
        return out @ self.B.T

    def burn(self, steps, adapt=True):
        k, m = self.k, len(self.gens)
        stops = [steps // 8, steps // 4, steps // 2] if adapt and k and steps * m >= 16 * k else []
        marks = [0] + stops + [steps]
        pieces = []
        for a, b in zip(marks[:-1], marks[1:]):
            tr = np.stack([self._run(c, b - a, 1) for c in range(m)])     # (m, b - a, k)
            pieces.append(tr)
            if b in stops and b > a + 1:
                Y = tr - tr.mean(axis=1, keepdims=True)
                C = np.einsum("cti,ctj->ij", Y, Y) / max(Y.shape[0] * (Y.shape[1] - 1), 1)
                C = C + 1e-6 * max(np.trace(C) / k, 1e-300) * np.eye(k)
                try:
                    self._set_B(np.linalg.cholesky(C))
                except np.linalg.LinAlgError:  # pragma: no cover - regularised: positive definite
                    pass
        trace = np.concatenate(pieces, axis=1) if pieces else np.zeros((m, 0, k))
        return trace[:, steps // 2:]

    def sample(self, c, samples, thin):
        return self.x0 + self._run(c, samples * thin, thin) @ self.N.T

    def stats(self):
        f = max(self.flights, 1)
        return {"reflections": float(self.counts[0] / f), "rejected": int(self.counts[1])}


class _Chains:
    """Independent hit-and-run chains, each adapted on its own burn-in (private)."""

    def __init__(self, runs, x0):
        self.runs = runs
        self.stride = 1
        # each chain's coordinates are relative to its own start: offsets to the common origin
        self.offsets = [r.N.T @ (r.x0 - x0) for r in runs]

    def burn(self, steps, adapt=True):
        k = self.runs[0].k
        self.stride = max(1, (steps * k) // 4_000_000)   # the recorded trace stays below 32 MB
        return np.stack([r.burn(steps, adapt, self.stride) + o for r, o in zip(self.runs, self.offsets)])

    def sample(self, c, samples, thin):
        return self.runs[c].sample(samples, thin)

    def stats(self):
        return {"reflections": 0.0, "rejected": 0}


def _violation(S, X, cap):
    m, v = S.m, S.v
    Y = X.reshape(X.shape[0], m, v)
    worst = max(0.0, float(-Y[:, :, 0].min()))
    if S.friction:
        ex = np.linalg.norm(Y[:, :, 1:], axis=2) - S.mu * Y[:, :, 0]
        worst = max(worst, float(ex.max()) - CONE_TOL if ex.size else 0.0, 0.0)
    if cap is not None:
        worst = max(worst, float((Y[:, :, 0] - cap).max()))
    return worst
