"""from_tables' options on small synthetic tables (the file readers' own tests cover the formats):
gravity, image_cos, box, images, the floor from walls or flags, and to_tables' attributes."""

import math
import warnings

import numpy as np
import pandas as pd
import pytest

import granet as gn
from granet import GranetWarning, InputError
from granet.io import from_tables, to_tables


def _grains(**extra):
    # a disk on two disks, ids in no particular order
    g = pd.DataFrame({"id": [7, 3, 5], "x": [0.0, 2.0, 1.0], "y": [1.0, 1.0, 1.0 + math.sqrt(3)], "r": 1.0})
    return g.assign(**extra)


def _contacts(**extra):
    return pd.DataFrame({"i": [5, 5], "j": [7, 3], "fn": [1.0, 3.0]}).assign(**extra)


def test_gravity_scales_the_masses():
    pk, _, _ = from_tables(_grains(mass=[1.0, 2.0, 4.0]), gravity=9.81)
    assert np.asarray(pk.weights).tolist() == pytest.approx([9.81, 19.62, 39.24])
    pk0, _, _ = from_tables(_grains(mass=[1.0, 2.0, 4.0]), gravity=0.0)
    assert np.asarray(pk0.weights).tolist() == [0.0, 0.0, 0.0]
    with pytest.raises(InputError, match="gravity"):
        from_tables(_grains(mass=[1.0, 2.0, 4.0]), gravity=-1.0)
    with pytest.warns(GranetWarning, match=r"gravity=2 is not used: the grains table has no 'mass' column"):
        pk2, _, _ = from_tables(_grains(), gravity=2.0)
    assert np.asarray(pk2.weights) == pytest.approx([math.pi] * 3)        # areas
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        from_tables(_grains())                                             # gravity 1: silent


def test_image_cos_bounds():
    for ok in (-1.0, 1.0):
        from_tables(_grains(), _contacts(), image_cos=ok)
    for bad in (-1.5, 1.5):
        with pytest.raises(InputError, match="image_cos"):
            from_tables(_grains(), _contacts(), image_cos=bad)


def test_box_and_images_options():
    g = _grains()
    g.attrs["periods"] = [10.0]
    assert from_tables(g)[0].box.tolist() == [10.0]                       # "auto": the reader's periods
    assert from_tables(g, box=None)[0].box is None
    assert from_tables(_grains(), box=[8.0])[0].box.tolist() == [8.0]
    with pytest.raises(InputError, match="box must be 'auto', a sequence of periods or None, got 'yes'"):
        from_tables(g, box="yes")
    with pytest.raises(InputError, match="images must be 'drop', 'keep' or 'error', got 'wrap'"):
        from_tables(g, _contacts(), images="wrap")


def test_no_contacts_gives_an_empty_k_of_the_packing():
    pk, K, forces = from_tables(_grains())
    assert K.pairs.shape == (0, 2) and K.pairs.dtype == np.int64 and K.packing is pk and forces is None


def _walled():
    # grain 7 touches the floor, grain 3 the left wall, grain 5 the lid
    return pd.DataFrame({"i": [5, 5, 7, 3, 5], "j": [7, 3, -1, -1, -1], "fn": [1.0, 3.0, 1.0, 1.0, 1.0],
                         "wall": ["", "", "Floor", "xmin", "ymax"]})


@pytest.mark.filterwarnings("ignore:wall forces are not used")
def test_floor_from_on_floor_flags_and_from_named_walls():
    pk, _, _ = from_tables(_grains(on_floor=[0, 1, 0]), _walled())
    assert pk.on_floor.dtype == bool and pk.on_floor.tolist() == [False, True, False]
    pk, K, _ = from_tables(_grains(), _walled())         # "Floor" (any case) is the floor
    assert pk.on_floor.tolist() == [True, False, False]
    assert K.pairs.tolist() == [[0, 2], [1, 2]]          # wall rows are not pairs
    # image coordinates: the wall down points to is ymax
    pk, _, _ = from_tables(_grains(), _walled().assign(wall=["", "", "side", "xmin", "ymax"]), down=(0, 1))
    assert pk.on_floor.tolist() == [False, False, True]


@pytest.mark.filterwarnings("ignore:wall forces are not used")
def test_floor_named_by_wall():
    pk, _, _ = from_tables(_grains(), _walled(), floor="wall: XMIN , ymax")
    assert pk.on_floor.tolist() == [False, True, True]
    pk, _, _ = from_tables(_grains(), _walled(), floor="wall:floor")
    assert pk.on_floor.tolist() == [True, False, False]
    with pytest.raises(InputError, match=r"floor='wall:xmin,lid': the contacts table has no wall rows "
                                         r"named \['lid'\]; its walls are \['floor', 'xmin', 'ymax'\]$"):
        from_tables(_grains(), _walled(), floor="wall:xmin,lid")
    with pytest.raises(InputError, match=r"no wall rows named \[\]; its walls are \['floor', 'xmin', 'ymax'\]"):
        from_tables(_grains(), _walled(), floor="wall:")
    with pytest.raises(InputError, match=r"no wall rows named \['floor'\]; its walls are \[\]"):
        from_tables(_grains(), _contacts(), floor="wall:floor")
    with pytest.raises(InputError, match=r"no wall rows named \['floor'\]; its walls are \[\]"):
        from_tables(_grains(), None, floor="wall:floor")


def test_unknown_grain_id_names_the_row():
    with pytest.raises(InputError, match=r"row 1.*grain id 9 \(j\), which is not in the grains table"):
        from_tables(_grains(), _contacts(j=[7, 9]))


def test_to_tables_keeps_every_attribute_and_the_periods():
    g = _grains()
    pk, K, _ = from_tables(g, _contacts(ft=[0.5, 0.0], k=[10, 20]), box=[12.0])
    K2 = gn.Contacts(pk.n, K.pairs, attrs={**K.attrs, "pair2d": np.ones((2, 2))}, packing=pk)
    grains, contacts = to_tables(pk, K2)
    assert grains.attrs["periods"] == [12.0]
    assert list(contacts.columns) == ["i", "j", "nx", "ny", "k", "fn", "ft", "fx", "fy"]
    assert contacts[["i", "j"]].to_numpy().tolist() == [[7, 5], [3, 5]]     # K orders each pair
    assert contacts.k.tolist() == [10, 20] and contacts.fn.tolist() == [1.0, 3.0]
    assert contacts.ft.tolist() == [0.5, 0.0]
    assert np.allclose(contacts[["fx", "fy"]].to_numpy(), np.asarray(K.attrs["force"]))
