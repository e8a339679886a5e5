"""Torques of the LAMMPS walls (issue: the floor grains' torque residuals were 0.06-0.16 of m g r).

``fix wall/gran`` takes the torque of the wall force with the lever ``radius`` along the wall
normal, not down to the dumped contact point on the plane (``r - delta``). With that lever the
imported frames (``ref.table``, as :func:`gn.io.read_contacts` gives them) balance the torques
of their floor grains as well as LAMMPS balanced its forces. The reference torque is summed
here by hand from the raw table: grain pairs with the lever ``r_i - delta/2`` along the line
of centres (``pair granular``), wall rows with ``r_i`` along the normal.
"""

import numpy as np
import pytest
from lammps_refs import load_reference

import granet as gn


def torques_by_hand(ref):
    """(N, R): the torque of every contact force about each grain's centre, numpy only."""
    pk, t = ref.packing, ref.table
    d = pk.dim
    ax = "xyz"[:d]
    index = {int(v): k for k, v in enumerate(np.asarray(pk.ids))}
    i = np.array([index[int(v)] for v in t["i"]])
    wall = (t["wall"] != "").to_numpy()
    j = np.array([index[int(v)] if not w else -1 for v, w in zip(t["j"], wall)])
    f = t[["f" + a for a in ax]].to_numpy()              # by i on j (on the wall)
    x, r = pk.centres, pk.radii
    g = ~wall
    b = x[j[g]] - x[i[g]]
    per = np.r_[np.isfinite(pk.box), False] if pk.box is not None else np.zeros(d, bool)
    L = np.r_[pk.box, 1.0][per] if per.any() else None
    if per.any():
        b[:, per] -= L * np.round(b[:, per] / L)
    dist = np.linalg.norm(b, axis=1)
    arm = r[i[g]] - 0.5 * (r[i[g]] + r[j[g]] - dist)
    lever_i = arm[:, None] * b / dist[:, None]
    lever_j = lever_i - b
    if all("n" + a in t for a in ax):
        n = t.loc[wall, ["n" + a for a in ax]].to_numpy()
    else:  # isostatic2d: the normal towards the dumped contact point
        n = t.loc[wall, ["c" + a for a in ax]].to_numpy() - x[i[wall]]
        n /= np.linalg.norm(n, axis=1)[:, None]
    lever_w = r[i[wall]][:, None] * n

    def cross(a, c):
        return (a[:, 0] * c[:, 1] - a[:, 1] * c[:, 0])[:, None] if d == 2 else np.cross(a, c)

    out = np.zeros((pk.n, 1 if d == 2 else 3))
    np.add.at(out, j[g], cross(lever_j, f[g]))
    np.add.at(out, i[g], cross(lever_i, -f[g]))
    np.add.at(out, i[wall], cross(lever_w, -f[wall]))
    return out


@pytest.mark.parametrize("name", ["2d", "3d", "isostatic2d"])
def test_floor_grains_balance_their_torques_as_the_dem_its_forces(name):
    ref = load_reference(name)
    pk = ref.packing
    res = gn.forces.residual(pk, ref.contacts, ref.table)
    m = res[["mz"] if pk.dim == 2 else ["mx", "my", "mz"]].to_numpy()
    hand = torques_by_hand(ref)
    W = pk.weights.max()
    np.testing.assert_allclose(m, hand, rtol=0, atol=1e-12 * W * pk.radii.max() * 100)
    fl = np.asarray(pk.on_floor)
    assert fl.sum() >= 14
    # the data's own imbalance: the total force LAMMPS dumped per grain (largest over the packing)
    own = np.linalg.norm(ref.imbalance, axis=1).max()
    per_radius = np.linalg.norm(hand, axis=1) / pk.radii
    assert per_radius[fl].max() <= 10 * own          # measured: 4.0 x (2D), 1.7e-4 x (3D)
    assert (res["moment"] / pk.radii)[fl].max() <= 10 * own
