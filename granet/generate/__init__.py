"""Generators: deposition packings, q-model lattices, layered networks, perturbations.

- :func:`deposition`: sequential-deposition packings (Visscher & Bolsterli 1972),
  2D and 3D, with the supports each grain rests on.
- :func:`qmodel`: q-model lattices (Liu et al. 1995; Coppersmith et al. 1996).
- :func:`layered`: layered networks with prescribed n⁺, n⁻ per layer.
- :func:`displace`, :func:`remove`, :func:`insert`, :func:`tilt`: perturbations.
"""

from ._deposition import deposition, support_contacts
from ._layered import layered
from ._perturb import displace, insert, remove, supports_of, tilt
from ._qmodel import qmodel, qmodel_fractions

__all__ = ["deposition", "support_contacts", "qmodel", "qmodel_fractions", "layered",
           "displace", "remove", "insert", "tilt", "supports_of"]
