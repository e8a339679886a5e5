"""Running an ensemble: one task per realisation, serially or on dask.distributed."""

import contextlib
import hashlib
import logging
import os
import tempfile
from pathlib import Path

from .._errors import GranetError, InputError
from .._progress import bar as progress_bar
from ._aggregate import Ensemble
from ._realise import describe_failure, run_realisation
from ._spec import (apply_params, expand_params, load_spec, params_json, realisation_key,
                    seed_list)
from ._store import done_keys, remove_temporaries, write_json

__all__ = ["ensemble", "EnsembleError", "plan"]


class EnsembleError(GranetError):
    """Some realisations failed; the others are saved.

    Attributes
    ----------
    failures : list of str
        One line per failed realisation (seed, parameters, error).
    result : Ensemble
        The realisations that finished.
    """

    def __init__(self, message, failures, result):
        super().__init__(message)
        self.failures = failures
        self.result = result


def plan(spec, seeds=None, params=None):
    """The realisations of an ensemble, without running anything.

    Returns
    -------
    spec : dict
        The checked spec.
    tasks : list of dict
        One per realisation, in run order (sweep points, then seeds):
        ``key``, ``seed``, ``params`` (canonical JSON of the sweep point),
        ``point`` (its index) and ``spec`` (the effective spec).
    """
    spec = load_spec(spec)
    seeds = seed_list(spec["ensemble"].get("seeds") if seeds is None else seeds)
    points = expand_params(spec["params"] if params is None else params)
    tasks, seen = [], set()
    for i, point in enumerate(points):
        eff = apply_params(spec, point)
        text = params_json(point)
        for s in seeds:
            key = realisation_key(eff, s)
            if key in seen:  # two sweep points giving the same realisation
                continue
            seen.add(key)
            tasks.append({"key": key, "seed": s, "params": text, "point": i, "spec": eff})
    return spec, tasks


def ensemble(spec, seeds=None, params=None, scheduler=None, workers=None, out=None,
             progress=None):
    r"""Run an ensemble of realisations, one Dask task each, streamed to a Parquet dataset.

    Each realisation generates (or imports) a packing from its seed, builds
    C, K and Q, propagates the weights, finds the layers and writes its
    tables into ``out`` as soon as it finishes (one file per realisation and
    table, written atomically, named by a hash of the effective spec and the
    seed). Realisations already in ``out`` are not recomputed, so re-running
    an interrupted ensemble computes only what is missing, and, because a
    realisation is a pure function of (spec, seed), the dataset is then
    identical to an uninterrupted run.

    Parameters
    ----------
    spec : path, str or dict
        SPEC.toml file or dict (format: :mod:`granet.ensembles`).
    seeds : int, list of int or {"start", "count"}, optional
        Default the spec's ``[ensemble] seeds``. An int n means 0 … n-1.
    params : dict of lists or list of dicts, optional
        A sweep over dotted spec keys, e.g. ``{"transmission.rule":
        ["uniform", "random"]}`` (every combination); default the spec's
        ``[params]``. Each sweep point runs every seed.
    scheduler : None, "serial", str, distributed.Client or cluster, optional
        ``None``: start a ``LocalCluster`` of ``workers`` processes (one
        thread each) and close it at the end. ``"serial"``: run in this
        process without Dask. A scheduler address (``"tcp://host:8786"``),
        a ``Client`` or a cluster object: use it (left running). Workers
        write into ``out`` directly, so it must be a path they can reach.
    workers : int, optional
        Worker processes of the local cluster; default ``os.cpu_count()``.
    out : path, optional
        Output directory (created); default the spec's ``[ensemble] out``,
        else a new temporary directory.
    progress : bool, optional
        A tqdm bar of realisations done, on stderr.
        Default: only when stderr is a terminal; the environment variable
        ``GRANET_PROGRESS=1`` or ``0`` forces bars on or off.

    Returns
    -------
    Ensemble
        Reads the dataset: ``realisations()``, ``table(name)``,
        ``pdf()`` (pooled P(v)), ``layer_statistics()`` (per-layer means of
        n⁺, n⁻ … with confidence intervals), ``scalars()``.

    Raises
    ------
    EnsembleError
        After every other realisation finished, if some failed (their seeds
        and errors are listed; ``.result`` holds the rest).

    Examples
    --------
    >>> import granet as gn, tempfile
    >>> spec = {"packing": {"n": 200}, "network": {"navigation": "delaunay"}}
    >>> ens = ensemble(spec, seeds=3, scheduler="serial", out=tempfile.mkdtemp(), progress=False)
    >>> len(ens.realisations()), ens.computed
    (3, 3)
    >>> ensemble(spec, seeds=4, scheduler="serial", out=ens.out, progress=False).computed
    1
    """
    spec, tasks = plan(spec, seeds=seeds, params=params)
    if out is None:
        out = spec["ensemble"].get("out") or tempfile.mkdtemp(prefix="granet-ensemble-")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    write_json({"spec": spec, "tasks": [{k: t[k] for k in ("key", "seed", "params", "point")}
                                        for t in tasks]}, out / "manifest.json")
    done = done_keys(out)
    todo = [t for t in tasks if t["key"] not in done]
    failures = []
    bar = progress_bar(progress, total=len(tasks), initial=len(tasks) - len(todo),
                       desc="realisations", unit="real")
    try:
        if todo:
            if scheduler == "serial":
                _serial(todo, out, bar, failures)
            else:
                _distributed(todo, out, bar, failures, scheduler, workers)
    finally:
        bar.close()
    if not failures:
        remove_temporaries(out)
    result = Ensemble(out, tasks, computed=len(todo) - len(failures), spec=spec)
    if failures:
        raise EnsembleError(f"{len(failures)} of {len(tasks)} realisations failed "
                            f"(the others are saved in {str(out)!r}); first: {failures[0]}",
                            failures, result)
    return result


def _serial(todo, out, bar, failures):
    for t in todo:
        try:
            run_realisation(t["spec"], t["seed"], t["key"], t["params"], str(out))
        except Exception as exc:  # noqa: BLE001 - reported with the seed, like a failed task
            failures.append(describe_failure(exc, t["seed"], t["params"]))
        bar.update(1)


@contextlib.contextmanager
def _client(scheduler, workers):
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        raise InputError("running an ensemble on Dask needs dask.distributed: "
                         "pip install 'granet[ensemble]' (or scheduler='serial')") from None
    if scheduler is None:
        n = int(workers) if workers else (os.cpu_count() or 1)
        if n < 1:
            raise InputError(f"workers must be >= 1, got {workers}")
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                               dashboard_address=":0", silence_logs=logging.CRITICAL)
        client = Client(cluster)
        try:
            yield client
        finally:
            client.close(timeout=10)
            cluster.close(timeout=10)
    elif isinstance(scheduler, Client):
        yield scheduler
    elif isinstance(scheduler, str) or hasattr(scheduler, "scheduler_address"):
        client = Client(scheduler)
        try:
            yield client
        finally:
            client.close(timeout=10)
    else:
        raise InputError(f"scheduler must be None, 'serial', an address, a Client or a cluster, "
                         f"got {scheduler!r}")


def _distributed(todo, out, bar, failures, scheduler, workers):
    from dask.distributed import as_completed

    # Dask keys name the realisation and the output directory: a client that resumes a run
    # whose tasks are still on the scheduler (e.g. after its client was killed) shares them
    tag = hashlib.sha1(str(Path(out).resolve()).encode()).hexdigest()[:8]
    with _client(scheduler, workers) as client:
        futures = [client.submit(run_realisation, t["spec"], t["seed"], t["key"], t["params"],
                                 str(out), key=f"granet-realisation-{t['key']}-{tag}", pure=False)
                   for t in todo]
        by_key = {f.key: t for f, t in zip(futures, todo)}
        try:
            for f in as_completed(futures):
                t = by_key[f.key]
                if f.status == "error":
                    failures.append(describe_failure(f.exception(), t["seed"], t["params"]))
                elif f.status != "finished":  # e.g. cancelled by another client
                    failures.append(f"seed {t['seed']} params {t['params']}: task {f.status}")
                f.release()
                bar.update(1)
        finally:  # interrupted: drop what is queued; finished realisations are on disk
            client.cancel([f for f in futures if not f.done()])
