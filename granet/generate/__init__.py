"""Generators: deposition packings, q-model lattices, layered networks, perturbations."""

from ._deposition import deposition, support_contacts

__all__ = ["deposition", "support_contacts"]
