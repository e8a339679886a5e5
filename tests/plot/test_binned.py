"""Pictures of many grains: binned maps above BIN_ABOVE, rasterised collections below."""

import matplotlib

matplotlib.use("Agg")
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.colors import to_rgba_array  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

import granet as gn  # noqa: E402
from granet.plot import _pictures  # noqa: E402


@pytest.fixture(scope="module")
def net():
    pk, K = gn.generate.deposition(400, seed=2, progress=False)
    p = np.random.default_rng(1).permutation(pk.n)   # ids randomly permuted
    pk = gn.Packing(pk.centres[p], pk.radii[p], box=pk.box, on_floor=pk.on_floor[p])
    K = gn.contacts(pk)
    T = gn.transmission(pk, K)
    return pk, gn.propagate(T), gn.layers(gn.navigation_map(pk, contacts=K), T)


def _ax():
    return Figure().add_subplot(1, 1, 1)


def test_small_pictures_are_rasterised_collections(net):
    pk, res, lay = net
    ax = gn.plot.force_chains(pk, res, ax=_ax())
    assert [c.get_rasterized() for c in ax.collections] == [True, True] and not ax.images
    ax = gn.plot.layers(pk, lay, ax=_ax())
    assert all(c.get_rasterized() for c in ax.collections)


def test_large_pictures_are_binned_maps(net, monkeypatch):
    pk, res, lay = net
    monkeypatch.setattr(_pictures, "BIN_ABOVE", 100)
    monkeypatch.setattr(_pictures, "BIN_PIXELS", 40)
    ax = gn.plot.force_chains(pk, res, ax=_ax())
    assert not ax.collections and len(ax.images) == 2
    img = np.ma.filled(ax.images[1].get_array(), np.nan)
    assert np.nanmax(img) == pytest.approx(float(np.max(res.forces)))
    ax = gn.plot.layers(pk, lay, ax=_ax())
    assert not ax.collections and len(ax.images) == 1
    ax.figure.canvas.draw()
    # independent check: the pixel of each grain alone in its pixel holds its colour
    xy, r = np.asarray(pk.centres), np.asarray(pk.radii)
    pix, shape, _ = _pictures._grid(xy, r)
    alone = np.flatnonzero(np.bincount(pix)[pix] == 1)
    L = lay.n_layers
    cm = matplotlib.colormaps["turbo"].resampled(max(L, 2))
    im = np.asarray(ax.images[0].get_array()).reshape(-1, 4)
    want = to_rgba_array(cm(np.asarray(lay.layer)[alone] / max(L - 1, 1)))
    np.testing.assert_allclose(im[pix[alone]], want, atol=1e-12)
    assert alone.size > 50
