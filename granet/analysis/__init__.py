"""Statistics of the weight field on the layered network.

Force distributions and Lévy-stable fits, focalisation, force chains and
their persistence, layer roughness, fragility and network statistics. Every
result is a pandas DataFrame with documented columns; every function works in
2D and 3D.

Provenance. What comes from the paper (Aste, Di Matteo & Galleani d'Agliano
2002): the stable law of the weights (Eq. 17), the recursion for its scale
σ_α (Eq. 18) and location factor c_α (Eq. 19), tested by
:func:`scale_recursion` (the location formula is conservation, checked by
:func:`conservation_check`), and the focalisation criterion n⁻ vs n⁺. From
the literature (cited in each docstring): the q-model law, the stable
estimators, the Hill index, the strong/weak split at the mean force, the
Peters et al. chains, the participation number, and everything about the
measured force network (:func:`contact_forces`, :func:`force_distribution`,
:func:`stress_tensors`, :func:`packing_stress`, :func:`fabric_tensor`,
:func:`strong_weak_networks`, :func:`coordination`: the data the scalar model
is tested against). granet's own definitions
(documented with their equations): force chains as dominant-transmission
paths, the local strong threshold, layer roughness and its persistence,
curvature–focalisation correlation, fragility measures. The paper discusses
chains, roughness and fragility only qualitatively (its Section 7).
"""

from ._chains import (chain_length_distribution, chain_statistics, force_chains, peters_chains,
                      strong_edges, strong_fraction_by_depth)
from ._distributions import (fit_exponential_tail, fit_gamma, fit_layers, load_concentration,
                             lorenz_curve, normalised_weights, qmodel_pdf, weight_histogram)
from ._focalisation import element_flows, focalisation, focalisation_table
from ._recursion import conservation_check, scale_recursion
from ._fragility import (FragilityState, fragility, fragility_experiment, fragility_profile,
                         fragility_state, frozen_random_rule, perturbation)
from ._network_stats import (degree_distribution, edge_forces, force_communities, grain_statistics,
                             kissing_bound, modularity, network_summary, sampled_betweenness)
from ._roughness import (SurfaceGrid, curvature_focalisation, height_correlation, layer_persistence,
                         layer_profiles, layer_roughness, persistence_fit, persistence_length,
                         surface_roughness)
from ._gof import hill_estimator
from ._stable import fit_stable, stable_cf_estimate, stable_ppf, stable_quantile_estimate
from ._measured import contact_forces, coordination
from ._contact_forces import force_distribution
from ._topology import Topology, diagram_distance, force_topology
from ._stress import fabric_tensor, packing_stress, strong_weak_networks, stress_profile, stress_tensors

__all__ = [
    "fit_stable", "stable_quantile_estimate", "stable_cf_estimate", "stable_ppf", "hill_estimator",
    "normalised_weights", "weight_histogram", "fit_exponential_tail", "qmodel_pdf", "fit_gamma",
    "fit_layers", "lorenz_curve", "load_concentration",
    "edge_forces", "degree_distribution", "grain_statistics", "network_summary",
    "force_communities", "modularity", "sampled_betweenness", "kissing_bound",
    "SurfaceGrid", "surface_roughness", "height_correlation", "layer_profiles", "layer_roughness",
    "layer_persistence", "persistence_length", "persistence_fit", "curvature_focalisation",
    "element_flows", "focalisation", "focalisation_table", "conservation_check", "scale_recursion",
    "strong_edges", "force_chains", "chain_length_distribution", "chain_statistics", "peters_chains",
    "strong_fraction_by_depth",
    "FragilityState", "fragility_state", "frozen_random_rule", "fragility", "fragility_profile",
    "fragility_experiment", "perturbation",
    "model_loads", "model_vs_measured", "model_vs_measured_layers", "measured_network",
    "gravity_evidence",
    "contact_forces", "coordination", "force_distribution", "stress_tensors", "packing_stress",
    "stress_profile", "fabric_tensor", "strong_weak_networks",
    "force_topology", "diagram_distance", "Topology",
]
from ._scalar_vs_vector import ScalarVsVector, carried_load, scalar_vs_vector, transmitted_load  # noqa: F401 (vector loads vs scalar rules)
from ._model_vs_measured import (gravity_evidence, measured_network, model_loads,  # noqa: F401
                                 model_vs_measured, model_vs_measured_layers)
