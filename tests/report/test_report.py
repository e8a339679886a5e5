"""The report: pipeline tables, self-contained HTML, atomic folder, and a look in headless Chromium."""

import base64
import json
import os
import re
import shutil
import subprocess
import tempfile

import numpy as np
import pandas as pd
import pytest

import granet as gn
from granet.io._api import EXACT_FLOATS
import granet.report as gr

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


def crystal(width=8, rows=6, r=1.0):
    """Triangular stack of equal disks, periodic sides: row k from the top carries k·w0 exactly."""
    i, j = np.meshgrid(np.arange(width), np.arange(rows), indexing="ij")
    x = (i + 0.5 * (j % 2)) * 2 * r
    y = r + j * r * np.sqrt(3)
    return gn.Packing(np.column_stack([x.ravel(), y.ravel()]), r, box=(2 * r * width,)), j.ravel()


@pytest.fixture(scope="module")
def deposit():
    pk, K = gn.generate.deposition(600, radii=(0.8, 1.2), seed=11)
    return pk, K, gr.analyze(pk, K, n_boot=20, seed=1)


@pytest.fixture(scope="module")
def written(deposit, tmp_path_factory):
    """The report of ``deposit`` written once (rendering figures is the slow part)."""
    return gr.write(deposit[2], tmp_path_factory.mktemp("written") / "out")


def test_crystal_weights_and_layers_are_exact():
    pk, row = crystal()
    a = gr.analyze(pk, n_boot=0)
    g = a.tables["grains"]
    rows = row.max() + 1
    np.testing.assert_allclose(g["weight"], (rows - row) * np.pi, rtol=1e-12)
    # the top row is the load set; every following row is one layer
    np.testing.assert_array_equal(g["layer"], rows - 1 - row)
    t = a.tables["layers"]
    np.testing.assert_allclose(t["w_mean"], np.pi * np.arange(1, rows + 1), rtol=1e-12)
    assert a.summary["conservation_error"] < 1e-12
    assert a.summary["floor_weight"] == pytest.approx(pk.n * np.pi, rel=1e-12)


def test_tables_have_their_documented_columns(deposit):
    pk, K, a = deposit
    t = a.tables
    for name, cols in {
        "grains": ["id", "x", "y", "r", "w0", "on_floor", "weight", "floor", "unsupported",
                   "layer", "element", "load", "v"],
        "transmissions": ["sender", "sender_id", "supporter", "supporter_id", "fraction", "force"],
        "layers": ["layer", "grains", "elements", "n_plus_mean", "n_minus_mean", "c", "sigma",
                   "location", "W_mean", "w_mean", "fit_gamma", "fit_beta", "participation",
                   "gini", "rough_width"],
        "elements": ["element", "layer", "grains", "n_plus", "n_minus", "weight"],
        "fits": ["law", "n", "k", "decay", "gamma", "beta", "scale", "loc"],
        "network": ["nodes", "edges", "mean_degree"],
        "persistence": ["k", "corr"],
        "profiles": ["layer", "x0", "height"],
    }.items():
        assert set(cols) <= set(t[name].columns), (name, set(cols) - set(t[name].columns))
    assert len(t["grains"]) == pk.n and len(t["transmissions"]) == a.transmission.n_edges
    assert t["network"]["edges"].iloc[0] == K.n_pairs
    # the proper weights (areas) all reach the floor
    assert t["grains"]["floor"].sum() == pytest.approx((np.pi * pk.radii**2).sum(), rel=1e-12)
    # per-layer mean of v is one in every layer (v = w / <w> of the layer)
    g = t["grains"][t["grains"].layer >= 0]
    np.testing.assert_allclose(g.groupby("layer")["v"].mean(), 1.0, rtol=1e-12)


def test_point_and_strip_loads_set_the_load_set():
    pk, row = crystal()
    a = gr.analyze(pk, load="point:4.0:10", n_boot=0)
    g = a.tables["grains"]
    assert g["load"].sum() == pytest.approx(10.0)
    top = np.flatnonzero(g["load"].to_numpy() > 0)
    assert top.size == 1 and row[top[0]] == row.max()
    assert g["layer"].to_numpy()[top[0]] == 0
    assert a.summary["total_weight"] == pytest.approx(pk.n * np.pi + 10.0)
    # the strip [2, 10] covers exactly the top-row grains centred at x = 3, 5, 7, 9
    a = gr.analyze(pk, load="strip:2,10:6", n_boot=0)
    g = a.tables["grains"]
    under = (row == row.max()) & np.isin(pk.centres[:, 0], [3.0, 5.0, 7.0, 9.0])
    np.testing.assert_allclose(g["load"], np.where(under, 1.5, 0.0), rtol=1e-12)
    assert np.flatnonzero(g["layer"].to_numpy() == 0).tolist() == np.flatnonzero(under).tolist()
    a = gr.analyze(pk, load="pressure:8", n_boot=0)
    assert a.tables["grains"]["load"].sum() == pytest.approx(8.0)


@pytest.mark.parametrize("text,expected", [
    ("uniform", "uniform"), ("random", "random"), ("dirichlet:0.5", ("dirichlet", 0.5))])
def test_parse_rule(text, expected):
    assert gr.parse_rule(text) == expected


@pytest.mark.parametrize("text", ["uniformly", "dirichlet:", "dirichlet:x", "measured:2"])
def test_parse_rule_refuses(text):
    with pytest.raises(gn.InputError):
        gr.parse_rule(text)


@pytest.mark.parametrize("text", ["point", "point:1,2,3", "strip:1", "pressure:abc", "push:1"])
def test_parse_load_refuses(text):
    with pytest.raises(gn.InputError):
        gr.parse_load(text)


def test_measured_rule_needs_forces():
    pk, _ = crystal()
    with pytest.raises(gn.InputError, match="forces"):
        gr.analyze(pk, rule="measured")


def _images(html):
    return re.findall(r'<img [^>]*src="([^"]+)"', html)


def test_html_is_self_contained(written):
    path = written
    html = path.read_text(encoding="utf-8")
    imgs = _images(html)
    assert len(imgs) >= 7
    for src in imgs:
        assert src.startswith("data:image/png;base64,")
        png = base64.b64decode(src.split(",", 1)[1])
        assert png[:8] == b"\x89PNG\r\n\x1a\n"
    # no external resources at all (links to the table files beside it are relative)
    assert not re.search(r'(src|href)="(https?:)?//', html)
    assert "<link" not in html and "<script" not in html
    assert f"granet {gn.__version__}" in html
    for name in ("grains.csv", "layers.parquet", "parameters.json"):
        assert f'href="{name}"' in html and (path.parent / name).is_file()


def test_written_tables_round_trip(deposit, written):
    pk, K, a = deposit
    out = written.parent
    for name, df in a.tables.items():
        for back in (pd.read_csv(out / f"{name}.csv"), pd.read_parquet(out / f"{name}.parquet")):
            assert list(back.columns) == list(df.columns)
            assert len(back) == len(df)
    g = pd.read_csv(out / "grains.csv", **EXACT_FLOATS)  # pandas < 3: exact parsing on request
    np.testing.assert_array_equal(g["weight"].to_numpy(), a.propagation.weights)  # 17 digits
    meta = json.loads((out / "parameters.json").read_text())
    assert meta["parameters"]["granet_version"] == gn.__version__
    assert meta["summary"]["grains"] == pk.n
    mask = os.umask(0)
    os.umask(mask)
    assert (out / "report.html").stat().st_mode & 0o777 == 0o666 & ~mask


def test_write_is_atomic(deposit, tmp_path, monkeypatch):
    pk, K, a = deposit
    out = tmp_path / "out"
    out.mkdir()
    (out / "old.txt").write_text("previous run")
    from granet.report import _html

    def boom(*args, **kw):
        raise gn.InputError("render failed")

    monkeypatch.setattr(_html, "render", boom)
    with pytest.raises(gn.InputError):
        gr.write(a, out)
    assert sorted(os.listdir(tmp_path)) == ["out"]               # no temporary folder left
    assert sorted(os.listdir(out)) == ["old.txt"]                # previous output untouched
    monkeypatch.undo()
    gr.write(a, out)
    assert "old.txt" not in os.listdir(out) and (out / "report.html").is_file()
    assert sorted(os.listdir(tmp_path)) == ["out"]


def test_write_refuses_bad_targets(deposit, tmp_path):
    pk, K, a = deposit
    (tmp_path / "file").write_text("x")
    with pytest.raises(gn.InputError, match="is a file"):
        gr.write(a, tmp_path / "file")
    with pytest.raises(gn.InputError, match="does not exist"):
        gr.write(a, tmp_path / "missing" / "out")
    with pytest.raises(gn.InputError):
        gr.write(a, tmp_path / "out", formats=("xlsx",))


@pytest.mark.filterwarnings("ignore:degenerate layering:granet.GranetWarning")
def test_three_d_report(tmp_path):
    pk, K = gn.generate.deposition(500, dim=3, seed=5)
    a = gr.analyze(pk, K, n_boot=0)
    html = gr.write(a, tmp_path / "o3").read_text()
    assert "vertical slice" in html and len(_images(html)) >= 7


_CHECK = """<script>
window.addEventListener('load', function () {
  var imgs = Array.from(document.images);
  var ok = imgs.filter(function (i) { return i.complete && i.naturalWidth > 0; }).length;
  var el = document.createElement('pre'); el.id = 'granet-check';
  el.textContent = 'IMAGES ' + ok + '/' + imgs.length + ' HEIGHT ' + document.body.scrollHeight;
  document.body.appendChild(el);
});
</script></body>"""


def _chromium(*args):
    flags = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
             "--disable-background-networking", "--disable-component-update", "--disable-sync",
             "--hide-scrollbars"]
    with tempfile.TemporaryDirectory() as prof:
        return subprocess.run([CHROMIUM, *flags, f"--user-data-dir={prof}", *args],
                              capture_output=True, text=True, timeout=120)


@pytest.mark.skipif(CHROMIUM is None, reason="chromium is not installed")
def test_report_in_headless_chromium(written, tmp_path):
    path = written
    # 1. a screenshot: the page is drawn and not blank
    shot = tmp_path / "shot.png"
    r = _chromium(f"--screenshot={shot}", "--window-size=1280,2000", path.as_uri())
    assert shot.is_file(), r.stderr[-2000:]
    import matplotlib.image as mpimg

    img = mpimg.imread(shot)[..., :3]
    assert img.shape[:2] == (2000, 1280)
    assert img.std() > 0.1                                  # not a uniform page
    dark = (img.mean(axis=2) < 0.5).mean()
    assert 0.02 < dark < 0.6                                # text, header and figures drawn
    colour = (img.max(axis=2) - img.min(axis=2) > 0.3).mean()
    assert colour > 0.01                                    # coloured figures are visible
    # 2. every embedded figure decodes in the browser
    probe = tmp_path / "probe.html"
    probe.write_text(path.read_text(encoding="utf-8").replace("</body>", _CHECK),
                     encoding="utf-8")
    r = _chromium("--dump-dom", "--virtual-time-budget=10000", probe.as_uri())
    m = re.search(r"IMAGES (\d+)/(\d+) HEIGHT (\d+)", r.stdout)
    assert m, r.stderr[-2000:]
    ok, total, height = map(int, m.groups())
    assert total == len(_images(path.read_text())) and total >= 7
    assert ok == total
    assert height > 2000                                     # the figures have their size


def test_report_shows_fit_quality_and_warnings():
    pk, K = gn.generate.deposition(700, dim=3, seed=2)
    with pytest.warns(gn.GranetWarning, match="degenerate layering"):
        a = gr.analyze(pk, K, n_boot=0, n_gof=20, fragility=False)
    assert any("single element" in w for w in a.warnings)
    assert any(w.startswith("Layering alternatives") for w in a.warnings)
    f = a.tables["fits"].set_index("law")
    assert f.loc["stable", "n_gof"] == 20 and 0 < f.loc["stable", "ks_pvalue"] <= 1
    assert a.summary["hill_index"] == f.loc["stable", "hill"]
    page = a.to_html()
    assert 'id="warnings"' in page and "single element" in page
    assert 'id="fit-quality"' in page and "parametric-bootstrap" in page
    assert 'id="layering-checks"' in page and "intra_layer_transmissions" in page
    assert "local threshold" in page and "strong_global" in page
    # on the 2D deposition of the fixture the layering is not degenerate
    assert not any(w.startswith("Layering") for w in gr.analyze(
        *gn.generate.deposition(600, seed=11), n_boot=0, n_gof=0, fragility=False).warnings)


def _crystal(width=8, rows=6):
    i, j = np.meshgrid(np.arange(width), np.arange(rows), indexing="ij")
    x = (i + 0.5 * (j % 2)) * 2.0
    y = 1.0 + j * np.sqrt(3)
    return gn.Packing(np.column_stack([x.ravel(), y.ravel()]), 1.0, box=[2.0 * width])


def test_skipped_sections_say_why_instead_of_disappearing(tmp_path):
    """Issue 16: a section left out of the report is replaced by the reason."""
    import json

    # uniform rule on a crystal: every v = 1, nothing to fit
    a = gn.report.analyze(_crystal(), n_boot=0, fragility=False,
                          provenance={"dataset": "crystal", "dataset_seed": 7})
    assert {"fits", "fragility"} <= set(a.skipped)
    assert a.skipped["fits"].startswith("every grain has the same weight ratio v")
    assert len(a.tables["fits"]) == 0 and "fragility" not in a.tables
    html = a.to_html()
    assert "Skipped (fits):</b> every grain has the same weight ratio v" in html
    assert "Skipped (fragility):</b> not requested" in html
    path = gn.report.write(a, tmp_path / "r", formats=("csv",))
    meta = json.loads((path.parent / "parameters.json").read_text())
    assert meta["skipped"] == a.skipped
    assert meta["parameters"]["dataset_seed"] == 7 and meta["parameters"]["dataset"] == "crystal"


def test_stored_rule_reproduces_the_datasets_transmission():
    pk, K = gn.datasets.load("qmodel-2d")
    a = gn.report.analyze(pk, K, rule="stored", neighbours="contacts", n_boot=0)
    _, T = gn.datasets.transmission("qmodel-2d")
    np.testing.assert_array_equal(np.asarray(a.propagation.weights),
                                  np.asarray(gn.propagate(T).weights))
    assert a.parameters["rule"] == "stored" and "fragility" in a.skipped
    assert set(a.tables["fits"]["law"]) == {"gamma", "exponential", "stable"}
    per = a.tables["contacts"]
    assert len(per) == K.n_pairs
    np.testing.assert_allclose(per["q"], K.attrs["q"], rtol=0, atol=0)


def test_undersupported_count_is_explained():
    import html

    pk, K = gn.datasets.load()
    a = gn.report.analyze(pk, K, n_boot=0, fragility=False, neighbours="contacts")
    n = a.summary["undersupported"]
    assert n > 0
    assert f"{n} grains off the floor have fewer than D = 2 supports with orientation 'down': a " \
           "contact at equal height carries nothing" in html.unescape(a.to_html())


def test_auto_bootstrap_agrees_with_the_full_size_path(monkeypatch):
    # n_boot="auto" (the fast path) against n_boot=<int> (full-size goodness-of-fit samples):
    # with the subsample size lowered below the packing's size, every number of every table is
    # the same except the pooled fits' p-values (and the verdicts built on them), which agree
    # within their Monte-Carlo error (100 samples each)
    import granet.report._analysis as ra

    pk, K = gn.generate.deposition(1500, radii=(0.8, 1.2), seed=5)
    monkeypatch.setattr(ra, "GOF_SIZE", 400)
    fast = gr.analyze(pk, K, seed=2, fragility=False)
    assert fast.parameters["n_boot"] == "auto" and fast.parameters["n_boot_used"] == 200
    assert "400 values" in fast.parameters["gof_sample"]
    full = gr.analyze(pk, K, seed=2, fragility=False, n_boot=200)
    assert "full size" in full.parameters["gof_sample"]
    for name, t in full.tables.items():
        f = fast.tables[name]
        if name == "fits":
            assert f.gof_size.tolist() == [min(n, 400) for n in t.n] and (t.gof_size == t.n).all()
            assert (f.ks_pvalue - t.ks_pvalue).abs().max() < 0.25
            f = f.drop(columns=["ks_pvalue", "tail_evidence", "gof_size"])
            t = t.drop(columns=["ks_pvalue", "tail_evidence", "gof_size"])
        pd.testing.assert_frame_equal(f, t, check_exact=True, obj=name)


def test_fast_report_agrees_with_the_previous_path(monkeypatch):
    # the report's speed-ups against the code they replaced, on a small deposition (ids
    # permuted): the fragility measured while the per-layer fits run (previous: after them,
    # alone) and the stable references from precomputed log cos V, log W (previous: the two
    # powers of Chambers-Mallows-Stuck). Every table equal; the fitted numbers to the last bits
    # (the references' values agree to ~1e-15, so no KS count changes)
    import granet.analysis._stable as st
    import granet.report._analysis as ra

    pk, K = gn.generate.deposition(2500, radii=(0.8, 1.2), seed=3)
    perm = np.random.default_rng(1).permutation(pk.n)
    inv = np.empty_like(perm)
    inv[perm] = np.arange(pk.n)
    pk = gn.Packing(pk.centres[perm], pk.radii[perm], box=pk.box, on_floor=pk.on_floor[perm])
    K = gn.Contacts(pk.n, np.sort(inv[np.asarray(K.pairs)], axis=1), packing=pk)
    monkeypatch.setattr(ra, "GOF_SIZE", 600)   # the subsampled goodness of fit, as at scale
    fast = gr.analyze(pk, K, seed=4)
    assert "fragility" in fast.tables and "fragility" not in fast.skipped

    cms = st._cms
    monkeypatch.setattr(st, "_cms", lambda a, b, V, W, logs=None: cms(a, b, V, W))
    import granet.analysis._stable_batch as sb
    monkeypatch.setattr(sb, "_cms", st._cms)
    tables = ra._tables

    def sequential(*args, meanwhile=None, **kw):   # the fragility after the fits, alone
        out, _ = tables(*args, **kw)
        return out, meanwhile() if meanwhile is not None else {}
    monkeypatch.setattr(ra, "_tables", sequential)
    old = gr.analyze(pk, K, seed=4)
    assert fast.tables.keys() == old.tables.keys()
    for name, t in old.tables.items():
        pd.testing.assert_frame_equal(fast.tables[name], t, check_exact=False, rtol=1e-12,
                                      obj=name)
    assert fast.summary == old.summary and fast.skipped == old.skipped
    x = np.random.default_rng(0)
    V, W = st._uniforms(x, 5000)
    a, b = np.array([[0.7], [1.3], [1.9]]), np.array([[-0.5], [0.2], [0.9]])
    np.testing.assert_allclose(cms(a, b, V, W, (np.log(np.cos(V)), np.log(W))),
                               cms(a, b, V, W), rtol=1e-12)
