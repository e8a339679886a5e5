"""Hand-built force-balance cases and an independent exactness check."""

import numpy as np
import pandas as pd

import granet as gn


def groove(half_angle, dim=2, weight=1.0, down=None, extra=()):
    """One unit disk (sphere) in a V-groove: two walls at ``half_angle`` from the vertical."""
    s, c = np.sin(half_angle), np.cos(half_angle)
    centre = [0.0, 1.0] if dim == 2 else [0.0, 0.0, 1.0]
    pk = gn.Packing([centre], 1.0, weights=[weight], floor=None, down=down, ids=[7])
    rows = [("left", -s, -c), ("right", s, -c)] + list(extra)
    walls = pd.DataFrame({"i": 7, "j": -1, "wall": [r[0] for r in rows], "nx": [r[1] for r in rows]})
    if dim == 2:
        walls["ny"] = [r[2] for r in rows]
    else:
        walls["ny"] = 0.0
        walls["nz"] = [r[2] for r in rows]
    return pk, walls


def stacked(k, dim=2, weight=1.0):
    """One disk on ``k`` floor contacts at the same point: f_1 + … + f_k = W (a simplex)."""
    centre = [0.0, 1.0] if dim == 2 else [0.0, 0.0, 1.0]
    pk = gn.Packing([centre], 1.0, weights=[weight], floor=None)
    walls = pd.DataFrame({"i": 0, "j": -1, "wall": [f"floor{a}" for a in range(k)], "nx": 0.0, "ny": 0.0})
    if dim == 2:
        walls["ny"] = -1.0
    else:
        walls["nz"] = -1.0
    return pk, walls


def grooved_pile(rows=4, gap=0.2):
    """A frictionless triangular pile whose bottom disks each sit in their own 90° V-groove.

    Every grain has exactly two contacts below it: isostatic (20 unknowns, 20
    equations for 4 rows) and feasible.
    """
    step = 2.0 + gap
    dy = np.sqrt(4.0 - (step / 2) ** 2)
    xs, ys = [], []
    for r in range(rows):
        for k in range(rows - r):
            xs.append(k * step + r * step / 2)
            ys.append(1.0 + r * dy)
    pk = gn.Packing(np.column_stack([xs, ys]), 1.0, floor=None, ids=np.arange(100, 100 + len(xs)))
    s = np.sqrt(0.5)
    walls = pd.DataFrame({"i": np.repeat(pk.ids[:rows], 2), "j": -1,
                          "wall": [f"g{k}{side}" for k in range(rows) for side in "lr"],
                          "nx": np.tile([-s, s], rows), "ny": -s})
    return pk, gn.contacts(pk), walls


def check_exact(pk, F, mu, tol=1e-9, loads=None):
    """Independent check of a force network, one contact at a time (no granet arithmetic).

    Balance of every grain's force and torque to ``tol`` times the largest
    weight, f_n >= 0, Coulomb, and fx.. = fn n + ft t.
    """
    d = pk.dim
    ax = "xyz"[:d]
    idx = {v: k for k, v in enumerate(np.asarray(pk.ids).tolist())}
    force = pk.weights[:, None] * pk.down[None, :]
    if loads is not None:
        force = force + np.asarray(loads)
    force = force.copy()
    torque = np.zeros((pk.n, 1 if d == 2 else 3))
    W = pk.weights.max()
    for row in F.itertuples(index=False):
        row = row._asdict()
        f = np.array([row["f" + a] for a in ax])
        n = np.array([row["n" + a] for a in ax])
        p = np.array([row["c" + a] for a in ax])
        if d == 2:
            t = np.array([-n[1], n[0]])
            assert np.allclose(f, row["fn"] * n + row["ft"] * t, atol=1e-12 * W)
            ft = abs(row["ft"])
        else:
            tv = np.array([row["ft" + a] for a in ax])
            assert abs(tv @ n) <= 1e-12 * W
            assert np.allclose(f, row["fn"] * n + tv, atol=1e-12 * W)
            ft = np.linalg.norm(tv)
        assert row["fn"] >= 0.0
        assert ft <= mu * row["fn"] + 1e-13 * W
        gi = idx[row["i"]]
        targets = [(gi, -f)] + ([] if row["j"] == -1 else [(idx[row["j"]], f)])
        for g, fg in targets:
            lever = p - pk.centres[g]
            if pk.box is not None:  # minimum image along periodic axes
                for a, L in enumerate(pk.box):
                    if np.isfinite(L):
                        lever[a] -= L * np.round(lever[a] / L)
            force[g] += fg
            if d == 2:
                torque[g] += lever[0] * fg[1] - lever[1] * fg[0]
            else:
                torque[g] += np.cross(lever, fg)
    assert np.abs(force).max() <= tol * W, np.abs(force).max()
    if mu > 0:
        assert (np.abs(torque).max(axis=1) / pk.radii).max() <= tol * W
    return force, torque
