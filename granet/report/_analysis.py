"""The whole analysis of one packing: network, weights, layers, statistics, as tables."""

import warnings

import numpy as np
import pandas as pd
from tqdm.auto import tqdm

from .. import analysis as an
from .. import io as gio
from .._errors import GranetError, InputError
from ..layering import layers
from ..network import contacts as find_contacts
from ..network import navigation_map
from ..transmissions import transmission
from ..weights import point_load, pressure, propagate, strip_load

__all__ = ["Analysis", "analyze", "parse_load", "parse_rule"]


def parse_rule(text):
    """A transmission rule from its command-line spelling.

    ``uniform``, ``random``, ``balance``, ``measured`` or ``dirichlet:A``.

    Examples
    --------
    >>> parse_rule("dirichlet:2.5")
    ('dirichlet', 2.5)
    """
    if not isinstance(text, str):
        return text
    name, _, arg = text.partition(":")
    if name == "dirichlet":
        try:
            return ("dirichlet", float(arg))
        except ValueError:
            raise InputError(f"rule 'dirichlet:A' needs a number A > 0, got {text!r}") from None
    if name in ("uniform", "random", "balance", "measured") and not arg:
        return name
    raise InputError(f"unknown rule {text!r}; use uniform, random, balance, measured or dirichlet:A")


def parse_load(text):
    """An external load from its command-line spelling, as ``(kind, args, total)``.

    ``none`` (proper weights only; the load set is the top surface),
    ``pressure[:TOTAL]``, ``point:X[,Y][:TOTAL]`` or ``strip:LO,HI[:TOTAL]``.

    Examples
    --------
    >>> parse_load("strip:2,5:10")
    ('strip', (2.0, 5.0), 10.0)
    >>> parse_load("none")
    ('none', (), 0.0)
    """
    if text is None or text == "none":
        return ("none", (), 0.0)
    if not isinstance(text, str):
        raise InputError(f"load must be a string such as 'pressure:1', got {text!r}")
    kind, _, rest = text.partition(":")
    where, _, total = rest.partition(":") if kind != "pressure" else ("", "", rest)
    try:
        args = tuple(float(v) for v in where.split(",")) if where else ()
        tot = float(total) if total else 1.0
    except ValueError:
        raise InputError(f"cannot read the numbers of load {text!r}") from None
    need = {"pressure": (0,), "point": (1, 2), "strip": (2,)}
    if kind not in need:
        raise InputError(f"unknown load {text!r}; use none, pressure[:TOTAL], point:X[,Y][:TOTAL] "
                         "or strip:LO,HI[:TOTAL]")
    if len(args) not in need[kind]:
        raise InputError(f"load {kind!r} takes {' or '.join(map(str, need[kind]))} coordinate(s), "
                         f"got {text!r}")
    return (kind, args, tot)


def _load_vector(pk, spec):
    kind, args, total = spec
    if kind == "none":
        return None
    if kind == "pressure":
        return pressure(pk, total)
    if kind == "point":
        return point_load(pk, args if pk.dim == 3 else args[0], total)
    return strip_load(pk, args, total)


class Analysis:
    """Everything computed for one packing (the result of :func:`analyze`).

    Attributes
    ----------
    packing : Packing
    contacts : Contacts
        K.
    neighbours : Neighbours
        C (contains K).
    transmission : Transmission
        Q.
    propagation : Propagation
    layering : Layering
    tables : dict of DataFrame
        ``grains`` (per grain: position, radius, w0, load, weight, floor,
        unsupported, layer, element, v = w/⟨w⟩ of its layer, chain = force
        chain id or -1),
        ``transmissions`` (per edge of Q: sender/supporter index and id,
        fraction, force), ``layers`` (per layer: :meth:`granet.Layering.table`
        with γ from the pooled fit, the stable fit of P(v), load
        concentration, roughness, focalisation fractions), ``elements``
        (:meth:`granet.Layering.elements`), ``fits`` (pooled P(v): Gamma,
        exponential tail, Lévy-stable), ``network`` (contact-network
        summary), ``chains`` (:func:`granet.analysis.force_chains`),
        ``chain_summary`` (:func:`~granet.analysis.chain_statistics`),
        ``persistence`` (correlation of layer heights at separation k),
        ``profiles`` (binned layer heights), ``fragility`` and
        ``fragility_profile`` (when computed).
    parameters : dict
        The inputs (source, rule, load, seed, …) and the granet version.
    summary : dict
        Headline numbers (grains, contacts, layers, conservation error, …).
    """

    def __init__(self, **parts):
        self.__dict__.update(parts)

    def __repr__(self):
        s = self.summary
        return (f"<Analysis N={s['grains']} contacts={s['contacts']} layers={s['layers']} "
                f"elements={s['elements']}>")

    def figures(self, dpi=100):
        """The report's figures: ``{name: (Figure, caption)}`` (see :mod:`granet.report`)."""
        from ._figures import figures

        return figures(self, dpi=dpi)

    def to_html(self):
        """The self-contained HTML report, as a string."""
        from ._html import render

        return render(self)

    def write(self, out, formats=("csv", "parquet"), progress=False):
        """Write ``report.html`` and the tables into the folder ``out``, atomically.

        See :func:`granet.report.write`.
        """
        from ._write import write

        return write(self, out, formats=formats, progress=progress)


def analyze(pk, K=None, *, C=None, forces=None, rule="uniform", load=None, seed=0,
            neighbours="set", n_boot=100, fragility=True, progress=False, source=None,
            orientation="down"):
    """Run the whole pipeline on one packing and collect its tables.

    Parameters
    ----------
    pk : Packing
    K : Contacts, optional
        Contacts (default: :func:`granet.contacts` of the packing).
    C : Neighbours, optional
        Neighbour map (default: :func:`granet.navigation_map` with method
        ``neighbours``, containing K).
    forces : ndarray (M, D), optional
        Measured contact forces aligned with ``K.pairs`` (for ``rule="measured"``).
    rule : str or tuple
        Transmission rule (see :func:`granet.transmission`; the command-line
        spelling ``"dirichlet:A"`` is accepted).
    load : str, optional
        External load, see :func:`parse_load` (default: proper weights only).
        A point or strip load also sets the load set S of the layers to the
        loaded grains.
    seed : int
        Seed of the random rules and the bootstrap.
    neighbours : {"set", "delaunay", "radical", "contacts"}
        Method of the navigation map.
    orientation : {"down", "supports"}
        How contacts are oriented (see :func:`granet.transmission`): by height
        along gravity, or by the supports recorded with K (generated packings).
    n_boot : int
        Bootstrap replicates of the per-layer stable fits.
    fragility : bool
        Also measure the fragility response: remove the grain nearest the
        centre of the packing (not on the floor), let what rested on it
        re-settle (:func:`granet.generate.remove`) and compare layers, strong
        chains and weights (:func:`granet.analysis.fragility`,
        :func:`~granet.analysis.fragility_profile`). Skipped for the
        ``"measured"`` rule (the forces of the perturbed packing are unknown).
    progress : bool
        Show a tqdm bar over the stages.
    source : str, optional
        Where the packing came from (recorded in the parameters).

    Returns
    -------
    Analysis

    Examples
    --------
    >>> import granet as gn
    >>> pk, K = gn.generate.deposition(300, seed=1)
    >>> a = gn.report.analyze(pk, K, n_boot=0)
    >>> abs(a.summary["conservation_error"]) < 1e-12, "weight" in a.tables["grains"]
    (True, True)
    """
    from .. import __version__

    rule = parse_rule(rule)
    spec = parse_load(load)
    if rule == "measured" and forces is None:
        raise InputError("rule 'measured' needs contact forces (the input has none); "
                         "choose another --rule")
    steps = ["contacts", "navigation map", "transmission", "propagation", "layers", "statistics",
             "fragility"]
    bar = tqdm(total=len(steps), disable=not progress, desc="granet analyze", unit="step",
               leave=False)
    try:
        bar.set_postfix_str(steps[0])
        if K is None:
            K = find_contacts(pk)
        bar.update()
        bar.set_postfix_str(steps[1])
        if C is None:
            C = navigation_map(pk, contacts=K, method=neighbours, progress=False)
        bar.update()
        bar.set_postfix_str(steps[2])
        T = transmission(pk, K, rule=rule, seed=seed, forces=forces, orientation=orientation)
        bar.update()
        bar.set_postfix_str(steps[3])
        lv = _load_vector(pk, spec)
        res = propagate(T, load=lv)
        bar.update()
        bar.set_postfix_str(steps[4])
        S = None if lv is None or spec[0] == "pressure" else np.flatnonzero(lv > 0)
        lay = layers(C, T, load_set=S)
        bar.update()
        bar.set_postfix_str(steps[5])
        tables = _tables(pk, K, C, res, lay, n_boot, seed)
        bar.update()
        bar.set_postfix_str(steps[6])
        if fragility and rule != "measured":
            tables.update(_fragility(pk, K, C, rule, seed, lay))
        bar.update()
    finally:
        bar.close()
    g = tables["fits"]
    gamma = float(g.loc[g.law == "stable", "gamma"].iloc[0]) if (g.law == "stable").any() else np.nan
    parameters = {
        "granet_version": __version__, "source": source or "in-memory packing",
        "dimension": pk.dim, "rule": rule if isinstance(rule, str) else f"{rule[0]}:{rule[1]}",
        "orientation": orientation,
        "load": load or "none", "seed": seed, "neighbours": neighbours, "n_boot": n_boot,
        "box": "open" if pk.box is None else " × ".join(f"{b:g}" for b in pk.box),
        "down": " ".join(f"{d:g}" for d in pk.down),
    }
    summary = {
        "grains": pk.n, "contacts": K.n_pairs, "neighbours": C.n_pairs,
        "transmissions": T.n_edges, "on_floor": int(np.asarray(pk.on_floor).sum()),
        "undersupported": int(len(T.report.undersupported)),
        "total_weight": res.total, "floor_weight": float(res.floor.sum()),
        "unsupported_weight": float(res.unsupported.sum()),
        "conservation_error": float(res.conservation_error),
        "layers": lay.n_layers, "elements": lay.n_elements, "unreached": int(lay.unreached.size),
        "stable_gamma": gamma,
    }
    return Analysis(packing=pk, contacts=K, neighbours=C, transmission=T, propagation=res,
                    layering=lay, tables=tables, parameters=parameters, summary=summary)


def _tables(pk, K, C, res, lay, n_boot, seed):
    w = np.asarray(res.weights)
    v = an.normalised_weights(w, lay)
    grains = gio.grain_results(pk, res, lay, load=np.asarray(res.load), v=v)
    T = res.transmission
    ids = np.asarray(pk.ids)
    edges = res.edges()
    edges.insert(1, "sender_id", ids[T.senders])
    edges.insert(3, "supporter_id", ids[T.supporters])
    fits = _pooled_fits(v)
    st = fits[fits.law == "stable"]
    gamma = float(st["gamma"].iloc[0]) if len(st) and np.isfinite(st["gamma"].iloc[0]) else 1.0
    table = lay.table(res, gamma=gamma)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        per = an.fit_layers(w, lay, n_boot=n_boot, seed=seed)
    per = per.drop(columns=["n_grains"]).add_prefix("fit_").rename(columns={"fit_layer": "layer"})
    conc = an.load_concentration(w, lay).drop(columns=["n_grains"])
    out = table.merge(per, on="layer", how="left").merge(conc, on="layer", how="left")
    extra = {}
    try:
        rough = an.layer_roughness(lay).drop(columns=["grains"])
        out = out.merge(rough.add_prefix("rough_").rename(columns={"rough_layer": "layer"}),
                        on="layer", how="left")
        extra["profiles"] = an.layer_profiles(lay)
        extra["persistence"] = an.layer_persistence(lay)
    except GranetError:
        pass
    chains = an.force_chains(res, lay)
    grains["chain"] = chains.attrs["grain_chain"]
    foc = an.focalisation_table(lay).drop(columns=["elements", "c"])
    out = out.merge(foc, on="layer", how="left")
    tables = {"grains": grains, "transmissions": edges, "layers": out,
              "elements": lay.elements(res), "fits": fits,
              "network": an.network_summary(K, seed=seed), "chains": chains,
              "chain_summary": an.chain_statistics(res, lay)}
    tables.update(extra)
    return tables


def _fragility(pk, K, C, rule, seed, lay):
    """Remove the grain nearest the centre; compare before and after (same load set by id)."""
    from .. import generate

    x = np.asarray(pk.centres)
    centre = 0.5 * (x.min(axis=0) + x.max(axis=0))
    d = np.linalg.norm(x - centre, axis=1)
    d[np.asarray(pk.on_floor)] = np.inf
    if not np.isfinite(d).any():
        return {}
    i = int(np.argmin(d))
    try:
        new, K2 = generate.remove(pk, i, K, seed=seed)
        a = an.fragility_state(pk, K, rule=rule, seed=seed, neighbours=C,
                               load_set=np.asarray(lay.load_set))
        keep = np.isin(np.asarray(new.ids), np.asarray(pk.ids)[np.asarray(lay.load_set)])
        b = an.fragility_state(new, K2, rule=rule, seed=seed, load_set=np.flatnonzero(keep))
        summary = an.fragility(a, b)
        summary.insert(0, "removed_id", np.asarray(pk.ids)[i])
        profile = an.fragility_profile(a, b, x[i], bins=8)
    except GranetError:
        return {}
    return {"fragility": summary, "fragility_profile": profile}


def _pooled_fits(v):
    """Pooled fits of P(v): one row per law with its parameters (NaN where not applicable)."""
    x = v[np.isfinite(v)]
    rows = []
    if (x > 0).sum() >= 10 and np.ptp(x) > 1e-9 * np.abs(x).max():
        g = an.fit_gamma(x, n_boot=0).iloc[0]
        rows.append({"law": "gamma", "n": int(g["n"]), "k": g["k"], "mean": g["mean"],
                     "var": g["var"]})
    if (x > 1).sum() >= 5 and np.ptp(x) > 1e-9 * np.abs(x).max():
        e = an.fit_exponential_tail(x, v_min=1.0, n_boot=0).iloc[0]
        rows.append({"law": "exponential", "n": int(e["n_tail"]), "decay": e["decay"],
                     "v_min": e["v_min"], "ks_stat": e["ks_stat"], "ks_pvalue": e["ks_pvalue"]})
    if x.size >= 10 and np.ptp(x) > 1e-9 * np.abs(x).max():
        s = an.fit_stable(x, n_boot=0).iloc[0]
        rows.append({"law": "stable", "n": int(s["n"]), "gamma": s["gamma"], "beta": s["beta"],
                     "scale": s["scale"], "loc": s["loc"]})
    cols = ["law", "n", "k", "mean", "var", "decay", "v_min", "ks_stat", "ks_pvalue", "gamma",
            "beta", "scale", "loc"]
    return pd.DataFrame(rows, columns=cols)
