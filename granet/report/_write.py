"""Writing a report folder atomically: everything goes to a temporary sibling, then one rename."""

import contextlib
import json
import os
import shutil
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

from .._errors import InputError
from .._progress import bar as progress_bar
from .._validate import threads
from ..io import write_table
from ..io._api import clean_stale, temp_prefix, usual_mode
from ._memory import release_memory

__all__ = ["write", "atomic_directory"]


@contextlib.contextmanager
def atomic_directory(out):
    """Yield a temporary folder beside ``out``; on success it becomes ``out``.

    ``out`` is never missing nor half written: the new folder is written
    completely under a temporary name, then swapped with the old one in one
    atomic step (Linux ``renameat2(RENAME_EXCHANGE)``, macOS
    ``renamex_np(RENAME_SWAP)``), and the old contents, now under the
    temporary name, are deleted. Where no atomic swap exists (other systems,
    some network file systems) the old folder is renamed aside and the new one
    renamed in, leaving ``out`` absent for the instant between two renames.
    On any error the temporary folder is removed and ``out`` is left as it
    was; the temporary folders of killed earlier runs are removed on the next
    run (:func:`granet.io._api.clean_stale`).
    """
    out = Path(out)
    parent = out.parent if str(out.parent) else Path(".")
    if not parent.is_dir():
        raise InputError(f"cannot write {str(out)!r}: folder {str(parent)!r} does not exist")
    if out.exists() and not out.is_dir():
        raise InputError(f"cannot write the report into {str(out)!r}: it is a file")
    clean_stale(out)
    tmp = Path(tempfile.mkdtemp(prefix=temp_prefix(out), suffix=".tmp", dir=parent))
    try:
        yield tmp
        _usual_permissions(tmp)
        if out.exists():
            if _exchange(tmp, out):  # tmp now holds the old folder
                shutil.rmtree(tmp, ignore_errors=True)
                return
            old = Path(tempfile.mkdtemp(prefix=temp_prefix(out), suffix=".tmp", dir=parent))
            os.rmdir(old)
            os.replace(out, old)
            try:
                os.replace(tmp, out)
            except BaseException:
                os.replace(old, out)
                raise
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(tmp, out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def _exchange(a, b):
    """Swap the paths ``a`` and ``b`` atomically; False where the system cannot."""
    import ctypes
    import ctypes.util
    import sys

    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or None, use_errno=True)
        fa, fb = os.fsencode(str(a)), os.fsencode(str(b))
        if sys.platform.startswith("linux") and hasattr(libc, "renameat2"):
            AT_FDCWD, RENAME_EXCHANGE = -100, 2
            return libc.renameat2(AT_FDCWD, fa, AT_FDCWD, fb, RENAME_EXCHANGE) == 0
        if sys.platform == "darwin" and hasattr(libc, "renamex_np"):
            RENAME_SWAP = 2
            return libc.renamex_np(fa, fb, RENAME_SWAP) == 0
    except (OSError, AttributeError):
        pass
    return False


def _usual_permissions(folder):
    """mkdtemp/mkstemp create private (0700/0600) entries; give them the umask's modes."""
    os.chmod(folder, usual_mode(directory=True))
    for f in folder.iterdir():
        if f.is_file():
            os.chmod(f, usual_mode())


def _jsonable(v):
    if isinstance(v, (np.integer,)):
        return int(v)
    if isinstance(v, (np.floating,)):
        return float(v)
    return v if isinstance(v, (int, float, str, bool, type(None))) else str(v)


def write(a, out, formats=("csv", "parquet"), progress=None):
    """Write an Analysis into the folder ``out``: ``report.html``, the tables and the parameters.

    Files: ``report.html`` (self-contained), ``<table>.csv`` and/or
    ``<table>.parquet`` for every table of ``a.tables`` (per grain
    ``grains``, per contact of K ``contacts``, per edge of Q
    ``transmissions``, per layer ``layers``, per element ``elements``, and
    ``fits``, ``network``, ``chains``, ``chain_summary``, ``profiles``,
    ``persistence``, ``fragility``, ``fragility_profile`` when computed; with
    measured forces ``model_vs_measured``, ``model_vs_measured_layers``,
    ``model_loads``, ``contact_forces``, ``measured_contacts``; see
    :class:`~granet.report.Analysis`), and ``parameters.json`` (parameters,
    summary and the reasons for skipped sections). Written atomically
    (:func:`atomic_directory`).

    Parameters
    ----------
    a : Analysis
    out : path
        The folder (replaced atomically).
    formats : subset of ("csv", "parquet")
    progress : bool, optional
        A tqdm bar of the tables written, on stderr.
        Default: only when stderr is a terminal; the environment variable
        ``GRANET_PROGRESS=1`` or ``0`` forces bars on or off.

    Returns
    -------
    Path
        The report file.
    """
    bad = set(formats) - {"csv", "parquet"}
    if bad or not formats:
        raise InputError(f"formats must be a non-empty subset of ('csv', 'parquet'), got {formats}")
    out = Path(out)
    names = []
    # Parquet files are written on a second thread (Arrow's encoding releases the GIL) while
    # this one writes the CSV files and draws the figures; the pool is shut down (every file
    # finished or its error raised) before the folder is renamed or removed.
    with atomic_directory(out) as tmp, ThreadPoolExecutor(max_workers=1) as pool:
        jobs = []
        for name, df in progress_bar(progress, iterable=a.tables.items(), desc="tables", leave=False):
            for fmt in formats:
                fname = f"{name}.{fmt}"
                if fmt == "parquet" and threads(None) > 1:
                    jobs.append(pool.submit(write_table, tmp / fname, df))
                else:
                    write_table(tmp / fname, df)
                    release_memory()   # the formatted text of a large table
                names.append(fname)
        meta = {"parameters": {k: _jsonable(v) for k, v in a.parameters.items()},
                "summary": {k: _jsonable(v) for k, v in a.summary.items()},
                "skipped": dict(getattr(a, "skipped", {}) or {})}
        (tmp / "parameters.json").write_text(json.dumps(meta, indent=2) + "\n")
        names.append("parameters.json")
        from ._html import render

        page = render(a, files=names)
        for job in jobs:
            job.result()
        (tmp / "report.html").write_text(page, encoding="utf-8")
    return out / "report.html"
