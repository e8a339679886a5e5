"""The normal form's helpers with hand-computed answers: the walls under a packing, the hint for
a numeric header line, and the wall forces read from wall-contact rows."""

import numpy as np
import pandas as pd
import pytest

from granet import GranetError, GranetWarning
from granet.io.tables._normal import FLOOR_WALLS, check_contacts, check_grains, floor_walls, wall_forces_from_rows


@pytest.mark.parametrize("down, dim, wall", [
    (None, 2, "ymin"), (None, 3, "zmin"), ((0, 1), 2, "ymax"), ((0, 0.5), 2, "ymax"),
    ((0, 0, -1), 3, "zmin"), ((0, 0, 2), 3, "zmax"), ((-1, 0), 2, "xmin"), ((1, 0), 2, "xmax"),
    ((0.3, -1), 2, "ymin"),     # tilted gravity: the axis closest to it
    ((1, -1), 2, "ymin"),       # a tie goes to the vertical (last) axis
    ((0, -1, 0.2), 3, "ymin"), ((0.1, 0.2, 0.3), 3, "zmax")])
def test_floor_walls_name_the_wall_down_points_to(down, dim, wall):
    assert floor_walls(down, dim) == FLOOR_WALLS + (wall,)


@pytest.mark.parametrize("down", [(0, 0, -1), (0, np.nan), (0, 0), np.inf * np.ones(2)])
def test_floor_walls_of_a_bad_down_are_the_named_floors(down):
    # a wrong shape, a non-finite or a zero vector: Packing reports it, only the named floors here
    assert floor_walls(down, 2) == FLOOR_WALLS


def _grains(columns, offset=5):
    df = pd.DataFrame([[0.0] * len(columns)], columns=columns)
    df.attrs.update(source="p.txt", line_offset=offset)
    return df


@pytest.mark.parametrize("cols, hint", [
    (["1", "2", "a", "b"], "; line 4 was taken as a header because 'a' is not a number"),   # 2 of 4
    (["1.5", "2", "3", "r"], "; line 4 was taken as a header because 'r' is not a number"),
    (["1", "a", "b", "c"], None),        # 1 number of 4 names: a real header
    (["1", "a", "b"], None),             # 1 of 3
])
def test_numeric_header_hint(cols, hint):
    with pytest.raises(GranetError) as e:
        check_grains(_grains(cols))
    msg = str(e.value)
    assert "lacks column(s)" in msg
    if hint is None:
        assert "taken as a header" not in msg
    else:
        assert hint + ": if it is data, fix that value (or pass header=False)" in msg
    # without a line offset (not read from a file) there is no hint
    df = _grains(cols)
    del df.attrs["line_offset"]
    with pytest.raises(GranetError) as e2:
        check_grains(df)
    assert "taken as a header" not in str(e2.value)


def test_numeric_header_hint_for_contacts():
    df = pd.DataFrame([[0, 1]], columns=["3", "x"])
    df.attrs.update(source="c.txt", line_offset=2)
    with pytest.raises(GranetError, match="line 1 was taken as a header because 'x' is not a number"):
        check_contacts(df)


IDS = np.array([30, 10, 20])        # grain ids in the order of the grains table


def test_wall_forces_from_force_vectors():
    cw = pd.DataFrame({"i": [10, 30, 10, 99], "j": -1, "wall": "w", "fx": [1.0, 0.0, 2.0, 5.0],
                       "fy": [-1.0, -3.0, 0.5, 5.0]})
    wf = wall_forces_from_rows(cw, IDS, 2)
    # the wall pushes back: minus the sum of the rows of each grain; id 99 is not a grain
    assert wf.tolist() == [[0.0, 3.0], [-3.0, 0.5], [0.0, 0.0]]


def test_wall_forces_from_normal_and_tangential_components():
    cw = pd.DataFrame({"i": [20, 30], "j": -1, "wall": "w", "fn": [2.0, 1.0], "ft": [1.0, 0.0],
                       "nx": [0.0, 3.0], "ny": [-2.0, 4.0]})      # normals from grain to wall, not unit
    wf = wall_forces_from_rows(cw, IDS, 2)
    # row 0: n = (0, -1), t = (-ny, nx) = (1, 0): f = 2 n + 1 t = (1, -2); row 1: f = (0.6, 0.8)
    assert wf == pytest.approx(np.array([[-0.6, -0.8], [0.0, 0.0], [-1.0, 2.0]]))
    assert wall_forces_from_rows(cw, IDS, 2, tangential=False) == pytest.approx(
        np.array([[-0.6, -0.8], [0.0, 0.0], [0.0, 2.0]]))


def test_wall_forces_from_axis_wall_names():
    cw = pd.DataFrame({"i": [10, 20, 30], "j": -1, "wall": ["ymin", "XMAX", "xmin"], "fn": [2.0, 1.5, 1.0]})
    wf = wall_forces_from_rows(cw, IDS, 2)
    # ymin: the grain presses down on the floor (0, -2), the floor pushes it up (0, 2)
    assert wf.tolist() == [[1.0, 0.0], [0.0, 2.0], [-1.5, 0.0]]
    with pytest.raises(GranetError, match="wall 'zmin' names an axis a 2D packing has not"):
        wall_forces_from_rows(cw.assign(wall=["ymin", "zmin", "xmin"]), IDS, 2)
    with pytest.warns(GranetWarning, match="wall 'side' has no normal"):
        assert wall_forces_from_rows(cw.assign(wall=["ymin", "side", "xmin"]), IDS, 2) is None


def test_wall_forces_absent_or_unusable():
    one = pd.DataFrame({"i": [10], "j": -1, "wall": "ymin", "fn": [1.0]})
    assert wall_forces_from_rows(one, IDS, 2).tolist() == [[0.0, 0.0], [0.0, 1.0], [0.0, 0.0]]
    assert wall_forces_from_rows(one.iloc[:0], IDS, 2) is None
    assert wall_forces_from_rows(one.drop(columns="fn"), IDS, 2) is None          # no force column
    assert wall_forces_from_rows(one.assign(fn=np.nan), IDS, 2) is None            # not finite
    with pytest.raises(GranetError, match=r"has \['fx'\] but not all of \['fx', 'fy'\]"):
        wall_forces_from_rows(one.assign(fx=1.0), IDS, 2)


def test_wall_without_a_normal_warns_with_the_columns_to_give():
    from builders import blames_the_caller

    import granet as gn

    two = pd.DataFrame({"i": [10], "j": -1, "wall": "side", "fn": [1.0]})
    with pytest.warns(GranetWarning) as w:
        assert wall_forces_from_rows(two, IDS, 2) is None
    assert str(w[0].message) == ("wall forces are not used: wall 'side' has no normal (give nx, ny or fx, fy "
                                 "on its rows, or name axis walls xmin/xmax/...)")
    with pytest.warns(GranetWarning) as w3:
        assert wall_forces_from_rows(two, IDS, 3) is None
    assert "(give nx, ny, nz or fx, fy, fz on its rows" in str(w3[0].message)
    # through from_tables the warning names the caller
    g = pd.DataFrame({"id": [10, 20], "x": [0.0, 2.0], "y": 1.0, "r": 1.0})
    c = pd.DataFrame({"i": [10, 10], "j": [20, -1], "fn": [1.0, 1.0], "wall": ["", "side"]})
    with pytest.warns(GranetWarning, match="wall forces are not used") as wt:
        gn.io.from_tables(g, c)
    assert blames_the_caller(wt[0])


def test_wall_errors_name_the_file():
    from granet import FormatError

    cw = pd.DataFrame({"i": [10], "j": -1, "wall": "zmax", "fn": [1.0]})
    cw.attrs["source"] = "walls.txt"
    with pytest.raises(FormatError, match=r"^'walls.txt': wall 'zmax' names an axis a 2D packing has not"):
        wall_forces_from_rows(cw, IDS, 2)
