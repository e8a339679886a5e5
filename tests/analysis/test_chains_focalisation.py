"""Force chains and focalisation on constructed networks with known answers."""

import numpy as np
import pytest
from scipy.stats import levy_stable

import granet as gn
import granet.analysis as ga
from granet import InputError

from chain_reference import assert_chains_match, local_strong, reference_chains


def regular_layered(sizes, n_plus, w0=None):
    """Layer nu-1 grain j sends 1/n+ to grains (j + k m/n+) mod m of layer nu (k < n+):
    every grain of layer nu then receives from exactly n- = m_{nu-1} n+ / m_nu grains."""
    start = np.r_[0, np.cumsum(sizes)]
    src, dst, q = [], [], []
    for nu in range(1, len(sizes)):
        m_up, m, npl = sizes[nu - 1], sizes[nu], n_plus[nu - 1]
        s = m // npl
        j = np.repeat(np.arange(m_up), npl)
        k = np.tile(np.arange(npl), m_up)
        src.append(start[nu - 1] + j)
        dst.append(start[nu] + (j + k * s) % m)
        q.append(np.full(j.size, 1.0 / npl))
    n = start[-1]
    on_floor = np.zeros(n, bool)
    on_floor[start[-2]:] = True
    src, dst = np.concatenate(src), np.concatenate(dst)
    T = gn.Transmission.from_arrays(n, src, dst, np.concatenate(q), w0=w0, on_floor=on_floor)
    C = gn.Neighbours(n, np.column_stack([src, dst]))
    lay = gn.layers(C, T, load_set=np.arange(sizes[0]))
    return T, lay


SIZES = [12, 8, 12, 6, 12, 12]
NPLUS = [2, 3, 1, 2, 2]


def test_regular_network_focalisation_classes_and_chain_products():
    T, lay = regular_layered(SIZES, NPLUS)
    res = gn.propagate(T)
    f = ga.focalisation(lay, res)
    assert list(lay.layer[np.r_[0, 12, 20, 32, 38, 50]]) == [0, 1, 2, 3, 4, 5]
    by_layer = f.groupby("layer").kind.unique().apply(list).to_dict()
    assert by_layer == {0: ["top"], 1: ["neutral"], 2: ["focalising"], 3: ["neutral"],
                        4: ["defocalising"], 5: ["bottom"]}
    nminus = {1: 3, 2: 2, 3: 2, 4: 1, 5: 2}
    for a, nm in nminus.items():
        assert (f[f.layer == a].n_minus == nm).all()
    # c along any chain equals the layer product c_alpha of the regular network
    c_alpha = lay.table().c.to_numpy()
    assert np.allclose(f.c_chain, c_alpha[f.layer])
    assert (f.chain_depth == f.layer).all()
    t = ga.focalisation_table(lay)
    assert t.layer_ratio.iloc[1:].tolist() == pytest.approx([3 / 2, 2 / 3, 2 / 1, 1 / 2, 2 / 2])
    assert t.focalising.iloc[2] == 1.0 and t.defocalising.iloc[4] == 1.0


def test_regular_network_location_is_conservation():
    T, lay = regular_layered(SIZES, NPLUS)
    c = ga.conservation_check(lay, gn.propagate(T))
    assert np.allclose(c.location, c.W_mean, rtol=1e-12) and c.location_equals_mean.all()
    assert np.abs(c.balance).max() < 1e-9


def test_stable_scale_recursion_first_layer():
    # i.i.d. stable proper weights on L0 (gamma 1.5, beta 1, c = 1), nothing below: each L1
    # element sums n- = 3 of them (n+ = 1): scale (3)^(1/1.5) = sigma_1^(1/gamma)
    m0 = 6000
    w0 = np.r_[levy_stable.rvs(1.5, 1.0, size=m0, random_state=1), np.zeros(m0 // 3)]
    T, lay = regular_layered([m0, m0 // 3], [1], w0=w0)
    p = ga.scale_recursion(lay, gn.propagate(T), gamma=1.5, n_boot=100, seed=0)
    assert p.sigma.iloc[1] == pytest.approx(3.0)
    assert p.scale_lo.iloc[1] < 3 ** (1 / 1.5) < p.scale_hi.iloc[1]
    assert p.gamma_lo.iloc[1] < 1.5 < p.gamma_hi.iloc[1]
    assert p.scale_recursion.iloc[1] == pytest.approx(3 ** (1 / 1.5), rel=0.06)
    assert p.attrs["holds"] == [0, 1]


def chain_lattice(width=20, depth=15, k=9, x0=7):
    """Staggered lattice, each grain passes 1/2 to (r+1, x) and (r+1, x+1); a path
    p_r = (r, x0 + r // 2 ...) of k grains with a heavy top, each passing everything to
    the next; the last path grain rests on the floor, so the chain has exactly k grains."""
    idx = np.arange(width * depth).reshape(depth, width)
    path = [idx[r, (x0 + r) % width] for r in range(k)]
    pset = set(path)
    src, dst, q = [], [], []
    for r in range(depth - 1):
        for x in range(width):
            j = idx[r, x]
            if j in pset:
                if r < k - 1:
                    src.append(j), dst.append(idx[r + 1, (x + 1) % width]), q.append(1.0)
                continue
            for dx in (0, 1):
                src.append(j), dst.append(idx[r + 1, (x + dx) % width]), q.append(0.5)
    n = width * depth
    w0 = np.ones(n)
    w0[path[0]] = 1000.0
    on_floor = np.zeros(n, bool)
    on_floor[idx[-1]] = True
    on_floor[path[-1]] = True
    T = gn.Transmission.from_arrays(n, src, dst, q, w0=w0, on_floor=on_floor)
    horiz = np.column_stack([idx.ravel(), np.roll(idx, -1, axis=1).ravel()])
    C = gn.Neighbours(n, np.vstack([np.column_stack([src, dst]), horiz]))
    lay = gn.layers(C, T, load_set=idx[0])
    return T, lay, path


@pytest.mark.parametrize("k", [2, 5, 9])
def test_constructed_chain_has_its_length(k):
    T, lay, path = chain_lattice(k=k)
    res = gn.propagate(T)
    # a threshold above every background force: the path is the only chain
    ch = ga.force_chains(res, lay, threshold=100.0)
    assert len(ch) == 1
    c = ch.iloc[0]
    assert (c.start, c.end, c.grains, c.layers) == (path[0], path[-1], k, k)
    members = np.flatnonzero(ch.attrs["grain_chain"] == 0)
    assert sorted(members) == sorted(path)
    s = ga.chain_statistics(res, lay, threshold=100.0).iloc[0]
    assert s.chains == 1 and s.mean_length == k and s.max_length == k
    assert s.merges == 0 and s.splits == 0
    d = ga.chain_length_distribution(res, lay, threshold=100.0)
    assert d.to_numpy().tolist() == [[k, 1.0, 1.0, 1.0]]
    # with the default (local) threshold the path is still one whole chain
    ch2 = ga.force_chains(res, lay)
    row = ch2.iloc[ch2.attrs["grain_chain"][path[0]]]
    assert (row.start, row.end, row.grains) == (path[0], path[-1], k)


def test_merges_splits_and_chain_continuation():
    # 0 -> 2 (strong), 1 -> 2 (strong, weaker), 2 -> 3, 2 -> 4 (both strong), 3 -> 5
    T = gn.Transmission.from_arrays(6, [0, 1, 2, 2, 3], [2, 2, 3, 4, 5], [1, 1, 0.6, 0.4, 1],
                                    w0=[10, 5, 1, 1, 1, 1], on_floor=[0, 0, 0, 0, 1, 1])
    res = gn.propagate(T)
    s = ga.chain_statistics(res, threshold=2.0).iloc[0]
    assert s.merges == 1 and s.splits == 1
    ch = ga.force_chains(res, threshold=2.0)
    # the strongest arrival (from 0) continues through 2 along its dominant edge to 3, 5
    # weights 10, 5, 16, 10.6, 7.4, 11.6: forces 10 (0->2), 5 (1->2), 9.6, 6.4 (2->3, 2->4),
    # 10.6 (3->5); the link 1->2 loses at grain 2, 2->4 is not 2's dominant edge: one chain
    assert ch[["start", "end", "grains", "links"]].to_numpy().tolist() == [[0, 5, 4, 3]]
    assert ch.mean_force.tolist() == pytest.approx([(10 + 9.6 + 10.6) / 3])
    assert ch.max_force.tolist() == pytest.approx([10.6])
    assert ch.attrs["grain_chain"].tolist() == [0, -1, 0, 0, -1, 0]
    assert ch.attrs["threshold"] == 2.0 and ch.attrs["reason"] == ""
    # no chain of 5 grains: an empty table that says so
    e = ga.force_chains(res, threshold=2.0, min_grains=5)
    assert len(e) == 0 and e.attrs["reason"] == "no chain has at least 5 grains"
    assert (e.attrs["grain_chain"] == -1).all()


def test_strong_edge_thresholds():
    T = gn.Transmission.from_arrays(3, [0, 0, 1], [1, 2, 2], [0.5, 0.5, 1.0])
    res = gn.propagate(T)
    assert ga.strong_edges(res, 0.4).tolist() == [True, True, True]
    assert ga.strong_edges(res, ("mean", 1.5)).tolist() == [False, False, True]
    assert ga.strong_edges(res, ("quantile", 0.5)).tolist() == [False, False, True]
    for bad in ("median", ("mode", 1), ("quantile", 2), object()):
        with pytest.raises(InputError):
            ga.strong_edges(res, bad)


def test_chain_directions_on_a_packing():
    pk, K = gn.generate.deposition(800, seed=2, radii=(0.9, 1.1))
    T = gn.transmission(pk, K)
    res = gn.propagate(T)
    ch = ga.force_chains(res)
    f, src, dst = np.asarray(res.forces), np.asarray(T.senders), np.asarray(T.supporters)
    strong = local_strong(f, np.asarray(T.levels)[src])     # the default: each DAG level's mean
    ref, gc = reference_chains(src, dst, f, strong, pk.n, pos=pk.centres, down=pk.down,
                               box=pk.box)
    assert len(ref) > 20
    assert_chains_match(ch, ref, gc, cols=("start", "end", "grains", "links", "mean_force",
                                          "max_force", "length", "extent", "angle"))
    assert np.isnan(ch.layers).all() and np.isnan(ch.attrs["threshold"])
    s = ga.chain_statistics(res).iloc[0]
    assert s.chains == len(ref) and s.strong_fraction == pytest.approx(strong.mean())
    assert s.load_fraction == pytest.approx(f[strong].sum() / f.sum())
    assert s.mean_length == pytest.approx(np.mean([r["links"] for r in ref]))
    assert s.merges == int((np.bincount(dst[strong], minlength=pk.n) > 1).sum())
    assert s.splits == int((np.bincount(src[strong], minlength=pk.n) > 1).sum())
    assert 0 < s.strong_fraction < 1 and s.load_fraction > s.strong_fraction


def test_peters_chains_find_a_loaded_column():
    # 5 x 5 square lattice of touching unit disks; column x = 2 carries vertical force 10
    xy = np.array([(2.0 * i, 2.0 * j) for j in range(5) for i in range(5)])
    pk = gn.Packing(xy + 1.0, 1.0)
    K0 = gn.contacts(pk)
    p = K0.pairs
    d = xy[p[:, 1]] - xy[p[:, 0]]
    u = d / np.linalg.norm(d, axis=1)[:, None]
    col = (xy[p[:, 0], 0] == 4.0) & (xy[p[:, 1], 0] == 4.0)
    mag = np.where(col, 10.0, 1.0)
    K = gn.Contacts(pk.n, p, attrs={"force": u * mag[:, None]}, packing=pk)
    df = ga.peters_chains(K)
    column = np.flatnonzero(xy[:, 0] == 4.0)
    assert df.attrs["chains"] == 1
    assert sorted(np.flatnonzero(df.chain == 0)) == sorted(column)
    assert (df.major_stress > 0).all()  # compression is positive
    with pytest.raises(InputError, match="force"):
        ga.peters_chains(K0)


@pytest.mark.filterwarnings("ignore:degenerate layering:granet.GranetWarning")
def test_three_dimensional_pipeline():
    pk, K = gn.generate.deposition(1500, dim=3, seed=4, radii=(0.9, 1.1))
    C = gn.navigation_map(pk, contacts=K)
    T = gn.transmission(pk, K, rule="random", seed=1)
    res = gn.propagate(T)
    lay = gn.layers(C, T)
    ch = ga.force_chains(res, lay)
    f, src, dst = np.asarray(res.forces), np.asarray(T.senders), np.asarray(T.supporters)
    layer = np.asarray(lay.layer)
    strong = local_strong(f, layer[src])                 # with a layering: each layer's mean
    ref, gc = reference_chains(src, dst, f, strong, pk.n, pos=pk.centres, down=pk.down,
                               box=pk.box, layer=layer)
    assert len(ref) > 20
    assert_chains_match(ch, ref, gc, cols=("start", "end", "grains", "layers", "mean_force",
                                          "max_force", "length", "extent", "angle"))
    f = ga.focalisation(lay, res)
    assert len(f) == lay.n_elements and np.isfinite(f.c_chain).all()
    t = ga.layer_roughness(lay)
    assert (t.width.iloc[1:-2] > 0).all()
    r = ga.curvature_focalisation(lay, n_perm=200, seed=0).iloc[0]
    half = np.arctanh([r.spearman_hi, r.spearman]) - np.arctanh([r.spearman, r.spearman_lo])
    assert half == pytest.approx([1.96 * np.sqrt(1.06 / (r.units - 3))] * 2, rel=1e-3)
    assert (r.p_value * 201) == pytest.approx(round(r.p_value * 201))   # (1 + hits) / (n_perm + 1)
    lc = ga.load_concentration(res.weights, lay)
    w = np.asarray(res.weights)
    for a in (0, lay.n_layers // 2, lay.n_layers - 1):
        x = w[layer == a]
        row = lc[lc.layer == a].iloc[0]
        assert row.n_grains == x.size
        assert row.participation == pytest.approx(x.sum() ** 2 / (x.size * (x**2).sum()))


from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10**6), width=st.integers(3, 12), depth=st.integers(2, 10))
def test_chains_equal_the_reference_on_random_lattices(seed, width, depth):
    g = np.random.default_rng(seed)
    pk, T = gn.generate.qmodel(width, depth, supports=2, seed=seed, w0=g.exponential(1.0, width * depth))
    res = gn.propagate(T)
    f, src, dst = np.asarray(res.forces), np.asarray(T.senders), np.asarray(T.supporters)
    links = []
    for thr in np.quantile(f, [0.0, 0.3, 0.6, 0.9]):
        for min_grains in (3, 2):
            ch = ga.force_chains(res, threshold=float(thr) - 1e-12, min_grains=min_grains)
            ref, gc = reference_chains(src, dst, f, f > thr - 1e-12, T.n_grains, min_grains=min_grains)
            assert_chains_match(ch, ref, gc)
        links.append(int(ch.links.sum()))
    assert links == sorted(links, reverse=True)            # stricter threshold, fewer links


# -- the strong-force threshold: local by default, global (Radjai et al. 1998) on request --

def test_local_threshold_gives_a_depth_independent_strong_fraction():
    # uniform-depth q-model: the mean weight grows linearly with depth, so a global
    # mean makes "strong" mean "deep"; the per-layer mean does not drift
    pk, T = gn.generate.qmodel(64, 60, seed=1)
    res = gn.propagate(T)
    loc = ga.strong_fraction_by_depth(res, threshold="local", bins=5).strong_fraction
    glo = ga.strong_fraction_by_depth(res, threshold="mean", bins=5).strong_fraction
    assert loc.max() - loc.min() < 0.08 and (loc > 0.3).all() and (loc < 0.5).all()
    assert glo.iloc[0] < 0.05 and glo.iloc[-1] - glo.iloc[0] > 0.5
    # with the rows as layers the same holds (layering defines the local groups)
    lay_rows = np.asarray(T.levels)
    local = ga.strong_edges(res)
    f, s = np.asarray(res.forces), np.asarray(T.senders)
    for row in (0, 30, 58):
        e = lay_rows[s] == row
        assert np.array_equal(local[e], f[e] > f[e].mean())


def test_local_threshold_uses_the_layers_when_given():
    T, lay, path = chain_lattice(k=5)
    res = gn.propagate(T)
    f, s = np.asarray(res.forces), np.asarray(T.senders)
    strong = ga.strong_edges(res, layering=lay)
    layer = np.asarray(lay.layer)[s]
    for a in np.unique(layer):
        e = layer == a
        assert np.array_equal(strong[e], f[e] > f[e].mean())
    assert np.array_equal(ga.strong_edges(res, ("local", 2.0), lay),
                          f > 2 * np.bincount(layer, f)[layer] / np.bincount(layer)[layer])


def test_no_strong_edge_gives_an_empty_result_with_a_reason():
    T = gn.Transmission.from_arrays(3, [0, 0], [1, 2], [0.5, 0.5], on_floor=[0, 1, 1])
    res = gn.propagate(T)                      # two equal forces: nothing exceeds the mean
    for thr in ("local", "mean"):
        ch = ga.force_chains(res, threshold=thr)
        assert len(ch) == 0 and "no transmission is strong" in ch.attrs["reason"]
        assert (ch.attrs["grain_chain"] == -1).all() and "chain" in ch.columns
        s = ga.chain_statistics(res, threshold=thr).iloc[0]
        assert s.chains == 0 and np.isnan(s.mean_length) and s.strong_fraction == 0
        assert "no transmission is strong" in s.reason
        d = ga.chain_length_distribution(res, threshold=thr)
        assert len(d) == 0 and d.attrs["reason"]


def test_curvature_focalisation_over_bin_widths_and_no_grain_level():
    pk, K = gn.generate.deposition(1500, width=120.0, seed=3)
    lay = gn.layers(gn.navigation_map(pk, contacts=K, progress=False), gn.transmission(pk, K))
    t = ga.curvature_focalisation(lay, bin_width=[2.0, 12.0, 48.0], n_perm=100, seed=0)
    assert t.bin_width.tolist() == [2.0, 12.0, 48.0] and (t.units > 300).all()
    n = t.units.to_numpy()
    half = np.arctanh(t.spearman_hi) - np.arctanh(t.spearman)
    assert np.allclose(half, 1.96 * np.sqrt(1.06 / (n - 3)), rtol=1e-3)   # Fieller et al. (1957)
    with pytest.raises(InputError, match="binning"):
        ga.curvature_focalisation(lay, level="grain")
