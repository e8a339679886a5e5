"""granet: stress transmission in granular packings as directed acyclic contact networks.

The pipeline, one subpackage per stage:

packing (:class:`Packing`) → contacts K and neighbours C (:func:`contacts`,
:func:`navigation_map`) → transmission Q (:func:`transmission`) → weights
(:func:`propagate`) → layers and elements (:func:`layers`) → statistics.

Model and conventions: Aste, Di Matteo & Galleani d'Agliano, "Stress
transmission in granular matter" (2002), as restated in the model page of the documentation, ``docs/model.md``.
"""

from ._errors import (ConservationError, CycleError, FormatError, GranetError, GranetWarning,
                      InputError, LayeringError, SupportError)
from .packing import Packing, top_surface
from .network import Contacts, GrainGraph, Neighbours, contacts, navigation_map
from .transmissions import Transmission, TransmissionReport, transmission
from .weights import Propagation, propagate
from .layering import Layering, layers, shells
from . import packing, network, transmissions, weights, layering

# The rest loads on first use (PEP 562), so that ``import granet`` costs the core
# pipeline only: scipy.stats, matplotlib, pyarrow and tqdm come with these.
_LAZY_MODULES = ("generate", "io", "analysis", "datasets", "plot", "report", "ensembles", "forces",
                 "rigidity", "frames")
_LAZY_NAMES = {"Ensemble": "ensembles", "ensemble": "ensembles"}


def __getattr__(name):
    import importlib
    if name in _LAZY_MODULES:
        value = importlib.import_module(f".{name}", __name__)
    elif name in _LAZY_NAMES:
        value = getattr(importlib.import_module(f".{_LAZY_NAMES[name]}", __name__), name)
    else:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(_LAZY_MODULES) | set(_LAZY_NAMES))


__version__ = "0.1.0"

__all__ = [
    "Packing", "top_surface",
    "Contacts", "Neighbours", "GrainGraph", "contacts", "navigation_map",
    "Transmission", "TransmissionReport", "transmission",
    "Propagation", "propagate", "Layering", "layers", "shells",
    "generate", "io", "analysis", "forces", "rigidity", "frames", "datasets", "weights", "plot", "report", "ensemble", "Ensemble",
    "GranetError", "InputError", "CycleError", "SupportError", "ConservationError",
    "LayeringError", "FormatError", "GranetWarning",
]
