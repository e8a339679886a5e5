"""The photoelastic grain solver's tables (PeGS, Kollmer & Daniels 2017): headerless positions and
adjacency lists (``_lists``, with the walls of the ``edge`` flags from ``_edges``) and the dense
adjacency matrices with their ``ParticleData`` (``_matrix``).

Read through :func:`granet.io.read_grains` / :func:`granet.io.read_contacts` (formats ``"pegs"``,
``"pegs-matrix"``); the names here are the readers they dispatch to.
"""

from ._lists import EDGE_WALLS, pegs_frames, read_pegs_contacts, read_pegs_grains
from ._matrix import is_dense_matrix, is_particle_data, read_pegs_matrix_contacts, read_pegs_matrix_grains

__all__ = ["read_pegs_grains", "read_pegs_contacts", "pegs_frames", "EDGE_WALLS", "read_pegs_matrix_grains",
           "read_pegs_matrix_contacts", "is_dense_matrix", "is_particle_data"]


def __dir__():
    """Only the readers (``__all__``); the modules stay reachable but are not listed."""
    return sorted(__all__)
