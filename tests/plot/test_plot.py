"""Plot helpers: they draw what they claim (checked against hand-computed geometry and forces)."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import pytest  # noqa: E402

import granet as gn  # noqa: E402
import granet.plot as gp  # noqa: E402


def crystal(width=6, rows=5, r=1.0):
    """Triangular stack of equal disks, periodic sides: row k from the top carries k·w0 exactly."""
    i, j = np.meshgrid(np.arange(width), np.arange(rows), indexing="ij")
    x = (i + 0.5 * (j % 2)) * 2 * r
    y = r + j * r * np.sqrt(3)
    pk = gn.Packing(np.column_stack([x.ravel(), y.ravel()]), r, box=(2 * r * width,))
    return pk, j.ravel()


@pytest.fixture(autouse=True)
def _close():
    yield
    plt.close("all")


@pytest.fixture
def crystal_run():
    pk, row = crystal()
    K = gn.contacts(pk)
    T = gn.transmission(pk, K)
    res = gn.propagate(T)
    lay = gn.layers(gn.navigation_map(pk, contacts=K), T)
    return pk, row, T, res, lay


def test_force_chains_widths_and_colours_follow_the_force(crystal_run):
    pk, row, T, res, lay = crystal_run
    rows = row.max() + 1
    w0 = np.pi
    # independent: grain in row j (0 = bottom) carries (rows - j) w0; it passes half to each support
    expected_w = (rows - row) * w0
    np.testing.assert_allclose(res.weights, expected_w, rtol=1e-12)
    ax = gp.force_chains(pk, res, width=4.0)
    assert isinstance(ax, matplotlib.axes.Axes)
    lc = ax.collections[1]
    f = np.asarray(lc.get_array())
    expected_f = np.sort(expected_w[T.senders] / 2)
    np.testing.assert_allclose(np.sort(f), expected_f, rtol=1e-12)
    lw = np.asarray(lc.get_linewidths())
    np.testing.assert_allclose(lw, 0.2 + 4.0 * f / expected_f.max(), rtol=1e-12)
    assert np.all(np.diff(f) >= 0), "segments must be drawn lightest first"
    # every segment joins a sender's centre to its supporter (minimum image): length 2r
    seg = np.asarray(lc.get_segments())
    np.testing.assert_allclose(np.linalg.norm(seg[:, 1] - seg[:, 0], axis=1), 2.0, rtol=1e-9)
    assert np.all(seg[:, 1, 1] < seg[:, 0, 1]), "segments go down from sender to supporter"


def test_force_chains_min_force_drops_weak_segments(crystal_run):
    pk, row, T, res, lay = crystal_run
    ax = gp.force_chains(pk, res, min_force=0.5, colorbar=False)
    f = np.asarray(ax.collections[1].get_array())
    fmax = res.forces.max()
    assert f.size == int((res.forces >= 0.5 * fmax).sum()) and f.min() >= 0.5 * fmax


def test_disks_have_the_grain_radii_and_centres(crystal_run):
    pk, *_ = crystal_run
    ax = gp.grains(pk)
    coll = ax.collections[0]
    np.testing.assert_allclose(coll.get_offsets(), pk.centres)
    np.testing.assert_allclose(coll._widths * 2, 2 * pk.radii)  # half-widths stored


def test_layers_picture_colours_one_colour_per_layer(crystal_run):
    pk, row, T, res, lay = crystal_run
    ax = gp.layers(pk, lay)
    face = ax.collections[0].get_facecolors()
    layer = np.asarray(lay.layer)
    for a in np.unique(layer):
        cols = np.unique(face[layer == a].round(6), axis=0)
        assert len(cols) == 1
    assert len(np.unique(face.round(6), axis=0)) == lay.n_layers
    # elements outlined: one dark segment per transmission inside a layer
    inside = layer[T.senders] == layer[T.supporters]
    assert len(ax.collections[1].get_segments()) == int(inside.sum())


def test_three_d_slice_draws_exact_cross_sections():
    # two spheres of radius 1 at y = 0.5 and y = 3 (centred on y = 1.5 plane's far side)
    pk = gn.Packing([[0.0, 1.5, 1.0], [3.0, 0.7, 1.0], [0.0, 5.0, 3.0]], 1.0)
    shown, xy, r = gp.view(pk, "slice", axis=0, position=1.5)
    assert shown.tolist() == [0, 1]
    np.testing.assert_allclose(r, [1.0, np.sqrt(1 - 0.8**2)])
    np.testing.assert_allclose(xy, [[0.0, 1.0], [3.0, 1.0]])
    shown, xy, r = gp.view(pk, "projection", axis=1)
    np.testing.assert_allclose(xy, pk.centres[:, [1, 2]])
    with pytest.raises(gn.InputError):
        gp.view(pk, "sideways")


def test_three_d_slice_of_a_periodic_packing_wraps():
    pk = gn.Packing([[0.0, 9.8, 1.0], [2.0, 5.0, 1.0]], 1.0, box=(10.0, 10.0))
    shown, _, r = gp.view(pk, "slice", axis=0, position=0.3)  # 9.8 is 0.5 from 0.3 across the side
    assert shown.tolist() == [0]
    np.testing.assert_allclose(r, [np.sqrt(1 - 0.25)])


def test_three_d_force_chains_only_between_drawn_grains():
    pk, K = gn.generate.deposition(400, dim=3, seed=4)
    res = gn.propagate(gn.transmission(pk, K))
    ax = gp.force_chains(pk, res, colorbar=False)
    shown = set(gp.view(pk)[0].tolist())
    keep = [(a in shown and b in shown) for a, b in zip(res.transmission.senders,
                                                          res.transmission.supporters)]
    assert len(ax.collections[1].get_segments()) == sum(keep)


def test_weight_distribution_recovers_known_laws():
    g = np.random.default_rng(1)
    w = g.gamma(3.0, 1 / 3.0, 20000)
    ax = gp.weight_distribution(w, fits=("gamma", "exponential"), n_supports=3)
    assert abs(float(ax.fits["gamma"]["k"].iloc[0]) - 3.0) < 0.1
    # Gamma(3, 1/3) above v = 1: memoryless only approximately; the MLE decay is the mean excess
    v = w / w.mean()
    assert np.isclose(float(ax.fits["exponential"]["decay"].iloc[0]), (v[v > 1] - 1).mean())
    assert ax.get_yscale() == "log"
    # the histogram markers integrate to one
    x, y = ax.lines[0].get_data()
    dx = np.diff(x).min()
    assert abs((y * dx).sum() - 1) < 0.02
    with pytest.raises(gn.InputError):
        gp.weight_distribution(w, fits=("lognormal",))


def test_weight_distribution_normalises_per_layer():
    w = np.r_[np.full(50, 2.0), np.full(50, 10.0)]
    w[::7] *= 1.5
    lay = np.repeat([0, 1], 50)
    ax = gp.weight_distribution(w, lay, fits=(), logy=False)
    x, y = ax.lines[0].get_data()
    v = gn.analysis.normalised_weights(w, lay)
    assert x.min() >= v.min() - 1e-9 and x.max() <= v.max() + 1e-9


def test_stable_fit_is_drawn(crystal_run):
    g = np.random.default_rng(2)
    ax = gp.weight_distribution(g.gamma(2.0, 1.0, 2000), fits=("stable",))
    assert "stable" in ax.fits and len(ax.lines) == 2


def test_n_plus_minus_and_scaling_from_a_regular_layered_network():
    # regular layered network: n+ = 2 and n- = 1 everywhere but the edges of the stack
    T, layer = gn.generate.layered(2, 1, 4, 4, seed=0)
    lay = gn.layers(T.contacts, T, load_set=np.flatnonzero(layer == 0))
    ax = gp.n_plus_minus(lay)
    (a1, m1), (a2, m2) = ax.lines[0].get_data(), ax.lines[1].get_data()
    np.testing.assert_array_equal(a1, [0, 1, 2, 3])
    np.testing.assert_allclose(m1, [2, 2, 2, 0])   # n+ per layer, last layer on the floor
    np.testing.assert_allclose(m2, [0, 1, 1, 1])   # n-
    ax = gp.layer_scaling(lay, gamma=1.5)
    c = ax.lines[0].get_data()[1]
    s = ax.lines[1].get_data()[1]
    np.testing.assert_allclose(c, 2.0 ** np.arange(4))          # c_a = prod n+/n-
    np.testing.assert_allclose(s, 2.0 ** (-1.5 * np.arange(4)))  # sigma_a = prod n- (n+)^-gamma


def test_roughness_profiles_and_persistence():
    prof = pd.DataFrame({"layer": [0, 0, 0, 1, 1, 1], "x0": [0.5, 1.5, 2.5] * 2,
                         "height": [5.0, 6.0, 5.0, 2.0, 3.0, 2.0]})
    ax = gp.roughness_profiles(prof, centred=True)
    for line in ax.lines:
        np.testing.assert_allclose(line.get_ydata(), [-1 / 3, 2 / 3, -1 / 3])
    c = pd.DataFrame({"k": [1, 2, 3, 4], "corr": np.exp(-np.arange(1, 5) / 1.5),
                      "corr_se": 0.01})
    ax = gp.persistence(c)
    fit, = [ln for ln in ax.lines if ln.get_label().startswith("$e^")]
    k, y = fit.get_data()
    assert "1.50" in fit.get_label()
    np.testing.assert_allclose(y, np.exp(-k / 1.5), rtol=1e-9)
    with pytest.raises(gn.InputError):
        gp.roughness_profiles(pd.DataFrame({"layer": [0]}))


def test_roughness_profiles_from_a_layering(crystal_run):
    pk, row, T, res, lay = crystal_run
    ax = gp.roughness_profiles(lay)
    assert len(ax.lines) == lay.n_layers
    for line in ax.lines:   # flat crystal rows: each profile is one constant height
        assert np.ptp(line.get_ydata()) < 1e-9


def test_every_helper_draws_into_a_given_axes(crystal_run):
    pk, row, T, res, lay = crystal_run
    fig, axs = plt.subplots(2, 4)
    calls = [lambda ax: gp.grains(pk, ax=ax), lambda ax: gp.force_chains(pk, res, ax=ax),
             lambda ax: gp.layers(pk, lay, ax=ax), lambda ax: gp.n_plus_minus(lay, ax=ax),
             lambda ax: gp.layer_scaling(lay, ax=ax),
             lambda ax: gp.roughness_profiles(lay, ax=ax),
             lambda ax: gp.weight_distribution(np.random.default_rng(0).gamma(2, 1, 500), ax=ax,
                                               fits=("gamma",))]
    for f, ax in zip(calls, axs.ravel()):
        assert f(ax) is ax


def test_mismatched_inputs_are_refused(crystal_run):
    pk, row, T, res, lay = crystal_run
    other = gn.Packing([[0.0, 1.0]], 1.0)
    with pytest.raises(gn.InputError):
        gp.force_chains(other, res)
    with pytest.raises(gn.InputError):
        gp.layers(other, lay)


def test_location_matches_on_a_regular_layered_network():
    # regular network n+ = 3, n- = 2, unit proper weights: W_alpha = 1 + (2/3) W_(alpha-1)
    T, layer = gn.generate.layered(3, 2, 8, 4, seed=1)
    lay = gn.layers(T.contacts, T, load_set=np.flatnonzero(layer == 0))
    res = gn.propagate(T)
    ax = gp.location(lay, res)
    measured = ax.lines[0].get_ydata()
    predicted = ax.lines[1].get_ydata()
    expected = [1.0]
    for _ in range(3):
        expected.append(1 + expected[-1] * 2 / 3)
    np.testing.assert_allclose(measured, expected, rtol=1e-12)
    np.testing.assert_allclose(predicted, expected, rtol=1e-12)
    with pytest.raises(gn.InputError):
        gp.location(lay)
