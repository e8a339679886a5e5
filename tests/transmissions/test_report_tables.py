"""TransmissionReport's tables are made when first read: the same tables, for the
transmission they belong to (clones included), surviving a pickle round trip."""

import gc
import pickle
import weakref

import numpy as np
import pytest

import granet as gn


def off_one():
    """Grain 0 passes 0.5 + 0.4 (a bad row), grain 1 passes 1.0; grain 3 carries nobody and is
    off the floor with no support (under-supported)."""
    return gn.Transmission.from_arrays(4, [0, 0, 1], [1, 2, 2], [0.5, 0.4, 1.0],
                                       on_floor=[False, False, True, False])


def test_tables_are_made_on_first_read_and_kept():
    T = off_one()
    assert "bad_rows" not in vars(T.report) and "undersupported" not in vars(T.report)
    bad = T.report.bad_rows
    assert bad["grain"].tolist() == [0] and bad["row_sum"].tolist() == [pytest.approx(0.9, abs=1e-15)]
    assert T.report.bad_rows is bad  # made once
    assert T.report.undersupported["grain"].tolist() == [3]
    assert T.report.negative_forces.columns.tolist() == ["sender", "supporter", "f_down"]
    assert len(T.report.negative_forces) == 0
    assert not T.report.ok
    assert repr(T.report) == ("<TransmissionReport undersupported=1 bad_rows=1 balance_failures=0 "
                              "negative_forces=0 cycles=0>")


def test_unknown_attribute_is_an_attribute_error():
    with pytest.raises(AttributeError, match="no attribute 'bad_row'"):
        off_one().report.bad_row


def test_clone_tables_belong_to_the_clone():
    T = off_one()
    U = T.with_fractions([0.5, 0.5, 1.0])
    W = T.with_w0(np.arange(4.0))
    assert len(U.report.bad_rows) == 0 and len(T.report.bad_rows) == 1
    assert W.report.bad_rows["grain"].tolist() == [0]
    assert U.report.undersupported["grain"].tolist() == [3]
    # a table already read is replaced when the clone's fractions change it
    V = off_one()
    assert len(V.report.bad_rows) == 1
    assert len(V.with_fractions([0.5, 0.5, 1.0]).report.bad_rows) == 0
    assert len(V.report.bad_rows) == 1


@pytest.mark.filterwarnings("ignore:weight is not conserved:granet.GranetWarning")
@pytest.mark.filterwarnings("ignore:[0-9.]+% of the applied weight ends unsupported:granet.GranetWarning")
def test_a_transmission_is_freed_without_the_cyclic_gc():
    # the report's makers hold arrays, not the transmission: a dropped transmission (and its
    # arrays, ~100 MB at 10^6 grains) goes at once, not at the next cyclic collection
    gc.disable()
    try:
        T = off_one()
        gn.propagate(T)
        ref = weakref.ref(T)
        X = T.with_w0(np.ones(4))
        del T
        assert ref() is None
        assert X.report.bad_rows["grain"].tolist() == [0]
    finally:
        gc.enable()


def test_pickle_round_trip_keeps_the_tables_read_or_not():
    T = off_one()
    T.report.undersupported  # one made, one not
    U = pickle.loads(pickle.dumps(T))
    assert U.report.undersupported["grain"].tolist() == [3]
    assert U.report.bad_rows["grain"].tolist() == [0]
