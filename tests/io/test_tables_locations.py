"""The normal-form checks name what is wrong and where: the file, its line, the grain, the column.

A table read from a file carries ``attrs["source"]`` and ``attrs["line_offset"]`` (the file
line of row 0), so a check's message names ``'file' line N`` and raises FormatError; a table
built in memory names the row and raises InputError. Each test below tells a right message (or
verdict) from the slips a check can make: the wrong line, the wrong column, a missing "at line".
"""

import warnings

import numpy as np
import pandas as pd
import pytest

import granet as gn
from granet.io.tables._normal import check_contacts, check_grains, from_tables


def from_file(df, name, first_line):
    """``df`` as a reader returns it: row 0 is line ``first_line`` of ``name``."""
    df.attrs = {"source": name, "line_offset": first_line}
    return df


def grains(n=3, **extra):
    g = pd.DataFrame({"id": np.arange(n) + 10, "x": 2.0 * np.arange(n), "y": np.ones(n), "r": np.ones(n)})
    for k, v in extra.items():
        g[k] = v
    return g


def test_a_bad_floor_flag_names_the_grain_and_its_file_line():
    g = from_file(grains(on_floor=["yes", "no", "maybe"]), "pile.csv", 5)
    with pytest.raises(gn.FormatError) as e:
        check_grains(g)
    assert str(e.value) == ("'pile.csv': on_floor of grain 12 at line 7 must be true/false "
                            "(or 1/0, yes/no), got 'maybe'")


def test_a_bad_floor_flag_in_memory_names_the_grain_without_a_line():
    with pytest.raises(gn.InputError) as e:
        check_grains(grains(on_floor=[1, 2, 0]))
    assert not isinstance(e.value, gn.FormatError)
    assert str(e.value) == "on_floor of grain 11 must be true/false (or 1/0, yes/no), got 2"


def test_a_grain_of_zero_mass_is_accepted_a_negative_one_is_not():
    out = check_grains(grains(mass=[0.0, 1.0, 2.0]))
    assert out["mass"].tolist() == [0.0, 1.0, 2.0]
    with pytest.raises(gn.FormatError, match=r"^'pile\.csv' line 4: mass of grain 11 is negative$"):
        check_grains(from_file(grains(mass=[0.0, -1.0, 2.0]), "pile.csv", 3))


def test_a_contacts_file_without_j_is_a_format_error_naming_the_file():
    c = from_file(pd.DataFrame({"i": [1, 2], "fn": [1.0, 2.0]}), "contacts.txt", 2)
    with pytest.raises(gn.FormatError, match=r"^'contacts\.txt': contacts table lacks column\(s\) \['j'\]"):
        check_contacts(c)


@pytest.mark.parametrize("col, what", [("i", "grain id i"), ("j", "grain id j"), ("fx", "fx")])
def test_a_non_number_in_a_contact_column_names_that_column(col, what):
    c = pd.DataFrame({"i": ["1", "2"], "j": ["2", "3"], "fx": ["0.5", "1.5"], "fy": ["0", "0"]})
    c.loc[1, col] = "oops"
    with pytest.raises(gn.FormatError) as e:
        check_contacts(from_file(c, "c.csv", 9))
    assert str(e.value) == f"'c.csv' line 10: {what} ('{col}') is not a number: 'oops'"


def test_an_empty_vector_field_is_missing_on_a_grain_row_but_allowed_on_a_wall_row():
    # nx ny: a wall row may leave its normal to the wall's name; a grain row may not
    c = pd.DataFrame({"i": [1, 2], "j": [2, -1], "wall": ["", "ymin"], "nx": [1.0, np.nan],
                      "ny": [0.0, np.nan]})
    out = check_contacts(c)
    assert np.isnan(out["nx"].iloc[1])
    c.loc[0, "nx"] = np.nan
    with pytest.raises(gn.InputError, match=r"^row 0: contact value 'nx' is not finite \(nan\)$"):
        check_contacts(c)


def test_the_checked_tables_keep_their_rows_labels():
    g = grains()
    g.index = [7, 3, 5]  # rows as the user selected them
    out = check_grains(g)
    assert out.index.tolist() == [7, 3, 5]
    assert out["id"].tolist() == [10, 11, 12] and out["x"].tolist() == [0.0, 2.0, 4.0]
    c = pd.DataFrame({"i": [10, 11], "j": [11, 12], "fn": [1.0, 2.0]}, index=[4, 1])
    out = check_contacts(c)
    assert out.index.tolist() == [4, 1] and out["fn"].tolist() == [1.0, 2.0]
    assert out["i"].tolist() == [10, 11] and out["j"].tolist() == [11, 12]


def two_grains(distance):
    g = pd.DataFrame({"id": [1, 2], "x": [0.0, distance], "y": [1.0, 1.0], "r": [1.0, 1.0]})
    return g, pd.DataFrame({"i": [1], "j": [2]})


def test_a_pair_exactly_one_and_a_half_contact_lengths_apart_is_still_a_contact():
    # without normals a pair is an image (or a typo) only beyond 1.5 (r_i + r_j): at 3.0 it is kept
    g, c = two_grains(3.0)
    _, K, _ = from_tables(g, c, images="error", floor=None)
    assert K.pairs.tolist() == [[0, 1]]


@pytest.mark.parametrize("distance", [3.0001, 4.0])
def test_a_pair_farther_apart_is_no_contact(distance):
    g, c = two_grains(distance)
    with pytest.raises(gn.InputError, match=r"1 listed contact\(s\) between grains that do not touch \(e\.g\. "
                                            r"grains 1-2: centre distance .* > 1\.5 \(r_i \+ r_j\) = 3\b"):
        from_tables(g, c, images="error", floor=None)


def test_a_pair_that_does_not_touch_is_named_by_the_file_line_of_its_row():
    g = pd.DataFrame({"id": [1, 2, 3], "x": [0.0, 2.0, 8.0], "y": [1.0, 1.0, 1.0], "r": [1.0, 1.0, 1.0]})
    c = from_file(pd.DataFrame({"i": [1, 2], "j": [2, 3]}), "contacts.csv", 12)
    with pytest.raises(gn.FormatError, match=r"^'contacts\.csv' line 13: 1 listed contact\(s\) between grains "
                                             r"that do not touch \(e\.g\. grains 2-3"):
        from_tables(g, c, images="error", floor=None)


@pytest.mark.filterwarnings(r"ignore:\d+ pairs of grains overlap:granet.GranetWarning")
def test_an_unwrapped_image_is_named_by_the_file_line_of_its_row():
    # a periodic box along x that the contacts do not match: the second row joins the images
    g = pd.DataFrame({"id": [1, 2, 3], "x": [0.5, 2.5, 9.5], "y": [1.0, 1.0, 1.0], "r": [1.0, 1.0, 1.0]})
    c = from_file(pd.DataFrame({"i": [1, 3], "j": [2, 1], "nx": [1.0, -1.0], "ny": [0.0, 0.0]}),
                  "contacts.csv", 20)
    with pytest.raises(gn.FormatError, match=r"^'contacts\.csv' line 21: 1 contacts join periodic images "
                                             r"the packing does not wrap \(e\.g\. grains 3-1\)"):
        from_tables(g, c, images="error", floor=None, box=[10.0])


def test_a_zero_normal_is_named_by_the_file_line_of_its_row():
    g = pd.DataFrame({"id": [1, 2, 3], "x": [0.0, 2.0, 4.0], "y": [1.0, 1.0, 1.0], "r": [1.0, 1.0, 1.0]})
    c = from_file(pd.DataFrame({"i": [1, 2], "j": [2, 3], "nx": [1.0, 0.0], "ny": [0.0, 0.0]}), "c.csv", 3)
    with pytest.raises(gn.FormatError, match=r"^'c\.csv' line 4: contact normal \(or branch vector\) is zero$"):
        from_tables(g, c, floor=None)


def test_a_missing_force_names_its_own_row():
    g = pd.DataFrame({"id": [1, 2, 3], "x": [0.0, 2.0, 4.0], "y": [1.0, 1.0, 1.0], "r": [1.0, 1.0, 1.0]})
    c = from_file(pd.DataFrame({"i": [1, 2], "j": [2, 3], "fx": [1.0, np.nan], "fy": [0.0, 0.0]}), "c.csv", 3)
    with pytest.raises(gn.FormatError, match=r"^'c\.csv' line 4: contact force is missing or not finite$"):
        from_tables(g, c, floor=None)


def row_of_grains(fn):
    """11 touching disks in a row, 10 contacts with normal forces ``fn`` by i on j."""
    g = pd.DataFrame({"id": np.arange(11), "x": 2.0 * np.arange(11), "y": np.ones(11), "r": np.ones(11)})
    return g, pd.DataFrame({"i": np.arange(10), "j": np.arange(1, 11), "fn": np.full(10, fn)})


@pytest.mark.parametrize("fn", [0.0, 0.5])
def test_weak_or_zero_compressive_forces_are_not_pulling(fn):
    # f . n = fn >= 0: none pulls, so no warning about the force's sense, however small the force
    g, c = row_of_grains(fn)
    with warnings.catch_warnings():
        warnings.simplefilter("error", gn.GranetWarning)
        from_tables(g, c, floor=None)


def test_pulling_forces_are_warned_about():
    g, c = row_of_grains(-0.5)
    with pytest.warns(gn.GranetWarning, match=r"100% of the contact forces pull grain j towards i"):
        from_tables(g, c, floor=None)


def test_contacts_without_wall_rows_have_no_wall_forces():
    g, c = row_of_grains(1.0)
    _, K, _ = from_tables(g, c, floor=None)
    assert K.wall_forces is None
