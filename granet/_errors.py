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
    """The transmission graph has an oriented cycle (it must be a DAG).

    Attributes
    ----------
    cycle : list of int
        Grain indices of one oriented cycle, in order.
    """

    def __init__(self, message, cycle=()):
        super().__init__(message)
        self.cycle = list(cycle)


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
