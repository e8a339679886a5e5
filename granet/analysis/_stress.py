r"""Stress and fabric of a measured force network: grain and packing stress tensors, the stress
profile with depth, the fabric tensor and the strong/weak sub-networks.

Provenance: the grain stress :math:`\sigma_i = V_i^{-1}\sum_c \mathbf r_c\otimes\mathbf f_c`
(Love–Weber; e.g. Christoffersen, Mehrabadi & Nemat-Nasser, J. Appl. Mech. 48, 339 (1981);
Bagi, Mech. Mater. 22, 165 (1996)); the packing (virial) stress
:math:`\sigma = V^{-1}\sum_c \mathbf l_c\otimes\mathbf f_c`; the fabric tensor (Satake 1982;
Oda 1982); the strong/weak networks (Radjai, Wolf, Jean & Moreau, PRL 80, 61 (1998)). The
slab load against the weight above (hydrostatic against Janssen-like screening by side walls)
is granet's own diagnostic.

Sign convention: **compression is positive** (the soil-mechanics one). With ``F`` the force
exerted by grain *i* on grain *j* and ``l`` the branch vector from *i* to *j* (minimum image),
a repulsive contact gives :math:`\mathbf l\otimes\mathbf F` with a positive trace. A wall
contact enters as a "grain" at its contact point: lever arm ``r`` from the centre to the
contact point, force by the grain on the wall (see :mod:`granet.analysis._measured` for how
the walls are read).
"""

import warnings

import numpy as np
import pandas as pd

from .._errors import GranetWarning, InputError
from .._validate import as_float_array
from ._measured import _grain_contacts, _packing, _split, _wall_contacts

__all__ = ["stress_tensors", "packing_stress", "stress_profile", "fabric_tensor",
           "strong_weak_networks"]

_AXES = "xyz"


def _grain_volumes(pk, volumes):
    if volumes is None:
        r = pk.radii
        return np.pi * r**2 if pk.dim == 2 else 4.0 / 3.0 * np.pi * r**3
    v = as_float_array(volumes, "volumes").ravel()
    if v.shape != (pk.n,) or np.any(v <= 0):
        raise InputError(f"volumes must be {pk.n} positive numbers (one per grain)")
    return v


def _moments(pk, K, walls):
    """Per-grain :math:`\\sum_c (-\\mathbf r_c\\otimes\\mathbf f_c)` (N, D, D) (compression positive)
    and the number of contacts it sums."""
    n, d = pk.n, pk.dim
    p, F, _, branch = _grain_contacts(K, pk)
    R = pk.radii
    t = R[p[:, 0]] / (R[p[:, 0]] + R[p[:, 1]])   # the contact point divides the branch as the radii
    r_i = branch * t[:, None]                      # centre of i -> contact
    r_j = -branch * (1 - t)[:, None]               # centre of j -> contact
    g, fw, rw, _, _, _ = _wall_contacts(pk, K, walls)
    # on i the force is -F, on j +F; on a grain the wall pushes with -fw
    who = np.r_[p[:, 0], p[:, 1], g]
    terms = np.concatenate([np.einsum("ka,kb->kab", r_i, F), -np.einsum("ka,kb->kab", r_j, F),
                            np.einsum("ka,kb->kab", rw, fw)])
    S = np.zeros((n, d * d))
    for k in range(d * d):   # D² scatter-adds, vectorised over contacts
        S[:, k] = np.bincount(who, weights=terms.reshape(-1, d * d)[:, k], minlength=n)
    return S.reshape(n, d, d), np.bincount(who, minlength=n)


def _components(S, d):
    """Columns sxx, syy, [szz], sxy, [sxz, syz] of symmetric tensors (..., D, D)."""
    out = {}
    for a in range(d):
        out[f"s{_AXES[a]}{_AXES[a]}"] = S[..., a, a]
    for a in range(d):
        for b in range(a + 1, d):
            out[f"s{_AXES[a]}{_AXES[b]}"] = S[..., a, b]
    return out


def _invariants(S, d):
    """pressure (tr/D), deviatoric sqrt(J2), principal values s1 >= ... and the major direction."""
    vals, vecs = np.linalg.eigh(S)
    vals, vecs = vals[..., ::-1], vecs[..., ::-1]
    p = np.trace(S, axis1=-2, axis2=-1) / d
    dev = S - p[..., None, None] * np.eye(d)
    out = {"pressure": p, "deviatoric": np.sqrt(0.5 * np.sum(dev * dev, axis=(-2, -1)))}
    for k in range(d):
        out[f"s{k + 1}"] = vals[..., k]
    major = vecs[..., :, 0]
    major = np.where((major[..., -1:] < 0) | ((major[..., -1:] == 0) & (major[..., :1] < 0)), -major, major)
    for k in range(d):
        out[f"major_{_AXES[k]}"] = major[..., k]
    if d == 2:
        out["angle"] = np.degrees(np.arctan2(major[..., 1], major[..., 0])) % 180.0
    return out


def stress_tensors(pk, K, walls="auto", volumes=None):
    r"""The stress tensor of every grain from its measured contact (and wall) forces.

    Provenance: the Love–Weber grain stress (Christoffersen, Mehrabadi &
    Nemat-Nasser, J. Appl. Mech. 48, 339 (1981)); the volume and contact-point
    choices are granet's (below).

    :math:`\sigma_i = -\frac{1}{V_i}\sum_{c\ni i}\mathbf r_c\otimes\mathbf f_c`,
    compression positive, over the grain-grain contacts of K and the wall
    contacts: :math:`\mathbf f_c` the force *on* grain *i*, :math:`\mathbf r_c`
    from its centre to the contact point. A grain-grain contact point divides
    the branch vector in the ratio of the radii (the tangency point of touching
    spheres; for overlapping grains it differs from the centre of the overlap
    by O(overlap)). A wall contact's point is the one the data give, or the
    grain's surface point along the wall normal, or along the wall force (see
    the module docstring of :mod:`granet.analysis._measured`). The table holds
    the **symmetric part** :math:`(\sigma+\sigma^T)/2`; the antisymmetric part
    is the torque the contacts leave unbalanced, reported as ``asymmetry``.

    Parameters
    ----------
    pk : Packing
    K : Contacts
        With measured forces (``K.attrs["force"]``).
    walls : "auto", DataFrame or None
        Wall contacts (default ``K.wall_forces``, lumped per grain).
    volumes : array_like, shape (N,), optional
        :math:`V_i`; default the grain's own volume (area πr² in 2D, 4πr³/3 in
        3D). Pass Voronoi-cell volumes for stresses that average to the
        packing's over its whole volume.

    Returns
    -------
    DataFrame, one row per grain
        ``grain``, ``id``, ``contacts`` (grain-grain + wall contacts summed),
        ``volume``, the components ``sxx, syy, sxy`` (3D: ``sxx, syy, szz,
        sxy, sxz, syz``), ``pressure`` (:math:`\mathrm{tr}\,\sigma/D`),
        ``deviatoric`` (:math:`\sqrt{J_2} = \sqrt{s':s'/2}` with s' the
        deviator; in 2D the maximum shear (s1 - s2)/2), the principal values
        ``s1 >= s2 [>= s3]``, the unit major principal direction ``major_x,
        major_y [, major_z]`` (sign: last component >= 0), in 2D its ``angle``
        from the x axis in degrees [0, 180), and ``asymmetry`` (Frobenius norm of
        the antisymmetric part over that of the tensor; 0 for a grain whose
        torques balance). ``df.attrs["packing"]`` is
        :func:`packing_stress` with the summed grain volumes (the
        volume-weighted mean of the rows).

    Examples
    --------
    >>> import numpy as np, granet as gn
    >>> pk = gn.Packing([[0.0, 1.0], [2.0, 1.0]], 1.0)
    >>> K = gn.Contacts(2, [[0, 1]], attrs={"force": [[1.0, 0.0]]}, packing=pk)  # squeezed along x
    >>> s = stress_tensors(pk, K, walls=None)
    >>> (s.sxx * s.volume).round(6).tolist(), s.syy.tolist(), s.angle.tolist()
    ([1.0, 1.0], [0.0, 0.0], [0.0, 0.0])
    """
    pk = _packing(K, pk)
    d = pk.dim
    M, cnt = _moments(pk, K, walls)
    V = _grain_volumes(pk, volumes)
    S = M / V[:, None, None]
    sym = 0.5 * (S + np.swapaxes(S, 1, 2))
    norm = np.linalg.norm(S.reshape(pk.n, -1), axis=1)
    anti = np.linalg.norm((0.5 * (S - np.swapaxes(S, 1, 2))).reshape(pk.n, -1), axis=1)
    ids = np.asarray(pk.ids) if pk.ids is not None else np.arange(pk.n)
    out = {"grain": np.arange(pk.n), "id": ids, "contacts": cnt, "volume": V}
    out.update(_components(sym, d))
    out.update(_invariants(sym, d))
    out["asymmetry"] = np.divide(anti, norm, out=np.zeros(pk.n), where=norm > 0)
    df = pd.DataFrame(out)
    df.attrs["packing"] = M.sum(axis=0) / V.sum() if pk.n else np.full((d, d), np.nan)
    return df


def packing_stress(pk, K, volume=None, walls="auto"):
    r"""The stress tensor of the whole packing, the virial of its measured forces.

    Provenance: the virial (Love–Weber) average stress of a granular assembly
    (e.g. Christoffersen et al. 1981; Bagi 1996).

    :math:`\sigma = \frac1V\Bigl(\sum_{c\in K}\mathbf l_c\otimes\mathbf F_c
    + \sum_{w}\mathbf r_w\otimes\mathbf f_w\Bigr)`, compression positive:
    ``l`` the branch vector from ``pairs[:, 0]`` to ``pairs[:, 1]``
    (minimum image), ``F`` the force of ``pairs[:, 0]`` on ``pairs[:, 1]``;
    for a wall contact ``r`` the lever arm from the grain's centre to the
    contact point and ``f`` the force by the grain on the wall. It equals the
    sum of :math:`V_i\sigma_i` of :func:`stress_tensors` (whatever the contact
    points) divided by V. Body forces (gravity) are not included.

    Parameters
    ----------
    pk : Packing
    K : Contacts
        With measured forces.
    volume : float, optional
        V; default the total volume of the grains (so σ is the mean stress in
        the solid; multiply by the packing fraction for the stress over the
        container).
    walls : "auto", DataFrame or None
        Wall contacts (:mod:`granet.analysis._measured`).

    Returns
    -------
    ndarray, shape (D, D)
        Not symmetrised: its antisymmetric part is the net torque left by the
        contact forces (zero when every grain's torques balance).

    Examples
    --------
    >>> import numpy as np, granet as gn
    >>> pk = gn.Packing([[0.0, 1.0], [2.0, 1.0]], 1.0)
    >>> K = gn.Contacts(2, [[0, 1]], attrs={"force": [[1.0, 0.0]]}, packing=pk)
    >>> packing_stress(pk, K, volume=4.0, walls=None).tolist()     # l = (2, 0), F = (1, 0)
    [[0.5, 0.0], [0.0, 0.0]]
    """
    pk = _packing(K, pk)
    p, F, _, branch = _grain_contacts(K, pk)
    _, fw, rw, _, _, _ = _wall_contacts(pk, K, walls)
    if volume is None:
        volume = float(_grain_volumes(pk, None).sum())
    volume = float(volume)
    if not volume > 0:
        raise InputError(f"volume must be > 0, got {volume}")
    return (branch.T @ F + rw.T @ fw) / volume


def stress_profile(pk, K, bins=10, walls="auto", volumes=None):
    r"""Stress with depth against the weight above: hydrostatic or Janssen-like screening.

    Provenance: granet's own diagnostic of Janssen's picture (H. A. Janssen,
    Z. Ver. Dtsch. Ing. 39, 1045 (1895)): a packing whose side walls carry no
    weight transmits, across every horizontal plane, the whole weight above
    it; frictional side walls screen it, and the transmitted load saturates
    with depth.

    The depth range along ``pk.down`` of the grain centres and the contact
    points (the floor's included) is cut into ``bins`` equal slabs (slab 0 at
    the top). For each slab:

    - ``load``: the vertical force transmitted downward across horizontal
      planes, averaged over the planes of the slab,
      :math:`\frac1{\Delta h}\sum_c (\mathbf F_c\cdot\hat g)\,\ell_c` with
      :math:`\ell_c` the signed length of the contact's branch segment (wall
      contacts: centre to contact point) inside the slab. Exact: no
      attribution of contacts to grains.
    - ``weight_above``: the proper weight of the grains above each plane,
      averaged in the same way, :math:`\sum_i w_i\,\mathrm{clip}((h_{hi} -
      h_i)/\Delta h, 0, 1)`. In static balance ``load`` equals it minus the
      vertical force side walls (and any other wall above the plane) take
      from the grains above the plane; ``load_ratio`` = load / weight_above
      is 1 for a packing without side-wall friction and falls below 1 with
      depth under Janssen screening.
    - ``sigma_vv``, ``sigma_hh``: the volume-weighted mean vertical and mean
      horizontal stress of the slab's grains (:func:`stress_tensors`),
      ``pressure``, and ``k_ratio`` = sigma_hh / sigma_vv (Janssen's K).

    Parameters
    ----------
    pk : Packing
    K : Contacts
        With measured forces.
    bins : int
        Number of depth slabs.
    walls, volumes
        As in :func:`stress_tensors`.

    Returns
    -------
    DataFrame, one row per slab
        ``slab``, ``depth_lo``, ``depth_hi`` (depth = position along
        ``pk.down`` relative to the highest centre), ``grains``, ``load``,
        ``weight_above``, ``load_ratio``, ``sigma_vv``, ``sigma_hh``,
        ``pressure``, ``k_ratio`` (NaN where undefined).

    Examples
    --------
    >>> import numpy as np, granet as gn
    >>> pk = gn.Packing([[0.0, 1.0], [0.0, 3.0]], 1.0, weights=[1.0, 1.0])  # a column of two
    >>> K = gn.Contacts(2, [[1, 0]], attrs={"force": [[0.0, -1.0]]}, packing=pk,
    ...                 wall_forces=[[0.0, 2.0], [0.0, 0.0]])
    >>> prof = stress_profile(pk, K, bins=3)      # depths 0 to 3: the floor lies 1 below grain 0
    >>> prof[["load", "weight_above"]].to_numpy().round(12).tolist()
    [[1.0, 1.0], [1.0, 1.0], [2.0, 2.0]]
    """
    pk = _packing(K, pk)
    bins = int(bins)
    if bins < 1:
        raise InputError(f"bins must be >= 1, got {bins}")
    d = pk.dim
    down = np.asarray(pk.down, float)
    h0 = pk.centres @ down
    top = float(h0.min()) if pk.n else 0.0
    h = h0 - top
    p, F, _, branch = _grain_contacts(K, pk)
    g, fw, rw, _, _, _ = _wall_contacts(pk, K, walls)
    # segments: grain-grain from h_i to h_i + l.down; walls from h_g to h_g + r.down
    a = np.r_[h[p[:, 0]], h[g]]
    b = a + np.r_[branch @ down, rw @ down]
    ends = np.r_[h, b]
    lo, hi = (float(ends.min()), float(ends.max())) if ends.size else (0.0, 1.0)
    edges = np.linspace(lo, hi if hi > lo else lo + 1.0, bins + 1)
    lo_e, hi_e = edges[:-1], edges[1:]
    dh = hi_e - lo_e
    fv = np.r_[F @ down, fw @ down]                    # downward force passed from the a end on
    s_lo, s_hi = np.minimum(a, b), np.maximum(a, b)
    sign = np.sign(b - a)
    ov = np.clip(np.minimum(s_hi[:, None], hi_e) - np.maximum(s_lo[:, None], lo_e), 0, None)
    load = (sign * fv) @ ov / dh
    wab = pk.weights @ np.clip((hi_e - h[:, None]) / dh, 0, 1)
    st = stress_tensors(pk, K, walls=walls, volumes=volumes)
    V = st.volume.to_numpy()
    cols = [c for c in _components(np.zeros((d, d)), d)]
    S = np.zeros((pk.n, d, d))
    for c in cols:
        ia, ib = _AXES.index(c[1]), _AXES.index(c[2])
        S[:, ia, ib] = S[:, ib, ia] = st[c].to_numpy()
    svv = np.einsum("a,nab,b->n", down, S, down)
    shh = (np.trace(S, axis1=1, axis2=2) - svv) / (d - 1)
    k = np.clip(np.searchsorted(edges, h, side="right") - 1, 0, bins - 1)
    vol = np.bincount(k, weights=V, minlength=bins)
    cnt = np.bincount(k, minlength=bins)

    def mean(x):
        return np.divide(np.bincount(k, weights=V * x, minlength=bins), vol, out=np.full(bins, np.nan),
                         where=vol > 0)

    vv, hh = mean(svv), mean(shh)
    return pd.DataFrame({
        "slab": np.arange(bins), "depth_lo": lo_e, "depth_hi": hi_e, "grains": cnt, "load": load,
        "weight_above": wab,
        "load_ratio": np.divide(load, wab, out=np.full(bins, np.nan), where=wab > 0),
        "sigma_vv": vv, "sigma_hh": hh, "pressure": (vv + (d - 1) * hh) / d,
        "k_ratio": np.divide(hh, vv, out=np.full(bins, np.nan), where=np.abs(np.nan_to_num(vv)) > 0)})


def _normals(K, packing):
    pk = _packing(K, packing) if (packing is not None or getattr(K, "packing", None) is not None) else None
    stored = np.asarray(K.attrs["normal"], float).reshape(K.n_pairs, -1) if "normal" in K.attrs else None
    if stored is not None and np.isfinite(stored).all():
        return stored, pk
    if pk is None:
        raise InputError("fabric_tensor needs finite K.attrs['normal'] or the packing")
    p = np.asarray(K.pairs, np.int64)
    b = pk.displacement(p[:, 0], p[:, 1])
    n = b / np.linalg.norm(b, axis=1)[:, None]
    if stored is not None:   # stored normals win where they are finite
        good = np.isfinite(stored).all(axis=1)
        n[good] = stored[good]
    return n, pk


def fabric_tensor(K, packing=None, subset=None):
    r"""The fabric tensor of the contact normals, :math:`\Phi = \langle\mathbf n\otimes\mathbf n\rangle`.

    Provenance: literature (Satake, in *IUTAM Conference on Deformation and
    Failure of Granular Materials*, 1982; Oda, Soils Found. 22, 4 (1982)).

    The mean over the grain-grain contacts (or ``subset`` of them) of the
    dyad of the unit normal (``K.attrs["normal"]``, else the branch vector).
    Its trace is 1; for isotropic normals it is I/D. In 2D, with the normal
    density :math:`\frac1{2\pi}(1 + a\cos 2(\theta - \theta_c))`, the
    eigenvalues are :math:`(1 \pm a/2)/2` (Radjai et al. 1998's anisotropy a
    = 2(λ1 − λ2)).

    Parameters
    ----------
    K : Contacts
    packing : Packing, optional
        Needed only when K stores no normals.
    subset : array_like of bool (M,) or of int, optional
        Contacts to average over (mask or indices into K.pairs).

    Returns
    -------
    ndarray, shape (D, D)
        NaN (with a GranetWarning) for no contact.

    Examples
    --------
    >>> import numpy as np, granet as gn
    >>> pk = gn.Packing([[0.0, 0.0], [2.0, 0.0], [0.0, 2.0]], 1.0)
    >>> fabric_tensor(gn.Contacts(3, [[0, 1], [0, 2]], packing=pk)).tolist()
    [[0.5, 0.0], [0.0, 0.5]]
    """
    n, _ = _normals(K, packing)
    if subset is not None:
        sub = np.asarray(subset)
        if sub.dtype == bool and sub.shape != (n.shape[0],):
            raise InputError(f"subset mask must have {n.shape[0]} entries, got {sub.shape}")
        n = n[sub]
    d = n.shape[1] if n.ndim == 2 and n.shape[1] else (packing.dim if packing is not None else K.packing.dim)
    if n.shape[0] == 0:
        warnings.warn("fabric_tensor of no contact: NaN", GranetWarning, stacklevel=2)
        return np.full((d, d), np.nan)
    return n.T @ n / n.shape[0]


def strong_weak_networks(K, packing=None):
    r"""The strong and the weak force networks (Radjai et al. 1998) and what each carries.

    Provenance: literature (Radjai, Wolf, Jean & Moreau, PRL 80, 61 (1998)):
    the strong network is the contacts with :math:`f_n > \langle f_n\rangle`
    (mean over the grain-grain contacts), the weak one the rest. Radjai et
    al. found the strong one carries nearly all the deviatoric stress with
    normals along the major stress, the weak one a small share of the pressure
    with normals across it.

    Parameters
    ----------
    K : Contacts
        With measured forces; grain-grain contacts only (walls do not enter).
    packing : Packing, optional
        Default ``K.packing``.

    Returns
    -------
    DataFrame, two rows (``strong``, ``weak``)
        ``network``, ``contacts``, ``fraction_of_contacts``, ``mean_fn``
        (mean normal force over :math:`\langle f_n\rangle` of all contacts),
        ``fraction_of_stress`` (share of the trace of the packing's
        grain-grain virial :math:`\sum_c \mathbf l_c\otimes\mathbf F_c`, i.e.
        of its mean pressure), ``fraction_of_deviatoric`` (the network's
        virial projected on the deviator of the whole one, as a share of it),
        ``anisotropy`` (λ1 − λD of the network's :func:`fabric_tensor`; 0
        for isotropic normals) and ``vertical`` (:math:`\hat g\cdot\Phi\hat g`,
        1/D for isotropic normals; above for vertical normals).
        ``df.attrs["mean_fn"]`` is the threshold :math:`\langle f_n\rangle`.

    Examples
    --------
    >>> import numpy as np, granet as gn
    >>> pk = gn.Packing([[0.0, 1.0], [2.0, 1.0], [0.0, 3.0]], 1.0)
    >>> K = gn.Contacts(3, [[0, 1], [0, 2]], attrs={"force": [[1.0, 0.0], [0.0, 3.0]]}, packing=pk)
    >>> t = strong_weak_networks(K)
    >>> t[["network", "contacts", "fraction_of_stress", "vertical"]].values.tolist()
    [['strong', 1, 0.75, 1.0], ['weak', 1, 0.25, 0.0]]
    """
    pk = _packing(K, packing)
    d = pk.dim
    p, F, n, branch = _grain_contacts(K, pk)
    fn, _ = _split(F, n)
    m = fn.size
    mean = float(fn.mean()) if m else np.nan
    strong = fn > mean if m else np.zeros(0, bool)
    W = np.einsum("ka,kb->kab", branch, F)
    tot = W.sum(axis=0)
    tr = float(np.trace(tot))
    dev = tot - np.trace(tot) / d * np.eye(d)
    dd = float(np.sum(dev * dev))
    down = np.asarray(pk.down, float)
    rows = []
    for name, sel in (("strong", strong), ("weak", ~strong)):
        k = int(sel.sum())
        Ws = W[sel].sum(axis=0)
        if k:
            phi = n[sel].T @ n[sel] / k
            ev = np.linalg.eigvalsh(phi)
            an, vert = float(ev[-1] - ev[0]), float(down @ phi @ down)
        else:
            an = vert = np.nan
        rows.append({"network": name, "contacts": k, "fraction_of_contacts": k / m if m else np.nan,
                     "mean_fn": float(fn[sel].mean() / mean) if k and mean != 0 else np.nan,
                     "fraction_of_stress": float(np.trace(Ws)) / tr if tr != 0 else np.nan,
                     "fraction_of_deviatoric": float(np.sum(Ws * dev)) / dd if dd > 0 else np.nan,
                     "anisotropy": an, "vertical": vert})
    if m == 0:
        warnings.warn("strong_weak_networks of no contact: NaN rows", GranetWarning, stacklevel=2)
    df = pd.DataFrame(rows)
    df.attrs["mean_fn"] = mean
    return df
