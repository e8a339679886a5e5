"""Pictures and curves (matplotlib): force chains, layers, P(w) with fits, n⁺/n⁻, c_α, σ_α,
roughness profiles, persistence of roughness and the fragility response; rigid clusters,
persistence diagrams and Betti curves of the force network; the contacts of a tracked
sequence of frames and its per-frame series and contact-lifetime survival.

Every function draws into ``ax`` (a new figure's Axes when omitted) and
returns the Axes. 3D packings are shown as a vertical slice (the grains cut by
a vertical plane, as cross-sections) or a projection (:func:`view`).
"""

from ._common import view
from ._model import measured_forces, model_error_by_flag, model_errors
from ._curves import layer_scaling, location, n_plus_minus, weight_distribution
from ._pictures import force_chains, grains, layers
from ._surfaces import fragility, persistence, roughness_profiles
from ._rigidity import betti_curves, persistence_diagram, rigid_clusters
from ._frames import tracking
from ._series import frame_series, lifetime_survival

__all__ = ["view", "grains", "force_chains", "layers", "weight_distribution", "n_plus_minus",
           "layer_scaling", "location", "roughness_profiles", "persistence", "fragility",
           "model_errors", "model_error_by_flag", "measured_forces",
           "rigid_clusters", "persistence_diagram", "betti_curves", "tracking",
           "frame_series", "lifetime_survival"]
