"""PeGS photoelastic tables: merging both directions, walls, negative forces, frames; the real set."""

import numpy as np
import pytest

import granet as gn
from granet.io import frames, from_tables, read_contacts, read_grains

POS = "7,1,0.0,1.0,1.0,-2\n7,2,2.0,1.0,1.0,-2\n7,3,1.0,2.7320508,1.0,0\n"
ADJ = ("7,3,1,0.1,1.0\n7,1,3,-0.1,3.0\n7,3,2,0.0,2.0\n7,2,3,0.2,-0.5\n"
       "7,1,-1,0.0,4.0\n7,2,-1,0.0,5.0\n")


def write(path, text):
    path.write_text(text)
    return path


def test_merge_policies_walls_and_negative_report(tmp_path):
    p = write(tmp_path / "Adjacency_list.txt", ADJ)
    with pytest.warns(gn.GranetWarning, match="1 rows have a negative normal force"):
        c = read_contacts(p)
    gg = c[c["wall"] == ""]
    assert gg[["i", "j"]].values.tolist() == [[1, 3], [2, 3]]
    np.testing.assert_allclose(gg["fn"], [2.0, 0.75])            # means of (1, 3) and (2, -0.5)
    np.testing.assert_allclose(gg["fn_ij"], [3.0, -0.5])         # row 1->3 and 2->3
    np.testing.assert_allclose(gg["fn_ji"], [1.0, 2.0])
    assert gg["sides"].tolist() == [2, 2]
    rep = c.attrs["report"]
    assert (rep["rows"], rep["contacts"], rep["wall_contacts"], len(rep["negative"])) == (6, 2, 2, 1)
    assert rep["negative"]["line"].tolist() == [4]
    w = c[c["wall"] != ""]
    assert w["i"].tolist() == [1, 2] and (w["j"] == -1).all() and (w["wall"] == "wall").all()
    with pytest.warns(gn.GranetWarning):
        first = read_contacts(p, merge="first")
    np.testing.assert_allclose(first.loc[first["wall"] == "", "fn"], [1.0, 2.0])  # rows listed first
    with pytest.warns(gn.GranetWarning):
        zero = read_contacts(p, negative="zero")
    np.testing.assert_allclose(zero.loc[zero["wall"] == "", "fn"], [2.0, 1.0])
    with pytest.warns(gn.GranetWarning):
        drop = read_contacts(p, negative="drop")
    assert drop.loc[drop["wall"] == "", "sides"].tolist() == [2, 1]
    with pytest.raises(gn.FormatError, match=r"line 4: normal force -0.5 is negative"):
        read_contacts(p, negative="error")


def test_wall_names_from_edge_flags_give_the_floor(tmp_path):
    g = read_grains(write(tmp_path / "particle_positions.txt", POS))
    assert g.columns.tolist() == ["id", "x", "y", "r", "edge", "frame"]
    with pytest.warns(gn.GranetWarning):
        c = read_contacts(write(tmp_path / "Adjacency_list.txt", ADJ), grains=g)
    assert c.loc[c["wall"] != "", "wall"].tolist() == ["ymin", "ymin"]
    with pytest.warns(gn.GranetWarning, match="wall forces are not used: wall 'floor' has no normal"):
        pk, K, forces = from_tables(g, c.assign(wall=c["wall"].replace("ymin", "floor")), floor="auto")
    assert pk.on_floor.tolist() == [True, True, False]
    T = gn.transmission(pk, K, rule="measured", forces=forces)
    res = gn.propagate(T)
    np.testing.assert_allclose(res.floor.sum() + res.unsupported.sum(), pk.weights.sum(), rtol=1e-12)


def test_frames_pick_and_all(tmp_path):
    text = POS + POS.replace("7,", "8,").replace(",0.0,1.0,1.0", ",0.5,1.0,1.0")
    p = write(tmp_path / "particle_positions.txt", text)
    assert frames(p) == [7, 8]
    assert read_grains(p)["x"].tolist()[0] == 0.5          # the last frame by default
    assert read_grains(p, frame=7)["x"].tolist()[0] == 0.0
    assert len(read_grains(p, frame="all")) == 6
    with pytest.raises(gn.InputError, match="no frame 9"):
        read_grains(p, frame=9)


@pytest.mark.parametrize("text, message", [
    ("7,1,0.0,1.0,1.0\n", r"line 1: a PeGS positions file has 6 columns"),
    ("7,1,0.0,1.0,1.0,0\n7,2,x,1.0,1.0,0\n", r"line 2: coordinate x .*'x'"),
    ("7,1,0.0,1.0,1.0,0\n7,1,2.0,1.0,1.0,0\n", r"line 2: grain id 1 is duplicated"),
    ("7,1,0.0,1.0,1.0,0\n7,2,2.0,1.0\n", r"line 2: .*missing or NaN"),
])
def test_malformed_positions(tmp_path, text, message):
    with pytest.raises(gn.FormatError, match=message):
        read_grains(write(tmp_path / "particle_positions.txt", text))


def test_malformed_adjacency(tmp_path):
    with pytest.raises(gn.FormatError, match=r"line 2: contact 1 -> 2 is listed twice"):
        read_contacts(write(tmp_path / "a.txt", "1,1,2,0,1\n1,1,2,0,1\n"), format="pegs")
    with pytest.raises(gn.FormatError, match=r"line 1: id2 = -3 is negative"):
        read_contacts(write(tmp_path / "b.txt", "1,1,-3,0,1\n"), format="pegs")
    with pytest.raises(gn.FormatError, match=r"line 2: expected 5 fields, found 6"):
        read_contacts(write(tmp_path / "c.txt", "1,1,2,0,1\n1,2,3,0,1,9\n"), format="pegs")


@pytest.mark.realdata
def test_photoelastic_square_counts(realdata):
    d = realdata / "photoelastic-square-2025"
    g = read_grains(d / "particle_positions.txt")
    with pytest.warns(gn.GranetWarning) as rec:
        c = read_contacts(d / "Adjacency_list.txt", grains=g)
    msgs = " ".join(str(w.message) for w in rec)
    assert "16 rows have a negative normal force" in msgs and "6 grain-grain contacts" in msgs
    assert len(g) == 535 and g["r"].between(71, 123).all()
    rep = c.attrs["report"]
    # SOURCE.txt: 1546 rows = 750 undirected grain-grain contacts + 52 wall rows (id2 = -1);
    # 16 negative rows; 58 one-directional rows = 52 wall rows + 6 grain-grain contacts seen from one side
    assert rep["rows"] == 1546 and rep["contacts"] == 750 and rep["wall_contacts"] == 52
    assert len(rep["negative"]) == 16 and len(rep["one_sided"]) == 6
    assert int((c["sides"] == 1).sum()) == 58
    walls = c.loc[c["wall"] != "", "wall"].value_counts().to_dict()
    assert walls == {"xmin": 16, "xmax": 13, "ymin": 12, "ymax": 11}
    with pytest.warns(gn.GranetWarning, match="wall forces are not used: wall 'floor' has no normal"):
        pk, K, forces = from_tables(g, c.assign(wall=c["wall"].replace("ymin", "floor")))
    assert K.n_pairs == 750 and int(pk.on_floor.sum()) == 12
    T = gn.transmission(pk, K, rule="measured", forces=forces, orientation="down")
    with pytest.warns(gn.GranetWarning, match="of the applied weight ends unsupported"):  # sinks
        res = gn.propagate(T)
    np.testing.assert_allclose(res.floor.sum() + res.unsupported.sum(), pk.weights.sum(), rtol=1e-12)
    assert len(T.report.negative_forces) > 0  # tension rows and tangential parts are reported, not used


def test_iterate_over_frames(tmp_path):
    pos = POS + POS.replace("7,", "8,")
    adj = ("7,3,1,0.0,1.0\n7,1,3,0.0,1.0\n7,3,2,0,1\n7,2,3,0,1\n"
           "8,3,1,0,2\n8,1,3,0,2\n8,3,2,0,1\n")
    grains = read_grains(write(tmp_path / "particle_positions.txt", pos), frame="all")
    with pytest.warns(gn.GranetWarning, match="1 grain-grain contacts are listed from one side"):
        contacts = read_contacts(write(tmp_path / "Adjacency_list.txt", adj), frame="all")
    rows = {}
    for f, g in grains.groupby("frame"):
        pk, K, forces = from_tables(g, contacts[contacts["frame"] == f])
        rows[f] = gn.transmission(pk, K, rule="measured", forces=forces).matrix.toarray()[2]
    np.testing.assert_allclose(rows[7], [0.5, 0.5, 0.0])
    np.testing.assert_allclose(rows[8], [2 / 3, 1 / 3, 0.0])


@pytest.mark.realdata
@pytest.mark.filterwarnings("ignore:degenerate layering:granet.GranetWarning")
def test_photoelastic_frame_in_image_coordinates_equals_its_mirror(realdata):
    """Image coordinates (y down): with down=(0, 1) the grains touching the wall at the
    largest y are the floor, and every result equals that of the y-mirrored frame under
    the default gravity (mirroring flips the tangential direction: ft changes sign)."""
    import warnings

    d = realdata / "photoelastic-square-2025"
    g = read_grains(d / "particle_positions.txt")
    with warnings.catch_warnings():  # negative and one-sided rows (test_photoelastic_square_counts)
        warnings.filterwarnings("ignore", ".*: 16 rows have a negative normal force", gn.GranetWarning)
        warnings.filterwarnings("ignore", ".*: 6 grain-grain contacts are listed from one side",
                                gn.GranetWarning)
        c = read_contacts(d / "Adjacency_list.txt", grains=g)
    pk, K, F = from_tables(g, c, down=(0, 1))
    ymax_ids = set(c.loc[c["wall"] == "ymax", "i"])
    assert set(np.asarray(pk.ids)[pk.on_floor]) == ymax_ids and len(ymax_ids) == 11
    assert pk.centres[pk.on_floor, 1].min() > np.quantile(pk.centres[:, 1], 0.9)
    gm = g.assign(y=-g["y"])
    cm = c.assign(wall=c["wall"].replace({"ymin": "ymax", "ymax": "ymin"}), ft=-c["ft"])
    pm, Km, Fm = from_tables(gm, cm)
    assert (pm.on_floor == pk.on_floor).all()
    np.testing.assert_allclose(Fm, F * [1.0, -1.0], atol=1e-12)
    np.testing.assert_allclose(Km.wall_forces, K.wall_forces * [1.0, -1.0], atol=1e-12)
    out = []
    for p, k in ((pk, K), (pm, Km)):
        C = gn.navigation_map(p, contacts=k, method="delaunay")
        T = gn.transmission(p, k, rule="measured")  # vector forces: oriented by force
        with pytest.warns(gn.GranetWarning, match="unsupported"):  # a frame not loaded by gravity
            res = gn.propagate(T)
        out.append((C, T, res, gn.layers(C, T)))
    (Ca, Ta, ra, la), (Cb, Tb, rb, lb) = out
    assert {tuple(p) for p in Ca.pairs} == {tuple(p) for p in Cb.pairs}
    np.testing.assert_allclose(Ta.fractions, Tb.fractions, rtol=1e-12)
    np.testing.assert_allclose(ra.weights, rb.weights, rtol=1e-12)
    np.testing.assert_allclose(ra.floor, rb.floor, rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(la.layer, lb.layer)
    np.testing.assert_array_equal(la.element, lb.element)


def ring_cell(inner_flag, outer_flag, n=18):
    """Disks of radius 1 along an inner ring (rho = 11) and an outer ring (rho = 19), plus a middle ring."""
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    rows = []
    for k, (rho, flag) in enumerate([(11.0, inner_flag), (15.0, 0), (19.0, outer_flag)]):
        for m, a in enumerate(t + 0.1 * k):
            rows.append((3, 1 + k * n + m, 100 + rho * np.cos(a), 50 + rho * np.sin(a), 1.0, flag))
    return "".join(",".join(str(v) for v in r) + "\n" for r in rows)


@pytest.mark.parametrize("inner_flag, outer_flag", [(-1, 1), (1, -1), (2, -2)])
def test_annular_cell_gets_inner_and_outer_walls_from_geometry(tmp_path, inner_flag, outer_flag):
    g = read_grains(write(tmp_path / "particle_positions.txt", ring_cell(inner_flag, outer_flag)))
    adj = f"3,1,-1,0,1.5\n3,37,-1,0,2.5\n3,19,1,0,1.0\n3,1,19,0,1.0\n"   # 1: inner ring, 37: outer ring
    c = read_contacts(write(tmp_path / "Adjacency_list.txt", adj), grains=g)
    w = c[c["wall"] != ""]
    assert dict(zip(w["i"], w["wall"])) == {1: "inner", 37: "outer"}
    assert c.attrs["report"]["cell"] == "annulus"
    assert c.attrs["report"]["edge_walls"] == {inner_flag: "inner", outer_flag: "outer"}
    # told it is a rectangle, granet finds no straight wall the ring grains touch
    with pytest.raises(gn.InputError, match="touch no rectangle wall"):
        read_contacts(tmp_path / "Adjacency_list.txt", grains=g, cell="rectangle")
    c = read_contacts(tmp_path / "Adjacency_list.txt", grains=g,
                      cell={inner_flag: "rotor", outer_flag: "stator"})
    assert c.loc[c["wall"] != "", "wall"].tolist() == ["rotor", "stator"]


def test_rectangle_flags_follow_the_walls_not_the_sign(tmp_path):
    # the same square cell with the x-flags swapped: names follow where the grains are
    swapped = POS.replace(",-2\n", ",1\n")
    pos = swapped + "7,4,3.0,1.0,1.0,-1\n7,5,1.0,4.4641016,1.0,-2\n"
    g = read_grains(write(tmp_path / "particle_positions.txt", pos))
    adj = "7,1,-1,0,1\n7,4,-1,0,1\n7,5,-1,0,1\n"
    c = read_contacts(write(tmp_path / "Adjacency_list.txt", adj), grains=g)
    assert c["wall"].tolist() == ["ymin", "xmax", "ymax"]
    assert c.attrs["report"]["edge_walls"] == {-2: "ymax", -1: "xmax", 1: "ymin"}


def test_positions_detected_by_content_not_name(tmp_path):
    assert gn.io.detect_format(write(tmp_path / "frame7.csv", POS)) == "pegs"
    # six columns but not one frame, or a zero "radius": a table of something else
    assert gn.io.detect_format(write(tmp_path / "c.csv", "1,2,0.5,0.1,1,0\n2,3,0.5,0.1,0,1\n")) == "csv"
    assert gn.io.detect_format(write(tmp_path / "d.csv", "7,1,0.5,0.1,0,0\n")) == "csv"


@pytest.mark.realdata
def test_floor_named_by_its_wall(realdata):
    import warnings

    d = realdata / "photoelastic-square-2025"
    g = read_grains(d / "particle_positions.txt")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", gn.GranetWarning)
        c = read_contacts(d / "Adjacency_list.txt", grains=g)
    pk, _, _ = from_tables(g, c, floor="wall:xmin,ymax")
    want = set(c.loc[c["wall"].isin(["xmin", "ymax"]), "i"])
    assert set(np.asarray(pk.ids)[pk.on_floor]) == want and len(want) == 27
    with pytest.raises(gn.InputError, match=r"no wall rows named \['lid'\].*xmax"):
        from_tables(g, c, floor="wall:lid")
