"""Sequences of frames: every timestep of a run, every frame of an experiment, one at a time.

:func:`iter_frames` pairs a grains source with a contacts source by frame label and yields one
:class:`Frame` at a time (lazily: one frame's tables in memory). A source is a multi-snapshot
LAMMPS/LIGGGHTS dump (labels: timesteps; each selected snapshot is read by seeking to its byte
offset, :func:`granet.io._lammps.snapshots`), a PeGS table with a frame column (labels: its
values), or per-frame files given as a directory or a glob pattern (labels: the number in the
file name; natural order).
"""

import glob as _glob
import os
import re
import warnings
from pathlib import Path
from typing import Any, NamedTuple

from .._errors import FormatError, GranetWarning, InputError

__all__ = ["Frame", "iter_frames", "frame_files", "labels"]

#: The format dispatchers of :mod:`granet.io` (``detect``, ``grains``, ``contacts``), set by its
#: ``__init__``, which defines them and imports this module (so this one cannot import them).
READERS = {}

_LAMMPS = ("lammps", "liggghts")
_BOTH = ("graphml", "pegs-matrix", "vtk")  # one file holds the grains and their contacts
_GRAIN_WORDS = ("posvel", "particle_positions", "particledata", "grain", "atom", "position")
_CONTACT_WORDS = ("contact", "adjacency", "pair", "local", "bond")


class Frame(NamedTuple):
    """One frame of a sequence, as :func:`iter_frames` yields it.

    Attributes
    ----------
    label : int
        The LAMMPS timestep, the PeGS frame column value, or the number in a per-frame file's name.
    packing : granet.Packing
        ``packing.ids`` are the file's grain ids.
    contacts : granet.Contacts
        As :func:`granet.io.from_tables` returns them (empty without a contacts source).
    forces : numpy.ndarray or None
        The per-contact forces (third value of :func:`granet.io.from_tables`).

    Examples
    --------
    >>> import granet as gn
    >>> gn.io.Frame._fields
    ('label', 'packing', 'contacts', 'forces')
    """

    label: Any
    packing: Any
    contacts: Any
    forces: Any


def _natural_key(name):
    return [int(t) if t.isdigit() else t.lower() for t in re.split(r"(\d+)", name)]


def frame_files(pattern):
    """Per-frame files of a directory or glob pattern, naturally sorted, with their frame labels.

    The label of a file is the number in its name; when names hold several numbers
    (``Step09_0001_solved…``), the last one that differs between the files. Files without a
    number are left out (``posinit.dat`` beside ``PosVel<t>.dat``).

    Returns
    -------
    dict
        ``{template: {label: Path}}``, one entry per name template (the name with its label
        replaced by ``#``), each in natural order of the names.

    Raises
    ------
    InputError
        When nothing matches.
    FormatError
        When two files of a template have the same label.

    Examples
    --------
    >>> import granet as gn, pathlib, tempfile
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> for n in (10, 9, 100):
    ...     _ = (d / f"grains_{n}.csv").write_text("id,x,y,r\\n1,0,0,1\\n")
    >>> files = gn.io.frame_files(d)
    >>> list(files), list(files["grains_#.csv"])
    (['grains_#.csv'], [9, 10, 100])
    """
    p = Path(pattern)
    if p.is_dir():
        paths, what = [q for q in p.iterdir() if q.is_file()], f"directory {str(p)!r}"
    else:
        paths, what = [Path(q) for q in _glob.glob(str(pattern)) if Path(q).is_file()], f"pattern {str(pattern)!r}"
    paths = [q for q in paths if re.search(r"\d", q.name)]
    if not paths:
        raise InputError(f"{what}: no file with a frame number in its name")
    groups = {}
    for q in paths:  # group by the name with its digit runs masked, then pick the label run
        groups.setdefault(re.sub(r"\d+", "#", q.name), []).append(q)
    out = {}
    for qs in groups.values():
        qs.sort(key=lambda q: _natural_key(q.name))
        runs = [re.findall(r"\d+", q.name) for q in qs]
        k = next((k for k in reversed(range(len(runs[0]))) if len({r[k] for r in runs}) > 1), len(runs[0]) - 1)
        spans = [list(re.finditer(r"\d+", q.name))[k] for q in qs]
        template = qs[0].name[:spans[0].start()] + "#" + qs[0].name[spans[0].end():]
        files = {}
        for q, r in zip(qs, runs):
            lab = int(r[k])
            if lab in files:
                raise FormatError(f"{str(files[lab])!r} and {str(q)!r}: two files of frame {lab} ({what})")
            files[lab] = q
        out[template] = files
    return out


def _pick_template(groups, what, words, source):
    if len(groups) == 1:
        return next(iter(groups.values()))
    hits = [t for t in groups if any(w in t.lower() for w in words)]
    if what == "grains":
        hits = [t for t in hits if not any(w in t.lower() for w in _CONTACT_WORDS)] or hits
        hits = [t for t in hits if "particledata" in t.lower()] or hits  # PeGS: its matrices are beside
    if len(hits) == 1:
        return groups[hits[0]]
    example = str(Path(source) / sorted(groups)[0].replace("#", "*"))
    raise InputError(f"{str(source)!r} holds per-frame files of several kinds ({', '.join(sorted(groups))}); "
                     f"give the {what} files as a glob pattern (e.g. {example!r})")


class _Source:
    """One side of a sequence (grains or contacts): its labels and how to read one frame."""

    def __init__(self, spec, what, fmt, pick_words):
        self.what, self.spec, self.single = what, spec, False
        if not isinstance(spec, (str, os.PathLike)):
            raise InputError(f"iter_frames: {what} must be a path, a directory or a glob pattern, got "
                             f"{type(spec).__name__}")
        p = Path(spec)
        if p.is_file():
            self.kind = _detect(p) if fmt == "auto" else fmt
            if self.kind in _LAMMPS:
                from .lammps import snapshots

                self.mode, self.path = "dump", p
                snaps = snapshots(p)
                self.labels = [s.timestep for s in snaps]
                seen = {}
                for s in snaps:  # data_line - 9: the snapshot's "ITEM: TIMESTEP" line
                    if s.timestep in seen:
                        raise FormatError(f"{str(p)!r} line {s.data_line - 9}: timestep {s.timestep} is written "
                                          f"again (first at line {seen[s.timestep]}; two runs dumping the same "
                                          "step?); frames are labelled by timestep, so keep one of them")
                    seen[s.timestep] = s.data_line - 9
            elif self.kind == "pegs":
                from .pegs import pegs_frames

                self.mode, self.path, self.labels = "pegs", p, pegs_frames(p)
            else:
                num = re.findall(r"\d+", p.name)
                self.mode, self.files, self.single = "files", {int(num[-1]) if num else 0: p}, True
                self.labels = list(self.files)
            self.name = str(p)
        else:
            if not p.is_dir() and not _glob.has_magic(str(spec)):
                raise FormatError(f"{str(spec)!r}: no such file, directory or glob pattern")
            self.mode, self.fmt = "files", fmt
            self.files = _pick_template(frame_files(spec), what, pick_words, spec)
            self.labels = list(self.files)
            first = next(iter(self.files.values()))
            self.kind = _detect(first) if fmt == "auto" else fmt
            self.name = str(spec)
        self.fmt = fmt

    def file(self, label):
        return self.files[label] if self.mode == "files" else self.path

    def options(self, label):
        if self.mode == "dump":
            return {"timestep": label}
        if self.mode == "pegs":
            return {"frame": label}
        return {}


def _detect(path):
    return READERS["detect"](path)


def _selection(labels, frames, name):
    if frames is None or (isinstance(frames, str) and frames == "all"):
        return list(labels)
    if isinstance(frames, str):
        parts = frames.split(":")
        try:
            if len(parts) not in (2, 3):
                raise ValueError
            frames = slice(*[int(v) if v.strip() else None for v in parts])
        except ValueError:
            raise InputError(f"frames={frames!r}: give 'all', 'A:B' or 'A:B:STEP' (0-based positions in the "
                             "file's order), a slice or a list of frame labels") from None
    if isinstance(frames, slice):
        if frames.step == 0:
            raise InputError("frames: the slice step must not be 0")
        return list(labels)[frames]
    if isinstance(frames, (str, bytes)) or not hasattr(frames, "__iter__"):
        raise InputError(f"frames={frames!r}: give a list of frame labels (e.g. [{frames!r}]), 'all', "
                         "'A:B:STEP' or a slice")
    have = {label: label for label in labels}  # yield the source's own labels (not np.int64 ...)
    out = list(frames)
    missing = [f for f in out if f not in have]
    if missing:
        ls = list(labels)
        raise InputError(f"{name!r} has no frame {missing[0]!r}; it has {ls[:10]}{' …' if len(ls) > 10 else ''}")
    return [have[f] for f in out]


def _check_pairing(gs, cs):
    if cs is None:
        return
    word = "timestep" if gs.mode == "dump" or cs.mode == "dump" else "frame"
    cl, gl = set(cs.labels), set(gs.labels)
    for t in gs.labels:
        if t not in cl:
            raise FormatError(f"{word} {t} is in {gs.name!r} ({gs.what}) but not in {cs.name!r} ({cs.what}); "
                              f"the two files must hold the same {word}s")
    for t in cs.labels:
        if t not in gl:
            raise FormatError(f"{word} {t} is in {cs.name!r} ({cs.what}) but not in {gs.name!r} ({gs.what}); "
                              f"the two files must hold the same {word}s")


def selected_labels(grains, frames=None, format="auto"):
    """The labels of the frames ``frames`` selects (see :func:`iter_frames`) of a grains source."""
    gs = _Source(grains, "grains", format, _GRAIN_WORDS)
    return _selection(gs.labels, frames, gs.name)


def labels(grains, format="auto"):
    """The frame labels of a grains source of :func:`iter_frames`, in its order (no frame is read).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> for n in (3, 1):
    ...     _ = (d / f"frame{n}.csv").write_text("id,x,y,r\\n1,0,0,1\\n")
    >>> labels(d / "frame*.csv")
    [1, 3]
    """
    return list(_Source(grains, "grains", format, _GRAIN_WORDS).labels)


def iter_frames(grains, contacts=None, *, frames=None, format="auto", log=None, wall_flag=None,
                **from_tables_kwargs):
    """The frames of a run or an experiment, one at a time: ``(label, packing, contacts, forces)``.

    Parameters
    ----------
    grains : path or str
        A multi-snapshot LAMMPS/LIGGGHTS dump (frame labels: its timesteps), a PeGS / RigidLibrary
        table with a frame column (labels: its values), or per-frame files: a directory or a glob
        pattern such as ``"run/grains_*.csv"`` or PeGS ``"Step09_*_solved_ParticleData.dlm"``
        (labels: the number in each name, :func:`frame_files`; natural order). A directory holding
        files of several kinds (``PosVel<t>.dat`` and ``Contact<t>.dat``) gives the grains files
        by their names, and the contacts too when ``contacts`` is None; a single file of any
        other format is one frame.
    contacts : path or str, optional
        The contacts source, of the same kinds; paired with the grains by label (timestep). Files
        that hold both (PeGS matrices, GraphML, VTK) need none. Without contacts the frames'
        contacts are empty (find them with :func:`granet.contacts` if needed).
    frames : None, "all", str, slice or list, optional
        Which frames: every one (None, ``"all"``); ``"A:B:STEP"`` or a ``slice`` (of the 0-based
        positions in the grains source's order); or a list of labels (in the order given). A
        selected frame is read by seeking to it, not by reading the frames before it.
    format : str, default "auto"
        The format of every file (:func:`granet.io.detect_format` per file by default).
    log : path, optional
        The run's ``log.lammps`` or input script, for LAMMPS dumps, applied as ``granet analyze
        --log`` does: column meanings, walls and ``dump_modify`` options go to the readers, and
        the ``fix gravity`` direction and magnitude give ``down`` and ``gravity`` (weights ``mass
        * magnitude``) unless passed here. Default: a ``log.lammps`` beside the dump, when it has
        the dump commands (the readers' ``log="auto"``).
    wall_flag : str, optional
        Which rows of a LAMMPS wall-contact dump touch the wall (see
        :func:`granet.io.read_contacts`).
    **from_tables_kwargs
        Passed to :func:`granet.io.from_tables` for every frame (``down``, ``box``, ``floor``,
        ``gravity``, ``images`` …).

    Returns
    -------
    iterator of Frame
        Lazy: one frame's tables in memory at a time. The sources are indexed (and the pairing
        checked) when this is called, before the first frame is read.

    Notes
    -----
    Memory: a plain-text dump is indexed by its headers (a memory map searched for ``ITEM:
    TIMESTEP``) and each frame is parsed from its byte offset, so a run far larger than memory is
    read one frame at a time. A gzip-compressed dump (``.gz``) cannot seek: it is decompressed
    once, in chunks, to a temporary file (disk, not memory) that is then read like a plain dump.
    A PeGS or RigidLibrary frame-column table is parsed whole for each frame: its memory is that
    of the file. Per-frame files hold one frame each.

    Raises
    ------
    FormatError
        A label in one source and not the other (naming the label and both files), two snapshots
        of one timestep, two files of one frame, and any error of the readers (file, line).
    InputError
        A bad ``frames`` or a label not in the files; ``log``/``wall_flag`` without a LAMMPS file.

    Examples
    --------
    Two snapshots of three disks and their contacts, as LAMMPS writes them (``dump custom`` and
    ``dump local`` of ``property/local patom1 patom2`` and ``pair/local fx fy fz``):

    >>> import granet as gn, pathlib, tempfile
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> head = "ITEM: TIMESTEP\\n{t}\\nITEM: NUMBER OF {k}\\n{n}\\nITEM: BOX BOUNDS ff ff pp\\n0 4\\n0 4\\n-1 1\\n"
    >>> g = "".join(head.format(t=t, k="ATOMS", n=3) + "ITEM: ATOMS id x y z radius\\n"
    ...             f"7 1 1 0 1\\n8 3 1 0 1\\n9 2 {y} 0 1\\n" for t, y in ((0, 2.7), (500, 3.5)))
    >>> c = (head.format(t=0, k="ENTRIES", n=2) + "ITEM: ENTRIES c_pl[1] c_pl[2] c_pf[1] c_pf[2] c_pf[3]\\n"
    ...      "9 7 0 1 0\\n9 8 0 1 0\\n" + head.format(t=500, k="ENTRIES", n=1)
    ...      + "ITEM: ENTRIES c_pl[1] c_pl[2] c_pf[1] c_pf[2] c_pf[3]\\n7 8 1 0 0\\n")
    >>> _ = (d / "grains.dump").write_text(g)
    >>> _ = (d / "contacts.dump").write_text(c)
    >>> for f in gn.io.iter_frames(d / "grains.dump", d / "contacts.dump"):
    ...     print(f.label, f.packing.ids.tolist(), sorted(map(sorted, f.packing.ids[f.contacts.pairs].tolist())))
    0 [7, 8, 9] [[7, 9], [8, 9]]
    500 [7, 8, 9] [[7, 8]]

    One frame by its label (the file is not read up to it):

    >>> next(gn.io.iter_frames(d / "grains.dump", d / "contacts.dump", frames=[500])).label
    500
    """
    from .tables import from_tables

    gs = _Source(grains, "grains", format, _GRAIN_WORDS)
    cs = None
    if contacts is not None:
        cs = _Source(contacts, "contacts", format, _CONTACT_WORDS)
    elif gs.mode == "files" and Path(grains).is_dir() and gs.kind not in _BOTH and len(frame_files(grains)) > 1:
        try:  # a directory of PosVel<t>.dat and Contact<t>.dat: its contacts files too
            cs = _Source(grains, "contacts", format, _CONTACT_WORDS)
        except InputError:
            cs = None
    if cs is not None and gs.single and cs.single:  # one file each: one frame, the grains file's label
        cs.files, cs.labels = {gs.labels[0]: cs.files[cs.labels[0]]}, list(gs.labels)
    kinds = [gs.kind] + ([cs.kind] if cs is not None else [])
    lammps = (*_LAMMPS, "lammps-data")
    if log is not None:
        if not any(k in lammps for k in kinds):
            raise InputError("log= applies to LAMMPS/LIGGGHTS dumps and data files")
        if not Path(log).is_file():
            raise FormatError(f"{str(log)!r} (log=): no such file")
    if wall_flag is not None and not any(k in _LAMMPS for k in kinds):
        raise InputError("wall_flag= applies to LAMMPS dumps")
    _check_pairing(gs, cs)
    chosen = _selection(gs.labels, frames, gs.name)
    if not chosen:
        warnings.warn(f"{gs.name!r}: frames={frames!r} selects none of its {len(gs.labels)} frames",
                      GranetWarning, stacklevel=2)
    return _frames(gs, cs, chosen, log, wall_flag, from_tables, from_tables_kwargs)


def _frames(gs, cs, chosen, log, wall_flag, from_tables, kw):
    from .lammps import lammps_gravity

    read_grains, read_contacts = READERS["grains"], READERS["contacts"]
    lammps = (*_LAMMPS, "lammps-data")
    fmt = gs.fmt
    for label in chosen:
        gopt = gs.options(label)
        if log is not None and gs.kind in lammps:
            gopt["log"] = log
        g = read_grains(gs.file(label), format=gs.kind if fmt == "auto" and gs.mode != "files" else fmt, **gopt)
        c = None
        if cs is not None:
            copt = cs.options(label)
            if cs.kind == "pegs" and gs.kind == "pegs":
                copt["grains"] = g
            if cs.kind in _LAMMPS:
                copt.update({k: v for k, v in (("log", log), ("wall_flag", wall_flag)) if v is not None})
            c = read_contacts(cs.file(label), format=cs.kind if fmt == "auto" and cs.mode != "files" else fmt,
                              **copt)
        elif gs.kind in _BOTH:
            with warnings.catch_warnings():  # no edges here means "none given", as on the command line
                warnings.filterwarnings("ignore", r".*no contact rows", GranetWarning)
                c = read_contacts(gs.file(label), format=gs.kind)
            if len(c) == 0:
                c = None
        dim = 3 if "z" in g.columns else 2
        opts = dict(lammps_gravity(g, dim, user_down="down" in kw))
        opts.update(kw)
        pk, K, forces = from_tables(g, c, **opts)
        yield Frame(label, pk, K, forces)
