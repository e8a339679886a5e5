import numpy as np
import pytest

import granet as gn


def test_defaults(pyramid):
    assert pyramid.n == 3 and pyramid.dim == 2
    assert pyramid.on_floor.tolist() == [True, True, False]
    np.testing.assert_allclose(pyramid.weights, np.pi)  # area of unit disks
    np.testing.assert_allclose(pyramid.down, [0, -1])
    np.testing.assert_allclose(pyramid.height, pyramid.centres[:, 1])


def test_sphere_volume_weights():
    pk = gn.Packing([[0, 0, 2.0]], 2.0)
    np.testing.assert_allclose(pk.weights, 4 / 3 * np.pi * 8)


def test_immutable(pyramid):
    with pytest.raises(ValueError):
        pyramid.centres[0, 0] = 5.0
    with pytest.raises(AttributeError):
        pyramid.foo = 1


def test_periodic_wrap():
    pk = gn.Packing([[-1.0, 1.0], [11.0, 1.0]], 0.5, box=[10.0])
    np.testing.assert_allclose(pk.centres[:, 0], [9.0, 1.0])
    np.testing.assert_allclose(pk.displacement(0, 1), [2.0, 0.0])


def test_floor_height_and_explicit():
    pk = gn.Packing([[0.0, 1.0], [3.0, 1.5]], 1.0, floor=0.0)
    assert pk.on_floor.tolist() == [True, False]
    pk = gn.Packing([[0.0, 1.0], [3.0, 1.5]], 1.0, on_floor=[False, True])
    assert pk.on_floor.tolist() == [False, True]
    pk = gn.Packing([[0.0, 1.0], [3.0, 1.5]], 1.0, floor=None)
    assert not pk.on_floor.any()


def test_tilt_keeps_floor(pyramid):
    t = pyramid.tilted(np.radians(1.0))
    np.testing.assert_allclose(t.down, [np.sin(np.radians(1)), -np.cos(np.radians(1))])
    assert t.on_floor.tolist() == pyramid.on_floor.tolist()


@pytest.mark.parametrize("bad, msg", [
    (dict(centres=[[0, 0, 0, 0]], radii=1.0), "shape"),
    (dict(centres=[[0, np.nan]], radii=1.0), "non-finite"),
    (dict(centres=[[0, 0]], radii=-1.0), "radius of grain 0"),
    (dict(centres=[[0, 0], [1, 1]], radii=1.0, ids=[7, 7]), "repeated"),
    (dict(centres=[[0, 0]], radii=1.0, weights=[-1.0]), "proper weight"),
    (dict(centres=[[0, 0]], radii=1.0, down=[0, 0]), "non-zero"),
])
def test_bad_input(bad, msg):
    with pytest.raises(gn.InputError, match=msg):
        gn.Packing(**bad)


def test_top_surface_hides_buried_grain():
    # a small grain under a big one is not exposed; the big ones are
    pk = gn.Packing([[0.0, 2.0], [0.0, 0.3], [5.0, 1.0]], [1.0, 0.3, 1.0])
    assert gn.top_surface(pk).tolist() == [0, 2]


def test_top_surface_of_flat_row_is_the_row():
    x = np.column_stack([np.arange(10) * 2.0, np.ones(10)])
    pk = gn.Packing(x, 1.0, box=[20.0])
    assert gn.top_surface(pk).tolist() == list(range(10))
    # a second row on top hides the first
    x2 = np.vstack([x, x + [1.0, np.sqrt(3)]])
    pk2 = gn.Packing(x2, 1.0, box=[20.0])
    assert gn.top_surface(pk2).tolist() == list(range(10, 20))


def test_top_surface_3d():
    # two spheres on the floor, one on top of them, and a small one buried under the top one
    x = np.array([[0, 0, 1.0], [2, 0, 1.0], [1, 0.5, 2.5], [1, 0.5, 1.2]])
    pk = gn.Packing(x, [1.0, 1.0, 1.0, 0.3])
    assert gn.top_surface(pk).tolist() == [0, 1, 2]
    # a sphere alone under a wide one is hidden
    pk2 = gn.Packing([[0, 0, 1.0], [0, 0, 4.0]], [1.0, 2.0])
    assert gn.top_surface(pk2).tolist() == [1]


def test_index_of_external_ids():
    pk = gn.Packing([[0.0, 1.0], [2.0, 1.0], [4.0, 1.0]], 1.0, ids=[30, 10, 20])
    assert pk.index([20, 30]).tolist() == [2, 0]
    with pytest.raises(gn.InputError, match="grain id 99"):
        pk.index([99])


def test_ids_of_text_mixed_with_numbers_are_refused_by_name():
    # such ids cannot be sorted (nor checked for repeats, nor ranked to break ties): a clear
    # error naming the entries, not numpy's TypeError from inside the sort
    x = [[0.0, 1.0], [2.0, 1.0], [4.0, 1.0]]
    with pytest.raises(gn.InputError, match=r"ids must be all integers or all text; entry 0 is 7 but entry 2 is 'g3'"):
        gn.Packing(x, 1.0, ids=np.array([7, 8, "g3"], dtype=object))
    with pytest.raises(gn.InputError, match=r"entry 0 is 'a' but entry 1 is 5"):
        gn.Packing(x[:2], 1.0, ids=np.array(["a", 5], dtype=object))
    assert gn.Packing(x, 1.0, ids=np.array(["b", "a", "c"], dtype=object)).ids.tolist() == ["b", "a", "c"]


def test_top_surface_is_continuous_under_tilt():
    pk, _ = gn.generate.deposition(1500, seed=0, radii=(0.9, 1.1))
    base = set(gn.top_surface(pk).tolist())
    assert set(gn.top_surface(pk.tilted(np.radians(1e-6))).tolist()) == base
    # a 1 degree tilt changes the surface only a little
    tilted = set(gn.top_surface(pk.tilted(np.radians(1.0))).tolist())
    assert len(base ^ tilted) <= 0.2 * len(base)


def test_top_surface_under_tilt_by_hand():
    # a tall grain shadows its right neighbour only when gravity tilts to the right
    pk = gn.Packing([[0.0, 5.0], [2.5, 1.0]], 1.0, floor=None)
    assert gn.top_surface(pk).tolist() == [0, 1]
    steep = pk.replace(down=[2.5, -4.0])  # rays slant through both centres: the tall grain covers the low one
    assert gn.top_surface(steep).tolist() == [0]


def test_replace_keeps_the_floor_as_it_was_given():
    x = np.array([[0.0, 1.0], [2.0, 1.5], [4.0, 3.0]])
    moved = x + [0.0, 0.2]
    # a floor height is applied again to the new centres
    by_height = gn.Packing(x, 1.0, floor=0.0)
    assert by_height.replace(centres=moved).on_floor.tolist() == [False, False, False]
    assert by_height.replace(centres=x - [0.0, 0.5]).on_floor.tolist() == [True, True, False]
    # "lowest" was found once: the same height, not the new lowest grain
    lowest = gn.Packing(x, 1.0, floor="lowest")
    assert lowest.replace(centres=moved).on_floor.tolist() == [False, False, False]
    # "auto" (the default) is a policy: it finds the floor again on the new centres
    auto = gn.Packing(x, 1.0)
    assert auto.replace(centres=moved + [[0.0, 0.0], [0.0, -0.6], [0.0, 0.0]]).on_floor.tolist() == [
        False, True, False]
    # explicit flags are kept, whatever the heights
    flags = gn.Packing(x, 1.0, on_floor=[False, True, True])
    assert flags.replace(centres=moved).on_floor.tolist() == [False, True, True]
    assert flags.replace(radii=0.9).on_floor.tolist() == [False, True, True]
    with pytest.raises(gn.InputError, match="explicit on_floor"):
        flags.replace(centres=x[:2], radii=1.0)
    assert flags.replace(centres=x[:2], radii=1.0, on_floor=[True, False]).on_floor.tolist() == [
        True, False]
    # no floor stays no floor
    none = gn.Packing(x, 1.0, floor=None)
    assert not none.replace(centres=moved).on_floor.any()
    assert none.replace(centres=moved, floor="lowest").on_floor.tolist() == [True, False, False]


def test_replace_default_weights_follow_radii_explicit_ones_stay():
    x = np.array([[0.0, 1.0], [2.0, 1.5]])
    pk = gn.Packing(x, 1.0)
    assert np.allclose(pk.replace(radii=0.5).weights, np.pi * 0.25)  # volumes of the new radii
    heavy = gn.Packing(x, 1.0, weights=[3.0, 4.0])
    assert heavy.replace(radii=0.5).weights.tolist() == [3.0, 4.0]
    with pytest.raises(gn.InputError, match="explicit weights"):
        heavy.replace(centres=x[:1], radii=1.0)
    named = gn.Packing(x, 1.0, ids=["a", "b"])
    assert named.replace(centres=x + 0.1).ids.tolist() == ["a", "b"]
    with pytest.raises(gn.InputError, match="explicit ids"):
        named.replace(centres=x[:1], radii=1.0)
    assert pk.replace(centres=x[:1], radii=1.0).ids.tolist() == [0]
