"""The packing: grain centres, radii, proper weights, gravity and the base."""

import math

import numpy as np

from .._errors import InputError
from .._validate import as_bool_array, as_float_array, check_ids, grain_name, per_grain, readonly
from ._floor import find_floor

__all__ = ["Packing"]


class Packing:
    r"""An immutable packing of N disks (D = 2) or spheres (D = 3).

    Parameters
    ----------
    centres : array_like, shape (N, D)
        Grain centres. The last axis is vertical, "up" is +.
    radii : float or array_like, shape (N,)
        Grain radii (> 0).
    weights : array_like, shape (N,), optional
        Proper weights :math:`w^0_i`. Default: the grain volume (area in 2D),
        i.e. unit density and unit gravity.
    ids : array_like, shape (N,), optional
        External grain ids (kept through every stage and used in messages).
        Default ``0 … N-1``.
    box : sequence of D-1 floats, optional
        Periods of the horizontal axes (``np.inf`` for an open axis). Periodic
        coordinates are taken modulo the period.
    down : array_like, shape (D,), optional
        Direction of gravity (normalised). Default :math:`-e_D`. "Above" and
        "below" always refer to it.
    floor : "auto", "lowest", float or None, optional
        The base, a plane perpendicular to ``down``; a grain's bottom is
        :math:`h_i - r_i` with the height :math:`h_i = -x_i\cdot\hat g`.

        - ``"auto"`` (default, granet's): the grains whose bottoms lie within
          1.5 times the *overlap scale* of the lowest bottom, plus
          ``floor_tol · r``, or, when it finds more, the grains below the
          *break* above the lowest bottoms. The overlap scale is the largest
          overlap :math:`r_i + r_j - d_{ij}` between touching grains near the
          base (0 for packings without overlaps, e.g. granet's own): DEM
          grains sink into a flat wall by different amounts, as much as they
          sink into each other, so a tolerance relative to one radius of the
          single lowest grain finds only that grain. Capped at r_min/4. The
          break: grains on a flat floor may sink into it by different amounts
          (0-3 % of r in generated or measured positions) while no two grains
          overlap, but the next grains up rest on them, about a radius
          higher. In the sorted bottoms above the lowest, the first gap of at
          least 5 % of the median radius and twice the bottoms below it ends
          the floor, if those lie within r_min/4 (a bottom spread evenly,
          without a break, has none).
        - ``"lowest"``: bottoms within ``floor_tol · r`` of the lowest bottom.
        - a number: the base height; bottoms within ``floor_tol · r`` of it.
        - ``None``: no floor (every grain's weight must go to a supporter
          or is reported as unsupported).

        Wall contacts in the data are better than any guess: readers and
        :func:`granet.io.from_tables` pass them as ``on_floor``.
    on_floor : array_like of bool, shape (N,), optional
        Explicit floor flags; overrides ``floor``.
    floor_tol : float, default 1e-6
        Tolerance of the floor test, relative to each grain's radius.

    Notes
    -----
    Gravity may point along any axis: image coordinates (y grows downward)
    are ``down=(0, 1)``, and the floor is then at the largest y. To tilt
    gravity against a fixed base use :meth:`tilted`, which keeps the floor
    flags.

    Examples
    --------
    >>> import granet as gn
    >>> pk = gn.Packing([[0.0, 1.0], [2.0, 1.0], [1.0, 1.0 + 3 ** 0.5]], 1.0)
    >>> pk.n, pk.dim
    (3, 2)
    >>> pk.on_floor.tolist()
    [True, True, False]
    >>> round(float(pk.weights[0]), 6)   # area of a unit disk
    3.141593
    """

    __slots__ = ("_centres", "_radii", "_weights", "_ids", "_box", "_down", "_on_floor", "_floor",
                 "_given", "_floor_policy")

    def __init__(self, centres, radii, weights=None, ids=None, box=None, down=None,
                 floor="auto", on_floor=None, floor_tol=1e-6):
        given = frozenset(k for k, v in (("weights", weights), ("ids", ids)) if v is not None)
        x = as_float_array(centres, "centres", finite=False)
        if x.ndim != 2 or x.shape[1] not in (2, 3):
            raise InputError(f"centres must have shape (N, 2) or (N, 3), got {x.shape}")
        n, d = x.shape
        if ids is None:
            ids = np.arange(n)
        else:
            ids = check_ids(ids, n)
        name = (lambda k: grain_name(ids, k)) if "ids" in given else (lambda k: grain_name(None, k))
        if not np.all(np.isfinite(x)):
            k = int(np.flatnonzero(~np.isfinite(x).all(axis=1))[0])
            raise InputError(f"centres of {name(k)} are non-finite ({x[k].tolist()})")
        r = per_grain(radii, "radii", n)
        if n and np.any(r <= 0):
            k = int(np.flatnonzero(r <= 0)[0])
            raise InputError(f"radius of {name(k)} must be > 0, got {r[k]}")
        if weights is None:
            w = math.pi * r**2 if d == 2 else 4.0 / 3.0 * math.pi * r**3
        else:
            w = per_grain(weights, "weights", n)
            if np.any(w < 0):
                k = int(np.flatnonzero(w < 0)[0])
                raise InputError(f"proper weight of {name(k)} must be >= 0, got {w[k]}")
        if box is not None:
            box = per_grain(box, "box", d - 1, finite=False)
            if np.isnan(box).any():
                raise InputError(f"box periods must be numbers > 0 (np.inf for open axes), got {box}")
            if np.any(~(box > 0)):
                raise InputError(f"box periods must be > 0 (np.inf for open axes), got {box}")
            if np.all(np.isinf(box)):
                box = None
            else:
                x = x.copy()
                per = np.isfinite(box)
                x[:, :-1][:, per] = np.mod(x[:, :-1][:, per], box[per])
        if down is None:
            g = np.zeros(d)
            g[-1] = -1.0
        else:
            g = as_float_array(down, "down", shape=(d,))
            norm = np.linalg.norm(g)
            if norm == 0:
                raise InputError("down must be a non-zero vector")
            g = g / norm
        try:
            floor_tol = float(floor_tol)
        except (TypeError, ValueError):
            raise InputError(f"floor_tol must be a number, got {floor_tol!r}") from None
        if not (np.isfinite(floor_tol) and floor_tol >= 0):
            raise InputError(f"floor_tol must be finite and >= 0, got {floor_tol!r}")
        if on_floor is not None:
            f = as_bool_array(on_floor, "on_floor", name)
            if f.shape != (n,):
                raise InputError(f"on_floor must have shape ({n},), got {f.shape}")
            if f.dtype.kind not in "biu" or (f.dtype.kind in "iu" and not np.isin(f, (0, 1)).all()):
                raise InputError(f"on_floor must hold booleans (True/False or 0/1), got dtype {f.dtype}")
            f = f.astype(bool)
            base, policy = None, "given flags"
        else:
            f, base, policy = find_floor(x, r, g, box, floor, floor_tol)
        self._centres = readonly(x)
        self._radii = readonly(r)
        self._weights = readonly(np.asarray(w, dtype=np.float64))
        self._ids = readonly(ids)
        self._box = None if box is None else readonly(box)
        self._down = readonly(g)
        self._on_floor = readonly(f)
        self._floor = base
        self._given = given
        self._floor_policy = policy

    # -- properties ---------------------------------------------------------
    @property
    def centres(self):
        """(N, D) float array of grain centres."""
        return self._centres

    @property
    def radii(self):
        """(N,) float array of grain radii."""
        return self._radii

    @property
    def weights(self):
        r"""(N,) float array of proper weights :math:`w^0_i`."""
        return self._weights

    @property
    def ids(self):
        """(N,) array of external grain ids."""
        return self._ids

    @property
    def box(self):
        """(D-1,) periods of the horizontal axes (inf = open), or None."""
        return self._box

    @property
    def down(self):
        """(D,) unit vector of gravity."""
        return self._down

    @property
    def on_floor(self):
        """(N,) bool: grains resting on the floor (base)."""
        return self._on_floor

    @property
    def floor(self):
        """Height of the base along ``-down``, or None when floor flags were given or absent."""
        return self._floor

    @property
    def floor_policy(self):
        """How the floor grains were found (for messages): "auto (...)", "given flags", …"""
        return self._floor_policy

    @property
    def n(self):
        """Number of grains N."""
        return self._centres.shape[0]

    @property
    def dim(self):
        """Dimension D (2 or 3)."""
        return self._centres.shape[1]

    @property
    def height(self):
        r"""(N,) height of each centre against gravity, :math:`-x_i\cdot\hat g`."""
        return -(self._centres @ self._down)

    def __len__(self):
        return self.n

    def __repr__(self):
        per = "" if self._box is None else f", box={self._box.tolist()}"
        return f"<Packing N={self.n} D={self.dim}{per}, {int(self._on_floor.sum())} on floor>"

    # -- geometry -----------------------------------------------------------
    def displacement(self, i, j):
        """Vectors from centre ``i`` to centre ``j`` (minimum image if periodic).

        Parameters
        ----------
        i, j : array_like of int
            Grain indices (broadcast together).

        Returns
        -------
        ndarray, shape (..., D)
        """
        d = self._centres[np.asarray(j)] - self._centres[np.asarray(i)]
        if self._box is not None:
            per = np.isfinite(self._box)
            L = self._box[per]
            h = d[..., :-1]
            h[..., per] -= L * np.round(h[..., per] / L)
        return d

    def index(self, ids):
        """Grain indices of the given external ids.

        Raises
        ------
        InputError
            Naming the first id that is not in the packing.

        Examples
        --------
        >>> import granet as gn
        >>> pk = gn.Packing([[0.0, 1.0], [2.0, 1.0]], 1.0, ids=["a", "b"])
        >>> pk.index(["b"]).tolist()
        [1]
        """
        want = np.atleast_1d(np.asarray(ids))
        order = np.argsort(self._ids, kind="stable")
        sorted_ids = self._ids[order]
        try:
            pos = np.searchsorted(sorted_ids, want)
        except TypeError:
            raise InputError(f"ids {want[:3].tolist()} are not comparable with the packing's ids") from None
        pos = np.minimum(pos, max(self.n - 1, 0))
        found = (self.n > 0) & (sorted_ids[pos] == want) if self.n else np.zeros(want.size, bool)
        if not np.all(found):
            bad = want[~np.asarray(found, bool)][0].item()
            raise InputError(f"grain id {bad!r} is not in the packing")
        return order[pos]

    def replace(self, **changes):
        """A new packing with some fields changed (the packing is immutable).

        The floor follows the way it was given: ``"auto"`` (the default) is
        found again on new centres or radii; a floor height (``floor``, or
        ``"lowest"`` as it was found) is applied again; explicit ``on_floor`` flags are kept (pass ``on_floor`` or
        ``floor`` when the number of grains changes); a packing without a
        floor stays without one. Default proper weights (the volumes) follow
        new radii, and default ids a new number of grains; weights and ids
        that were given are kept (pass new ones when the number changes).

        Examples
        --------
        >>> import granet as gn
        >>> pk = gn.Packing([[0.0, 1.0]], 1.0)
        >>> pk.replace(down=[0.1, -1.0]).down.round(4).tolist()
        [0.0995, -0.995]
        >>> flagged = gn.Packing([[0.0, 1.0], [2.0, 1.5]], 1.0, on_floor=[False, True])
        >>> flagged.replace(centres=[[0.0, 1.1], [2.0, 1.6]]).on_floor.tolist()
        [False, True]
        """
        fields = dict(centres=self._centres, radii=self._radii, weights=self._weights,
                      ids=self._ids, box=self._box, down=self._down, on_floor=self._on_floor)
        unknown = set(changes) - set(fields) - {"floor", "floor_tol"}
        if unknown:
            raise InputError(f"Packing.replace got unknown fields {sorted(unknown)}")
        moved = "centres" in changes or "radii" in changes
        n_new = np.shape(changes["centres"])[0] if "centres" in changes else self.n
        for name in ("weights", "ids"):
            if name in changes:
                continue
            if name not in self._given:
                if name == "ids" and n_new == self.n:
                    continue  # default ids stay
                if name == "weights" and not moved:
                    continue
                fields.pop(name)  # the default again, for the new grains
            elif n_new != self.n:
                raise InputError(f"Packing.replace: the packing has explicit {name} and the "
                                 f"number of grains changes; pass {name}=")
        if "floor" in changes or (moved and "on_floor" not in changes):
            fields.pop("on_floor")
            if "floor" not in changes:
                if self._floor_policy.startswith("auto"):  # found again on the new grains
                    changes["floor"] = "auto"
                elif self._floor is not None:  # a floor height: apply it again
                    changes["floor"] = self._floor
                elif self._on_floor.any():  # explicit flags: keep them
                    if n_new != self.n:
                        raise InputError(
                            "Packing.replace: the packing has explicit on_floor flags and the "
                            "number of grains changes; pass on_floor= or floor=")
                    changes["on_floor"] = self._on_floor
                else:  # no floor
                    changes["floor"] = None
        fields.update(changes)
        return Packing(**fields)

    def tilted(self, angle, axis=0):
        """The same packing with gravity tilted by ``angle`` radians.

        The rotation is in the plane of the vertical axis and horizontal axis
        ``axis``; positive angles tilt ``down`` towards +``axis``.
        """
        d = self.dim
        g = np.zeros(d)
        g[axis] = math.sin(angle)
        g[-1] = -math.cos(angle)
        return self.replace(down=g)
