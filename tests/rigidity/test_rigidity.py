"""rigid_clusters on lattices with known answers, on measured frictional data (RigidLibrary
format), compiled against interpreted kernels, and bad input."""

import warnings

import numpy as np
import pandas as pd
import pytest

import granet as gn
from granet import _jit
from granet.rigidity import SLIDING_TOL, rigid_clusters
from granet.rigidity import _pebble


def lattice(kind, L, perm_seed=None):
    """Touching unit disks on a triangular (hexagonal packing) or square lattice."""
    i, j = np.meshgrid(np.arange(L), np.arange(L), indexing="ij")
    if kind == "hex":
        x = np.c_[2.0 * i.ravel() + (j.ravel() % 2), np.sqrt(3.0) * j.ravel()]
    else:
        x = np.c_[2.0 * i.ravel(), 2.0 * j.ravel()]
    d = np.linalg.norm(x[:, None] - x[None], axis=2)
    pairs = np.argwhere(np.triu(np.abs(d - 2.0) < 1e-9))
    n = len(x)
    perm = np.arange(n) if perm_seed is None else np.random.default_rng(perm_seed).permutation(n)
    inv = np.argsort(perm)
    pk = gn.Packing(x[perm], 1.0, ids=(np.arange(n) * 3 + 1)[perm])
    return pk, gn.Contacts(n, inv[pairs], packing=pk), pairs


@pytest.mark.parametrize("perm_seed", [None, 1])
def test_hexagonal_packing_is_rigid_and_square_lattice_floppy(perm_seed):
    pk, K, pairs = lattice("hex", 9, perm_seed)
    r = rigid_clusters(pk, K)
    n, m = pk.n, len(pairs)
    assert r.summary.clusters[0] == 1 and r.summary.largest_grains[0] == n
    assert (r.contacts.cluster == 0).all() and r.floppy_modes == 0
    assert r.redundant == m - (2 * n - 3)               # every bar beyond Laman's 2N - 3
    pk, K, pairs = lattice("square", 8, perm_seed)
    r = rigid_clusters(pk, K)
    assert r.summary.clusters[0] == 0 and (r.contacts.cluster == -1).all()
    assert r.floppy_modes == 2 * pk.n - len(pairs) - 3 and r.redundant == 0
    # frictional disks (all sticking, (3,3)): a square lattice of disks is rigid
    r = rigid_clusters(pk, K, game="(3,3)")
    assert r.summary.largest_grains[0] == pk.n and r.floppy_modes == 0


def test_floor_and_walls_as_bodies():
    """Two disks on the floor and one on them: a rigid triangle on two bars to the floor
    (a body) moves with one floppy mode (6 + 3 - 5 - 3); a third bar to the floor makes
    triangle and floor one cluster."""
    pk = gn.Packing([[0.0, 1.0], [2.0, 1.0], [1.0, 1.0 + np.sqrt(3)]], 1.0)
    K = gn.Contacts(3, [[0, 1], [0, 2], [1, 2]], packing=pk)
    r = rigid_clusters(pk, K, walls="floor")
    assert r.contacts.wall.tolist() == ["", "", "", "floor", "floor"]
    assert r.contacts.cluster.tolist() == [0, 0, 0, -1, -1] and r.clusters.walls.tolist() == [0]
    assert r.redundant == 0 and r.floppy_modes == 1
    r = rigid_clusters(pk, K, walls=pd.DataFrame({"i": [0, 1, 2], "wall": ["floor", "floor", "side"]}))
    assert r.floppy_modes == 12 - 6 - 3 and r.clusters.walls.tolist() == [0]   # a second body
    r = rigid_clusters(pk, K, walls=pd.DataFrame({"i": [0, 1, 2], "wall": "floor"}))
    assert (r.contacts.cluster == 0).all() and r.clusters.walls.tolist() == [1]
    assert r.redundant == 0 and r.floppy_modes == 0
    assert r.grains.grain.tolist() == [0, 1, 2]


def _henkes(realdata, perm_seed=None):
    d = realdata / "henkes-2d-frictional-shear-sim"
    g = gn.io.read_grains(d / "PosVel5000.dat")
    c = gn.io.read_contacts(d / "Contact5000.dat")
    if perm_seed is not None:
        g = g.sample(frac=1.0, random_state=perm_seed).reset_index(drop=True)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", gn.GranetWarning)
        pk, K, _ = gn.io.from_tables(g, c, images="keep")
    return pk, K, np.loadtxt(d / "Contact5000.dat")


@pytest.mark.realdata
def test_henkes_frictional_game_on_the_data_flags_and_on_mu(realdata):
    """The sheared frictional DEM packing (mu = 0.1, Parameters_final.dat): the game on the
    data's own sliding flags (fullmobi) and on |f_t| >= (1 - tol) mu f_n gives the same
    clusters, stable under the tolerance; every grain with contacts is in the largest one."""
    pk, K, raw = _henkes(realdata)
    r = rigid_clusters(pk, K)                             # fullmobi: the data's flags
    assert r.game == "(3,3)" and int(r.contacts.sliding.sum()) == int((raw[:, 4] != 0).sum())
    z = np.bincount(raw[:, :2].astype(int).ravel(), minlength=pk.n)
    ref = r.clusters.grains.tolist()
    assert ref[0] == int((z > 0).sum())
    for tol in (1e-4, SLIDING_TOL, 1e-2, 3e-2):
        rt = rigid_clusters(pk, K, mu=0.1, sliding_tol=tol)
        assert rt.clusters.grains.tolist() == ref
        assert rt.floppy_modes == r.floppy_modes == 3 * int((z == 0).sum())
        ft, fn = np.abs(raw[:, 6] + raw[:, 7]), raw[:, 5]
        assert int(rt.contacts.sliding.sum()) == int(np.sum(ft >= (1 - tol) * 0.1 * fn))
    # the counting: redundant = bonds - (3 N - floppy - 3)
    assert r.redundant == r.summary.bonds[0] - (3 * pk.n - r.floppy_modes - 3)
    pk2, K2, _ = _henkes(realdata, perm_seed=5)
    r2 = rigid_clusters(pk2, K2)
    assert r2.clusters.grains.tolist() == ref and r2.redundant == r.redundant
    ids = lambda res, p: {frozenset(np.asarray(p.ids)[g.grain]) for _, g in res.grains.groupby("cluster")}  # noqa: E731
    assert ids(r, pk) == ids(r2, pk2)


@pytest.mark.realdata
def test_photoelastic_frame_with_walls(realdata):
    """The photoelastic square cell (mu = 0.3, params.csv): four walls as bodies, the 16
    pulling rows sliding; cluster sizes stable under the sliding tolerance."""
    d = realdata / "photoelastic-square-2025"
    g = gn.io.read_grains(d / "particle_positions.txt")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", gn.GranetWarning)
        c = gn.io.read_contacts(d / "Adjacency_list.txt", grains=g)
        pk, K, _ = gn.io.from_tables(g, c, down=(0, 1))
    sizes = []
    for tol in (1e-4, SLIDING_TOL, 1e-2):
        with pytest.warns(gn.GranetWarning, match="no compressive normal force"):
            r = rigid_clusters(pk, K, mu=0.3, walls=c, sliding_tol=tol)
        sizes.append(r.clusters.grains.tolist())
        assert r.game == "(3,3)" and r.summary.bodies[0] == pk.n + 4
        assert (r.contacts.wall != "").sum() == 52
    assert sizes[0] == sizes[1] == sizes[2] and sizes[0][0] > pk.n / 2
    big = r.grains[r.grains.cluster == 0]
    assert len(big) == r.summary.largest_grains[0]
    cont = r.contacts[r.contacts.cluster == 0]
    assert len(cont) == r.summary.largest_contacts[0]
    assert set(big.grain) == set(cont.i) | set(cont.j[cont.j >= 0])


def test_compiled_kernel_equals_interpreted(monkeypatch):
    """The same game compiled and as plain Python, bit for bit, on a deposition."""
    pk, K = gn.generate.deposition(1500, dim=2, radii=(0.7, 1.0), seed=2)
    g = np.random.default_rng(0)
    K = gn.Contacts(pk.n, K.pairs, packing=pk,
                    attrs={"fn": np.ones(K.n_pairs), "ft": g.uniform(0, 0.6, K.n_pairs)})
    out = {}
    for how in ("interpreted", "compiled"):
        monkeypatch.setattr(_jit, "INTERPRET_SECONDS", 1e9 if how == "interpreted" else 0.0)
        for k in (_pebble.pebble_game,):
            monkeypatch.setattr(k, "ready", False)
            if how == "interpreted":
                monkeypatch.setattr(k, "dispatcher", None)
        out[how] = [rigid_clusters(pk, K, mu=m, walls="floor") for m in (None, 0.5)]
    for a, b in zip(out["interpreted"], out["compiled"]):
        pd.testing.assert_frame_equal(a.contacts, b.contacts)
        pd.testing.assert_frame_equal(a.summary, b.summary)
    assert out["compiled"][1].game == "(3,3)" and out["compiled"][0].game == "(2,3)"


def test_bad_input_and_degenerate_cases():
    pk = gn.Packing([[0.0, 0.0], [2.0, 0.0]], 1.0)
    K = gn.Contacts(2, [[0, 1]], packing=pk)
    with pytest.raises(gn.InputError, match="game"):
        rigid_clusters(pk, K, game="(4,4)")
    with pytest.raises(gn.InputError, match="mu"):
        rigid_clusters(pk, K, mu=-1)
    with pytest.raises(gn.InputError, match="measured contact forces"):
        rigid_clusters(pk, K, mu=0.5)
    with pytest.raises(gn.InputError, match="sliding_tol"):
        rigid_clusters(pk, K, sliding_tol=2)
    with pytest.raises(gn.InputError, match="walls"):
        rigid_clusters(pk, K, walls="ceiling")
    with pytest.raises(gn.InputError, match="Packing"):
        rigid_clusters(K, K)
    with pytest.raises(gn.InputError, match="rank"):
        rigid_clusters(pk, K, game="rank")
    r = rigid_clusters(pk, K)                        # a dimer: trivially rigid, no cluster
    assert r.summary.clusters[0] == 0 and r.floppy_modes == 0 and r.contacts.cluster.tolist() == [-1]
    empty = gn.Packing(np.zeros((0, 2)), np.zeros(0))
    r = rigid_clusters(empty, gn.Contacts(0, np.zeros((0, 2), int), packing=empty))
    assert len(r.contacts) == 0 and r.floppy_modes == 0 and r.summary.largest_grains[0] == 0
