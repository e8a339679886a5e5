"""granet's writers and readers give back what a Packing and its Contacts hold.

Every writer/reader pair (CSV, TSV, Parquet, GraphML, VTK) on every generator
(deposition 2D/3D periodic and with walls, image coordinates, the q-model,
layered networks) and on a LAMMPS frame with walls, with randomly permuted
ids: the packing, the contacts and the analysis read back (the path of
``granet analyze grains.csv contacts.csv``) equal the originals.
"""

import importlib.util
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import granet as gn
from granet import io as gio
from granet.cli._commands import _positions_layered
from granet.cli._inputs import read_packing

DATA = Path(__file__).resolve().parents[1] / "data" / "lammps" / "friction2d"
HAS_VTK = importlib.util.find_spec("vtkmodules") is not None
FORMATS = [".csv", ".tsv", ".parquet", ".graphml"] + ([".vtp"] if HAS_VTK else [])


def _permuted(pk, K, seed):
    """The same packing with random distinct ids (and K on it)."""
    ids = np.random.default_rng(seed).permutation(10 * pk.n)[: pk.n] + 3
    pk2 = pk.replace(ids=ids)
    return pk2, gn.Contacts(pk2.n, K.pairs, attrs=dict(K.attrs), packing=pk2,
                            wall_forces=getattr(K, "wall_forces", None))


def _normals(pk, pairs):
    d = pk.displacement(pairs[:, 0], pairs[:, 1])
    return d / np.linalg.norm(d, axis=1)[:, None]


def _stored(pk, T, p):
    """Contacts ``p`` of a generated transmission with its senders and fractions (as `granet generate`)."""
    n = np.int64(pk.n)
    s, t = np.asarray(T.senders), np.asarray(T.supporters)
    pos = np.searchsorted(p[:, 0].astype(np.int64) * n + p[:, 1],
                          np.minimum(s, t).astype(np.int64) * n + np.maximum(s, t))
    sender = np.full(len(p), -1, np.int64)
    q = np.zeros(len(p))
    sender[pos], q[pos] = s, np.asarray(T.fractions)
    return gn.Contacts(pk.n, p, attrs={"normal": _normals(pk, p), "sender": sender, "q": q}, packing=pk)


def _case(name):
    """(pk, K, forces, analyze options) of a named case, ids permuted."""
    opts = {}
    forces = None
    if name == "deposition-2d":
        pk, K = gn.generate.deposition(50, seed=3, width=12)
        opts = {"orientation": "supports"}
    elif name == "deposition-3d":
        pk, K = gn.generate.deposition(40, dim=3, seed=4, width=10)
        opts = {"orientation": "supports"}
    elif name == "deposition-walls":  # the floor pushes on the grains resting on it
        pk, K = gn.generate.deposition(50, seed=5, width=12, radii=(0.8, 1.2))
        wf = np.where(pk.on_floor[:, None], np.array([[0.25, 2.0]]), 0.0)
        K = gn.Contacts(pk.n, K.pairs, attrs=dict(K.attrs), packing=pk, wall_forces=wf)
        opts = {"orientation": "supports"}
    elif name == "image-coordinates":  # y grows downward
        pk0, K = gn.generate.deposition(50, seed=6, width=12)
        x = pk0.centres * [1.0, -1.0] + [0.0, 40.0]
        pk = gn.Packing(x, pk0.radii, box=pk0.box, down=(0, 1), on_floor=pk0.on_floor)
        K = gn.Contacts(pk.n, K.pairs, attrs={**K.attrs, "normal": _normals(pk, K.pairs)}, packing=pk)
        opts = {"orientation": "supports"}
    elif name == "qmodel":
        pk, T = gn.generate.qmodel(8, 5, seed=0)
        K = _stored(pk, T, T.contacts.pairs)
        opts = {"rule": "stored", "orientation": "supports"}
    elif name == "layered":
        T, layer = gn.generate.layered(2, 1, 4, 3, seed=0)
        pk = _positions_layered(T, layer)
        K = _stored(pk, T, T.contacts.pairs)
        opts = {"rule": "stored", "orientation": "supports"}
    elif name == "lammps-walls":
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", gn.GranetWarning)
            pk, K, forces = gio.from_tables(gio.read_grains(DATA / "grains.dump.gz"),
                                            gio.read_contacts(DATA / "contacts.dump.gz"))
    else:
        raise ValueError(name)
    pk, K = _permuted(pk, K, seed=len(name))
    return pk, K, forces, opts


def _write(tmp_path, ext, pk, K):
    if ext == ".graphml":
        gio.write_graphml(tmp_path / "pk.graphml", pk, K)
        return [tmp_path / "pk.graphml"]
    if ext == ".vtp":
        gio.write_vtp(tmp_path / "pk.vtp", *gio.to_tables(pk, K))
        return [tmp_path / "pk.vtp"]
    gio.write_grains(tmp_path / f"grains{ext}", pk)
    gio.write_contacts(tmp_path / f"contacts{ext}", K)
    return [tmp_path / f"grains{ext}", tmp_path / f"contacts{ext}"]


def _read(paths):
    with warnings.catch_warnings():
        warnings.simplefilter("error", gn.GranetWarning)  # nothing dropped, nothing guessed
        pk, K, forces, _ = read_packing(paths)
    return pk, K, forces


def assert_same_packing(a, b):
    for name in ("centres", "radii", "weights", "ids", "down", "on_floor"):
        x, y = getattr(a, name), getattr(b, name)
        assert x.dtype.kind == y.dtype.kind and np.array_equal(x, y), name
    assert (a.box is None and b.box is None) or np.array_equal(a.box, b.box)
    assert (a.floor, a.floor_policy, a._given) == (b.floor, b.floor_policy, b._given)


def assert_same_contacts(a, b):
    assert np.array_equal(a.pairs, b.pairs)
    keys = set(a.attrs) - {"row"}
    assert keys == set(b.attrs) - {"row"}
    for k in keys:
        x, y = np.asarray(a.attrs[k]), np.asarray(b.attrs[k])
        assert x.dtype.kind == y.dtype.kind and np.array_equal(x, y), k
    wa, wb = getattr(a, "wall_forces", None), getattr(b, "wall_forces", None)
    assert (wa is None and wb is None) or np.array_equal(wa, wb)


CASES = ["deposition-2d", "deposition-3d", "deposition-walls", "image-coordinates", "qmodel", "layered",
         "lammps-walls"]


@pytest.fixture(scope="module")
def cases():
    return {name: _case(name) for name in CASES}


@pytest.mark.parametrize("ext", FORMATS)
@pytest.mark.parametrize("name", CASES)
def test_packing_and_contacts_survive(tmp_path, cases, name, ext):
    pk, K, forces, _ = cases[name]
    pk2, K2, forces2 = _read(_write(tmp_path, ext, pk, K))
    assert_same_packing(pk2, pk)
    assert_same_contacts(K2, K)
    if forces is not None:
        assert np.array_equal(forces2, forces)


def _analyze(pk, K, forces, opts):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", gn.GranetWarning)  # degenerate layerings of tiny packings
        return gn.report.analyze(pk, K, forces=forces, n_boot=2, n_gof=2, fragility=False, seed=1,
                                 progress=False, **opts)


def _same_analysis(a, b):
    assert list(a.tables) == list(b.tables)
    for k in a.tables:
        pd.testing.assert_frame_equal(a.tables[k], b.tables[k], obj=k)


@pytest.mark.parametrize("name", [c for c in CASES if c != "lammps-walls"])  # 2100 grains: 40 s
def test_analysis_survives_csv(tmp_path, cases, name):
    pk, K, forces, opts = cases[name]
    pk2, K2, forces2 = _read(_write(tmp_path, ".csv", pk, K))
    _same_analysis(_analyze(pk2, K2, forces2, opts), _analyze(pk, K, forces, opts))


@pytest.mark.parametrize("ext", [e for e in FORMATS if e != ".csv"])
def test_analysis_survives_every_format(tmp_path, cases, ext):
    pk, K, forces, opts = cases["deposition-walls"]
    pk2, K2, forces2 = _read(_write(tmp_path, ext, pk, K))
    _same_analysis(_analyze(pk2, K2, forces2, opts), _analyze(pk, K, forces, opts))


def test_a_lost_box_is_named_with_its_period(tmp_path, cases):
    pk, K, _, _ = cases["deposition-2d"]
    grains, contacts = gio.to_tables(pk, K)
    grains.attrs.pop("periods")
    with pytest.warns(gn.GranetWarning, match=r"12 apart along x .*box=\[12\.0\] \(granet analyze: --box 12\)"):
        gio.from_tables(grains, contacts)
    pk3, K3, _, _ = cases["deposition-3d"]
    grains, contacts = gio.to_tables(pk3, K3)
    grains.attrs.pop("periods")
    with pytest.warns(gn.GranetWarning, match=r"--box 10,10\)"):
        gio.from_tables(grains, contacts)


def test_no_period_is_suggested_for_mistyped_ids():
    grains = pd.DataFrame({"id": [1, 2, 3], "x": [0.0, 2.0, 7.0], "y": [1.0, 1.0, 5.0], "r": 1.0})
    contacts = pd.DataFrame({"i": [1, 1], "j": [2, 3]})
    with pytest.warns(gn.GranetWarning, match="pass box= if they join periodic images") as rec:
        gio.from_tables(grains, contacts)
    assert "--box" not in str(rec[0].message)


@pytest.mark.skipif(not HAS_VTK, reason="needs the vtk extra")
def test_vtp_splits_contacts_at_the_periodic_side(tmp_path, cases):
    from vtkmodules.util import numpy_support as ns

    from granet.io.vtk import _load

    pk, K, _, _ = cases["deposition-2d"]
    p = gio.write_vtp(tmp_path / "pk.vtp", *gio.to_tables(pk, K))
    ds = _load(p)
    pts = ns.vtk_to_numpy(ds.GetPoints().GetData())[:, :2]
    conn = ns.vtk_to_numpy(ds.GetLines().GetConnectivityArray()).reshape(-1, 2)
    # independently: a contact crosses the side when its raw x offset is more than half the box
    raw = pk.centres[K.pairs[:, 1]] - pk.centres[K.pairs[:, 0]]
    cross = np.abs(raw[:, 0]) > 6.0
    assert cross.any()
    assert len(conn) == K.n_pairs + int(cross.sum())
    assert len(pts) == pk.n + 2 * int(cross.sum())
    seg = np.linalg.norm(pts[conn[:, 1]] - pts[conn[:, 0]], axis=1)
    touch = (pk.radii[K.pairs[:, 0]] + pk.radii[K.pairs[:, 1]]).max()
    assert seg.max() <= touch * (1 + 1e-9)  # no line spans the box
    first = conn[: K.n_pairs]
    img = pts[first[cross, 1]]  # the image of j beside i: x_i + minimum-image offset
    shift = np.round(raw[cross, 0] / 12.0) * 12.0
    np.testing.assert_allclose(img, pk.centres[K.pairs[cross, 1]] - np.column_stack([shift, 0 * shift]),
                               rtol=0, atol=1e-12)


def test_from_tables_turns_sender_ids_into_indices_with_permuted_ids(tmp_path):
    """write_contacts names senders by grain id; from_tables hands transmissions indices, so the
    supports orientation of a re-read packing with shuffled ids is the original one."""
    import granet as gn

    pk, K = gn.datasets.load("deposition-2d")
    g = np.random.default_rng(7)
    perm = g.permutation(pk.n)
    ids = g.choice(10**9, pk.n, replace=False)
    pk2 = gn.Packing(pk.centres[perm], pk.radii[perm], ids=ids, on_floor=pk.on_floor[perm], box=pk.box)
    inv = np.empty(pk.n, np.int64)
    inv[perm] = np.arange(pk.n)
    s = np.asarray(K.attrs["sender"])
    K2 = gn.Contacts(pk.n, inv[K.pairs], attrs={"sender": np.where(s >= 0, inv[np.maximum(s, 0)], -1)},
                     packing=pk2)
    gn.io.write_grains(tmp_path / "g.csv", pk2)
    gn.io.write_contacts(tmp_path / "c.csv", K2)
    pk3, K3, _ = gn.io.from_tables(gn.io.read_grains(tmp_path / "g.csv"), gn.io.read_contacts(tmp_path / "c.csv"))
    w = gn.propagate(gn.transmission(pk3, K3, orientation="supports")).weights
    w0 = gn.propagate(gn.transmission(pk, K, orientation="supports")).weights
    np.testing.assert_allclose(w, w0[perm], rtol=1e-12)
