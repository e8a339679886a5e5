"""``granet ensemble SPEC.toml --out DIR``: the command-line front end of :func:`ensemble`.

The CLI hooks it in with ``add_parser(subparsers)``; the parsed arguments
carry ``run=run`` (and ``func=run``), and ``run(args)`` returns the exit
status. ``python -m granet.ensembles`` runs it stand-alone.
"""

import argparse
import sys

from .._errors import GranetError, InputError
from .._progress import from_cli

__all__ = ["add_parser", "add_arguments", "run", "main", "parse_seeds"]

HELP = "run an ensemble of realisations (Dask) into a Parquet dataset"


def parse_seeds(text):
    """``"200"`` → 200 seeds 0…199; ``"100:150"`` → 100…149; ``"1,5,9"`` → those.

    Examples
    --------
    >>> parse_seeds("3"), parse_seeds("5:7"), parse_seeds("4,1")
    (3, [5, 6], [4, 1])
    """
    try:
        if ":" in text:
            a, b = text.split(":")
            return list(range(int(a), int(b)))
        if "," in text:
            return [int(s) for s in text.split(",") if s.strip()]
        return int(text)
    except ValueError:
        raise InputError(f"--seeds must be N, START:STOP or a comma list, got {text!r}") from None


def add_arguments(p):
    p.add_argument("spec", help="SPEC.toml (format: python -c 'import granet.ensembles as e; help(e)')")
    p.add_argument("--out", help="output directory (default: the spec's [ensemble] out)")
    p.add_argument("--seeds", help="N (0…N-1), START:STOP or a comma list (default: the spec's)")
    p.add_argument("--scheduler", help="address of a running Dask scheduler, or 'serial' "
                   "(default: start a local cluster)")
    p.add_argument("--workers", type=int, help="worker processes of the local cluster "
                   "(default: one per core)")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    p.add_argument("--progress", choices=["auto", "on", "off"], default="auto",
                   help="the progress bar on stderr: auto = only when stderr is a terminal (log "
                        "files and pipes get none; GRANET_PROGRESS=1/0 forces it), on = always, "
                        "off = never")
    p.set_defaults(run=run, func=run)
    return p


def add_parser(subparsers):
    """Add the ``ensemble`` subcommand to an ``argparse`` subparsers object."""
    p = subparsers.add_parser("ensemble", help=HELP, description=HELP + ". Re-running the same "
                              "command resumes an interrupted run.")
    return add_arguments(p)


def run(args):
    """Run the subcommand; returns the exit status (0 done, 1 error, 130 interrupted)."""
    from ._run import EnsembleError, ensemble, plan

    out = tasks = None
    try:
        seeds = parse_seeds(args.seeds) if args.seeds else None
        spec, tasks = plan(args.spec, seeds=seeds)
        out = args.out or spec["ensemble"].get("out")
        if not out:
            raise InputError("give --out DIR (or [ensemble] out in the spec)")
        ens = ensemble(args.spec, seeds=seeds, scheduler=args.scheduler, workers=args.workers,
                       out=out, progress=from_cli(args.quiet, args.progress))
    except KeyboardInterrupt:
        if out is not None:
            from ._store import done_keys

            keys = {t["key"] for t in tasks}
            print(f"\ninterrupted: {len(done_keys(out) & keys)} of {len(keys)} realisations are "
                  f"saved in {str(out)!r}; run the same command again to compute the rest",
                  file=sys.stderr)
        return 130
    except EnsembleError as exc:
        print(f"granet ensemble: {exc}", file=sys.stderr)
        for line in exc.failures[:20]:
            print(f"  {line}", file=sys.stderr)
        return 1
    except GranetError as exc:
        print(f"granet ensemble: {exc}", file=sys.stderr)
        return 1
    paths = ens.write_statistics()
    print(f"{len(ens.tasks)} realisations in {str(ens.out)!r} ({ens.computed} computed now)")
    for name, path in paths.items():
        print(f"  {name:8s} {path}")
    return 0


def main(argv=None):
    p = add_arguments(argparse.ArgumentParser(prog="python -m granet.ensembles", description=HELP))
    args = p.parse_args(argv)
    return args.run(args)
