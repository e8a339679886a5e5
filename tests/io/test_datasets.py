"""The bundled datasets: provenance (commands reproduce the files) and loading."""

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import granet as gn
import granet.datasets as ds
from granet.datasets._recipes import build


def test_names_info_and_default():
    assert ds.names() == ["bidisperse-2d", "deposition-2d", "deposition-3d", "qmodel-2d"]
    assert ds.DEFAULT == "deposition-2d"
    assert json.loads((ds.folder() / "manifest.json").read_text())["default"] == ds.DEFAULT
    with pytest.raises(gn.InputError, match="no dataset 'nope'"):
        ds.info("nope")


@pytest.mark.parametrize("name", ["bidisperse-2d", "deposition-2d", "deposition-3d", "qmodel-2d"])
def test_recorded_command_reproduces_the_stored_dataset(name):
    meta = ds.info(name)
    pk0, K0 = build(name)
    assert meta["command"] == ds.RECIPES[name]["command"] and str(meta["seed"]) in meta["command"]
    pk, K = ds.load(name)
    assert (pk.n, K.n_pairs, pk.dim) == (meta["n_grains"], meta["n_contacts"], meta["dim"])
    np.testing.assert_array_equal(pk.centres, pk0.centres)
    np.testing.assert_array_equal(pk.radii, pk0.radii)
    np.testing.assert_array_equal(pk.weights, pk0.weights)
    np.testing.assert_array_equal(pk.on_floor, pk0.on_floor)
    np.testing.assert_array_equal(pk.box, pk0.box)
    np.testing.assert_array_equal(K.pairs, K0.pairs)
    np.testing.assert_array_equal(K.attrs["sender"], K0.attrs["sender"])


def test_depositions_have_their_supports():
    for name, dim in (("deposition-2d", 2), ("bidisperse-2d", 2), ("deposition-3d", 3)):
        pk, K = ds.load(name)
        s = np.asarray(K.attrs["sender"])
        assert np.all((s == K.pairs[:, 0]) | (s == K.pairs[:, 1]))
        # every grain off the floor rests on exactly D supports, grains on the floor on none
        np.testing.assert_array_equal(np.bincount(s, minlength=pk.n), np.where(pk.on_floor, 0, dim))
        # the supports touch: the stored centres give the generator's own gaps (<= 1e-11) exactly
        d = np.linalg.norm(pk.displacement(K.pairs[:, 0], K.pairs[:, 1]), axis=1)
        np.testing.assert_allclose(d, pk.radii[K.pairs].sum(axis=1), rtol=0, atol=1e-10)
    pk, K = ds.load("bidisperse-2d")
    assert sorted(np.unique(pk.radii)) == [0.7, 1.0] and int((pk.radii == 1.0).sum()) == 1000


def test_qmodel_transmission_conserves_and_grows_linearly():
    pk, T = ds.transmission("qmodel-2d")
    res = gn.propagate(T)
    w = res.weights.reshape(64, 64)
    np.testing.assert_allclose(w.mean(axis=1), np.arange(1, 65), rtol=1e-12)  # <w> = depth exactly
    np.testing.assert_allclose(res.floor.sum(), 64 * 64, rtol=1e-12)
    with pytest.raises(gn.InputError, match="stores contacts only"):
        ds.transmission("deposition-2d")


def test_datasets_folder_override(tmp_path, monkeypatch):
    ds.make(tmp_path, which=["deposition-3d"])
    monkeypatch.setenv("GRANET_DATASETS", str(tmp_path))
    assert ds.folder() == tmp_path and ds.names() == ["deposition-3d"]
    made = tmp_path / "deposition-3d" / "grains.csv"
    shipped = Path(__file__).parents[2] / "datasets" / "deposition-3d" / "grains.csv"
    assert made.read_text() == shipped.read_text()  # byte for byte, periods line included
    assert made.read_text().startswith("# granet periods: ")
    assert gn.io.read_grains(made).attrs["periods"] == ds.info("deposition-3d")["box"]
    # byte equality is regression only; the made packing is also a valid deposition by itself:
    # D = 3 touching supports under every grain off the floor, none under floor grains
    pk, K = ds.load("deposition-3d")
    s = np.asarray(K.attrs["sender"])
    np.testing.assert_array_equal(np.bincount(s, minlength=pk.n), np.where(pk.on_floor, 0, 3))
    d = np.linalg.norm(pk.displacement(K.pairs[:, 0], K.pairs[:, 1]), axis=1)
    np.testing.assert_allclose(d, pk.radii[K.pairs].sum(axis=1), rtol=0, atol=1e-10)
    assert np.all((pk.centres[:, :2] >= 0) & (pk.centres[:, :2] < pk.box))
