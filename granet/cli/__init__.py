"""The ``granet`` command line: from a file (or nothing) to a report in one command.

Commands::

    granet analyze [INPUT ...] [--format F] [--rule R] [--load L] [--out DIR] [--demo]
    granet generate deposition N [...] -o FILE
    granet generate qmodel WIDTH DEPTH [...] -o FILE
    granet generate layered N_PLUS N_MINUS WIDTH DEPTH [...] -o FILE
    granet convert INPUT [CONTACTS] -o FILE
    granet info FILE
    granet ensemble SPEC.toml --out DIR        (granet.ensembles, with Dask)

Every command has ``--help``. Errors granet detects in the input are printed as
one line (``granet: error: …``) with exit status 1; usage errors exit with 2.
An unexpected failure (a bug) is also one line, ``granet: internal error: …``,
with status 1; set ``GRANET_DEBUG=1`` to see its traceback.

Examples
--------
>>> from granet.cli import main
>>> main(["generate", "deposition", "--help"])  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
SystemExit: 0
"""

import os
import sys
import warnings

from ._parser import build_parser

__all__ = ["main", "build_parser"]


def main(argv=None):
    """Run the ``granet`` program; returns the exit status (0 on success, 1 on a granet error).

    Parameters
    ----------
    argv : list of str, optional
        Arguments (default ``sys.argv[1:]``).
    """
    from .._errors import GranetError

    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "command", None):
        parser.print_help(sys.stderr)
        return 2
    with warnings.catch_warnings():
        if args.quiet:
            warnings.simplefilter("ignore")
        else:
            warnings.showwarning = _one_line_warning
        try:
            return args.run(args)
        except GranetError as e:
            print(f"granet: error: {_one_line(e)}", file=sys.stderr)
            return 1
        except (OSError, MemoryError) as e:
            print(f"granet: error: {_one_line(e)}", file=sys.stderr)
            return 1
        except KeyboardInterrupt:
            print("granet: interrupted", file=sys.stderr)
            return 130
        except Exception as e:  # a bug, not bad input: still one line unless asked
            if os.environ.get("GRANET_DEBUG"):
                raise
            print(f"granet: internal error: {type(e).__name__}: {_one_line(e)} (please report it; "
                  "set GRANET_DEBUG=1 for the traceback)", file=sys.stderr)
            return 1


def _one_line(e):
    return " ".join(str(e).split()) or type(e).__name__


def _one_line_warning(message, category, filename, lineno, file=None, line=None):
    print(f"granet: warning: {_one_line(message)}", file=sys.stderr)
