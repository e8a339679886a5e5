"""The self-contained HTML report: figures as base64 PNG, tables, parameters, version."""

import datetime
import html

import numpy as np
import pandas as pd

from ._figures import png_base64

__all__ = ["render"]

_CSS = """
body{font-family:-apple-system,"Segoe UI",Roboto,"DejaVu Sans",sans-serif;margin:0;
 color:#1d232b;background:#f6f7f9;line-height:1.45}
header{background:#243447;color:#fff;padding:18px 32px}
header h1{margin:0;font-size:1.6em} header p{margin:4px 0 0;opacity:.85}
main{max-width:1180px;margin:0 auto;padding:16px 32px 48px}
section{background:#fff;border-radius:8px;box-shadow:0 1px 3px rgba(0,0,0,.08);
 margin:18px 0;padding:14px 20px}
h2{font-size:1.2em;margin:.2em 0 .6em;color:#243447}
.cards{display:flex;flex-wrap:wrap;gap:10px}
.card{background:#eef2f7;border-radius:6px;padding:8px 14px;min-width:120px}
.card b{display:block;font-size:1.25em} .card span{font-size:.8em;color:#4a5663}
.figs{display:grid;grid-template-columns:repeat(auto-fit,minmax(520px,1fr));gap:18px}
figure{margin:0} figure img{width:100%;height:auto;border:1px solid #e3e6ea;border-radius:4px}
figcaption{font-size:.85em;color:#4a5663;margin-top:4px}
.scroll{overflow:auto;max-height:420px}
.warn{background:#fff6e5;border-left:4px solid #e0a030} .warn li{margin:3px 0}
table{border-collapse:collapse;font-size:.82em;font-variant-numeric:tabular-nums}
th,td{padding:3px 8px;border-bottom:1px solid #e6e9ed;text-align:right;white-space:nowrap}
th{background:#f0f3f6;position:sticky;top:0} td:first-child,th:first-child{text-align:left}
code{background:#eef2f7;padding:1px 4px;border-radius:3px}
ul.files{display:flex;flex-wrap:wrap;gap:4px 18px;list-style:none;padding:0;margin:0}
.skipped{color:#8a4b08}
footer{color:#6b7683;font-size:.8em;text-align:center;padding:12px}
"""

_CARDS = [("grains", "grains", "d"), ("contacts", "contacts K", "d"),
          ("neighbours", "neighbours C", "d"), ("transmissions", "transmissions Q", "d"),
          ("layers", "layers", "d"), ("elements", "elements", "d"),
          ("unreached", "unreached grains", "d"), ("undersupported", "under-supported", "d"),
          ("conservation_error", "conservation error", ".1e"),
          ("stable_gamma", "stable γ (pooled)", ".3f"),
          ("stable_ks_pvalue", "stable fit KS p", ".3f"), ("hill_index", "Hill tail index", ".2f")]

_LAYER_COLS = ["layer", "grains", "elements", "n_plus_mean", "n_minus_mean", "c", "sigma",
               "w_mean", "w_std", "W_mean", "location", "fit_gamma", "fit_gamma_lo", "fit_gamma_hi",
               "fit_beta", "fit_ks_pvalue", "fit_note", "participation", "gini", "rough_width",
               "rough_roughness_exponent",
               "focalising", "defocalising", "layer_ratio"]


def _fmt(x):
    if isinstance(x, (bool, np.bool_)):
        return str(x)
    if isinstance(x, (int, np.integer)):
        return f"{int(x):d}"
    if isinstance(x, (float, np.floating)):
        if not np.isfinite(x):
            return "—" if np.isnan(x) else str(x)
        return f"{x:.4g}"
    return html.escape(str(x))


def table_html(df, cols=None, max_rows=None):
    """An HTML table of a DataFrame (escaped, numbers to 4 significant digits)."""
    if cols is not None:
        df = df[[c for c in cols if c in df.columns]]
    if max_rows is not None:
        df = df.head(max_rows)
    head = "".join(f"<th>{html.escape(str(c))}</th>" for c in df.columns)
    body = "".join("<tr>" + "".join(f"<td>{_fmt(v)}</td>" for v in row) + "</tr>"
                   for row in df.itertuples(index=False))
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def _kv(d):
    return table_html(pd.DataFrame({"parameter": list(d), "value": [str(v) for v in d.values()]}))


def _recursion_section(rec):
    cols = ["layer", "elements", "samples", "n_plus_above", "n_minus", "growth", "sigma_grows",
            "gamma_fit", "gamma_holds", "scale_fit", "scale_recursion", "scale_holds", "note"]
    return ('<section id="recursion"><h2>Recursive solution: scale and shape (Eqs. 17–18)</h2>'
            f"<p>{html.escape(rec.attrs.get('condition', ''))}. The location formula (Eq. 19) "
            "equals the mean element weight by weight conservation and is not a test "
            "(<code>conservation.csv</code>). Per layer: the growth factor of σ, and where a "
            "stable fit of the element weights is possible, whether its γ and scale follow "
            f"the recursion. Holds in layers {rec.attrs.get('holds', [])}; fails in "
            f"{rec.attrs.get('fails', [])}.</p>"
            f'<div class="scroll">{table_html(rec, cols)}</div></section>')


def _vector_section(t):
    """How good is the scalar model: the rules' weights against a vector force network's loads."""
    text = ("<section><h2>Scalar model vs vector forces</h2><p>The vertical load each grain "
            "carries in a static vector force network (force and torque balance, Coulomb friction; "
            "<code>granet.forces.solve</code>) against the weights of the scalar rules. Relative "
            "errors are per mean load; flagged grains: near walls, arching (load delivered at more "
            "than 45°), under-supported.</p>")
    text += f'<div class="scroll">{table_html(t["vector_summary"])}</div>'
    if "vector_layers" in t:
        text += f'<h3>Per layer</h3><div class="scroll">{table_html(t["vector_layers"])}</div>'
    return text + "</section>"


def render(a, files=(), dpi=100):
    """The report of an Analysis as one self-contained HTML string.

    ``files`` lists the table files written beside it (linked relatively).
    """

    s, p = a.summary, a.parameters
    by_force = p.get("orientation") == "force"
    cards = _cards(s, [c for c in _CARDS if not (by_force and c[0] == "undersupported")])
    figs, mfigs = [], []
    for name, (fig, caption) in a.figures(dpi=dpi).items():
        data = png_base64(fig, dpi=dpi)
        (mfigs if name.startswith("measured") else figs).append(
            f'<figure id="fig-{name}"><img alt="{html.escape(name)}" '
            f'src="data:image/png;base64,{data}"><figcaption>{html.escape(caption)}'
            "</figcaption></figure>")
        fig.clf()
    t = a.tables
    links = "".join(f'<li><a href="{html.escape(f)}">{html.escape(f)}</a></li>' for f in files)
    if a.propagation is None:   # no gravity in the plane: the measured network only
        return _page(a, _flat_sections(a, mfigs, links))
    skipped = dict(getattr(a, "skipped", {}))

    def why(name):
        return f'<p class="skipped">Skipped: {html.escape(skipped.pop(name))}.</p>' if name in skipped else ""

    weights = (f"Total applied weight {s['total_weight']:.6g}: {s['floor_weight']:.6g} reached the "
               f"floor, {s['unsupported_weight']:.6g} stayed at unsupported grains.")
    warn = "".join(f"<li>{html.escape(w)}</li>" for w in getattr(a, "warnings", []))
    skipped = getattr(a, "skipped", {}) or {}

    def why(*names):
        return "".join(f'<p class="skipped"><b>Skipped ({html.escape(k)}):</b> {html.escape(skipped[k])}.</p>'
                       for k in names if k in skipped)
    skip_list = "".join(f"<li><b>{html.escape(k)}</b>: {html.escape(v)}</li>" for k, v in skipped.items())
    if s.get("undersupported") and not by_force:
        weights += (f" {s['undersupported']} grains off the floor have fewer than D = {p['dimension']} "
                    f"supports with orientation {p.get('orientation', 'down')!r}"
                    + (": a contact at equal height carries nothing (orientation 'supports' uses "
                       "the support relation recorded with the contacts)."
                       if p.get("orientation", "down") == "down" else "."))
    sections = [
        *([_measured_section(a, mfigs)] if "model_vs_measured" in t else []),
        f'<section><h2>Summary</h2><div class="cards">{cards}</div><p>{html.escape(weights)}</p>'
        + (f'<p>Sections skipped, and why:</p><ul class="skipped">{skip_list}</ul>' if skip_list else "")
        + "</section>",
        f'<section><h2>Figures</h2>{why("figures")}<div class="figs">{"".join(figs)}</div></section>',
        *([f'<section class="warn" id="warnings"><h2>Warnings</h2><ul>{warn}</ul></section>']
          if warn else []),
        '<section id="fit-quality"><h2>Fits of P(v), pooled over layers, and their quality</h2>'
        + why("fits") +
        "<p>Goodness of fit: Kolmogorov–Smirnov distance to the fitted law with a "
        "parametric-bootstrap p-value (samples drawn from the fit and refitted); observed "
        "against fitted quantiles at 0.1 % and 99.9 %; Hill tail index (k = ⌊√n⌋ largest "
        "values; a Lévy-stable law with γ &lt; 2 has index γ &lt; 2). A parameter of a "
        "rejected fit does not describe the data."
        + (f" Bootstrap: {html.escape(str(p['gof_sample']))}; "
           f"{html.escape(str(p.get('n_boot_used', '')))} replicates per layer (n_boot = "
           f"{html.escape(str(p.get('n_boot', '')))})." if p.get("gof_sample") else "")
        + "</p>" + why("fits") +
        f'<div class="scroll">{table_html(t["fits"].dropna(axis=1, how="all"))}</div></section>',
        "<section><h2>Per layer</h2><p>n⁺/n⁻ means over the elements of the layer, c_α and "
        "σ_α of the recursive solution, grain weights w and element weights W, per-layer "
        "Lévy-stable fit (with bootstrap bounds), load concentration and roughness. The full "
        f'table is <code>layers.csv</code>.</p>{why("layers", "roughness")}<div class="scroll">'
        f"{table_html(t['layers'], _LAYER_COLS)}</div></section>",
        '<section id="layering-checks"><h2>Layering checks</h2><p>Where the reduction to '
        "layers and elements degenerates (granet's checks, <code>Layering.report</code>).</p>"
        f'{table_html(t["layering_checks"]) if "layering_checks" in t else ""}</section>',
        *([_recursion_section(t["recursion"])] if "recursion" in t else []),
        "<section><h2>Force chains</h2><p>Chains of strong dominant transmissions "
        "(<code>chains.csv</code> lists every chain; <code>grains.csv</code> has the chain of "
        "every grain). Strong means above the mean force of the sender's layer (local "
        "threshold); the global mean (the strong/weak split of Radjai et al., PRL 80, 61, "
        "1998) would select the deep part of the pile, as the strong fraction by depth "
        "shows.</p>" + why("chains") +
        f'<div class="scroll">{table_html(t["chain_summary"])}</div>'
        f'{table_html(t["strong_by_depth"]) if "strong_by_depth" in t else ""}</section>',
        *([f"<section><h2>Persistence of roughness</h2>{table_html(t['persistence_fit'])}"
           "</section>"] if "persistence_fit" in t else []),
        f"<section><h2>Fragility</h2>{why('fragility')}"
        + (table_html(t["fragility"]) if "fragility" in t else "") + "</section>",
        *([_vector_section(t)] if "vector_summary" in t else []),
        "<section><h2>Contact network</h2>"
        f'<div class="scroll">{table_html(t["network"])}</div></section>',
        f"<section><h2>Parameters</h2>{_kv(p)}</section>",
    ]
    if skipped:  # any other section left out says why, next to the figures
        other = "".join(f"<li>{html.escape(k)}: {html.escape(v)}</li>" for k, v in skipped.items())
        sections.insert(2, f'<section><h2>Not shown</h2><ul class="skipped">{other}</ul></section>')
    if links:
        sections.append(_files(links))
    return _page(a, sections)


def _files(links):
    return f'<section><h2>Tables</h2><p>Written beside this report:</p><ul class="files">{links}</ul></section>'


def _cards(s, which):
    def val(v, f):
        return format(v, f) if isinstance(v, (int, float, np.integer, np.floating)) and np.isfinite(v) else "—"

    return "".join(f'<div class="card"><b>{val(s[k], f)}</b><span>{html.escape(lab)}</span></div>'
                   for k, lab, f in which if k in s)


def _measured_section(a, figs):
    """The first section with measured forces: the scalar rules against the measurement."""
    t, p, s = a.tables, a.parameters, a.summary
    mv = t["model_vs_measured"]
    models = mv[mv["kind"] != "measurement"]
    meas = mv[mv["kind"] == "measurement"]
    text = ('<section id="measured"><h2>Measured forces and the scalar model</h2><p>The measured '
            "contact forces are the data, the scalar rules the hypothesis. Each rule is built with "
            "the paper's geometric orientation (by height along gravity) and its transmitted "
            "weight w<sub>j</sub> compared with the load W<sub>j</sub> the grain passes down in "
            "the measured network (its weight plus what it receives from above); the relative "
            "error is |w − W|/W per grain. <code>random</code> is the q-model ensemble (mean over "
            "draws; spread = median standard deviation over draws / W). Floor fraction: the part of "
            "the weight that reaches the floor (measurement and vector networks: the walls' "
            "vertical push over the total weight). Tables <code>model_vs_measured.csv</code>, "
            "<code>model_vs_measured_layers.csv</code>, per grain <code>model_loads.csv</code>.</p>")
    if len(models) and np.isfinite(models["median_rel_error"].iloc[0]):
        b = models.iloc[0]
        text += (f"<p><b>Best: {html.escape(str(b['rule']))}</b> (median relative error "
                 f"{b['median_rel_error']:.1%}, 90th percentile {b['p90_rel_error']:.1%}, Pearson r "
                 f"{b['pearson_r']:.3f})")
        if len(meas) and np.isfinite(meas["floor_fraction"].iloc[0]):
            text += (f"; the measured walls carry {meas['floor_fraction'].iloc[0]:.2%} of the "
                     "weight")
        text += ".</p>"
    for note in mv.attrs.get("notes", []):
        text += f'<p class="skipped">Not compared: {html.escape(note)}.</p>'
    text += f'<div class="scroll">{table_html(mv)}</div>'
    if figs:
        text += f'<div class="figs">{"".join(figs)}</div>'
    lay = t.get("model_vs_measured_layers")
    if lay is not None and len(lay):
        text += (f'<h3>Per layer (slabs one mean diameter thick, from the top)</h3>'
                 f'<div class="scroll">{table_html(lay)}</div>')
    if s.get("undersupported") and p.get("orientation") == "force":
        text += (f"<p>{s['undersupported']} grains off the floor have fewer than D = "
                 f"{p['dimension']} supports in the transmission oriented by the measured forces: "
                 "normal for a frictional packing (a grain may rest on one contact and be held "
                 "by friction), not a defect (<code>undersupported.csv</code>).</p>")
    return text + "</section>"


def _flat_sections(a, figs, links):
    """A measured force network without gravity in its plane (down=None)."""
    t, s = a.tables, a.summary
    skipped = getattr(a, "skipped", {}) or {}
    cards = _cards(s, [("grains", "grains", "d"), ("contacts", "contacts K", "d")])
    body = ('<section id="measured"><h2>Measured force network</h2><p>No gravity in the plane '
            "of the data (down = None): the forces come from the boundaries, so the weight "
            f'model is not applied.</p><div class="cards">{cards}</div>'
            f'<div class="figs">{"".join(figs)}</div>')
    if "contact_forces" in t:
        body += ("<h3>Contact force distribution</h3>"
                 f'<div class="scroll">{table_html(t["contact_forces"])}</div>')
    body += "</section>"
    skip = "".join(f"<li><b>{html.escape(k)}</b>: {html.escape(v)}</li>" for k, v in skipped.items())
    out = [body]
    if skip:
        out.append(f'<section><h2>Not computed</h2><ul class="skipped">{skip}</ul></section>')
    out += [f'<section><h2>Contact network</h2><div class="scroll">{table_html(t["network"])}</div></section>',
            f"<section><h2>Parameters</h2>{_kv(a.parameters)}</section>"]
    if links:
        out.append(_files(links))
    return out


def _page(a, sections):
    import matplotlib

    s, p = a.summary, a.parameters
    when = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    title = f"granet report — {p.get('source', '')}"
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">"
            f"<meta name=\"generator\" content=\"granet {html.escape(p['granet_version'])}\">"
            f"<title>{html.escape(title)}</title><style>{_CSS}</style></head><body>"
            f"<header><h1>granet report</h1><p>{html.escape(str(p.get('source', '')))} · "
            f"{s['grains']} grains in {p['dimension']}D · rule {html.escape(str(p['rule']))} · "
            f"load {html.escape(str(p['load']))}</p></header><main>{''.join(sections)}</main>"
            f"<footer>granet {html.escape(p['granet_version'])} · matplotlib "
            f"{matplotlib.__version__} · generated {when}</footer></body></html>\n")
