"""Import and export: measured and simulated packings in, results out.

Everything read goes through one **normal form**, two pandas DataFrames:

Grains table (one row per grain)
    ``id`` (int, external id), ``x``, ``y`` [, ``z``] (centre; the last axis
    is vertical, up is +), ``r`` (radius, > 0); optional ``mass`` (proper
    weight is ``mass * gravity``), ``on_floor`` (bool), ``edge`` (wall flag
    of photoelastic data); any other column is kept (e.g. ``type``).
Contacts table (one row per contact)
    ``i``, ``j`` (external grain ids); optional ``fn`` (normal force,
    compressive > 0), ``ft`` (tangential force; 2D: component along
    :math:`t = (-n_y, n_x)`), ``nx ny`` [``nz``] (unit normal from i to
    j), ``fx fy`` [``fz``] (force exerted **by i on j**), ``bx by``
    [``bz``] (branch vector from centre i to centre j, possibly to an image),
    ``cx cy`` [``cz``] (contact point), ``wall`` (name of the wall for a
    grain-wall contact, whose ``j`` is -1; ``""`` for grain-grain).

Units are the file's: granet converts nothing (pixels stay pixels). Tables
read from files carry ``attrs["source"]`` (and ``attrs["line_offset"]``,
so errors found later still name the file line of a row); readers put what
they noticed in ``attrs["report"]``.

Readers: :func:`read_grains`, :func:`read_contacts` (CSV/TSV/whitespace with
comments, preambles or several counted blocks, Parquet, LAMMPS/LIGGGHTS
dumps, PeGS tables and dense adjacency matrices, RigidLibrary DEM lists,
GraphML, VTK XML ``.vtp``/``.vtu`` with the ``granet[vtk]`` extra);
:func:`detect_format` says which reader a file gets (by content);
:func:`frames` lists the timesteps/frames of a file. Converters:
:func:`from_tables` (to :class:`granet.Packing`, :class:`granet.Contacts`
and per-contact forces), :func:`to_tables`. Writers (all atomic):
:func:`write_table`, :func:`write_grains`, :func:`write_contacts`,
:func:`write_graphml`, :func:`write_vtp` (ParaView), :func:`write_pvd` (a sequence of
frames for ParaView), :func:`write_dump` (LAMMPS dump, OVITO);
tables: :func:`grain_results`, :func:`contact_results`, :func:`transmission_table`.

Malformed input raises :class:`granet.FormatError` naming the file, the line
and the problem. A file that is well formed but holds no rows (a header only,
a dump of 0 atoms) gives an empty table and a :class:`granet.GranetWarning`.

Examples
--------
>>> import granet as gn, pandas as pd
>>> grains = pd.DataFrame({"id": [1, 2, 3], "x": [0.0, 2.0, 1.0],
...                        "y": [1.0, 1.0, 1.0 + 3 ** 0.5], "r": 1.0})
>>> contacts = pd.DataFrame({"i": [3, 3], "j": [1, 2], "fn": [1.0, 1.0]})
>>> pk, K, forces = gn.io.from_tables(grains, contacts)
>>> T = gn.transmission(pk, K, rule="measured", forces=forces)
>>> gn.propagate(T).floor.round(4).tolist()
[4.7124, 4.7124, 0.0]
"""

import re
import warnings
from pathlib import Path

from .._errors import FormatError, GranetWarning, InputError
# One subpackage or module per format family (lammps, pegs, tables, vtk, graphml, rigidlibrary), the
# helpers they share in _common and _args; outside granet/io, io's private helpers come from _api only.
from .lammps import write_dump
from ._frames import READERS as _FRAME_READERS
from ._frames import Frame, frame_files, iter_frames
from ._frames import labels as _frame_labels
from .graphml import (MAX_GRAPHML_BYTES, read_graphml, read_graphml_contacts, read_graphml_grains,
                      write_graphml)
from .lammps import (find_log as find_lammps_log, is_data_file, read_data_grains, read_dump_contacts,
                     read_dump_grains, snapshots)
from .pegs import (EDGE_WALLS, is_dense_matrix, is_particle_data, pegs_frames, read_pegs_contacts,
                   read_pegs_grains, read_pegs_matrix_contacts, read_pegs_matrix_grains)
from .rigidlibrary import read_rigidlibrary_contacts, read_rigidlibrary_grains
from .tables import (CONTACT_ALIASES, FLOOR_WALLS, GRAIN_ALIASES, contact_results, from_tables, grain_results,
                     read_contacts_csv, read_grains_csv, to_tables, transmission_table, write_contacts,
                     write_grains, write_table)
from .vtk import read_vtk_contacts, read_vtk_grains, write_vtp
from ._pvd import write_pvd

__all__ = [
    "read_grains", "read_contacts", "frames", "iter_frames", "Frame", "from_tables", "to_tables",
    "read_graphml", "write_graphml", "write_vtp", "write_pvd", "write_table", "write_grains",
    "write_contacts", "write_dump", "detect_format",
    "grain_results", "contact_results", "transmission_table",
    "FORMATS", "GRAIN_ALIASES", "CONTACT_ALIASES", "EDGE_WALLS", "FLOOR_WALLS", "MAX_GRAPHML_BYTES",
]


def __dir__():
    """Only the public names (``__all__``): the readers of each format, the helpers and the modules
    imported here stay reachable but are not listed (tab completion, ``dir(granet.io)``)."""
    return sorted(__all__)


#: Formats understood by :func:`read_grains` / :func:`read_contacts`.
FORMATS = ("csv", "parquet", "lammps", "lammps-data", "liggghts", "pegs", "pegs-matrix", "rigidlibrary", "graphml", "vtk")


def detect_format(path):
    """The format ``format="auto"`` reads ``path`` as.

    The one place granet decides a format. By extension (``.vtp``/``.vtu``:
    VTK XML; ``.graphml``; ``.parquet``), then by content: ``ITEM:
    TIMESTEP`` (a LAMMPS/LIGGGHTS dump); an ``N atoms`` line and ``xlo
    xhi`` (a LAMMPS data file, ``"lammps-data"``); ``<VTKFile`` (VTK XML); an XML
    header (GraphML); a square numeric table of at least 7 columns with a
    zero first entry (a PeGS dense adjacency matrix, ``"pegs-matrix"``), or
    a 5-column table with such matrices of the same prefix beside it (PeGS
    ``ParticleData``); 6 comma-separated columns ``frame, id, x, y, r,
    edge`` (PeGS positions). Names decide only where content cannot:
    ``posvelN.dat``/``contactN.dat`` (RigidLibrary),
    ``particle_positions``/``Adjacency_list`` (PeGS lists). Anything else
    is read as a delimited table (``"csv"``: CSV, TSV or whitespace).

    Returns
    -------
    str
        One of :data:`FORMATS` (Parquet files report ``"csv"``, the table reader).

    Examples
    --------
    >>> import granet as gn, pathlib, tempfile
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "dump.grains"
    >>> _ = path.write_text("ITEM: TIMESTEP")
    >>> gn.io.detect_format(path)
    'lammps'
    """
    return _detect(path, "any")


def _detect(path, kind):
    p = Path(path)
    if not p.is_file():
        raise FormatError(f"{str(p)!r}: no such file")
    ext = p.suffix.lower()
    name = p.name.lower()
    if ext in (".vtp", ".vtu"):
        return "vtk"
    if ext == ".graphml":
        return "graphml"
    if ext in (".parquet", ".pq"):
        return "csv"
    with open(p, "rb") as fh:
        head = fh.read(512).removeprefix(b"\xef\xbb\xbf")  # a UTF-8 byte-order mark
    if head[:2] == b"\x1f\x8b":  # gzip (e.g. LAMMPS dump custom/gz): look at the content
        import gzip

        try:
            with gzip.open(p, "rb") as fh:
                head = fh.read(512).removeprefix(b"\xef\xbb\xbf")  # a UTF-8 byte-order mark
        except (OSError, EOFError) as exc:
            raise FormatError(f"{str(p)!r}: not a readable gzip file ({exc})") from None
        name = name[:-3] if name.endswith(".gz") else name
    start = head.lstrip()
    if start.startswith(b"ITEM: TIMESTEP"):
        return "lammps"
    if is_data_file(head):
        return "lammps-data"
    if b"<VTKFile" in head:
        return "vtk"
    if start.startswith(b"<?xml") or start.startswith(b"<graphml") or ext == ".xml":
        return "graphml"
    if re.fullmatch(r"(posvel|contact)\d+\.dat", name):
        return "rigidlibrary"
    if is_dense_matrix(p) or is_particle_data(p):
        return "pegs-matrix"
    if _is_pegs_positions(head) or "particle_positions" in name or "adjacency_list" in name:
        return "pegs"
    return "csv"


def _is_pegs_positions(head):
    """A PeGS ``particle_positions`` table by content: every complete line of the head has 6 comma
    fields ``frame, id, x, y, r, edge`` with one integral frame, integral ids, r > 0 and an edge
    flag in -2 … 2 (no other headerless layout has 6 columns)."""
    lines = head.decode("utf-8", "replace").splitlines()
    if not head.endswith(b"\n") and len(lines) > 1:
        lines = lines[:-1]  # cut off at the end of the head
    try:
        rows = [[float(t) for t in ln.split(",")] for ln in lines if ln.strip()]
    except ValueError:
        return False
    return bool(rows) and all(
        len(v) == 6 and v[0] == rows[0][0] == int(v[0]) and v[1] == int(v[1]) and v[4] > 0
        and v[5] == int(v[5]) and abs(v[5]) <= 2 for v in rows)


def read_grains(path, format="auto", **options):
    """Read a grains table (normal form) from a file.

    Parameters
    ----------
    path : path
    format : str, default "auto"
        ``"csv"`` (also TSV, whitespace, ``.parquet``), ``"lammps"`` (dump
        custom), ``"pegs"``, ``"pegs-matrix"``, ``"rigidlibrary"``,
        ``"graphml"``, ``"vtk"``; ``"auto"``: :func:`detect_format`.
    **options
        Per format:

        - csv: ``columns`` (``{normal name: file column name or 0-based
          position}``; default: header aliases :data:`GRAIN_ALIASES`, or for
          headerless files ``id x y r`` / ``id x y z r``), ``delimiter``
          (default sniffed: ``,``, tab, ``;`` or whitespace), ``header``
          (``"auto"``, True, False, or the 1-based **line number** of the
          header: lines above it are skipped), ``skiprows`` (lines skipped at
          the top, e.g. a parameter line), ``comment`` (default: lines
          starting with ``#`` are skipped anywhere, a ``#`` inside a row is
          data; ``comment="%"`` (or ``"#"``) also drops text after it on data
          lines; ``False``: none; errors still name file lines), ``block`` (0-based table of a multi-block
          file, each block a count line then its rows; see
          :mod:`granet.io.tables._blocks`), ``id_base`` (ids of a file without an id
          column: row number + ``id_base``, default 0). A headerless file is
          read only by a documented layout (above; ``attrs["report"]
          ["columns"]`` says which), else the error lists what granet needs.
          A first line
          ``# granet periods: L1 [L2]`` (written by :func:`write_table`
          for periodic packings) and the Parquet metadata give
          ``attrs["periods"]``.
        - lammps: ``timestep`` (default the last; ``"first"`` or a number),
          ``dim`` (default: the log's ``dimension``, else 2 when z is
          constant), ``columns`` (e.g. ``{"r": "c_rad"}``), ``log`` (the
          run's ``log.lammps`` or input script; default ``"auto"``: a
          ``log.lammps`` beside the dump, used when it has the ``dump``
          command that wrote the file; None: no log). With a log, the
          ``f_ID[1]`` contact flag of a ``fix ID wall/gran ... contacts``
          whose plane is the lower bound of the vertical axis gives
          ``on_floor``, and ``attrs["report"]`` says what each ``c_``/``f_``
          column is. Scaled (``xs``) and tilted boxes are converted;
          periodic horizontal bounds go to ``attrs["periods"]``. Gzipped
          dumps (``dump custom/gz``, ``.gz``) are read as they are.
        - lammps-data: a ``write_data`` file of atom style ``sphere``,
          ``granular`` or ``bpm/sphere``: ``atom_style``, ``dim``,
          ``images`` (``"wrap"``: positions as written and the periodic
          axes as ``attrs["periods"]``; ``"unwrap"``: by the image flags),
          ``log`` (its ``boundary`` gives the periodic axes); ``mass =
          density * 4/3 pi r^3`` (LAMMPS' sphere volume, also in 2D); see
          :func:`granet.io.lammps.read_data_grains`.
        - pegs: ``frame`` (default the last, ``"all"`` keeps every frame).
        - pegs-matrix: ``files`` (a ``*_ParticleData.dlm``, or the one beside
          a ``*_…AdjacencyMatrix.dlm``: ``id x y r pegs_col5``, see
          :mod:`granet.io.pegs._matrix`).
        - rigidlibrary: ``radii`` (default ``posinit.dat`` beside it),
          ``parameters``.
        - graphml: ``max_bytes``.
        - vtk: ``radius``, ``dim``, ``id_base`` (see
          :func:`granet.io.vtk.read_vtk_grains`).

    Returns
    -------
    DataFrame
        Normal-form grains table (see :mod:`granet.io`).

    Raises
    ------
    FormatError
        Naming the file, line and problem (wrong column count, non-numeric
        field, duplicated id, NaN coordinate, truncated file …).

    Warns
    -----
    GranetWarning
        When the file holds no grain (a header and no rows, a dump timestep
        of 0 atoms, a graph without nodes): the table is empty, with its
        typed columns. That is a valid but degenerate packing, not an error:
        its results are empty and ``granet analyze`` writes a complete report
        whose sections say why they are empty. An empty *file* is an error.

    Examples
    --------
    >>> import granet as gn, tempfile, os
    >>> path = os.path.join(tempfile.mkdtemp(), "grains.csv")
    >>> _ = open(path, "w").write("id,x,y,radius\\n7,0,1,1\\n8,2,1,1\\n")
    >>> gn.io.read_grains(path)
       id    x    y    r
    0   7  0.0  1.0  1.0
    1   8  2.0  1.0  1.0
    """
    fmt = _detect(path, "grains") if format == "auto" else format
    readers = {"csv": read_grains_csv, "parquet": read_grains_csv, "tsv": read_grains_csv,
               "lammps": read_dump_grains, "liggghts": read_dump_grains, "lammps-data": read_data_grains,
               "pegs": read_pegs_grains,
               "pegs-matrix": read_pegs_matrix_grains, "rigidlibrary": read_rigidlibrary_grains,
               "graphml": read_graphml_grains, "vtk": read_vtk_grains}
    if fmt not in readers:
        raise InputError(f"unknown format {format!r}; use one of {FORMATS} or 'auto'")
    return _warn_if_empty(readers[fmt](path, **_options(readers[fmt], fmt, options)), path, "grain")


def _warn_if_empty(df, path, what):
    """``df``, with a GranetWarning naming the file when it has no rows (a degenerate, not malformed,
    input: a header only, a dump timestep of 0 atoms or entries, a graph with no nodes or edges)."""
    if len(df) == 0:
        step = df.attrs.get("timestep")
        at = f" timestep {step}" if step is not None else ""
        why = ("an empty packing, whose results are all empty" if what == "grain" else
               "no grain touches another")
        warnings.warn(f"{str(path)!r}{at}: no {what} rows (0 {what}s): {why}", GranetWarning, stacklevel=3)
    return df


def _options(reader, fmt, options, fixed=("path",)):
    """``options`` if ``reader`` takes them all, else an InputError naming the unknown ones."""
    import inspect

    known = [p for p in inspect.signature(reader).parameters if p not in fixed]
    unknown = sorted(set(options) - set(known))
    if unknown:
        raise InputError(f"unknown option(s) {', '.join(map(repr, unknown))} for format {fmt!r}; "
                         f"it takes {', '.join(known) or 'no options'}")
    return options


def read_contacts(path, format="auto", columns=None, **options):
    """Read a contacts table (normal form) from a file.

    Parameters
    ----------
    path : path
    format : str, default "auto"
        As in :func:`read_grains`, plus ``"liggghts"`` (``compute
        pair/gran/local`` output in a ``dump local``).
    columns : dict, optional
        ``{normal-form name: file column}`` where the format leaves meanings
        to the user (csv; LAMMPS dump local, e.g. ``{"i": "c_pl[1]", "j":
        "c_pl[2]", "fx": "c_pf[2]", "fy": "c_pf[3]", "fz": "c_pf[4]"}``).
        For a LAMMPS dump a list of columns is their sum (normal +
        tangential: ``"fx": ["c_pf[4]", "c_pf[7]"]``). A name granet does
        not use, or a force or vector without all its components, is an
        error (fx, fy without fz: pass ``dim=2`` or the log).
    **options
        Per format:

        - csv: ``delimiter``, ``header``, ``skiprows``, ``comment``,
          ``block`` (as in :func:`read_grains`); headerless layouts ``i j``
          / ``i j fn`` / ``i j fn ft``.
        - lammps: ``timestep``; ``force_on`` (``"i"``: the dumped force
          acts on the first atom, LAMMPS' ``pair/local`` convention; the
          table gets the force exerted *by i on j*, i.e. its negative);
          ``dim``; ``log`` (as in :func:`read_grains`): the ``compute``,
          ``fix``, ``pair_style`` and ``dump`` commands of the run say what
          each ``c_ID[k]`` column is, by the LAMMPS documentation of
          ``property/local`` (``patom1 patom2``), ``pair/local`` (``dist
          force fx fy fz`` and the ``pN`` of ``pair_style granular``,
          ``gran/hooke``, ``gran/hooke/history``, ``gran/hertz/history``:
          the tangential force p1-p3 is added to the normal ``fx fy fz``;
          ``granular`` p10-p12 give the branch vector) and LIGGGHTS
          ``pair/gran/local`` (its keywords); the mapping used, the columns
          not needed and the log are in ``attrs["report"]``; a frictional
          style dumped without its tangential force is warned about.
          ``wall_contacts``: grain-wall rows (``j = -1``, ``wall`` = the fix
          ID, force by the grain on the wall, contact point) from a ``dump
          custom`` with the ``f_ID[k]`` columns of ``fix ID wall/gran ...
          contacts``; default ``"auto"``: the per-atom dump the log names,
          when it is beside the dump local; a path; or None. Reading such a
          ``dump custom`` itself (with a log) gives its wall rows.
          Without ``columns`` or a log, the documented pattern
          ``compute A all property/local patom1 patom2`` +
          ``compute B all pair/local dist fx fy fz`` (or ``fx fy fz``),
          dumped as ``c_A[1] c_A[2] c_B[1] …``, is recognised. For granular
          pair styles ``fx fy fz`` are the normal force only. Ids printed as
          floats with an exponent (``1.23457e+06``, LAMMPS' default ``%g``)
          are refused with the ``dump_modify`` fix.
        - liggghts: ``keywords`` (the pair/gran/local keywords used; default
          the LIGGGHTS default set). Columns follow LIGGGHTS' fixed order
          (pos, vel, id, force, force_normal, force_tangential, torque,
          history, contactArea, …) whatever order the command lists; the
          history width is inferred; ``force`` is taken as acting on
          particle 1 (``force_on="i"``).
        - pegs: ``frame``, ``merge`` (``"mean"``/``"first"``), ``negative``
          (``"keep"``/``"zero"``/``"drop"``/``"error"``), ``walls``,
          ``grains``, ``cell`` (the wall each edge flag denotes, read from the
          geometry: rectangle or annulus; see
          :func:`granet.io.pegs.read_pegs_contacts`).
        - pegs-matrix: ``files``, ``one_sided``, ``grains``: dense N x N
          ``*_NormWeightedAdjacencyMatrix.dlm`` / ``Tan…`` / ``Binary…`` /
          ``Abs…`` of one prefix (any subset); the two fits of a contact are
          averaged, one-sided contacts kept and reported (see
          :func:`granet.io.pegs.read_pegs_matrix_contacts`).
        - rigidlibrary: none.
        - graphml: ``max_bytes``.
        - vtk: ``id_base``; two-point line cells (see
          :func:`granet.io.vtk.read_vtk_contacts`).

    Returns
    -------
    DataFrame
        Normal-form contacts table (see :mod:`granet.io`).

    Warns
    -----
    GranetWarning
        When the file holds no contact (a header and no rows, a ``dump
        local`` timestep of 0 entries): an empty table with typed columns.

    Examples
    --------
    A ``dump local`` of ``pair granular`` read with the input script that
    defined its computes: the tangential force (p1 p2) is added to the
    normal one (fx fy), and the table gets the force by i on j.

    >>> import granet as gn, pathlib, tempfile
    >>> run = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (run / "in.run").write_text(
    ...     "dimension 2\\npair_style granular\\n"
    ...     "compute pl all property/local patom1 patom2\\n"
    ...     "compute pf all pair/local fx fy p1 p2\\n"
    ...     "dump c all local 100 pairs.dump c_pl[1] c_pl[2] c_pf[1] c_pf[2] c_pf[3] c_pf[4]\\n")
    >>> _ = (run / "pairs.dump").write_text(
    ...     "ITEM: TIMESTEP\\n100\\nITEM: NUMBER OF ENTRIES\\n1\\nITEM: BOX BOUNDS pp ff pp\\n"
    ...     "0 10\\n0 10\\n-0.5 0.5\\nITEM: ENTRIES c_pl[1] c_pl[2] c_pf[1] c_pf[2] c_pf[3] c_pf[4]\\n"
    ...     "7 3 0.0 2.0 0.5 0.0\\n")
    >>> c = gn.io.read_contacts(run / "pairs.dump", log=run / "in.run")
    >>> c[["i", "j", "fx", "fy"]].values.tolist()
    [[7.0, 3.0, -0.5, -2.0]]
    >>> c.attrs["report"]["columns"]["fx"]
    '-(c_pf[1] + c_pf[3])'
    """
    fmt = _detect(path, "contacts") if format == "auto" else format
    if fmt in ("csv", "parquet", "tsv"):
        return _warn_if_empty(read_contacts_csv(path, columns=columns, **_options(
            read_contacts_csv, fmt, options, ("path", "columns"))), path, "contact")
    if fmt in ("lammps", "liggghts"):
        opts = _options(read_dump_contacts, fmt, options, ("path", "columns", "liggghts"))
        return _warn_if_empty(read_dump_contacts(path, columns=columns, liggghts=fmt == "liggghts", **opts),
                              path, "contact")
    if fmt not in FORMATS:
        raise InputError(f"unknown format {format!r}; use one of {FORMATS} or 'auto'")
    if fmt == "lammps-data":
        raise FormatError(f"{str(path)!r}: a LAMMPS data file holds the grains, not their contacts; give "
                          "the run's dump local as the contacts file, or none (contacts found geometrically)")
    if columns is not None:
        raise InputError(f"format {fmt!r} has fixed columns; columns= is not used")
    reader = {"pegs": read_pegs_contacts, "pegs-matrix": read_pegs_matrix_contacts,
              "rigidlibrary": read_rigidlibrary_contacts, "graphml": read_graphml_contacts,
              "vtk": read_vtk_contacts}[fmt]
    return _warn_if_empty(reader(path, **_options(reader, fmt, options)), path, "contact")


def frames(path, format="auto"):
    """The timesteps (LAMMPS/LIGGGHTS) or frame labels (PeGS) stored in a file, in order.

    Examples
    --------
    >>> import granet as gn, tempfile, os
    >>> path = os.path.join(tempfile.mkdtemp(), "adj.csv")
    >>> _ = open(path, "w").write("1,1,2,0,1\\n2,1,2,0,2\\n")
    >>> gn.io.frames(path, format="pegs")
    [1, 2]
    """
    if not Path(path).is_file():  # a directory or a glob pattern: the grains files' labels
        return _frame_labels(path, format)
    fmt = _detect(path, "any") if format == "auto" else format
    if fmt in ("lammps", "liggghts"):
        return [s.timestep for s in snapshots(path)]
    if fmt == "pegs":
        return pegs_frames(path)
    raise InputError(f"format {fmt!r} has a single frame per file")


_FRAME_READERS.update(detect=detect_format, grains=read_grains, contacts=read_contacts)  # for iter_frames
