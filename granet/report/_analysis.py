"""The whole analysis of one packing: network, weights, layers, statistics, as tables."""

import warnings
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pandas as pd

from .. import analysis as an
from .. import io as gio
from .._errors import GranetError, GranetWarning, InputError
from .._progress import bar as progress_bar
from .._validate import number, seed_value, threads
from ..analysis._gof import GOF_SIZE
from ..layering import layers
from ..network import contacts as find_contacts
from ..network import navigation_map
from ..transmissions import transmission
from ..weights import point_load, pressure, propagate, strip_load
from ..weights._propagate import UNSUPPORTED_WARN
from ._memory import release_memory

__all__ = ["Analysis", "analyze", "parse_load", "parse_rule"]


def parse_rule(text):
    """A transmission rule from its command-line spelling.

    ``uniform``, ``random``, ``balance``, ``measured``, ``stored`` (the
    fractions stored with the contacts, :func:`granet.datasets.stored_transmission`)
    or ``dirichlet:A``.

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
            a = float(arg)
        except ValueError:
            a = np.nan
        if not (np.isfinite(a) and a > 0):
            raise InputError(f"rule 'dirichlet:A' needs a finite number A > 0, got {text!r}")
        return ("dirichlet", a)
    if name in ("uniform", "random", "balance", "measured", "stored") and not arg:
        return name
    raise InputError(f"unknown rule {text!r}; use uniform, random, balance, measured, stored or "
                     "dirichlet:A")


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
    if not all(np.isfinite(args)):
        raise InputError(f"the coordinates of load {text!r} must be finite numbers")
    if not (np.isfinite(tot) and tot >= 0):
        raise InputError(f"the total of load {text!r} must be a finite number >= 0, got {total!r}")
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
        ``persistence`` (correlation of layer heights at separation k, with
        the fit on its stated range), ``profiles`` (binned layer heights),
        ``strong_by_depth`` (strong-edge fraction by depth fifth with the
        local and the global threshold), ``layering_checks``
        (:attr:`granet.Layering.report`), ``conservation``
        (:func:`~granet.analysis.conservation_check`), ``recursion``
        (:func:`~granet.analysis.scale_recursion` with the pooled γ),
        ``contacts`` (per pair of K: :func:`granet.io.contact_results`, with
        the sender, fraction q and transmitted weight), ``fragility`` and
        ``fragility_profile`` (when computed). With measured vector forces:
        ``model_vs_measured``, ``model_vs_measured_layers`` and
        ``model_loads`` (:func:`granet.analysis.model_vs_measured`),
        ``contact_forces`` (the laws fitted to f_n/⟨f_n⟩ with their goodness
        of fit, pooled and per depth slab: :func:`granet.analysis.force_distribution`),
        ``measured_contacts`` (per contact f_n, f_t:
        :func:`granet.analysis.contact_forces`),
        and in ``grains`` the columns ``coordination`` (force-carrying contacts,
        walls included; also ``z`` in 2D, where it does not name the centre's third
        coordinate), ``rattler``, ``wedged``
        (:func:`granet.analysis.coordination`) and the grain stresses
        (:func:`granet.analysis.stress_tensors`); ``undersupported``
        (:attr:`granet.TransmissionReport.undersupported`) when any grain is.
    forces : ndarray or None
        The measured vector contact forces (aligned with ``contacts.pairs``).
    warnings : list of str
        What the numbers do not support: degenerate layers, rejected fits,
        no heavy tail, too few samples, unresolved persistence, a scale
        recursion that fails.
    parameters : dict
        The inputs (source, rule, load, seed, …) and the granet version.
    skipped : dict of str
        Sections that were not computed and why (``fits``, ``layers``,
        ``roughness``, ``chains``, ``fragility``), e.g. for a packing of one
        grain or one layer of grains on the floor; the report states them.
    summary : dict
        Headline numbers (grains, contacts, layers, conservation error, …).
    skipped : dict
        ``{section: reason}`` for every report section left out (e.g.
        ``"fragility"``), shown in the report in place of the section.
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

    def write(self, out, formats=("csv", "parquet"), progress=None):
        """Write ``report.html`` and the tables into the folder ``out``, atomically.

        See :func:`granet.report.write`.
        """
        from ._write import write

        return write(self, out, formats=formats, progress=progress)


def analyze(pk, K=None, *, C=None, forces=None, rule="uniform", load=None, seed=0,
            neighbours="set", n_boot="auto", fragility=True, progress=None, source=None,
            orientation="down", n_gof=100, vector_mu=None, provenance=None, down="packing",
            vector_samples=0, n_draws=20):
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
        spelling ``"dirichlet:A"`` is accepted). ``"stored"``: the fractions
        stored with the contacts (``K.attrs["sender"]`` and ``["q"]``,
        :func:`granet.datasets.stored_transmission`).
    load : str, optional
        External load, see :func:`parse_load` (default: proper weights only).
        A point or strip load also sets the load set S of the layers to the
        loaded grains.
    seed : int
        Seed of the random rules and the bootstrap.
    neighbours : {"set", "delaunay", "radical", "contacts"}
        Method of the navigation map.
    orientation : {"down", "supports", "force"}
        How contacts are oriented (see :func:`granet.transmission`): by height
        along gravity, by the supports recorded with K (generated packings),
        or by the measured vector forces (``rule="measured"``).
    n_boot : int or "auto"
        Bootstrap replicates of the per-layer stable fits. ``"auto"`` (default)
        sizes the bootstraps to the data: ⌈10⁷ / N⌉ replicates clipped to
        [50, 200] for N weight ratios in all (:func:`granet.analysis.fit_layers`),
        and the goodness-of-fit tests of the pooled fits draw their ``n_gof``
        samples with :data:`granet.analysis._gof.GOF_SIZE` = 10⁴ values when
        the sample is larger, testing √n D against √m D* (the KS statistic's
        asymptotic law, valid for these regular estimators; see
        :mod:`granet.analysis._gof`). An integer: that many replicates, and
        full-size goodness-of-fit samples (the slower exact-size test). The
        parameters record which (``n_boot``, ``n_boot_used``, ``gof_sample``).
    n_gof : int
        Parametric-bootstrap samples of the goodness-of-fit p-values of the
        pooled fits (and of the per-layer fits when ``n_boot`` > 0).
    fragility : bool
        Also measure the fragility response: remove the grain nearest the
        centre of the packing (not on the floor), let what rested on it
        re-settle (:func:`granet.generate.remove`) and compare layers, strong
        chains and weights (:func:`granet.analysis.fragility`,
        :func:`~granet.analysis.fragility_profile`). Skipped for the
        ``"measured"`` rule (the forces of the perturbed packing are unknown).
    vector_mu : float, optional
        Also solve the vector force balance with this friction coefficient
        (:func:`granet.forces.solve`). With measured forces, the solved
        network joins the comparison with the measurement as a further row
        (``solved``, table ``model_vs_measured``); without, the scalar rules
        are compared with its loads (:func:`granet.analysis.scalar_vs_vector`):
        tables ``vector_summary``, ``vector_layers``, ``vector_grains``.
    vector_samples : int, default 0
        With measured forces and ``vector_mu``: also this many samples of the
        force-network ensemble (:func:`granet.forces.ensemble`; slow, small
        packings only), as the row ``sampled``.
    n_draws : int, default 20
        Draws of the q-model ensemble (rule ``"random"``) in the comparison
        with measured forces.
    down : "packing", array_like or None
        Direction of gravity: ``"packing"`` keeps ``pk.down``; a vector
        replaces it; None: no gravity in the plane of the data (photoelastic
        disks lying flat, forces from the boundaries). Then the weight model
        (transmission, propagation, layers, fits, chains, fragility) is not
        computed, each with its reason in ``skipped``, and the analysis holds
        the measured force network only (it needs measured vector forces).

    With measured vector contact forces (``forces`` of shape (M, D)), the
    first result is the comparison of the scalar rules with them
    (:func:`granet.analysis.model_vs_measured`): tables ``model_vs_measured``,
    ``model_vs_measured_layers`` and ``model_loads``. When the measured
    forces carry no net load along ``down``
    (:func:`granet.analysis.gravity_evidence` below 0.75) a
    :class:`~granet.GranetWarning` suggests ``down=None``.
    progress : bool, optional
        Show a tqdm bar over the stages, on stderr.
        Default: only when stderr is a terminal; the environment variable
        ``GRANET_PROGRESS=1`` or ``0`` forces bars on or off.
    source : str, optional
        Where the packing came from (recorded in the parameters).
    provenance : dict, optional
        How the input was made and read (e.g. a bundled dataset's command and
        seed, how the contacts were found), added to the parameters as given.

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
    seed_value(seed)
    if not (isinstance(n_boot, str) and n_boot == "auto"):
        if isinstance(n_boot, str):
            raise InputError(f"n_boot must be a whole number >= 0 or 'auto', got {n_boot!r}")
        n_boot = number(n_boot, "n_boot", lo=0, integer=True)
    vector_samples = number(vector_samples, "vector_samples", lo=0, integer=True)
    measured = forces is not None and np.ndim(forces) == 2
    if down is None:
        return _without_gravity(pk, K, forces, measured, seed, source, provenance)
    if not (isinstance(down, str) and down == "packing"):
        pk = pk.replace(down=down)
    if rule == "stored" and K is None:
        raise InputError("rule 'stored' needs contacts that store their fractions (sender, q)")
    if rule == "measured" and forces is None:
        raise InputError("rule 'measured' needs contact forces (the input has none); "
                         "choose another --rule")
    steps = ["contacts", "navigation map", "transmission", "propagation", "layers", "statistics",
             "fragility"]
    bar = progress_bar(progress, total=len(steps), desc="granet analyze", unit="step", leave=False)
    try:
        bar.set_postfix_str(steps[0])
        if K is None:
            K = find_contacts(pk)
        bar.update()
        bar.set_postfix_str(steps[1])
        if C is None:
            C = navigation_map(pk, contacts=K, method=neighbours, progress=False)
            release_memory()
        bar.update()
        bar.set_postfix_str(steps[2])
        if rule == "stored":
            from ..datasets import stored_transmission

            T = stored_transmission(pk, K)
        else:
            T = transmission(pk, K, rule=rule, seed=seed, forces=forces, orientation=orientation)
        bar.update()
        bar.set_postfix_str(steps[3])
        lv = _load_vector(pk, spec)
        with warnings.catch_warnings(record=True) as caught:   # kept for the report, re-issued
            warnings.simplefilter("always", GranetWarning)
            res = propagate(T, load=lv)
        for w in caught:
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
        bar.update()
        bar.set_postfix_str(steps[4])
        S = None if lv is None or spec[0] == "pressure" else np.flatnonzero(lv > 0)
        lay = layers(C, T, load_set=S)   # a degenerate layering warns (GranetWarning)
        bar.update()
        bar.set_postfix_str(steps[5])
        skipped = {}
        boot = {}
        frag = None
        if not fragility:
            skipped["fragility"] = "not requested (fragility=False, --no-fragility)"
        elif rule in ("measured", "stored"):
            skipped["fragility"] = (f"the rule is {rule!r}: the contact "
                                    f"{'forces' if rule == 'measured' else 'fractions'} of the "
                                    "perturbed packing are unknown")
        else:
            def frag():
                with warnings.catch_warnings():   # the layering checks are already in the report
                    warnings.simplefilter("ignore", GranetWarning)
                    return _fragility(pk, K, C, rule, seed, lay, skipped)
        # the fragility (its own navigation map of the re-settled packing) runs while the
        # per-layer fits do, on the other thread (it needs neither fit)
        tables, frag_tables = _tables(pk, K, C, res, lay, n_boot, seed, skipped, n_gof, boot,
                                      meanwhile=frag)
        release_memory()
        bar.update()
        bar.set_postfix_str(steps[6])
        tables.update(frag_tables)
        if measured:
            tables.update(_measured(pk, K, forces, vector_mu, vector_samples, n_draws, seed))
        elif vector_mu is not None:
            tables.update(_vector(pk, K, vector_mu, seed))
        if len(T.report.undersupported):
            tables["undersupported"] = T.report.undersupported
        if measured:
            _measured_extras(pk, K, tables, skipped, forces=forces)
        bar.update()
    finally:
        bar.close()
    g = tables["fits"]
    st = g[g.law == "stable"]
    gamma = float(st["gamma"].iloc[0]) if len(st) else np.nan
    parameters = {
        "granet_version": __version__, "source": source or "in-memory packing",
        "dimension": pk.dim, "rule": rule if isinstance(rule, str) else f"{rule[0]}:{rule[1]}",
        "orientation": orientation, "gravity": "in the plane",
        "load": load or "none", "seed": seed, "neighbours": neighbours, "n_boot": n_boot,
        "n_boot_used": boot.get("n_boot", n_boot), "n_gof": n_gof,
        "gof_sample": boot.get("gof_sample", ""),
        "box": "open" if pk.box is None else " × ".join(f"{b:g}" for b in pk.box),
        "down": " ".join(f"{d:g}" for d in pk.down),
        **{k: v for k, v in (provenance or {}).items() if v is not None},
    }
    summary = {
        "grains": pk.n, "contacts": K.n_pairs, "neighbours": C.n_pairs,
        "transmissions": T.n_edges, "on_floor": int(np.asarray(pk.on_floor).sum()),
        "undersupported": int(len(T.report.undersupported)),
        "total_weight": res.total, "floor_weight": float(res.floor.sum()),
        "unsupported_weight": float(res.unsupported.sum()),
        "conservation_error": float(res.conservation_error),
        "layers": lay.n_layers, "elements": lay.n_elements, "unreached": int(lay.unreached.size),
        "stable_gamma": gamma, "measured_forces": bool(measured),
        "stable_ks_pvalue": float(st["ks_pvalue"].iloc[0]) if len(st) else np.nan,
        "hill_index": float(st["hill"].iloc[0]) if len(st) else np.nan,
    }
    notes = _warnings(tables)
    if res.total > 0 and res.unsupported_total > UNSUPPORTED_WARN * res.total:
        # first: what propagate said about the unsupported weight (a wrong floor or down, or
        # grains wedged inside the packing)
        said = [str(w.message) for w in caught if "ends unsupported" in str(w.message)]
        notes.insert(0, said[0] if said else
                     f"{res.unsupported_total / res.total:.1%} of the applied weight ends unsupported.")
    if measured and not str((provenance or {}).get("gravity", "")).startswith("wall:"):
        # (a wall's load standing in for gravity: no net body load along down, by construction)
        notes = _gravity_note(pk, K, forces) + notes
    return Analysis(packing=pk, contacts=K, neighbours=C, transmission=T, propagation=res,
                    layering=lay, tables=tables, parameters=parameters, summary=summary,
                    warnings=notes, skipped=skipped,
                    forces=np.asarray(forces, float) if measured else None)


def _boot_sizes(v, n_boot, n_gof):
    """The per-layer bootstrap replicates and the pooled fits' goodness-of-fit sample size (None:
    the sample's own) for ``n_boot`` (an int, or "auto"), with the report's wording of them."""
    n = int(np.isfinite(v).sum())
    if n_boot != "auto":
        return int(n_boot), None, f"{n_gof} parametric-bootstrap samples of the full size"
    nb = int(np.clip(np.ceil(1e7 / max(n, 1)), 50, 200))
    if n <= GOF_SIZE:
        return nb, None, f"{n_gof} parametric-bootstrap samples of the full size (n_boot='auto')"
    return nb, GOF_SIZE, (f"{n_gof} parametric-bootstrap samples of {GOF_SIZE} values each, "
                          "sqrt(n)-scaled KS distances (n_boot='auto')")


def _tables(pk, K, C, res, lay, n_boot, seed, skipped, n_gof=100, boot=None, meanwhile=None):
    """The report's tables; a section that cannot be computed gets its reason in ``skipped``.

    ``meanwhile``: a callable run on this thread after the pooled fits, while the per-layer
    fits run on the other (under their warnings filter: RuntimeWarnings ignored); returns
    ``(tables, meanwhile())`` (``{}`` for None)."""
    w = np.asarray(res.weights)
    v = an.normalised_weights(w, lay)
    n_boot, gof_size, said = _boot_sizes(v, n_boot, n_gof)
    if boot is not None:
        boot.update(n_boot=n_boot, gof_sample=said)
    grains = gio.grain_results(pk, res, lay, load=np.asarray(res.load), v=v)
    T = res.transmission
    ids = np.asarray(pk.ids)
    edges = res.edges()
    edges.insert(1, "sender_id", ids[T.senders])
    edges.insert(3, "supporter_id", ids[T.supporters])
    if pk.n == 0:
        skipped["figures"] = "the packing has no grains: nothing to draw"
    # The pooled fits and the per-layer fits are independent (each seeds its own generator):
    # on two threads (their numpy work releases the GIL), with the same numbers. The warnings
    # filter is process-wide, so it is set here, once, for both (the per-layer fits' RuntimeWarnings
    # are expected: layers too small for a quantity); only the pooled thread sets filters inside.
    with warnings.catch_warnings(), ThreadPoolExecutor(max_workers=min(2, threads(None))) as pool:
        warnings.simplefilter("ignore", RuntimeWarning)
        per = (pool.submit(an.fit_layers, w, lay, n_boot=n_boot, seed=seed,
                           n_gof=n_gof if n_boot else 0) if lay.n_layers else None)
        fits = _pooled_fits(v, n_gof, seed, gof_size)
        release_memory()
        later = meanwhile() if meanwhile is not None else {}
        per = per.result() if per is not None else None
    if fits.empty:
        skipped["fits"] = _why_no_fit(pk, v)
    st = fits[fits.law == "stable"]
    gamma = float(st["gamma"].iloc[0]) if len(st) and np.isfinite(st["gamma"].iloc[0]) else 1.0
    table = lay.table(res, gamma=gamma)
    out = table
    if lay.n_layers == 0:
        skipped["layers"] = ("no grain was reached from the load set (the packing has no grains)"
                             if pk.n == 0 else "no layers: no grain was reached from the load set")
    else:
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
    except GranetError as e:
        skipped["roughness"] = f"layer roughness and persistence: {e}"
    chains = an.force_chains(res, lay)
    grains["chain"] = chains.attrs["grain_chain"]
    loc = an.strong_fraction_by_depth(res, lay, threshold="local")
    glo = an.strong_fraction_by_depth(res, lay, threshold="mean")
    extra["strong_by_depth"] = loc.rename(columns={"strong_fraction": "strong_local"}).assign(
        strong_global=glo.strong_fraction.to_numpy())
    checks = lay.report
    extra["layering_checks"] = checks.assign(layers=checks.layers.map(
        lambda v: " ".join(map(str, v))))
    if lay.n_layers:  # (no layer: the "layers" reason in skipped covers it)
        extra["conservation"] = an.conservation_check(lay, res)
    try:
        extra["recursion"] = an.scale_recursion(lay, res, gamma=gamma, n_boot=n_boot, seed=seed)
    except GranetError:
        pass
    if K.n_pairs == 0:
        skipped["chains"] = "there are no contacts, so no transmissions and no chains"
    elif T.n_edges == 0:
        skipped["chains"] = ("no grain passes weight to another (every grain rests on the floor "
                             "or has no support below it), so there is no chain of transmissions")
    elif chains.empty:
        skipped["chains"] = ("no chain: no two grains are linked by a strong transmission "
                             f"({chains.attrs.get('reason', 'none above the threshold')})")
    if lay.n_layers:
        foc = an.focalisation_table(lay).drop(columns=["elements", "c"])
        out = out.merge(foc, on="layer", how="left")
    tables = {"grains": grains, "transmissions": edges, "layers": out,
              "elements": lay.elements(res), "fits": fits,
              "network": an.network_summary(K, seed=seed), "chains": chains,
              "chain_summary": an.chain_statistics(res, lay),
              "contacts": gio.contact_results(K, propagation=res)}
    if "persistence" in extra:
        p = extra["persistence"]
        extra["persistence_fit"] = pd.DataFrame([{
            "quantity": p.attrs["quantity"], "xi": p.attrs["persistence_length"],
            "xi_lo": p.attrs["persistence_lo"], "xi_hi": p.attrs["persistence_hi"],
            "k_fit_min": 1, "k_fit_max": p.attrs["fit_k_max"], "note": p.attrs["fit_note"]}])
    tables.update(extra)
    return tables, later


#: gravity_evidence below this: the measured forces do not carry the weights along down.
GRAVITY_EVIDENCE = 0.75


def _gravity_note(pk, K, forces):
    """A warning (and the report's note) when the measured forces carry no net load along down."""
    ev = an.gravity_evidence(pk, K, forces)
    if not ev < GRAVITY_EVIDENCE:
        return []
    text = (f"The measured forces carry no net load along down = {np.round(pk.down, 6).tolist()}: "
            f"only {ev:.0%} of the grains are pushed up by their contacts (all are, when gravity "
            "acts in the plane). A flat experiment (forces from the boundaries)? Analyse it without "
            "the weight model: down=None (granet analyze --gravity none).")
    warnings.warn(text, GranetWarning, stacklevel=3)
    return [text]


def _measured(pk, K, forces, mu, samples, n_draws, seed):
    """The scalar rules (and vector solutions) against the measured forces (model_vs_measured)."""
    from ..forces import ForceBalanceError, ensemble, solve

    solutions, notes = {}, []
    if mu is not None:
        try:
            solutions["solved"] = solve(pk, K, mu=mu)
        except (ForceBalanceError, GranetError) as err:
            notes.append(f"solved (mu = {mu:g}): {err}")
        if samples and "solved" in solutions:
            try:
                solutions["sampled"] = ensemble(pk, K, mu=mu, samples=samples, seed=seed)
            except GranetError as err:
                notes.append(f"sampled (mu = {mu:g}): {err}")
    F = an.measured_network(pk, K, forces)
    with warnings.catch_warnings():   # the unsupported weight of a rule is its floor_fraction
        warnings.simplefilter("ignore", GranetWarning)
        L = an.model_loads(pk, K, forces=F, solutions=solutions, n_draws=n_draws, seed=seed)
    table = an.model_vs_measured(pk, K, loads=L)
    table.attrs["notes"] = notes
    if mu is not None:
        table.attrs["mu"] = mu
    return {"model_vs_measured": table, "model_vs_measured_layers":
            an.model_vs_measured_layers(pk, K, loads=L), "model_loads": L}


def _measured_extras(pk, K, tables, skipped, gravity=True, forces=None):
    """Contact forces, their distribution, coordination and stresses of the measured network
    (``contact_forces``, ``measured_contacts`` tables; ``z``, ``rattler``, ``wedged`` and the
    stress columns of ``grains``)."""
    if forces is not None and not np.array_equal(np.asarray(K.attrs.get("force", np.nan)), forces):
        from ..network import Contacts   # those functions read the forces stored with K

        K = Contacts(K.n_grains, K.pairs, attrs=dict(K.attrs, force=np.asarray(forces, float)),
                     packing=pk, wall_forces=getattr(K, "wall_forces", None))
    tables["measured_contacts"] = an.contact_forces(K, packing=pk)
    try:   # the laws of f_n/<f_n>, pooled (slab -1) and per depth slab (normalised by its mean)
        slabs = int(np.clip(K.n_pairs // 500, 1, 5)) if gravity else None
        tables["contact_forces"] = an.force_distribution(K, packing=pk, slabs=slabs)
    except GranetError as e:
        skipped["force distribution"] = str(e)
    g = tables["grains"]
    z = an.coordination(pk, K, gravity=gravity)
    rows = z["grain"].to_numpy(int)
    for c in ("z", "rattler", "wedged"):
        col = np.zeros(pk.n, z[c].dtype)
        col[rows] = z[c].to_numpy()
        # the coordination number is z in 2D (the name); in 3D z is the centre's height
        # and stays so: the count is always also "coordination"
        if c == "z":
            g["coordination"] = col
            if pk.dim == 3:
                continue
        g[c] = col
    st = an.stress_tensors(pk, K)
    rows = st["grain"].to_numpy(int)
    for c in st.columns:
        if c not in g.columns and c not in ("id", "grain", "contacts"):
            col = np.full(pk.n, np.nan)
            col[rows] = st[c].to_numpy(float)
            g[c] = col


def _without_gravity(pk, K, forces, measured, seed, source, provenance):
    """The analysis of a measured force network without gravity in its plane (``down=None``)."""
    from .. import __version__

    if not measured:
        raise InputError("down=None (no gravity in the plane) analyses measured vector contact "
                         "forces, and the input has none: without gravity and forces there is "
                         "nothing to transmit")
    why = ("no gravity in the plane of the data (down=None, --gravity none): the weight model "
           "has nothing to transmit")
    skipped = {k: why for k in ("transmission", "weights", "layers", "fits", "chains",
                                "fragility", "model comparison")}
    grains = gio.grain_results(pk)
    tables = {"grains": grains, "network": an.network_summary(K, seed=seed),
              "contacts": gio.contact_results(K)}
    _measured_extras(pk, K, tables, skipped, gravity=False, forces=forces)
    parameters = {"granet_version": __version__, "source": source or "in-memory packing",
                  "dimension": pk.dim, "rule": "none", "orientation": "none",
                  "gravity": "none (down=None)", "load": "boundaries", "seed": seed,
                  "box": "open" if pk.box is None else " × ".join(f"{b:g}" for b in pk.box),
                  **{k: v for k, v in (provenance or {}).items() if v is not None}}
    summary = {"grains": pk.n, "contacts": K.n_pairs, "measured_forces": True}
    return Analysis(packing=pk, contacts=K, neighbours=None, transmission=None, propagation=None,
                    layering=None, tables=tables, parameters=parameters, summary=summary,
                    warnings=[], skipped=skipped, forces=np.asarray(forces, float))


def _vector(pk, K, mu, seed):
    """Vector force balance and the scalar rules against its loads (``--forces``)."""
    from ..analysis import scalar_vs_vector
    from ..forces import ForceBalanceError, solve

    try:
        F = solve(pk, K, mu=mu)
    except ForceBalanceError as err:
        note = pd.DataFrame({"note": [str(err)]})
        return {"vector_summary": note}
    cmp = scalar_vs_vector(pk, K, F, seed=seed)
    summary = cmp.summary.reset_index(names="rule")
    summary.attrs["mu"] = mu
    return {"vector_summary": summary, "vector_layers": cmp.layers, "vector_grains": cmp.grains}


def _why_no_fit(pk, v):
    x = v[np.isfinite(v)]
    if pk.n == 0:
        return "the packing has no grains"
    if x.size < 10:
        return (f"the fits of P(v) need at least 10 grains with a weight ratio v in a layer; "
                f"this packing has {x.size}")
    return "every grain has the same weight ratio v (no spread to fit)"


def _fragility(pk, K, C, rule, seed, lay, skipped):
    """Remove the grain nearest the centre; compare before and after (same load set by id)."""
    from .. import generate

    x = np.asarray(pk.centres)
    if pk.n == 0:
        skipped["fragility"] = "the packing has no grains"
        return {}
    centre = 0.5 * (x.min(axis=0) + x.max(axis=0))
    d = np.linalg.norm(x - centre, axis=1)
    d[np.asarray(pk.on_floor)] = np.inf
    if not np.isfinite(d).any():
        skipped["fragility"] = ("every grain rests on the floor: removing one leaves nothing "
                                "above it to re-settle")
        return {}
    i = int(np.argmin(d))
    try:
        new, K2 = generate.remove(pk, i, K, seed=seed)
        release_memory()
        a = an.fragility_state(pk, K, rule=rule, seed=seed, neighbours=C,
                               load_set=np.asarray(lay.load_set))
        keep = np.isin(np.asarray(new.ids), np.asarray(pk.ids)[np.asarray(lay.load_set)])
        b = an.fragility_state(new, K2, rule=rule, seed=seed, load_set=np.flatnonzero(keep))
        summary = an.fragility(a, b)
        summary.insert(0, "removed_id", np.asarray(pk.ids)[i])
        profile = an.fragility_profile(a, b, x[i], bins=8)
    except GranetError as e:
        skipped["fragility"] = f"removing grain {np.asarray(pk.ids)[i].item()!r} failed: {e}"
        return {}
    return {"fragility": summary, "fragility_profile": profile}


_GOF_KEEP = ["ks_stat", "ks_pvalue", "n_gof", "q_obs_0_1", "q_fit_0_1", "q_obs_99_9", "q_fit_99_9",
             "hill", "hill_lo", "hill_hi", "tail_evidence"]


def _pooled_fits(v, n_gof=100, seed=0, gof_size=None):
    """Pooled fits of P(v): one row per law with its parameters and goodness of fit.

    ``gof_size``: size of the goodness-of-fit bootstrap samples (None: the sample's own);
    column ``gof_size`` says which size each test used.
    """
    x = v[np.isfinite(v)]
    rows = []
    spread = x.size and np.ptp(x) > 1e-9 * np.abs(x).max()

    def size(n):
        return int(n if gof_size is None else min(n, gof_size))
    if (x > 0).sum() >= 10 and spread:
        g = an.fit_gamma(x, n_boot=0, n_gof=n_gof, seed=seed, gof_size=gof_size).iloc[0]
        rows.append({"law": "gamma", "n": int(g["n"]), "k": g["k"], "mean": g["mean"],
                     "var": g["var"], "note": "", "gof_size": size(g["n"]),
                     **{c: g[c] for c in _GOF_KEEP}})
    if (x > 1).sum() >= 5 and spread:
        e = an.fit_exponential_tail(x, v_min=1.0, n_boot=0, n_gof=n_gof, seed=seed,
                                    gof_size=gof_size).iloc[0]
        rows.append({"law": "exponential", "n": int(e["n_tail"]), "decay": e["decay"],
                     "v_min": e["v_min"], "note": "", "gof_size": size(e["n_tail"]),
                     **{c: e[c] for c in _GOF_KEEP}})
    if x.size >= 10 and spread:
        s = an.fit_stable(x, n_boot=0, n_gof=n_gof, seed=seed, gof_size=gof_size).iloc[0]
        rows.append({"law": "stable", "n": int(s["n"]), "gamma": s["gamma"], "beta": s["beta"],
                     "scale": s["scale"], "loc": s["loc"], "note": s["note"],
                     "gof_size": size(s["n"]), **{c: s[c] for c in _GOF_KEEP}})
    cols = ["law", "n", "k", "mean", "var", "decay", "v_min", "gamma", "beta", "scale", "loc",
            *_GOF_KEEP, "gof_size", "note"]
    return pd.DataFrame(rows, columns=cols)


def _warnings(t):
    """What the tables do not support, in words (shown at the top of the report)."""
    out = []
    chk = t.get("layering_checks")
    if chk is not None:
        out += [f"Layering: {m}." for m in chk.message[chk.warn]]
        if chk.warn.any():
            out.append("Layering alternatives: gn.layers(K, T) (layers on the contacts K instead "
                       "of C: thinner, more layers), gn.shells(C, seeds) (BFS shells: no "
                       "closure, no elements), orientation='supports' (see Layering.report).")
    for r in t["fits"].itertuples():
        if isinstance(r.note, str) and r.note:
            out.append(f"Pooled {r.law} fit: {r.note}.")
        if np.isfinite(r.ks_pvalue) and r.ks_pvalue < 0.05:
            out.append(f"Pooled {r.law} fit rejected by its goodness-of-fit test "
                       f"(KS p = {r.ks_pvalue:.3g}); its parameters do not describe P(v).")
    st = t["fits"][t["fits"].law == "stable"]
    if len(st) and str(st.tail_evidence.iloc[0]).startswith("no evidence"):
        out.append(f"No evidence for a heavy tail: Hill tail index {st.hill.iloc[0]:.3g} "
                   f"[{st.hill_lo.iloc[0]:.3g}, {st.hill_hi.iloc[0]:.3g}] (a Lévy-stable law "
                   "with γ < 2 would have an index below 2).")
    lay = t["layers"]
    if "fit_note" in lay:
        few = lay.fit_note.astype(str).str.startswith("too few")
        if few.any():
            out.append(f"Per-layer stable fits: {int(few.sum())} of {len(lay)} layers have too "
                       "few grains for a stable fit; γ is not reported there.")
    rec = t.get("recursion")
    if rec is not None and rec.attrs.get("fails"):
        out.append(f"Scale recursion (Eq. 18) fails in layers {rec.attrs['fails']}.")
    pf = t.get("persistence_fit")
    if pf is not None and pf.note.iloc[0]:
        out.append(f"Persistence: {pf.note.iloc[0]}.")
    cs = t["chain_summary"]
    if cs.reason.iloc[0]:
        out.append(f"Force chains: {cs.reason.iloc[0]}.")
    return out
