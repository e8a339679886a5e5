"""The PeGS tangential force ``ft``: merged from both sides, then into the force vectors.

Expected vectors are built here from the centres: n is the unit vector from
grain i to grain j, t = (-n_y, n_x), force = fn n + ft t (force by i on j).
"""

import numpy as np
import pytest

import granet as gn
from granet.io import from_tables, read_contacts, read_grains

# three grains: 1 and 2 on the floor, 3 on top of both
POS = "7,1,0.0,1.0,1.0,-2\n7,2,2.0,1.0,1.0,-2\n7,3,1.0,2.7320508,1.0,0\n"
# frame, id1, id2, ft, fn: each contact from both sides, with different ft
ADJ = ("7,3,1,0.2,1.0\n7,1,3,0.4,3.0\n7,3,2,-0.3,2.0\n7,2,3,0.1,4.0\n"
       "7,1,-1,0.0,4.0\n7,2,-1,0.0,5.0\n")


@pytest.fixture
def tables(tmp_path):
    (tmp_path / "particle_positions.txt").write_text(POS)
    (tmp_path / "Adjacency_list.txt").write_text(ADJ)
    g = read_grains(tmp_path / "particle_positions.txt")
    return g, tmp_path / "Adjacency_list.txt"


def expected_forces(g, pairs_ids, fn, ft):
    xy = g.set_index("id")[["x", "y"]]
    out = []
    for (i, j), a, b in zip(pairs_ids, fn, ft):
        d = xy.loc[j].to_numpy() - xy.loc[i].to_numpy()
        n = d / np.linalg.norm(d)
        out.append(a * n + b * np.array([-n[1], n[0]]))
    return np.array(out)


def test_merged_ft_is_the_mean_of_both_sides(tables):
    g, adj = tables
    c = read_contacts(adj, grains=g)
    gg = c[c["wall"] == ""]
    assert gg[["i", "j"]].values.tolist() == [[1, 3], [2, 3]]
    np.testing.assert_allclose(gg["ft_ij"], [0.4, 0.1])     # rows 1->3 and 2->3
    np.testing.assert_allclose(gg["ft_ji"], [0.2, -0.3])    # rows 3->1 and 3->2
    np.testing.assert_allclose(gg["ft"], [0.3, -0.1])
    np.testing.assert_allclose(gg["fn"], [2.0, 3.0])
    first = read_contacts(adj, grains=g, merge="first")
    np.testing.assert_allclose(first.loc[first["wall"] == "", "ft"], [0.2, -0.3])  # 3->1, 3->2 first


@pytest.mark.parametrize("merge, fn, ft", [("mean", [2.0, 3.0], [0.3, -0.1]),
                                           ("first", [1.0, 2.0], [0.2, -0.3])])
def test_ft_reaches_the_force_vectors(tables, merge, fn, ft):
    g, adj = tables
    c = read_contacts(adj, grains=g, merge=merge)
    pk, K, forces = from_tables(g, c)
    pair_ids = np.asarray(pk.ids)[K.pairs]
    assert pair_ids.tolist() == [[1, 3], [2, 3]]
    np.testing.assert_allclose(K.attrs["ft"], ft)
    np.testing.assert_allclose(forces, expected_forces(g, pair_ids, fn, ft), rtol=1e-12, atol=1e-15)
    # without the tangential part the force is fn along the normal only
    _, _, normal_only = from_tables(g, c, tangential=False)
    np.testing.assert_allclose(normal_only, expected_forces(g, pair_ids, fn, [0.0, 0.0]), rtol=1e-12)
    assert np.abs(forces - normal_only).max() > 0.05


def test_ft_changes_the_measured_transmission(tables):
    # grain 3 rests on 1 and 2: the measured rule shares its weight by the vertical
    # component of the (normal + tangential) force each support receives
    g, adj = tables
    c = read_contacts(adj, grains=g)
    pk, K, forces = from_tables(g, c)
    T = gn.transmission(pk, K, rule="measured", forces=forces)
    f = expected_forces(g, [[1, 3], [2, 3]], [2.0, 3.0], [0.3, -0.1])
    # force by 3 on support k is -f[k]; its component along down = (0, -1) is f[k, 1]
    q3 = T.matrix.toarray()[2, :2]
    np.testing.assert_allclose(q3, f[:, 1] / f[:, 1].sum(), rtol=1e-12)
