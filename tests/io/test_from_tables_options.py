"""from_tables' options on small synthetic tables (the file readers' own tests cover the formats):
gravity, image_cos, box, images, the floor from walls or flags, and to_tables' attributes."""

import math
import warnings

import numpy as np
import pandas as pd
import pytest

from builders import blames_the_caller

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
    with pytest.warns(GranetWarning, match=r"gravity=2 is not used: the grains table has no 'mass' column") as w:
        pk2, _, _ = from_tables(_grains(), gravity=2.0)
    assert blames_the_caller(w[0])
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
    # image coordinates: the wall down points to is ymax (here on grain 7, not the one of largest y)
    pk, _, _ = from_tables(_grains(), _walled().assign(wall=["", "", "ymax", "xmin", "side"]), down=(0, 1))
    assert pk.on_floor.tolist() == [True, False, False] and pk.down.tolist() == [0.0, 1.0]


def test_floor_option_reaches_the_packing():
    # no flags and no walls: the packing's own floor rules
    assert from_tables(_grains())[0].on_floor.tolist() == [True, True, False]          # "auto"
    pk = from_tables(_grains(), floor="lowest")[0]
    assert pk.floor_policy.startswith("lowest") and pk.on_floor.tolist() == [True, True, False]
    assert from_tables(_grains(), floor=None)[0].on_floor.tolist() == [False, False, False]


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
    # in the order of the table read (K lists its attributes in that order), derived ones after
    assert list(contacts.columns) == ["i", "j", "fn", "ft", "k", "nx", "ny", "fx", "fy"]
    assert contacts[["i", "j"]].to_numpy().tolist() == [[7, 5], [3, 5]]     # K orders each pair
    assert contacts.k.tolist() == [10, 20] and contacts.fn.tolist() == [1.0, 3.0]
    assert contacts.ft.tolist() == [0.5, 0.0]
    assert np.allclose(contacts[["fx", "fy"]].to_numpy(), np.asarray(K.attrs["force"]))


def _from_file(df, name="c.txt", offset=3):
    df = df.copy()
    df.attrs.update(source=name, line_offset=offset)
    return df


def test_contact_errors_name_the_file_and_line():
    from granet import FormatError

    g = _grains()
    with pytest.raises(FormatError, match=r"^'c.txt' line 4: contact refers to grain id 9 \(j\)"):
        from_tables(g, _from_file(_contacts(j=[7, 9])))
    with pytest.raises(FormatError, match=r"^'c.txt' line 4: contact between grains 7 and 5 is listed twice "
                                          r"\(first at line 3\)"):
        from_tables(g, _from_file(pd.DataFrame({"i": [5, 7], "j": [7, 5]})))
    with pytest.raises(InputError, match=r"^row 1: contact between grains 7 and 5 is listed twice \(first at row 0\)"):
        from_tables(g, pd.DataFrame({"i": [5, 7], "j": [7, 5]}))
    same = g.assign(x=[0.0, 0.0, 1.0], y=[1.0, 1.0, 3.0])
    with pytest.raises(FormatError, match=r"^'c.txt' line 3: grains 7 and 3 have the same centre"):
        from_tables(same, _from_file(pd.DataFrame({"i": [7], "j": [3]})))
    with pytest.raises(FormatError, match=r"^'c.txt' line 4: contact normal \(or branch vector\) is zero"):
        from_tables(g, _from_file(_contacts(nx=[-0.5, 0.0], ny=[-0.8, 0.0])))
    with pytest.raises(FormatError, match=r"^'c.txt' line 3: contact force is missing or not finite"):
        from_tables(g, _from_file(_contacts(fn=[np.nan, 1.0])))
    # a table not read from a file: the row label
    with pytest.raises(InputError, match=r"^row 0: contact force is missing or not finite"):
        from_tables(g, _contacts(fn=[np.nan, 1.0]))
    with pytest.raises(InputError, match=r"^row 1: contact normal \(or branch vector\) is zero"):
        from_tables(g, _contacts(nx=[-0.5, 0.0], ny=[-0.8, 0.0]))
    with pytest.raises(InputError, match=r"^row 0: grains 7 and 3 have the same centre"):
        from_tables(same, pd.DataFrame({"i": [7], "j": [3]}))
    with pytest.raises(FormatError, match=r"^'c.txt': contacts table has \['fx'\] but not all of \['fx', 'fy'\] "
                                          r"\(a 2D vector\)"):
        from_tables(g, _from_file(_contacts(fx=1.0)))


def test_force_vectors_from_normal_tangential_and_stored_vectors():
    g = _grains()
    s3 = math.sqrt(3)
    # grain 5 (top) on 7 (left) and 3 (right): unit normals from i = 5 to j, t = (-ny, nx)
    n7, n3 = np.array([-0.5, -s3 / 2]), np.array([0.5, -s3 / 2])
    _, K, f = from_tables(g, _contacts(ft=[0.5, -1.0], k=[1, 2]))
    t7, t3 = np.array([-n7[1], n7[0]]), np.array([-n3[1], n3[0]])
    # K stores (7, 5) and (3, 5): the vectors from pairs[:, 0] to pairs[:, 1] flip
    assert K.pairs.tolist() == [[0, 2], [1, 2]]
    assert f == pytest.approx(-np.array([1.0 * n7 + 0.5 * t7, 3.0 * n3 - 1.0 * t3]))
    assert f.dtype == np.float64 and K.attrs["k"].tolist() == [1, 2]
    _, _, fn_only = from_tables(g, _contacts(ft=[0.5, -1.0]), tangential=False)
    assert fn_only == pytest.approx(-np.array([1.0 * n7, 3.0 * n3]))
    # integer force columns come back as floats
    _, _, fi = from_tables(g, _contacts(fx=[1, 2], fy=[3, 4]))
    assert fi.dtype == np.float64 and fi.tolist() == [[-1.0, -3.0], [-2.0, -4.0]]
    # a branch vector or a contact point gives the normal when nx, ny are absent
    _, Kb, _ = from_tables(g, _contacts(bx=[-1.0, 1.0], by=[-s3, -s3]))
    _, Kc, _ = from_tables(g, _contacts(cx=[0.5, 1.5], cy=[1.0 + s3 / 2] * 2))
    for KK in (Kb, Kc):
        assert np.asarray(KK.attrs["normal"]) == pytest.approx(-np.array([n7, n3]))


def test_image_contacts_dropped_kept_or_refused():
    g = _grains()
    far = pd.DataFrame({"i": [5, 5, 7], "j": [7, 3, 3], "fn": 1.0}).assign(
        nx=[-0.5, 0.5, -1.0], ny=[-math.sqrt(3) / 2, -math.sqrt(3) / 2, 0.0])   # 7-3 normal points away
    with pytest.warns(GranetWarning, match=r"dropped 1 listed contact\(s\) between grains that do not touch "
                                           r"\(e.g. grains 7-3: its stored normal points away") as w:
        _, K, _ = from_tables(g, far)
    assert blames_the_caller(w[0]) and K.pairs.tolist() == [[0, 2], [1, 2]]
    _, Kk, _ = from_tables(g, far, images="keep")
    assert Kk.pairs.tolist() == [[0, 1], [0, 2], [1, 2]]
    with pytest.raises(InputError, match=r"^row 2: 1 listed contact\(s\)"):
        from_tables(g, far, images="error")
    # image_cos = -1 accepts any direction
    assert len(from_tables(g, far, image_cos=-1.0)[1]) == 3
    # without normals: a pair farther apart than 1.5 (r_i + r_j)
    g2 = g.assign(x=[0.0, 10.0, 1.0])
    with pytest.warns(GranetWarning, match=r"grains 7-3: centre distance 10 > 1.5 \(r_i \+ r_j\) = 3"):
        from_tables(g2, pd.DataFrame({"i": [5, 7], "j": [7, 3]}))
    # a periodic box: the pair joins images the packing does not wrap
    with pytest.warns(GranetWarning, match=r"dropped 1 contacts that join periodic images across an unwrapped "
                                           r"boundary \(e.g. grains 7-3\)") as w:
        _, Kp, _ = from_tables(g, far, box=[100.0])
    assert blames_the_caller(w[0]) and len(Kp) == 2
    with pytest.raises(InputError, match=r"^row 2: 1 contacts join periodic images the packing does not wrap"):
        from_tables(g, far, box=[100.0], images="error")
    assert len(from_tables(g, far, box=[100.0], images="keep")[1]) == 3


def test_pulling_forces_warn_from_ten_contacts():
    # a row of 12 touching disks; the forces pull j towards i on most contacts
    n = 12
    g = pd.DataFrame({"id": np.arange(n), "x": 2.0 * np.arange(n), "y": 1.0, "r": 1.0})
    c = pd.DataFrame({"i": np.arange(n - 1), "j": np.arange(1, n), "fx": -1.0, "fy": 0.0})
    with pytest.warns(GranetWarning, match="100% of the contact forces pull grain j towards i") as w:
        from_tables(g, c)
    assert blames_the_caller(w[0])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        from_tables(g, c.assign(fx=1.0))                   # pushing: silent
        from_tables(g.iloc[:10], c.iloc[:9])               # 9 contacts: too few to judge


def test_three_dimensional_tables_find_the_zmin_wall():
    g = pd.DataFrame({"id": [1, 2], "x": 0.0, "y": 0.0, "z": [1.0, 3.0], "r": 1.0})
    c = pd.DataFrame({"i": [2, 1], "j": [1, -1], "fn": [1.0, 2.0], "wall": ["", "zmin"]})
    pk, K, f = from_tables(g, c)
    assert pk.dim == 3 and pk.on_floor.tolist() == [True, False]
    assert f.tolist() == [[0.0, 0.0, 1.0]]              # 2 on 1: pairs (0, 1), force from 0 on 1: up
    assert K.wall_forces.tolist() == [[0.0, 0.0, 2.0], [0.0, 0.0, 0.0]]
