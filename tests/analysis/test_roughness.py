"""Layer roughness: known widths, curvatures, exponents and correlations."""

import types

import numpy as np
import pytest

import granet as gn
import granet.analysis as ga
from granet import InputError


def hex_crystal_2d(m=12, rows=10, r=1.0):
    a = 2 * r
    pts = [(i * a + (j % 2) * r, r + j * a * np.sqrt(3) / 2) for j in range(rows) for i in range(m)]
    return gn.Packing(np.array(pts), r, box=[m * a])


def fcc_crystal_3d(m=6, n=6, layers=6, r=1.0):
    a = 2 * r
    shifts = [(0.0, 0.0), (a / 2, a * np.sqrt(3) / 6), (a, a * np.sqrt(3) / 3)]
    pts = []
    for k in range(layers):
        sx, sy = shifts[k % 3]
        for j in range(n):
            for i in range(m):
                pts.append((i * a + (j % 2) * a / 2 + sx, j * a * np.sqrt(3) / 2 + sy,
                            r + k * a * np.sqrt(2 / 3)))
    box = [m * a, n * a * np.sqrt(3) / 2]
    pts = np.array(pts)
    pts[:, 0] %= box[0]
    pts[:, 1] %= box[1]
    return gn.Packing(pts, r, box=box)


def pipeline(pk):
    K = gn.contacts(pk)
    C = gn.navigation_map(pk, contacts=K)
    T = gn.transmission(pk, K, rule="uniform")
    return gn.layers(C, T), T


@pytest.mark.parametrize("make", [hex_crystal_2d, fcc_crystal_3d])
def test_flat_crystal_has_zero_roughness(make):
    pk = make()
    lay, _ = pipeline(pk)
    t = ga.layer_roughness(lay)
    assert lay.n_layers >= 5
    assert np.allclose(t.width, 0.0, atol=1e-9)
    assert np.allclose(t.mean_abs_curvature.dropna(), 0.0, atol=1e-9)
    assert t.roughness_exponent.isna().all()
    prof = ga.layer_profiles(lay)
    for a, grp in prof.groupby("layer"):
        assert np.ptp(grp.height) < 1e-9


@pytest.mark.parametrize("amp,periods", [(0.3, 1), (2.0, 3), (1e-3, 5)])
def test_sinusoid_width_is_amplitude_over_sqrt2(amp, periods):
    x = (np.arange(240) + 0.5) / 240 * 10.0
    h = 7.0 + amp * np.sin(2 * np.pi * periods * x / 10.0)
    r = ga.surface_roughness(x, h, bin_width=10.0 / 240, box=[10.0]).iloc[0]
    assert r.width == pytest.approx(amp / np.sqrt(2), rel=1e-12)
    assert r.mean_height == pytest.approx(7.0)


def test_sinusoid_curvature_is_minus_k2_h():
    L, nb = 10.0, 200
    grid = ga.SurfaceGrid([0.0], [L], L / nb, [True])
    x = grid.centres
    k = 2 * np.pi * 2 / L
    h = np.sin(k * x[:, 0])
    hp, cnt = grid.profile(x, h)
    kap = grid.curvature(hp)
    dx = L / nb
    exact_discrete = -(2 - 2 * np.cos(k * dx)) / dx**2 * h
    assert np.allclose(kap, exact_discrete, atol=1e-9)
    assert np.allclose(kap, -k**2 * h, atol=k**2 * (k * dx) ** 2 / 12 * 1.01)
    # 3D: h = sin(kx) sin(ky), Laplacian -2k^2 h; mountains have negative curvature
    g2 = ga.SurfaceGrid([0.0, 0.0], [L, L], L / 100, [True, True])
    c = g2.centres
    h2 = np.sin(k * c[:, 0]) * np.sin(k * c[:, 1])
    hp2, _ = g2.profile(c, h2)
    kap2 = g2.curvature(hp2).ravel()
    assert np.corrcoef(kap2, h2)[0, 1] < -0.999
    assert np.allclose(kap2, -2 * k**2 * h2, atol=0.02 * k**2)
    # open edges and empty cells give NaN, never a wrong number
    g3 = ga.SurfaceGrid([0.0], [L], L / nb, [False])
    hp3, _ = g3.profile(x[5:], h[5:])
    k3 = g3.curvature(hp3)
    assert np.isnan(k3[:6]).all() and np.isnan(k3[-1]) and np.isfinite(k3[6:-1]).all()


def test_sinusoid_surface_in_3d_width():
    g = ga.SurfaceGrid([0.0, 0.0], [8.0, 8.0], 8.0 / 64, [True, True])
    c = g.centres
    h = 1.5 * np.sin(2 * np.pi * c[:, 0] / 8.0)
    r = ga.surface_roughness(c, h, bin_width=8.0 / 64, box=[8.0, 8.0]).iloc[0]
    assert r.width == pytest.approx(1.5 / np.sqrt(2), rel=1e-12)


def test_height_correlation_exact_and_random_walk_exponent():
    x = np.arange(128) + 0.5
    g = ga.height_correlation(x, 3.0 * x, bin_width=1.0)
    assert np.allclose(g.G, 3.0 * g.r) and g.pairs.iloc[0] == 127
    # periodic sinusoid: G(r)^2 = A^2 (1 - cos(k r))
    L = 64.0
    xs = (np.arange(256) + 0.5) * L / 256
    gs = ga.height_correlation(xs, np.sin(2 * np.pi * xs / L), bin_width=L / 256, box=[L])
    assert np.allclose(gs.G**2, 1 - np.cos(2 * np.pi * gs.r / L), atol=1e-9)
    # Brownian profiles: zeta = 1/2
    rs = np.random.default_rng(0)
    zs = [ga.surface_roughness(np.arange(4096.0), np.cumsum(rs.normal(size=4096)), bin_width=1.0,
                               r_max=64).roughness_exponent[0] for _ in range(10)]
    assert abs(np.mean(zs) - 0.5) < 0.05


@pytest.mark.parametrize("periodic", [False, True])
def test_structure_function_matches_brute_force_with_holes(periodic):
    rs = np.random.default_rng(4)
    g = ga.SurfaceGrid([0.0, 0.0], [12.0, 10.0], 1.0, [periodic, periodic])
    c = g.centres
    keep = rs.random(len(c)) < 0.8
    h = rs.normal(size=len(c))
    hp, _ = g.profile(c[keep], h[keep])
    sf = g.structure_function(hp)
    # brute force over all ordered pairs of occupied cells, same shells and limit
    cc, hh = c[keep], h[keep]
    d = cc[:, None, :] - cc[None, :, :]
    if periodic:
        d -= np.array([12.0, 10.0]) * np.round(d / np.array([12.0, 10.0]))
    r = np.sqrt((d**2).sum(-1))
    shell = np.rint(r).astype(int)
    ok = (shell > 0) & (r <= 5.0 + 1e-9)
    d2 = (hh[:, None] - hh[None, :]) ** 2
    num = np.bincount(shell[ok], weights=d2[ok])
    den = np.bincount(shell[ok])
    lag = np.flatnonzero(den)
    assert np.allclose(sf.r, lag)
    assert np.allclose(sf.G, np.sqrt(num[lag] / den[lag]))
    assert np.array_equal(sf.pairs, den[lag] // 2)


def test_persistence_length():
    k = np.arange(1, 10)
    assert ga.persistence_length(k, np.exp(-k / 3.0)) == pytest.approx(3.0)
    assert ga.persistence_length(k, np.ones(9)) == np.inf
    assert np.isnan(ga.persistence_length(k, -np.ones(9)))
    # only the leading positive run is used
    c = np.exp(-k / 2.0)
    c[4:] = [-0.1, 0.5, 0.5, 0.5, 0.5]
    assert ga.persistence_length(k, c) == pytest.approx(2.0)


def fake_layering(x, heights, n_plus=None, n_minus=None, box=None):
    """A Layering-like object: one grain per element, layers of grains at given heights."""
    L, m = heights.shape
    cx = np.tile(x, L)
    cy = heights.ravel()
    pk = gn.Packing(np.column_stack([cx, cy]), 0.5 * (x[1] - x[0]), box=box, floor=None)
    T = types.SimpleNamespace(packing=pk)
    n = L * m
    return types.SimpleNamespace(
        transmission=T, layer=np.repeat(np.arange(L), m), element=np.arange(n), n_layers=L,
        n_elements=n, element_layer=np.repeat(np.arange(L), m),
        n_plus=np.ones(n, int) if n_plus is None else n_plus,
        n_minus=np.ones(n, int) if n_minus is None else n_minus)


def test_layer_persistence_identical_vs_independent_layers():
    rs = np.random.default_rng(1)
    x = np.arange(64) + 0.5
    base = np.cumsum(rs.normal(size=64)) * 0.1
    same = np.array([10.0 * a + base for a in range(12)])
    lay = fake_layering(x, same, box=[64.0])
    t = ga.layer_persistence(lay, bin_width=1.0)
    assert np.allclose(t["corr"], 1.0) and t.attrs["persistence_length"] == np.inf
    indep = np.array([10.0 * a + 0.1 * rs.normal(size=64) for a in range(40)])
    t2 = ga.layer_persistence(fake_layering(x, indep, box=[64.0]), bin_width=1.0, max_k=5)
    assert np.all(np.abs(t2["corr"]) < 4 * t2.corr_se + 0.05)
    # AR(1) across layers: h_{a+1} = phi h_a + noise, corr(k) = phi^k, xi = -1/log(phi)
    phi, hs = 0.7, [rs.normal(size=256)]
    for _ in range(300):
        hs.append(phi * hs[-1] + np.sqrt(1 - phi**2) * rs.normal(size=256))
    hs = np.array([10.0 * a + 0.1 * h for a, h in enumerate(hs)])
    x2 = np.arange(256) + 0.5
    t3 = ga.layer_persistence(fake_layering(x2, hs, box=[256.0]), bin_width=1.0, max_k=4)
    assert np.allclose(t3["corr"], phi ** t3.k, atol=0.02)
    assert t3.attrs["persistence_length"] == pytest.approx(-1 / np.log(phi), rel=0.08)
    with pytest.raises(InputError):
        ga.layer_persistence(lay, quantity="colour")


@pytest.mark.parametrize("block", [512, 7])
def test_pair_correlations_match_corrcoef_per_pair(block):
    """The BLAS sums equal a plain per-pair Pearson coefficient over the common cells."""
    from granet.analysis._roughness import _pair_correlations

    rs = np.random.default_rng(5)
    L, C, max_k, min_cells = 40, 30, 9, 5
    X = 100.0 * np.arange(L)[:, None] + rs.normal(size=(L, C)).cumsum(axis=0) * 0.3
    X[rs.random((L, C)) < 0.3] = np.nan  # cells a layer does not reach
    X[3] = 7.0  # a flat layer: no variance, never counted
    X[11, :26] = np.nan  # too few common cells
    k, r = _pair_correlations(X, max_k, min_cells, block=block)
    got = {}
    for kk, rr in zip(k.tolist(), r.tolist()):
        got.setdefault(kk, []).append(rr)
    for kk in range(1, max_k + 1):
        ref = []
        for a in range(L - kk):
            ok = np.isfinite(X[a]) & np.isfinite(X[a + kk])
            if ok.sum() >= min_cells and a != 3 and a + kk != 3:
                ref.append(np.corrcoef(X[a, ok], X[a + kk, ok])[0, 1])
        assert np.allclose(sorted(got.get(kk, [])), sorted(ref), atol=1e-10)


def test_curvature_focalisation_detects_a_planted_relation():
    x = np.arange(64) + 0.5
    prof = np.sin(2 * np.pi * 4 * x / 64)
    heights = np.array([10.0 * a + prof for a in range(6)])
    kappa = np.tile(-prof, 6)  # curvature of a sinusoid is -k^2 h: sign of -prof
    # mountains (kappa < 0) focalise: n_minus > n_plus
    n_minus = np.where(kappa < 0, 3, 1)
    n_plus = np.where(kappa < 0, 1, 3)
    lay = fake_layering(x, heights, n_plus, n_minus, box=[64.0])
    r = ga.curvature_focalisation(lay, bin_width=1.0, n_perm=300, seed=0).iloc[0]
    assert r.sign == -1 and r.spearman < -0.8 and r.p_value < 0.01
    assert r.mean_log_focal_mountains == pytest.approx(np.log(3))
    assert r.mean_log_focal_valleys == pytest.approx(-np.log(3))
    # no relation: shuffled focalisation within layers, not significant
    rs = np.random.default_rng(0)
    lay2 = fake_layering(x, heights, rs.permutation(n_plus), rs.permutation(n_minus), box=[64.0])
    r2 = ga.curvature_focalisation(lay2, bin_width=1.0, n_perm=300, seed=0).iloc[0]
    assert r2.p_value > 0.01


def test_deposition_layers_are_rough_and_correlated():
    pk, K = gn.generate.deposition(1500, seed=3, radii=(0.9, 1.1))
    lay, _ = pipeline(pk)
    t = ga.layer_roughness(lay)
    inner = t[(t.layer > 0) & (t.layer < lay.n_layers - 3)]
    assert (inner.width > 0.1).all() and (inner.coverage > 0.5).all()
    p = ga.layer_persistence(lay, max_k=6)
    assert p["corr"].iloc[0] > 0.2  # neighbouring layers share their roughness
    assert p["corr"].iloc[0] > p["corr"].iloc[-1]


def test_bad_surfaces_are_refused():
    with pytest.raises(InputError, match="differ"):
        ga.surface_roughness([0.0, 1.0], [1.0])
    with pytest.raises(InputError, match="horizontal"):
        ga.surface_roughness(np.zeros((5, 3)), np.zeros(5))
    with pytest.raises(InputError, match="bin_width"):
        ga.SurfaceGrid([0.0], [1.0], 0.0, [False])
    T = gn.Transmission.from_arrays(3, [0, 1], [1, 2], [1.0, 1.0])
    lay = gn.layers(gn.Neighbours(3, [[0, 1], [1, 2]]), T, load_set=[0])
    with pytest.raises(InputError, match="packing"):
        ga.layer_roughness(lay)
    with pytest.raises(InputError, match="level"):
        ga.curvature_focalisation(lay, level="cluster")


def test_persistence_fit_range_and_uncertainty():
    # AR(1) correlations phi^k with known SEs: the interval covers the true xi, the range
    # stops where C is no longer significantly positive, and the fit column is NaN beyond
    k = np.arange(1, 31)
    phi = 0.6
    se = np.full(k.size, 0.01)
    g = np.random.default_rng(0)
    hits = 0
    for s in range(40):
        c = phi ** k + g.normal(0, 0.01, k.size)
        f = ga.persistence_fit(k, c, se)
        hits += f["xi_lo"] <= -1 / np.log(phi) <= f["xi_hi"]
        assert 5 <= f["k_fit_max"] <= 12            # phi^k > 2 * 0.01 up to k ~ 7.7
    assert hits >= 34
    # a plateau (C levels off at 0.55): xi far beyond the fitted range is flagged
    c = np.r_[0.9, 0.8, 0.7, np.full(17, 0.55)]
    f = ga.persistence_fit(np.arange(1, 21), c, k_max=5)
    assert f["k_fit_max"] == 5 and "exceeds the fitted range" in f["note"]
    assert ga.persistence_fit(k, -np.ones(30))["note"].startswith("no significantly positive")


def test_layer_persistence_has_no_extrapolated_fit():
    rs = np.random.default_rng(2)
    phi, hs = 0.7, [rs.normal(size=256)]
    for _ in range(120):
        hs.append(phi * hs[-1] + np.sqrt(1 - phi**2) * rs.normal(size=256))
    hs = np.array([10.0 * a + 0.1 * h for a, h in enumerate(hs)])
    t = ga.layer_persistence(fake_layering(np.arange(256) + 0.5, hs, box=[256.0]), bin_width=1.0)
    km = t.attrs["fit_k_max"]
    assert 3 <= km < t.k.max()
    assert t.fit[t.k <= km].notna().all() and t.fit[t.k > km].isna().all()
    assert t.attrs["persistence_lo"] < -1 / np.log(phi) < t.attrs["persistence_hi"]


def test_persistence_fit_reads_a_correlation_within_round_off_of_one_as_no_decay():
    # identical layers give C = 1 up to the summation order's last bits: no decay (inf),
    # whereas a real decay of length 1e6 (log C = -1e-6 per step) is still resolved
    k = np.arange(1, 6)
    noisy_one = 1.0 - np.array([1, 2, 0, 1, 0]) * np.finfo(float).eps / 2
    assert ga.persistence_fit(k, noisy_one)["xi"] == np.inf
    assert ga.persistence_fit(k, np.exp(-k / 1e6))["xi"] == pytest.approx(1e6, rel=1e-8)
