"""The time-series report of a sequence of frames (``granet analyze --frames``): one HTML page."""

import datetime
import html
import warnings
from pathlib import Path

import numpy as np
import pandas as pd

from ._figures import png_base64
from ._html import _CSS, _kv, table_html

__all__ = ["render_frames", "write_frames_report"]

_COLUMNS = ["frame", "grains", "contacts", "contacts_kept", "contacts_made", "contacts_broken",
            "broken_fraction", "rearrangement", "mean_coordination", "rattlers", "mean_fn",
            "strong_contacts", "strong_persistence", "chains", "chain_births", "chain_deaths",
            "pressure", "deviatoric", "best_rule", "best_median_rel_error"]


def _figure(draw, caption, w=6.4, h=4.0, dpi=100):
    from matplotlib.figure import Figure

    fig = Figure(figsize=(w, h))
    ax = fig.add_subplot(1, 1, 1)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)   # e.g. a legend with no line
        draw(ax)
        fig.tight_layout()
    src = png_base64(fig, dpi=dpi)
    return (f'<figure><img alt="{html.escape(caption)}" src="data:image/png;base64,{src}">'
            f"<figcaption>{html.escape(caption)}</figcaption></figure>")


class _Frames:   # what granet.plot.tracking reads: an object with .frames
    def __init__(self, frames):
        self.frames = frames


def render_frames(frames, survival, chains=None, autocorrelation=None, notes=(), parameters=None):
    """The time-series report as an HTML string.

    Parameters
    ----------
    frames : DataFrame
        One row per frame (``frames.csv``): at least ``frame``, ``contacts_kept``,
        ``contacts_made``, ``contacts_broken``.
    survival : DataFrame
        :meth:`granet.frames.Tracking.survival` (``lifetime``, ``survival`` …).
    chains, autocorrelation : DataFrame, optional
        :attr:`granet.frames.Tracking.chains`, :meth:`~granet.frames.Tracking.force_autocorrelation`.
    notes : list of str
        Warnings shown at the top.
    parameters : dict, optional
        Shown as a table (inputs, options).

    Returns
    -------
    str

    Examples
    --------
    >>> import pandas as pd
    >>> f = pd.DataFrame({"frame": [0, 1], "grains": 3, "contacts": [2, 1], "contacts_kept": [0, 1],
    ...                   "contacts_made": [2, 0], "contacts_broken": [0, 1], "rearrangement": False})
    >>> s = pd.DataFrame({"lifetime": [1], "at_risk": [1], "events": [1], "censored": [0],
    ...                   "survival": [0.0]})
    >>> page = render_frames(f, s)
    >>> page.startswith("<!DOCTYPE html>") and "Frames in time" in page
    True
    """
    from .. import __version__, plot
    from ..plot._series import SERIES

    figs = []
    if {"contacts_kept", "contacts_made", "contacts_broken"} <= set(frames.columns):
        if "rearrangement" not in frames.columns:
            frames = frames.assign(rearrangement=False)
        figs.append(_figure(lambda ax: plot.tracking(_Frames(frames), ax=ax),
                            "Contacts kept, made and broken per frame (against the previous "
                            "frame, by the pair of grain ids); rearrangement frames shaded."))
    series = [c for c in SERIES if c in frames.columns
              and np.isfinite(frames[c].to_numpy(float, na_value=np.nan)).any()]
    if series:
        figs.append(_figure(lambda ax: plot.frame_series(frames, series, ax=ax),
                            "Per-frame measures of the measured force network."))
    if len(survival):
        figs.append(_figure(lambda ax: plot.lifetime_survival(survival, ax=ax),
                            "Kaplan–Meier survival of contact lifetimes (runs present in the "
                            "last frame censored; runs present in the first frame left out)."))
    if autocorrelation is not None and len(autocorrelation) and "lag" in autocorrelation:
        col = "autocorrelation" if "autocorrelation" in autocorrelation else autocorrelation.columns[1]
        figs.append(_figure(lambda ax: (ax.plot(autocorrelation["lag"], autocorrelation[col],
                                                marker=".", label=col),
                                        ax.set_xlabel("lag (frames)"), ax.legend()),
                            "Autocorrelation of the normal forces of kept contacts."))
    cards = [("frames", len(frames)), ("contacts (mean)", _mean(frames, "contacts")),
             ("broken (total)", int(frames["contacts_broken"].sum())
              if "contacts_broken" in frames else "—"),
             ("contact runs", int(survival["at_risk"].iloc[0]) if len(survival) and
              "at_risk" in survival else 0),
             ("rearrangements", int(frames["rearrangement"].sum())
              if "rearrangement" in frames else 0)]
    sections = []
    if notes:
        items = "".join(f"<li>{html.escape(n)}</li>" for n in notes)
        sections.append(f'<section class="warn"><h2>Notes</h2><ul>{items}</ul></section>')
    sections.append('<section><h2>Frames in time</h2><div class="cards">' + "".join(
        f"<div class=\"card\"><b>{html.escape(str(v))}</b><span>{html.escape(k)}</span></div>"
        for k, v in cards) + "</div></section>")
    if figs:
        sections.append(f'<section><h2>Time series</h2><div class="figs">{"".join(figs)}</div></section>')
    sections.append('<section><h2>Per frame</h2><div class="scroll">'
                    f"{table_html(frames, cols=_COLUMNS)}</div></section>")
    if len(survival):
        sections.append('<section><h2>Contact lifetime survival</h2><div class="scroll">'
                        f"{table_html(survival)}</div></section>")
    if chains is not None and len(chains):
        sections.append('<section><h2>Force chain lifetimes</h2><div class="scroll">'
                        f"{table_html(chains, max_rows=200)}</div></section>")
    if parameters:
        sections.append(f"<section><h2>Parameters</h2>{_kv(parameters)}</section>")
    return _page(sections, __version__, len(frames))


def _mean(df, col):
    if col not in df or not len(df):
        return "—"
    return f"{df[col].mean():.4g}"


def _page(sections, version, n):
    import matplotlib

    when = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">"
            f"<meta name=\"generator\" content=\"granet {html.escape(version)}\">"
            f"<title>granet frames report</title><style>{_CSS}</style></head><body>"
            f"<header><h1>granet frames report</h1><p>{n} frames</p></header>"
            f"<main>{''.join(sections)}</main><footer>granet {html.escape(version)} · matplotlib "
            f"{matplotlib.__version__} · generated {when}</footer></body></html>\n")


def write_frames_report(path, frames, survival, **kwargs):
    """Write :func:`render_frames` to ``path`` atomically; returns the path.

    Examples
    --------
    >>> import pandas as pd, tempfile, os
    >>> f = pd.DataFrame({"frame": [0], "contacts": [1], "contacts_kept": [0], "contacts_made": [1],
    ...                   "contacts_broken": [0]})
    >>> s = pd.DataFrame({"lifetime": [], "survival": []})
    >>> p = write_frames_report(os.path.join(tempfile.mkdtemp(), "report.html"), f, s)
    >>> p.name
    'report.html'
    """
    from .._errors import InputError

    if not isinstance(frames, pd.DataFrame) or "frame" not in frames.columns:
        raise InputError("write_frames_report: frames must be a DataFrame with a 'frame' column")
    text = render_frames(frames, survival, **kwargs)
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(text, encoding="utf-8")
    tmp.replace(path)
    return path
