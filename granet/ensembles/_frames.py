"""Every frame of a run or an experiment analysed, one Dask task each, then tracked (private).

Layout of ``DIR`` (written by :func:`analyze_frames`)::

    frames/manifest.json               the inputs and options of the run
    frames/<table>/frame=<label>.parquet   one file per frame and table, each with a ``frame``
                                       column: grains, contacts, networks, force_fits,
                                       model_vs_measured (:func:`frame_tables`)
    frames/summary/frame=<label>.parquet   the frame's summary row, written last: marks it done
    frames.csv                         one row per frame: tracking and summary columns
    contact_lifetimes.csv              one row per uninterrupted run of a contact
    contact_survival.csv, chain_lifetimes.csv, force_autocorrelation.csv (while the force
                                       history is small: FORCE_HISTORY_BYTES)
    report.html                        the time series and the lifetime survival

``pandas.read_parquet(DIR / "frames" / "contacts")`` reads every frame's contacts (files are
read in name order: sort by ``frame``). Files are written atomically (:mod:`._store`).
"""

import json
import time
from pathlib import Path

import numpy as np
import pandas as pd

from .. import io as gio
from .._errors import FormatError, GranetError, InputError
from .._progress import bar as progress_bar
from ._frame_tables import OPTIONS, _options, frame_tables
from ._store import _atomic, remove_temporaries, write_json, write_table

__all__ = ["analyze_frames", "FramesError", "FrameRun", "run_frame", "FORCE_HISTORY_BYTES"]

#: The force autocorrelation needs every contact's normal force in every frame (16 bytes per
#: contact and frame, :func:`granet.frames.track` ``keep_forces``): kept only while the whole
#: history fits in this many bytes, so that memory stays bounded by one frame on long runs
#: (``track={"keep_forces": True}`` keeps it anyway).
FORCE_HISTORY_BYTES = 16 * 2**20


class FramesError(GranetError):
    """Some frames failed; the others are saved (re-running computes only the missing ones).

    Attributes
    ----------
    failures : list of str
        One line per failed frame (label and error).
    """

    def __init__(self, message, failures):
        super().__init__(message)
        self.failures = failures


class FrameRun:
    """What :func:`analyze_frames` wrote, read back.

    Attributes
    ----------
    out : Path
        The output directory.
    frames : DataFrame
        ``DIR/frames.csv``: one row per frame (tracking: ``frame``, ``grains``, ``contacts``,
        ``contacts_kept``, ``contacts_made``, ``contacts_broken``, … then the per-frame
        summary columns of :data:`granet.ensembles._frame_tables.SUMMARY`).
    lifetimes : DataFrame
        ``DIR/contact_lifetimes.csv``: ``i``, ``j``, ``first_frame``, ``last_frame``,
        ``frames``, ``censored`` (and ``left_censored``, ``right_censored``).
    tracking : granet.frames.Tracking
    computed : int
        Frames analysed by this call (the others were already done).
    """

    def __init__(self, out, frames, lifetimes, tracking, computed):
        self.out, self.frames, self.lifetimes = Path(out), frames, lifetimes
        self.tracking, self.computed = tracking, computed

    def table(self, name):
        """The per-frame table ``name`` of every frame (``DIR/frames/<name>``), sorted by frame."""
        d = self.out / "frames" / name
        if not d.is_dir():
            have = sorted(p.name for p in (self.out / "frames").iterdir() if p.is_dir())
            raise InputError(f"{str(self.out)!r} has no per-frame table {name!r}; it has {have}")
        return pd.read_parquet(d).sort_values("frame", kind="stable").reset_index(drop=True)

    def __repr__(self):
        return f"<FrameRun {len(self.frames)} frames in {str(self.out)!r}>"


def _key(label):
    return f"frame={label}"


def _done(out):
    d = Path(out) / "frames" / "summary"
    return {p.stem[len("frame="):] for p in d.glob("frame=*.parquet")} if d.is_dir() else set()


def _labels(grains, contacts, frames, read):
    """The selected frame labels (the client holds only these)."""
    from ..io._api import selected_labels

    return selected_labels(grains, frames, read.get("format", "auto"))


def run_frame(grains, contacts, label, log, read, options, out):
    """Read frame ``label``, analyse it (:func:`frame_tables`) and write its tables; summary last.

    The task of one frame: it reads its frame itself, so the client sends only the label.
    Returns the frame's analysis seconds.
    """
    try:
        frame = next(gio.iter_frames(grains, contacts, frames=[label], log=log, **read))
        tables = frame_tables(frame, **options)
    except GranetError as e:
        raise type(e)(f"frame {label!r}: {e}") from None
    summary = tables.pop("summary")
    base = Path(out) / "frames"
    for name, df in tables.items():
        write_table(df, base, name, _key(label))
    write_table(summary, base, "summary", _key(label))
    return float(summary["seconds"].iloc[0])


def _source(p):
    return None if p is None else str(Path(p).absolute())


def analyze_frames(grains, contacts=None, *, out, frames="all", log=None, scheduler=None,
                   workers=None, progress=None, read=None, track=None, **analyze_options):
    r"""Analyse every frame of a sequence, one Dask task each, then track contacts through it.

    Each frame is one task that reads its own frame
    (``next(gn.io.iter_frames(grains, contacts, frames=[label]))``: the client holds only the
    labels), runs the per-frame analysis of its measured force network (coordination and
    rattlers, the normal-force laws, stresses, the strong and weak networks, Peters chains;
    the comparison with the scalar model when gravity acts in the plane) and writes its tables
    to ``out/frames/<table>/frame=<label>.parquet``, its summary file last. A killed run
    continues where it stopped: frames whose summary exists are not recomputed, and the
    dataset is then that of an uninterrupted run (apart from the ``seconds`` column). Then
    the frames are read again, in order, by :func:`granet.frames.track` (streaming: one frame
    in memory), which writes ``frames.csv`` and ``contact_lifetimes.csv``, and the
    time-series ``report.html``. The layout is in :mod:`granet.ensembles._frames`.

    Parameters
    ----------
    grains, contacts : path or str
        As :func:`granet.io.iter_frames`: multi-snapshot LAMMPS/LIGGGHTS dumps, PeGS tables
        with a frame column, or per-frame files (a directory or a glob pattern).
    out : path
        Output directory (created). Workers write into it: a path they can reach.
    frames : "all", "A:B:STEP", slice or list of labels
        Which frames (positions in the file's order for ``A:B:STEP``).
    log : path, optional
        The LAMMPS log or input script (:func:`granet.io.iter_frames`).
    scheduler : None, "serial", str, distributed.Client or cluster, optional
        As :func:`granet.ensembles.ensemble`: None starts a ``LocalCluster`` of ``workers``
        processes; ``"serial"`` runs here without Dask; an address or a Client uses it.
    workers : int, optional
        Worker processes of the local cluster; default ``os.cpu_count()``.
    progress : bool, optional
        A bar of frames done on stderr; default only when stderr is a terminal
        (``GRANET_PROGRESS=1/0`` forces it).
    read : dict, optional
        More keywords of :func:`granet.io.iter_frames` (``format``, ``wall_flag``, ``down``,
        ``box`` …).
    track : dict, optional
        Keywords of :func:`granet.frames.track` (``match``, ``max_shift``, ``rearrangement_k``,
        ``chain_overlap`` …).
    **analyze_options
        Options of the per-frame analysis: ``gravity`` ("auto", True, False), ``n_gof`` (0),
        ``n_draws`` (5), ``seed`` (0), ``chain_angle`` (45).

    Returns
    -------
    FrameRun
        ``.frames`` (frames.csv), ``.lifetimes`` (contact_lifetimes.csv), ``.tracking``,
        ``.computed``, ``.table(name)``.

    Raises
    ------
    FramesError
        After every other frame finished, if some failed (labels and errors listed).
    InputError
        ``out`` holds frames analysed from other inputs or with other options.

    Examples
    --------
    Three frames of a PeGS table with a frame column (positions, then adjacency with forces):

    >>> import granet as gn, pathlib, tempfile
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> pos = "".join(f"{t},{i},{2 * i},1,1,0\n" for t in (1, 2, 3) for i in (1, 2, 3, 4))
    >>> _ = (d / "pos.csv").write_text(pos)
    >>> adj = {1: {(1, 2): 1, (2, 3): 2}, 2: {(1, 2): 1, (3, 4): 3}, 3: {(2, 3): 2, (3, 4): 1}}
    >>> _ = (d / "adj.csv").write_text("".join(f"{t},{i},{j},0,{f}\n{t},{j},{i},0,{f}\n"
    ...     for t, c in adj.items() for (i, j), f in c.items()))   # both sides, as PeGS lists them
    >>> run = gn.ensembles.analyze_frames(d / "pos.csv", d / "adj.csv", out=d / "out",
    ...                                   scheduler="serial", progress=False, format="pegs",
    ...                                   track={"rearrangement_k": None})  # too few frames
    >>> run.frames[["frame", "contacts", "contacts_kept", "contacts_made", "contacts_broken"]].values.tolist()
    [[1, 2, 0, 2, 0], [2, 2, 1, 1, 1], [3, 2, 1, 1, 1]]
    >>> sorted(run.lifetimes[["i", "j", "first_frame", "last_frame", "frames"]].values.tolist())
    [[1, 2, 1, 2, 2], [2, 3, 1, 1, 1], [2, 3, 3, 3, 1], [3, 4, 2, 3, 2]]
    >>> sorted(run.table("contacts")["frame"].unique().tolist())
    [1, 2, 3]
    """
    read = dict(read or {})
    if "format" in analyze_options:  # a reading option given with the analysis ones
        read["format"] = analyze_options.pop("format")
    options = _options(analyze_options)
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise InputError(f"out={str(out)!r} is a file, not a directory")
    grains, contacts, log = _source(grains), _source(contacts), _source(log)
    gio.iter_frames(grains, contacts, frames=None, log=log, **read)  # checks the pairing now
    labels = _labels(grains, contacts, frames, read)
    if not labels:
        raise InputError(f"frames={frames!r} selects no frame of {grains!r}")
    out.mkdir(parents=True, exist_ok=True)
    _manifest(out, {"grains": grains, "contacts": contacts, "log": log,
                    "read": {k: _jsonable(v) for k, v in sorted(read.items())},
                    "options": {k: _jsonable(v) for k, v in options.items()}})
    done = _done(out)
    todo = [t for t in labels if str(t) not in done]
    failures = []
    bar = progress_bar(progress, total=len(labels), initial=len(labels) - len(todo),
                       desc="frames", unit="frame")
    try:
        if todo:
            args = (grains, contacts, log, read, options, str(out))
            if scheduler == "serial":
                _serial(todo, args, bar, failures)
            else:
                _distributed(todo, args, bar, failures, scheduler, workers)
    finally:
        bar.close()
    if failures:
        raise FramesError(f"{len(failures)} of {len(labels)} frames failed (the others are saved "
                          f"in {str(out)!r}; re-run to retry them); first: {failures[0]}", failures)
    remove_temporaries(out / "frames")
    return _track(out, grains, contacts, log, read, labels, len(todo), progress, dict(track or {}))


def _jsonable(v):
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, (np.generic,)):
        return v.item()
    if isinstance(v, (tuple, list)):
        return [_jsonable(x) for x in v]
    return v if isinstance(v, (str, int, float, bool, type(None))) else repr(v)


def _manifest(out, manifest):
    path = out / "frames" / "manifest.json"
    if path.is_file() and _done(out):
        try:
            old = json.loads(path.read_text())
        except (OSError, json.JSONDecodeError) as exc:
            raise FormatError(f"{str(path)!r}: not a granet frames manifest ({exc})") from None
        diff = sorted(k for k in manifest if old.get(k) != json.loads(json.dumps(manifest[k])))
        if diff:
            raise InputError(f"{str(out)!r} holds frames analysed with other {', '.join(diff)} "
                             f"({str(path)!r}); give another out directory or delete "
                             f"{str(out / 'frames')!r}")
    write_json(manifest, path)


def _serial(todo, args, bar, failures):
    grains, contacts, log, read, options, out = args
    for label in todo:
        try:
            run_frame(grains, contacts, label, log, read, options, out)
        except Exception as exc:  # noqa: BLE001 - reported with the frame, like a failed task
            failures.append(f"frame {label!r}: {type(exc).__name__}: {exc}")
        bar.update(1)


def _distributed(todo, args, bar, failures, scheduler, workers):
    import hashlib

    from dask.distributed import as_completed

    from ._run import _client

    grains, contacts, log, read, options, out = args
    tag = hashlib.sha1(str(Path(out).resolve()).encode()).hexdigest()[:8]
    with _client(scheduler, workers) as client:
        futures = [client.submit(run_frame, grains, contacts, label, log, read, options, out,
                                 key=f"granet-frame-{label}-{tag}", pure=False) for label in todo]
        by_key = {f.key: label for f, label in zip(futures, todo)}
        try:
            for f in as_completed(futures):
                label = by_key[f.key]
                if f.status == "error":
                    exc = f.exception()
                    failures.append(f"frame {label!r}: {type(exc).__name__}: {exc}")
                elif f.status != "finished":
                    failures.append(f"frame {label!r}: task {f.status}")
                f.release()
                bar.update(1)
        finally:  # interrupted: drop what is queued; finished frames are on disk
            client.cancel([f for f in futures if not f.done()])


def _write_csv(df, path):
    _atomic(Path(path), lambda p: df.to_csv(p, index=False))


def _summaries(out, labels):
    """The summary rows of ``labels``, in that order, read file by file (a dataset read of many
    small files costs pyarrow tens of MB of read buffers)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    base = Path(out) / "frames" / "summary"
    tables = [pq.read_table(base / f"{_key(t)}.parquet") for t in labels]
    return pa.concat_tables(tables, promote_options="default").to_pandas()


def _track(out, grains, contacts, log, read, labels, computed, progress, options):
    """Tracking over the frames (read again, in order), the CSV tables and the report."""
    import warnings

    from .. import frames as gf
    from .._errors import GranetWarning

    t0 = time.perf_counter()
    summary = _summaries(out, labels)
    history = 16 * int(summary["contacts"].sum())
    notes = []
    if "keep_forces" not in options:
        options["keep_forces"] = history <= FORCE_HISTORY_BYTES
        if not options["keep_forces"]:
            notes.append(f"force autocorrelation not computed: the force history of "
                         f"{int(summary['contacts'].sum())} contact-frames would take "
                         f"{history / 2**20:.0f} MB (more than FORCE_HISTORY_BYTES); "
                         "track={'keep_forces': True} computes it")
    it = gio.iter_frames(grains, contacts, frames=labels, log=log, **read)
    bar = progress_bar(progress, total=len(labels), desc="tracking", unit="frame", leave=False)

    def frames():
        for f in it:
            yield f
            bar.update(1)

    with warnings.catch_warnings(record=True) as caught:   # shown in the report, re-issued
        warnings.simplefilter("always", GranetWarning)
        try:
            tr = gf.track(frames(), **options)
        finally:
            bar.close()
        lifetimes = tr.lifetimes
        survival = tr.survival()
        auto = tr.force_autocorrelation() if len(lifetimes) and options["keep_forces"] else None
    notes += list(dict.fromkeys(str(w.message) for w in caught))
    for w in caught:
        warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    table = tr.frames
    extra = [c for c in summary.columns if c not in table.columns]
    table = pd.concat([table.reset_index(drop=True),
                       summary[extra].reset_index(drop=True)], axis=1)
    _write_csv(table, out / "frames.csv")
    _write_csv(lifetimes, out / "contact_lifetimes.csv")
    _write_csv(survival, out / "contact_survival.csv")
    _write_csv(tr.chains, out / "chain_lifetimes.csv")
    if auto is not None:
        _write_csv(auto, out / "force_autocorrelation.csv")
    else:   # not computed this time: no stale table from an earlier run
        (out / "force_autocorrelation.csv").unlink(missing_ok=True)
    from ..report import write_frames_report

    write_frames_report(out / "report.html", table, survival, chains=tr.chains,
                        autocorrelation=auto, notes=notes,
                        parameters={"grains": grains, "contacts": contacts or "",
                                    "log": log or "", "frames": len(labels),
                                    "tracking seconds": f"{time.perf_counter() - t0:.3g}"})
    return FrameRun(out, table, lifetimes, tr, computed)
