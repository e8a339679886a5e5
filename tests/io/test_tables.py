"""The normal form and its conversion to core types (from_tables / to_tables)."""

import math
import warnings

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings, strategies as st

import granet as gn
from granet.io import from_tables, to_tables

SQ3 = math.sqrt(3.0)


def triangle(fn=(1.0, 3.0)):
    grains = pd.DataFrame({"id": [10, 20, 30], "x": [0.0, 2.0, 1.0], "y": [1.0, 1.0, 1.0 + SQ3], "r": 1.0})
    contacts = pd.DataFrame({"i": [30, 30], "j": [10, 20], "fn": list(fn)})
    return grains, contacts


def test_measured_fractions_follow_vertical_force_components():
    grains, contacts = triangle((1.0, 3.0))
    pk, K, forces = from_tables(grains, contacts)
    assert pk.ids.tolist() == [10, 20, 30]
    assert K.pairs.tolist() == [[0, 2], [1, 2]]
    # force exerted by pairs[:,0] (a floor disk) on pairs[:,1] (the top disk): upward, |f| = fn
    np.testing.assert_allclose(forces[0], [0.5, SQ3 / 2], atol=1e-15)
    np.testing.assert_allclose(forces[1], [-1.5, 3 * SQ3 / 2], atol=1e-15)
    T = gn.transmission(pk, K, rule="measured", forces=forces)
    np.testing.assert_allclose(T.matrix.toarray()[2], [0.25, 0.75, 0.0])
    res = gn.propagate(T)
    w = pk.weights
    np.testing.assert_allclose(res.floor, [w[0] + 0.25 * w[2], w[1] + 0.75 * w[2], 0.0])


def test_force_vectors_and_tangential_convention():
    # ft along t = (-ny, nx) with n from i to j; contact listed with i above j
    grains, _ = triangle()
    contacts = pd.DataFrame({"i": [30], "j": [10], "fn": [2.0], "ft": [0.5]})
    pk, K, forces = from_tables(grains, contacts)
    n = np.array([-0.5, -SQ3 / 2])          # from grain 30 down to grain 10
    t = np.array([-n[1], n[0]])
    f_30_on_10 = 2.0 * n + 0.5 * t
    np.testing.assert_allclose(forces[0], -f_30_on_10)  # stored as force by 10 (pairs[:,0]) on 30
    pk, K, f2 = from_tables(grains, contacts, tangential=False)
    np.testing.assert_allclose(f2[0], -2.0 * n)
    # explicit vector columns win over fn/ft
    c = contacts.assign(fx=[1.0], fy=[-2.0])
    _, _, f3 = from_tables(grains, c)
    np.testing.assert_allclose(f3[0], [-1.0, 2.0])


def test_no_forces_gives_none_and_no_contacts_gives_empty_K():
    grains, contacts = triangle()
    pk, K, forces = from_tables(grains, contacts[["i", "j"]])
    assert forces is None and K.n_pairs == 2
    pk, K, forces = from_tables(grains)
    assert K.n_pairs == 0 and forces is None


def test_mass_gives_proper_weight_and_on_floor_column():
    grains, contacts = triangle()
    g = grains.assign(mass=[1.0, 2.0, 4.0], on_floor=[True, False, False])
    pk, K, forces = from_tables(g, contacts, gravity=9.81)
    np.testing.assert_allclose(pk.weights, [9.81, 19.62, 39.24])
    assert pk.on_floor.tolist() == [True, False, False]


def test_wall_contacts_mark_the_floor_and_are_not_pairs():
    grains, contacts = triangle()
    walls = pd.DataFrame({"i": [10, 20, 30], "j": [-1, -1, -1], "fn": [1.0, 1.0, 0.1],
                          "wall": ["floor", "floor", "left"]})
    c = pd.concat([contacts.assign(wall=""), walls], ignore_index=True)
    grains = grains.assign(y=grains["y"] + 5.0)  # not the lowest: the floor comes from the walls
    with pytest.warns(gn.GranetWarning, match="wall forces are not used: wall 'floor' has no normal"):
        pk, K, forces = from_tables(grains, c, floor="auto")
    assert pk.on_floor.tolist() == [True, True, False]
    assert K.n_pairs == 2


def test_periodic_box_and_images():
    # two disks touching across x = 0 of a periodic box of length 10
    grains = pd.DataFrame({"id": [1, 2], "x": [0.5, 9.5], "y": [1.0, 1.0], "r": 0.5})
    contacts = pd.DataFrame({"i": [1], "j": [2], "nx": [-1.0], "ny": [0.0], "fn": [1.0]})
    pk, K, f = from_tables(grains, contacts, box=[10.0])
    assert K.n_pairs == 1
    np.testing.assert_allclose(f[0], [-1.0, 0.0])
    with pytest.warns(gn.GranetWarning, match=r"dropped 1 listed contact\(s\) between grains that "
                      "do not touch .*no periodic box"):
        pk, K, f = from_tables(grains, contacts, box=None)
    assert K.n_pairs == 0
    pk, K, f = from_tables(grains, contacts, box=None, images="keep")
    np.testing.assert_allclose(f[0], [-1.0, 0.0])  # direction from the stored normal
    with pytest.raises(gn.InputError, match="periodic images"):
        from_tables(grains, contacts, box=None, images="error")


def test_a_far_pair_in_an_open_box_is_named_as_not_touching():
    """Issue 16: no periodic box, a mistyped contact: the warning names the pair and the distance."""
    grains = pd.DataFrame({"id": [1, 2, 3], "x": [0.0, 2.0, 10.0], "y": [1.0, 1.0, 1.0], "r": 1.0})
    contacts = pd.DataFrame({"i": [1, 1], "j": [2, 3]})
    with pytest.warns(gn.GranetWarning) as rec:
        pk, K, f = from_tables(grains, contacts)
    (w,) = [str(r.message) for r in rec]
    assert "grains 1-3: centre distance 10 > 1.5 (r_i + r_j) = 3" in w and "unwrapped" not in w
    assert K.pairs.tolist() == [[0, 1]]


@pytest.mark.parametrize("change, message", [
    (lambda g, c: (g, c.assign(j=[10, 99])), "grain id 99"),
    (lambda g, c: (g, pd.concat([c, c.iloc[[0]][["j", "i", "fn"]].set_axis(["i", "j", "fn"], axis=1)])),
     "listed twice"),
    (lambda g, c: (g.assign(id=[1, 1, 2]), c), "duplicated"),
    (lambda g, c: (g.assign(x=[0.0, np.nan, 1.0]), c), "NaN"),
    (lambda g, c: (g.assign(r=[1.0, 0.0, 1.0]), c), "radius"),
    (lambda g, c: (g, c.assign(j=[30, 20])), "itself"),
    (lambda g, c: (g.drop(columns="r"), c), "lacks column"),
    (lambda g, c: (g, c.assign(fn=["1", "x"])), "not a number"),
])
def test_bad_tables_raise_input_errors_naming_the_problem(change, message):
    g, c = change(*triangle())
    with pytest.raises(gn.GranetError, match=message):
        from_tables(g, c)


def test_inverted_force_convention_is_reported():
    rng = np.random.default_rng(0)
    pk = gn.Packing(np.column_stack([np.arange(20) * 2.0, np.ones(20)]), 1.0)
    grains, _ = to_tables(pk)
    contacts = pd.DataFrame({"i": np.arange(19), "j": np.arange(1, 20), "fx": -rng.random(19), "fy": 0.0})
    with pytest.warns(gn.GranetWarning, match="BY i ON j"):
        from_tables(grains, contacts)


@pytest.mark.filterwarnings(r"ignore:\d+ pairs of grains overlap:granet.GranetWarning")  # random disks
@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**31 - 1), st.sampled_from([2, 3]))
def test_to_tables_from_tables_round_trip(seed, dim):
    rng = np.random.default_rng(seed)
    n = 30
    x = rng.random((n, dim)) * 6.0
    pk = gn.Packing(x, rng.uniform(0.4, 0.8, n), ids=rng.permutation(1000)[:n] + 5)
    K = gn.contacts(pk, atol=0.3)
    fn = rng.random(K.n_pairs)
    force = fn[:, None] * K.attrs["normal"] + 0.1 * rng.normal(size=(K.n_pairs, dim)) * fn[:, None]
    K = gn.Contacts(pk.n, K.pairs, attrs={"force": force, "fn": fn,
                                          "normal": K.attrs["normal"]}, packing=pk)
    grains, contacts = to_tables(pk, K)
    pk2, K2, f2 = from_tables(grains, contacts, floor=None)
    np.testing.assert_array_equal(pk2.ids, pk.ids)
    np.testing.assert_array_equal(pk2.centres, pk.centres)
    np.testing.assert_array_equal(pk2.weights, pk.weights)
    np.testing.assert_array_equal(K2.pairs, K.pairs)
    np.testing.assert_array_equal(f2, force)
    # the same contacts listed in the other direction give the same K and forces
    flipped = contacts.rename(columns={"i": "j", "j": "i"})
    for a in "xyz"[:dim]:
        flipped["f" + a] = -flipped["f" + a]
        flipped["n" + a] = -flipped["n" + a]
    pk3, K3, f3 = from_tables(grains, flipped, floor=None)
    np.testing.assert_array_equal(K3.pairs, K.pairs)
    np.testing.assert_allclose(f3, force)
