"""from_tables by value: which vector a contact's normal comes from, the pulling-force warning at
its thresholds, wall forces with and without the tangential part, and the messages for
non-finite grain values (mutation testing of io/_tables.py, now io/tables/_normal.py, issue 19, found
these unchecked)."""

import warnings

import numpy as np
import pandas as pd
import pytest

import granet as gn


def _row_of_disks(n):
    return pd.DataFrame({"id": np.arange(1, n + 1), "x": 2.0 * np.arange(n), "y": np.ones(n), "r": 1.0})


def test_normal_comes_from_the_branch_vector_then_the_contact_point():
    g = _row_of_disks(2)
    # stored vectors tilted by 30 degrees from the centre direction (cosine 0.87 > image_cos)
    t = np.array([np.cos(np.pi / 6), np.sin(np.pi / 6)])
    for cols in ({"bx": [2 * t[0]], "by": [2 * t[1]]}, {"cx": [0.5 * t[0]], "cy": [1 + 0.5 * t[1]]}):
        c = pd.DataFrame({"i": [1], "j": [2], "fn": [2.0], **cols})
        pk, K, F = gn.io.from_tables(g, c)
        np.testing.assert_allclose(K.attrs["normal"], [t], rtol=1e-12)
        np.testing.assert_allclose(F, [2.0 * t], rtol=1e-12)
    both = pd.DataFrame({"i": [1], "j": [2], "fn": [1.0], "nx": [1.0], "ny": [0.0],
                         "bx": [2 * t[0]], "by": [2 * t[1]]})
    _, K, _ = gn.io.from_tables(g, both)
    np.testing.assert_allclose(K.attrs["normal"], [[1.0, 0.0]])  # nx, ny first
    assert K.packing is not None and K.packing.n == 2


@pytest.mark.parametrize("n_contacts, n_pulling, warns", [(10, 6, True), (10, 5, False), (9, 6, False)])
def test_pulling_force_warning_needs_ten_contacts_and_a_majority(n_contacts, n_pulling, warns):
    g = _row_of_disks(n_contacts + 1)
    fn = np.where(np.arange(n_contacts) < n_pulling, -1.0, 1.0)
    c = pd.DataFrame({"i": np.arange(1, n_contacts + 1), "j": np.arange(2, n_contacts + 2), "fn": fn})
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        gn.io.from_tables(g, c, floor=None)
    pulls = [w for w in rec if "pull grain j towards i" in str(w.message)]
    assert bool(pulls) == warns
    if warns:
        assert str(pulls[0].message).startswith(f"{n_pulling / n_contacts:.0%} of the contact forces")


@pytest.mark.parametrize("tangential", [True, False])
def test_wall_forces_with_and_without_the_tangential_part(tangential):
    g = pd.DataFrame({"id": [1, 2], "x": [0.0, 2.0], "y": [1.0, 1.0], "r": [1.0, 1.0]})
    # wall rows: normal from the grain to the floor (0, -1); ft along the normal turned +90°
    c = pd.DataFrame({"i": [1, 2, 1], "j": [2, -1, -1], "wall": ["", "floor", "floor"],
                      "fn": [0.5, 3.0, 2.0], "ft": [0.0, 0.4, -0.2],
                      "nx": [1.0, 0.0, 0.0], "ny": [0.0, -1.0, -1.0]})
    pk, K, F = gn.io.from_tables(g, c, tangential=tangential)
    s = 1.0 if tangential else 0.0
    # force by the grain on the wall: fn n + ft (-n_y, n_x) = (ft, -fn); the wall pushes back
    np.testing.assert_allclose(K.wall_forces, [[0.2 * s, 2.0], [-0.4 * s, 3.0]], rtol=1e-12)
    np.testing.assert_allclose(F, [[0.5, 0.0]])
    assert K.packing is pk


@pytest.mark.parametrize("col, what", [("x", "coordinate x"), ("y", "coordinate y"), ("r", "radius")])
def test_non_finite_grain_values_are_named(col, what):
    g = _row_of_disks(3)
    g[col] = g[col].astype(float)
    g.loc[1, col] = np.inf
    with pytest.raises(gn.GranetError, match=rf"{what} is not finite \(inf\)"):
        gn.io.from_tables(g)


def _from_file(df, name, offset):
    df.attrs.update(source=name, line_offset=offset)
    return df


def _grains3(**cols):
    base = {"id": [1, 2, 3], "x": [0.0, 2.0, 4.0], "y": [1.0, 1.0, 1.0], "r": [1.0, 1.0, 1.0]}
    return pd.DataFrame({**base, **cols})


@pytest.mark.parametrize("in_file", [True, False])
def test_table_errors_name_the_file_and_line_or_the_row(in_file):
    from granet.io.tables._normal import check_contacts, check_grains

    def grains(**cols):
        g = _grains3(**cols)
        return _from_file(g, "g.txt", 5) if in_file else g

    def contacts(**cols):
        c = pd.DataFrame(cols)
        return _from_file(c, "c.txt", 3) if in_file else c

    err = gn.FormatError if in_file else gn.InputError
    cases = [
        (check_grains, grains(mass=[0.5, -1.0, 1.0]), "'g.txt' line 6: " if in_file else "row 1: ",
         "mass of grain 2 is negative"),
        (check_grains, grains(x=[0.0, np.inf, 4.0]), "'g.txt' line 6: " if in_file else "row 1: ",
         "coordinate x is not finite (inf)"),
        (check_grains, grains(r=[0.5, 0.0, 1.0]), "'g.txt' line 6: " if in_file else "row 1: ",
         "radius of grain 2 must be > 0, got 0.0"),
        (check_grains, grains(id=[1, 2, 1]), "'g.txt' line 7: " if in_file else "row 2: ",
         "grain id 1 is duplicated (first at " + ("line 5)" if in_file else "row 0)")),
        (check_contacts, contacts(i=[1, 2], j=[2, 2], fn=[1.0, 1.0]), "'c.txt' line 4: " if in_file else "row 1: ",
         "contact joins grain 2 to itself"),
        (check_contacts, contacts(i=[1, 2], j=[2, 3], fn=[1.0, np.inf]), "'c.txt' line 4: " if in_file else "row 1: ",
         "contact value 'fn' is not finite (inf)"),
    ]
    for check, table, where, what in cases:
        with pytest.raises(err) as e:
            check(table)
        assert str(e.value) == where + what
    # a missing value (NaN) in a force column is allowed: the row has no measured force
    ok = check_contacts(contacts(i=[1, 2], j=[2, 3], fn=[1.0, np.nan]))
    assert np.isnan(ok["fn"].iloc[1]) and len(ok) == 2
    with pytest.raises(gn.InputError, match="contacts must be a pandas DataFrame, got list"):
        check_contacts([1])
    with pytest.raises(gn.InputError, match="grains must be a pandas DataFrame, got list"):
        check_grains([1])
    # a zero mass is allowed (a massless tracer), only negative ones are refused
    assert check_grains(grains(mass=[0.0, 1.0, 1.0]))["mass"].tolist() == [0.0, 1.0, 1.0]
