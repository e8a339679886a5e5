"""Stage 1 of the pipeline: the packing (positions, radii, proper weights)."""

from ._packing import Packing
from ._surface import top_surface

__all__ = ["Packing", "top_surface"]
