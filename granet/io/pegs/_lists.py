"""Photoelastic solver tables (PeGS-style): headerless CSV positions and adjacency lists.

Positions are image coordinates in pixels: **y grows downward**. Say so when
building the packing, ``gn.io.from_tables(grains, contacts, down=(0, 1))`` (CLI
``--down 0,1``): the floor is then the wall at the largest y (``ymax``), the top
surface is at the smallest y, and every result equals that of the y-mirrored
frame under the default gravity. Pictures are drawn upright.
"""

import warnings

import numpy as np
import pandas as pd

from ..._errors import GranetWarning, InputError
from .._common import fail, line_of, read_delimited, to_numeric
from ..tables._normal import check_contacts, check_grains
from ._edges import edge_walls

__all__ = ["read_pegs_grains", "read_pegs_contacts", "pegs_frames", "EDGE_WALLS"]

#: Wall names of the PeGS ``edge`` flags in the rectangular cell of the public data
#: (undocumented upstream; coordinates of the file): -1/+1 the x walls, -2/+2 the y
#: walls. The readers do not assume it: they read each flag's wall from the geometry
#: (:func:`granet.io.pegs._edges.edge_walls`), which gives this map for that data.
EDGE_WALLS = {-1: "xmin", 1: "xmax", -2: "ymin", 2: "ymax"}

_POS = ["frame", "id", "x", "y", "r", "edge"]
_ADJ = ["frame", "id1", "id2", "ft", "fn"]


def _read(path, names, what):
    df = read_delimited(path, delimiter=",", header=False)
    if df.shape[1] != len(names):
        fail(f"a PeGS {what} file has {len(names)} columns ({', '.join(names)}), this one has {df.shape[1]}",
             path, df.attrs["line_offset"])
    df.columns = names
    return df


def _select(df, frame, path):
    fr = to_numeric(df, "frame", "frame", integer=True)
    frames = pd.unique(fr)
    if isinstance(frame, str) and frame == "all":
        return df, fr
    if frame is None or (isinstance(frame, str) and frame == "last"):
        frame = frames[-1] if len(frames) else None
    elif isinstance(frame, str) and frame == "first":
        frame = frames[0]
    if frame is not None and frame not in frames:
        raise InputError(f"{str(path)!r} has no frame {frame!r}; it has {list(frames)[:10]}")
    keep = fr == frame
    return df[keep], fr[keep]


def pegs_frames(path):
    """The frame labels of a PeGS positions or adjacency file, in file order."""
    df = read_delimited(path, delimiter=",", header=False)
    return pd.unique(to_numeric(df, 0, "frame", integer=True)).tolist()


def read_pegs_grains(path, frame=None):
    """Grains from a PeGS ``particle_positions`` file (``frame, id, x, y, r, edge``).

    ``frame=None`` (or ``"last"``) takes the last frame, ``"first"`` the first,
    an int that frame, ``"all"`` every frame (then ids repeat across frames
    and the table keeps ``frame``; select one before :func:`from_tables`).
    """
    df = _read(path, _POS, "positions")
    df, fr = _select(df, frame, path)
    out = pd.DataFrame({"id": df["id"], "x": df["x"], "y": df["y"], "r": df["r"]}, index=df.index)
    out["edge"] = to_numeric(df, "edge", "edge flag", integer=True)
    out["frame"] = fr
    out.attrs = dict(df.attrs)
    if isinstance(frame, str) and frame == "all":
        out = out.copy()
        for f, g in out.groupby("frame", sort=False):
            g.attrs = dict(out.attrs)
            check_grains(g.drop(columns="frame"))
        return out
    return check_grains(out)


def read_pegs_contacts(path, frame=None, merge="mean", negative="keep", walls=None, grains=None,
                       cell="auto"):
    """Contacts from a PeGS ``Adjacency_list`` file (``frame, id1, id2, f_tangential, f_normal``).

    Parameters
    ----------
    merge : {"mean", "first"}
        PeGS solves each grain separately, so a contact usually appears twice,
        once from each side, with different values. ``"mean"`` (default)
        averages ``fn`` and ``ft`` of the two rows; ``"first"`` keeps the row
        listed first. Both keep the two values as ``fn_ij``/``fn_ji`` and
        ``ft_ij``/``ft_ji`` (``ij`` = the row whose ``id1`` is ``i``; NaN when
        the contact is listed from one side only) and ``sides`` (1 or 2).
    negative : {"keep", "zero", "drop", "error"}
        Rows with ``f_normal < 0`` (tension, a fit artefact for
        cohesionless grains) are reported in ``attrs["report"]["negative"]``
        and a :class:`GranetWarning`; ``"keep"`` leaves them (the measured
        rule then gives them no weight when they pull a grain down),
        ``"zero"`` sets them to 0, ``"drop"`` removes those rows before
        merging, ``"error"`` refuses the file.
    walls : dict, optional
        Names of negative ``id2`` codes; default ``{-1: "wall"}``. Wall
        contacts become rows with ``j = -1`` and ``wall`` = the name.
    grains : DataFrame, optional
        The positions table (from :func:`read_pegs_grains`); when given, a
        wall contact of a grain with a non-zero ``edge`` flag is named after
        the wall that flag denotes, read from the geometry of the flagged
        grains: ``xmin``, ``xmax``, ``ymin``, ``ymax`` in a rectangular cell,
        ``inner``, ``outer`` in an annulus (see ``cell``).
    cell : {"auto", "rectangle", "annulus"} or dict
        Shape of the cell for naming the flags (default: decided from the
        geometry, :func:`granet.io.pegs._edges.edge_walls`), or ``{flag: wall}``.
        The names used are in ``attrs["report"]["edge_walls"]`` and
        ``["cell"]``.

    Notes
    -----
    ``attrs["report"]`` holds DataFrames ``negative`` (the raw rows),
    ``one_sided`` (grain-grain contacts listed from one side only) and the
    counts ``rows``, ``contacts``, ``wall_contacts``. The sign convention of
    ``f_tangential`` is PeGS's own (undocumented upstream); it is kept as given.
    """
    if merge not in ("mean", "first"):
        raise InputError(f"merge must be 'mean' or 'first', got {merge!r}")
    if negative not in ("keep", "zero", "drop", "error"):
        raise InputError(f"negative must be 'keep', 'zero', 'drop' or 'error', got {negative!r}")
    walls = {-1: "wall"} if walls is None else dict(walls)
    raw = _read(path, _ADJ, "adjacency")
    raw, fr = _select(raw, frame, path)
    src = raw.attrs["source"]
    i = to_numeric(raw, "id1", "grain id1", integer=True)
    j = to_numeric(raw, "id2", "grain id2", integer=True)
    fn = to_numeric(raw, "fn", "normal force")
    ft = to_numeric(raw, "ft", "tangential force")
    neg = fn < 0
    neg_rows = pd.DataFrame({"line": [line_of(raw, k) for k in raw.index[neg]], "frame": fr[neg],
                             "id1": i[neg], "id2": j[neg], "fn": fn[neg]})
    if neg.any():
        if negative == "error":
            k = int(np.flatnonzero(neg)[0])
            fail(f"normal force {fn[k]} is negative ({int(neg.sum())} such rows)", src,
                 line_of(raw, raw.index[k]))
        act = {"keep": "kept", "zero": "set to 0", "drop": "dropped"}[negative]
        warnings.warn(f"{str(src)!r}: {int(neg.sum())} rows have a negative normal force ({act}; "
                      "see attrs['report']['negative'])", GranetWarning, stacklevel=3)
        if negative == "zero":
            fn = np.where(neg, 0.0, fn)
        elif negative == "drop":
            keep = ~neg
            raw, fr, i, j, fn, ft = raw[keep], fr[keep], i[keep], j[keep], fn[keep], ft[keep]
    is_wall = j < 0
    unknown = is_wall & ~np.isin(j, list(walls))
    if unknown.any():
        k = int(np.flatnonzero(unknown)[0])
        fail(f"id2 = {j[k]} is negative but not a known wall code {sorted(walls)} (pass walls=)", src,
             line_of(raw, raw.index[k]))
    self_ = i == j
    if self_.any():
        k = int(np.flatnonzero(self_)[0])
        fail(f"contact joins grain {i[k]} to itself", src, line_of(raw, raw.index[k]))
    # grain-grain rows: merge the two directions (vectorised group-by on the undirected key)
    gi, gj = i[~is_wall], j[~is_wall]
    lab = raw.index.to_numpy()[~is_wall]
    g = pd.DataFrame({"frame": fr[~is_wall], "a": np.minimum(gi, gj), "b": np.maximum(gi, gj),
                      "fwd": gi < gj, "fn": fn[~is_wall], "ft": ft[~is_wall], "label": lab})
    dup = g.duplicated(["frame", "a", "b", "fwd"])
    if dup.any():
        k = int(np.flatnonzero(dup.to_numpy())[0])
        fail(f"contact {gi[k]} -> {gj[k]} is listed twice in the same direction", src,
             line_of(raw, lab[k]))
    fw = g[g["fwd"]].set_index(["frame", "a", "b"])
    bw = g[~g["fwd"]].set_index(["frame", "a", "b"])
    both = fw[["fn", "ft", "label"]].merge(bw[["fn", "ft", "label"]], how="outer", left_index=True,
                                           right_index=True, suffixes=("_ij", "_ji"))
    first_lab = np.fmin(both["label_ij"].to_numpy(float), both["label_ji"].to_numpy(float))
    both = both.assign(_order=first_lab).sort_values("_order")
    sides = both["fn_ij"].notna().to_numpy().astype(int) + both["fn_ji"].notna().to_numpy().astype(int)
    if merge == "mean":
        mfn = both[["fn_ij", "fn_ji"]].mean(axis=1).to_numpy()
        mft = both[["ft_ij", "ft_ji"]].mean(axis=1).to_numpy()
    else:
        ij_first = both["label_ij"].fillna(np.inf).to_numpy() <= both["label_ji"].fillna(np.inf).to_numpy()
        mfn = np.where(ij_first, both["fn_ij"], both["fn_ji"])
        mft = np.where(ij_first, both["ft_ij"], both["ft_ji"])
    idx = both.index.to_frame(index=False)
    out = pd.DataFrame({
        "i": idx["a"].to_numpy(), "j": idx["b"].to_numpy(), "fn": mfn, "ft": mft,
        "fn_ij": both["fn_ij"].to_numpy(), "fn_ji": both["fn_ji"].to_numpy(),
        "ft_ij": both["ft_ij"].to_numpy(), "ft_ji": both["ft_ji"].to_numpy(),
        "sides": sides, "frame": idx["frame"].to_numpy(), "wall": "",
    }, index=pd.Index(both["_order"].to_numpy().astype(np.int64)))
    wl = raw.index.to_numpy()[is_wall]
    wdf = pd.DataFrame({"i": i[is_wall], "j": -1, "fn": fn[is_wall], "ft": ft[is_wall],
                        "fn_ij": fn[is_wall], "fn_ji": np.nan, "ft_ij": ft[is_wall], "ft_ji": np.nan,
                        "sides": 1, "frame": fr[is_wall],
                        "wall": [walls[int(v)] for v in j[is_wall]] if is_wall.any() else []},
                       index=pd.Index(wl))
    flag_names, shape = {}, "none"
    if grains is not None and "edge" in grains.columns:
        gx = grains  # with frame="all": the geometry of the last frame names the flags
        if "frame" in grains.columns and len(grains):
            gx = grains[grains["frame"] == grains["frame"].iloc[-1]]
        flag_names, shape = edge_walls(gx["x"], gx["y"], gx["r"], gx["edge"], cell)
    if flag_names and len(wdf):
        edge = pd.Series(grains["edge"].to_numpy(), index=grains["id"].to_numpy())
        edge = edge[~edge.index.duplicated(keep="last")]
        e = edge.reindex(wdf["i"].to_numpy()).fillna(0).astype(int).to_numpy()
        named = pd.Series(flag_names, dtype=object).reindex(e).fillna("").to_numpy(dtype=object)
        wdf["wall"] = np.where(named != "", named, wdf["wall"].to_numpy(dtype=object))
    out = pd.concat([out, wdf]).sort_index()
    out.attrs = {"source": src, "line_offset": raw.attrs["line_offset"]}
    one = out[(out["sides"] == 1) & (out["wall"] == "")]
    out.attrs["report"] = {
        "rows": int(len(raw)), "contacts": int((out["wall"] == "").sum()),
        "wall_contacts": int(is_wall.sum()), "negative": neg_rows,
        "one_sided": one[["frame", "i", "j", "fn", "ft"]].reset_index(drop=True),
        "cell": shape, "edge_walls": flag_names,
    }
    if len(one):
        warnings.warn(f"{str(src)!r}: {len(one)} grain-grain contacts are listed from one side only "
                      "(see attrs['report']['one_sided'])", GranetWarning, stacklevel=3)
    if isinstance(frame, str) and frame == "all":
        return out
    return check_contacts(out.drop(columns="frame").assign(frame=out["frame"]))
