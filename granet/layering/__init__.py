"""Stage 5 of the pipeline: layers L_α, elements, n⁺/n⁻ and topological shells."""

from ..weights._propagate import SOLVERS as _SOLVERS
from ._layers import Layering, layers, load_set, shells
from ._solve import by_layers as _by_layers

_SOLVERS["layers"] = _by_layers  # propagate(T, method="layers"): see _solve

__all__ = ["Layering", "layers", "load_set", "shells"]
