"""The contact network of a force balance: grain and wall contacts with their frames and levers.

A contact ``c`` joins grain ``i[c]`` to grain ``j[c]`` or, when ``j[c] = -1``,
to a fixed body (a wall or the floor). Its unit normal points from ``i`` to
``j``; the force *by i on j* is ``fn·n + Σ_k ft_k·t_k`` with the tangent basis
``t`` (2D: ``t = (-n_y, n_x)``, the normal form's; 3D: two orthonormal vectors
with ``(n, t1, t2)`` right-handed). Levers are the vectors from each centre to
the contact point (granet's convention, as in LAMMPS ``pair granular``: the
point lies on the normal at distance ``r_i - δ/2`` from centre ``i``, δ the
overlap, negative for a gap); of a wall contact, the radius along the normal
(:func:`wall_lever`, as LAMMPS ``fix wall/gran``).
"""

import warnings
from dataclasses import dataclass

import numpy as np
import pandas as pd
import scipy.sparse as sp

from .._errors import GranetWarning, InputError
from ..io._api import FLOOR_WALLS, check_contacts

__all__ = ["ForceNetwork", "network"]

_AXES = "xyz"


@dataclass(frozen=True)
class ForceNetwork:
    """Contacts of a force balance (private): index arrays, frames and levers."""

    pk: object
    i: np.ndarray          # (M,) grain index
    j: np.ndarray          # (M,) grain index, -1 for a wall
    wall: np.ndarray       # (M,) wall name, "" for grain-grain
    normal: np.ndarray     # (M, D) unit, from i to j
    tangents: np.ndarray   # (M, D-1, D)
    lever_i: np.ndarray    # (M, D) contact point - centre i
    lever_j: np.ndarray    # (M, D) contact point - centre j (0 for walls)
    load: np.ndarray       # (N, D) weight along down plus external loads

    @property
    def m(self):
        return self.i.size

    @property
    def dim(self):
        return self.pk.dim

    @property
    def point(self):
        """(M, D) contact points in the frame of grain i."""
        return self.pk.centres[self.i] + self.lever_i

    def directions(self, friction):
        """(M, V, D): the force direction of each unknown (fn, then the tangential components)."""
        if not friction:
            return self.normal[:, None, :]
        return np.concatenate([self.normal[:, None, :], self.tangents], axis=1)

    def matrix(self, friction):
        """The equilibrium matrix A (rows: per grain D forces [+ torques], columns: unknowns).

        ``A @ x`` is the total contact force (and torque) on each grain, so
        balance is ``A x = -load``. Frictionless networks have no torque rows
        (central forces through the centres exert none).
        """
        d = self.dim
        nt = (1 if d == 2 else 3) if friction else 0
        nr = d + nt
        dirs = self.directions(friction)                    # (M, V, D)
        m, v = dirs.shape[:2]
        col = np.arange(m * v, dtype=np.int64).reshape(m, v)
        rows, cols, vals = [], [], []
        grain = ~(self.j < 0)
        for who, sign, lever, mask in ((self.j, 1.0, self.lever_j, grain),
                                       (self.i, -1.0, self.lever_i, np.ones(m, bool))):
            g = who[mask].astype(np.int64)
            dd = dirs[mask]
            r = g[:, None, None] * nr + np.arange(d)[None, None, :]
            rows.append(np.broadcast_to(r, dd.shape).ravel())
            cols.append(np.broadcast_to(col[mask][:, :, None], dd.shape).ravel())
            vals.append((sign * dd).ravel())
            if nt:
                tq = sign * _cross(lever[mask][:, None, :], dd)   # (m', V, nt)
                r = g[:, None, None] * nr + d + np.arange(nt)[None, None, :]
                rows.append(np.broadcast_to(r, tq.shape).ravel())
                cols.append(np.broadcast_to(col[mask][:, :, None], tq.shape).ravel())
                vals.append(tq.ravel())
        n = self.pk.n
        A = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                          shape=(n * nr, m * v))
        A.sum_duplicates()
        A.eliminate_zeros()  # e.g. the x row of a grain whose only contact is a flat floor: empty
        b = np.zeros((n, nr))
        b[:, :d] = -self.load
        return A, b.ravel(), nr

    def table(self, x, friction):
        """The per-contact DataFrame of a solution vector ``x`` (columns of :func:`solve`)."""
        d = self.dim
        ids = np.asarray(self.pk.ids)
        v = d if friction else 1
        x = np.asarray(x, float).reshape(self.m, v)
        fn = x[:, 0].copy()
        ftv = np.einsum("mk,mkd->md", x[:, 1:], self.tangents) if friction else np.zeros((self.m, d))
        f = fn[:, None] * self.normal + ftv
        jid = np.where(self.j < 0, -1, ids[np.maximum(self.j, 0)]) if self.m else np.zeros(0, int)
        cols = {"i": ids[self.i] if self.m else np.zeros(0, int), "j": jid, "wall": self.wall, "fn": fn}
        if d == 2:
            cols["ft"] = x[:, 1].copy() if friction else np.zeros(self.m)
        else:
            for k in range(d):
                cols["ft" + _AXES[k]] = ftv[:, k]
        for k in range(d):
            cols["f" + _AXES[k]] = f[:, k]
        for k in range(d):
            cols["n" + _AXES[k]] = self.normal[:, k]
        pt = self.point
        for k in range(d):
            cols["c" + _AXES[k]] = pt[:, k]
        return pd.DataFrame(cols)


def _cross(a, b):
    """Cross product; in 2D the scalar z component, shape (..., 1)."""
    if a.shape[-1] == 2:
        return (a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0])[..., None]
    return np.cross(a, b)


def tangent_basis(normal):
    """(M, D-1, D) orthonormal tangents of unit normals (2D: (-n_y, n_x); 3D: right-handed)."""
    n = np.asarray(normal, float)
    if n.shape[1] == 2:
        return np.stack([-n[:, 1], n[:, 0]], axis=1)[:, None, :]
    axis = np.argmin(np.abs(n), axis=1)
    e = np.zeros_like(n)
    e[np.arange(n.shape[0]), axis] = 1.0
    t1 = np.cross(n, e)
    t1 /= np.linalg.norm(t1, axis=1)[:, None]
    t2 = np.cross(n, t1)
    return np.stack([t1, t2], axis=1)


def _wrap(pk, v):
    """Minimum image of difference vectors along the periodic axes."""
    if pk.box is None:
        return v
    v = np.array(v, float)
    per = np.isfinite(pk.box)
    L = pk.box[per]
    h = v[:, :-1]
    h[:, per] -= L * np.round(h[:, per] / L)
    return v


def _loads(pk, loads):
    load = pk.weights[:, None] * pk.down[None, :]
    if loads is None:
        return load
    ext = np.asarray(loads, dtype=float)
    if ext.shape != load.shape or not np.all(np.isfinite(ext)):
        raise InputError(f"loads must be a finite array of shape {load.shape} (force on each grain "
                         f"at its centre), got shape {ext.shape}")
    return load + ext


def _wall_rows(pk, table, what):
    """Grain index, name, normal and lever of wall rows of a normal-form contacts table.

    The normal (from the grain towards the wall) is the row's ``nx ny [nz]``;
    where that is absent, the direction from the grain's centre to its
    contact point ``cx cy [cz]`` (exact for a smooth wall touching a round
    grain); failing that, ``pk.down`` for a wall named floor/bottom/base and
    the axis of an axis wall named ``xmin``, ``ymax``, ….
    """
    c = check_contacts(table)
    d = pk.dim
    idx = pk.index(c["i"].to_numpy())
    ncols, pcols = ["n" + a for a in _AXES[:d]], ["c" + a for a in _AXES[:d]]
    name = c["wall"].to_numpy(str) if "wall" in c.columns else np.full(len(c), "wall")
    name = np.where(name == "", "wall", name)
    n = c[ncols].to_numpy(float) if all(k in c.columns for k in ncols) else np.full((len(c), d), np.nan)
    point = c[pcols].to_numpy(float) if all(k in c.columns for k in pcols) else np.full((len(c), d), np.nan)
    has_point = np.isfinite(point).all(axis=1)
    lever = np.full((len(c), d), np.nan)
    lever[has_point] = _wrap(pk, point[has_point] - pk.centres[idx[has_point]])
    miss = ~np.isfinite(n).all(axis=1)
    n[miss] = lever[miss]                                   # NaN where there is no contact point
    lower = np.char.lower(name.astype(str))
    floor_ = miss & ~has_point & np.isin(lower, FLOOR_WALLS)
    n[floor_] = pk.down
    for k, a in enumerate(_AXES[:d]):
        for side, sign in (("min", -1.0), ("max", 1.0)):
            hit = miss & ~has_point & (lower == a + side)
            n[hit] = 0.0
            n[hit, k] = sign
    norm = np.linalg.norm(n, axis=1)
    bad = ~(norm > 0) | ~np.isfinite(norm)
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        raise InputError(f"{what}: wall contact of grain {c['i'].iloc[k]} (row {c.index[k]}, wall "
                         f"{name[k]!r}) has no valid normal: give {ncols} (from the grain towards the "
                         f"wall) or the contact point {pcols}")
    n = n / norm[:, None]
    lever = wall_lever(pk.radii[idx], n, np.where(has_point[:, None], lever, 0.0))
    return idx, name, n, lever


def wall_lever(r, n, offset):
    """Levers of wall contacts (private): the radius along the unit normal ``n`` plus the part
    of ``offset`` (contact point - centre, 0 where unknown) across it.

    A grain pressed into a wall by δ touches it at ``r - δ`` from its centre,
    but ``fix wall/gran`` of LAMMPS (29 Sep 2021; measured on
    tests/data/lammps) takes the wall's torque with the lever ``r`` along the
    normal, as the floor of :func:`solve` does: the dumped contact point on
    the plane gives the normal and the offset across it (a grain not centred
    over its contact), not the depth.
    """
    across = offset - np.einsum("md,md->m", offset, n)[:, None] * n
    return r[:, None] * n + across


#: A wall row whose normal is within this of ``down`` (1 - cos of the angle) is a flat floor.
FLAT = 1e-6


def floor_rows(pk, name, normal):
    """Wall rows that are the floor (private): named floor/bottom/base, or a plane under the
    grain perpendicular to ``down`` (its normal, from the grain towards the wall, is ``down``),
    as a DEM wall named by its fix id (``fix wall ... wall/gran ... zplane``)."""
    named = np.isin(np.char.lower(np.asarray(name, str)), FLOOR_WALLS)
    return named | (np.asarray(normal, float) @ np.asarray(pk.down, float) >= 1.0 - FLAT)


def network(pk, K, walls=None, floor=True, loads=None, skip_floor=()):
    """The :class:`ForceNetwork` of a packing and its contacts (private; see :func:`solve`)."""
    d = pk.dim
    wall_parts = []
    if isinstance(K, pd.DataFrame):
        c = check_contacts(K)
        is_wall = (c["j"].to_numpy() == -1)
        if "wall" in c.columns:
            is_wall |= c["wall"].to_numpy(str) != ""
        if is_wall.any():
            wall_parts.append(_wall_rows(pk, c[is_wall], "contacts"))
        cg = c[~is_wall]
        a, b = pk.index(cg["i"].to_numpy()), pk.index(cg["j"].to_numpy())
        ncols = ["n" + x for x in _AXES[:d]]
        given = cg[ncols].to_numpy(float) if all(k in cg.columns for k in ncols) else None
        pairs = np.column_stack([a, b]).astype(np.int64)
    else:
        pairs = np.asarray(getattr(K, "pairs", None) if K is not None else np.zeros((0, 2)), np.int64)
        if pairs.ndim != 2 or pairs.shape[1] != 2:
            raise InputError("K must be a Contacts (or GrainGraph) or a normal-form contacts DataFrame")
        if K is not None and getattr(K, "n_grains", pk.n) != pk.n:
            raise InputError(f"K has {K.n_grains} grains, the packing {pk.n}")
        given = None
        attrs = getattr(K, "attrs", {}) if K is not None else {}
        if "normal" in attrs and np.shape(attrs["normal"]) == (pairs.shape[0], d):
            given = np.asarray(attrs["normal"], float)
    if walls is not None:
        wall_parts.append(_wall_rows(pk, walls, "walls"))
    i, j = pairs[:, 0], pairs[:, 1]
    br = pk.displacement(i, j)
    dist = np.linalg.norm(br, axis=1)
    if np.any(dist == 0):
        k = int(np.flatnonzero(dist == 0)[0])
        raise InputError(f"grains {pk.ids[i[k]]!r} and {pk.ids[j[k]]!r} have the same centre")
    n = br / dist[:, None]
    if given is not None:
        gnorm = np.linalg.norm(given, axis=1)
        ok = np.isfinite(gnorm) & (gnorm > 0)
        n[ok] = given[ok] / gnorm[ok, None]
    r = pk.radii
    arm = r[i] - 0.5 * (r[i] + r[j] - dist)
    lev_i = arm[:, None] * n
    lev_j = lev_i - br
    names = [np.full(i.size, "", dtype=object)]
    gi, gj, normals, li, lj = [i], [j], [n], [lev_i], [lev_j]
    has_floor = np.zeros(pk.n, bool)
    floor_names = set()
    for idx, name, wn, wl in wall_parts:
        gi.append(idx)
        gj.append(np.full(idx.size, -1, np.int64))
        names.append(name.astype(object))
        normals.append(wn)
        li.append(wl)
        lj.append(np.zeros_like(wl))
        under = floor_rows(pk, name, wn)
        has_floor[idx[under]] = True
        floor_names.update(name[under].tolist())
    if floor and floor_names:  # a wall in the data is the floor: never a second one
        lost = np.asarray(pk.on_floor) & ~has_floor
        lost[np.asarray(skip_floor, np.int64)] = False
        if lost.any():
            warnings.warn(f"{int(lost.sum())} grain(s) with on_floor (ids "
                          f"{np.asarray(pk.ids)[lost][:10].tolist()}) touch none of the floor wall(s) "
                          f"{sorted(floor_names)} of the contacts: they get no floor contact (the "
                          "data's wall is the floor)", GranetWarning, stacklevel=4)
    elif floor:
        no = np.zeros(pk.n, bool)
        no[np.asarray(skip_floor, np.int64)] = True
        fl = np.flatnonzero(np.asarray(pk.on_floor) & ~no)
        down = np.broadcast_to(pk.down, (fl.size, d))
        gi.append(fl)
        gj.append(np.full(fl.size, -1, np.int64))
        names.append(np.full(fl.size, "floor", dtype=object))
        normals.append(np.array(down))
        li.append(r[fl][:, None] * down)
        lj.append(np.zeros((fl.size, d)))
    normal = np.concatenate(normals)
    return ForceNetwork(pk=pk, i=np.concatenate(gi).astype(np.int64),
                        j=np.concatenate(gj).astype(np.int64),
                        wall=np.concatenate(names).astype(str), normal=normal,
                        tangents=tangent_basis(normal) if normal.size else np.zeros((0, d - 1, d)),
                        lever_i=np.concatenate(li), lever_j=np.concatenate(lj),
                        load=_loads(pk, loads))
