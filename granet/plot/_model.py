"""Where the scalar model misses the measured loads: an error map and the error by kind of grain."""

import numpy as np

from .._errors import InputError
from ._common import axes, view
from ._pictures import _disks, _frame

__all__ = ["model_errors", "model_error_by_flag", "measured_forces"]

#: Kinds of grain of :func:`granet.analysis.model_loads` shown by :func:`model_error_by_flag`.
KINDS = (("bulk", "bulk"), ("near_wall", "near a wall"), ("arch", "under arches"),
         ("wedged", "friction-wedged"), ("floor", "on the floor"))


def _rel(loads, rule):
    col = "rel_" + rule
    if col not in loads.columns:
        have = [c[4:] for c in loads.columns if c.startswith("rel_")]
        raise InputError(f"loads has no rule {rule!r}; it has {have}")
    return loads[col].to_numpy(float)


def model_errors(pk, loads, rule="uniform", ax=None, cmap="RdBu_r", limit=1.0, colorbar=True,
                 mode="slice", axis=0, position=None):
    r"""The grains coloured by a rule's relative error :math:`(w_j - W_j)/W_j` against the measurement.

    Red: the rule puts more load on the grain than the measured forces do;
    blue: less. Colours saturate at ``±limit``.

    Parameters
    ----------
    pk : Packing
    loads : DataFrame
        :func:`granet.analysis.model_loads` of this packing (rows in grain order).
    rule : str
        A rule or solution of ``loads``.
    ax : matplotlib Axes, optional
    cmap : str
    limit : float
    colorbar : bool
    mode, axis, position
        How a 3D packing is shown, see :func:`granet.plot.view`.

    Returns
    -------
    Axes

    Examples
    --------
    >>> import matplotlib; matplotlib.use("Agg")
    >>> import granet as gn
    >>> pk, K = gn.generate.deposition(60, seed=0)
    >>> L = gn.analysis.model_loads(pk, K, rules=("uniform",), forces=gn.forces.solve(pk, K))
    >>> ax = gn.plot.model_errors(pk, L, "uniform")
    >>> len(ax.collections)
    1
    """
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import Normalize
    import matplotlib

    if len(loads) != pk.n:
        raise InputError(f"loads has {len(loads)} rows, the packing has {pk.n} grains")
    e = _rel(loads, rule)
    ax = axes(ax)
    shown, xy, r = view(pk, mode, axis, position)
    norm = Normalize(-limit, limit)
    cm = matplotlib.colormaps[cmap]
    colours = cm(norm(np.nan_to_num(e[shown], nan=0.0)))
    _disks(ax, xy, r, facecolors=colours, edgecolors="0.5")
    if colorbar:
        ax.figure.colorbar(ScalarMappable(norm, cm), ax=ax, shrink=0.8,
                           label=f"({rule} − measured) / measured")
    _frame(ax, pk, xy, r)
    return ax


def model_error_by_flag(loads, rules=None, ax=None):
    """Median relative error of each rule by kind of grain: bulk, near walls, under arches, wedged, floor.

    Parameters
    ----------
    loads : DataFrame
        :func:`granet.analysis.model_loads`.
    rules : sequence of str, optional
        Default: every rule and solution of ``loads``.
    ax : matplotlib Axes, optional

    Returns
    -------
    Axes

    Examples
    --------
    >>> import matplotlib; matplotlib.use("Agg")
    >>> import granet as gn
    >>> pk, K = gn.generate.deposition(60, seed=0)
    >>> L = gn.analysis.model_loads(pk, K, rules=("uniform", "balance"), forces=gn.forces.solve(pk, K))
    >>> ax = gn.plot.model_error_by_flag(L)
    >>> len(ax.patches)   # 2 rules × 5 kinds of grain
    10
    """
    if rules is None:
        rules = [c[4:] for c in loads.columns if c.startswith("rel_")]
    ax = axes(ax)
    flags = {k: loads[k].to_numpy(bool) for k, _ in KINDS if k != "bulk" and k in loads.columns}
    bulk = ~np.logical_or.reduce(list(flags.values())) if flags else np.ones(len(loads), bool)
    masks = [bulk if k == "bulk" else flags.get(k, np.zeros(len(loads), bool)) for k, _ in KINDS]
    x = np.arange(len(KINDS))
    width = 0.8 / max(len(rules), 1)
    for k, rule in enumerate(rules):
        e = np.abs(_rel(loads, rule))
        med = [float(np.nanmedian(e[m])) if np.isfinite(e[m]).any() else 0.0 for m in masks]
        ax.bar(x + (k - (len(rules) - 1) / 2) * width, med, width, label=rule)
    ax.set_xticks(x, [f"{lab}\n(n = {int(m.sum())})" for (_, lab), m in zip(KINDS, masks)])
    ax.set_ylabel("median |w − W| / W")
    if rules:
        ax.legend(frameon=False)
    return ax


def measured_forces(pk, K, forces=None, ax=None, cmap="inferno_r", width=4.0, colorbar=True,
                    mode="slice", axis=0, position=None):
    """The measured contact network: a segment per contact, width and colour by the force magnitude.

    Parameters
    ----------
    pk : Packing
    K : Contacts
    forces : ndarray (M, D) or (M,), optional
        Per contact of ``K.pairs`` (default ``K.attrs["force"]``).
    ax : matplotlib Axes, optional
    cmap : str
    width : float
        Line width (points) of the largest force.
    colorbar : bool
    mode, axis, position
        How a 3D packing is shown, see :func:`granet.plot.view`.

    Returns
    -------
    Axes

    Examples
    --------
    >>> import matplotlib; matplotlib.use("Agg")
    >>> import numpy as np, granet as gn
    >>> pk = gn.Packing([[0.0, 1.0], [0.0, 3.0]], 1.0)
    >>> ax = gn.plot.measured_forces(pk, gn.contacts(pk), forces=np.array([[0.0, 1.0]]))
    >>> [type(c).__name__ for c in ax.collections]
    ['EllipseCollection', 'LineCollection']
    """
    from matplotlib.collections import LineCollection

    from ._common import segments

    f = K.attrs.get("force") if forces is None else forces
    if f is None:
        raise InputError("the contacts carry no forces; give forces=")
    f = np.asarray(f, float)
    if f.shape[0] != K.n_pairs:
        raise InputError(f"forces has {f.shape[0]} rows, K has {K.n_pairs} contacts")
    mag = np.linalg.norm(f, axis=1) if f.ndim == 2 else np.abs(f)
    ax = axes(ax)
    shown, xy, r = view(pk, mode, axis, position)
    _disks(ax, xy, r, facecolors="0.93", edgecolors="0.7")
    p = np.asarray(K.pairs)
    seg, keep = segments(pk, p[:, 0], p[:, 1], shown, axis)
    m = mag[keep]
    top = float(m.max()) if m.size else 0.0
    if top > 0:
        order = np.argsort(m, kind="stable")
        lc = LineCollection(seg[order], linewidths=0.2 + width * m[order] / top, cmap=cmap,
                            zorder=2, capstyle="round")
        lc.set_array(m[order])
        lc.set_clim(0.0, top)
        ax.add_collection(lc)
        if colorbar:
            ax.figure.colorbar(lc, ax=ax, label="contact force |f|", shrink=0.8)
    _frame(ax, pk, xy, r)
    return ax
