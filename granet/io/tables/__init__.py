"""Tables: the normal form and its conversion to granet's objects (``_normal``: checks,
:func:`granet.io.from_tables`, :func:`granet.io.to_tables`), delimited text (CSV, TSV, whitespace;
``_csv`` with ``_blocks`` for comments, preambles and counted blocks) and Parquet, the metadata
line granet's writers add (``_meta``), and the writers (``_write``).

Every other format's reader checks its tables with ``_normal``; this package imports no other
format. Its public names are those of :mod:`granet.io`.
"""

from ._csv import CONTACT_ALIASES, GRAIN_ALIASES, read_contacts_csv, read_grains_csv
from ._normal import FLOOR_WALLS, from_tables, to_tables
from ._write import (contact_results, grain_results, transmission_table, write_contacts, write_grains,
                     write_table)

__all__ = ["read_grains_csv", "read_contacts_csv", "GRAIN_ALIASES", "CONTACT_ALIASES", "from_tables",
           "to_tables", "FLOOR_WALLS", "write_table", "write_grains", "write_contacts", "grain_results",
           "contact_results", "transmission_table"]


def __dir__():
    """Only the readers, converters and writers (``__all__``); the modules stay reachable."""
    return sorted(__all__)
