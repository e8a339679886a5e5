r"""The paper's recursive solution (Section 9, Eqs. 17-19) confronted with the data.

Two parts, which must not be confused:

- **Location (Eq. 19) is conservation, not a prediction.** With the layer
  means :math:`\bar n^+_{\nu-1}`, :math:`\bar n^-_\nu` taken over all
  elements (zeros included), both equal :math:`E_\nu` (element links between
  layers ν-1 and ν) over the element counts, so
  :math:`c_\alpha = N^{el}_\alpha / N^{el}_0` and the location
  :math:`\sum_{\lambda\le\alpha} c_\lambda \bar w^0_\lambda / c_\alpha` is the
  proper weight of layers 0..α divided by the element count of
  :math:`\mathcal L_\alpha` — the mean element weight, as long as no weight
  has left for the floor. :func:`conservation_check` checks that bookkeeping.
- **Scale and shape (Eqs. 17-18) are the content.** If the element weights
  of a layer follow a stable law with exponent γ and S1 scale c, uniform
  sharing predicts the same γ one layer down and
  :math:`c_\alpha^\gamma = c_{\alpha-1}^\gamma\,\bar n^-_\alpha (\bar n^+_{\alpha-1})^{-\gamma}`,
  i.e. :math:`c_\alpha \propto \sigma_\alpha^{1/\gamma}` with
  :math:`\sigma_\alpha = \prod_{\nu\le\alpha} n^-_\nu (n^+_{\nu-1})^{-\gamma}`
  (Eq. 18). The scale grows with depth only where
  :math:`n^-_\nu > (n^+_{\nu-1})^\gamma` — not merely :math:`n^- > n^+` as the
  paper's text says (n⁺ = 2, n⁻ = 3, γ = 1.8 gives a factor 0.86 per layer).
  The recursion is exact when the inputs of every element are independent
  (each element's ancestors reached by disjoint paths, e.g. a tree); shared
  ancestors break it. :func:`scale_recursion` compares it with the
  per-layer fitted laws and says where it holds and where it fails.
"""

import numpy as np
import pandas as pd

from .._errors import InputError
from .._validate import rng
from ._stable import MIN_STABLE, fit_stable

__all__ = ["conservation_check", "scale_recursion"]


def conservation_check(lay, weights):
    r"""The location formula of Eq. (19) as what it is: weight conservation per layer.

    Provenance: the paper's Eq. (19) and Eq. (14); reading it as conservation is docs/model.md's
    (granet's) derivation.

    Parameters
    ----------
    lay : Layering
    weights : Propagation
        (Its floor and unsupported weights say what left the layers.)

    Returns
    -------
    DataFrame, one row per layer α
        ``layer``, ``elements``, ``W_mean`` (mean element weight),
        ``location`` (:math:`\sum_{\lambda\le\alpha} c_\lambda \bar w^0_\lambda / c_\alpha`,
        the recursion's formula), ``w0_above`` (proper weight plus load of
        layers 0..α), ``left_above`` (weight of layers 0..α-1 that went to
        the floor or stayed unsupported instead of reaching L_α),
        ``balance`` (:math:`N^{el}_\alpha\,\bar W_\alpha - (w^0_{\le\alpha} -
        \text{left}_{<\alpha})`, zero by conservation up to rounding) and
        ``location_equals_mean`` (True where nothing has left, so the
        formula equals ``W_mean`` by construction).

    Examples
    --------
    >>> import numpy as np, granet as gn
    >>> T, layer = gn.generate.layered(3, 2, 8, 4, seed=0)
    >>> lay = gn.layers(T.contacts, T, load_set=np.flatnonzero(layer == 0))
    >>> t = conservation_check(lay, gn.propagate(T))
    >>> bool(np.abs(t.balance).max() < 1e-9), t.location_equals_mean.tolist()
    (True, [True, True, True, True])
    """
    if not hasattr(weights, "floor"):
        raise InputError("conservation_check needs a Propagation (its floor and unsupported "
                         "weights), not a weight array")
    t = lay.table(weights)
    layer = np.asarray(lay.layer)
    ok = layer >= 0
    L = lay.n_layers
    w0 = np.asarray(weights.w0, float) + np.asarray(weights.load, float)
    left = np.asarray(weights.floor, float) + np.asarray(weights.unsupported, float)
    w0_l = np.bincount(layer[ok], weights=w0[ok], minlength=L)
    left_l = np.bincount(layer[ok], weights=left[ok], minlength=L)
    w0_above = np.cumsum(w0_l)
    left_above = np.r_[0.0, np.cumsum(left_l)[:-1]]
    total = t.W_mean.to_numpy() * t.elements.to_numpy()
    scale = max(float(np.abs(w0).sum()), 1e-300)
    out = pd.DataFrame({"layer": t.layer, "elements": t.elements, "W_mean": t.W_mean,
                        "location": t.location, "w0_above": w0_above, "left_above": left_above,
                        "balance": total - (w0_above - left_above)})
    out["location_equals_mean"] = left_above <= 1e-12 * scale
    return out


def _element_samples(lay, weights):
    """Element weights per realisation, shape (R, n_elements)."""
    if isinstance(weights, (list, tuple)):
        return np.stack([lay.element_weights(w) for w in weights])
    W = np.asarray(lay.element_weights(weights), float)
    return W[None, :]


def scale_recursion(lay, weights, gamma=None, ref_layer=0, method="cf", beta=None, n_boot=100,
                    ci=0.95, min_samples=MIN_STABLE, n_gof=0, seed=None):
    r"""Test the paper's recursion for the stable scale and shape (Eqs. 17-18) on fitted laws.

    Provenance: the paper's Eqs. (17)-(18); the growth condition n⁻ > (n⁺)^γ and the test
    procedure are granet's own.

    Per layer, the element weights :math:`W_E` (pooled over realisations)
    are fitted by a stable law (:func:`fit_stable`). From the reference layer
    on, the recursion predicts the same exponent γ and the scale
    :math:`c_\alpha = c_{ref}\,(\sigma_\alpha/\sigma_{ref})^{1/\gamma}` with
    :math:`\sigma_\alpha` of Eq. (18) computed from the layer means of n⁺,
    n⁻. The prediction carries the reference fit's uncertainty (its
    bootstrap interval scaled the same way); it *holds* in a layer when that
    interval overlaps the layer's fitted scale interval and the layer's γ
    interval overlaps the reference layer's.

    Parameters
    ----------
    lay : Layering
    weights : Propagation, ndarray (N,), or list of them
        A list holds independent realisations on the same network (e.g.
        i.i.d. proper weights of layer 0); their element weights are pooled.
    gamma : float, optional
        Exponent of σ_α; default the fitted γ of the reference layer.
    ref_layer : int
        The layer whose fitted law starts the recursion.
    method, beta, n_boot, ci, n_gof
        Passed to :func:`fit_stable`.
    min_samples : int
        Layers with fewer pooled element weights get no fit (``note``).
    seed : int or Generator, optional

    Returns
    -------
    DataFrame, one row per layer
        ``layer``, ``elements``, ``samples``, ``n_plus_above``
        (:math:`\bar n^+_{\alpha-1}`), ``n_minus`` (:math:`\bar n^-_\alpha`),
        ``growth`` (:math:`\bar n^-_\alpha (\bar n^+_{\alpha-1})^{-\gamma}`, the
        factor of σ from layer α-1 to α), ``sigma_grows`` (growth > 1, i.e.
        :math:`n^- > (n^+)^\gamma`), ``sigma`` (σ_α), ``gamma_fit``,
        ``gamma_lo``, ``gamma_hi``, ``gamma_holds``, ``scale_fit``,
        ``scale_lo``, ``scale_hi``, ``scale_recursion`` (predicted) with
        ``scale_recursion_lo``, ``scale_recursion_hi``,
        ``scale_ratio`` (fitted / predicted), ``scale_holds``, ``ks_pvalue``
        (of the layer's stable fit, NaN unless ``n_gof``), ``note``.
        ``attrs``: ``gamma``, ``ref_layer``, ``condition`` (the growth
        condition in words), ``holds`` (layers where both hold),
        ``fails`` (layers with a fit where either fails).

    Examples
    --------
    >>> import numpy as np, granet as gn
    >>> from scipy.stats import levy_stable
    >>> T, layer = gn.generate.layered(1, 2, 256, 3, seed=0)     # a merging tree
    >>> lay = gn.layers(T.contacts, T, load_set=np.flatnonzero(layer == 0))
    >>> w0s = [np.where(layer == 0, levy_stable.rvs(0.8, 1.0, size=layer.size,
    ...                                             random_state=s), 0.0) for s in range(4)]
    >>> t = scale_recursion(lay, [gn.propagate(T, w0=w) for w in w0s], gamma=0.8, seed=0)
    >>> t.growth.round(3).tolist()[1:], t.sigma_grows.tolist()[1:]
    ([2.0, 2.0], [True, True])
    """
    W = _element_samples(lay, weights)
    el_layer = np.asarray(lay.element_layer)
    L = lay.n_layers
    if not 0 <= ref_layer < L:
        raise InputError(f"ref_layer must lie in [0, {L - 1}], got {ref_layer}")
    g = rng(seed)
    fits, notes, samples = [], [], []
    for a in range(L):
        x = W[:, el_layer == a].ravel()
        samples.append(x.size)
        if x.size >= max(min_samples, 10) and np.ptp(x) > 0:
            fits.append(fit_stable(x, method=method, beta=beta, n_boot=n_boot, ci=ci, seed=g,
                                   n_gof=n_gof, min_n=min_samples).iloc[0])
            notes.append(fits[-1].note)
        else:
            fits.append(None)
            notes.append(f"{x.size} element weights (< {min_samples} or constant): no fit")
    col = lambda k: np.array([np.nan if f is None else f[k] for f in fits], float)  # noqa: E731
    if gamma is None:
        gamma = col("gamma")[ref_layer]
        if not np.isfinite(gamma):
            raise InputError(f"the reference layer {ref_layer} has no stable fit "
                             f"({notes[ref_layer]}); give gamma or another ref_layer")
    gamma = float(gamma)
    t = lay.table(gamma=gamma)
    npl, nmi = t.n_plus_mean.to_numpy(), t.n_minus_mean.to_numpy()
    with np.errstate(divide="ignore", invalid="ignore"):
        growth = np.r_[np.nan, nmi[1:] * npl[:-1] ** (-gamma)]
    sigma = t.sigma.to_numpy()
    sc, lo, hi = col("scale"), col("scale_lo"), col("scale_hi")
    with np.errstate(divide="ignore", invalid="ignore"):
        f = (sigma / sigma[ref_layer]) ** (1 / gamma)
    pred, plo, phi = sc[ref_layer] * f, lo[ref_layer] * f, hi[ref_layer] * f
    before = np.arange(L) < ref_layer
    pred[before] = plo[before] = phi[before] = np.nan
    glo, ghi = col("gamma_lo"), col("gamma_hi")
    fitted = np.isfinite(sc)
    has_ci = np.isfinite(lo) & np.isfinite(hi) & np.isfinite(plo) & np.isfinite(phi)
    after = ~before
    # the prediction carries the reference layer's uncertainty: intervals must overlap
    scale_holds = fitted & has_ci & (lo <= phi) & (plo <= hi) & after
    gamma_holds = (fitted & np.isfinite(glo) & (glo <= ghi[ref_layer]) & (glo[ref_layer] <= ghi)
                   & after)
    out = pd.DataFrame({
        "layer": np.arange(L), "elements": t.elements, "samples": samples,
        "n_plus_above": np.r_[np.nan, npl[:-1]], "n_minus": np.r_[np.nan, nmi[1:]],
        "growth": growth, "sigma_grows": growth > 1, "sigma": sigma,
        "gamma_fit": col("gamma"), "gamma_lo": glo, "gamma_hi": ghi, "gamma_holds": gamma_holds,
        "scale_fit": sc, "scale_lo": lo, "scale_hi": hi, "scale_recursion": pred,
        "scale_recursion_lo": plo, "scale_recursion_hi": phi,
        "scale_ratio": sc / pred, "scale_holds": scale_holds,
        "ks_pvalue": col("ks_pvalue"), "note": notes})
    both = out.scale_holds & out.gamma_holds
    tested = fitted & has_ci & after
    out.attrs.update(
        gamma=gamma, ref_layer=int(ref_layer),
        condition=(f"σ_α grows from layer α-1 to α only where n⁻_α > (n⁺_(α-1))^γ "
                   f"(γ = {gamma:.3g}); n⁻ > n⁺ is not enough"),
        holds=out.layer[both].tolist(), fails=out.layer[tested & ~both].tolist())
    return out
