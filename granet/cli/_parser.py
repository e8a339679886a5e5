"""The argument parser of the ``granet`` program."""

import argparse
import textwrap

__all__ = ["build_parser"]

FORMATS = ["auto", "csv", "parquet", "graphml", "lammps", "liggghts", "pegs", "pegs-matrix", "rigidlibrary",
           "vtk"]


def _positive_int(text):
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}")
    return v


def _count(text):
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 0, got {text!r}") from None
    if v < 0:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 0, got {text!r}")
    return v


def _frame(text):
    if text in ("first", "last", "all"):
        return text
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a frame number, 'first' or 'last', got {text!r}") from None


def _common(p):
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bars, messages or warnings")


def _inputs(p):
    p.add_argument("--format", choices=FORMATS, default="auto",
                   help="input format (default: from the extension, the first bytes and the name)")
    p.add_argument("--frame", type=_frame, default=None,
                   help="timestep (LAMMPS/LIGGGHTS) or frame (PeGS) to read (default: the last)")
    _lammps_options(p)
    _text_tables(p)


def _lammps_options(p):
    p.add_argument("--log", default=None, metavar="FILE",
                   help="LAMMPS log.lammps or input script that defines the dumps' computes and "
                        "fixes (default: log.lammps beside the dump, when it names the dump)")
    p.add_argument("--columns", default=None, metavar="MAP",
                   help="contact column map, e.g. i=c_pl[1],j=c_pl[2],fx=c_pf[4]+c_pf[7] (a sum with +)")
    p.add_argument("--wall-contacts", default=None, dest="wall_contacts", metavar="FILE",
                   help="LAMMPS dump custom with the fix wall/gran ... contacts columns (grain-wall rows)")


def _line_number(text):
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a line number, got {text!r}") from None
    if v < 0:
        raise argparse.ArgumentTypeError(f"expected a line number >= 0, got {text!r}")
    return v


def _text_tables(p):
    """Options of text-table inputs (granet.io.read_grains: skiprows, header, comment, block)."""
    p.add_argument("--skiprows", type=_line_number, default=None,
                   help="text tables: lines to skip at the top (e.g. a parameter line)")
    p.add_argument("--header", type=_positive_int, default=None, metavar="LINE",
                   help="text tables: line number of the header (lines above it are skipped)")
    p.add_argument("--comment", default=None,
                   help="text tables: comment character (default #)")
    p.add_argument("--blocks", action="store_true",
                   help="one text file of two counted blocks: grains (block 0), then contacts (block 1)")


def build_parser():
    """The :class:`argparse.ArgumentParser` of ``granet`` (with every subcommand)."""
    from . import _commands as cmd

    top = argparse.ArgumentParser(
        prog="granet",
        description="Stress transmission in granular packings as directed acyclic contact "
                    "networks: layers, elements, force chains (Aste, Di Matteo & Galleani "
                    "d'Agliano 2002).")
    from .. import __version__

    top.add_argument("--version", action="version", version=f"granet {__version__}")
    sub = top.add_subparsers(dest="command", metavar="COMMAND")

    p = sub.add_parser("analyze", help="the whole analysis of a packing, as report.html and tables",
                       description=textwrap.fill(
                           "Import a packing (or use the default dataset), build the contacts K, "
                           "the navigation map C and the transmission Q, propagate the weights, "
                           "find the layers and elements, run the statistics and write "
                           "report.html with CSV/Parquet tables into --out (atomically: on error "
                           "nothing is left half-written).", 79),
                       epilog="examples:\n"
                              "  granet analyze --out granet-demo            # the default dataset\n"
                              "  granet analyze grains.csv contacts.csv -o out\n"
                              "  granet analyze grains.dump contacts.dump --frame 702000 -o out\n"
                              "  granet analyze pk.csv --load strip:10,20 --rule random -o out",
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("inputs", nargs="*", metavar="INPUT",
                   help="grains file, optionally followed by a contacts file; none: the default "
                        "dataset (same as --demo)")
    _inputs(p)
    p.add_argument("--demo", action="store_true", help="analyse the default dataset")
    p.add_argument("--rule", default="auto",
                   help="transmission rule: uniform, random, balance, measured, dirichlet:A; "
                        "auto (default): measured when the contacts carry forces, else uniform")
    p.add_argument("--orientation", default="down", choices=["down", "supports"],
                   help="orient contacts by height along gravity (default), or by the supports "
                        "recorded with generated packings (exact; see granet.transmission)")
    p.add_argument("--load", default="none",
                   help="external load: none (default), pressure[:TOTAL], point:X[,Y][:TOTAL], "
                        "strip:LO,HI[:TOTAL]")
    p.add_argument("--neighbours", default="set", choices=["set", "delaunay", "radical", "contacts"],
                   help="navigation map C (default: set Voronoi)")
    p.add_argument("--box", default=None,
                   help="horizontal periods W or W1,W2 (default: from the file, else open)")
    p.add_argument("--seed", type=_count, default=0, help="seed of random rules and bootstraps")
    p.add_argument("--n-boot", type=_count, default=100, dest="n_boot",
                   help="bootstrap replicates of the per-layer fits (default 100)")
    p.add_argument("--no-fragility", action="store_false", dest="fragility",
                   help="skip the fragility response (removing the central grain and "
                        "re-settling what rested on it)")
    p.add_argument("--forces", nargs="?", type=float, const=0.5, default=None, metavar="MU",
                   help="also solve the vector force balance (friction MU, default 0.5) and compare "
                        "the scalar rules with its loads")
    p.add_argument("--tables", choices=["csv", "parquet", "both"], default="both",
                   help="table format(s) written beside the report (default both)")
    p.add_argument("-o", "--out", default="granet-report", help="output folder (default granet-report)")
    _common(p)
    p.set_defaults(run=cmd.analyze)

    g = sub.add_parser("generate", help="write a generated packing (CSV or GraphML)",
                       description="Generate a packing and write it in granet's CSV form (grains "
                                   "file plus <name>_contacts file) or as one GraphML file.")
    gs = g.add_subparsers(dest="kind", metavar="KIND", required=True)

    def out_args(q):
        q.add_argument("-o", "--out", required=True,
                       help="grains file (.csv, .tsv, .parquet) or one .graphml file")
        q.add_argument("--contacts", default=None,
                       help="contacts file (default: <name>_contacts.<ext> beside --out)")
        q.add_argument("--seed", type=_count, default=None, help="random seed")
        _common(q)
        q.set_defaults(run=cmd.generate)

    q = gs.add_parser("deposition", help="sequential deposition (Visscher & Bolsterli 1972)",
                      description="Grains dropped one at a time into a horizontally periodic box, "
                                  "each resting on D supports or the floor.")
    q.add_argument("n", type=_positive_int, help="number of grains")
    q.add_argument("--dim", type=int, choices=[2, 3], default=2)
    q.add_argument("--radii", default="1", help="radius R, or A,B for uniform in [A, B] (default 1)")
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
    q.add_argument("--dim", type=int, choices=[2, 3], default=2)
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

    c = sub.add_parser("convert", help="convert between file formats",
                       description="Read grains (and contacts) in any supported format and write "
                                   "them as CSV/TSV/Parquet (grains + <name>_contacts), GraphML or "
                                   "VTK PolyData (.vtp, for ParaView; needs granet[vtk]).")
    c.add_argument("inputs", nargs="+", metavar="INPUT", help="grains file [contacts file]")
    _inputs(c)
    c.add_argument("-o", "--out", required=True, help="output file (.csv, .tsv, .parquet, .graphml, .vtp)")
    c.add_argument("--contacts", default=None, help="contacts output file (CSV/Parquet output)")
    _common(c)
    c.set_defaults(run=cmd.convert)

    i = sub.add_parser("info", help="what is in a file: format, grains, contacts, frames, columns",
                       description="Describe a file: its format, number of grains and contacts, "
                                   "frames or timesteps, and columns.")
    i.add_argument("file")
    i.add_argument("--format", choices=FORMATS, default="auto")
    _lammps_options(i)
    _text_tables(i)
    _common(i)
    i.set_defaults(run=cmd.info)

    try:  # ``granet ensemble`` (granet.ensembles, needs Dask)
        from ..ensembles._cli import add_parser as add_ensemble
    except ImportError:
        pass
    else:
        add_ensemble(sub)
    return top
