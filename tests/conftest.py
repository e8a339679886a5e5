"""Shared fixtures."""

import numpy as np
import pytest

import granet as gn


@pytest.fixture
def pyramid():
    """Three unit disks: two on the floor, one resting on both."""
    return gn.Packing([[0.0, 1.0], [2.0, 1.0], [1.0, 1.0 + np.sqrt(3)]], 1.0)
