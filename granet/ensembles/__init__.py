r"""Ensembles of realisations on Dask, streamed to a Parquet dataset.

Force statistics need many realisations and parameter sweeps many more.
:func:`ensemble` runs each realisation (generate or import a packing → C,
K, Q → weights → layers → tables) as one task on ``dask.distributed``: a
``LocalCluster`` of processes by default, or any running scheduler. Each
realisation writes its tables into the output directory as soon as it
finishes: ``DIR/<table>/<key>.parquet``, so each table directory is a
Parquet dataset (``pandas.read_parquet(DIR / "layers")``; layout in
:mod:`granet.ensembles._store`). Aggregated statistics are computed from
that dataset by :class:`Ensemble`; ``granet ensemble`` also writes them to
``DIR/statistics/``.

Fault tolerance: a realisation is a pure function of its effective spec and
seed, its files are named by a hash of both and written atomically, and its
summary file is written last. An interrupted run (Ctrl-C, a killed worker,
a killed client) therefore loses no finished realisation, and re-running
the same command computes only the missing ones; the dataset is then
identical to that of an uninterrupted run (apart from the run metadata
``seconds`` and ``pid`` of the summary). The key hashes the seed and the
sections ``[packing]``, ``[network]``, ``[transmission]``, ``[load]`` and
``[analysis]`` after the sweep point is applied; ``[statistics]``,
``[ensemble]`` and ``[params]`` do not change it. It does not hash the
granet version: start a new DIR after upgrading granet.

SPEC.toml
---------
Every section and key is optional; shown with their defaults or examples::

    [packing]                   # how a realisation gets its packing
    generator = "deposition"    # a function of granet.generate, called with seed=...
    n = 10000                   # every other key is a keyword of the generator
    dim = 2                     # (TOML arrays become tuples: radii = [0.8, 1.2])
    radii = [0.8, 1.2]
    # or import one packing per seed instead of generating it (paths relative to SPEC.toml):
    # grains = "data/grains_{seed}.csv"      # granet.io.read_grains
    # contacts = "data/contacts_{seed}.csv"  # granet.io.read_contacts
    # box = [40.0]                           # other keys: granet.io.from_tables options
    # down = [0.0, 1.0]                      #   e.g. image coordinates (y grows downward)

    [network]
    navigation = "set"          # C: gn.navigation_map method ("set", "delaunay", "radical",
                                #    "contacts" = C equals K)
    contacts = "packing"        # K: the generator's / file's contacts, or "geometric" =
    tol = 1e-6                  #    gn.contacts(pk, tol)

    [transmission]
    rule = "uniform"            # gn.transmission rule: "uniform", "random", ["dirichlet", a],
                                # "balance", "measured" (imported forces)
    orientation = "height"      # "height": K oriented by gravity (gn.transmission);
                                # "supports": the deposition's exact (grain, support) pairs

    [load]
    set = "top"                 # load set S of the layering: "top", [lo, hi] (floats: a
                                # horizontal interval) or a list of grain indices

    [analysis]
    tables = ["grains", "layers", "elements", "chains", "roughness"]
                                # per-realisation tables: grains (layer, element, w0, weight,
                                # v = w/<w>_layer), layers (Layering.table), elements
                                # (Layering.elements), chains (analysis.chain_statistics: one
                                # row), roughness (analysis.layer_persistence of heights, with
                                # curvature_corr; the persistence lengths go to the summary)
    extra = []                  # user analyses "module:function" or "file.py:function",
                                # f(realisation) -> DataFrame or dict of scalars

    [statistics]
    bins = 60                   # pooled P(v) histogram
    range = [0.0, 6.0]
    ci = 0.95                   # confidence level of the intervals

    [ensemble]
    seeds = 200                 # n (0 … n-1), {start = 100, count = 50} or [3, 7, 11]
    out = "results"             # output directory, relative to SPEC.toml (--out / out= win)

    [params]                    # a sweep: every combination of these values,
    "transmission.rule" = ["uniform", "random"]  # each run with every seed
    "packing.radii" = [[1.0, 1.0], [0.8, 1.2]]

The seed of a realisation seeds two independent streams (spawned with
``numpy.random.SeedSequence``): one for the generator, one for the
transmission rule; sweep points share seeds (common random numbers). For
imported packings the seed fills ``{seed}`` in the file names.

Every frame of a run or an experiment is analysed, one task per frame, and tracked by
:func:`analyze_frames` (``granet analyze --frames``; layout in :mod:`granet.ensembles._frames`).

One huge packing is streamed through slabs on Dask by :func:`propagate_slabs`
(:class:`Slabs`; docs/scale.md).

A script that starts a local cluster (``scheduler=None``) must guard its
entry point with ``if __name__ == "__main__":``: the workers are new
processes that import the script.

Examples
--------
>>> import granet as gn, tempfile
>>> from granet.ensembles import ensemble
>>> spec = {"packing": {"n": 300, "radii": [0.8, 1.2]}, "network": {"navigation": "delaunay"}}
>>> ens = ensemble(spec, seeds=4, scheduler="serial", out=tempfile.mkdtemp(), progress=False)
>>> ens.realisations()[["seed", "n_grains"]].values.tolist()
[[0, 300], [1, 300], [2, 300], [3, 300]]
>>> lay = ens.layer_statistics()
>>> sorted(set(lay.columns))
['hi', 'layer', 'lo', 'mean', 'params', 'quantity', 'realisations', 'std']
"""

from ._aggregate import Ensemble
from ._frames import FrameRun, FramesError, analyze_frames
from ._realise import TABLES, Realisation, realise
from ._run import EnsembleError, ensemble, plan
from ._slabs import Slabs, propagate_slabs, slab_labels
from ._spec import DEFAULTS, load_spec, realisation_key

__all__ = ["ensemble", "Ensemble", "EnsembleError", "Realisation", "realise", "plan",
           "load_spec", "realisation_key", "DEFAULTS", "TABLES", "Slabs", "propagate_slabs",
           "slab_labels", "analyze_frames", "FrameRun", "FramesError"]
