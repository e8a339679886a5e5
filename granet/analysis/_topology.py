r"""Persistent homology of the force network (the optional extra ``granet[topology]``: gudhi).

Provenance: the literature's (Kramar, Goullet, Kondic & Mischaikow, PRE 87,
042207 (2013)): the clique (flag) complex of the contact network filtered by
force, from the strongest contacts down. At threshold θ the complex holds the
contacts with :math:`f \ge \theta`, the grains they touch and every triangle of
three such contacts. A grain enters with its strongest contact, a triangle with
its weakest. β0 counts the connected clusters of strong contacts, β1 the loops
of them not filled by triangles. The persistence is computed by gudhi
(Maria, Boissonnat, Glisse & Yvinec, ICMS 2014); granet builds the filtration.

granet's conventions: forces are magnitudes (:math:`|\mathbf f|` of each
grain-grain contact by default; walls are not part of the complex); a class
born at force b dies at force d < b (it lives for :math:`d < \theta \le b`); a
class that never dies (a cluster of the whole network, a loop no triangle
fills) is *essential* and gets ``death = 0``, the threshold at which every
contact is in (it is counted in the Betti numbers at threshold 0 too). Total persistence is :math:`\sum (b - d)` per dimension,
essential classes included.
"""

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from .._errors import InputError
from .._validate import number

__all__ = ["Topology", "force_topology", "diagram_distance"]


def _gudhi():
    try:
        import gudhi
        import gudhi.hera  # noqa: F401
    except ImportError:  # pragma: no cover - the extra is installed with the tests
        raise InputError("persistent homology needs gudhi: pip install 'granet[topology]'") from None
    return gudhi


@dataclass
class Topology:
    """Persistence of a force network (the result of :func:`force_topology`).

    Attributes
    ----------
    diagram : DataFrame, one row per class
        ``dim`` (0 or 1), ``birth`` (force at which it appears), ``death``
        (force at which it dies, < birth; 0 for an essential class),
        ``essential``. Sorted by dim, then birth and death, both descending.
    betti : DataFrame, one row per distinct contact force (descending)
        ``threshold``, ``b0``, ``b1``: the Betti numbers of the complex of
        the contacts with force >= threshold.
    total_persistence : dict
        ``{0: ..., 1: ...}``, :math:`\\sum (b - d)` per dimension.
    """

    diagram: pd.DataFrame
    betti: pd.DataFrame
    total_persistence: dict
    attrs: dict = field(default_factory=dict)


def _forces(K, forces):
    m = K.n_pairs
    if forces is None:
        if "force" in K.attrs:
            f = np.linalg.norm(np.asarray(K.attrs["force"], float).reshape(m, -1), axis=1)
        elif "fn" in K.attrs:
            f = np.abs(np.asarray(K.attrs["fn"], float))
        else:
            raise InputError("the contacts carry no forces (K.attrs['force'] or 'fn'): pass forces=")
    elif isinstance(forces, str):
        if forces not in K.attrs:
            raise InputError(f"forces={forces!r} is not a contact attribute (have: {sorted(K.attrs)})")
        f = np.asarray(K.attrs[forces], float)
        f = np.linalg.norm(f.reshape(m, -1), axis=1) if f.ndim > 1 else f
    else:
        try:
            f = np.asarray(forces, float)
        except (TypeError, ValueError):
            raise InputError("forces must be numbers, one per contact") from None
    if f.shape != (m,):
        raise InputError(f"forces must have one value per contact ({m}), got shape {f.shape}")
    bad = ~np.isfinite(f) | (f < 0)
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        raise InputError(f"forces must be finite and >= 0: contact {k} (grains {K.pairs[k, 0]}-"
                         f"{K.pairs[k, 1]}) has {f[k]}")
    return f


def force_topology(K, forces=None):
    r"""Persistence diagrams, total persistence and Betti curves of a force network.

    Provenance: Kramar, Goullet, Kondic & Mischaikow, PRE 87, 042207 (2013)
    (the module docstring gives the filtration and granet's conventions).

    Parameters
    ----------
    K : Contacts
    forces : array_like (M,), str or None
        One non-negative value per contact of ``K``, the name of a contact
        attribute (vectors: their norm), or None: :math:`|\mathbf f|` from
        ``K.attrs["force"]``, else :math:`|f_n|` from ``K.attrs["fn"]``.

    Returns
    -------
    Topology
        ``diagram`` (``dim``, ``birth``, ``death``, ``essential``), ``betti``
        (``threshold``, ``b0``, ``b1``) and ``total_persistence``.

    Examples
    --------
    A strong triangle and a weaker square sharing grain 2: the square's strong pair of contacts
    is a second cluster until the weakest contacts join it (at 1), closing a loop (essential).

    >>> import granet as gn
    >>> K = gn.Contacts(6, [[0, 1], [1, 2], [0, 2], [2, 3], [3, 4], [4, 5], [5, 2]],
    ...                 attrs={"fn": [5.0, 5.0, 5.0, 1.0, 2.0, 2.0, 1.0]})
    >>> t = force_topology(K)
    >>> t.diagram[["dim", "birth", "death"]].to_numpy().tolist()
    [[0.0, 5.0, 0.0], [0.0, 2.0, 1.0], [1.0, 1.0, 0.0]]
    >>> t.betti.to_numpy().tolist()
    [[5.0, 1.0, 0.0], [2.0, 2.0, 0.0], [1.0, 1.0, 1.0]]
    """
    gudhi = _gudhi()
    from ..network import GrainGraph

    if not isinstance(K, GrainGraph):
        raise InputError(f"K must be Contacts, got {type(K).__name__}")
    f = _forces(K, forces)
    p = np.asarray(K.pairs, np.int64).reshape(-1, 2)
    st = gudhi.SimplexTree()
    if p.shape[0]:
        fmax = np.zeros(K.n_grains)
        np.maximum.at(fmax, p[:, 0], f)
        np.maximum.at(fmax, p[:, 1], f)
        used = np.unique(p)
        st.insert_batch(used[None, :].astype(np.int32), -fmax[used])
        st.insert_batch(p.T.astype(np.int32), -f)
        st.expansion(2)
    st.compute_persistence(persistence_dim_max=True)
    rows = []
    for dim in (0, 1):
        iv = np.asarray(st.persistence_intervals_in_dimension(dim), float).reshape(-1, 2)
        birth, death = -iv[:, 0], -iv[:, 1]
        ess = ~np.isfinite(death)
        death = np.where(ess, 0.0, death)
        rows.append(pd.DataFrame({"dim": np.full(birth.size, dim, np.int64), "birth": birth,
                                  "death": death, "essential": ess}))
    dg = pd.concat(rows, ignore_index=True)
    dg = dg.sort_values(["dim", "birth", "death"], ascending=[True, False, False],
                        kind="stable").reset_index(drop=True)
    thr = np.unique(f)[::-1]
    betti = {"threshold": thr}
    for dim in (0, 1):
        s = dg[dg.dim == dim]
        b = np.sort(s.birth.to_numpy())
        d = np.sort(np.where(s.essential.to_numpy(), -np.inf, s.death.to_numpy()))  # alive at 0
        alive = (b.size - np.searchsorted(b, thr, side="left")) - (d.size - np.searchsorted(d, thr, side="left"))
        betti[f"b{dim}"] = alive.astype(np.int64)
    total = {dim: float((dg.birth - dg.death)[dg.dim == dim].sum()) for dim in (0, 1)}
    return Topology(dg, pd.DataFrame(betti), total, {"contacts": int(p.shape[0])})


def _points(x, dim):
    dg = x.diagram if isinstance(x, Topology) else x
    if not isinstance(dg, pd.DataFrame) or not {"dim", "birth", "death"} <= set(dg.columns):
        raise InputError("diagrams must be force_topology results or DataFrames with dim, birth, death")
    s = dg[dg["dim"].to_numpy() == dim]
    return np.c_[s["death"].to_numpy(float), s["birth"].to_numpy(float)]   # ascending pairs


def diagram_distance(a, b, metric="bottleneck", dim=None, order=1.0):
    r"""Distance between two persistence diagrams (per homology dimension).

    Provenance: the bottleneck and p-Wasserstein distances of persistence
    diagrams (Cohen-Steiner, Edelsbrunner & Harer, Discrete Comput. Geom. 37,
    103 (2007)), with the :math:`L^\infty` ground metric, computed by gudhi
    (hera). Essential classes are points with ``death = 0`` (granet's
    convention, :func:`force_topology`), matched like the others.

    Parameters
    ----------
    a, b : Topology or DataFrame
        Diagrams (``dim``, ``birth``, ``death``).
    metric : {"bottleneck", "wasserstein"}
    dim : int, optional
        0 or 1; default both.
    order : float
        The p of the Wasserstein distance (default 1).

    Returns
    -------
    float, or Series indexed by dim when ``dim`` is None.

    Examples
    --------
    >>> import pandas as pd
    >>> a = pd.DataFrame({"dim": [0, 0], "birth": [5.0, 2.0], "death": [0.0, 1.0]})
    >>> b = pd.DataFrame({"dim": [0], "birth": [5.5], "death": [0.0]})
    >>> diagram_distance(a, b, dim=0), diagram_distance(a, b, "wasserstein", dim=0)
    (0.5, 1.0)
    """
    gudhi = _gudhi()
    if metric not in ("bottleneck", "wasserstein"):
        raise InputError(f"metric must be 'bottleneck' or 'wasserstein', got {metric!r}")
    if dim is None:
        return pd.Series({k: diagram_distance(a, b, metric, k, order) for k in (0, 1)}, name=metric)
    if dim not in (0, 1):
        raise InputError(f"dim must be 0 or 1, got {dim!r}")
    P, Q = _points(a, dim), _points(b, dim)
    if metric == "bottleneck":
        if P.shape[0] == 0 and Q.shape[0] == 0:
            return 0.0
        return float(gudhi.bottleneck_distance(P, Q, 0.0))
    order = number(order, "order", lo=1)
    if P.shape[0] == 0 and Q.shape[0] == 0:
        return 0.0
    return float(gudhi.hera.wasserstein_distance(P, Q, order=order, internal_p=np.inf))
