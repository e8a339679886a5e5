"""Force-chain statistics, length distributions, depth profiles and Peters chains against values
computed by hand or loop by loop (tests/chain_reference.py), on small constructed networks and on a
deposition whose layers differ from the DAG levels."""

import math
import warnings
from collections import Counter

import numpy as np
import pytest
from chain_reference import local_strong, reference_chains

import granet as gn
import granet.analysis as ga
from granet import InputError


@pytest.fixture(scope="module")
def pile():
    pk, K = gn.generate.deposition(150, seed=2, radii=(0.9, 1.1))
    T = gn.transmission(pk, K)
    with warnings.catch_warnings():  # 3 of its 12 layers are thin: the layering says so
        warnings.filterwarnings("ignore", "degenerate layering", gn.GranetWarning)
        lay = gn.layers(gn.navigation_map(pk, contacts=K, progress=False), T)
    # the local threshold's groups must differ between layers and levels for the tests to bite
    assert (np.asarray(lay.layer) != np.asarray(T.levels)).sum() > 50
    return pk, T, lay, gn.propagate(T)


def _angles(pk, src, dst):
    """Degrees between each edge's minimum-image centre-to-centre vector and gravity, one by one."""
    out = []
    for s, d in zip(src, dst):
        v = pk.centres[d] - pk.centres[s]
        for a, period in enumerate(pk.box if pk.box is not None else []):
            if math.isfinite(period):
                v[a] -= period * round(v[a] / period)
        out.append(math.degrees(math.acos(min(1.0, max(-1.0, float(v @ pk.down) / math.hypot(*v))))))
    return np.array(out)


@pytest.mark.parametrize("with_layers", [False, True])
def test_chain_statistics_equal_independent_values(pile, with_layers):
    pk, T, lay, res = pile
    f, src, dst = np.asarray(res.forces), np.asarray(T.senders), np.asarray(T.supporters)
    groups = np.asarray(lay.layer if with_layers else T.levels)[src]
    strong = local_strong(f, groups)
    L = lay if with_layers else None
    assert np.array_equal(ga.strong_edges(res, layering=L), strong)
    ref, gc = reference_chains(src, dst, f, strong, pk.n, layer=np.asarray(lay.layer) if with_layers else None,
                               min_grains=3)
    lengths = np.array([r["layers"] if with_layers else r["links"] for r in ref], float)
    assert len(ref) >= 5 and lengths.mean() > 2
    s = ga.chain_statistics(res, L, min_grains=3).iloc[0]
    ang = _angles(pk, src[strong], dst[strong])
    mean_angle = np.sum(ang * f[strong]) / f[strong].sum()
    assert s.chains == len(ref)
    assert s.strong_fraction == pytest.approx(strong.sum() / strong.size)
    assert s.load_fraction == pytest.approx(f[strong].sum() / f.sum())
    assert s.chain_grain_fraction == pytest.approx((gc >= 0).sum() / pk.n)
    assert s.mean_length == pytest.approx(lengths.mean()) and s.max_length == lengths.max()
    assert s.persistence_length == pytest.approx(-1 / math.log(1 - 1 / lengths.mean()))
    assert s.mean_angle == pytest.approx(mean_angle)
    assert s.std_angle == pytest.approx(math.sqrt(np.sum((ang - mean_angle) ** 2 * f[strong]) / f[strong].sum()))
    assert s.merges == sum(1 for c in Counter(dst[strong].tolist()).values() if c >= 2)
    assert s.splits == sum(1 for c in Counter(src[strong].tolist()).values() if c >= 2)
    assert s.threshold_kind == "local mean ×1" and np.isnan(s.threshold) and s.reason == ""


def _chains_of(links, n):
    """A transmission whose edges are the given chains' links (q = 1, w0 = 1)."""
    src = [a for c in links for a in c[:-1]]
    dst = [b for c in links for b in c[1:]]
    on_floor = np.zeros(n, bool)
    on_floor[[c[-1] for c in links]] = True
    return gn.propagate(gn.Transmission.from_arrays(n, src, dst, np.ones(len(src)), on_floor=on_floor))


def test_persistence_length_of_short_chains():
    # chains of 1 and 2 links: mean 1.5 links, xi = -1/ln(1 - 1/1.5) = 1/ln 3
    s = ga.chain_statistics(_chains_of([[0, 1], [2, 3, 4]], 5), threshold=0.0).iloc[0]
    assert (s.chains, s.mean_length, s.max_length) == (2, 1.5, 2.0)
    assert s.persistence_length == pytest.approx(1 / math.log(3))
    assert s.chain_grain_fraction == 1.0 and s.strong_fraction == 1.0 and s.load_fraction == 1.0
    # only single links: mean 1, and the geometric law degenerates to xi = 0
    s1 = ga.chain_statistics(_chains_of([[0, 1], [2, 3]], 4), threshold=0.0).iloc[0]
    assert (s1.chains, s1.mean_length, s1.persistence_length) == (2, 1.0, 0.0)
    # no packing: no angles
    assert np.isnan(s1.mean_angle) and np.isnan(s1.std_angle)
    # min_grains=3 keeps only the 2-link chain
    s3 = ga.chain_statistics(_chains_of([[0, 1], [2, 3, 4]], 5), threshold=0.0, min_grains=3).iloc[0]
    assert (s3.chains, s3.mean_length) == (1, 2.0) and s3.chain_grain_fraction == pytest.approx(3 / 5)
    # a total force below 1 still gives the load fraction
    light = gn.propagate(gn.Transmission.from_arrays(3, [0, 0], [1, 2], [0.8, 0.2], w0=[0.5, 0, 0],
                                                     on_floor=[0, 1, 1]))
    sl = ga.chain_statistics(light, threshold="mean").iloc[0]     # forces 0.4, 0.1, mean 0.25
    assert sl.load_fraction == pytest.approx(0.8) and sl.strong_fraction == 0.5 and sl.chains == 1
    assert sl.threshold == pytest.approx(0.25) and sl.threshold_kind == "global mean ×1"
    # no chain: NaN lengths
    e = ga.chain_statistics(light, threshold=1.0).iloc[0]
    assert e.chains == 0 and np.isnan(e.persistence_length) and np.isnan(e.max_length)
    assert e.chain_grain_fraction == 0.0 and e.load_fraction == 0.0


def test_chain_length_distribution_counts_links_without_layers():
    res = _chains_of([[0, 1], [2, 3], [4, 5, 6]], 7)
    d = ga.chain_length_distribution(res, threshold=0.0)
    assert d.to_numpy().tolist() == [[1.0, 2.0, 2 / 3, 1.0], [2.0, 1.0, 1 / 3, 1 / 3]]
    d3 = ga.chain_length_distribution(res, threshold=0.0, min_grains=3)
    assert d3.to_numpy().tolist() == [[2.0, 1.0, 1.0, 1.0]] and d3.attrs["reason"] == ""


def _profile_network():
    # forces 1, 3 from level 0 (mean 2: only the 3 is strong), 2 and 2 from level 1 (equal to
    # their mean: not strong), 2 from level 2 (alone: not strong)
    return gn.propagate(gn.Transmission.from_arrays(
        6, [0, 1, 2, 2, 3], [2, 2, 3, 5, 4], [1, 1, 0.5, 0.5, 1], w0=[1, 3, 0, 0, 0, 0],
        on_floor=[0, 0, 0, 0, 1, 1]))


def test_strong_fraction_by_depth_on_a_hand_built_network():
    res = _profile_network()
    assert np.asarray(res.transmission.levels)[[0, 1, 2, 3]].tolist() == [0, 0, 1, 2]
    assert ga.strong_edges(res).tolist() == [False, True, False, False, False]
    t = ga.strong_fraction_by_depth(res, bins=3)
    assert t[["depth_lo", "depth_hi", "edges"]].to_numpy().tolist() == [[0, 0, 2], [1, 1, 2], [2, 2, 1]]
    assert t.strong_fraction.tolist() == [0.5, 0.0, 0.0]
    t2 = ga.strong_fraction_by_depth(res, bins=2)
    assert t2[["depth_lo", "depth_hi", "edges"]].to_numpy().tolist() == [[0, 1, 4], [2, 2, 1]]
    assert t2.strong_fraction.tolist() == [0.25, 0.0]
    # the default 5 bins over 3 depths: bins 2 and 4 are empty (NaN fraction)
    t5 = ga.strong_fraction_by_depth(res)
    assert t5.bin.tolist() == [0, 1, 2, 3, 4] and t5.edges.tolist() == [2, 2, 0, 1, 0]
    assert t5.depth_lo.tolist() == [0, 1, 2, 2, 3] and t5.depth_hi.tolist() == [0, 1, 1, 2, 2]
    assert np.array_equal(t5.strong_fraction.to_numpy(), [0.5, 0.0, np.nan, 0.0, np.nan], equal_nan=True)


def test_strong_fraction_by_depth_without_edges():
    res = gn.propagate(gn.Transmission.from_arrays(2, [], [], [], on_floor=[1, 1]))
    t = ga.strong_fraction_by_depth(res, bins=2)
    assert t[["depth_lo", "depth_hi", "edges"]].to_numpy().tolist() == [[0, 0, 0], [1, 0, 0]]
    assert t.strong_fraction.isna().all()


def test_strong_fraction_by_depth_uses_the_layers(pile):
    pk, T, lay, res = pile
    f, src = np.asarray(res.forces), np.asarray(T.senders)
    d = np.asarray(lay.layer)[src]
    strong = local_strong(f, d)
    lo, hi = d[d >= 0].min(), d[d >= 0].max()
    assert lo == 0
    t = ga.strong_fraction_by_depth(res, lay, bins=4)
    for b, row in t.iterrows():
        e = (d >= row.depth_lo) & (d <= row.depth_hi)
        assert row.edges == e.sum() and row.strong_fraction == pytest.approx(strong[e].mean())
    assert t.depth_lo.iloc[0] == 0 and t.depth_hi.iloc[-1] == hi and t.edges.sum() == (d >= 0).sum()


def test_empty_chains_table_has_typed_columns_and_says_why():
    one = gn.propagate(gn.Transmission.from_arrays(2, [0], [1], [1.0], on_floor=[0, 1]))
    ch = ga.force_chains(one)                  # one edge: it is its level's mean, not above it
    assert ga.force_chains(one, threshold=0.5).attrs["threshold"] == 0.5    # a global threshold, one edge
    assert ch.attrs["reason"].startswith("no transmission is strong (local mean ×1)")
    assert ch.attrs["threshold_kind"] == "local mean ×1" and np.isnan(ch.attrs["threshold"])
    assert ch.attrs["grain_chain"].dtype == np.int64 and ch.attrs["grain_chain"].tolist() == [-1, -1]
    ints = {"chain", "start", "end", "grains", "links"}
    assert {c: str(t) for c, t in ch.dtypes.items()} == {c: "int64" if c in ints else "float64" for c in ch.columns}
    none = ga.force_chains(gn.propagate(gn.Transmission.from_arrays(2, [], [], [], on_floor=[1, 1])), threshold="mean")
    assert none.attrs["reason"] == "the transmission has no edges"
    assert none.attrs["threshold_kind"] == "global mean ×1"


def test_three_grain_packing_without_a_strong_edge():
    # a disk resting on two equal disks: two equal forces, neither above its level's mean
    pk = gn.Packing([[0.0, 1.0], [2.0, 1.0], [1.0, 1.0 + math.sqrt(3)]], 1.0)
    T = gn.transmission(pk, gn.contacts(pk))
    lay = gn.layers(gn.navigation_map(pk, progress=False), T)
    res = gn.propagate(T)
    assert np.allclose(res.forces, math.pi / 2)
    for L in (None, lay):
        for thr in ("local", "mean", ("quantile", 0.5)):
            ch = ga.force_chains(res, L, threshold=thr)
            assert len(ch) == 0 and ch.attrs["reason"].startswith("no transmission is strong")
            s = ga.chain_statistics(res, L, threshold=thr).iloc[0]
            assert s.chains == 0 and s.strong_fraction == 0.0 and np.isnan(s.mean_angle)
    # a column of three disks: forces pi (top) and 2 pi; the global mean 1.5 pi makes one link
    col = gn.Packing([[0.0, 1.0], [0.0, 3.0], [0.0, 5.0]], 1.0)
    rc = gn.propagate(gn.transmission(col, gn.contacts(col)))
    ch = ga.force_chains(rc, threshold="mean")
    assert ch[["start", "end", "grains"]].to_numpy().tolist() == [[1, 0, 2]]
    assert ch.max_force.tolist() == pytest.approx([2 * math.pi]) and ch.angle.tolist() == pytest.approx([0.0])
    assert ch.attrs["threshold"] == pytest.approx(1.5 * math.pi)
    assert len(ga.force_chains(rc)) == 0       # one edge per level: nothing above its own mean


def _column(radii, forces, angle=45.0, min_grains=None, packing=True):
    """Disks stacked vertically and touching; forces[k] pushes grain k+1 up, away from grain k."""
    r = np.asarray(radii, float)
    y = r[0] + np.r_[0, np.cumsum(r[:-1] + r[1:])]
    pk = gn.Packing(np.column_stack([np.zeros(r.size), y]), r)
    pairs = np.column_stack([np.arange(r.size - 1), np.arange(1, r.size)])
    F = np.column_stack([np.zeros(len(forces)), forces])
    K = gn.Contacts(pk.n, pairs, attrs={"force": F}, packing=pk if packing else None)
    kw = {} if min_grains is None else {"min_grains": min_grains}
    return ga.peters_chains(K, None if packing else pk, angle=angle, **kw)


def test_peters_stresses_on_a_polydisperse_column():
    # the major stress of a grain is its radius times the sum of its contact forces (branch
    # vectors from the centre to the contact point, at the radius, volume factor omitted)
    df = _column([1.0, 0.5, 1.5, 1.5], [2.0, 3.0, 5.0], min_grains=2)
    assert df.major_stress.tolist() == pytest.approx([1 * 2, 0.5 * 5, 1.5 * 8, 1.5 * 5])
    # mean 6: grains 2 and 3 are capable, and touch along their (vertical) major direction
    assert df.capable.tolist() == [False, False, True, True]
    assert df.chain.tolist() == [-1, -1, 0, 0] and df.attrs["chains"] == 1
    # the default min_grains = 3: no chain of two grains
    d3 = _column([1.0, 0.5, 1.5, 1.5], [2.0, 3.0, 5.0], packing=False)
    assert d3.chain.tolist() == [-1, -1, -1, -1] and d3.attrs["chains"] == 0
    # angle 0 keeps a branch exactly along the major direction (cos = 1 >= cos 0)
    d0 = _column([1.0, 0.5, 1.5, 1.5], [2.0, 3.0, 5.0], angle=0.0, min_grains=2)
    assert d0.chain.tolist() == [-1, -1, 0, 0]


def test_peters_chain_of_exactly_min_grains_and_of_equal_stresses():
    # 4 equal disks, forces 1, 10, 10: stresses 1, 11, 20, 10, mean 10.5: 2 capable grains
    df = _column([1.0] * 4, [1.0, 10.0, 10.0], min_grains=2)
    assert df.capable.tolist() == [False, True, True, False] and df.chain.tolist() == [-1, 0, 0, -1]
    # two grains with one contact have equal stresses: neither exceeds the mean
    two = _column([1.0, 1.0], [4.0], min_grains=2)
    assert two.capable.tolist() == [False, False] and two.attrs["chains"] == 0


def test_peters_chains_in_3d_and_bad_forces():
    # a vertical column of 4 unit spheres with growing forces, the major direction is z
    xyz = np.column_stack([np.zeros(4), np.zeros(4), 1.0 + 2.0 * np.arange(4)])
    pk = gn.Packing(xyz, 1.0)
    pairs = np.array([[0, 1], [1, 2], [2, 3]])
    F = np.column_stack([np.zeros(3), np.zeros(3), [1.0, 10.0, 10.0]])
    df = ga.peters_chains(gn.Contacts(4, pairs, attrs={"force": F}, packing=pk), min_grains=2)
    assert df.major_stress.tolist() == pytest.approx([1.0, 11.0, 20.0, 10.0])
    assert df.chain.tolist() == [-1, 0, 0, -1]
    with pytest.raises(InputError, match=r"contact forces must have shape \(3, 3\), got \(3, 2\)"):
        ga.peters_chains(gn.Contacts(4, pairs, attrs={"force": F[:, :2]}, packing=pk))
    with pytest.raises(InputError, match="needs the packing"):
        ga.peters_chains(gn.Contacts(4, pairs, attrs={"force": F}))


@pytest.mark.parametrize("scale", [1.0, 0.25])
def test_peters_default_angle_and_min_grains(scale):
    # A (0, 0) and B touch along a branch 45.5 deg from the vertical; each also has a mirrored
    # contact (C, D) and a vertical load (E below A, H above B), so its stress tensor is diagonal
    # with a vertical major direction: A-B is linked for angle >= 45.5, not at the default 45
    th = math.radians(45.5)
    u = np.array([math.sin(th), math.cos(th)])
    A, B = np.zeros(2), 2 * u
    C, D = A + 2 * u * [-1, 1], B + 2 * u * [1, -1]
    E, H = A - [0, 2], B + [0, 2]
    pk = gn.Packing(scale * (np.array([A, B, C, D, E, H]) + [5, 5]), scale)    # the criterion is scale free
    pairs = np.array([[0, 1], [0, 2], [1, 3], [4, 0], [1, 5]])
    d = pk.centres[pairs[:, 1]] - pk.centres[pairs[:, 0]]
    F = d / np.linalg.norm(d, axis=1)[:, None] * np.array([1.0, 1.0, 1.0, 10.0, 10.0])[:, None]
    K = gn.Contacts(6, pairs, attrs={"force": F}, packing=pk)
    df = ga.peters_chains(K)
    assert df.capable.tolist() == [True, True, False, False, True, True]
    assert df.attrs["chains"] == 0                       # E-A and B-H: two chains of 2 < 3 grains
    wide = ga.peters_chains(K, angle=46.0)
    assert wide.attrs["chains"] == 1 and wide.chain.tolist() == [0, 0, -1, -1, 0, 0]
    # the default min_grains = 3 keeps a chain of exactly 3 grains (stresses 1, 2, 11, 20, 10)
    col = _column([1.0] * 5, [1.0, 1.0, 10.0, 10.0])
    assert col.chain.tolist() == [-1, -1, 0, 0, 0]


@pytest.mark.parametrize("flip", [False, True])
def test_peters_link_needs_both_major_directions(flip):
    # P-Q touch vertically and both are capable, but P's major direction is tilted towards R
    # (a 10x larger force 60 deg from the vertical): P-Q is not linked, whichever grain is first
    th = math.radians(60)
    P = np.zeros(2)
    Q, R = P + [0, 2], P + 2 * np.array([math.sin(th), -math.cos(th)])
    H = Q + [0, 2]
    idle = [[10.0 + 3 * k, y] for y in (0.0, 2.0) for k in range(6)]     # 6 lightly loaded pairs
    pk = gn.Packing(np.vstack([P, Q, H, R, idle]) + 5, 1.0)
    pairs = np.array([[1, 0] if flip else [0, 1], [1, 2], [3, 0]] + [[4 + k, 10 + k] for k in range(6)])
    d = pk.centres[pairs[:, 1]] - pk.centres[pairs[:, 0]]
    F = d / np.linalg.norm(d, axis=1)[:, None] * np.r_[1.0, 20.0, 10.0, [0.01] * 6][:, None]
    K = gn.Contacts(pk.n, pairs, attrs={"force": F}, packing=pk)
    df = ga.peters_chains(K, min_grains=2)
    assert df.capable.tolist() == [True] * 4 + [False] * 12
    assert df.chain.tolist()[:4] == [0, 1, 1, 0] and df.attrs["chains"] == 2     # {P, R}, {Q, H}
    assert ga.peters_chains(K).attrs["chains"] == 0


def test_force_chains_table_columns_and_min_grains_below_two():
    res = _chains_of([[0, 1], [2, 3, 4]], 5)
    ch = ga.force_chains(res, threshold=0.0)
    assert list(ch.columns) == ["chain", "start", "end", "grains", "links", "layers", "length", "extent",
                                "angle", "mean_force", "max_force"]
    ints = {"chain", "start", "end", "grains", "links"}
    assert {c: str(t) for c, t in ch.dtypes.items()} == {c: "int64" if c in ints else "float64" for c in ch.columns}
    assert ch[["start", "end", "grains"]].to_numpy().tolist() == [[2, 4, 3], [0, 1, 2]]
    # no packing, no layering: NaN geometry and layers
    assert ch[["layers", "length", "extent", "angle"]].isna().all().all()
    # every chain has >= 2 grains, so min_grains 0 or 1 report the same chains as 2
    for m in (0, 1):
        cm = ga.force_chains(res, threshold=0.0, min_grains=m)
        assert cm.equals(ch) and np.array_equal(cm.attrs["grain_chain"], ch.attrs["grain_chain"])


def test_chain_layers_when_every_grain_is_in_layer_0():
    # the load set is every grain: one layer; each of the three chains crosses exactly one
    T = gn.Transmission.from_arrays(7, [0, 2, 3, 5], [1, 3, 4, 6], [1.0] * 4, on_floor=[0, 1, 0, 0, 1, 0, 1])
    lay = gn.layers(gn.Neighbours(7, [[0, 1], [2, 3], [3, 4], [1, 2], [5, 6], [4, 5]]), T, load_set=np.arange(7))
    assert np.asarray(lay.layer).tolist() == [0] * 7
    ch = ga.force_chains(gn.propagate(T), lay, threshold=0.0)
    assert ch[["start", "grains", "layers"]].to_numpy().tolist() == [[2, 3, 1.0], [0, 2, 1.0], [5, 2, 1.0]]


def test_local_threshold_with_unreached_senders():
    # grains 3, 4, 5 are not C-connected to the load set {0}: layer -1, their own group
    T = gn.Transmission.from_arrays(6, [0, 3, 3], [1, 4, 5], [1.0, 0.7, 0.3], on_floor=[0, 1, 1, 0, 1, 1])
    lay = gn.layers(gn.Neighbours(6, [[0, 1], [1, 2], [3, 4], [3, 5]]), T, load_set=[0])
    assert np.asarray(lay.layer).tolist() == [0, 1, 2, -1, -1, -1]
    res = gn.propagate(T)                      # forces 1 (layer 0, alone), 0.7 and 0.3 (mean 0.5)
    assert ga.strong_edges(res, layering=lay).tolist() == [False, True, False]
    t = ga.strong_fraction_by_depth(res, lay, bins=1)        # unreached senders are left out
    assert t[["depth_lo", "depth_hi", "edges", "strong_fraction"]].to_numpy().tolist() == [[0, 0, 1, 0.0]]


def test_threshold_errors_and_quantile_bounds():
    res = _profile_network()                   # forces 1, 3, 2, 2, 2
    assert ga.strong_edges(res, ("quantile", 0.0)).tolist() == [False, True, True, True, True]   # f > 1
    assert not ga.strong_edges(res, ("quantile", 1.0)).any()
    for bad, msg in [("median", r"threshold must be 'local', 'mean', a number.*got 'median'"),
                     (("mode", 1), r"threshold kind must be 'local', 'mean' or 'quantile', got 'mode'"),
                     (("mean", "x"), r"threshold \('mean', 'x'\): the value must be a number"),
                     (("quantile", 1.5), r"quantile must be in \[0, 1\], got 1.5"),
                     (("quantile", -0.1), r"quantile must be in \[0, 1\], got -0.1"),
                     ([1, 2], r"threshold must be 'local', 'mean', a number.*got \[1, 2\]")]:
        with pytest.raises(InputError, match=msg):
            ga.strong_edges(res, bad)


def test_peters_link_tests_each_contact_on_its_own():
    # 5 equal disks in a column, pairs listed alternately upwards and downwards: stresses 1, 11, 20,
    # 11, 1 (mean 8.8), grains 1, 2, 3 capable and linked along their vertical major directions
    r = np.ones(5)
    pk = gn.Packing(np.column_stack([np.zeros(5), 1.0 + 2.0 * np.arange(5)]), r)
    pairs = np.array([[0, 1], [2, 1], [2, 3], [4, 3]])
    d = pk.centres[pairs[:, 1]] - pk.centres[pairs[:, 0]]
    F = d / np.linalg.norm(d, axis=1)[:, None] * np.array([1.0, 10.0, 10.0, 1.0])[:, None]
    df = ga.peters_chains(gn.Contacts(5, pairs, attrs={"force": F}, packing=pk))
    assert df.major_stress.tolist() == pytest.approx([1.0, 11.0, 20.0, 11.0, 1.0])
    assert df.chain.tolist() == [-1, 0, 0, 0, -1]


def test_peters_link_tests_the_second_grain_of_each_contact_on_its_own():
    # a column A-B-C (forces 10) and D (grain 2) beside C (grain 3) pushing it sideways (6): the
    # pair (2, 3) has D first (Contacts keeps pairs as i < j). Two weak pairs far off lower the
    # mean: A, B, C, D are capable (major stresses 10, 20, 10, 6 > 5.8); D's major direction is
    # along (D, C) but C's is vertical, so (D, C) is no link and D stays out of the chain
    x = [[0, 1], [0, 3], [2, 5], [0, 5], [10, 1], [10, 3], [20, 1], [20, 3]]
    pk = gn.Packing(np.array(x, float), np.ones(8))
    pairs = np.array([[0, 1], [1, 3], [2, 3], [4, 5], [6, 7]])
    d = pk.centres[pairs[:, 1]] - pk.centres[pairs[:, 0]]
    F = d / np.linalg.norm(d, axis=1)[:, None] * np.array([10.0, 10.0, 6.0, 0.1, 0.1])[:, None]
    df = ga.peters_chains(gn.Contacts(8, pairs, attrs={"force": F}, packing=pk))
    assert df.major_stress.tolist() == pytest.approx([10.0, 20.0, 6.0, 10.0, 0.1, 0.1, 0.1, 0.1])
    assert df.capable.tolist() == [True] * 4 + [False] * 4
    assert df.chain.tolist() == [0, 0, -1, 0, -1, -1, -1, -1]


def _shuffled(pk, K, seed):
    """The same pile with grains and contact rows in random order, each grain keeping its id."""
    rng = np.random.default_rng(seed)
    p = rng.permutation(pk.n)
    inv = np.argsort(p)
    ids = np.asarray(pk.ids) if pk.ids is not None else np.arange(pk.n)
    pk2 = gn.Packing(np.asarray(pk.centres)[p], np.asarray(pk.radii)[p], ids=ids[p],
                     on_floor=np.asarray(pk.on_floor)[p])
    rows = rng.permutation(K.n_pairs)
    return pk2, gn.Contacts(pk.n, inv[np.asarray(K.pairs)[rows]], packing=pk2)


@pytest.mark.parametrize("threshold", ["local", "mean", 0.3])
def test_chains_do_not_depend_on_the_order_of_grains(threshold):
    # the uniform rule gives every grain equal forces on its supports: ties everywhere,
    # decided by external ids, so a shuffled file gives the same chains grain by grain
    pk, K = gn.generate.deposition(120, seed=5, radii=(0.9, 1.1))
    pk = gn.Packing(pk.centres, pk.radii, ids=np.arange(pk.n)[::-1] * 3 + 11, on_floor=pk.on_floor)
    K = gn.Contacts(pk.n, K.pairs, packing=pk)
    out = []
    for P, C in [(pk, K), _shuffled(pk, K, 1), _shuffled(pk, K, 2)]:
        T = gn.transmission(P, C)
        res = gn.propagate(T)
        ch = ga.force_chains(res, threshold=threshold)
        gc = ch.attrs["grain_chain"]
        ids = np.asarray(P.ids)
        as_ids = {frozenset(ids[gc == c].tolist()) for c in range(len(ch))}
        ends = sorted((int(ids[a]), int(ids[b])) for a, b in zip(ch.start, ch.end))
        src, dst, f = np.asarray(T.senders), np.asarray(T.supporters), np.asarray(res.forces)
        strong = ga.strong_edges(res, threshold=threshold)
        ref, rgc = reference_chains(src, dst, f, strong, P.n, ids=ids)
        assert np.array_equal(gc, rgc)
        out.append((as_ids, ends))
    ties = np.unique(np.round(np.asarray(res.forces), 12)).size < res.forces.size
    assert ties and len(out[0][0]) > 5
    assert out[0] == out[1] == out[2]
