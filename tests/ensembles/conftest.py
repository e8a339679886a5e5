import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))  # for ensemble_helpers

from ensemble_helpers import WORKER_PAUSE  # noqa: E402


@pytest.fixture(scope="session")
def cluster():
    """A 2-worker LocalCluster of processes, shared by the Dask tests."""
    distributed = pytest.importorskip("dask.distributed")
    import logging

    # workers pause in the extra analysis so that a test can act mid-run
    c = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                 dashboard_address=":0", silence_logs=logging.ERROR,
                                 env={"GRANET_TEST_PAUSE": str(WORKER_PAUSE)})
    client = distributed.Client(c)
    client.run(__import__, "granet.ensembles._realise")  # pay the imports once
    yield client
    client.close()
    c.close()
