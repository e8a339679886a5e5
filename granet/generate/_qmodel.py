"""q-model lattices (Liu et al. 1995, Coppersmith et al. 1996): ``granet.generate.qmodel``."""

import numbers

import numpy as np

from .._errors import InputError
from .._validate import as_float_array, rng
from ..network import Contacts
from ..packing import Packing
from ..transmissions import Transmission

__all__ = ["qmodel", "qmodel_fractions"]


def proper_weights(w0, n):
    """Proper weights: 1 per grain by default, a scalar, or one per grain (n,)."""
    if w0 is None:
        return np.ones(n)
    w = as_float_array(w0, "w0")
    if w.ndim == 0:
        w = np.full(n, float(w))
    if w.shape != (n,):
        raise InputError(f"w0 must be a scalar or have shape ({n},), got {w.shape}")
    if np.any(w < 0):
        k = int(np.flatnonzero(w < 0)[0])
        raise InputError(f"w0 of grain {k} must be >= 0, got {w[k]}")
    return w.astype(float)

# supports of site (i[, j]) of row k in row k+1 (index offsets), and the horizontal drift
# of the row positions, x_k = index - k * drift, that puts every site above the centroid
# of its supports
_LATTICES = {
    (2, 2): (np.array([[0], [1]]), np.array([0.5])),
    (2, 3): (np.array([[-1], [0], [1]]), np.array([0.0])),
    (3, 3): (np.array([[0, 0], [1, 0], [0, 1]]), np.array([1 / 3, 1 / 3])),
    (3, 4): (np.array([[0, 0], [1, 0], [0, 1], [1, 1]]), np.array([0.5, 0.5])),
}


def qmodel_fractions(m, supports, law="uniform", seed=None):
    r"""Fractions of m sites over their N supports for a q-model law, shape (m, N).

    Parameters
    ----------
    m : int
    supports : int
        N.
    law : str or tuple
        ``"uniform"``: uniform on the simplex (Dirichlet(1, …, 1));
        ``("dirichlet", a)``: Dirichlet(a, …, a);
        ``("beta", a, b)``: N = 2 only, :math:`q \sim` Beta(a, b) to the
        first support, 1 - q to the second;
        ``("q0", p)``: uniform-on-the-simplex values, each bond set to 0 with
        probability p (conditioned on at least one bond kept), renormalised;
        ``"binary"``: the whole weight to one support chosen uniformly
        (q ∈ {0, 1}, the critical case).
    seed : int or Generator, optional

    Returns
    -------
    ndarray, shape (m, N)
        Rows sum to 1.

    Examples
    --------
    >>> from granet.generate import qmodel_fractions
    >>> q = qmodel_fractions(4, 3, "binary", seed=0)
    >>> q.sum(axis=1).tolist(), sorted(set(q.ravel().tolist()))
    ([1.0, 1.0, 1.0, 1.0], [0.0, 1.0])
    """
    g = rng(seed)
    N = int(supports)
    if law == "uniform":
        x = g.standard_exponential((m, N))
    elif law == "binary":
        x = np.zeros((m, N))
        x[np.arange(m), g.integers(0, N, m)] = 1.0
    elif isinstance(law, tuple) and len(law) == 2 and law[0] == "dirichlet":
        a = float(law[1])
        if not a > 0:
            raise InputError(f"Dirichlet parameter must be > 0, got {law[1]}")
        x = g.standard_gamma(a, (m, N))
    elif isinstance(law, tuple) and len(law) == 3 and law[0] == "beta":
        a, b = float(law[1]), float(law[2])
        if N != 2:
            raise InputError(f"law ('beta', a, b) needs supports=2, got {N}")
        if not (a > 0 and b > 0):
            raise InputError(f"Beta parameters must be > 0, got {a}, {b}")
        q = g.beta(a, b, m)
        x = np.column_stack([q, 1.0 - q])
    elif isinstance(law, tuple) and len(law) == 2 and law[0] == "q0":
        p = float(law[1])
        if not 0 <= p < 1:
            raise InputError(f"q0 probability must be in [0, 1), got {law[1]}")
        x = g.standard_exponential((m, N))
        keep = g.random((m, N)) >= p
        bad = ~keep.any(axis=1)
        while bad.any():  # condition on at least one bond kept
            keep[bad] = g.random((int(bad.sum()), N)) >= p
            bad = ~keep.any(axis=1)
        x = np.where(keep, x, 0.0)
    else:
        raise InputError(f"unknown q-model law {law!r}; use 'uniform', ('dirichlet', a), "
                         "('beta', a, b), ('q0', p) or 'binary'")
    return x / x.sum(axis=1, keepdims=True)


def qmodel(width, depth, supports=2, dim=2, law="uniform", seed=None, w0=None):
    r"""A q-model lattice as a transmission: every site passes its weight to N sites below.

    Row 0 is the top (layer 0); row ``depth - 1`` rests on the floor. Sides are
    periodic. Site *i* of row *k* is grain ``k * width + i`` (2D) or
    ``k * width**2 + i * width + j`` (3D). Its supports in row *k + 1*:

    - 2D, N = 2: *i*, *i + 1*; N = 3: *i - 1*, *i*, *i + 1*;
    - 3D, N = 3: (i, j), (i+1, j), (i, j+1); N = 4: also (i+1, j+1);

    indices modulo ``width``. Positions: vertical spacing 1, bottom centres at
    height 0.5, and rows shifted horizontally so that each site lies above
    the centroid of its supports.

    Parameters
    ----------
    width : int
        Sites per row (per side in 3D).
    depth : int
        Number of rows.
    supports : int
        N: 2 or 3 in 2D, 3 or 4 in 3D.
    dim : {2, 3}
    law : str or tuple
        Fraction law, see :func:`qmodel_fractions`. Bonds with fraction 0
        ("q0", "binary") are not transmissions.
    seed : int or Generator, optional
    w0 : float or array_like, shape (N,), optional
        Proper weights; default 1 per site.

    Returns
    -------
    pk : Packing
        Lattice positions, radius 0.5, ``box=(width,)`` or ``(width, width)``.
    T : Transmission
        ``T.contacts`` holds every lattice bond (N per site above the bottom
        row), a neighbour map C for :func:`granet.layers` whose layers are the
        rows.

    Examples
    --------
    >>> import granet as gn
    >>> pk, T = gn.generate.qmodel(8, 5, seed=0)
    >>> res = gn.propagate(T)
    >>> res.weights.reshape(5, 8).mean(axis=1).round(12).tolist()  # <w> = depth
    [1.0, 2.0, 3.0, 4.0, 5.0]
    """
    if dim not in (2, 3):
        raise InputError(f"dim must be 2 or 3, got {dim!r}")
    key = (dim, supports)
    if key not in _LATTICES:
        raise InputError(f"supports must be 2 or 3 in 2D and 3 or 4 in 3D, got {supports} in {dim}D")
    for name, v in (("width", width), ("depth", depth)):
        if not isinstance(v, numbers.Integral) or v < 1:
            raise InputError(f"{name} must be a positive integer, got {v!r}")
    N = supports
    if width < (N if dim == 2 else 2):
        raise InputError(f"width must be at least {N if dim == 2 else 2} so that the N supports "
                         f"of a site are distinct, got {width}")
    off, drift = _LATTICES[key]
    M = width ** (dim - 1)
    n = M * depth
    # site coordinates and support indices in the next row
    idx = np.indices((width,) * (dim - 1)).reshape(dim - 1, M).T          # (M, dim-1)
    nb = (idx[:, None, :] + off[None, :, :]) % width                       # (M, N, dim-1)
    nb_flat = nb[..., 0] if dim == 2 else nb[..., 0] * width + nb[..., 1]  # (M, N)
    rows = np.arange(depth - 1)
    src = (rows[:, None, None] * M + np.arange(M)[None, :, None]) * np.ones(N, np.int64)
    dst = (rows[:, None, None] + 1) * M + nb_flat[None, :, :]
    src, dst = src.reshape(-1).astype(np.int64), dst.reshape(-1).astype(np.int64)
    q = qmodel_fractions((depth - 1) * M, N, law, seed).reshape(-1)
    k = np.repeat(np.arange(depth), M)
    horiz = (np.tile(idx, (depth, 1)) - k[:, None] * drift[None, :]) % width
    z = (depth - 1 - k) + 0.5
    centres = np.column_stack([horiz, z])
    w = proper_weights(w0, n)
    floor = k == depth - 1
    pk = Packing(centres, 0.5, weights=w, box=(float(width),) * (dim - 1), on_floor=floor)
    bonds = Contacts(n, np.column_stack([src, dst]), packing=pk)
    keep = q > 0
    T = Transmission(n, src[keep], dst[keep], q[keep], w0=w, on_floor=floor, packing=pk,
                     contacts=bonds, rule=law if isinstance(law, str) else law[0])
    return pk, T
