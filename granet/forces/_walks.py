"""Compiled random walks on a polytope {w : G w + h ≥ 0} (private kernels of the ensemble).

Both kernels work in the rounded coordinates ``w`` of the sampler (the set's
null-space coordinates after the affine map of the adapted covariance), on
the slacks ``g = G w + h`` that they keep up to date, and take their random
numbers from arrays drawn by the caller with a numpy Generator (so that the
compiled and the plain-Python runs are the same and the seed fixes the
chain):

- :func:`har_block`: hit-and-run (Smith 1984): direction ``u`` uniform on
  the sphere, the chord along it, a uniform point on the chord;
- :func:`billiard_block`: reflective Hamiltonian Monte Carlo for the
  uniform law (the billiard walk of Gryazina & Polyak, Automation and
  Remote Control 75, 2014, with a Gaussian speed as in reflective HMC,
  Chalkis, Fisikopoulos, Papachristou & Tsigaridas, ACM TOMS 49, 2023): a
  momentum ``p ~ N(0, I)``, a travel time ``T`` (uniform on [0, T0]), the
  straight flight ``w + t p`` reflected specularly at each facet it meets.
  The flight with reflections preserves volume and is reversed by flipping
  the momentum, so with fresh momenta the uniform law is invariant; a
  flight that would need more than ``max_reflections`` reflections is
  rejected (the chain stays put), which its reverse flight would be too,
  so the law stays exact.

Each kernel runs a block of steps and writes ``w`` every ``every`` steps into
``out``; it returns the number of rows written.
"""

import math

from .._jit import njit

__all__ = ["har_block", "billiard_block"]


@njit(cache=True, interpret=0)
def har_block(w, g, GW, U, R, every, out):  # pragma: no cover - compiled (tests run both)
    nsteps, k = U.shape
    rows = GW.shape[0]
    gd = g.copy()
    written = 0
    for s in range(nsteps):
        nrm = 0.0
        for j in range(k):
            nrm += U[s, j] * U[s, j]
        nrm = math.sqrt(nrm)
        lo = -math.inf
        hi = math.inf
        for i in range(rows):
            acc = 0.0
            for j in range(k):
                acc += GW[i, j] * U[s, j]
            acc /= nrm
            gd[i] = acc
            if acc > 0.0:
                t = -g[i] / acc
                if t > lo:
                    lo = t
            elif acc < 0.0:
                t = -g[i] / acc
                if t < hi:
                    hi = t
        if lo > 0.0:
            lo = 0.0
        if hi < 0.0:
            hi = 0.0
        if not (lo > -math.inf and hi < math.inf):
            return -1 - written  # an unbounded chord
        t = lo + R[s] * (hi - lo)
        for j in range(k):
            w[j] += t * U[s, j] / nrm
        for i in range(rows):
            g[i] += t * gd[i]
        if (s + 1) % every == 0:
            for j in range(k):
                out[written, j] = w[j]
            written += 1
    return written


@njit(cache=True, interpret=0)
def billiard_block(w, g, GW, M, P, T, max_reflections, every, out, stats):  # pragma: no cover
    """``M`` = GW GWᵀ (or an empty array: computed per reflection); ``stats`` accumulates
    (reflections, rejected flights)."""
    nsteps, k = P.shape
    rows = GW.shape[0]
    gd = g.copy()
    p = P[0].copy()
    w0 = w.copy()
    g0 = g.copy()
    aa = g.copy()
    col = g.copy()
    for i in range(rows):
        acc = 0.0
        for j in range(k):
            acc += GW[i, j] * GW[i, j]
        aa[i] = acc
    have_m = M.shape[0] == rows
    written = 0
    for s in range(nsteps):
        for j in range(k):
            p[j] = P[s, j]
            w0[j] = w[j]
        for i in range(rows):
            g0[i] = g[i]
            acc = 0.0
            for j in range(k):
                acc += GW[i, j] * p[j]
            gd[i] = acc
        left = T[s]
        nref = 0
        ok = True
        last = -1
        while True:
            tmin = math.inf
            imin = -1
            for i in range(rows):
                if gd[i] < 0.0 and i != last:
                    t = -g[i] / gd[i]
                    if t < 0.0:
                        t = 0.0
                    if t < tmin:
                        tmin = t
                        imin = i
            if tmin >= left:
                for j in range(k):
                    w[j] += left * p[j]
                for i in range(rows):
                    g[i] += left * gd[i]
                break
            if nref >= max_reflections:
                ok = False
                break
            for j in range(k):
                w[j] += tmin * p[j]
            for i in range(rows):
                g[i] += tmin * gd[i]
            g[imin] = 0.0
            left -= tmin
            # specular reflection at facet imin: p -= 2 (a·p)/|a|² a, a = GW[imin]
            c = 2.0 * gd[imin] / aa[imin]
            for j in range(k):
                p[j] -= c * GW[imin, j]
            if have_m:
                for i in range(rows):
                    gd[i] -= c * M[imin, i]
            else:
                for i in range(rows):
                    acc = 0.0
                    for j in range(k):
                        acc += GW[i, j] * GW[imin, j]
                    col[i] = acc
                for i in range(rows):
                    gd[i] -= c * col[i]
            nref += 1
            last = imin
        stats[0] += nref
        if not ok:
            stats[1] += 1
            for j in range(k):
                w[j] = w0[j]
            for i in range(rows):
                g[i] = g0[i]
        if (s + 1) % every == 0:
            for j in range(k):
                out[written, j] = w[j]
            written += 1
    return written
