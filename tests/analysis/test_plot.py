"""Plot helpers return their Axes and refuse what they cannot draw."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import pytest  # noqa: E402

import granet as gn  # noqa: E402
import granet.analysis as ga  # noqa: E402
from granet import InputError  # noqa: E402


def test_plots_return_axes():
    pk, K = gn.generate.deposition(300, seed=1, radii=(0.9, 1.1))
    T = gn.transmission(pk, K)
    res = gn.propagate(T)
    lay = gn.layers(gn.navigation_map(pk, contacts=K), T)
    fig, ax = plt.subplots()
    assert ga.plot_weight_distribution(res.weights, lay, n_supports=2, ax=ax) is ax
    assert len(ax.lines) == 2
    ax2 = ga.plot_layer_profiles(lay)
    assert len(ax2.lines) == lay.n_layers
    ax3 = ga.plot_force_network(res)
    assert len(ax3.collections) == 2
    plt.close("all")


def test_plots_refuse_3d():
    pk, K = gn.generate.deposition(200, dim=3, seed=1)
    T = gn.transmission(pk, K)
    with pytest.raises(InputError, match="2D"):
        ga.plot_force_network(gn.propagate(T))
