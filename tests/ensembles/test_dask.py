"""Ensembles on a 2-worker LocalCluster of processes: same results as serial, worker loss."""

import os
import signal
import threading
import time

import pytest

from granet.ensembles import Ensemble, EnsembleError, ensemble
from granet.ensembles._store import done_keys

from ensemble_helpers import frames_equal, small_spec

pytest.importorskip("dask.distributed")

# small depositions with a Delaunay C have a few thin layers, and the layering says so: not what
# these tests check
pytestmark = pytest.mark.filterwarnings("ignore:degenerate layering:granet.GranetWarning")
TABLES = ("summary", "grains", "layers", "elements", "chains", "roughness", "pause")


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The serial run of 12 realisations, in this process (no pause here)."""
    return ensemble(small_spec(), seeds=12, scheduler="serial",
                    out=tmp_path_factory.mktemp("serial"), progress=False)


def assert_same(ens, ref):
    assert ens.keys == ref.keys[:len(ens.keys)]
    for name in TABLES:
        r = ref.table(name)
        frames_equal(ens.table(name), r[r.key.isin(ens.keys)])


def test_two_workers_equal_serial(cluster, tmp_path, reference):
    ens = ensemble(small_spec(), seeds=8, scheduler=cluster, out=tmp_path, progress=False)
    assert ens.computed == 8 and ens.complete
    assert ens.realisations()["pid"].nunique() == 2  # both workers took part
    assert_same(ens, reference)
    first8 = Ensemble(reference.out, reference.tasks[:8], spec=reference.spec)
    frames_equal(ens.layer_statistics(), first8.layer_statistics())
    frames_equal(ens.pdf(), first8.pdf())


def test_killed_worker_loses_and_duplicates_nothing(cluster, tmp_path, reference):
    pids = list(cluster.run(os.getpid).values())
    seen = {}

    def killer():
        t0 = time.time()
        while len(done_keys(tmp_path)) < 2 and time.time() - t0 < 60:
            time.sleep(0.02)
        seen["done_at_kill"] = len(done_keys(tmp_path))
        os.kill(pids[0], signal.SIGKILL)  # a worker dies mid-run (its nanny restarts it)

    th = threading.Thread(target=killer)
    th.start()
    ens = ensemble(small_spec(), seeds=12, scheduler=cluster, out=tmp_path, progress=False)
    th.join()
    assert 2 <= seen["done_at_kill"] < 12  # the kill happened mid-run
    assert ens.complete and ens.computed == 12
    for name in TABLES:  # one file per realisation, no partial or duplicated file
        files = sorted(p.stem for p in (tmp_path / name).glob("*.parquet"))
        assert files == sorted(ens.keys)
        assert not list((tmp_path / name).glob(".*"))
    summ = ens.realisations()
    assert summ["key"].is_unique and len(summ) == 12
    assert pids[0] not in set(cluster.run(os.getpid).values())  # it really died
    assert_same(ens, reference)


def test_failed_task_is_reported_with_its_seed(cluster, tmp_path):
    (tmp_path / "bad.py").write_text("def bad(r):\n    if r.seed == 1:\n"
                                     "        raise RuntimeError('no luck')\n    return {'ok': 1}\n")
    spec = small_spec(extra=False)
    spec["analysis"] = {"tables": ["layers"], "extra": [f"{tmp_path / 'bad.py'}:bad"]}
    with pytest.raises(EnsembleError, match="seed 1 .*no luck") as info:
        ensemble(spec, seeds=3, scheduler=cluster, out=tmp_path / "o", progress=False)
    assert [t["seed"] for t in info.value.result.missing] == [1]
    assert len(info.value.result.keys) == 2
