"""The report's figures, drawn on standalone matplotlib Figures (no pyplot state)."""

import base64
import io
import warnings

import numpy as np

from .. import plot

__all__ = ["figures", "png_base64"]


def _new(w=6.4, h=4.8):
    from matplotlib.figure import Figure

    fig = Figure(figsize=(w, h), layout="constrained")
    return fig, fig.add_subplot(1, 1, 1)


def _picture_size(pk):
    lo = np.asarray(pk.centres).min(axis=0)
    hi = np.asarray(pk.centres).max(axis=0)
    aspect = float(hi[-1] - lo[-1]) / max(float(hi[0] - lo[0]), 1e-12)
    w = 7.5
    return w, float(np.clip(w * aspect * 0.85, 3.0, 9.0))


def figures(a, dpi=100):
    """``{name: (Figure, caption)}`` for an :class:`~granet.report.Analysis`."""
    pk, res, lay = a.packing, a.propagation, a.layering
    if pk.n == 0:  # nothing to draw; the report says so (Analysis.skipped["figures"])
        return {}
    slice_note = (" A 3D packing is shown as the vertical slice through the middle of the box "
                  "(grains cut by the plane, drawn as their cross-sections).") if pk.dim == 3 else ""
    from ..plot._pictures import BIN_ABOVE

    if pk.n > BIN_ABOVE:
        slice_note += (f" With more than {BIN_ABOVE:,} grains the picture is a binned map "
                       "(one pixel ≈ one grain): force chains as the largest transmitted weight "
                       "per pixel, layers as the mean colour per pixel, elements not outlined.")
    out = _measured_figures(a, slice_note)
    if res is None:   # no gravity in the plane: the measured network only
        for fig, _ in out.values():
            fig.set_dpi(dpi)
        return out
    fig, ax = _new(*_picture_size(pk))
    plot.force_chains(pk, res, ax=ax)
    ax.set_title("Force chains")
    out["force_chains"] = (fig, "Transmitted weight w_j Q_ji along every transmission j → i; "
                           "width and colour scale with the force." + slice_note)
    fig, ax = _new(*_picture_size(pk))
    plot.layers(pk, lay, ax=ax)
    ax.set_title("Layers and elements")
    out["layers"] = (fig, "Grains coloured by layer α; elements of several grains are outlined "
                     "(dark rims and the transmissions inside the element)." + slice_note)
    fig, ax = _new()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        plot.weight_distribution(res, lay, ax=ax, n_supports=pk.dim)
    ax.set_title("P(v), v = w / ⟨w⟩ of the layer")
    out["weights"] = (fig, "Distribution of the normalised weights pooled over layers, with the "
                      "fitted Gamma law, exponential tail above v = 1 and Lévy-stable law, and "
                      f"the q-model law for N = {pk.dim} supports for reference.")
    t = a.tables["layers"]
    fig, ax = _new()
    plot.n_plus_minus(t, ax=ax)
    ax.set_title("n⁺ and n⁻ per layer")
    out["n_plus_minus"] = (fig, "Mean number of elements of the next layer an element transmits "
                           "to (n⁺) and of the previous layer it receives from (n⁻), ± one "
                           "standard deviation. n⁻_α > n⁺_(α−1): focalisation.")
    fig, ax = _new()
    plot.layer_scaling(t, ax=ax)
    g = a.summary.get("stable_gamma", np.nan)
    ax.set_title("c_α and σ_α")
    out["scaling"] = (fig, "Coefficients of the recursive solution: location factor c_α "
                      "(Eq. 19; the element count of L_α over that of L_0) and stable scale σ_α "
                      f"(Eq. 18, with γ = {g:.3g} from the pooled fit; σ grows only where "
                      "n⁻ > (n⁺)^γ). Meaningless where the layering is degenerate (see Warnings).")
    fig, ax = _new()
    plot.location(t, ax=ax)
    ax.set_title("Recursive solution: location per layer")
    out["location"] = (fig, "Mean element weight ⟨W⟩_α (± one standard deviation) against the "
                       "location formula Σ c_λ w0_λ / c_α of the recursive solution: equal by "
                       "weight conservation while no weight leaves the layers above α (a check of "
                       "the bookkeeping, not of the paper).")
    if "profiles" in a.tables and len(a.tables["profiles"]):
        fig, ax = _new(7.5, 4.8)
        plot.roughness_profiles(a.tables["profiles"], ax=ax)
        ax.set_title("Layer height profiles")
        out["profiles"] = (fig, "Binned mean height of the grains of selected layers against the "
                           "horizontal position" + (" (mean over the second horizontal axis)"
                                                    if pk.dim == 3 else "") + ".")
    if "persistence" in a.tables and len(a.tables["persistence"]):
        fig, ax = _new()
        plot.persistence(a.tables["persistence"], ax=ax)
        ax.set_title("Persistence of roughness")
        p = a.tables["persistence"].attrs
        out["persistence"] = (fig, "Correlation of the height fluctuations of layers α and α + k, "
                              "averaged over α, with its exponential decay length ξ fitted on "
                              f"k = 1…{p.get('fit_k_max', '?')} (drawn only there) "
                              f"{p.get('fit_note', '')}".rstrip() + ".")
    if "fragility_profile" in a.tables:
        fig, ax = _new()
        plot.fragility(a.tables["fragility_profile"], ax=ax)
        f = a.tables["fragility"].iloc[0]
        rid = a.tables["fragility"]["removed_id"].iloc[0]
        ax.set_title(f"Fragility: grain {rid} removed")
        out["fragility"] = (fig, "Response to removing the grain nearest the centre (what rested "
                            "on it re-settles): fraction of grains that change layer and relative "
                            "weight change against the distance from the removed grain. Overall: "
                            f"{f['layer_change']:.1%} of the grains change layer, strong-chain "
                            f"overlap (Jaccard, local threshold) {f['jaccard_strong']:.2f}, relative L1 weight "
                            f"change {f['weight_l1']:.3f}.")
    for fig, _ in out.values():
        fig.set_dpi(dpi)
    return out


def _measured_figures(a, slice_note):
    """The measured network and where the scalar rules miss it (names start with ``measured``)."""
    pk, out = a.packing, {}
    forces = getattr(a, "forces", None)
    if forces is not None and a.propagation is None:
        fig, ax = _new(*_picture_size(pk))
        plot.measured_forces(pk, a.contacts, forces, ax=ax)
        ax.set_title("Measured contact forces")
        out["measured_forces"] = (fig, "Every measured contact force, width and colour by its "
                                  "magnitude." + slice_note)
    L = a.tables.get("model_loads")
    t = a.tables.get("model_vs_measured")
    if L is None or t is None:
        return out
    scalar = t[t["kind"] == "scalar"]
    if len(scalar):
        best = str(scalar["rule"].iloc[0])
        fig, ax = _new(*_picture_size(pk))
        plot.model_errors(pk, L, best, ax=ax)
        ax.set_title(f"Rule {best!r} against the measured loads")
        out["measured_model_errors"] = (
            fig, f"Relative error (w − W)/W of the best scalar rule ({best!r}, orientation by "
                 "height) per grain: red carries more than the measured forces say, blue less."
                 + slice_note)
    fig, ax = _new(7.5, 4.2)
    plot.model_error_by_flag(L, ax=ax)
    ax.set_title("Where the rules miss: median relative error by kind of grain")
    out["measured_error_by_flag"] = (
        fig, "Median |w − W|/W of each rule for grains in the bulk, near a side wall, under arches "
             "(their measured downward force is inclined by more than 45°), friction-wedged (fewer "
             "than D contacts below them, held by the measured forces) and on the floor.")
    return out


def png_base64(fig, dpi=100):
    """PNG bytes of a Figure, base64-encoded (for a data: URI)."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return base64.b64encode(buf.getvalue()).decode("ascii")
