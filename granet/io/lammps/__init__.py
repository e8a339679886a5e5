"""LAMMPS and LIGGGHTS: text dumps (``dump custom`` atoms, ``dump local`` contacts, the wall contacts
of ``fix wall/gran``), ``write_data`` files, and the run's log or input script, which says what the
dumped columns mean.

Read through :func:`granet.io.read_grains` / :func:`granet.io.read_contacts` (formats ``"lammps"``,
``"liggghts"``, ``"lammps-data"``); the names here are the readers they dispatch to. The modules
import in one direction, each only from those above it:

- ``_log``: the log and input-script meanings (no reader);
- ``_stream``: the snapshots of a dump and the ATOMS/ENTRIES block of one (no meaning);
- ``_atoms``: grains of a ``dump custom`` (stream, log);
- ``_columns``: which ``dump local`` columns are the ids and the vectors (log);
- ``_walls``: grain-wall rows of ``fix wall/gran`` (stream, log);
- ``_contacts``: contacts of a ``dump local``, their wall rows appended (stream, columns, walls, log);
- ``_data``: ``write_data`` files (the stream's gzip handling, log);
- ``_gravity``: what ``fix gravity`` in the log means for ``down`` and the weights (no reader);
- ``_write``: :func:`granet.io.write_dump`, a dump LAMMPS ``read_dump`` and OVITO read (stream, to append).
"""

from ._atoms import read_dump_grains
from ._contacts import read_dump_contacts
from ._data import is_data_file, read_data_grains
from ._gravity import lammps_gravity
from ._log import find_log
from ._stream import snapshots
from ._walls import read_dump_walls
from ._write import write_dump

__all__ = ["read_dump_grains", "read_dump_contacts", "read_dump_walls", "read_data_grains", "snapshots",
           "is_data_file", "find_log", "lammps_gravity", "write_dump"]


def __dir__():
    """Only the readers (``__all__``); the modules stay reachable but are not listed."""
    return sorted(__all__)
