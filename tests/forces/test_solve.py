"""gn.forces.solve against hand solutions, exactness on walls and periodic boxes, infeasibility."""

import numpy as np
import pandas as pd
import pytest

import granet as gn
from force_cases import check_exact, grooved_pile, groove


@pytest.mark.parametrize("alpha", [np.pi / 4, np.pi / 6, 1.2])
@pytest.mark.parametrize("method", ["auto", "conic", "lp"])
def test_vgroove_frictionless_unique(alpha, method):
    pk, walls = groove(alpha, weight=3.0)
    F = gn.forces.solve(pk, None, mu=0, walls=walls, method=method)
    assert F["fn"].to_numpy() == pytest.approx([3.0 / (2 * np.cos(alpha))] * 2, rel=1e-12)
    assert F["j"].tolist() == [-1, -1] and F["wall"].tolist() == ["left", "right"]
    assert F["i"].tolist() == [7, 7]
    if method == "auto":
        assert F.attrs["method"] == "linear" and F.attrs["unique"] is True
    check_exact(pk, F, 0.0)


def test_vgroove_tilted_gravity_by_hand():
    """Gravity tilted by 0.2 rad: solve the 2×2 system of the two wall normals by hand."""
    g = np.array([np.sin(0.2), -np.cos(0.2)])
    pk, walls = groove(np.pi / 4, down=g)
    F = gn.forces.solve(pk, None, mu=0, walls=walls)
    s = np.sqrt(0.5)
    n1, n2 = np.array([-s, -s]), np.array([s, -s])
    # grain: -(f1 n1 + f2 n2) + g = 0  ->  [n1 n2] f = g
    want = np.linalg.solve(np.column_stack([n1, n2]), g)
    assert F["fn"].to_numpy() == pytest.approx(want, rel=1e-12)


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("mu", [0.3, 0.7])
def test_vgroove_friction_least_norm_by_hand(dim, mu):
    """90° groove, μ < 1: f_n = f, f_t = τ with f + τ = W/√2 and |τ| ≤ μ f (a family).

    The least-norm member would have f = τ, outside the cone, so it lies on
    the cone: f = W/(√2 (1 + μ)), τ = μ f (in 3D no axial component)."""
    pk, walls = groove(np.pi / 4, dim=dim)
    F = gn.forces.solve(pk, None, mu=mu, walls=walls)
    f = 1 / (np.sqrt(2) * (1 + mu))
    assert F["fn"].to_numpy() == pytest.approx([f, f], rel=1e-9)
    ft = F["ft"].abs() if dim == 2 else np.hypot(F["ftx"], F["ftz"])
    assert ft.to_numpy() == pytest.approx([mu * f] * 2, rel=1e-9)
    if dim == 3:
        assert np.abs(F["fty"]).max() < 1e-12
    assert F.attrs["unique"] is False
    check_exact(pk, F, mu)


def test_three_disk_pyramid_with_walls_by_hand():
    """Bottom disks on a frictionless floor held by side walls, not touching each other.

    The top disk (weight W) pushes each with W/√3 along the 60° line; each
    wall pushes back W/(2√3); the floor carries w + W/2 (unique: 6 × 6)."""
    gap = 0.1
    x = 1.0 + gap / 2
    h = np.sqrt(4 - x * x)
    pk = gn.Packing([[-x, 1.0], [x, 1.0], [0.0, 1.0 + h]], 1.0, weights=[1.0, 1.0, 2.0])
    K = gn.contacts(pk)
    assert K.pairs.tolist() == [[0, 2], [1, 2]]
    walls = pd.DataFrame({"i": [0, 1], "j": -1, "wall": ["left", "right"], "nx": [-1.0, 1.0], "ny": 0.0})
    F = gn.forces.solve(pk, K, mu=0, walls=walls)
    assert F.attrs["unique"] is True
    by = {(r.i, r.j, r.wall): r.fn for r in F.itertuples()}
    top = 2.0 / (2 * h / 2)  # vertical component of the unit normal is h/2
    assert by[(0, 2, "")] == pytest.approx(top) and by[(1, 2, "")] == pytest.approx(top)
    assert by[(0, -1, "left")] == pytest.approx(top * x / 2)
    assert by[(0, -1, "floor")] == pytest.approx(2.0)
    check_exact(pk, F, 0.0)
    Fc = gn.forces.solve(pk, K, mu=0, walls=walls, method="conic")
    assert Fc["fn"].to_numpy() == pytest.approx(F["fn"].to_numpy(), abs=1e-9)


def test_three_disk_pyramid_touching_needs_friction(pyramid):
    """Touching bottom disks on a frictionless floor slide apart: infeasible; with friction, symmetric."""
    K = gn.contacts(pyramid)
    with pytest.raises(gn.forces.ForceBalanceError) as err:
        gn.forces.solve(pyramid, K, mu=0)
    assert set(err.value.table["id"]) == {0, 1}
    F = gn.forces.solve(pyramid, K, mu=0.5)
    fn = dict(zip(zip(F.i, F.j), F.fn))
    assert fn[(0, 2)] == pytest.approx(fn[(1, 2)], rel=1e-7)
    floor = F[F.wall == "floor"]["fn"].to_numpy()
    assert floor == pytest.approx([1.5 * np.pi] * 2, rel=1e-9)  # total weight shared equally
    check_exact(pyramid, F, 0.5)


def test_isostatic_network_is_solver_independent():
    pk, K, walls = grooved_pile()
    F = {m: gn.forces.solve(pk, K, mu=0, walls=walls, method=m) for m in ("linear", "conic", "lp")}
    assert F["linear"].attrs["unique"] is True and F["linear"].attrs["null_dim"] == 0
    assert F["linear"].attrs["n_unknowns"] == F["linear"].attrs["n_equations"] == 20
    for m in ("conic", "lp"):
        assert np.abs(F[m]["fn"].to_numpy() - F["linear"]["fn"].to_numpy()).max() <= 1e-9 * np.pi
    check_exact(pk, F["linear"], 0.0)
    # the total wall force equals the total weight
    walls_only = F["linear"][F["linear"].j == -1]
    assert walls_only["fy"].sum() == pytest.approx(-pk.weights.sum(), rel=1e-12)


def test_linear_refuses_non_unique():
    pk, walls = groove(np.pi / 4, extra=[("floor", 0.0, -1.0)])
    with pytest.raises(gn.InputError, match="not unique"):
        gn.forces.solve(pk, None, mu=0, walls=walls, method="linear")
    F = gn.forces.solve(pk, None, mu=0, walls=walls)
    assert F.attrs["method"] == "conic" and F.attrs["unique"] is False
    # least norm over f_l = f_r = a, f_floor = 1 - √2 a: a = √2/4... minimise 2a² + (1-√2a)²
    a = np.sqrt(2) / 4
    assert F["fn"].to_numpy() == pytest.approx([a, a, 1 - np.sqrt(2) * a], abs=1e-9)


def test_periodic_box_by_hand():
    """Four bottom disks in a periodic box of width 8, four top disks, one across the boundary.

    Each top disk puts W/√3 on each of its two supports (the one at x = 0
    through the periodic images); the horizontal contacts of each row form
    a self-stress loop around the box that the least-norm network leaves at
    zero; the floor carries 2W under each bottom disk."""
    h = np.sqrt(3.0)
    x = [1.0, 3.0, 5.0, 7.0, 2.0, 4.0, 6.0, 0.0]
    y = [1.0] * 4 + [1 + h] * 4
    pk = gn.Packing(np.column_stack([x, y]), 1.0, box=[8.0], weights=[1.0] * 8,
                    ids=np.arange(20, 28)[::-1])
    K = gn.contacts(pk)
    assert K.n_pairs == 16
    F = gn.forces.solve(pk, K, mu=0)
    check_exact(pk, F, 0.0)
    bottom, top = set(pk.ids[:4].tolist()), set(pk.ids[4:].tolist())
    cross = F[(F.i.isin(bottom) & F.j.isin(top)) | (F.i.isin(top) & F.j.isin(bottom))]
    assert len(cross) == 8 and cross["fn"].to_numpy() == pytest.approx([1 / h] * 8, rel=1e-9)
    rows = F[(F.i.isin(bottom) & F.j.isin(bottom)) | (F.i.isin(top) & F.j.isin(top))]
    assert len(rows) == 8 and np.abs(rows["fn"].to_numpy()).max() < 1e-9
    assert F[F.wall == "floor"]["fn"].to_numpy() == pytest.approx([2.0] * 4, rel=1e-9)
    Ff = gn.forces.solve(pk, K, mu=0.4)
    check_exact(pk, Ff, 0.4)


@pytest.mark.parametrize("dim,n,mu", [(2, 120, 0.5), (3, 60, 3.0)])
def test_deposition_exact_with_friction(dim, n, mu):
    """Periodic deposition piles (box periodic horizontally). In 3D, grains resting on a floor
    grain low on its side need μ > 1 (a two-contact grain balances only if tan(θ/2) ≤ μ)."""
    pk, K = gn.generate.deposition(n, dim=dim, seed=5)
    F = gn.forces.solve(pk, K, mu=mu)
    check_exact(pk, F, mu)
    r = gn.forces.residual(pk, K, F)
    assert r.attrs["max"] <= 1e-9 and F.attrs["residual"] == pytest.approx(r.attrs["max"])
    # the floor carries the whole weight
    assert F[F.wall == "floor"]["fn"].sum() == pytest.approx(pk.weights.sum(), rel=1e-9)


def test_tilted_gravity_image_coordinates_and_loads():
    """Gravity along +y (image coordinates), explicit floor wall rows in K, a point load on top."""
    h = np.sqrt(3.0)
    pk = gn.Packing([[0.0, -1.0], [2.0, -1.0], [1.0, -1.0 - h]], 1.0, down=[0.0, 1.0],
                    on_floor=[False] * 3, ids=[5, 3, 9])
    K = pd.DataFrame({"i": [5, 3, 5, 3], "j": [9, 9, -1, -1], "wall": ["", "", "bottom", "bottom"],
                      "nx": [0.5, -0.5, 0.0, 0.0], "ny": [-h / 2, -h / 2, 1.0, 1.0]})
    loads = np.zeros((3, 2))
    loads[2] = [0.0, 2.0]
    F = gn.forces.solve(pk, K, mu=0.5, loads=loads)
    check_exact(pk, F, 0.5, loads=loads)
    assert F[F.wall == "bottom"]["fn"].sum() == pytest.approx(pk.weights.sum() + 2.0, rel=1e-9)


def test_grain_with_one_contact_is_reported():
    pk = gn.Packing([[0.0, 1.0], [2.0, 1.0]], 1.0, on_floor=[True, False], ids=[4, 8])
    K = gn.contacts(pk)
    for mu in (0.0, 0.5):
        with pytest.raises(gn.forces.ForceBalanceError) as err:
            gn.forces.solve(pk, K, mu=mu)
        assert 8 in err.value.table["id"].tolist()
        assert "8" in str(err.value)
        assert isinstance(err.value, gn.GranetError)


def test_rattler():
    pk = gn.Packing([[0.0, 1.0], [5.0, 3.0]], 1.0, ids=[1, 2])
    with pytest.raises(gn.forces.ForceBalanceError, match="no contact"):
        gn.forces.solve(pk, gn.contacts(pk), mu=0.5)
    F = gn.forces.solve(pk, gn.contacts(pk), mu=0.5, rattlers="ignore")
    assert F.attrs["rattlers"] == [2] and len(F) == 1


def test_bad_input():
    pk, walls = groove(np.pi / 4)
    with pytest.raises(gn.InputError, match="mu"):
        gn.forces.solve(pk, None, mu=-1, walls=walls)
    with pytest.raises(gn.InputError, match="method"):
        gn.forces.solve(pk, None, mu=0, walls=walls, method="magic")
    with pytest.raises(gn.InputError, match="normal"):
        gn.forces.solve(pk, None, walls=walls.drop(columns=["nx"]))
    with pytest.raises(gn.InputError, match="not in the packing"):
        gn.forces.solve(pk, None, walls=walls.assign(i=99))
    with pytest.raises(gn.InputError, match="lp"):
        pk3, w3 = groove(np.pi / 4, dim=3)
        gn.forces.solve(pk3, None, mu=0.3, walls=w3, method="lp")


def test_residual_of_imported_forces_and_k_check(pyramid):
    K = gn.contacts(pyramid)
    F = gn.forces.solve(pyramid, K, mu=0.5)
    r = gn.forces.residual(pyramid, K, F.drop(columns=["cx", "cy"]))
    assert r.attrs["max"] <= 1e-9
    bad = F.copy()
    bad.loc[0, "fx"] += 1.0
    r = gn.forces.residual(pyramid, K, bad)
    assert r.loc[0, "fx"] == pytest.approx(-1.0) and r.loc[1, "fx"] == pytest.approx(1.0)
    with pytest.raises(gn.InputError, match="not a contact"):
        gn.forces.residual(pyramid, gn.Contacts(3, [[0, 2]]), F)


def test_torque_free_grain_keeps_its_force_balance():
    """A disk carried by one floor contact off its vertical (a rolling grain, frozen): with
    friction the force balance gives f_n = W, f_t = 0, so the torque W·0.3 is left and no
    network exists; ``torque_free`` drops that grain's torque balance only."""
    pk = gn.Packing([[0.0, 1.0]], 1.0, weights=[2.0], floor=None)
    walls = pd.DataFrame({"i": [0], "j": [-1], "wall": ["floor"], "nx": [0.0], "ny": [-1.0],
                          "cx": [0.3], "cy": [0.0]})
    with pytest.raises(gn.forces.ForceBalanceError) as err:
        gn.forces.solve(pk, None, mu=0.5, walls=walls)
    assert err.value.table["id"].tolist() == [0]
    assert err.value.table["mz"].abs().iloc[0] > 0.5       # the torque is the missing balance
    F = gn.forces.solve(pk, None, mu=0.5, walls=walls, torque_free=[0])
    assert F["fn"].tolist() == pytest.approx([2.0]) and abs(F["ft"].iloc[0]) < 1e-12
    assert F.attrs["torque_free"] == [0] and F.attrs["residual"] <= 1e-12
    assert gn.forces.residual(pk, None, F)["mz"].abs().iloc[0] == pytest.approx(0.6)


def test_wall_rows_without_normals_take_them_from_the_contact_point():
    """A 90° groove given by contact points only (as LAMMPS region walls dump them)."""
    s = np.sqrt(0.5)
    pk = gn.Packing([[0.0, 1.0]], 1.0, weights=[1.0], floor=None)
    walls = pd.DataFrame({"i": [0, 0], "j": [-1, -1], "wall": ["left", "right"],
                          "cx": [-s, s], "cy": [1.0 - s, 1.0 - s]})
    F = gn.forces.solve(pk, None, mu=0, walls=walls)
    assert F["fn"].to_numpy() == pytest.approx([s, s], rel=1e-12)
    np.testing.assert_allclose(F[["nx", "ny"]].to_numpy(), [[-s, -s], [s, -s]], atol=1e-15)
    with pytest.raises(gn.InputError, match="no valid normal"):
        gn.forces.solve(pk, None, mu=0, walls=walls.drop(columns=["cx", "cy"]))
