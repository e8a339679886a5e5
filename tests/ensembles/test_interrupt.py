"""An interrupted client (SIGINT = Ctrl-C, SIGKILL) loses nothing; the same command resumes."""

import os
import signal
import subprocess
import sys
import time

import pyarrow.parquet as pq
import pytest

from granet.ensembles import ensemble
from granet.ensembles._store import done_keys

from ensemble_helpers import PAUSE, frames_equal, small_spec

pytest.importorskip("dask.distributed")

# small depositions with a Delaunay C have a few thin layers, and the layering says so: not what
# these tests check
pytestmark = pytest.mark.filterwarnings("ignore:degenerate layering:granet.GranetWarning")
N = 10


def spec_file(tmp_path):
    p = tmp_path / "spec.toml"
    p.write_text('[packing]\ngenerator = "deposition"\nn = 300\nradii = [0.8, 1.2]\n'
                 '[network]\nnavigation = "delaunay"\n'
                 f'[analysis]\nextra = ["{PAUSE}"]\n'
                 '[statistics]\nbins = 30\nrange = [0.0, 3.0]\n'
                 f'[ensemble]\nseeds = {N}\n')
    return p


def start(tmp_path, out, scheduler=None):
    """``python -m granet.ensembles`` on its own local cluster, or as a client of ``scheduler``."""
    env = dict(os.environ, GRANET_TEST_PAUSE="0.4")
    where = ["--workers", "2"] if scheduler is None else ["--scheduler", scheduler]
    with open(tmp_path / "stderr.txt", "w") as err:  # a file: orphaned workers may hold pipes
        return subprocess.Popen([sys.executable, "-m", "granet.ensembles",
                                 str(spec_file(tmp_path)), "--out", str(out), "--quiet", *where],
                                env=env, start_new_session=True, stdout=subprocess.DEVNULL,
                                stderr=err)


def wait_for(out, k, proc, timeout=90):
    t0 = time.time()
    while len(done_keys(out)) < k:
        assert proc.poll() is None, "the run ended early"
        assert time.time() - t0 < timeout, "no progress"
        time.sleep(0.02)


def reap(proc):
    """End the process group this test started (the orphaned cluster after a SIGKILL)."""
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    proc.wait(timeout=30)


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    d = tmp_path_factory.mktemp("ref")
    return ensemble(spec_file(d), scheduler="serial", out=d / "out", progress=False)


def idle(client, timeout=30):
    """Wait until the scheduler has dropped the tasks of a vanished client."""
    t0 = time.time()
    while any(client.processing().values()) or client.run_on_scheduler(
            lambda dask_scheduler: len(dask_scheduler.tasks)):
        assert time.time() - t0 < timeout
        time.sleep(0.05)


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGKILL], ids=["ctrl-c", "kill-9"])
def test_interrupted_client_resumes(tmp_path, sig, cluster, reference):
    """Ctrl-C: a run on its own LocalCluster. kill -9: a client of a running scheduler."""
    out = tmp_path / "out"
    external = sig == signal.SIGKILL
    proc = start(tmp_path, out, cluster.scheduler.address if external else None)
    try:
        wait_for(out, 2, proc)
        os.kill(proc.pid, sig)
        proc.wait(timeout=60)
        if sig == signal.SIGINT:
            err = (tmp_path / "stderr.txt").read_text()
            assert proc.returncode == 130, err
            assert "run the same command again" in err
    finally:
        reap(proc)
    if external:
        idle(cluster)
    done = done_keys(out)
    assert 2 <= len(done) < N
    for p in out.glob("*/*.parquet"):  # whatever is visible is complete
        pq.read_metadata(p)
    ens = ensemble(spec_file(tmp_path), scheduler=cluster, out=out, progress=False)
    assert ens.computed == N - len(done) and ens.complete
    assert not list(out.glob("*/.*.tmp"))
    for name in ("summary", "grains", "layers", "elements", "chains", "roughness", "pause"):
        frames_equal(ens.table(name), reference.table(name))
    frames_equal(ens.layer_statistics(), reference.layer_statistics())
    frames_equal(ens.pdf(), reference.pdf())
