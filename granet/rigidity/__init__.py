"""Rigidity of the contact network: rigid clusters, floppy modes, redundant bonds.

Which grains form rigid clusters, where the network is over-constrained and
how far it is from isostatic:

- :func:`rigid_clusters`: in 2D the pebble game (Jacobs & Thorpe, PRL 75,
  4051 (1995)) on the contact network, the (2,3) game for frictionless
  central forces and the (3,3) game on disks with rotations, frictional
  contacts constraining two degrees of freedom and sliding ones one (Henkes,
  Quint, Fily & Schwarz, PRL 116, 028301 (2016)); walls are rigid bodies. In
  3D, where no such count is exact, the rank of the rigidity matrix.

The game is a compiled kernel (``granet._jit``): one depth-first search per
pebble moved, no Python loop per bond or pebble.
"""

from ._clusters import SLIDING_TOL, Rigidity, rigid_clusters

__all__ = ["rigid_clusters", "Rigidity", "SLIDING_TOL"]
