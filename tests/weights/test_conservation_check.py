"""propagate(check=True): lost weight raises ConservationError, or warns when bad rows explain it.

Rows that miss 1 by more than the row tolerance (1e-9) are listed in
``T.report.bad_rows`` when the transmission is built, and propagation then
warns, naming them. The ConservationError path is for weight lost although no
row is reported: rows each inside the tolerance whose small losses add up
along a deep chain beyond the conservation tolerance.
"""

import warnings

import numpy as np
import pytest

import granet as gn
from granet.transmissions._transmission import ROW_TOL
from granet.weights._propagate import CONSERVATION_RTOL


def chain(n, q):
    """Grain k passes the fraction q to grain k + 1; the last grain is on the floor."""
    return gn.Transmission.from_arrays(n, np.arange(n - 1), np.arange(1, n), np.full(n - 1, q))


def test_rows_within_tolerance_that_lose_weight_raise():
    eps = 0.9 * ROW_TOL
    T = chain(200, 1.0 - eps)
    assert len(T.report.bad_rows) == 0
    # floor = Σ_k (1 - eps)^k over k < 200: a relative loss of about eps * 199 / 2
    with pytest.raises(gn.ConservationError, match="not conserved") as err:
        gn.propagate(T)
    assert "applied 200" in str(err.value)
    floor = gn.propagate(T, check=False).floor.sum()
    assert floor == pytest.approx(((1 - eps) ** np.arange(200)).sum(), rel=1e-13)
    assert (200 - floor) / 200 > 10 * CONSERVATION_RTOL
    # every method sees the loss
    for method in ("sparse", "layers"):
        with pytest.raises(gn.ConservationError):
            gn.propagate(T, method=method)


def test_rows_that_do_not_sum_to_one_are_reported_and_warned():
    T = chain(4, 0.5)
    assert T.report.bad_rows["grain"].tolist() == [0, 1, 2]
    np.testing.assert_allclose(T.report.bad_rows["row_sum"], 0.5)
    with pytest.warns(gn.GranetWarning, match="3 rows of Q do not sum to 1"):
        res = gn.propagate(T)
    # w = 1, 1.5, 1.75, 1.875: the floor gets 1.875 of the 4 applied
    np.testing.assert_allclose(res.weights, [1.0, 1.5, 1.75, 1.875])
    assert res.floor.sum() == pytest.approx(1.875)
    with pytest.raises(gn.SupportError, match="do not sum to 1"):
        gn.Transmission.from_arrays(4, [0, 1, 2], [1, 2, 3], [0.5, 0.5, 0.5], strict=True)


def test_the_check_tolerance_is_relative_1e_9():
    eps = 0.9 * ROW_TOL
    # relative loss eps (n - 1) / 2: 0.9e-9 for n = 3 (passes), 2.25e-9 for n = 6 (raises)
    res = gn.propagate(chain(3, 1.0 - eps))
    assert res.conservation_error == pytest.approx(eps, rel=1e-6)
    with pytest.raises(gn.ConservationError):
        gn.propagate(chain(6, 1.0 - eps))


def test_conserving_transmission_passes_the_check_silently():
    T = chain(200, 1.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        res = gn.propagate(T)
    assert res.floor.sum() == 200.0 and res.conservation_error == 0.0
