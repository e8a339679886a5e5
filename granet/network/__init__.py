"""Stage 2 of the pipeline: the contact matrix K and the neighbour matrix C."""

from ._contacts import contacts
from ._graph import Contacts, GrainGraph, Neighbours
from ._navigation import navigation_map

__all__ = ["Contacts", "GrainGraph", "Neighbours", "contacts", "navigation_map"]
