"""from_tables(load_wall=...): a wall's load stands in for gravity (issue 26 §1b).

The reference is the same packing under gravity with the load as the grains' own weights: a wall
pushing a grain along down with force L is, for the force balance, a body force L on it. The
vector forces are solved once (gn.forces.solve) for that gravity problem and written as tables
with the load as wall rows; read back with load_wall, every number must be the gravity route's.
"""

import numpy as np
import pandas as pd
import pytest

import granet as gn


def _boundary_tables(seed=1, n=60):
    pk0, K0 = gn.generate.deposition(n, seed=seed, progress=False)
    g = np.random.default_rng(seed)
    top = np.argsort(pk0.centres[:, 1])[-8:]   # the wall touches the 8 highest grains
    load = np.zeros(pk0.n)
    load[top] = g.uniform(1.0, 2.0, top.size)
    ids = g.permutation(10 * pk0.n)[: pk0.n] + 1  # arbitrary ids
    pkL = gn.Packing(pk0.centres, pk0.radii, weights=load, ids=ids, box=pk0.box, on_floor=pk0.on_floor)
    K = gn.Contacts(pkL.n, K0.pairs, packing=pkL)
    F = gn.forces.solve(pkL, K, mu=1.0)
    F = F.assign(wall=F["wall"].replace({"floor": "ymin"}))
    wall = pd.DataFrame({"i": ids[top], "j": -1, "wall": "ymax", "fn": load[top],
                         "fx": 0.0, "fy": load[top], "nx": 0.0, "ny": 1.0})  # by the grain on the wall
    contacts = pd.concat([F[["i", "j", "wall", "fn", "fx", "fy", "nx", "ny"]], wall], ignore_index=True)
    contacts = contacts.iloc[g.permutation(len(contacts))].reset_index(drop=True)
    rows = g.permutation(pk0.n)
    grains = pd.DataFrame({"id": ids[rows], "x": pk0.centres[rows, 0], "y": pk0.centres[rows, 1],
                           "r": pk0.radii[rows]})
    return pkL, K, F, grains, contacts


def test_the_wall_load_becomes_the_weights_and_the_opposite_wall_the_floor():
    pkL, K, F, grains, contacts = _boundary_tables()
    pk, K2, f = gn.io.from_tables(grains, contacts, box=pkL.box, load_wall="ymax")
    at = pkL.index(pk.ids)
    assert pk.down.tolist() == [0.0, -1.0]
    np.testing.assert_allclose(pk.weights, pkL.weights[at], rtol=0, atol=1e-12)
    floor_ids = set(contacts.loc[contacts["wall"] == "ymin", "i"])
    assert set(pk.ids[pk.on_floor]) == floor_ids
    # the load wall's rows are the load, not a support: only the floor's forces remain
    fw = np.zeros((pk.n, 2))
    for _, row in contacts[contacts["wall"] == "ymin"].iterrows():
        fw[int(np.flatnonzero(pk.ids == row["i"])[0])] -= [row["fx"], row["fy"]]
    np.testing.assert_allclose(K2.wall_forces, fw, atol=1e-12)


def test_the_model_comparison_equals_the_gravity_route():
    pkL, K, F, grains, contacts = _boundary_tables(seed=3)
    pk, K2, f = gn.io.from_tables(grains, contacts, box=pkL.box, load_wall="ymax")
    rules = ("uniform", "balance")
    got = gn.analysis.model_loads(pk, K2, rules=rules, forces=f).set_index("id")
    want = gn.analysis.model_loads(pkL, K, rules=rules, forces=F).set_index("id").loc[got.index]
    for col in ("w0", "measured", "uniform", "balance"):
        np.testing.assert_allclose(got[col], want[col], rtol=1e-9, atol=1e-9 * want["measured"].max())
    table = gn.analysis.model_vs_measured(pk, K2, rules=rules, forces=f)
    meas = table.set_index("rule").loc["measured"]
    assert meas["floor_fraction"] == pytest.approx(1.0, abs=1e-9)  # the check: all the load reaches ymin


@pytest.mark.realdata
def test_a_compressed_photoelastic_cell_loaded_from_one_side(realdata):
    """The measured check equals the raw file's own sum: the along-x push of every other wall
    (normal force of xmax, tangential force of ymin/ymax) over the xmin wall's normal forces."""
    import warnings

    d = realdata / "photoelastic-square-2025"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", gn.GranetWarning)
        g = gn.io.read_grains(d / "particle_positions.txt")
        c = gn.io.read_contacts(d / "Adjacency_list.txt", grains=g)
        pk, K, f = gn.io.from_tables(g, c, load_wall="xmin")
        table = gn.analysis.model_vs_measured(pk, K, rules=("uniform", "balance"), forces=f)
    # raw: particle_positions (frame id x y r edge), Adjacency_list (frame id1 id2 ft fn); id2 = -1: wall
    pos = np.loadtxt(d / "particle_positions.txt", delimiter=",", ndmin=2)
    adj = np.loadtxt(d / "Adjacency_list.txt", delimiter=",", ndmin=2)
    edge = dict(zip(pos[:, 1].astype(int), pos[:, 5].astype(int)))
    w = adj[adj[:, 2] == -1]
    flag = np.array([edge[int(i)] for i in w[:, 1]])
    load = w[flag == -1, 4].sum()                              # xmin pushes along +x
    assert pk.weights.sum() == pytest.approx(load, rel=1e-12)
    # the grain's push on each wall along +x: fn n + ft t with n from the grain to the wall and
    # t = (-n_y, n_x): xmax n = (1, 0), fn; ymin n = (0, -1), t = (1, 0); ymax n = (0, 1), t = (-1, 0)
    t_x = np.where(flag == -2, 1.0, np.where(flag == 2, -1.0, 0.0))
    push = (w[flag == 1, 4]).sum() + (w[:, 3] * t_x).sum()
    meas = table.set_index("rule").loc["measured", "floor_fraction"]
    assert meas == pytest.approx(push / load, rel=1e-9)
    assert 0.85 < meas < 1.0


def test_a_wall_named_otherwise_needs_down_and_an_unknown_wall_is_named():
    pkL, K, F, grains, contacts = _boundary_tables(seed=2)
    c = contacts.assign(wall=contacts["wall"].replace({"ymax": "piston"}))
    with pytest.raises(gn.InputError, match="'piston' is not an axis wall.*give down="):
        gn.io.from_tables(grains, c, box=pkL.box, load_wall="piston")
    pk, _, _ = gn.io.from_tables(grains, c, box=pkL.box, load_wall="piston", down=(0, -1),
                                 floor="wall:ymin")
    np.testing.assert_allclose(pk.weights, pkL.weights[pkL.index(pk.ids)], atol=1e-12)
    with pytest.raises(gn.InputError, match=r"no wall rows of that name; its walls are \['piston', 'ymin'\]"):
        gn.io.from_tables(grains, c, box=pkL.box, load_wall="ymax")
    with pytest.raises(gn.InputError, match="load_wall must be the name"):
        gn.io.from_tables(grains, c, load_wall=3)


def test_a_wall_that_pulls_is_warned_about():
    g = pd.DataFrame({"id": [1, 2], "x": [0.0, 0.0], "y": [1.0, 3.0], "r": 1.0})
    c = pd.DataFrame({"i": [1, 2, 1], "j": [2, -1, -1], "fn": [1.0, -1.0, 1.0],
                      "wall": ["", "ymax", "ymin"]})
    with pytest.warns(gn.GranetWarning, match="wall pulls grain 2 against down"):
        pk, _, _ = gn.io.from_tables(g, c, load_wall="ymax")
    assert pk.weights.tolist() == [0.0, 0.0]


def test_granet_analyze_gravity_wall(tmp_path, capsys):
    import warnings

    from granet.cli import main

    pkL, K, F, grains, contacts = _boundary_tables(seed=4)
    gp, cp = tmp_path / "grains.csv", tmp_path / "contacts.csv"
    grains.to_csv(gp, index=False)
    contacts.to_csv(cp, index=False)
    box = f"{float(pkL.box[0])!r}"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", gn.GranetWarning)  # the small deposition's degenerate layers
        rc = main(["analyze", str(gp), str(cp), "--box", box, "--gravity", "wall:ymax", "--n-boot", "0",
                   "--tables", "csv", "-o", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert rc == 0
    assert "the load of wall ymax" in err and "along (0, -1)" in err
    assert "the other walls carry 100.0% of wall ymax's load" in err
    assert "--gravity none" not in err   # no net body load by construction: not suggested
    mv = pd.read_csv(tmp_path / "out" / "model_vs_measured.csv")
    want = gn.analysis.model_vs_measured(pkL, K, forces=F)
    a, b = mv.set_index("rule"), want.set_index("rule")
    for rule in ("uniform", "balance"):
        assert a.loc[rule, "median_rel_error"] == pytest.approx(b.loc[rule, "median_rel_error"], abs=1e-9)
        assert a.loc[rule, "floor_fraction"] == pytest.approx(b.loc[rule, "floor_fraction"], abs=1e-9)
    with pytest.raises(SystemExit):
        main(["analyze", str(gp), str(cp), "--gravity", "wall:"])
    assert "use down, none or wall:NAME" in capsys.readouterr().err
