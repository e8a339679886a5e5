"""Weight carried by measured forces on frictional DEM depositions (tests/data/lammps).

The references are LAMMPS's own: the per-grain wall forces of ``fix wall/gran ...
contacts`` and the dumped residual force of every grain. In static equilibrium,
orienting each contact by its full force (orientation="force") reproduces every
grain's vertical balance, so the floor loads must equal the wall forces up to the
data's own imbalance (docs/model.md, "Real data").
"""

import warnings

import numpy as np
import pytest

import granet as gn
from lammps_refs import load_reference


@pytest.fixture(scope="module", params=["2d", "3d"])
def ref(request):
    return load_reference(request.param)


def propagated(ref, **kw):
    T = gn.transmission(ref.packing, ref.contacts, rule="measured", forces=ref.forces, **kw)
    return T, gn.propagate(T)


def test_floor_loads_equal_the_dem_wall_forces(ref):
    pk = ref.packing
    T, res = propagated(ref)  # vector forces: orientation="force" is the default
    assert T.cycles == "condense"
    wall_up = -(ref.wall_force @ pk.down)  # upward push of the wall on each grain
    total = float(pk.weights.sum())
    assert res.floor_total == pytest.approx(total, rel=1e-9)
    assert res.unsupported_total == pytest.approx(0.0, abs=1e-9 * total)
    # the data's own vertical imbalance bounds the propagated error at every grain
    # (the propagation maps errors with L1 norm <= 1)
    imbalance = float(np.abs(ref.imbalance @ pk.down).sum())
    err = np.abs(res.floor - wall_up)
    assert err.max() <= imbalance + 1e-12 * total
    assert err.max() <= 1e-6 * wall_up.max()
    # and the per-grain match is that good only with the force orientation: by height
    # the floor loads are off by percents (frictional grains hang on higher neighbours)
    Td = gn.transmission(pk, ref.contacts, rule="measured", forces=ref.forces, orientation="down")
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", r"[0-9.]+% of the applied weight ends unsupported",
                                gn.GranetWarning)  # a few frictional grains become sinks
        rd = gn.propagate(Td)
    off = np.abs(rd.floor - wall_up)[pk.on_floor] / wall_up[pk.on_floor]
    assert np.median(off) > 100 * np.median(err[pk.on_floor] / wall_up[pk.on_floor])


def test_3d_force_graph_has_cycles_solved_exactly(ref):
    if ref.packing.dim != 3:
        pytest.skip("the 2D reference's force graph may be acyclic")
    T, res = propagated(ref)
    sparse = gn.propagate(T, method="sparse")
    np.testing.assert_allclose(res.weights, sparse.weights, rtol=1e-10)
    report = T.report.cycles
    print(f"3D DEM reference: {report['set'].nunique()} strongly connected sets, {len(report)} grains")


def test_weights_are_the_vertical_loads_each_grain_carries(ref):
    """w_j = w0_j + the downward pushes j receives (its vertical balance), per grain."""
    pk, K, F = ref.packing, ref.contacts, ref.forces
    T, res = propagated(ref)
    d = F @ pk.down
    recv = np.bincount(K.pairs[:, 1], weights=np.clip(d, 0, None), minlength=pk.n) + \
        np.bincount(K.pairs[:, 0], weights=np.clip(-d, 0, None), minlength=pk.n)
    imbalance = float(np.abs(ref.imbalance @ pk.down).sum())
    assert np.abs(res.weights - (pk.weights + recv)).max() <= imbalance + 1e-9
