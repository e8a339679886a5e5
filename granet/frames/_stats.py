"""Statistics of a tracked sequence: rearrangement frames, Kaplan–Meier survival of contact
runs, the autocorrelation of kept contacts' forces (definitions in :class:`Tracking`'s methods
and :func:`track`)."""

import warnings

import numpy as np
import pandas as pd

from .._errors import GranetWarning
from ._keys import compare

__all__ = []

#: fewest compared frames (frames after the first with contacts before) for the rearrangement rule
MIN_REARRANGEMENT_FRAMES = 5
#: MAD → standard deviation of a normal distribution
MAD_SCALE = 1.4826


def rearrangements(broken_fraction, k, stacklevel=2):
    """Frames whose broken fraction exceeds median + k · 1.4826 · MAD (granet's rule), and the
    threshold (NaN when the rule was not applied: ``k`` None or too few frames)."""
    b = np.asarray(broken_fraction, float)
    ok = np.isfinite(b)
    out = np.zeros(b.size, bool)
    if k is None:
        return out, np.nan
    if ok.sum() < MIN_REARRANGEMENT_FRAMES:
        warnings.warn(f"only {int(ok.sum())} frames compared with a previous frame that had contacts: "
                      f"the rearrangement rule needs at least {MIN_REARRANGEMENT_FRAMES}; no frame is "
                      "marked as a rearrangement", GranetWarning, stacklevel=stacklevel + 1)
        return out, np.nan
    med = float(np.median(b[ok]))
    mad = float(np.median(np.abs(b[ok] - med)))
    if mad == 0:
        warnings.warn("the broken fraction has zero median absolute deviation (most frames break the "
                      "same fraction of contacts): every frame above the median is marked as a "
                      "rearrangement", GranetWarning, stacklevel=stacklevel + 1)
    thr = med + k * MAD_SCALE * mad
    out[ok] = b[ok] > thr
    return out, thr


def kaplan_meier(life, event):
    """Kaplan–Meier table of durations ``life`` (> 0) with ``event`` (False: right-censored)."""
    times, inv = np.unique(life, return_inverse=True)
    events = np.bincount(inv, weights=event, minlength=times.size).astype(np.int64)
    total = np.bincount(inv, minlength=times.size)
    at_risk = life.size - np.concatenate([[0], np.cumsum(total)[:-1]])
    surv = np.cumprod(1.0 - events / at_risk)
    return pd.DataFrame({"lifetime": times, "at_risk": at_risk, "events": events,
                         "censored": total - events, "survival": surv})


def autocorrelation(run, t, df, n_frames, var, max_lag):
    """C(τ) for τ = 0..max_lag from the (run, frame, δf) entries of every contact and frame."""
    order = np.argsort(run, kind="stable")          # a run's entries in time order
    run, t, df = run[order], t[order], df[order]
    lags = np.arange(int(max_lag) + 1)
    pairs = np.zeros(lags.size, np.int64)
    corr = np.full(lags.size, np.nan)
    T = np.int64(n_frames)
    key = run * T + t                               # sorted: by run, then frame
    for tau in lags:                                # one vectorised pass per lag
        src = np.flatnonzero(t + tau < T)           # (run, t) -> (run, t + tau) of the same run
        pos, hit = compare(key, key[src] + tau)
        pairs[tau] = int(hit.sum())
        if pairs[tau] and var > 0:
            corr[tau] = float(np.dot(df[src[hit]], df[pos[hit]])) / pairs[tau] / var
    return pd.DataFrame({"lag": lags, "pairs": pairs, "correlation": corr})
