"""Ensembles run in-process (scheduler="serial"): contents, statistics, resume."""

import numpy as np
import pandas as pd
import pytest
from scipy import stats

import granet as gn
from granet.ensembles import Ensemble, EnsembleError, ensemble, load_spec, realisation_key
from granet.ensembles._store import done_keys, table_path

from ensemble_helpers import frames_equal, small_spec

# small depositions with a Delaunay C have a few thin layers, and the layering says so: not what
# these tests check
pytestmark = pytest.mark.filterwarnings("ignore:degenerate layering:granet.GranetWarning")


def direct(seed, n=300):
    """The documented pipeline of one realisation, written out by hand."""
    g_pack, g_rule = [np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(2)]
    pk, K = gn.generate.deposition(n, radii=(0.8, 1.2), seed=g_pack)
    C = gn.navigation_map(pk, contacts=K, method="delaunay")
    T = gn.transmission(pk, K, rule="uniform", seed=g_rule)
    res = gn.propagate(T)
    return pk, res, gn.layers(C, T)


@pytest.fixture(scope="module")
def five(tmp_path_factory):
    out = tmp_path_factory.mktemp("five")
    return ensemble(small_spec(extra=False), seeds=5, scheduler="serial", out=out, progress=False)


def test_tables_are_the_pipeline(five):
    grains, layers = five.table("grains"), five.table("layers")
    summ = five.realisations()
    assert summ["seed"].tolist() == [0, 1, 2, 3, 4]
    for s in range(5):
        pk, res, lay = direct(s)
        g = grains[grains.seed == s]
        np.testing.assert_array_equal(g["weight"], res.weights)
        np.testing.assert_array_equal(g["layer"], lay.layer)
        np.testing.assert_array_equal(g["w0"], pk.weights)
        frames_equal(layers[layers.seed == s].drop(columns=["key", "seed", "params"]),
                     lay.table(weights=res))
        row = summ[summ.seed == s].iloc[0]
        assert row.n_layers == lay.n_layers and row.n_grains == pk.n
        assert abs(row.floor - pk.weights.sum()) <= 1e-12 * pk.weights.sum()  # conservation
        assert row.key == realisation_key(load_spec(small_spec(extra=False)), s)


def test_layer_statistics_are_t_intervals_over_realisations(five):
    ls = five.layer_statistics()
    tabs = [lay.table(weights=res) for _, res, lay in map(direct, range(5))]
    for layer in (1, 3, 7):
        for q in ("n_plus_mean", "n_minus_mean", "w_mean"):
            x = np.array([t.loc[t.layer == layer, q].iloc[0] for t in tabs])
            lo, hi = stats.t.interval(0.95, len(x) - 1, loc=x.mean(), scale=stats.sem(x))
            row = ls[(ls.layer == layer) & (ls.quantity == q)].iloc[0]
            assert row.realisations == 5
            np.testing.assert_allclose([row["mean"], row.lo, row.hi], [x.mean(), lo, hi], rtol=1e-12)


def test_chain_and_roughness_persistence(five):
    sc = five.scalars().set_index("quantity")
    rough = five.table_statistics("roughness", "k")
    chains, heights, corr1 = [], [], []
    for s in range(5):
        _, res, lay = direct(s)
        chains.append(gn.analysis.chain_statistics(res, lay).persistence_length.iloc[0])
        lp = gn.analysis.layer_persistence(lay, "height")
        heights.append(lp.attrs["persistence_length"])
        corr1.append(lp["corr"].iloc[0])
    for q, x in (("chains.persistence_length", chains), ("roughness.height_persistence", heights)):
        np.testing.assert_allclose(sc.loc[q, "mean"], np.mean(x), rtol=1e-12)
        np.testing.assert_allclose(sc.loc[q, "std"], np.std(x, ddof=1), rtol=1e-10)
    r1 = rough[(rough.k == 1) & (rough.quantity == "corr")].iloc[0]
    np.testing.assert_allclose(r1["mean"], np.mean(corr1), rtol=1e-12)
    assert set(five.statistics()) == {"layers", "scalars", "pdf", "roughness"}


def test_pooled_pdf(five):
    v = np.concatenate([gn.analysis.normalised_weights(res.weights, lay.layer)
                        for _, res, lay in map(direct, range(5))])
    v = v[np.isfinite(v)]
    p = five.pdf(bins=12, range=(0.0, 3.0))
    h, edges = np.histogram(v, 12, (0.0, 3.0))
    np.testing.assert_array_equal(p["count"], h)
    np.testing.assert_allclose(p["pdf"], h / v.size / np.diff(edges), rtol=1e-12)
    assert (p["pdf_lo"] <= p["pdf"]).all() and (p["pdf"] <= p["pdf_hi"]).all()
    # the mean of v is 1 in every layer, so the pooled mean is close to 1
    assert abs(float((p["v"] * p["pdf"] * 0.25).sum()) - 1) < 0.05


def test_resume_computes_only_missing(tmp_path, five):
    spec = small_spec(extra=False)
    first = ensemble(spec, seeds=3, scheduler="serial", out=tmp_path, progress=False)
    assert first.computed == 3
    more = ensemble(spec, seeds=5, scheduler="serial", out=tmp_path, progress=False)
    assert more.computed == 2 and more.complete
    # a realisation interrupted after its grains file, before its summary, plus a stray temporary
    k = more.keys[1]
    table_path(tmp_path, "summary", k).unlink()
    (tmp_path / "grains" / f".{k}.parquet.123.tmp").write_bytes(b"partial")
    again = ensemble(spec, seeds=5, scheduler="serial", out=tmp_path, progress=False)
    assert again.computed == 1
    assert not list(tmp_path.glob("*/.*.tmp"))
    for name in ("summary", "grains", "layers", "elements"):
        frames_equal(again.table(name), five.table(name))
    frames_equal(Ensemble.open(tmp_path).layer_statistics(), five.layer_statistics())


def test_sweep_groups_by_point(tmp_path):
    ens = ensemble(small_spec(extra=False), seeds=3, scheduler="serial", out=tmp_path,
                   progress=False, params={"transmission.rule": ["uniform", "random"]})
    sc = ens.scalars()
    assert sorted(set(sc.params)) == ['{"transmission.rule":"random"}',
                                      '{"transmission.rule":"uniform"}']
    g = ens.table("grains")
    uni = g[g.params.str.contains("uniform")]
    ran = g[g.params.str.contains("random")]
    # same seeds -> same packings (common random numbers), different weights
    np.testing.assert_array_equal(uni["w0"], ran["w0"])
    assert not np.array_equal(uni["weight"], ran["weight"])
    assert (sc[sc.quantity == "conservation_error"]["mean"] < 1e-12).all()


def test_extra_analysis_and_failures(tmp_path):
    (tmp_path / "extras.py").write_text(
        "def depth(r):\n"
        "    if r.seed == 2:\n"
        "        raise ValueError('seed two is cursed')\n"
        "    return {'depth': r.layering.n_layers}\n")
    spec = small_spec(extra=False)
    spec["analysis"] = {"extra": [f"{tmp_path / 'extras.py'}:depth"]}
    with pytest.raises(EnsembleError, match="seed 2.*cursed") as info:
        ensemble(spec, seeds=4, scheduler="serial", out=tmp_path / "o", progress=False)
    res = info.value.result
    assert len(res.keys) == 3 and len(res.missing) == 1 and res.missing[0]["seed"] == 2
    summ = res.realisations()
    np.testing.assert_array_equal(summ["depth.depth"], summ["n_layers"])
    assert res.table("depth")["depth"].tolist() == summ["n_layers"].tolist()
    assert "depth.depth" in set(res.scalars().quantity)


def test_layer_statistics_average_the_realisations_layer_tables(tmp_path):
    # (the q-model's <w> = depth itself is checked once, in tests/generate/test_qmodel.py)
    spec = {"packing": {"generator": "qmodel", "width": 16, "depth": 12},
            "network": {"navigation": "contacts"}}
    ens = ensemble(spec, seeds=3, scheduler="serial", out=tmp_path, progress=False)
    w = ens.layer_statistics(["w_std", "grains"])
    per = ens.table("layers")
    assert per.seed.nunique() == 3
    by = per.groupby("layer")["w_std"]
    ws = w[w.quantity == "w_std"].sort_values("layer")
    np.testing.assert_allclose(ws["mean"], by.mean(), rtol=1e-12)
    np.testing.assert_allclose(ws["std"], by.std(ddof=1), rtol=1e-9)
    assert (ws["realisations"] == 3).all()
    assert (w[w.quantity == "grains"]["mean"] == 16).all()


def test_imported_packings(tmp_path):
    for s in range(2):
        pk, K = gn.generate.deposition(150, seed=s, width=20.0)
        pd.DataFrame({"id": np.arange(pk.n) + 100, "x": pk.centres[:, 0], "y": pk.centres[:, 1],
                      "r": pk.radii, "on_floor": pk.on_floor}).to_csv(tmp_path / f"g{s}.csv", index=False)
        pd.DataFrame({"i": K.pairs[:, 0] + 100, "j": K.pairs[:, 1] + 100}).to_csv(
            tmp_path / f"c{s}.csv", index=False)
    (tmp_path / "spec.toml").write_text('[packing]\ngrains = "g{seed}.csv"\ncontacts = "c{seed}.csv"\n'
                                       f'box = [{float(pk.box[0])!r}]\n[network]\nnavigation = "delaunay"\n')
    ens = ensemble(tmp_path / "spec.toml", seeds=2, scheduler="serial", out=tmp_path / "o",
                   progress=False)
    g = ens.table("grains")
    for s in range(2):
        pk, K, _ = gn.io.from_tables(gn.io.read_grains(tmp_path / f"g{s}.csv"),
                                     gn.io.read_contacts(tmp_path / f"c{s}.csv"), box=pk.box)
        res = gn.propagate(gn.transmission(pk, K))
        np.testing.assert_array_equal(g[g.seed == s]["weight"], res.weights)


def test_done_marker_is_the_summary(tmp_path):
    ens = ensemble(small_spec(extra=False), seeds=2, scheduler="serial", out=tmp_path, progress=False)
    assert done_keys(tmp_path) == set(ens.keys)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["chains", "elements", "grains", "layers",
                                                          "manifest.json", "roughness", "summary"]


@pytest.mark.parametrize("rule", ["uniform", "random"])
def test_support_orientation(tmp_path, rule):
    """orientation="supports": Q on the deposition's recorded supports, D = 2 each."""
    spec = small_spec(extra=False)
    spec["transmission"] = {"orientation": "supports", "rule": rule}
    spec["analysis"] = {"tables": ["grains"]}
    ens = ensemble(spec, seeds=2, scheduler="serial", out=tmp_path, progress=False)
    summ = ens.realisations()
    assert (summ.n_undersupported == 0).all()
    assert (summ.n_edges == summ.n_contacts).all()
    np.testing.assert_allclose(summ.floor, summ.total, rtol=1e-12)
    pk, K = gn.generate.deposition(300, radii=(0.8, 1.2), seed=np.random.default_rng(
        np.random.SeedSequence(0).spawn(2)[0]))
    assert summ.n_edges.iloc[0] == 2 * int((~pk.on_floor).sum())


def test_imported_packings_in_image_coordinates(tmp_path):
    """[packing] down = [0, 1] (y grows downward) reaches from_tables: the same weights as
    the upright files."""
    for s in range(2):
        pk, K = gn.generate.deposition(150, seed=s, width=20.0)
        for name, sign in (("up", 1.0), ("im", -1.0)):
            pd.DataFrame({"id": np.arange(pk.n), "x": pk.centres[:, 0], "y": sign * pk.centres[:, 1],
                          "r": pk.radii}).to_csv(tmp_path / f"{name}{s}.csv", index=False)
        pd.DataFrame({"i": K.pairs[:, 0], "j": K.pairs[:, 1]}).to_csv(tmp_path / f"c{s}.csv", index=False)
    box = float(pk.box[0])
    out = {}
    for name, extra in (("up", ""), ("im", "down = [0.0, 1.0]\n")):
        (tmp_path / f"{name}.toml").write_text(
            f'[packing]\ngrains = "{name}{{seed}}.csv"\ncontacts = "c{{seed}}.csv"\nbox = [{box!r}]\n'
            f'{extra}[network]\nnavigation = "delaunay"\n')
        ens = ensemble(tmp_path / f"{name}.toml", seeds=2, scheduler="serial", out=tmp_path / name,
                       progress=False)
        out[name] = ens.table("grains").sort_values(["seed", "grain"], ignore_index=True)
    np.testing.assert_allclose(out["im"]["weight"], out["up"]["weight"], rtol=1e-12)
    assert out["up"]["weight"].std() > 0
