"""Stage 3 of the pipeline: the oriented transmission matrix Q (a DAG)."""

from ._build import orient, transmission
from ._transmission import Transmission, TransmissionReport

__all__ = ["Transmission", "TransmissionReport", "orient", "transmission"]
