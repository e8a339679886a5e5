"""Stage 4 of the pipeline: the weights w solving w = w0 + Qᵀw, and external loads."""

from ._loads import point_load, pressure, strip_load
from ._propagate import propagate
from ._result import Propagation

__all__ = ["Propagation", "point_load", "pressure", "propagate", "strip_load"]
