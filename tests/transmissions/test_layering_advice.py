"""The degenerate-layering warning suggests what applies to the data (issue: on DEM data it
suggested orientation='supports', which needs the supports a granet deposition records)."""

import numpy as np
import pytest

import granet as gn


def test_the_warning_suggests_the_measured_forces_and_scopes_supports_to_depositions():
    # DEM-like contacts: no recorded "sender", so orientation="supports" cannot be used on them
    n = 120
    x = np.column_stack([np.zeros(n), 1.0 + 2.0 * np.arange(n)])    # a column of disks
    pk = gn.Packing(x, 1.0)
    K = gn.Contacts(n, np.column_stack([np.arange(n - 1), np.arange(1, n)]), packing=pk)
    with pytest.raises(gn.InputError, match="sender"):
        gn.transmission(pk, K, orientation="supports")
    T = gn.transmission(pk, K)
    with pytest.warns(gn.GranetWarning, match="degenerate layering") as rec:
        gn.layers(gn.Neighbours(n, K.pairs), T, load_set=[n - 1])
    msg = str(rec[0].message)
    assert "rule='measured'" in msg                                  # applies to DEM forces
    assert "orientation='supports' on gn.generate depositions only" in msg
