"""Helpers shared by the ensemble tests (imported as ``ensemble_helpers``)."""

from pathlib import Path

HERE = Path(__file__).resolve().parent
PAUSE = f"{HERE / 'pause_extra.py'}:pause"
WORKER_PAUSE = 0.25


def small_spec(extra=True, n=300):
    """A fast 2D deposition ensemble (Delaunay C; ~50 ms per realisation)."""
    spec = {"packing": {"generator": "deposition", "n": n, "radii": [0.8, 1.2]},
            "network": {"navigation": "delaunay"},
            "statistics": {"bins": 30, "range": [0.0, 3.0]}}
    if extra:
        spec["analysis"] = {"extra": [PAUSE]}
    return spec


def frames_equal(a, b, drop=("seconds", "pid")):
    """Assert two result tables are identical (run metadata excepted)."""
    import pandas as pd

    a = a.drop(columns=[c for c in drop if c in a.columns])
    b = b.drop(columns=[c for c in drop if c in b.columns])
    pd.testing.assert_frame_equal(a.reset_index(drop=True), b.reset_index(drop=True),
                                  check_exact=True)
