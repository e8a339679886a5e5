"""Atomic writes: temporary files of killed runs are cleaned on the next run, and the report folder
is swapped in without a moment where it is missing or incomplete."""

import os
import signal
import subprocess
import sys
import textwrap

import pandas as pd
import pytest

import granet as gn
from granet.io._api import clean_stale
from granet.report import _write as rw


def _killed_run(code, cwd):
    """Run ``code`` in a fresh interpreter that kills itself with SIGKILL; returns its pid."""
    p = subprocess.run([sys.executable, "-c", textwrap.dedent(code)], cwd=cwd)
    assert p.returncode == -signal.SIGKILL
    return p


def test_killed_table_write_leaves_a_temp_file_that_the_next_write_removes(tmp_path):
    target = tmp_path / "t.csv"
    gn.io.write_table(target, pd.DataFrame({"a": [1]}))
    _killed_run("""
        import os, signal, pandas as pd
        from granet.io._api import atomic_path
        with atomic_path("t.csv") as tmp:
            open(tmp, "w").write("half")
            os.kill(os.getpid(), signal.SIGKILL)
    """, tmp_path)
    left = [p for p in os.listdir(tmp_path) if p != "t.csv"]
    assert len(left) == 1 and left[0].startswith(".t.csv.") and left[0].endswith(".tmp")
    assert target.read_text() == "a\n1\n"                     # the good file is untouched
    gn.io.write_table(target, pd.DataFrame({"a": [2]}))
    assert os.listdir(tmp_path) == ["t.csv"] and target.read_text() == "a\n2\n"


def test_killed_report_write_leaves_a_folder_that_the_next_write_removes(tmp_path):
    out = tmp_path / "out"
    _killed_run("""
        import os, signal
        from granet.report import atomic_directory
        with atomic_directory("out") as tmp:
            (tmp / "report.html").write_text("half")
            os.kill(os.getpid(), signal.SIGKILL)
    """, tmp_path)
    assert not out.exists() and len(os.listdir(tmp_path)) == 1
    with rw.atomic_directory(out) as tmp:
        (tmp / "report.html").write_text("done")
    assert os.listdir(tmp_path) == ["out"] and (out / "report.html").read_text() == "done"


def test_live_and_foreign_temp_files_are_kept(tmp_path):
    target = tmp_path / "t.csv"
    mine = tmp_path / f".t.csv.{os.getpid()}-abc.tmp"      # this process: a write in progress
    init = tmp_path / ".t.csv.1-abc.tmp"                    # pid 1 always runs
    other = tmp_path / ".u.csv.999999999-abc.tmp"           # another target
    for p in (mine, init, other):
        p.write_text("x")
    old_style = tmp_path / ".t.csv.abcdef.tmp"              # no pid: removed only when a day old
    old_style.write_text("x")
    assert clean_stale(target) == []
    os.utime(old_style, (0, 0))
    dead = tmp_path / ".t.csv.999999999-abc.tmp"
    dead.write_text("x")
    assert sorted(clean_stale(target)) == sorted([old_style, dead])
    assert mine.exists() and init.exists() and other.exists()


@pytest.mark.parametrize("exchange", [True, False], ids=["atomic-swap", "fallback"])
def test_report_folder_is_never_missing_during_the_swap(tmp_path, monkeypatch, exchange):
    out = tmp_path / "out"
    with rw.atomic_directory(out) as tmp:
        (tmp / "report.html").write_text("run 0")
    seen = []
    real_replace, real_exchange = os.replace, rw._exchange

    def replace(a, b):
        real_replace(a, b)
        seen.append(out.is_dir() and (out / "report.html").is_file())

    def swap(a, b):
        ok = real_exchange(a, b) if exchange else False
        seen.append(out.is_dir() and (out / "report.html").is_file())
        return ok

    monkeypatch.setattr(rw.os, "replace", replace)
    monkeypatch.setattr(rw, "_exchange", swap)
    for k in range(1, 4):
        with rw.atomic_directory(out) as tmp:
            (tmp / "report.html").write_text(f"run {k}")
        assert (out / "report.html").read_text() == f"run {k}"
    assert os.listdir(tmp_path) == ["out"]
    if exchange:
        assert seen and all(seen)   # every step left a complete folder in place
    else:
        assert not all(seen)        # the documented fallback: out is absent between two renames
