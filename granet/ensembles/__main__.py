"""``python -m granet.ensembles SPEC.toml --out DIR`` (same as ``granet ensemble``)."""

import sys

from ._cli import main

if __name__ == "__main__":
    sys.exit(main())
