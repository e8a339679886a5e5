"""``python -m granet.cli`` is the ``granet`` program."""

import sys

from . import main

sys.exit(main())
