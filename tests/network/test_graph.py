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


def test_neighbours_from_csr_keeps_the_matrix_and_equals_the_pairs_graph():
    import scipy.sparse as sp

    g = np.random.default_rng(0)
    for n, m, perm in ((1, 0, False), (30, 60, False), (500, 2000, True)):
        pairs = g.integers(0, n, (m, 2))
        pairs = pairs[pairs[:, 0] != pairs[:, 1]]
        ref = gn.Neighbours(n, pairs)
        for idx in (np.int32, np.int64):
            mat = ref.matrix.copy()
            mat.indices, mat.indptr = mat.indices.astype(idx), mat.indptr.astype(idx)
            C = gn.Neighbours.from_csr(mat)
            assert C.matrix is mat and C.n_grains == n and C.n_pairs == ref.n_pairs
            np.testing.assert_array_equal(C.degree, ref.degree)
            np.testing.assert_array_equal(C.pairs, ref.pairs)  # made from the matrix when asked
            assert C.pairs.dtype == np.int64 and C.contains(ref) and ref.contains(C)
    # an independent dense construction of the same graph
    n = 6
    dense = np.zeros((n, n), np.int8)
    for i, j in [(0, 1), (1, 2), (2, 5), (4, 5)]:
        dense[i, j] = dense[j, i] = 1
    C = gn.Neighbours.from_csr(sp.csr_matrix(dense))
    assert C.pairs.tolist() == [[0, 1], [1, 2], [2, 5], [4, 5]]


@pytest.mark.parametrize("case", ["asymmetric", "diagonal", "unsorted", "repeat", "not csr", "not square"])
def test_neighbours_from_csr_refuses_what_is_not_a_graph(case):
    import scipy.sparse as sp

    ones = lambda k: np.ones(k, np.int8)  # noqa: E731
    mats = {
        "asymmetric": sp.csr_matrix((ones(1), [1], [0, 1, 1]), shape=(2, 2)),
        "diagonal": sp.csr_matrix((ones(1), [0], [0, 1, 1]), shape=(2, 2)),
        "unsorted": sp.csr_matrix((ones(4), [2, 1, 0, 0], [0, 2, 3, 4]), shape=(3, 3)),
        "repeat": sp.csr_matrix((ones(4), [1, 1, 0, 0], [0, 2, 4, 4]), shape=(3, 3)),
        "not csr": sp.coo_matrix(np.array([[0, 1], [1, 0]])),
        "not square": sp.csr_matrix(np.zeros((2, 3))),
    }
    with pytest.raises(gn.InputError):
        gn.Neighbours.from_csr(mats[case])
