"""The neighbour matrix C: the navigation map of a packing."""

import numpy as np

from ..packing._frame import upright_packing
from .._errors import InputError
from .._progress import bar as progress_bar, wanted
from .._validate import number, threads
from ._graph import Neighbours
from ._nav_faces import FACE_TOL, plane_faces, vanishing, vertex_faces
from ._nav_images import floor_height
from ._nav_points import band, point_keys, row_keys
from ._nav_surface import Shadows
from ._nav_tess import union_keys
from ._setvoronoi import ridge_measure, set_edges
from ._setvoronoi_faces import far_face_points

__all__ = ["navigation_map"]

_METHODS = ("set", "delaunay", "radical", "contacts")


def navigation_map(pk, contacts=None, method="set", max_gap=None, resolution=None,
                   faces=False, face_tol=FACE_TOL, workers=None, progress=None):
    r"""The neighbour matrix C (first neighbours of every grain).

    Parameters
    ----------
    pk : Packing
    contacts : Contacts, optional
        The contact matrix K. C always contains K (a contact is a neighbour);
        with ``method="contacts"`` C equals K.
    method : {"set", "delaunay", "radical", "contacts"}, default "set"
        ``"set"``: the navigation map of the paper, the set Voronoi
        (additively weighted, Apollonius) tessellation, whose faces are
        equidistant to the grain *surfaces*,
        :math:`|x-c_i|-r_i = |x-c_j|-r_j`. Exact (see Notes); for equal
        radii it is ``"delaunay"``.
        ``"delaunay"``: the Voronoi neighbours of the centres.
        ``"radical"``: the power (radical, Laguerre) tessellation, faces on
        :math:`|x-c_i|^2-r_i^2 = |x-c_j|^2-r_j^2`, as in voro++'s
        ``container_poly`` (the regular triangulation: lower convex hull of
        the lifted points :math:`(x_i, |x_i|^2 - r_i^2)`).
        ``"contacts"``: C = K.
    max_gap : float, optional
        Outer-boundary treatment (see Notes): a pair whose surface gap
        :math:`|x_i-x_j|-r_i-r_j` exceeds ``max_gap`` is not a neighbour when
        its face lies outside the packing, and the floor is a wall. Default: the mean
        grain diameter. ``np.inf`` turns the treatment off: every pair of the
        unbounded tessellation of the plane (space) is kept.
    resolution : float, optional
        Sampling of ``"set"``: the spacing of the surface samples, in units
        of the smallest radius, on the surfaces shrunk by the smallest radius.
        The samples only *propose* the vertices, which are then certified
        exactly; a finer resolution proposes better (fewer repairs) and
        costs more (the number of samples grows as
        ``resolution**-(D-1)``). Default 1.0 in 2D, 1.5 in 3D: on every test
        packing (2D and 3D depositions with radius ratios 2, 5 and 10) these
        give the same neighbours as 2.0 and as resolutions down to 0.25;
        3.0 and coarser start to miss rare pairs in 3D.
    faces : bool, default False
        Also store ``attrs["face"]``: the face length (2D) or area (3D) of the
        pair (``"set"``: from the Voronoi of the samples, an approximation
        with error of order ``resolution**2``; ``"delaunay"``: exact). inf
        for an unbounded face (on the hull; so every face of collinear centres
        in 2D or coplanar ones in 3D, which extends to infinity, unless the
        floor's mirrors cut it), nan for ``"radical"``, 0 for contacts of K
        that are not faces.
    face_tol : float, default 1e-9
        Vanishing faces (granet's rule, see Notes): a pair whose face length
        (2D) or area (3D) is below ``face_tol * (r_i + r_j)**(D-1)`` is not
        a neighbour, unless it is a contact of K. 0 keeps every pair of the
        triangulation, whose choice among grains on one sphere is decided
        by round-off.
    workers : int, optional
        Threads for the triangulations (default: every available core; the
        result does not depend on it): ``"delaunay"`` and ``"radical"`` on
        periodic packings, the surface samples of ``"set"`` (see Notes).
    progress : bool, optional
        Show a tqdm bar of the stages on stderr. Default: for N >= 100000 and
        only when stderr is a terminal; the environment variable
        ``GRANET_PROGRESS=1`` or ``0`` forces bars on or off.

    Returns
    -------
    Neighbours
        ``attrs["gap"]``: the surface gap of every pair (minimum image when
        periodic; negative for overlaps).

    Notes
    -----
    Set Voronoi. The diagram does not change when all radii shrink by the
    same amount, so the grains are shrunk by the smallest radius (the
    smallest grains become points) and their surfaces sampled. The
    Delaunay triangulation of the samples proposes the vertices of the
    diagram: every simplex whose D+1 samples lie on D+1 different grains.
    Each proposal is then *certified*: the ball tangent to its D+1 grains is
    solved in closed form and tested against every grain that can reach it
    (a cell grid); the Voronoi edges between two certified vertices are
    tested at three points for a cell that cuts through them. A failed
    proposal is *repaired*: all (D+1)-subsets of the grains near its ball
    are solved and tested, and the empty balls replace it. D+1 grains with
    centres in one line (2D) or plane (3D), up to a relative volume of
    1e-10, are solved in that line's (plane's) frame: two balls mirrored
    across it, or none. Two grains are
    neighbours when they share a certified vertex (or, for faces without a
    vertex, a sampled face; a pair of a failed proposal that no certified
    vertex holds is kept only when the point of its bisector between the two
    centres lies in no other cell, which certifies it and finds, in 2D, every
    face without vertex). Pairs on the unbounded convex hull come from
    the sampled hull, and a cell that enters the middle of a 3D face without
    touching its edges is not detected; both are removed by finer sampling.
    A grain lying entirely inside another (overlap beyond containment) has
    an empty set-Voronoi cell; its pairs are then those of the samples, and
    its contacts are added from K. With several cores the samples are
    triangulated in horizontal slabs on threads; the slabs' simplices are
    certified and checked to close up around every sample of a grain, so the
    result is that of one triangulation (else one triangulation is made).

    Periodic horizontal axes (``pk.box``) are handled with images of the
    grains within a band of width :math:`m = 3 r_{max} + \text{max\_gap}`,
    not whole copies: a pair within ``max_gap`` lies within
    :math:`2 r_{max} + \text{max\_gap}`, and the band adds a layer of
    grains around it. For ``"delaunay"`` and ``"radical"`` every simplex of
    the triangulation of the band is *certified* against the whole infinite
    periodic packing (its sphere must be empty of every image), so spurious
    simplices along the edges of the band are removed exactly; the band is
    then needed on one side only, ``[0, L + m)``, and is cut into small tiles
    (slabs in 2D, columns in 3D) triangulated in parallel, so that the cost
    per grain does not grow with N. A pair is found when one of its Delaunay
    (regular) simplices spans less than ``m`` along each periodic axis, which
    holds everywhere below the free surface. An edge is kept when its own
    surface gap is at most ``max_gap``: in a box narrower than about
    :math:`2(2 r_{max} + \text{max\_gap})` two grains can be neighbours
    through one image and not through another. The result equals that of
    whole copies side by side on the test packings, for every method.

    Outer boundary (granet's own definition). The tessellation of a finite
    packing is unbounded: cells at the free surface, the floor and open sides
    extend to infinity, and faces join grains far apart along the convex hull
    (across valleys of a rough free surface, along the floor, far below it).
    Such faces lie in the empty space outside the packing, not between
    grains. The treatment removes them and keeps every face inside the
    packing, whatever its gap (faces across a hole or a large pore):

    - the floor is a wall: grains within the band above it are mirrored
      below it, so every cell is cut by the floor plane and faces that exist
      only beneath the floor disappear (a mirror grain is never nearer than
      its original to a point above the floor, so nothing above changes);
    - the free surface and open sides are not walls: a pair whose surface gap
      exceeds ``max_gap`` is removed when its face lies outside the packing,
      i.e. when none of the face's vertices (the centres of the empty,
      circum- or power, spheres of the simplices that hold the pair) is
      *under the packing*. A point is under the packing when a probe grain of
      the mean radius, centred on the vertical line through the point and
      lowered from far above, is stopped by a grain before it gets there
      (grain i stops it when its horizontal distance h to the line is below
      :math:`r_i + \bar r` and :math:`x_{i,D} + \sqrt{(r_i + \bar r)^2 - h^2}`
      is above the point). So the air above the free surface, beside open
      sides and in pores open to the sky through a channel wider than a grain
      is outside; holes and pores inside are under it. A pair within
      ``max_gap`` is always kept (a contact is never removed), and two grains
      farther apart than ``max_gap`` at the surface leave room for a probe
      grain between them, which the test sees.
    - ``"set"``: the vertices of a face are the centres of the empty balls
      tangent to D+1 grains that hold the pair, the certified vertices (exact
      to round-off; for equal radii the circumcentres of the Delaunay
      triangulation of the centres, so ``"set"`` keeps and removes exactly the
      pairs of ``"delaunay"``). A far pair with no certified vertex (a face
      without vertex, or a degenerate proposal left unrepaired at the floor)
      is tested at the vertices of the sampled diagram on its face.

    Vanishing faces (granet's own rule). Where more than D+1 grains lie on
    one empty sphere (a square or cube of a lattice, four disks on one
    circle; for ``"radical"`` an orthogonal sphere, for ``"set"`` a tangent
    ball) the triangulation's diagonals among them are chosen by round-off,
    and their faces are points (or, in 3D, segments): a rotation or a
    renumbering of the grains changes them. Every pair whose face measure
    is below ``face_tol * (r_i + r_j)**(D-1)`` is therefore removed, in
    every method, so C does not depend on float noise. With plane bisectors
    (``"delaunay"``, ``"radical"``, ``"set"`` for equal radii) the face is
    measured exactly: the pair's bisector plane cut by the half-spaces of
    the grains that are neighbours of both, and by the floor when it is a
    wall (minimum images when periodic). For ``"set"`` with unequal radii
    (curved faces) it is the polygon of the face's certified vertices: 2D,
    the distance between the two vertices of a bounded face; 3D, the area
    of the polygon of the vertices of a face whose vertices close a ring
    about the pair; faces without such vertices (open, or without vertex)
    are kept. A contact of K is never removed: C always contains K, and a
    pair of K without a face of its own (touching grains whose face
    vanishes) stays, with ``attrs["face"]`` its measured (zero) face.

    In periodic packings a far interior pair is found when one of its
    simplices spans less than :math:`m` along each periodic axis (above):
    holes wider than about :math:`m` across the periodic axes can lose faces
    (never gain false ones). "Vertical" and "under" are along ``down``, also
    when it is tilted; in a packing with periodic axes (which cannot turn with
    gravity) they are along the last axis of the gravity frame (the axis
    closest to ``down``, see :class:`Packing`), and so is the floor's mirror.

    Examples
    --------
    >>> import granet as gn
    >>> pk = gn.Packing([[0.0, 1.0], [2.0, 1.0], [1.0, 1.0 + 3 ** 0.5]], 1.0)
    >>> gn.navigation_map(pk).pairs.tolist()
    [[0, 1], [0, 2], [1, 2]]

    Set Voronoi and radical tessellation differ for unequal radii: a large
    grain between two small ones separates them in the set Voronoi, not in
    the radical tessellation.

    >>> import numpy as np
    >>> pk = gn.Packing([[0.0, 0.0], [2.2, -1.6], [2.2, 1.6], [4.4, 0.0]],
    ...                 [1.0, 0.2, 0.2, 1.0])
    >>> gn.navigation_map(pk, method="set", max_gap=np.inf).pairs.tolist()
    [[0, 1], [0, 2], [0, 3], [1, 3], [2, 3]]
    >>> gn.navigation_map(pk, method="radical", max_gap=np.inf).pairs.tolist()
    [[0, 1], [0, 2], [1, 2], [1, 3], [2, 3]]
    """
    if method not in _METHODS:
        raise InputError(f"unknown navigation-map method {method!r}; choose one of {_METHODS}")
    if contacts is not None and contacts.n_grains != pk.n:
        raise InputError(f"contacts are on {contacts.n_grains} grains, the packing has {pk.n}")
    if method == "contacts":
        if contacts is None:
            raise InputError('method="contacts" needs the contacts K')
        return Neighbours(pk.n, contacts.pairs, attrs={"gap": _gaps(pk, contacts.pairs)},
                          packing=pk)
    workers = threads(workers)
    if resolution is None:
        resolution = 1.0 if pk.dim == 2 else 1.5
    if not resolution > 0:
        raise InputError(f"resolution must be > 0, got {resolution}")
    r = pk.radii
    n = pk.n
    if max_gap is None:
        limit = 2.0 * float(r.mean()) if n else np.inf
    else:
        limit = float(max_gap)
        if not limit >= 0:
            raise InputError(f"max_gap must be >= 0 (np.inf for no limit), got {max_gap}")
    face_tol = number(face_tol, "face_tol", lo=0.0)
    protect = None
    if contacts is not None and contacts.n_pairs:
        cp = np.asarray(contacts.pairs, np.int64)
        protect = np.unique(np.minimum(cp[:, 0], cp[:, 1]) * n + np.maximum(cp[:, 0], cp[:, 1]))
    if n < 2:
        pairs, gap, face = np.zeros((0, 2), np.int64), np.zeros(0), np.zeros(0)
    else:
        show = wanted(progress, grains=n)
        with _Stages(5 if method == "set" else 3, show) as stage:
            # neighbours do not depend on the frame; the floor and surface treatment
            # need "up" along the last axis (see upright_packing)
            pairs, gap, face = _tessellation_pairs(upright_packing(pk), method, limit, resolution,
                                                   faces, workers, stage, face_tol, protect)
    attrs = {"gap": gap}
    if faces:
        attrs["face"] = face
    if contacts is not None and contacts.n_pairs:
        new = _missing(pairs, contacts.pairs, n)
        if new.size:
            pairs = np.vstack([pairs, new])
            attrs["gap"] = np.concatenate([attrs["gap"], _gaps(pk, new)])
            if faces:
                attrs["face"] = np.concatenate([attrs["face"], np.zeros(new.shape[0])])
    return Neighbours(n, pairs, attrs=attrs, packing=pk)


def _gaps(pk, pairs):
    """Surface gaps of pairs (minimum image)."""
    d = pk.displacement(pairs[:, 0], pairs[:, 1])
    return np.sqrt((d * d).sum(axis=1)) - pk.radii[pairs[:, 0]] - pk.radii[pairs[:, 1]]


def _inside_keys(pk, near, far, mid):
    """The near keys, and the far ones with a witness point (face vertex) under the packing."""
    if not far.size:
        return near
    under = Shadows(pk.centres, pk.radii, pk.box).under(mid)
    return union_keys(near, far[under])


def _solid_keys(pk, key, w, base, face_tol, protect, workers=1):
    """``(near, far, mid)`` without the pairs whose plane face vanishes (see
    :func:`plane_faces`), measured on the whole diagram (before the outer boundary)."""
    near, far, mid = key
    n = pk.n
    every = union_keys(near, far) if far.size else near
    r = pk.radii
    least = face_tol * (r[every // n] + r[every % n]) ** (pk.dim - 1)
    small = vanishing(plane_faces(pk.centres, w, every, n, pk.box, base, least=least,
                                  workers=workers), every, n,
                      r, pk.dim, face_tol, protect)
    if not small.any():
        return key
    gone = every[small]
    pos = np.minimum(np.searchsorted(gone, far), gone.size - 1)
    stay = gone[pos] != far
    pos = np.minimum(np.searchsorted(gone, near), gone.size - 1)
    return near[gone[pos] != near], far[stay], mid[stay]


def _solid_rows(ra, rb, x, owner, vertices, r, face_tol, protect):
    """The row pairs whose set-Voronoi face does not vanish (see :func:`vertex_faces`)."""
    tuples, points = vertices[0], vertices[1]
    if not ra.size or not tuples.shape[0]:
        return ra, rb
    n = r.size
    ga, gb = owner[ra] % n, owner[rb] % n
    key = np.minimum(ga, gb).astype(np.int64) * n + np.maximum(ga, gb)
    meas = vertex_faces(ra, rb, x, tuples, points)
    keep = ~vanishing(meas, key, n, r, x.shape[1], face_tol, protect)
    return ra[keep], rb[keep]


def _missing(pairs, extra, n):
    """Rows of ``extra`` (sorted pairs) absent from ``pairs``."""
    ka = pairs[:, 0].astype(np.int64) * n + pairs[:, 1]
    kb = extra[:, 0].astype(np.int64) * n + extra[:, 1]
    return extra[~np.isin(kb, ka)]


class _Stages:
    """A tqdm bar over the stages of a computation: ``stage(name)`` as each starts."""

    def __init__(self, total, show):
        self.bar = progress_bar(show, total=total, desc="navigation map", unit="stage",
                                leave=False)
        self.started = False

    def __call__(self, name):
        if self.started:
            self.bar.update(1)
        self.started = True
        self.bar.set_postfix_str(name)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        if exc[0] is None:  # done: the last stage too, and any skipped (equal radii need
            self.bar.update(self.bar.total - self.bar.n)  # no certification)
        self.bar.close()


def _tessellation_pairs(pk, method, limit, resolution, faces, workers=None, stage=None,
                        face_tol=0.0, protect=None):
    """Sorted unique pairs, their gaps and (optionally) face measures; pairs whose face
    vanishes (below ``face_tol``, see :mod:`._nav_faces`) removed unless in ``protect``."""
    stage = stage or (lambda name: None)
    stage("periodic images")
    n, r = pk.n, pk.radii
    margin = 3.0 * float(r.max()) + limit
    periodic = pk.box is not None and bool(np.isfinite(pk.box).any())
    if periodic and not np.isfinite(margin):
        margin = float(np.max(pk.box[np.isfinite(pk.box)]))  # one whole copy per side
    base = floor_height(pk) if np.isfinite(limit) else None
    shift = 1e-4 * float(r.min())
    tri = None
    if method == "set":
        x, owner = band(pk, margin, base, shift, one_sided=False)
        # slabs close up only where no grain of the packing is on an open side
        closed = periodic and bool(np.isfinite(pk.box).all())
        bounded = bool(np.isfinite(limit))
        curved = face_tol > 0 and float(r.max()) > float(r.min())
        res = set_edges(x, r[owner % n], owner, n, resolution, full=faces, workers=workers,
                        slabs=closed, stage=stage, vertices=bounded or curved)
        if faces:
            tri, scale, point_row = res[3]
        ra, rb = res[0], res[1]
        if curved:  # curved faces: measured by their certified vertices
            ra, rb = _solid_rows(ra, rb, x, owner, res[-1], r, face_tol, protect)
        near, far, fa, fb, _ = row_keys(ra, rb, x, owner, r, limit)
        which, mid = far_face_points(fa, fb, res[-1], x.shape[0]) if far.size else \
            (np.zeros(0, np.int64), np.zeros((0, pk.dim)))
        key = near, far[which], mid  # far pairs with each vertex of their face
        del res
    else:
        # point tessellations are certified against the whole periodic model,
        # so half the band is enough (see point_keys)
        one_sided = periodic and not faces
        stage("triangulating")
        out = point_keys(pk, method, limit, margin, base, shift, faces, one_sided, workers)
        if out is None:  # degenerate input (qhull needed ghosts): the plain two-sided band
            out = point_keys(pk, method, limit, margin, base, shift, faces, False, workers)
        key, tri, scale, x, owner = out
        point_row = np.arange(x.shape[0])
    stage("pairs")
    if face_tol > 0 and not (method == "set" and float(r.max()) > float(r.min())):
        key = _solid_keys(pk, key, r * r if method == "radical" else np.zeros(n), base,
                          face_tol, protect, workers)
    key = _inside_keys(pk, *key)
    pairs = np.column_stack([key // n, key % n])
    gap = _gaps(pk, pairs)  # minimum image: the smallest gap over the images
    face = None
    if faces:
        face = np.zeros(key.size)
        if tri is not None:
            fp, fm = ridge_measure(tri, scale, point_row, owner, n)
            fk = fp[:, 0] * n + fp[:, 1]
            pos = np.searchsorted(fk, key)
            face = fm[np.minimum(pos, fk.size - 1)]
        else:
            face = np.full(key.size, np.nan)
    return pairs, gap, face
