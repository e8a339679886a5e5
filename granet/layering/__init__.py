"""Stage 5 of the pipeline: layers L_α, elements, n⁺/n⁻ and topological shells."""

from ._layers import Layering, layers, load_set, shells

__all__ = ["Layering", "layers", "load_set", "shells"]
