"""The argument parser of the ``granet`` program.

Every subcommand is built by one small function (``_add_analyze``,
``_add_generate`` …) from shared option groups (``_inputs``, ``_transmission``,
``_common``), so a new option goes into exactly one place. Every option shows
its default in ``--help`` (:class:`HelpFormatter`).
"""

import argparse
import functools
import textwrap

__all__ = ["build_parser", "HelpFormatter", "FORMATS", "RULES", "ORIENTATIONS"]

FORMATS = ["auto", "csv", "parquet", "graphml", "lammps", "liggghts", "pegs", "pegs-matrix", "rigidlibrary",
           "vtk"]
#: Spellings of ``--rule`` (``dirichlet:A`` takes a number).
RULES = ["auto", "uniform", "random", "dirichlet:A", "balance", "measured", "stored"]
#: Spellings of ``--orientation``.
ORIENTATIONS = ["auto", "down", "supports", "force"]


class HelpFormatter(argparse.RawDescriptionHelpFormatter):
    """Keeps descriptions and epilogs as written and appends ``(default: …)`` to every option.

    Options whose help already says ``(default…`` keep their own wording (used
    where the default is computed, e.g. "from the file"); on/off flags show none.
    """

    def _get_help_string(self, action):
        text = action.help or ""
        if "(default" in text or not action.option_strings or action.nargs == 0:
            return text
        if action.default is argparse.SUPPRESS:
            return text
        return f"{text} (default: %(default)s)"


def _parser_class():
    """Subparsers made with this class show their defaults (also ones other modules add)."""
    return functools.partial(argparse.ArgumentParser, formatter_class=HelpFormatter)


def _whole_number(lo, what, below=None):
    """An argparse type: ``text`` as an int >= ``lo``; otherwise the error "expected
    {what}" (or "expected {below}" for a number below ``lo``), naming the text given."""
    def parse(text):
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}") from None
        if v < lo:
            raise argparse.ArgumentTypeError(f"expected {below or what}, got {text!r}")
        return v

    return parse


_positive_int = _whole_number(1, "a positive integer")
_count = _whole_number(0, "a whole number >= 0")
_line_number = _whole_number(0, "a line number", "a line number >= 0")


def _count_or_auto(text):
    return "auto" if text == "auto" else _whole_number(0, "a whole number >= 0 or auto")(text)


def _frame(text):
    if text in ("first", "last", "all"):
        return text
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a frame number, 'first' or 'last', got {text!r}") from None


def _finish(p, run):
    """End a subcommand's parser: the options every command has, and the function it runs."""
    _common(p)
    p.set_defaults(run=run)
    return p


def _common(p):
    p.add_argument("-q", "--quiet", action="store_true",
                   help="no progress bars, messages or warnings (errors are still printed)")
    p.add_argument("--progress", choices=["auto", "on", "off"], default="auto",
                   help="progress bars on stderr: auto = only when stderr is a terminal (log "
                        "files and pipes get none; GRANET_PROGRESS=1/0 forces them), on = always, "
                        "off = never")


def _inputs(p):
    p.add_argument("--format", choices=FORMATS, default="auto",
                   help="input format; auto: from the extension, the first bytes and the name")
    p.add_argument("--frame", type=_frame, default=None,
                   help="timestep (LAMMPS/LIGGGHTS) or frame (PeGS) to read (default: the last)")
    _lammps_options(p)
    _text_tables(p)


def _lammps_options(p):
    p.add_argument("--log", default=None, metavar="FILE",
                   help="LAMMPS log.lammps or input script that defines the dumps' computes and "
                        "fixes (default: log.lammps beside the dump, when it names the dump)")
    p.add_argument("--columns", default=None, metavar="MAP",
                   help="contact column map, e.g. i=c_pl[1],j=c_pl[2],fx=c_pf[4]+c_pf[7] (a sum with +) "
                        "(default: from --log, else the reader's known column names)")
    p.add_argument("--wall-contacts", default=None, dest="wall_contacts", metavar="FILE",
                   help="LAMMPS dump custom with the fix wall/gran ... contacts columns (grain-wall "
                        "rows) (default: none, no wall forces)")
    p.add_argument("--wall-flag", default=None, dest="wall_flag", choices=("auto", "all", "force"),
                   help="which rows of the LAMMPS wall dump touch the wall: auto = the contact flag "
                        "f_ID[1], or every row when the log's dump_modify thresh keeps only touching "
                        "atoms; all = every row; force = rows with a non-zero wall force (default: auto)")


def _text_tables(p):
    """Options of text-table inputs (granet.io.read_grains: skiprows, header, comment, block)."""
    p.add_argument("--skiprows", type=_line_number, default=None,
                   help="text tables: lines to skip at the top (e.g. a parameter line) (default: none)")
    p.add_argument("--header", type=_positive_int, default=None, metavar="LINE",
                   help="text tables: line number of the header (lines above it are skipped) "
                        "(default: the reader's own detection)")
    p.add_argument("--comment", default=None,
                   help="text tables: comment character (default #)")
    p.add_argument("--blocks", action="store_true",
                   help="one text file of two counted blocks: grains (block 0), then contacts (block 1)")


def _gravity_kind(text):
    if text in ("down", "none") or (text.startswith("wall:") and text[5:].strip()):
        return text
    raise argparse.ArgumentTypeError(f"{text!r}: use down, none or wall:NAME (a wall of the contacts "
                                     "table, e.g. wall:ymax)")


def _gravity(p):
    p.add_argument("--down", default=None, metavar="GX,GY[,GZ]",
                   help="direction of gravity, one component per axis, e.g. 0,1 for image "
                        "coordinates (y grows downward); write --down=-1,0 when the first "
                        "component is negative (default: minus the last axis, 0,-1 or 0,0,-1)")


def _transmission(p):
    p.add_argument("--rule", default="auto",
                   help="transmission rule: uniform (η = 1/s), random (q-model), dirichlet:A, "
                        "balance, measured (contact forces), stored (the fractions q of the "
                        "contacts table); auto: measured when the contacts carry forces, stored "
                        "when they carry fractions q, else uniform")
    p.add_argument("--orientation", default="auto",
                   help="which grain of a contact passes weight to the other: down = the higher "
                        "one along gravity; supports = the one the contacts table names in its "
                        "'sender' column (exact for generated packings); force = the one whose "
                        "measured force pushes the other down (rule measured); auto: force for "
                        "measured vector forces, else supports when the table has a sender "
                        "column, else down")
    _gravity(p)


def _add_analyze(sub, cmd):
    p = sub.add_parser(
        "analyze", help="the whole analysis of a packing, as report.html and tables",
        description=textwrap.fill(
            "Import a packing (or use a bundled dataset), build the contacts K, the navigation "
            "map C and the transmission Q, propagate the weights, find the layers and elements, "
            "run the statistics and write report.html with CSV/Parquet tables into --out "
            "(atomically: on error nothing is left half-written). It prints where the contacts "
            "came from, the rule and the orientation it used.", 79),
        epilog="examples:\n"
               "  granet analyze --out granet-demo            # the default dataset\n"
               "  granet analyze --demo qmodel-2d -o q        # a bundled dataset by name\n"
               "  granet datasets                             # list the bundled datasets\n"
               "  granet analyze grains.csv contacts.csv -o out\n"
               "  granet analyze grains.dump contacts.dump --frame 702000 -o out\n"
               "  granet analyze grains.dump contacts.dump --frames all -o run   # every frame\n"
               "  granet analyze positions.txt adjacency.txt --down 0,1 -o out   # image y down\n"
               "  granet analyze pk.csv --load strip:10,20 --rule random -o out")
    p.add_argument("inputs", nargs="*", metavar="INPUT",
                   help="grains file, optionally followed by a contacts file; none: the default "
                        "dataset (same as --demo)")
    _inputs(p)
    p.add_argument("--demo", nargs="?", const="", default=None, metavar="NAME",
                   help="analyse a bundled dataset, listed by `granet datasets` (default "
                        "NAME: deposition-2d)")
    _transmission(p)
    p.add_argument("--contact-tol", type=float, default=1e-6, dest="contact_tol",
                   help="without a contacts file, grains i, j touch when their gap is at most "
                        "TOL·(r_i + r_j)/2")
    p.add_argument("--load", default="none",
                   help="external load: none, pressure[:TOTAL], point:X[,Y][:TOTAL], "
                        "strip:LO,HI[:TOTAL]")
    p.add_argument("--neighbours", default="set", choices=["set", "delaunay", "radical", "contacts"],
                   help="navigation map C: set Voronoi (the paper's), Delaunay of the centres, "
                        "radical (power) tessellation, or the contacts themselves")
    p.add_argument("--box", default=None,
                   help="horizontal periods W or W1,W2 (default: from the file, else open)")
    p.add_argument("--seed", type=_count, default=0, help="seed of random rules and bootstraps")
    p.add_argument("--n-boot", type=_count_or_auto, default="auto", dest="n_boot",
                   help="bootstrap replicates of the per-layer fits; auto: sized to the data "
                        "(50-200 replicates, and goodness-of-fit samples of 10^4 values with "
                        "sqrt(n)-scaled KS distances above 10^4 grains); a number: that many, "
                        "with full-size goodness-of-fit samples (slower)")
    p.add_argument("--no-fragility", action="store_false", dest="fragility",
                   help="skip the fragility response (removing the central grain and "
                        "re-settling what rested on it)")
    p.add_argument("--forces", nargs="?", type=float, const=0.5, default=None, metavar="MU",
                   help="also solve the vector force balance (friction MU, default 0.5): with "
                        "measured forces in the input, the solved network joins the comparison "
                        "with them (model_vs_measured.csv, always written for measured forces); "
                        "without, the scalar rules are compared with its loads")
    p.add_argument("--force-samples", type=_count, default=0, dest="force_samples", metavar="N",
                   help="with measured forces and --forces: also N samples of the force-network "
                        "ensemble as a row of the comparison (slow: minutes for 100 grains)")
    p.add_argument("--gravity", type=_gravity_kind, default="down", metavar="down|none|wall:NAME",
                   help="down: gravity along --down; none: no gravity in the plane of the data "
                        "(photoelastic disks lying flat, forces from the boundaries): the weight "
                        "model is skipped and the report shows the measured force network; "
                        "wall:NAME: the load of wall NAME (e.g. wall:ymax) stands in for gravity, "
                        "along its inward normal (or --down), the opposite wall is the floor, and "
                        "the measured wall forces check the model")
    p.add_argument("--rigidity", nargs="?", type=float, const=0.0, default=None, metavar="MU",
                   help="also write rigid_clusters and rigidity tables (pebble game; with MU > 0 "
                        "and measured forces the frictional game)")
    p.add_argument("--topology", action="store_true",
                   help="also write persistence_diagram and betti tables (needs granet[topology])")
    p.add_argument("--tables", choices=["csv", "parquet", "both"], default="both",
                   help="table format(s) written beside the report")
    p.add_argument("-o", "--out", default="granet-report", help="output folder")
    _frames_options(p)
    return _finish(p, cmd.analyze)


def _frame_selection(text):
    if text == "all":
        return text
    parts = text.split(":")
    try:
        if len(parts) not in (2, 3):
            raise ValueError
        [int(v) for v in parts if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected all or A:B[:STEP] (0-based positions), got "
                                         f"{text!r}") from None
    return text


def _frames_options(p):
    f = p.add_argument_group("frames (a sequence: every frame analysed, then tracked)")
    f.add_argument("--frames", type=_frame_selection, default=None, metavar="all|A:B:STEP",
                   help="analyse every frame (all) or positions A:B:STEP of the grains file's "
                        "frames, one Dask task each, and track the contacts through them: "
                        "writes frames.csv, contact_lifetimes.csv, frames/ (per-frame Parquet) "
                        "and a time-series report.html into --out; a killed run continues where "
                        "it stopped (default: one frame, see --frame)")
    f.add_argument("--scheduler", default=None, metavar="ADDR",
                   help="with --frames: a Dask scheduler address (tcp://host:8786), or serial "
                        "(no Dask) (default: a local cluster of --workers processes)")
    f.add_argument("--workers", type=_positive_int, default=None, metavar="N",
                   help="with --frames: worker processes of the local cluster (default: the "
                        "number of cores)")
    f.add_argument("--vtk", action="store_true",
                   help="with --frames: also write frames.pvd, one .vtp per frame (in frames_vtk/) for "
                        "ParaView: grains with their results, contacts with force and chain "
                        "(needs granet[vtk])")


def _add_generate(sub, cmd):
    g = sub.add_parser("generate", help="write a generated packing (CSV or GraphML)",
                       description="Generate a packing and write it in granet's CSV form (grains "
                                   "file plus <name>_contacts file) or as one GraphML file.")
    gs = g.add_subparsers(dest="kind", metavar="KIND", required=True, parser_class=_parser_class())

    def out_args(q):
        q.add_argument("-o", "--out", required=True,
                       help="grains file (.csv, .tsv, .parquet) or one .graphml file")
        q.add_argument("--contacts", default=None,
                       help="contacts file (default: <name>_contacts.<ext> beside --out)")
        q.add_argument("--seed", type=_count, default=None,
                       help="random seed (default: fresh entropy, a different packing each run)")
        _finish(q, cmd.generate)

    q = gs.add_parser("deposition", help="sequential deposition (Visscher & Bolsterli 1972)",
                      description="Grains dropped one at a time into a horizontally periodic box, "
                                  "each resting on D supports or the floor.")
    q.add_argument("n", type=_positive_int, help="number of grains")
    q.add_argument("--dim", type=int, choices=[2, 3], default=2, help="dimension D")
    q.add_argument("--radii", default="1",
                   help="R (all equal), A,B (uniform in [A, B]) or bidisperse:R_SMALL,R_LARGE"
                        "[,FRAC_LARGE] (FRAC_LARGE of the grains large, default 0.5, in random "
                        "order)")
    q.add_argument("--width", type=float, default=None,
                   help="horizontal period (default: about as high as wide)")
    out_args(q)
    q = gs.add_parser("qmodel", help="q-model lattice (Coppersmith et al. 1996)",
                      description="A lattice where every site passes random fractions of its "
                                  "weight to N sites below; the contacts file keeps the "
                                  "fractions (columns sender, q).")
    q.add_argument("width", type=_positive_int, help="sites per row (per side in 3D)")
    q.add_argument("depth", type=_positive_int, help="number of rows")
    q.add_argument("--supports", type=int, default=2, help="N supports (2, 3 in 2D; 3, 4 in 3D)")
    q.add_argument("--dim", type=int, choices=[2, 3], default=2, help="dimension D")
    q.add_argument("--law", default="uniform",
                   help="fraction law: uniform, binary, dirichlet:A, beta:A,B, q0:P "
                        "(see granet.generate.qmodel_fractions)")
    out_args(q)
    q = gs.add_parser("layered", help="layered network with prescribed n+ and n-",
                      description="A layered transmission network; element e of layer v is "
                                  "drawn at height depth - v - 1/2. Analyse it with "
                                  "--neighbours contacts to keep its layers.")
    q.add_argument("n_plus", type=float, help="n+ of every element")
    q.add_argument("n_minus", type=float, help="n- of every element")
    q.add_argument("width", type=_positive_int, help="elements in layer 0")
    q.add_argument("depth", type=_positive_int, help="number of layers")
    q.add_argument("--random", action="store_true", help="random wide network instead of regular")
    out_args(q)
    return g


def _add_convert(sub, cmd):
    c = sub.add_parser("convert", help="convert between file formats",
                       description="Read grains (and contacts) in any supported format and write "
                                   "them as CSV/TSV/Parquet (grains + <name>_contacts), GraphML or "
                                   "VTK PolyData (.vtp, for ParaView; needs granet[vtk]).")
    c.add_argument("inputs", nargs="+", metavar="INPUT", help="grains file [contacts file]")
    _inputs(c)
    c.add_argument("-o", "--out", required=True, help="output file (.csv, .tsv, .parquet, .graphml, .vtp)")
    c.add_argument("--contacts", default=None,
                   help="contacts output file, for CSV/Parquet output (default: "
                        "<name>_contacts.<ext> beside --out)")
    return _finish(c, cmd.convert)


def _add_info(sub, cmd):
    i = sub.add_parser("info", help="what is in a file: format, grains, contacts, frames, columns",
                       description="Describe a file: its format, number of grains and contacts, "
                                   "frames or timesteps, and columns.")
    i.add_argument("file", help="the file to describe (grains, contacts or GraphML)")
    i.add_argument("--format", choices=FORMATS, default="auto",
                   help="input format; auto: from the extension, the first bytes and the name")
    _lammps_options(i)
    _text_tables(i)
    return _finish(i, cmd.info)


def _add_datasets(sub, cmd):
    d = sub.add_parser("datasets", help="list the bundled datasets (for analyze --demo NAME)",
                       description="The packings bundled with granet: name, size, what they are "
                                   "and the command (with its seed) that made them.")
    d.add_argument("name", nargs="?", default=None,
                   help="show one dataset in full (default: list them all)")
    return _finish(d, cmd.datasets)


def build_parser():
    """The :class:`argparse.ArgumentParser` of ``granet`` (with every subcommand)."""
    from . import _commands as cmd
    from .. import __version__

    top = argparse.ArgumentParser(
        prog="granet", formatter_class=HelpFormatter,
        description="Stress transmission in granular packings as directed acyclic contact "
                    "networks: layers, elements, force chains (Aste, Di Matteo & Galleani "
                    "d'Agliano 2002). `python -m granet` is the same program.")
    top.add_argument("--version", action="version", version=f"granet {__version__}")
    # every subparser (also ones added by other modules) shows its defaults
    sub = top.add_subparsers(dest="command", metavar="COMMAND", parser_class=_parser_class())
    _add_analyze(sub, cmd)
    _add_generate(sub, cmd)
    _add_convert(sub, cmd)
    _add_info(sub, cmd)
    _add_datasets(sub, cmd)
    try:  # ``granet ensemble`` (granet.ensembles, needs Dask)
        from ..ensembles._cli import add_parser as add_ensemble
    except ImportError:
        pass
    else:
        add_ensemble(sub)
    return top
