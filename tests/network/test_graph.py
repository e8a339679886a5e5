"""Grain graphs (K and C) by hand: canonical pairs and their attributes, matrix, degree, containment."""

import numpy as np
import pytest

import granet as gn
from granet import InputError
from granet.network._graph import missing_pairs


def test_pairs_are_sorted_unique_and_attributes_follow():
    # (3, 1) is reversed, (1, 3) repeats it, (0, 2) is out of order
    K = gn.Contacts(4, [[3, 1], [0, 2], [1, 3], [2, 3]],
                    attrs={"force": [[1.0, 2.0], [3.0, 4.0], [5.0, 6.0], [7.0, 8.0]], "fn": [1.0, 2.0, 3.0, 4.0]})
    assert K.pairs.tolist() == [[0, 2], [1, 3], [2, 3]]
    assert K.n_pairs == len(K) == 3 and K.n_grains == 4
    # the first listing of each pair is kept; a vector of a reversed pair flips sign, a scalar not
    assert K.attrs["force"].tolist() == [[3.0, 4.0], [-1.0, -2.0], [7.0, 8.0]]
    assert K.attrs["fn"].tolist() == [2.0, 1.0, 4.0]
    # a Neighbours graph orients nothing
    C = gn.Neighbours(4, [[3, 1]], attrs={"force": [[1.0, 2.0]]})
    assert C.attrs["force"].tolist() == [[1.0, 2.0]]
    assert repr(K) == "<Contacts N=4 pairs=3>"


def test_canonical_input_is_kept_as_is():
    K = gn.Contacts(5, [[0, 1], [0, 4], [2, 3]], attrs={"g": [1, 2, 3]})
    assert K.pairs.tolist() == [[0, 1], [0, 4], [2, 3]] and K.attrs["g"].tolist() == [1, 2, 3]


def test_matrix_and_degree():
    C = gn.Neighbours(4, [[0, 1], [1, 2], [1, 3]])
    assert C.matrix.toarray().tolist() == [[0, 1, 0, 0], [1, 0, 1, 1], [0, 1, 0, 0], [0, 1, 0, 0]]
    assert C.degree.tolist() == [1, 3, 1, 1]
    assert gn.Neighbours(3, np.zeros((0, 2), int)).degree.tolist() == [0, 0, 0]


def test_bad_pairs():
    with pytest.raises(InputError, match=r"Contacts pairs row 1 joins grain 2 to itself"):
        gn.Contacts(3, [[0, 1], [2, 2]])
    with pytest.raises(InputError, match=r"must have shape \(M, 2\), got \(2, 3\)"):
        gn.Contacts(3, [[0, 1, 2], [0, 1, 2]])
    with pytest.raises(InputError, match="n_grains must be >= 0, got -1"):
        gn.Contacts(-1, [])
    with pytest.raises(InputError, match=r"attribute 'fn' has shape \(1,\) for 2 pairs"):
        gn.Contacts(3, [[0, 1], [1, 2]], attrs={"fn": [1.0]})


def test_contains_union_and_missing_pairs():
    big = gn.Neighbours(5, [[0, 1], [1, 2], [2, 3], [3, 4]])
    small = gn.Contacts(5, [[2, 1], [3, 4]])
    assert big.contains(small) and not small.contains(big)
    other = gn.Contacts(5, [[0, 4], [1, 2]])
    assert missing_pairs(big, other).tolist() == [[0, 4]]
    assert missing_pairs(gn.Neighbours(5, []), other).tolist() == [[0, 4], [1, 2]]
    u = big.union(other)
    assert type(u) is gn.Neighbours and u.pairs.tolist() == [[0, 1], [0, 4], [1, 2], [2, 3], [3, 4]]
    with pytest.raises(InputError, match="cannot join graphs on 5 and 3 grains"):
        big.union(gn.Contacts(3, []))
