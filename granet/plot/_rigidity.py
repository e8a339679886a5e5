"""Pictures of rigidity and force-network topology: rigid clusters over the packing,
persistence diagrams and Betti curves."""

import numpy as np

from .._errors import InputError
from ._common import axes, labelled
from ._pictures import _disks, _frame

__all__ = ["rigid_clusters", "persistence_diagram", "betti_curves"]


def rigid_clusters(pk, rigidity, ax=None, cmap="tab20", width=2.0):
    """The rigid clusters drawn over a 2D packing: grey disks, each contact of a cluster a
    segment between the centres coloured by its cluster (black: in no cluster, thin).

    Parameters
    ----------
    pk : Packing
        2D.
    rigidity : Rigidity
        From :func:`granet.rigidity.rigid_clusters` on ``pk``.
    ax : matplotlib Axes, optional
    cmap : str
    width : float
        Line width of cluster contacts.

    Returns
    -------
    Axes

    Examples
    --------
    >>> import matplotlib; matplotlib.use("Agg")
    >>> import granet as gn
    >>> pk, K = gn.generate.deposition(60, seed=0)
    >>> ax = gn.plot.rigid_clusters(pk, gn.rigidity.rigid_clusters(pk, K))
    >>> len(ax.collections)
    3
    """
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection

    if pk.dim != 2:
        raise InputError("rigid_clusters draws 2D packings")
    ax = axes(ax)
    xy, r = pk.centres, pk.radii
    _disks(ax, xy, r, facecolors="0.92", edgecolors="0.7")
    c = rigidity.contacts
    g = c[c.j.to_numpy() >= 0]
    i, j = g.i.to_numpy(), g.j.to_numpy()
    seg = np.stack([xy[i], xy[i] + pk.displacement(i, j)], axis=1) if len(g) else np.zeros((0, 2, 2))
    lab = g.cluster.to_numpy()
    on = lab >= 0
    ax.add_collection(LineCollection(seg[~on], colors="k", linewidths=0.4, zorder=2))
    colours = plt.get_cmap(cmap)(lab[on] % 20 / 19.0) if on.any() else np.zeros((0, 4))
    ax.add_collection(LineCollection(seg[on], colors=colours, linewidths=width, zorder=3))
    _frame(ax, pk, xy, r)
    return ax


def persistence_diagram(topology, ax=None):
    """The β0 and β1 persistence diagrams (birth against death force; essential classes at
    death 0, hollow), with the diagonal.

    Examples
    --------
    >>> import matplotlib; matplotlib.use("Agg")
    >>> import granet as gn
    >>> K = gn.Contacts(3, [[0, 1], [1, 2]], attrs={"fn": [2.0, 1.0]})
    >>> ax = gn.plot.persistence_diagram(gn.analysis.force_topology(K))
    >>> ax.get_xlabel()
    'birth (force)'
    """
    ax = axes(ax)
    dg = topology.diagram
    top = float(dg.birth.max()) if len(dg) else 1.0
    ax.plot([0, top], [0, top], color="0.6", lw=0.8, label="diagonal")
    for dim, colour in ((0, "C0"), (1, "C3")):
        s = dg[dg.dim == dim]
        ess = s.essential.to_numpy()
        ax.scatter(s.birth[~ess], s.death[~ess], s=12, color=colour, label=f"β{dim}")
        ax.scatter(s.birth[ess], s.death[ess], s=30, facecolors="none", edgecolors=colour,
                   label=f"β{dim} essential")
    return labelled(ax, "birth (force)", "death (force)", fontsize="small")


def betti_curves(topology, ax=None):
    """β0 and β1 of the contacts with force ≥ threshold, against the threshold.

    Examples
    --------
    >>> import matplotlib; matplotlib.use("Agg")
    >>> import granet as gn
    >>> K = gn.Contacts(3, [[0, 1], [1, 2]], attrs={"fn": [2.0, 1.0]})
    >>> ax = gn.plot.betti_curves(gn.analysis.force_topology(K))
    >>> len(ax.lines)
    2
    """
    ax = axes(ax)
    b = topology.betti
    ax.step(b.threshold, b.b0, where="post", label="β0 (clusters)")
    ax.step(b.threshold, b.b1, where="post", label="β1 (loops)")
    ax.invert_xaxis()
    return labelled(ax, "force threshold", "Betti number", fontsize="small")
