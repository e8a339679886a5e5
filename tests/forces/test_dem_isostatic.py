"""A frictionless, isostatic LAMMPS packing (tests/data/lammps/isostatic2d): solved forces = DEM forces.

144 polydisperse disks, frictionless (``gran/hooke`` xmu = 0) and stiff (kn = 1e7, overlaps ~1e-6),
in a box of flat frictionless walls (floor and two sides), relaxed until static (largest dumped
force 1e-10). Such a packing is isostatic: as many contact forces as independent balance
equations, so balance alone fixes every force and :func:`gn.forces.solve` must return the DEM's.
"""

import numpy as np
import pytest
from lammps_refs import load_reference

import granet as gn
from granet.forces._solve import system


@pytest.fixture(scope="module")
def ref():
    return load_reference("isostatic2d")


def _aligned(F, table):
    """Rows of ``table`` in the order of the network ``F`` (keyed by i, j, wall name)."""
    def keys(df):
        return list(zip(df["i"].to_numpy(), df["j"].to_numpy(), df["wall"].to_numpy()))
    at = {k: q for q, k in enumerate(keys(table))}
    return table.iloc[[at[k] for k in keys(F)]]


def test_the_packing_is_isostatic(ref):
    """Rank check on the equations solve() builds: 287 unknowns, 287 independent equations
    (288 balance rows less the empty x row of the one grain whose only contact is the floor)."""
    pk, t = ref.packing, ref.table
    assert ref.log_counts == {"grain_grain": 257, "grain_wall": 30}
    assert set(t["wall"]) == {"", "floor", "sides"}
    S = system(pk, t, 0.0)
    A = S.A.toarray()
    assert A.shape == (287, 287) and np.linalg.matrix_rank(A) == 287
    assert (S.contacts > 0).all()            # no rattler: gravity leaves none in a static state


def test_solved_forces_equal_the_dem_forces_within_its_residual(ref):
    """Straight on the imported table (wall normals from the dumped wall contact points).

    The DEM's own network misses balance by its residual r (measured 1.2e-10 of the largest
    weight); the unique solution differs from it by Δ with A Δ = r exactly, so |Δ| is r
    amplified by the conditioning of A: measured 3.2e-10 of the largest weight, 2.8 r.
    """
    pk, t = ref.packing, ref.table
    W = pk.weights.max()
    dem_res = gn.forces.residual(pk, ref.contacts, t)
    r = dem_res.attrs["max"]
    assert 0 < r < 1e-9
    F = gn.forces.solve(pk, t, mu=0)
    assert F.attrs["method"] == "linear" and F.attrs["unique"] is True and F.attrs["null_dim"] == 0
    assert F.attrs["residual"] <= 1e-12
    # the same answer from the conic least-norm solver (uniqueness, independent of the solver)
    Fc = gn.forces.solve(pk, t, mu=0, method="conic")
    assert np.abs(Fc["fn"].to_numpy() - F["fn"].to_numpy()).max() <= 1e-9 * W
    dem = _aligned(F, t)
    delta = F[["fx", "fy"]].to_numpy() - dem[["fx", "fy"]].to_numpy()
    assert np.abs(delta).max() <= 5 * r * W
    # the difference is exactly what the DEM's residual demands: Δ balances -(DEM imbalance)
    d = F.assign(fx=delta[:, 0], fy=delta[:, 1])
    back = gn.forces.residual(pk, None, d, loads=-pk.weights[:, None] * pk.down)   # no weights
    np.testing.assert_allclose(back[["fx", "fy"]].to_numpy(), -dem_res[["fx", "fy"]].to_numpy(),
                               atol=1e-12 * W)
    # wall forces: exact in total, per grain within the same band
    wall = (F["j"] == -1).to_numpy()
    assert F.loc[wall, "fy"].sum() == pytest.approx(-pk.weights.sum(), rel=1e-12)
    assert set(F.loc[wall, "wall"]) == {"floor", "sides"}


def test_dem_forces_are_central_and_compressive(ref):
    pk, t = ref.packing, ref.table
    f = t[["fx", "fy"]].to_numpy()
    pt = t[["cx", "cy"]].to_numpy()
    grain = (t["wall"] == "").to_numpy()
    i = pk.index(t["i"].to_numpy())
    br = np.zeros_like(f)
    br[grain] = pk.displacement(i[grain], pk.index(t["j"].to_numpy()[grain]))
    br[~grain] = pt[~grain] - pk.centres[i[~grain]]
    n = br / np.linalg.norm(br, axis=1)[:, None]
    fn = (f * n).sum(axis=1)
    ft = f[:, 1] * n[:, 0] - f[:, 0] * n[:, 1]
    assert fn.min() > 0.04                    # measured 0.043: no vanishing contact
    assert np.abs(ft).max() <= 1e-12 * np.abs(fn).max()


def test_wall_normals_from_the_fix_geometry(ref):
    """The per-atom wall dump read alone: the importer derives each wall row's normal (grain to
    wall) from the fix's plane: ``yplane 0.0 NULL`` -e_y; ``xplane 0.0 15.6`` -e_x or +e_x by the
    wall the contact point is on; the same as the direction to the dumped contact point."""
    walls = gn.io.read_contacts(ref.folder / "grains.dump.gz", log=ref.log)
    assert set(walls["wall"]) == {"floor", "sides"} and len(walls) == 30
    n = walls[["nx", "ny"]].to_numpy()
    floor, sides = (walls["wall"] == "floor").to_numpy(), (walls["wall"] == "sides").to_numpy()
    assert (n[floor] == [0.0, -1.0]).all()
    left = walls["cx"].to_numpy() < 7.8
    assert (n[sides & left] == [-1.0, 0.0]).all() and (n[sides & ~left] == [1.0, 0.0]).all()
    assert (sides & left).any() and (sides & ~left).any()
    pk = ref.packing
    v = walls[["cx", "cy"]].to_numpy() - pk.centres[pk.index(walls["i"].to_numpy())]
    np.testing.assert_allclose(v / np.linalg.norm(v, axis=1)[:, None], n, atol=1e-12)
