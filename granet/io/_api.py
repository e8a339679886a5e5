"""The private io helpers the rest of granet uses, in one place.

granet's other subpackages (forces, rigidity, analysis, report, datasets, cli) and the tests
outside ``tests/io`` import io's helpers from here and from :mod:`granet.io`, never from an io
module or a format subpackage (``lammps``, ``pegs``, ``tables``, …), so that those can be
reorganised without touching their users (tests/test_imports.py checks it). Not public: these
names carry no promise to users.
"""

from ._common import EXACT_FLOATS, atomic_path, clean_stale, temp_prefix, usual_mode
from ._frames import selected_labels
from .lammps import find_log as find_lammps_log
from .lammps import snapshots
from .lammps import lammps_gravity
from .tables._normal import FLOOR_WALLS, check_contacts, wall_rows

__all__ = ["EXACT_FLOATS", "atomic_path", "clean_stale", "temp_prefix", "usual_mode", "find_lammps_log",
           "snapshots", "lammps_gravity", "FLOOR_WALLS", "check_contacts", "wall_rows", "selected_labels"]
