"""GraphML through networkx, parsed safely (defusedxml: no DTD, no entities) and size-bounded."""

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd

from .._errors import FormatError, InputError
from ._common import atomic_path
from .tables._meta import from_json, meta_of, to_json
from .tables._normal import check_contacts, check_grains

__all__ = ["read_graphml", "write_graphml", "graphml_tables", "MAX_GRAPHML_BYTES"]

#: Largest GraphML file read by default (bytes); pass ``max_bytes=`` to change it.
MAX_GRAPHML_BYTES = 512 * 2**20


def read_graphml(path, max_bytes=MAX_GRAPHML_BYTES):
    """A networkx graph from a GraphML file, parsed without DTDs or entity expansion.

    Parameters
    ----------
    path : path
    max_bytes : int, default 512 MiB
        Files larger than this are refused before parsing.

    Returns
    -------
    networkx.Graph or networkx.DiGraph
        Node ids are ints when every id is an integer, else strings.

    Raises
    ------
    FormatError
        The file is too large, not well-formed XML, declares a DTD or entities
        (e.g. an entity-expansion "billion laughs" bomb), or is not GraphML.
    """
    import defusedxml.ElementTree as DET
    from defusedxml import DefusedXmlException
    from networkx.readwrite.graphml import GraphMLReader

    path = Path(path)
    if not path.is_file():
        raise FormatError(f"{str(path)!r}: no such file")
    size = path.stat().st_size
    if size > max_bytes:
        raise FormatError(f"{str(path)!r}: {size} bytes is more than max_bytes={max_bytes}; "
                          "raise max_bytes to read it")
    try:
        tree = DET.parse(str(path), forbid_dtd=True, forbid_entities=True, forbid_external=True)
    except DefusedXmlException as exc:
        raise FormatError(f"{str(path)!r}: refused unsafe XML ({type(exc).__name__}: DTDs and entity "
                          "declarations are not allowed in GraphML read by granet)") from None
    except DET.ParseError as exc:
        line = getattr(exc, "position", (None,))[0]
        raise FormatError(f"{str(path)!r} line {line}: not well-formed XML ({exc})") from None
    reader = GraphMLReader(node_type=str)
    reader.xml = tree
    graphs = tree.getroot().findall(f"{{{reader.NS_GRAPHML}}}graph")
    if not graphs:
        raise FormatError(f"{str(path)!r}: no <graph> element in the GraphML namespace "
                          f"({reader.NS_GRAPHML}); is it GraphML?")
    ns = f"{{{reader.NS_GRAPHML}}}"
    seen = set()
    for node in graphs[0].iter(f"{ns}node"):
        nid = node.get("id")
        if nid in seen:
            raise FormatError(f"{str(path)!r}: node id {nid!r} appears twice (each grain must be one node)")
        seen.add(nid)
    _check_edge_ends(path, graphs[0], ns, seen)
    try:
        keys, defaults = reader.find_graphml_keys(tree)
        g = reader.make_graph(graphs[0], keys, defaults)
    except Exception as exc:  # networkx raises NetworkXError, KeyError, ValueError ...
        where = _bad_value(graphs[0], ns, keys if "keys" in locals() else {})
        raise FormatError(f"{str(path)!r}: invalid GraphML{where} ({type(exc).__name__}: {exc})") from None
    nodes = list(g.nodes)
    try:
        as_int = [int(v) for v in nodes]
        if all(str(a) == v for a, v in zip(as_int, nodes)):
            import networkx as nx

            g = nx.relabel_nodes(g, dict(zip(nodes, as_int)), copy=True)
    except ValueError:
        pass
    return g


def _check_edge_ends(path, graph, ns, nodes):
    """Every edge joins two declared nodes (networkx would add the missing one without coordinates)."""
    for k, el in enumerate(graph.iter(f"{ns}edge"), start=1):
        ends = (el.get("source"), el.get("target"))
        for role, nid in zip(("source", "target"), ends):
            if nid not in nodes:
                name = f" id={el.get('id')!r}" if el.get("id") is not None else ""
                raise FormatError(f"{str(path)!r}: edge {k}{name} ({ends[0]!r} -> {ends[1]!r}) has {role} node "
                                  f"{nid!r}, which the graph does not declare (no <node id={nid!r}>)")


def _bad_value(graph, ns, keys):
    """``" at node '10', attribute 'x' = 'one'"``: the first value its declared type cannot read."""
    for tag in ("node", "edge"):
        for el in graph.iter(f"{ns}{tag}"):
            for d in el.findall(f"{ns}data"):
                key = keys.get(d.get("key"), {})
                typ = key.get("type")
                if typ in (int, float):
                    try:
                        typ(d.text)
                    except (TypeError, ValueError):
                        who = (f"node {el.get('id')!r}" if tag == "node" else
                               f"edge {el.get('source')!r}-{el.get('target')!r}")
                        return f" at {who}, attribute {key.get('name')!r} = {d.text!r}"
    return ""


def _ordered(df, lead, order):
    rest = [c for c in order if c in df.columns]
    rest += [c for c in df.columns if c not in rest and c not in lead]
    return df[lead + rest]


def graphml_tables(g, source=None):
    """Normal-form grains and contacts tables from a graph written by :func:`write_graphml`."""
    nodes = list(g.nodes)
    gr = pd.DataFrame([g.nodes[v] for v in nodes], index=pd.RangeIndex(len(nodes)))
    gr.insert(0, "id", nodes)
    gr = _ordered(_restore_text(gr, g, "grain"), ["id"], str(g.graph.get("granet_grain_columns", "")).split())
    edges = list(g.edges(data=True))
    ct = pd.DataFrame([d for _, _, d in edges], index=pd.RangeIndex(len(edges)))
    ct.insert(0, "i", [u for u, _, _ in edges])
    ct.insert(1, "j", [v for _, v, _ in edges])
    ct = _ordered(_restore_text(ct, g, "contact"), ["i", "j"], str(g.graph.get("granet_contact_columns", "")).split())
    gr.attrs = {"source": source}
    ct.attrs = {"source": source}
    if g.graph.get("periods"):
        gr.attrs["periods"] = [float(v) for v in str(g.graph["periods"]).split()]
    where = repr(str(source)) if source is not None else "the graph"
    for df, key in ((gr, "granet_grain_meta"), (ct, "granet_contact_meta")):
        if g.graph.get(key):
            df.attrs.update(from_json(str(g.graph[key]), f"{where} (graph attribute {key})"))
    if g.graph.get("granet_wall_rows"):
        ct = _with_wall_rows(ct, str(g.graph["granet_wall_rows"]), where)
    return gr, ct


def _with_wall_rows(ct, text, where):
    """The contacts table with the wall rows (grain-wall contacts) kept as a graph attribute."""
    try:
        rows = pd.DataFrame(json.loads(text))
    except ValueError as exc:
        raise FormatError(f"{where}: graph attribute granet_wall_rows is not a JSON table ({exc})") from None
    if "i" not in rows.columns:
        raise FormatError(f"{where}: graph attribute granet_wall_rows has no column 'i'")
    attrs = dict(ct.attrs)
    out = pd.concat([ct, rows], ignore_index=True) if len(ct) else rows.reindex(columns=list(ct.columns) + [
        c for c in rows.columns if c not in ct.columns])
    out.attrs = attrs
    return out


def _wall_json(rows):
    """Wall rows as JSON ``{column: [values]}`` (floats exactly; NaN for an empty cell)."""
    return json.dumps({str(c): rows[c].tolist() for c in rows.columns}, allow_nan=True)


def _py(v):
    if isinstance(v, (np.bool_, bool)):
        return bool(v)
    if isinstance(v, (np.integer,)):
        return int(v)
    if isinstance(v, (np.floating, float)):
        return float(v)
    return v if isinstance(v, (int, str)) else str(v)


def write_graphml(path, grains, contacts=None, directed=False):
    """Write a network with node and edge attributes to GraphML, atomically.

    Parameters
    ----------
    path : path
    grains : DataFrame or Packing
        Normal-form grains table (node ``id`` = the ``id`` column; other
        columns become node attributes), or a Packing (converted with
        :func:`granet.io.to_tables`).
    contacts : DataFrame or GrainGraph, optional
        Contacts table (``i``, ``j`` external ids; other columns become edge
        attributes), or a Contacts/Neighbours graph on ``grains``.
    directed : bool
        Write a directed graph (e.g. transmission edges ``i → j``).

    Examples
    --------
    >>> import granet as gn, tempfile, os
    >>> pk = gn.Packing([[0.0, 1.0], [2.0, 1.0]], 1.0)
    >>> path = os.path.join(tempfile.mkdtemp(), "k.graphml")
    >>> gn.io.write_graphml(path, pk, gn.contacts(pk))
    >>> gn.io.read_contacts(path)[["i", "j"]].values.tolist()
    [[0, 1]]
    """
    import networkx as nx

    from ..network import GrainGraph
    from ..packing import Packing
    from ._args import file_path, kind_of
    from .tables._normal import to_tables

    fn = "write_graphml"
    file_path(fn, path, "path, grains, contacts=None, directed=False", grains)
    kind_of(fn, "grains", grains, (pd.DataFrame, Packing), "a grains DataFrame or a Packing")
    kind_of(fn, "contacts", contacts, (pd.DataFrame, GrainGraph), "a contacts DataFrame or a Contacts graph",
            optional=True)
    kind_of(fn, "directed", directed, (bool, np.bool_), "True or False")
    if isinstance(grains, pd.DataFrame) and isinstance(contacts, GrainGraph):
        if contacts.packing is None:
            raise InputError(f"{fn}: a contacts graph without a packing has no grain ids to name its ends; "
                             "pass the contacts table (granet.io.to_tables) or the Packing as grains")
        contacts = to_tables(contacts.packing, contacts)[1]
    if not isinstance(grains, pd.DataFrame):
        grains, ct = to_tables(grains, contacts if contacts is not None and not isinstance(contacts, pd.DataFrame) else None)
        if contacts is not None and not isinstance(contacts, pd.DataFrame):
            contacts = ct
    if "id" not in grains.columns:
        raise InputError("grains must have an 'id' column")
    g = nx.DiGraph() if directed else nx.Graph()
    if grains.attrs.get("periods"):
        g.graph["periods"] = " ".join(repr(float(v)) for v in grains.attrs["periods"])
    if meta_of(grains.attrs):
        g.graph["granet_grain_meta"] = to_json(meta_of(grains.attrs))
    if contacts is not None and meta_of(contacts.attrs):
        g.graph["granet_contact_meta"] = to_json(meta_of(contacts.attrs))
    if contacts is not None and "j" in contacts.columns:
        wall = (contacts["j"] == -1).to_numpy().copy()
        if "wall" in contacts.columns:
            wall |= (contacts["wall"].notna() & (contacts["wall"].astype(str) != "")).to_numpy()
        if wall.any():  # a wall is no node: its rows travel as a graph attribute
            g.graph["granet_wall_rows"] = _wall_json(contacts[wall])
            attrs = dict(contacts.attrs)
            contacts = contacts[~wall]
            contacts.attrs = attrs
    cols = [c for c in grains.columns if c != "id"]
    g.graph["granet_grain_columns"] = " ".join(map(str, cols))
    g.graph["granet_grain_text"] = " ".join(_text_columns(grains, cols))
    recs = grains[cols].to_dict("records")
    for nid, rec in zip(grains["id"].tolist(), recs):
        g.add_node(_py(nid), **{str(k): _py(v) for k, v in rec.items() if not _missing(v)})
    if contacts is not None:
        for c in ("i", "j"):
            if c not in contacts.columns:
                raise InputError(f"contacts must have columns 'i' and 'j' (missing {c!r})")
        ecols = [c for c in contacts.columns if c not in ("i", "j")]
        g.graph["granet_contact_columns"] = " ".join(map(str, ecols))
        g.graph["granet_contact_text"] = " ".join(_text_columns(contacts, ecols))
        erecs = contacts[ecols].to_dict("records")
        for a, b, rec in zip(contacts["i"].tolist(), contacts["j"].tolist(), erecs):
            g.add_edge(_py(a), _py(b), **{str(k): _py(v) for k, v in rec.items() if not _missing(v)})
    with atomic_path(path) as tmp:
        nx.write_graphml(g, str(tmp))


def _text_columns(df, cols):
    """The text columns among ``cols`` (their empty strings must survive the round trip)."""
    return [str(c) for c in cols if df[c].dtype == object or pd.api.types.is_string_dtype(df[c])]


def _restore_text(df, g, kind):
    """Empty strings that a GraphML reader dropped (networkx < 3.3 skips ``<data/>``) put back."""
    for c in str(g.graph.get(f"granet_{kind}_text", "")).split():
        if c in df.columns:
            df[c] = df[c].fillna("")
        elif len(df):
            df[c] = ""
    return df


def _missing(v):
    return v is None or (isinstance(v, float) and math.isnan(v))


def read_graphml_grains(path, max_bytes=MAX_GRAPHML_BYTES):
    gr, _ = graphml_tables(read_graphml(path, max_bytes), str(path))
    if len(gr) == 0:  # a graph without nodes: an empty (valid) grains table
        for c in ("x", "y", "r"):
            if c not in gr.columns:
                gr[c] = np.zeros(0)
    for c in [c for c in ("x", "y", "z", "r") if c in gr.columns]:  # a node without it: name the node
        miss = gr[c].isna().to_numpy()
        if miss.any():
            nid = gr["id"].iloc[int(np.flatnonzero(miss)[0])]
            raise FormatError(f"{str(path)!r}: node {str(nid)!r} has no {c!r} value, which other nodes have "
                              f"(each grain needs x, y [, z] and r)")
    return check_grains(gr)


def read_graphml_contacts(path, max_bytes=MAX_GRAPHML_BYTES):
    _, ct = graphml_tables(read_graphml(path, max_bytes), str(path))
    if "wall" in ct.columns:
        ct["wall"] = ct["wall"].fillna("")
    return check_contacts(ct)
