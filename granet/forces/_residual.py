"""Per-grain force and torque imbalance of a force network."""

import numpy as np
import pandas as pd

from .._errors import InputError
from ._network import _cross, _loads, _wrap, wall_lever

__all__ = ["residual", "imbalance"]

_AXES = "xyz"


def imbalance(pk, i, j, f, lever_i, lever_j, load):
    """(N, D) net force and (N, R) net torque on each grain (private).

    ``f`` is the force by ``i`` on ``j`` (``j = -1``: a fixed body), applied
    at the contact point ``centre_i + lever_i = centre_j + lever_j``.
    """
    n, d = pk.n, pk.dim
    grain = j >= 0
    tq_j = _cross(lever_j, f)
    tq_i = -_cross(lever_i, f)
    force = np.array(load, float, copy=True)
    torque = np.zeros((n, tq_i.shape[1]))
    for k in range(d):
        force[:, k] += np.bincount(j[grain], f[grain, k], n) - np.bincount(i, f[:, k], n)
    for k in range(torque.shape[1]):
        torque[:, k] = np.bincount(j[grain], tq_j[grain, k], n) + np.bincount(i, tq_i[:, k], n)
    return force, torque


def residual(pk, K, F, loads=None):
    r"""Per-grain force and torque imbalance of a force network.

    For every grain, the sum of the forces of the contacts in ``F`` (each
    row: the force **by** ``i`` **on** ``j``, so grain ``j`` receives it and
    grain ``i`` its opposite), its weight :math:`w^0_i` along ``pk.down`` and
    the external ``loads``; and the sum of the contact torques about the
    centre (weights and loads act at the centre). A balanced network has
    zeros everywhere.

    Parameters
    ----------
    pk : Packing
    K : Contacts, GrainGraph or None
        The contact network ``F`` belongs to: every grain-grain row of ``F``
        must be a pair of ``K`` (an :class:`~granet.InputError` names the
        first that is not). ``None`` skips the check.
    F : DataFrame
        A force network in normal form: ``i``, ``j`` (external ids; ``-1``
        for a wall, optional ``wall`` names), ``fx fy [fz]``; per row, the
        contact point ``cx cy [cz]`` (any periodic image) or, where it is
        missing (NaN), the normal ``nx ny [nz]`` for wall rows. Without a
        contact point, that of a grain pair is on the line of centres at
        :math:`r_i - \delta/2` from centre ``i`` (δ the overlap). The lever
        of a wall row is :math:`r_i` along its normal (towards its contact
        point where the normal is missing), plus the part of its contact
        point's offset across the normal: the depth δ by which the grain is
        pressed into the wall does not shorten it, as in LAMMPS ``fix
        wall/gran`` (the version of tests/data/lammps) and the floor of
        :func:`solve`. The output of :func:`solve` and the normal-form
        contacts of a DEM dump qualify.
    loads : array_like, shape (N, D), optional
        External forces on the grains (at their centres).

    Returns
    -------
    DataFrame
        One row per grain in packing order: ``id``; the net force ``fx fy
        [fz]``; the net torque ``mz`` (2D) or ``mx my mz`` (3D); ``force``
        and ``moment`` (their norms); ``relative`` =
        max(force, moment / r) / max proper weight. ``attrs["max"]`` is the
        largest ``relative``.

    Examples
    --------
    A disk resting on the floor, carried by a floor force equal to its weight:

    >>> import pandas as pd, granet as gn
    >>> pk = gn.Packing([[0.0, 1.0]], 1.0, weights=[2.0])
    >>> F = pd.DataFrame({"i": [0], "j": [-1], "wall": ["floor"], "fx": [0.0], "fy": [-2.0],
    ...                   "nx": [0.0], "ny": [-1.0]})
    >>> gn.forces.residual(pk, None, F)[["fx", "fy", "mz"]].values.tolist()
    [[0.0, 0.0, 0.0]]
    """
    if not isinstance(F, pd.DataFrame):
        raise InputError(f"F must be a DataFrame of contact forces, got {type(F).__name__}")
    d = pk.dim
    fcols = ["f" + a for a in _AXES[:d]]
    miss = [c for c in ["i", "j"] + fcols if c not in F.columns]
    if miss:
        raise InputError(f"F lacks column(s) {miss} (has {list(F.columns)})")
    wall = F["j"].to_numpy() == -1
    if "wall" in F.columns:
        wall |= F["wall"].fillna("").astype(str).to_numpy() != ""
    i = pk.index(F["i"].to_numpy())
    j = np.full(len(F), -1, np.int64)
    if (~wall).any():
        j[~wall] = pk.index(F["j"].to_numpy()[~wall])
    f = F[fcols].to_numpy(float)
    if not np.isfinite(f).all():
        k = int(np.flatnonzero(~np.isfinite(f).all(axis=1))[0])
        raise InputError(f"F row {F.index[k]}: the force is not finite")
    if K is not None and (~wall).any():
        _check_in(K, i[~wall], j[~wall], F.index[~wall], pk)
    ccols = ["c" + a for a in _AXES[:d]]
    ncols = ["n" + a for a in _AXES[:d]]
    r = pk.radii
    pt = F[ccols].to_numpy(float) if all(c in F.columns for c in ccols) else np.full((len(F), d), np.nan)
    at = np.isfinite(pt).all(axis=1)              # rows with a contact point
    lever_i = np.zeros((len(F), d))
    lever_j = np.zeros((len(F), d))
    lever_i[at] = _wrap(pk, pt[at] - pk.centres[i[at]])
    g = at & ~wall
    lever_j[g] = _wrap(pk, pt[g] - pk.centres[j[g]])
    g = ~at & ~wall
    if g.any():
        br = pk.displacement(i[g], j[g])
        dist = np.linalg.norm(br, axis=1)
        arm = r[i[g]] - 0.5 * (r[i[g]] + r[j[g]] - dist)
        lever_i[g] = arm[:, None] * br / dist[:, None]
        lever_j[g] = lever_i[g] - br
    if wall.any():
        g = wall
        nw = F[ncols].to_numpy(float)[g] if all(c in F.columns for c in ncols) else np.full((g.sum(), d), np.nan)
        norm = np.linalg.norm(nw, axis=1)
        off = lever_i[g]
        own = ~(norm > 0) & at[g]                 # no normal: towards the contact point
        nw[own], norm[own] = off[own], np.linalg.norm(off[own], axis=1)
        if not np.all(norm > 0):
            k = int(np.flatnonzero(g)[np.flatnonzero(~(norm > 0))[0]])
            raise InputError(f"F row {F.index[k]}: a wall row without contact point {ccols} or normal {ncols}")
        lever_i[g] = wall_lever(r[i[g]], nw / norm[:, None], off)
    force, torque = imbalance(pk, i, j, f, lever_i, lever_j, _loads(pk, loads))
    out = {"id": np.asarray(pk.ids)}
    for k in range(d):
        out["f" + _AXES[k]] = force[:, k]
    for k, a in enumerate(["z"] if d == 2 else list("xyz")):
        out["m" + a] = torque[:, k]
    out["force"] = np.linalg.norm(force, axis=1)
    out["moment"] = np.linalg.norm(torque, axis=1)
    scale = float(pk.weights.max()) if pk.n and pk.weights.max() > 0 else 1.0
    out["relative"] = np.maximum(out["force"], out["moment"] / r) / scale
    res = pd.DataFrame(out)
    res.attrs["max"] = float(res["relative"].max()) if pk.n else 0.0
    return res


def _check_in(K, i, j, labels, pk):
    pairs = np.asarray(K.pairs, np.int64)
    n = np.int64(pk.n)
    have = np.sort(pairs[:, 0] * n + pairs[:, 1])
    key = np.minimum(i, j) * n + np.maximum(i, j)
    pos = np.clip(np.searchsorted(have, key), 0, max(have.size - 1, 0))
    ok = (have.size > 0) & (have[pos] == key) if have.size else np.zeros(key.size, bool)
    if not np.all(ok):
        k = int(np.flatnonzero(~ok)[0])
        raise InputError(f"F row {labels[k]}: grains {pk.ids[i[k]]!r} and {pk.ids[j[k]]!r} are not "
                         "a contact of K")
