"""The frictional LAMMPS references (tests/lammps_refs.py): DEM forces against the vector balance.

Both depositions used Coulomb mu = 0.5, a flat frictional floor (``fix wall/gran``),
periodic sides and gravity 1 along -y (2D) / -z (3D), so the weights are the masses.
"""

import numpy as np
import pandas as pd
import pytest
from lammps_refs import load_reference

import granet as gn

MU = 0.5


def dem_network(ref):
    """The DEM's force network as the per-contact DataFrame :func:`gn.forces.residual` takes.

    Grain-grain rows: the full force by ``pairs[:, 0]`` on ``pairs[:, 1]``, normals along the
    line of centres, contact point at r_i - delta/2 from centre i (LAMMPS ``pair granular``).
    Wall rows (``j = -1``): the force by the grain on the floor, normal ``-e_last`` and the
    contact point at the full radius below the centre: ``fix wall/gran`` takes its torque with
    the lever ``radius`` (with the dumped contact point on the plane, the DEM's torques miss
    balance by 0.06 in 2D; with r_i - delta/2 by 0.03; with the radius by 7e-9).
    """
    pk, K = ref.packing, ref.contacts
    d, ax, ids = pk.dim, "xyz"[:pk.dim], np.asarray(pk.ids)
    i, j = K.pairs[:, 0], K.pairs[:, 1]
    br = pk.displacement(i, j)
    dist = np.linalg.norm(br, axis=1)
    n = br / dist[:, None]
    arm = pk.radii[i] - 0.5 * (pk.radii[i] + pk.radii[j] - dist)
    wall = np.flatnonzero(np.abs(ref.wall_force).sum(axis=1) > 0)
    down = -np.eye(d)[-1]
    point = np.concatenate([pk.centres[i] + arm[:, None] * n,
                            pk.centres[wall] + pk.radii[wall][:, None] * down])
    normal = np.concatenate([n, np.tile(down, (wall.size, 1))])
    force = np.concatenate([ref.forces, -ref.wall_force[wall]])
    cols = {"i": np.concatenate([ids[i], ids[wall]]), "j": np.concatenate([ids[j], np.full(wall.size, -1)]),
            "wall": [""] * i.size + ["floor"] * wall.size}
    for k, a in enumerate(ax):
        cols["f" + a], cols["n" + a], cols["c" + a] = force[:, k], normal[:, k], point[:, k]
    return pd.DataFrame(cols)


def wall_force_on_grains(pk, F):
    """(N, D): the force of the walls on each grain in a network (its wall rows: by the grain)."""
    w = F[F["j"] == -1]
    out = np.zeros((pk.n, pk.dim))
    np.add.at(out, pk.index(w["i"].to_numpy()), -w[["f" + a for a in "xyz"[:pk.dim]]].to_numpy())
    return out


# measured: the DEM's torque residual (not dumped) relative to the largest weight, x ~5 margin
TORQUE_BOUND = {"2d": 1e-7, "3d": 1.5e-3}


@pytest.mark.parametrize("name", ["2d", "3d"])
def test_dem_forces_are_feasible_up_to_the_dem_residual(name):
    """The DEM's own network satisfies the solver's constraints up to the DEM's residual.

    Per grain, residual() of the DEM network reproduces the dumped total force (gravity +
    contacts + wall) to 2e-10 of the grain's summed |f| + weight (measured 6.8e-11: the dumps'
    %.12g rounding and LAMMPS' own summation), so its norm exceeds the dumped imbalance by at
    most 2e-9 of the largest weight (measured 7.6e-10); the torques (not dumped) balance to
    the measured 2D 1.2e-8, 3D 3.0e-4 of the largest weight (the 3D run is less relaxed:
    largest dumped imbalance 1.1e-4). Every contact, walls included, is compressive and
    inside the cone.
    """
    ref = load_reference(name)
    pk, F = ref.packing, dem_network(ref)
    ax = "xyz"[:pk.dim]
    res = gn.forces.residual(pk, ref.contacts, F)
    force = res[["f" + a for a in ax]].to_numpy()
    f = F[["f" + a for a in ax]].to_numpy()
    scale = pk.weights.copy()
    np.add.at(scale, pk.index(F["i"].to_numpy()), np.abs(f).sum(axis=1))
    grain = F["j"].to_numpy() >= 0
    np.add.at(scale, pk.index(F["j"].to_numpy()[grain]), np.abs(f[grain]).sum(axis=1))
    assert np.all(np.abs(force - ref.imbalance) <= 2e-10 * scale[:, None])
    W = pk.weights.max()
    assert np.all(np.linalg.norm(force, axis=1) <= np.linalg.norm(ref.imbalance, axis=1) + 2e-9 * W)
    assert (res["moment"] / pk.radii).max() <= TORQUE_BOUND[name] * W
    n = F[["n" + a for a in ax]].to_numpy()
    fn = (f * n).sum(axis=1)
    ft = np.linalg.norm(f - fn[:, None] * n, axis=1)
    assert fn.min() > 0                                  # measured min 0.012 (2D), 0.004 (3D)
    assert np.all(ft <= MU * fn + 1e-9 * W)              # measured max ft/fn 0.492 (2D), 0.494 (3D)


def test_solved_2d_network_carries_the_weight_on_the_wall():
    """gn.forces.solve on the 2D reference: the wall carries the total weight exactly.

    The packing is hyperstatic (7038 unknowns, 6300 equations), so frictional balance has a
    family of solutions and the solver's least-norm network is one of them, not the DEM's:
    per grain the wall forces agree only within a band, measured here as correlation 0.95,
    median relative difference 0.20 (the largest 2.1, on a lightly loaded grain). Grains whose
    only contact is the floor have a unique answer, their weight, and agree exactly.
    """
    ref = load_reference("2d")
    pk, K = ref.packing, ref.contacts
    F = gn.forces.solve(pk, K, mu=MU)        # the floor: pk.on_floor, lever = radius as LAMMPS
    assert F.attrs["residual"] <= 1e-9 and F.attrs["method"] == "conic"
    assert F.attrs["unique"] is False
    solved = wall_force_on_grains(pk, F)
    total, weight = solved.sum(axis=0), pk.weights.sum()
    assert total[-1] == pytest.approx(weight, rel=1e-9) and abs(total[0]) <= 1e-9 * weight
    # the DEM's total agrees to its residual
    assert ref.wall_force.sum(axis=0) == pytest.approx([0.0, weight], abs=1e-6 * weight)
    fl = np.flatnonzero(pk.on_floor)
    assert fl.size == 30 and np.all(np.abs(ref.wall_force[~pk.on_floor]) == 0)
    dem, got = ref.wall_force[fl, -1], solved[fl, -1]
    assert np.corrcoef(dem, got)[0, 1] > 0.9
    assert np.median(np.abs(got - dem) / dem) < 0.3
    assert not np.allclose(got, dem, rtol=1e-3)       # one of many solutions: not the DEM's
    lonely = fl[np.bincount(K.pairs.ravel(), minlength=pk.n)[fl] == 0]
    assert lonely.size >= 1
    assert solved[lonely, -1] == pytest.approx(pk.weights[lonely], rel=1e-9)
    assert ref.wall_force[lonely, -1] == pytest.approx(pk.weights[lonely], rel=1e-8)
    # coulomb on the solved network, walls included
    assert (F["fn"] >= 0).all() and (np.abs(F["ft"]) <= MU * F["fn"] + 1e-12 * pk.weights.max()).all()


def test_solve_3d_names_the_grain_the_dem_left_unbalanced():
    """The 3D reference is not static to exact precision: grain 272, held by two contacts, is the
    grain with the largest dumped imbalance (1.1e-4) and, in 3D, a two-contact grain balances
    only if both forces lie along the chord of its contact points within the cones. No exact
    network exists, and solve() says so, naming that grain alone (slack: a torque of 1.6e-4).
    """
    ref = load_reference("3d")
    pk = ref.packing
    worst = int(np.argmax(np.linalg.norm(ref.imbalance, axis=1)))
    with pytest.raises(gn.forces.ForceBalanceError) as err:
        gn.forces.solve(pk, ref.contacts, mu=MU)
    table = err.value.table
    assert table["id"].tolist() == [pk.ids[worst]] == [272]
    assert table["contacts"].tolist() == [2]


def test_solve_takes_the_imported_table_directly():
    """The importer gives LAMMPS wall rows their normal (``yplane 0.0 NULL``: -e_y), so the
    normal-form table goes straight into solve(); its wall rows carry the dumped contact point
    (on the wall plane), but the lever of their torque is the radius along the normal, as
    LAMMPS takes it (test_dem_wall_torques.py): the solved contact point is the grain's lowest
    point, at the dumped point's x. The floor carries the total weight exactly."""
    ref = load_reference("2d")
    pk, t = ref.packing, ref.table
    w = t[t["wall"] != ""]
    assert (w[["nx", "ny"]].to_numpy() == [0.0, -1.0]).all()
    g = t[t["wall"] == ""]
    b = g[["bx", "by"]].to_numpy()
    np.testing.assert_allclose(g[["nx", "ny"]].to_numpy(), b / np.linalg.norm(b, axis=1)[:, None], atol=1e-15)
    F = gn.forces.solve(pk, t, mu=MU)
    assert F.attrs["residual"] <= 1e-9
    wall = (F["j"] == -1).to_numpy()
    assert set(F.loc[wall, "wall"]) == {"floor"} and wall.sum() == len(w)    # no duplicate floor
    assert F.loc[wall, "fy"].sum() == pytest.approx(-pk.weights.sum(), rel=1e-9)
    below = pk.centres[pk.index(w["i"].to_numpy())] - pk.radii[pk.index(w["i"].to_numpy())][:, None] * [0, 1]
    np.testing.assert_allclose(F.loc[wall, ["cx", "cy"]].to_numpy(), below, atol=1e-12)
    np.testing.assert_allclose(F.loc[wall, "cx"].to_numpy(), w["cx"].to_numpy(), atol=1e-9)


def test_solved_3d_network_carries_the_weight_on_the_wall():
    """The 3D comparison, with the one grain the DEM itself does not balance excluded by name.

    Grain 272 (two contacts, the largest dumped imbalance, 1.1e-4; see the test above) keeps
    its force balance but not its torque balance (``torque_free``). The eight other grains
    held by two contacts (ids 7 33 69 74 98 179 182 298) the DEM balances to ~1e-9, a
    measure-zero geometry met to that precision, so exact networks exist only up to ~1e-8
    of the largest weight: the balance is required to 1e-7 (measured 2.7e-8; with all nine
    two-contact grains torque-free it is exact, 5e-14, measured). Then, as in
    2D, the wall carries the total weight exactly, and per grain the least-norm network
    agrees with the DEM within a band: correlation 0.87, median relative difference 0.24
    (measured); the 18 grains whose only contact is the wall carry their weight exactly.
    """
    ref = load_reference("3d")
    pk, t = ref.packing, ref.table
    F = gn.forces.solve(pk, t, mu=MU, torque_free=[272], tol=1e-7)
    assert F.attrs["torque_free"] == [272] and F.attrs["residual"] <= 1e-7
    solved = wall_force_on_grains(pk, F)
    weight = pk.weights.sum()
    assert solved.sum(axis=0) == pytest.approx([0.0, 0.0, weight], abs=1e-9 * weight)
    assert ref.wall_force.sum(axis=0) == pytest.approx([0.0, 0.0, weight], abs=1e-6 * weight)
    fl = np.flatnonzero(pk.on_floor)
    dem, got = ref.wall_force[fl, -1], solved[fl, -1]
    assert fl.size == 135 and np.corrcoef(dem, got)[0, 1] > 0.8
    assert np.median(np.abs(got - dem) / dem) < 0.35
    lonely = fl[np.bincount(ref.contacts.pairs.ravel(), minlength=pk.n)[fl] == 0]
    assert lonely.size == 18
    assert solved[lonely, -1] == pytest.approx(pk.weights[lonely], rel=1e-9)
    ft = np.linalg.norm(F[["ftx", "fty", "ftz"]].to_numpy(), axis=1)
    assert (F["fn"] >= 0).all() and (ft <= MU * F["fn"] + 1e-12 * pk.weights.max()).all()
    # every other grain balanced, torques included; 272's force balanced
    res = gn.forces.residual(pk, None, F).set_index("id")
    assert res.drop(index=272)["relative"].max() <= 1e-7
    assert res.loc[272, "force"] <= 1e-7 * pk.weights.max()
