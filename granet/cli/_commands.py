"""The commands of the ``granet`` program: analyze, generate, convert, info."""

import sys
from pathlib import Path

import numpy as np
import pandas as pd

from .. import generate as gen
from .. import io as gio
from .._errors import FormatError, GranetError, InputError
from .._progress import from_cli, wanted
from ..io._api import find_lammps_log, snapshots
from ._inputs import (detect, lammps_gravity, lammps_options, parse_box, read_packing, read_tables,
                      text_options)

__all__ = ["analyze", "generate", "convert", "info", "datasets", "default_packing", "parse_down",
           "parse_radii", "progress"]

def default_packing(name=None):
    """A bundled dataset as ``(pk, K, forces, source, provenance)`` (default :data:`granet.datasets.DEFAULT`).

    ``provenance`` records the dataset's name, the command and the seed that
    made it (its manifest entry), for the report's parameters.
    """
    from .. import datasets

    name = name or datasets.DEFAULT
    pk, K = datasets.load(name)
    meta = datasets.info(name)
    desc = meta.get("description", "")
    prov = {"dataset": name, "dataset_command": meta.get("command"), "dataset_seed": meta.get("seed")}
    return pk, K, None, f"granet dataset {name!r}" + (f" ({desc})" if desc else ""), prov


def _say(args, text):
    if not args.quiet:
        print(text, file=sys.stderr)


def progress(args):
    """Whether to draw progress bars: ``--progress on/off``, or auto = ``GRANET_PROGRESS``
    when set, else whether stderr is a terminal (:mod:`granet._progress`)."""
    return wanted(from_cli(args.quiet, args.progress))


def parse_down(text, dim=None):
    """``--down`` as a vector: ``"0,1"`` → ``array([0., 1.])``, checked against ``dim``.

    Examples
    --------
    >>> parse_down("0,1", 2).tolist()
    [0.0, 1.0]
    >>> parse_down("0,0", 2)
    Traceback (most recent call last):
    ...
    granet._errors.InputError: --down 0,0 is the zero vector; give the direction of gravity, e.g. 0,1 for image coordinates
    """
    if text is None:
        return None
    try:
        v = np.array([float(t) for t in text.split(",")])
    except ValueError:
        raise InputError(f"--down needs comma-separated numbers such as 0,1 or 0,0,-1, got {text!r}") from None
    if not np.all(np.isfinite(v)):
        raise InputError(f"--down components must be finite numbers, got {text!r}")
    if not np.any(v):
        raise InputError(f"--down {text} is the zero vector; give the direction of gravity, "
                         "e.g. 0,1 for image coordinates")
    if dim is not None and v.size != dim:
        raise InputError(f"--down {text} has {v.size} component(s) but the packing is {dim}D; "
                         f"give {dim} (e.g. {'0,1' if dim == 2 else '0,0,1'})")
    return v


def _resolve_rule(rule, K, forces):
    """The rule to use and why (``--rule auto`` looks at what the contacts table carries)."""
    has_q = K is not None and "q" in K.attrs
    if rule != "auto":
        from ..report import parse_rule

        parse_rule(rule)  # an unknown spelling fails here, before anything is printed
        if rule == "measured" and forces is None:
            raise InputError("rule 'measured' needs contact forces (the input has none); "
                             "choose another --rule")
        if rule == "stored" and not has_q:
            raise InputError("--rule stored needs a contacts table with fractions (columns "
                             "sender, q), e.g. from `granet generate qmodel`; this input has none")
        return rule, "chosen with --rule"
    if forces is not None:
        return "measured", "auto: the contacts carry forces"
    if has_q:
        return "stored", "auto: the contacts table stores the fractions q"
    return "uniform", "auto: no forces or fractions in the input"


def _resolve_orientation(orientation, rule, K, forces=None):
    """The orientation to use and why (``auto``: by the measured vector forces when the rule is
    measured, else the recorded senders when there are some, else by height)."""
    has_sender = K is not None and "sender" in K.attrs
    if rule == "stored":
        if orientation not in ("auto", "supports"):
            raise InputError("--rule stored follows the stored senders (--orientation supports), "
                             f"not --orientation {orientation}")
        return "supports", "the stored fractions go from each sender to the other grain"
    if orientation != "auto":
        return orientation, "chosen with --orientation"
    if rule == "measured" and forces is not None and np.ndim(forces) == 2:
        return "force", ("auto: vector contact forces; each contact passes weight from the grain "
                         "that pushes down to the grain pushed")
    if has_sender:
        return "supports", "auto: the contacts table records which grain rests on which (sender)"
    return "down", "auto: the higher grain of each contact, along gravity, passes weight to the lower"


def _vector(v):
    return "(" + ", ".join(f"{x:g}" for x in v) + ")"


def analyze(args):
    from .. import report
    from ..network import contacts as find_contacts

    from ._frames import analyze_frames, check_frame_options

    if getattr(args, "frames", None) is not None:
        return analyze_frames(args, parse_down(args.down))
    check_frame_options(args)
    if args.demo is not None and args.inputs:
        raise InputError("give input files or --demo, not both")
    out = Path(args.out)
    if str(out.parent) and not out.parent.is_dir():
        raise InputError(f"cannot write {str(out)!r}: folder {str(out.parent)!r} does not exist")
    if out.exists() and not out.is_dir():
        raise InputError(f"cannot write the report into {str(out)!r}: it is a file")
    down = parse_down(args.down)
    prov = {}
    gravity = getattr(args, "gravity", "down")
    if args.inputs:
        notes = []
        load_wall = gravity[5:].strip() if gravity.startswith("wall:") else None
        pk, K, forces, source = read_packing(args.inputs, args.format, args.frame,
                                             parse_box(args.box), text=text_options(args),
                                             down=down, notes=notes, load_wall=load_wall,
                                             **lammps_options(args))
        for note in notes:
            _say(args, f"granet: {note}")
        how = (f"read from {args.inputs[1]}" if len(args.inputs) == 2 else
               f"read from {args.inputs[0]}") if K is not None else None
    else:
        if gravity.startswith("wall:"):
            raise InputError(f"--gravity {gravity} needs input files with wall contacts")
        pk, K, forces, source, prov = default_packing(args.demo or None)
        if down is not None:
            parse_down(args.down, pk.dim)
            pk = pk.replace(down=down)
        how = f"stored with the dataset {prov['dataset']!r}"
    if K is None:
        K = find_contacts(pk, tol=args.contact_tol)
        how = (f"found geometrically (no contacts file): gap <= {args.contact_tol:g}·(r_i + r_j)/2;"
               " --contact-tol to change")
    report.parse_load(args.load)  # bad spellings fail before anything is printed
    rule, why_rule = _resolve_rule(args.rule, K, forces)
    orientation, why_or = _resolve_orientation(args.orientation, rule, K, forces)
    _say(args, f"granet: {pk.n} grains in {pk.dim}D from {source}")
    _say(args, f"granet: contacts: {K.n_pairs}, {how}")
    _say(args, f"granet: rule: {rule} ({why_rule})")
    flat = gravity == "none"
    if flat:
        if forces is None or np.ndim(forces) != 2:
            raise InputError("--gravity none analyses measured vector contact forces, and this "
                             "input has none")
        _say(args, "granet: gravity: none in the plane of the data (--gravity none): the measured "
                   "force network only, no weight model")
    else:
        if gravity.startswith("wall:"):
            prov["gravity"] = gravity
            _say(args, f"granet: gravity: the load of wall {gravity[5:]} ({pk.weights.sum():.6g} in all) "
                       f"stands in for it, along {_vector(pk.down)}; floor: {int(pk.on_floor.sum())} "
                       "grains at the opposite wall (--gravity)")
        _say(args, f"granet: orientation: {orientation} ({why_or}); gravity down = {_vector(pk.down)}")
    a = report.analyze(pk, K, forces=forces, rule=rule, load=args.load, seed=args.seed,
                       neighbours=args.neighbours, n_boot=args.n_boot, fragility=args.fragility,
                       progress=progress(args), source=source, orientation=orientation,
                       vector_mu=args.forces, vector_samples=getattr(args, "force_samples", 0),
                       down=None if flat else "packing",
                       provenance=dict(prov, contacts=how, rule_choice=why_rule,
                                       orientation_choice=why_or))
    mv = a.tables.get("model_vs_measured")
    if mv is not None and gravity.startswith("wall:"):
        meas = mv[mv["kind"] == "measurement"]
        if len(meas):
            ff = float(meas["floor_fraction"].iloc[0])
            _say(args, f"granet: check: the other walls carry {ff:.1%} of wall {gravity[5:]}'s load "
                       "(their measured push along down: the floor, and the side walls by friction)"
                       + ("" if 0.8 <= ff <= 1.2 else "; the packing is loaded by other walls too, so "
                          "the model's floor fractions are a partial comparison"))
    if mv is not None:
        models = mv[mv["kind"] != "measurement"]
        if len(models):
            b = models.iloc[0]
            _say(args, f"granet: measured forces vs model: best {b['rule']} (median relative "
                       f"error {b['median_rel_error']:.1%}, r = {b['pearson_r']:.3f}); "
                       "model_vs_measured.csv")
    if args.rigidity is not None or args.topology:   # optional tables: granet.report._extras
        from ..report._extras import extra_tables
        a.tables.update(extra_tables(a, pk, K, args.rigidity is not None, args.topology, args.rigidity or None))
    formats = ("csv", "parquet") if args.tables == "both" else (args.tables,)
    path = report.write(a, args.out, formats=formats, progress=progress(args))
    for section, reason in getattr(a, "skipped", {}).items():
        _say(args, f"granet: {section}: skipped, {reason}")
    s = a.summary
    if "layers" in s:
        _say(args, f"granet: {s['grains']} grains, {s['contacts']} contacts, {s['layers']} layers, "
                   f"{s['elements']} elements; report in {path}")
    else:
        _say(args, f"granet: {s['grains']} grains, {s['contacts']} contacts; report in {path}")
    return 0


def datasets(args):
    from .. import datasets as ds

    if args.name is not None:
        meta = ds.info(args.name)
        for k in ("description", "command", "seed", "n_grains", "n_contacts", "dim", "box"):
            print(f"{k}: {meta.get(k)}")
        print(f"folder: {ds.folder() / args.name}")
        print(f"analyse it: granet analyze --demo {args.name} -o {args.name}-report")
        return 0
    rows = [(n, ds.info(n)) for n in ds.names()]
    width = max(len(n) for n, _ in rows)
    for n, m in rows:
        default = " (default)" if n == ds.DEFAULT else ""
        print(f"{n:<{width}}  {m['n_grains']:>6} grains {m['dim']}D  {m['description']}{default}")
    print(f"\nanalyse one: granet analyze --demo NAME -o DIR; details: granet datasets NAME")
    return 0


def _write_packing(pk, K, out, contacts_out=None, extra=None):
    """Write a packing (grains CSV/Parquet + contacts, or one GraphML file)."""
    out = Path(out)
    grains, contacts = gio.to_tables(pk, K)
    if extra is not None and contacts is not None:
        for k, v in extra.items():
            contacts[k] = v
    ext = out.suffix.lower()
    if ext == ".graphml":
        gio.write_graphml(out, grains, contacts)
        return [out]
    if ext not in (".csv", ".tsv", ".parquet", ".pq"):
        raise InputError(f"cannot tell the format of {str(out)!r}; use .csv, .tsv, .parquet or .graphml")
    cpath = Path(contacts_out) if contacts_out else out.with_name(f"{out.stem}_contacts{out.suffix}")
    gio.write_table(out, grains)  # keeps the periods (grains.attrs) in CSV and Parquet
    written = [out]
    if contacts is not None:
        gio.write_table(cpath, contacts)
        written.append(cpath)
    return written


def parse_radii(text):
    """``--radii``: ``R``, ``A,B`` or ``bidisperse:R_SMALL,R_LARGE[,FRAC_LARGE]``.

    Examples
    --------
    >>> parse_radii("1"), parse_radii("0.5,1"), parse_radii("bidisperse:0.7,1")
    (1.0, (0.5, 1.0), ('bidisperse', 0.7, 1.0, 0.5))
    """
    usage = "--radii needs R, A,B or bidisperse:R_SMALL,R_LARGE[,FRAC_LARGE]"
    kind, sep, rest = text.partition(":")
    if sep and kind != "bidisperse":
        raise InputError(f"{usage}, got {text!r}")
    try:
        vals = [float(v) for v in (rest if sep else text).split(",")]
    except ValueError:
        raise InputError(f"{usage}, got {text!r}") from None
    if sep:
        if len(vals) == 2:
            vals.append(0.5)
        if len(vals) != 3:
            raise InputError(f"{usage}, got {text!r}")
        if not 0 <= vals[2] <= 1:
            raise InputError(f"--radii FRAC_LARGE must be in [0, 1], got {vals[2]:g}")
        return ("bidisperse", *vals)
    if len(vals) == 1:
        return vals[0]
    if len(vals) == 2:
        return tuple(vals)
    raise InputError(f"{usage}, got {text!r}")


def _law(text):
    name, _, arg = text.partition(":")
    if not arg:
        return name
    try:
        return (name, *(float(v) for v in arg.split(",")))
    except ValueError:
        raise InputError(f"--law NAME[:P1[,P2]] needs numbers after ':', got {text!r}") from None


def _positions_layered(T, layer):
    """Synthetic positions for a layered network: layer ν is a row at height depth - ν - ½.

    Elements are spread evenly over the width of layer 0, with radius ½ or
    half their spacing, whichever is smaller, so the exposed top surface is
    exactly layer 0.
    """
    from ..packing import Packing

    n = layer.size
    W = np.bincount(layer)
    w0 = W[0]
    offset = np.r_[0, np.cumsum(W)[:-1]]
    e = np.arange(n) - offset[layer]
    x = (e + 0.5) * w0 / W[layer]
    depth = W.size
    z = depth - layer - 0.5
    r = 0.5 * np.minimum(1.0, w0 / W[layer])  # rows of touching disks: layer 0 is the top surface
    return Packing(np.column_stack([x, z]), r, weights=np.asarray(T.w0),
                   on_floor=np.asarray(T.on_floor))


def _check_output(out, vtp=False):
    ext = Path(out).suffix.lower()
    if ext not in (".csv", ".tsv", ".parquet", ".pq", ".graphml") + ((".vtp",) if vtp else ()):
        raise InputError(f"cannot tell the format of {str(out)!r}; use .csv, .tsv, .parquet, .graphml"
                         + (" or .vtp" if vtp else ""))
    parent = Path(out).parent
    if str(parent) and not parent.is_dir():
        raise InputError(f"cannot write {str(out)!r}: folder {str(parent)!r} does not exist")


def generate(args):
    kind = args.kind
    extra = None
    _check_output(args.out)
    if kind == "deposition":
        pk, K = gen.deposition(args.n, dim=args.dim, radii=parse_radii(args.radii), width=args.width,
                               seed=args.seed, progress=progress(args) and args.n >= 5000)
    elif kind == "qmodel":
        pk, T = gen.qmodel(args.width, args.depth, supports=args.supports, dim=args.dim,
                           law=_law(args.law), seed=args.seed)
        K = T.contacts
        extra = _fractions_of(T, K)
    else:
        T, layer = gen.layered(args.n_plus, args.n_minus, args.width, args.depth,
                               regular=not args.random, seed=args.seed)
        pk = _positions_layered(T, layer)
        from ..network import Contacts

        p = T.contacts.pairs
        d = pk.displacement(p[:, 0], p[:, 1])
        # stored normals mark the long synthetic bonds as real contacts, not periodic images
        K = Contacts(pk.n, p, attrs={"normal": d / np.linalg.norm(d, axis=1)[:, None]}, packing=pk)
        extra = _fractions_of(T, K)
    files = _write_packing(pk, K, args.out, args.contacts, extra)
    _say(args, f"granet: {kind}: {pk.n} grains, {K.n_pairs} contacts -> "
               + ", ".join(map(str, files)))
    return 0


def _fractions_of(T, K):
    """Per-contact ``sender`` (external id) and ``q`` columns of a generated transmission."""
    ids = np.asarray(K.packing.ids)
    p = K.pairs
    n = np.int64(K.n_grains)
    key = p[:, 0].astype(np.int64) * n + p[:, 1]
    s, t = np.asarray(T.senders), np.asarray(T.supporters)
    ek = np.minimum(s, t).astype(np.int64) * n + np.maximum(s, t)
    pos = np.searchsorted(key, ek)
    q = np.zeros(K.n_pairs)
    sender = np.full(K.n_pairs, -1, np.int64)
    q[pos] = np.asarray(T.fractions)
    sender[pos] = ids[s]
    return {"sender": sender, "q": q}


def convert(args):
    _check_output(args.out, vtp=True)
    grains, contacts = read_tables(args.inputs, args.format, args.frame, text=text_options(args),
                                   **lammps_options(args))
    out = Path(args.out)
    ext = out.suffix.lower()
    if ext == ".graphml":
        gio.write_graphml(out, grains, contacts)
        files = [out]
    elif ext == ".vtp":
        gio.write_vtp(out, grains, contacts)
        files = [out]
    elif ext in (".csv", ".tsv", ".parquet", ".pq"):
        gio.write_table(out, grains)  # keeps grains.attrs["periods"]
        files = [out]
        if contacts is not None:
            c = Path(args.contacts) if args.contacts else out.with_name(f"{out.stem}_contacts{out.suffix}")
            gio.write_table(c, contacts)
            files.append(c)
    else:
        raise InputError(f"cannot tell the output format of {str(out)!r}; use .csv, .tsv, "
                         ".parquet, .graphml or .vtp")
    _say(args, f"granet: {len(grains)} grains" + ("" if contacts is None else
               f", {len(contacts)} contacts") + " -> " + ", ".join(map(str, files)))
    return 0


def _columns(df):
    return " ".join(map(str, df.columns))


def _report(what, df):
    """``read as`` lines from a reader's ``attrs["report"]`` (tables as row counts)."""
    out = []
    for key, val in (df.attrs.get("report") or {}).items():
        if key == "run":  # the LAMMPS log's units, walls and gravity: what analyze takes from them
            notes = []
            lammps_gravity(df, 3 if "z" in df.columns else 2, notes=notes)
            out += [f"{what} from the log: {n}" for n in notes]
            continue
        if isinstance(val, pd.DataFrame):
            val = f"{len(val)} rows"
        elif isinstance(val, dict):
            val = ", ".join(f"{k}: {v}" for k, v in val.items()) or "none"
        out.append(f"{what} {key}: {val}")
    return out


def info(args):
    path = Path(args.file)
    if not path.is_file():
        raise FormatError(f"{str(path)!r}: no such file")
    fmt = detect(path, args.format)
    lines = [f"file: {path}", f"format: {fmt}"]
    if fmt in ("lammps", "liggghts", "pegs"):
        fr = gio.frames(path, format=fmt)
        span = "" if not fr else f" ({fr[0]})" if len(fr) == 1 else f" ({fr[0]} … {fr[-1]})"
        lines.append(f"frames: {len(fr)}{span}")
    if fmt in ("lammps", "liggghts"):
        lines += _info_dump(path, fmt, lammps_options(args))
        print("\n".join(lines))
        return 0
    grains = contacts = None
    err = None
    text = text_options(args) if fmt == "csv" else {}
    if text.pop("blocks", False):
        grains, contacts = read_tables([path], fmt, None, text={**text, "blocks": True})
        lines.append("blocks: grains = block 0, contacts = block 1")
    else:
        try:
            grains = gio.read_grains(path, format=fmt, **text)
        except GranetError as e:
            err = e
        if grains is None or fmt in ("graphml", "pegs-matrix", "vtk"):
            try:
                contacts = gio.read_contacts(path, format=fmt, **text)
            except GranetError as e:
                if grains is None:
                    raise (e if fmt == "pegs-matrix" else err) from None
                lines.append(f"contacts: none read ({e})")
            if grains is None and fmt in ("graphml", "pegs-matrix", "vtk"):
                lines.append(f"grains: none read ({err})")
    if grains is not None:
        dim = 3 if "z" in grains.columns else 2
        lines.append(f"grains: {len(grains)} in {dim}D (last frame)" if fmt in ("lammps", "pegs")
                     else f"grains: {len(grains)} in {dim}D")
        lines.append(f"grain columns: {_columns(grains)}")
        if grains.attrs.get("periods"):
            lines.append("periods: " + " ".join(f"{p:g}" for p in grains.attrs["periods"]))
        lines += _report("grains", grains)
    if contacts is not None:
        lines.append(f"contacts: {len(contacts)}")
        lines.append(f"contact columns: {_columns(contacts)}")
        lines += _report("contacts", contacts)
    print("\n".join(lines))
    return 0


def _info_dump(path, fmt, opt):
    """What granet reads from a LAMMPS/LIGGGHTS dump: columns and their meanings, counts, what it needs."""
    snap = snapshots(path)[-1]
    kind = "dump custom (atoms)" if snap.kind == "ATOMS" else "dump local (entries)"
    lines = [f"kind: {kind}, {snap.count} rows in the last timestep {snap.timestep}",
             f"columns: {' '.join(snap.columns)}"]
    opt = dict(opt)
    if fmt == "liggghts":
        opt.pop("log", None)
    if snap.kind == "ATOMS":
        opt.pop("columns", None)
        opt.pop("wall_contacts", None)
        try:
            grains = gio.read_grains(path, format=fmt, **{k: v for k, v in opt.items() if k == "log"})
        except GranetError as e:
            lines.append(f"cannot read it as grains: {_one(e)}")
            if opt.get("log") is not None or find_lammps_log(path) is not None:
                try:  # a dump of wall contacts only (e.g. thresholded on the contact flag)
                    walls = gio.read_contacts(path, format=fmt, **{k: v for k, v in opt.items()
                                                                   if k in ("log", "wall_flag")})
                    rep = walls.attrs.get("report", {})
                    lines += _report_lines(rep)
                    lines += [f"wall rows of fix {k}: {v}" for k, v in rep.get("wall_rows", {}).items()]
                    lines.append(f"wall contacts: {len(walls)} ({_counts(walls)}) as read_contacts rows "
                                 "(j = -1)")
                except GranetError as e2:
                    lines.append(f"cannot read it as wall contacts: {_one(e2)}")
            return lines
        rep = grains.attrs.get("report", {})
        dim = 3 if "z" in grains.columns else 2
        lines += _report_lines(rep)
        notes = []
        lammps_gravity(grains, dim, notes=notes)
        lines += [f"from the log: {n}" for n in notes]
        lines.append(f"grains: {len(grains)} in {dim}D; table columns: {_columns(grains)}")
        if "on_floor" in grains.columns and "on_floor" in rep:
            lines.append(f"on the floor: {int(grains['on_floor'].sum())} grains")
        if grains.attrs.get("periods"):
            lines.append("periods: " + " ".join(f"{p:g}" for p in grains.attrs["periods"]))
        if "log" in rep:
            try:
                walls = gio.read_contacts(path, format=fmt, log=rep["log"])
                lines.append(f"wall contacts: {len(walls)} ({_counts(walls)}) as read_contacts rows "
                             "(j = -1)")
            except GranetError:
                pass
        else:
            lines.append("no LAMMPS log: c_/f_ columns are kept under their own names; pass --log FILE "
                         "(log.lammps or the input script) to map them")
        return lines
    try:
        contacts = gio.read_contacts(path, format=fmt, **opt)
    except GranetError as e:
        return lines + [f"needs: {_one(e)}"]
    rep = contacts.attrs.get("report", {})
    lines += _report_lines(rep)
    wall = contacts["wall"] != "" if "wall" in contacts.columns else np.zeros(len(contacts), bool)
    lines.append(f"contacts: {int((~wall).sum())} grain-grain" +
                 (f", {int(wall.sum())} grain-wall ({_counts(contacts[wall])})" if wall.any() else ""))
    lines.append(f"table columns: {_columns(contacts)}")
    return lines


def _one(e):
    return " ".join(str(e).split())


def _counts(walls):
    return ", ".join(f"{k}: {v}" for k, v in walls["wall"].value_counts().sort_index().items())


def _report_lines(rep):
    out = []
    if "log" in rep:
        out.append(f"log: {rep['log']}" + (f" ({rep['dump_command']})" if "dump_command" in rep else ""))
    if "log_ignored" in rep:
        out.append(f"log not used: {rep['log_ignored']}")
    if rep.get("columns_from"):
        out.append(f"meanings from: {rep['columns_from']}")
    cols = rep.get("columns", {})
    if cols:
        out.append("column -> meaning:")
        out += [f"  {k} = {v}" if not str(v).startswith(("compute", "fix")) else f"  {k}: {v}"
                for k, v in cols.items()]
    for col, what in rep.get("unused", {}).items():
        out.append(f"  not used: {col} ({what})")
    for note in rep.get("notes", []):
        out.append(f"  note: {note}")
    return out
