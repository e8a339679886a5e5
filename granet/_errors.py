"""Exceptions and warnings raised by granet.

Every error granet raises on purpose is a :class:`GranetError`; the subclasses
say which stage of the pipeline refused the input.  Messages name the grain
(by external id), row, line or file that is wrong.
"""

__all__ = [
    "GranetError",
    "InputError",
    "CycleError",
    "SupportError",
    "ConservationError",
    "LayeringError",
    "FormatError",
    "GranetWarning",
]


class GranetError(Exception):
    """Base class of every error granet raises on purpose."""


class InputError(GranetError, ValueError):
    """An argument has the wrong shape, type or value."""


class CycleError(GranetError):
    """The transmission graph has an oriented cycle where it must be a DAG, or a
    strongly connected set of grains that passes no weight out of itself.

    Attributes
    ----------
    cycle : list
        External ids of the grains of one oriented cycle, in order (the
        indices when the transmission has no packing).
    grains : list of int
        Their grain indices, when known.
    """

    def __init__(self, message, cycle=(), grains=None):
        super().__init__(message)
        self.cycle = list(cycle)
        self.grains = list(cycle) if grains is None else list(grains)


class SupportError(GranetError):
    """Grains not on the floor have fewer than D supports (``strict=True``)."""


class ConservationError(GranetError):
    """The floor and unsupported weights do not add up to the applied total."""


class LayeringError(GranetError):
    """A transmission skips a layer: the neighbour map C does not contain K."""


class FormatError(GranetError):
    """A file is malformed; the message names the file and the line or row."""


class GranetWarning(UserWarning):
    """Something suspicious that granet reports but does not refuse."""
