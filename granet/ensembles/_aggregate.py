"""Aggregated statistics of an ensemble, read from its Parquet dataset."""

from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.parquet as pq

from .._errors import InputError
from ._store import done_keys, read_json, read_tables, table_path, write_table

__all__ = ["Ensemble"]

#: Summary columns that describe the run, not the realisation (they differ between runs).
RUN_METADATA = ("seconds", "pid")
_LAYER_QUANTITIES = ("grains", "elements", "n_plus_mean", "n_minus_mean", "c", "sigma",
                     "w0_mean", "location", "W_mean", "W_std", "w_mean", "w_std")


def _interval(mean, std, n, ci):
    """Student-t interval of a mean over n independent realisations (NaN for n < 2)."""
    from scipy import stats

    n = np.asarray(n, float)
    with np.errstate(invalid="ignore", divide="ignore"):
        t = np.where(n > 1, stats.t.ppf((1 + ci) / 2, np.maximum(n - 1, 1)), np.nan)
        half = t * np.asarray(std, float) / np.sqrt(n)
    return mean - half, mean + half


class Ensemble:
    """The results of an ensemble (returned by :func:`granet.ensembles.ensemble`).

    Every statistic is computed from the Parquet dataset in :attr:`out`, over
    the realisations that are done. Realisations are independent, so
    confidence intervals are Student-t intervals over realisations
    (grains and elements of one realisation are correlated and are not
    counted as independent samples).

    Attributes
    ----------
    out : Path
    spec : dict
    tasks : list of dict
        ``key``, ``seed``, ``params``, ``point`` of every planned realisation.
    computed : int
        Realisations computed by the call that returned this object (the
        rest were already in ``out``).
    """

    def __init__(self, out, tasks, computed=0, spec=None):
        self.out = Path(out)
        self.tasks = [{k: t[k] for k in ("key", "seed", "params", "point")} for t in tasks]
        self.computed = int(computed)
        self.spec = spec if spec is not None else (tasks[0]["spec"] if tasks and "spec" in tasks[0]
                                                   else read_json(self.out / "manifest.json")["spec"])

    @classmethod
    def open(cls, out):
        """The ensemble of the last run in ``out`` (from its ``manifest.json``)."""
        m = read_json(Path(out) / "manifest.json")
        return cls(out, m["tasks"], spec=m["spec"])

    def __repr__(self):
        return (f"<Ensemble {str(self.out)!r} done={len(self.keys)}/{len(self.tasks)} "
                f"computed={self.computed}>")

    @property
    def keys(self):
        """Keys of the finished realisations, in plan order."""
        done = done_keys(self.out)
        return [t["key"] for t in self.tasks if t["key"] in done]

    @property
    def missing(self):
        """Tasks not done yet (interrupted or failed)."""
        done = done_keys(self.out)
        return [t for t in self.tasks if t["key"] not in done]

    @property
    def complete(self):
        return not self.missing

    def _ci(self, ci):
        return float(self.spec["statistics"]["ci"] if ci is None else ci)

    # -- raw tables ---------------------------------------------------------
    def table(self, name, columns=None):
        """One table of every finished realisation, concatenated in plan order.

        Parameters
        ----------
        name : str
            ``"summary"``, ``"grains"``, ``"layers"``, ``"elements"`` or the
            name of an extra analysis.
        columns : list of str, optional

        Returns
        -------
        DataFrame
            With the columns ``key``, ``seed``, ``params`` (JSON text of the
            sweep point) in front.
        """
        t = read_tables(self.out, name, self.keys, columns=columns)
        return pd.DataFrame() if t is None else t.to_pandas()

    def realisations(self):
        """The summary table: one row per finished realisation.

        Columns: ``key``, ``seed``, ``params``, ``n_grains``, ``n_contacts``,
        ``n_neighbours``, ``n_edges``, ``n_layers``, ``n_elements``,
        ``n_unreached``, ``n_undersupported``, ``total`` (Σ w0), ``floor``,
        ``unsupported``, ``conservation_error``, ``v_max``, one column
        ``<extra>.<column>`` per numeric value of a one-row extra analysis,
        and the run metadata ``seconds`` and ``pid`` (which differ between
        runs).
        """
        return self.table("summary")

    def _groups(self):
        groups = {}
        for t in self.tasks:
            groups.setdefault(t["params"], [])
        done = done_keys(self.out)
        for t in self.tasks:
            if t["key"] in done:
                groups[t["params"]].append(t["key"])
        return groups

    # -- statistics ---------------------------------------------------------
    def pdf(self, bins=None, range=None, ci=None):
        r"""Pooled P(v) of the normalised weights :math:`v = w/\langle w\rangle_\alpha`.

        Histograms are accumulated file by file (memory independent of the
        ensemble size). Unreached grains (v = NaN) are left out; values
        beyond ``range`` count in the normalisation, not in a bin.

        Parameters
        ----------
        bins : int, optional
            Default the spec's ``[statistics] bins``.
        range : (lo, hi), optional
            Default the spec's ``[statistics] range``.
        ci : float, optional
            Confidence level; default the spec's.

        Returns
        -------
        DataFrame
            One row per bin and sweep point: ``params``, ``v_lo``, ``v_hi``,
            ``v`` (bin centre), ``count`` (pooled), ``pdf`` (pooled density),
            ``pdf_lo``, ``pdf_hi`` (interval from the spread of the
            per-realisation densities), ``realisations``.
        """
        st = self.spec["statistics"]
        bins = int(st["bins"] if bins is None else bins)
        lo, hi = (st["range"] if range is None else range)
        ci = self._ci(ci)
        edges = np.linspace(float(lo), float(hi), bins + 1)
        width = np.diff(edges)
        frames = []
        for params, keys in self._groups().items():
            if not keys:
                continue
            H = np.zeros((len(keys), bins))
            N = np.zeros(len(keys))
            for r, k in enumerate(keys):
                p = table_path(self.out, "grains", k)
                if not p.is_file():
                    raise InputError("pdf() needs the 'grains' table: add it to [analysis] tables")
                v = pq.read_table(p, columns=["v"]).column("v").to_numpy(zero_copy_only=False)
                v = v[np.isfinite(v)]
                H[r] = np.histogram(v, edges)[0]
                N[r] = v.size
            dens = H / np.maximum(N, 1)[:, None] / width
            pooled = H.sum(0) / max(N.sum(), 1) / width
            sd = dens.std(0, ddof=1) if len(keys) > 1 else np.full(bins, np.nan)
            plo, phi = _interval(pooled, sd, len(keys), ci)
            frames.append(pd.DataFrame({"params": params, "v_lo": edges[:-1], "v_hi": edges[1:],
                                        "v": 0.5 * (edges[:-1] + edges[1:]), "count": H.sum(0),
                                        "pdf": pooled, "pdf_lo": plo, "pdf_hi": phi,
                                        "realisations": len(keys)}))
        return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()

    def layer_statistics(self, quantities=None, ci=None):
        r"""Per-layer means over realisations of the layer table, with confidence intervals.

        Parameters
        ----------
        quantities : list of str, optional
            Columns of :meth:`granet.Layering.table`; default ``grains``,
            ``elements``, ``n_plus_mean``, ``n_minus_mean``, ``c``, ``sigma``
            and the weight columns when present.
        ci : float, optional

        Returns
        -------
        DataFrame
            Tidy, one row per sweep point, layer and quantity: ``params``,
            ``layer``, ``quantity``, ``mean``, ``std`` (between
            realisations), ``lo``, ``hi``, ``realisations`` (how many have
            that layer).
        """
        return self.table_statistics("layers", "layer", quantities or _LAYER_QUANTITIES,
                                     ci=ci, strict=quantities is not None)

    def table_statistics(self, name, by, quantities=None, ci=None, strict=True):
        """Means over realisations of the columns of a per-realisation table, grouped by ``by``.

        Parameters
        ----------
        name : str
            A table, e.g. ``"roughness"`` (grouped by ``"k"``, the layer
            separation) or ``"layers"`` (by ``"layer"``).
        by : str
            The column that indexes the rows of one realisation's table.
        quantities : list of str, optional
            Default every numeric column.
        ci : float, optional

        Returns
        -------
        DataFrame
            Tidy: ``params``, ``by``, ``quantity``, ``mean``, ``std``, ``lo``,
            ``hi``, ``realisations``.
        """
        df = self.table(name)
        if df.empty:
            return pd.DataFrame(columns=["params", by, "quantity", "mean", "std", "lo", "hi",
                                         "realisations"])
        if by not in df.columns:
            raise InputError(f"table {name!r} has no column {by!r}; have {sorted(df.columns)}")
        if quantities is None:
            quantities = [c for c in df.columns if c not in ("key", "seed", "params", by)
                          and pd.api.types.is_numeric_dtype(df[c])]
        bad = [c for c in quantities if c not in df.columns]
        if bad and strict:
            raise InputError(f"unknown quantities {bad} in table {name!r}; have {sorted(df.columns)}")
        q = [c for c in quantities if c in df.columns]
        return self._tidy(df, ["params", by], q, ci)

    def scalars(self, ci=None):
        """Means over realisations of every numeric summary value, with confidence intervals.

        Includes the one-row extra analyses (e.g. a chain or roughness
        persistence length), as ``<extra>.<column>``.

        Returns
        -------
        DataFrame
            ``params``, ``quantity``, ``mean``, ``std``, ``lo``, ``hi``,
            ``realisations``.
        """
        df = self.table("summary")
        if df.empty:
            return pd.DataFrame(columns=["params", "quantity", "mean", "std", "lo", "hi",
                                         "realisations"])
        q = [c for c in df.columns if c not in ("key", "seed", "params", *RUN_METADATA)
             and pd.api.types.is_numeric_dtype(df[c])]
        return self._tidy(df, ["params"], q, ci)

    def _tidy(self, df, by, quantities, ci):
        ci = self._ci(ci)
        long = df.melt(id_vars=by, value_vars=quantities, var_name="quantity")
        long["value"] = long["value"].astype(float)
        g = long.groupby(by + ["quantity"], sort=False)["value"]
        res = g.agg(mean="mean", std="std", realisations="count").reset_index()
        res["lo"], res["hi"] = _interval(res["mean"].to_numpy(), res["std"].to_numpy(),
                                         res["realisations"].to_numpy(), ci)
        order = {q: i for i, q in enumerate(quantities)}
        res["_q"] = res["quantity"].map(order)
        res = res.sort_values(by + ["_q"], kind="stable").drop(columns="_q")
        return res[by + ["quantity", "mean", "std", "lo", "hi", "realisations"]].reset_index(drop=True)

    def statistics(self, ci=None):
        """All aggregates (see the methods).

        Returns
        -------
        dict
            ``"layers"`` (:meth:`layer_statistics`), ``"scalars"``
            (:meth:`scalars`: counts, conservation, chain statistics and
            persistence lengths, ...), ``"pdf"`` (:meth:`pdf`, with the
            ``grains`` table) and ``"roughness"`` (correlation of layer
            heights and curvatures at separation k, with the ``roughness``
            table).
        """
        tables = self.spec["analysis"]["tables"]
        out = {"layers": self.layer_statistics(ci=ci), "scalars": self.scalars(ci=ci)}
        if "grains" in tables:
            out["pdf"] = self.pdf(ci=ci)
        if "roughness" in tables:
            out["roughness"] = self.table_statistics("roughness", "k", ci=ci)
        return out

    def write_statistics(self, ci=None):
        """Write :meth:`statistics` to ``out/statistics/<name>.parquet`` (atomically).

        Returns
        -------
        dict
            ``{name: path}``.
        """
        paths = {}
        for name, df in self.statistics(ci=ci).items():
            write_table(df, self.out, "statistics", name)
            paths[name] = table_path(self.out, "statistics", name)
        return paths
