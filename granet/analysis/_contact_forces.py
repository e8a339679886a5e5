r"""The distribution of the measured normal contact forces and their friction mobilisation.

Provenance: the exponential tail of P(f/⟨f⟩) above the mean (Liu et al., Science 269, 513
(1995); Radjai et al., PRL 77, 274 (1996); Mueth, Jaeger & Nagel, PRE 57, 3164 (1998)), the
power law below it (Radjai et al. 1996), the Gamma (q-model) law (Coppersmith et al., PRE 53,
4673 (1996)); the mobilisation :math:`|f_t|/(\mu f_n)` and the fraction of sliding contacts
(e.g. Shundyak, van Hecke & van Saarloos, PRE 75, 010301 (2007)). Each law is fitted by
maximum likelihood and tested with the parametric-bootstrap Kolmogorov–Smirnov test of
:mod:`granet.analysis._gof` (the classical KS p-value is wrong for a law fitted to the data).
"""

import warnings

import numpy as np
import pandas as pd

from .._errors import GranetWarning, InputError
from .._validate import number, rng
from ._distributions import fit_gamma
from ._gof import ks_bootstrap
from ._measured import _grain_contacts, _packing, _split

__all__ = ["force_distribution"]

#: smallest sample a law is fitted to (fewer values give NaN rows with a note)
MIN_N = 20
#: relative tolerance of the Coulomb limit: sliding when |f_t| >= (1 - tol) mu f_n
COULOMB_TOL = 1e-3
#: quantiles of |f_t| / (mu f_n) reported with mu
MOBILISATION_Q = (0.1, 0.25, 0.5, 0.75, 0.9, 0.99)

LAWS = ("exponential_tail", "power_law_below_mean", "gamma")
COLUMNS = ["law", "slab", "contacts", "mean_fn", "n", "decay", "exponent", "shape", "scale",
           "ks_stat", "ks_pvalue", "n_gof", "note"]


def _exp_fit(X):
    return X.mean(axis=1, keepdims=True)


def _exp_cdf(X, th):
    return -np.expm1(-X / th)


def _exp_sample(th, size, g):
    return g.exponential(th[0], size)


def _pow_fit(X):
    # density (a) x^(a-1) on (0, 1), a = exponent + 1 > 0: MLE a = -n / sum(log x)
    return (-X.shape[1] / np.log(X).sum(axis=1))[:, None]


def _pow_cdf(X, th):
    return X ** th


def _pow_sample(th, size, g):
    return g.random(size) ** (1.0 / th[0])


def _row(law, base, n, note="", **fit):
    r = dict(base, law=law, n=int(n), decay=np.nan, exponent=np.nan, shape=np.nan, scale=np.nan,
             ks_stat=np.nan, ks_pvalue=np.nan, n_gof=0, note=note)
    r.update(fit)
    return r


def _degenerate(v, min_n):
    if v.size < min_n:
        return f"too few values (n = {v.size} < {min_n})"
    if np.ptp(v) == 0:
        return f"all {v.size} values are equal"
    return ""


def _fit_group(x, base, min_n, n_gof, g):
    rows = []
    t = x[x > 1] - 1
    why = _degenerate(t, min_n)
    if why:
        rows.append(_row("exponential_tail", base, t.size, why))
    else:
        ks, pv = ks_bootstrap(t, _exp_fit, _exp_cdf, _exp_sample, n_gof, g)
        rows.append(_row("exponential_tail", base, t.size, decay=float(t.mean()), ks_stat=ks,
                         ks_pvalue=pv, n_gof=int(n_gof)))
    y = x[x < 1]
    why = _degenerate(y, min_n)
    if why:
        rows.append(_row("power_law_below_mean", base, y.size, why))
    else:
        ks, pv = ks_bootstrap(y, _pow_fit, _pow_cdf, _pow_sample, n_gof, g)
        a = float(_pow_fit(y[None, :])[0, 0])
        rows.append(_row("power_law_below_mean", base, y.size, exponent=a - 1, ks_stat=ks, ks_pvalue=pv,
                         n_gof=int(n_gof)))
    why = _degenerate(x, max(min_n, 10))
    if why:
        rows.append(_row("gamma", base, x.size, why))
    else:
        r = fit_gamma(x, n_boot=0, n_gof=n_gof, seed=g).iloc[0]
        rows.append(_row("gamma", base, x.size, shape=float(r.k), scale=float(r["mean"] / r.k),
                         ks_stat=float(r.ks_stat), ks_pvalue=float(r.ks_pvalue), n_gof=int(n_gof)))
    return rows


def _moments(x, base):
    if x.size == 0:
        return dict(base, m2=np.nan, m3=np.nan, m4=np.nan, var=np.nan, below_mean=np.nan)
    return dict(base, m2=float(np.mean(x**2)), m3=float(np.mean(x**3)), m4=float(np.mean(x**4)),
                var=float(x.var()), below_mean=float(np.mean(x < 1)))


def _mobilisation(r, base, tol):
    out = dict(base)
    if r.size == 0:
        out.update({f"q{round(100 * q):d}": np.nan for q in MOBILISATION_Q},
                   max=np.nan, coulomb_fraction=np.nan, above_limit=np.nan)
        return out
    qs = np.quantile(r, MOBILISATION_Q)
    out.update({f"q{round(100 * q):d}": float(v) for q, v in zip(MOBILISATION_Q, qs)})
    out.update(max=float(r.max()), coulomb_fraction=float(np.mean(r >= 1 - tol)),
               above_limit=float(np.mean(r > 1 + tol)))
    return out


def force_distribution(K, packing=None, slabs=None, mu=None, n_gof=100, seed=None, min_n=MIN_N,
                       coulomb_tol=COULOMB_TOL):
    r"""Fits of the distribution of the normal contact forces :math:`x = f_n/\langle f_n\rangle`.

    Provenance: see the module docstring (exponential tail: Liu et al. 1995, Mueth et al. 1998;
    power law below the mean: Radjai et al. 1996; Gamma: Coppersmith et al. 1996).

    The sample is the grain-grain contacts of K with a compressive normal
    force :math:`f_n > 0` (:func:`granet.analysis.contact_forces`; wall contacts do not enter;
    contacts with :math:`f_n \le 0` are left out and counted in
    ``df.attrs["excluded"]``, with a GranetWarning when some are tensile).
    Three laws, each by maximum likelihood:

    - ``"exponential_tail"``: :math:`P(x) \propto e^{-(x-1)/\lambda}` for
      x > 1; the likelihood :math:`\prod_i \lambda^{-1}e^{-(x_i-1)/\lambda}`
      is largest at :math:`\lambda = \langle x - 1\rangle_{x>1}` (``decay``).
    - ``"power_law_below_mean"``: :math:`P(x) = (\theta+1)\,x^{\theta}` on
      0 < x < 1 (the law of the values below the mean); the MLE is
      :math:`\theta = -1 - n/\sum_i\ln x_i` (``exponent``; θ = 0 is flat).
    - ``"gamma"``: Gamma(``shape`` k, ``scale``) of all x (:func:`fit_gamma`;
      the q-model with N supports gives k = N).

    ``ks_stat`` is the Kolmogorov–Smirnov distance of the sample to its fit and
    ``ks_pvalue`` its parametric-bootstrap p-value (``n_gof`` samples drawn
    from the fit and refitted by the same estimator; :func:`granet.analysis._gof.ks_bootstrap`).

    Parameters
    ----------
    K : Contacts
        With measured forces.
    packing : Packing, optional
        Default ``K.packing``.
    slabs : int, optional
        Also fit in ``slabs`` equal depth slabs along ``packing.down`` (by the
        depth of the contact point; slab 0 at the top), each normalised by its
        own mean.
    mu : float, optional
        Friction coefficient: adds ``df.attrs["mobilisation"]``.
    n_gof : int
        Bootstrap samples of each p-value (0: none, p-value NaN).
    seed : int or Generator, optional
    min_n : int
        Smallest sample fitted (default 20). Smaller or constant samples give a
        row of NaN with a ``note`` and a GranetWarning.
    coulomb_tol : float
        A contact is at the Coulomb limit when :math:`|f_t| \ge (1 -
        \mathrm{tol})\,\mu f_n` (default 1e-3).

    Returns
    -------
    DataFrame, one row per law and group
        ``law``, ``slab`` (-1 for the whole packing, then 0 … slabs-1),
        ``contacts`` (compressive contacts in the group), ``mean_fn``
        (:math:`\langle f_n\rangle` of the group), ``n`` (sample size of the
        law), ``decay``, ``exponent``, ``shape``, ``scale`` (NaN where they do
        not apply), ``ks_stat``, ``ks_pvalue``, ``n_gof``, ``note`` (why a
        row is NaN; "" otherwise). ``df.attrs``:

        - ``"moments"``: DataFrame per group: ``slab``, ``contacts``,
          ``mean_fn``, ``m2``, ``m3``, ``m4`` (:math:`\langle x^k\rangle`),
          ``var``, ``below_mean`` (fraction with x < 1);
        - ``"excluded"``: contacts left out (:math:`f_n \le 0`);
        - with ``mu``: ``"mobilisation"``: DataFrame per group: ``slab``,
          ``contacts``, the quantiles ``q10 q25 q50 q75 q90 q99`` and ``max``
          of :math:`|f_t|/(\mu f_n)`, ``coulomb_fraction`` (at the limit within
          ``coulomb_tol``), ``above_limit`` (above :math:`(1 + tol)\mu f_n`:
          forces the given μ cannot produce); and ``"mu"``, ``"coulomb_tol"``.

    Examples
    --------
    >>> import numpy as np, granet as gn
    >>> g = np.random.default_rng(0)
    >>> pk = gn.Packing(np.c_[np.arange(2001.0) * 2, np.ones(2001)], 1.0)
    >>> f = g.exponential(1.0, 2000)                     # P(f) = exp(-f): decay 1 above the mean
    >>> K = gn.Contacts(2001, np.c_[np.arange(2000), np.arange(1, 2001)],
    ...                 attrs={"force": np.c_[f, np.zeros(2000)]}, packing=pk)
    >>> t = force_distribution(K, n_gof=0, seed=0)
    >>> t.law.tolist()
    ['exponential_tail', 'power_law_below_mean', 'gamma']
    >>> round(float(t.decay[0]), 1), round(float(t["shape"][2]), 1)
    (1.0, 1.0)
    """
    pk = _packing(K, packing)
    n_gof = int(number(n_gof, "n_gof", lo=0, integer=True))
    min_n = int(number(min_n, "min_n", lo=1, integer=True))
    coulomb_tol = number(coulomb_tol, "coulomb_tol", lo=0, hi=1)
    if mu is not None:
        mu = number(mu, "mu", lo=0, lo_open=True)
    p, F, nrm, branch = _grain_contacts(K, pk)
    fn, ft = _split(F, nrm)
    ok = fn > 0
    tensile = int(np.sum(fn < 0))
    if tensile:
        warnings.warn(f"{tensile} of {fn.size} contacts pull (f_n < 0); the force distribution leaves "
                      "them out", GranetWarning, stacklevel=2)
    R = pk.radii
    t = R[p[:, 0]] / (R[p[:, 0]] + R[p[:, 1]])
    depth = (pk.centres[p[:, 0]] + t[:, None] * branch) @ np.asarray(pk.down, float)
    groups = [(-1, ok)]
    if slabs is not None:
        k = int(number(slabs, "slabs", lo=1, integer=True))
        dd = depth[ok]
        lo, hi = (float(dd.min()), float(dd.max())) if dd.size else (0.0, 1.0)
        edges = np.linspace(lo, hi if hi > lo else lo + 1.0, k + 1)
        s = np.clip(np.searchsorted(edges, depth, side="right") - 1, 0, k - 1)
        groups += [(a, ok & (s == a)) for a in range(k)]
    g = rng(seed)
    rows, moments, mob, notes = [], [], [], []
    for slab, sel in groups:
        f = fn[sel]
        mean = float(f.mean()) if f.size else np.nan
        x = f / mean if f.size else f
        base = {"slab": slab, "contacts": int(f.size), "mean_fn": mean}
        rows += _fit_group(x, base, min_n, n_gof, g)
        moments.append(_moments(x, base))
        if mu is not None:
            mob.append(_mobilisation(ft[sel] / (mu * f), {"slab": slab, "contacts": int(f.size)},
                                     coulomb_tol))
    df = pd.DataFrame(rows)[COLUMNS]
    bad = df[df.note != ""]
    if len(bad):
        what = "; ".join(f"{r.law} (slab {r.slab}): {r.note}" for r in bad.head(3).itertuples())
        more = f" and {len(bad) - 3} more" if len(bad) > 3 else ""
        warnings.warn(f"force_distribution: {len(bad)} fits not made: {what}{more}", GranetWarning,
                      stacklevel=2)
    df.attrs["moments"] = pd.DataFrame(moments)
    df.attrs["excluded"] = int((~ok).sum())
    if mu is not None:
        df.attrs.update(mobilisation=pd.DataFrame(mob), mu=float(mu), coulomb_tol=float(coulomb_tol))
    return df
