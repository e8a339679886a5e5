"""An extra analysis for the ensemble tests: slows a realisation down on request.

``GRANET_TEST_PAUSE`` (seconds, default 0) is read in the worker, so a run can
be interrupted mid-way while the results stay a pure function of the seed.
"""

import os
import time

import numpy as np


def pause(r):
    time.sleep(float(os.environ.get("GRANET_TEST_PAUSE", "0")))
    w = np.asarray(r.propagation.weights)
    return {"w_max": float(w.max()), "n_load_set": int(len(r.layering.load_set))}
