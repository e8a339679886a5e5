"""Binary q-model (q in {0, 1}): the critical case, where the variance of v = w/<w> grows
with depth instead of converging to 1/N (MODEL.md; Coppersmith et al., PRE 53, 4673)."""

import numpy as np
import pytest

import granet as gn
import granet.analysis as ga

DEPTHS = (10, 20, 40, 80, 159)


def _variance_by_row(law, seed):
    pk, T = gn.generate.qmodel(1000, 160, supports=2, law=law, seed=seed)
    res = gn.propagate(T)
    _, row = np.unique(-np.round(pk.height, 9), return_inverse=True)   # row 0 at the top
    v = ga.normalised_weights(np.asarray(res.weights), row)
    return np.array([np.var(v[row == d]) for d in DEPTHS])


@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, 1])
def test_binary_q_variance_grows_with_depth(seed):
    var = _variance_by_row("binary", seed)
    assert (np.diff(var) > 0).all() and var[-1] > 2.5 * var[1] and var[-1] > 4
    # the uniform q-model at the same depths stays below its limit 1/N = 1/2
    uni = _variance_by_row("uniform", seed)
    assert (uni < 0.5).all() and uni[-1] - uni[-2] < 0.1
