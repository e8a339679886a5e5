"""``granet analyze ... --frames``: every frame of a sequence analysed on Dask, then tracked."""

import sys
from pathlib import Path

from .._errors import InputError
from .._progress import from_cli

__all__ = ["analyze_frames", "check_frame_options"]

#: analyze options that apply to one frame only, with their defaults: --frames refuses them.
_ONE_FRAME = {"frame": None, "demo": None, "rule": "auto", "orientation": "auto", "load": "none",
              "neighbours": "set", "columns": None, "wall_contacts": None, "forces": None,
              "rigidity": None, "topology": False, "skiprows": None, "header": None,
              "comment": None, "blocks": False}


def check_frame_options(args):
    """``--scheduler``, ``--workers`` and ``--vtk`` only with ``--frames``."""
    given = [f"--{k}" for k in ("scheduler", "workers", "vtk") if getattr(args, k, None)]
    if given:
        raise InputError(f"{', '.join(given)} appl{'ies' if len(given) == 1 else 'y'} to a "
                         "sequence: add --frames all (or A:B:STEP)")


def _say(args, text):
    if not args.quiet:
        print(text, file=sys.stderr)


def analyze_frames(args, down=None):
    """Run ``granet analyze --frames``; ``down`` is ``--down`` parsed (a vector or None)."""
    from .. import ensembles
    from ._inputs import parse_box

    bad = [k for k, v in _ONE_FRAME.items() if getattr(args, k, v) != v]
    if bad:
        raise InputError("--frames analyses each frame's measured force network; "
                         f"{', '.join('--' + k.replace('_', '-') for k in bad)} appl"
                         f"{'ies' if len(bad) == 1 else 'y'} to one frame (drop "
                         f"{'it' if len(bad) == 1 else 'them'}, or give --frame instead)")
    if not 1 <= len(args.inputs) <= 2:
        raise InputError("--frames needs the grains source (a dump, a PeGS table, a directory or "
                         f"a glob pattern) and optionally the contacts source; got {len(args.inputs)}")
    if args.log is not None and not Path(args.log).is_file():
        raise InputError(f"{args.log!r} (--log): no such file")
    out = Path(args.out)
    if str(out.parent) and not out.parent.is_dir():
        raise InputError(f"cannot write {str(out)!r}: folder {str(out.parent)!r} does not exist")
    read = {}
    if args.format != "auto":
        read["format"] = args.format
    if args.wall_flag is not None:
        read["wall_flag"] = args.wall_flag
    if down is not None:
        read["down"] = down
    box = parse_box(args.box)
    if box is not None:
        read["box"] = box
    grains = args.inputs[0]
    contacts = args.inputs[1] if len(args.inputs) == 2 else None
    scheduler = args.scheduler
    progress = from_cli(args.quiet, args.progress)
    _say(args, f"granet: frames {args.frames} of {grains}" + (f" + {contacts}" if contacts else "")
         + f" on {'this process' if scheduler == 'serial' else scheduler or 'a local Dask cluster'}")
    run = ensembles.analyze_frames(
        grains, contacts, out=out, frames=args.frames, log=args.log, scheduler=scheduler,
        workers=args.workers, progress=progress, read=read,
        gravity=False if args.gravity == "none" else "auto", seed=args.seed)
    files = ["frames.csv", "contact_lifetimes.csv", "frames/", "report.html"]
    if args.vtk:
        _vtk(run)
        files.append("frames.pvd (frames_vtk/)")
    f = run.frames
    _say(args, f"granet: {len(f)} frames ({run.computed} computed now, {len(f) - run.computed} "
               f"already done); {int(f['contacts_made'].sum())} contacts made, "
               f"{int(f['contacts_broken'].sum())} broken, {len(run.lifetimes)} contact runs; "
               f"{', '.join(files)} in {out}")
    return 0


def _vtk(run):
    """``DIR/frames.pvd`` (its .vtp files in ``DIR/frames_vtk/``) from the per-frame grains and
    contacts tables, one frame at a time."""
    import pandas as pd

    from .. import io as gio

    base = run.out / "frames"

    def frames():
        for label in run.frames["frame"].tolist():
            # pandas' reader, not pyarrow's to_pandas: only it restores attrs["periods"] (the box
            # write_vtp splits periodic contacts at) under pyarrow < 15
            g = pd.read_parquet(base / "grains" / f"frame={label}.parquet")
            c = pd.read_parquet(base / "contacts" / f"frame={label}.parquet")
            attrs = dict(g.attrs)
            g = g.drop(columns="frame")
            g.attrs = attrs
            yield label, g, c.drop(columns="frame")

    return gio.write_pvd(run.out / "frames.pvd", frames(), folder=run.out / "frames_vtk")
