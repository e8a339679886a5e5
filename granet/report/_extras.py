"""Optional report tables: rigidity and force-network topology (``granet analyze
--rigidity --topology``)."""

import numpy as np

__all__ = ["extra_tables"]


def extra_tables(a, pk, K, rigidity=False, topology=False, mu=None):
    """The rigidity and topology tables of an analysis, ``{name: DataFrame}``.

    - ``rigid_clusters`` (one row per contact: ``i``, ``j`` external ids, ``-1``
      for a wall; ``wall``, ``cluster``, ``sliding``) and ``rigidity`` (one row:
      ``clusters``, ``largest_grains``, ``largest_contacts``, ``floppy_modes``,
      ``redundant``, ``game``, ...): :func:`granet.rigidity.rigid_clusters`
      with the walls of the data (``K.wall_forces``) and friction ``mu`` when
      given (the frictional game needs measured forces);
    - ``persistence_diagram`` (``dim``, ``birth``, ``death``, ``essential``) and
      ``betti`` (``threshold``, ``b0``, ``b1``):
      :func:`granet.analysis.force_topology` of the measured contact forces
      :math:`|\\mathbf f|`, else of the weight each contact transmits in the
      scalar model (``a.tables["contacts"]["transmitted"]``). Its
      ``a.summary`` gains ``topology_forces`` saying which.

    Parameters
    ----------
    a : Analysis
    pk : Packing
    K : Contacts
    rigidity, topology : bool
    mu : float, optional

    Returns
    -------
    dict of str to DataFrame

    Examples
    --------
    >>> import granet as gn
    >>> pk, K = gn.generate.deposition(60, seed=1)
    >>> a = gn.report.analyze(pk, K, fragility=False, n_boot=5)
    >>> sorted(extra_tables(a, pk, K, rigidity=True, topology=True))
    ['betti', 'persistence_diagram', 'rigid_clusters', 'rigidity']
    """
    out = {}
    if rigidity:
        from ..rigidity import rigid_clusters

        measured = "force" in K.attrs or ("fn" in K.attrs and "ft" in K.attrs)
        r = rigid_clusters(pk, K, mu=mu if measured else None)
        ids = np.asarray(pk.ids) if pk.ids is not None else np.arange(pk.n)
        c = r.contacts
        t = c[["i", "j", "wall", "cluster", "sliding"]].copy()
        t["i"] = ids[c.i.to_numpy()]
        t["j"] = np.where(c.j.to_numpy() >= 0, ids[np.maximum(c.j.to_numpy(), 0)], -1)
        out["rigid_clusters"] = t
        out["rigidity"] = r.summary
    if topology:
        from ..analysis import force_topology

        if "force" in K.attrs or "fn" in K.attrs:
            top, what = force_topology(K), "measured |f|"
        else:
            top = force_topology(K, forces=a.tables["contacts"]["transmitted"].to_numpy(float))
            what = "transmitted weight of the scalar model"
        out["persistence_diagram"] = top.diagram
        out["betti"] = top.betti
        a.summary["topology_forces"] = what
    return out
