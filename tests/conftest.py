"""Shared fixtures."""

import signal
from pathlib import Path

import numpy as np
import pytest

import granet as gn

REALDATA = Path(__file__).resolve().parents[1].parent / "shared" / "realdata"


@pytest.fixture
def realdata():
    """The folder of measured data beside the clone (../shared/realdata); skip if absent."""
    if not REALDATA.is_dir():
        pytest.skip(f"real data folder {REALDATA} is absent (CI puts ../shared beside the clone)")
    return REALDATA


@pytest.fixture
def pyramid():
    """Three unit disks: two on the floor, one resting on both."""
    return gn.Packing([[0.0, 1.0], [2.0, 1.0], [1.0, 1.0 + np.sqrt(3)]], 1.0)


_CORPUS = {}


def pytest_runtest_logreport(report):
    """Keep the malformed-input corpus summary (tests/validation) to print it at the end."""
    props = dict(report.user_properties)
    _CORPUS.update({k: v for k, v in props.items() if k.startswith(("corpus_", "hypothesis_"))})


def pytest_terminal_summary(terminalreporter):
    if _CORPUS:
        terminalreporter.write_sep("-", "malformed-input corpus (tests/validation)")
    if "corpus_size" in _CORPUS:
        out = _CORPUS["corpus_outcomes"]
        terminalreporter.write_line(f"{_CORPUS['corpus_size']} cases; outcomes: "
                                    + ", ".join(f"{k} {v}" for k, v in sorted(out.items())))
    if "hypothesis_outcomes" in _CORPUS:
        out = _CORPUS["hypothesis_outcomes"]
        terminalreporter.write_line(f"hypothesis-generated tables: {sum(out.values())}; outcomes: "
                                    + ", ".join(f"{k} {v}" for k, v in sorted(out.items())))


@pytest.hookimpl(trylast=True)
def pytest_sessionfinish(session):
    """An xdist worker ignores SIGINT from the moment it sends its results. execnet sends a worker
    SIGINT when it still runs 5 s after the controller's terminate; on a loaded machine pytest's
    closing gc passes take that long, and the KeyboardInterrupt lands in hypothesis' gc callback:
    "Exception ignored in gc_callback ... KeyboardInterrupt" (PytestUnraisableExceptionWarning)."""
    if hasattr(session.config, "workerinput"):
        signal.signal(signal.SIGINT, signal.SIG_IGN)
