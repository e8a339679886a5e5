"""Sequential deposition (Visscher & Bolsterli 1972): ``granet.generate.deposition``."""

import math
import numbers

import numpy as np

from .._errors import GranetError, InputError
from .._progress import bar as progress_bar
from .._validate import as_float_array, rng
from ..network import Contacts
from ..packing import Packing
from ._engine import settle

__all__ = ["deposition", "support_contacts"]

_PHI = {2: 0.82, 3: 0.58}     # only used to choose a default width
_MAXEV = 400                  # events per descent before it counts as degenerate


def _radii(radii, n, g):
    """Radii of the n grains, in deposition order, from the ``radii`` argument."""
    if isinstance(radii, numbers.Real):
        r = np.full(n, float(radii))
    elif isinstance(radii, tuple) and len(radii) == 4 and radii[0] == "bidisperse":
        _, rs, rl, frac = radii
        if not (0 <= frac <= 1):
            raise InputError(f"bidisperse fraction of large grains must be in [0, 1], got {frac}")
        big = np.zeros(n, dtype=bool)
        big[: int(round(frac * n))] = True
        g.shuffle(big)
        r = np.where(big, float(rl), float(rs))
    elif isinstance(radii, tuple) and len(radii) == 2 and all(isinstance(v, numbers.Real) for v in radii):
        a, b = float(radii[0]), float(radii[1])
        if not 0 < a <= b:
            raise InputError(f"radii=(a, b) needs 0 < a <= b, got {radii}")
        r = g.uniform(a, b, n)
    elif isinstance(radii, (tuple, str)):
        raise InputError(f"radii must be a number, (a, b), ('bidisperse', r_small, r_large, "
                         f"frac_large) or an array of {n} radii, got {radii!r}")
    else:
        r = as_float_array(radii, "radii", shape=(n,))
    if n and not np.all(r > 0):
        k = int(np.flatnonzero(~(r > 0))[0])
        raise InputError(f"radius of grain {k} must be > 0, got {r[k]}")
    return r


def _check_width(width, dim, r):
    rmax = float(r.max())
    if width is None:
        vol = np.pi * r**2 if dim == 2 else 4.0 / 3.0 * np.pi * r**3
        width = (vol.sum() / _PHI[dim]) ** (1.0 / dim)  # about as high as wide
        return max(width, 12.0 * rmax)
    width = float(width)
    if not math.isfinite(width) or width < 10.0 * rmax:
        raise InputError(f"width must be at least 5 largest diameters ({10 * rmax:g}), got {width}")
    return width


def deposition(n, dim=2, radii=1.0, width=None, seed=None, weights=None, progress=None):
    r"""A packing built by sequential deposition (Visscher & Bolsterli 1972).

    Grains fall one at a time at a uniformly random horizontal position in a
    box that is periodic horizontally, roll by steepest descent over the
    grains already placed (frictionless, without inertia) and stop at the
    first stable position: resting on D grains (2 disks in 2D, 3 spheres in
    3D) with gravity inside the cone of their contact normals, or touching
    the flat floor at height 0. The motion is exact (event driven, in closed
    form), so recorded supports touch to rounding error.

    Parameters
    ----------
    n : int
        Number of grains.
    dim : {2, 3}
    radii : float, (a, b), ("bidisperse", r_small, r_large, frac_large) or array_like
        Monodisperse radius; uniform in [a, b]; a mixture with exactly
        ``round(frac_large * n)`` large grains in random order; or the radii
        of the grains in deposition order, shape (n,).
    width : float, optional
        Horizontal period (the box is ``width`` or ``width × width``). Default:
        the pile comes out about as high as wide. At least 5 largest diameters.
    seed : int or numpy Generator, optional
        Same seed, same packing.
    weights : array_like, optional
        Proper weights; default the grain areas (2D) or volumes (3D).
    progress : bool, optional
        Show a tqdm bar on stderr. Default: for n >= 100000 and only when
        stderr is a terminal; the environment variable ``GRANET_PROGRESS=1``
        or ``0`` forces bars on or off.

    Returns
    -------
    pk : Packing
        ``box=(width,)`` or ``(width, width)``, ``on_floor`` = grains resting on
        the floor; grain *i* is the *i*-th deposited.
    K : Contacts
        The supports used: one pair per (grain, support); every grain not on
        the floor has exactly D. ``attrs``: ``"gap"`` (surface gap, ~1e-15),
        ``"normal"`` (unit vector from ``pairs[:, 0]`` to ``pairs[:, 1]``) and
        ``"sender"`` (the grain of the pair that rests on the other: the
        exact orientation, see :func:`support_contacts`).

    Notes
    -----
    A grain rolling into the floor stops there (it is on the floor, its row
    of Q is empty, docs/model.md). Measured with this generator: bulk packing
    fraction 0.82 (2D) and 0.58 (3D), bulk contact number exactly 2D.

    A grain can rest on a support whose centre is higher than its own (it
    sits in a steep pocket, gravity still inside the cone of its contact
    normals): about 0.3 % of the supports of a monodisperse 2D pile and 4 %
    in 3D. ``K.attrs["sender"]`` keeps the true orientation; orienting K by
    height alone (:func:`granet.transmission`) reverses such a contact. The
    exact transmission is a DAG because every support was deposited before
    the grain it carries (see :func:`support_contacts`).

    Degenerate descents (measure zero, e.g. a grain left balanced on a
    ridge it cannot leave without entering another grain) are re-dropped at
    a new random position drawn from the same seeded stream, so the result
    is a pure function of the seed.

    Examples
    --------
    >>> import granet as gn
    >>> pk, K = gn.generate.deposition(300, seed=1)
    >>> pk.n, pk.dim, K.n_pairs == 2 * int((~pk.on_floor).sum())
    (300, 2, True)
    """
    if dim not in (2, 3):
        raise InputError(f"dim must be 2 or 3, got {dim!r}")
    if not isinstance(n, numbers.Integral) or n < 1:
        raise InputError(f"n must be a positive integer, got {n!r}")
    n = int(n)
    g = rng(seed)
    r = _radii(radii, n, g)
    W = _check_width(width, dim, r)
    drops = g.random((n, 2))
    extra = g.random((n // 10 + 1000, 2))
    X = np.zeros((n, 3))
    start = np.zeros((n, 3))
    start[:, 0] = drops[:, 0] * W
    if dim == 3:
        start[:, 1] = drops[:, 1] * W
    present = np.zeros(n, dtype=bool)
    sup = np.full((n, 3), -1, dtype=np.int64)
    onfl = np.zeros(n, dtype=bool)
    chunk = max(1000, n // 50)
    used = 0
    with progress_bar(progress, grains=n, total=n, desc="deposition", unit="grain") as bar:
        for a in range(0, n, chunk):
            b = min(n, a + chunk)
            q = np.arange(a, b, dtype=np.int64)
            retries, ok = settle(X, r, present, q, start[a:b], np.ones(b - a, dtype=bool), dim, W,
                           W if dim == 3 else 1.0, sup, onfl, extra[used:], _MAXEV)
            if not ok:
                raise GranetError("deposition: too many degenerate descents (please report)")
            used += retries
            bar.update(b - a)
    centres = X if dim == 3 else X[:, [0, 2]]
    box = (W,) if dim == 2 else (W, W)
    pk = Packing(centres, r, weights=weights, box=box, on_floor=onfl)
    return pk, support_contacts(pk, sup)


def support_contacts(pk, supports):
    """The contacts K of (grain, support) pairs, with the exact orientation.

    Parameters
    ----------
    pk : Packing
    supports : array_like of int, shape (N, k)
        Row *j*: the grains *j* rests on, -1 for none.

    Returns
    -------
    Contacts
        ``attrs["sender"]`` is the grain of each pair that rests on the other.
        The exact transmission with equal sharing is then
        ``gn.Transmission.from_arrays(pk.n, s, t, 1 / np.bincount(s, minlength=pk.n)[s],
        packing=pk)`` with ``s = K.attrs["sender"]`` and ``t`` the other grain.
    """
    sup = np.asarray(supports, dtype=np.int64)
    j, k = np.nonzero(sup >= 0)
    upper, lower = j.astype(np.int64), sup[j, k]
    pairs = np.column_stack([upper, lower])
    d = pk.displacement(upper, lower)
    dist = np.sqrt((d * d).sum(axis=1))
    gap = dist - pk.radii[upper] - pk.radii[lower]
    return Contacts(pk.n, pairs, attrs={"gap": gap, "normal": d / dist[:, None], "sender": upper},
                    packing=pk)
