"""``python -m granet`` is the ``granet`` program (see :mod:`granet.cli`)."""

import sys

from .cli import main

if __name__ == "__main__":
    sys.exit(main())
