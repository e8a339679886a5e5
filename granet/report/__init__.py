"""The whole analysis of a packing as one self-contained HTML report plus tables.

:func:`analyze` runs the pipeline (contacts, navigation map, transmission,
propagation, layers, statistics) and returns an :class:`Analysis` holding
every stage and its tables; :func:`write` writes ``report.html`` (figures
embedded as PNG, tables, parameters and granet version) with the tables as
CSV and Parquet into a folder, atomically. ``granet analyze`` on the command
line is these two calls. :func:`write_frames_report` writes the time-series report of a
sequence of frames (``granet analyze --frames``, :func:`granet.ensembles.analyze_frames`).

Examples
--------
>>> import granet as gn, tempfile, os
>>> pk, K = gn.generate.deposition(200, seed=3)
>>> a = gn.report.analyze(pk, K, n_boot=0)
>>> path = gn.report.write(a, os.path.join(tempfile.mkdtemp(), "out"), formats=("csv",))
>>> {"report.html", "grains.csv", "layers.csv"} <= set(os.listdir(path.parent))
True
"""

from ._analysis import Analysis, analyze, parse_load, parse_rule
from ._series import render_frames, write_frames_report
from ._write import atomic_directory, write

__all__ = ["Analysis", "analyze", "write", "atomic_directory", "parse_rule", "parse_load",
           "render_frames", "write_frames_report"]
