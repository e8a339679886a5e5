"""Vanishing faces: C does not depend on which diagonals round-off picks (face_tol).

Expected answers are independent of granet: the face-sharing neighbours of a
lattice (spacing apart) and the closed-form areas of its Voronoi cells' faces,
a rotation (the same packing seen turned), a renumbering, the face lengths of
scipy's Voronoi of the centres, and the faces of power cells built by scipy's
HalfspaceIntersection.
"""

import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import Voronoi
from scipy.spatial.transform import Rotation

import granet as gn
from granet.network._nav_faces import plane_faces

METHODS = ["delaunay", "set", "radical"]


def pair_set(pairs):
    return set(map(tuple, np.asarray(pairs).tolist()))


def rotation(dim, seed):
    if dim == 3:
        return Rotation.random(random_state=seed).as_matrix()
    t = np.random.default_rng(seed).uniform(0, 2 * np.pi)
    return np.array([[np.cos(t), -np.sin(t)], [np.sin(t), np.cos(t)]])


def lattice(dim, m=5, spacing=2.0):
    return np.stack(np.meshgrid(*[np.arange(m)] * dim, indexing="ij"), -1).reshape(-1, dim) * spacing


def face_sharing(x, spacing):
    """Square (cubic) lattice neighbours: centres one spacing apart (a brute force)."""
    d = np.linalg.norm(x[:, None] - x[None], axis=2)
    i, j = np.nonzero(np.triu(np.isclose(d, spacing), 1))
    return set(zip(i.tolist(), j.tolist()))


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("dim", [2, 3])
@settings(max_examples=6, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_lattice_neighbours_are_the_face_sharing_ones(dim, method, seed):
    x = lattice(dim)
    want = face_sharing(x, 2.0)
    R = rotation(dim, seed)
    down = R @ np.r_[np.zeros(dim - 1), -1.0]
    for pk in (gn.Packing(x, 1.0, floor=None), gn.Packing(x @ R.T, 1.0, down=down, floor=None)):
        for max_gap in (None, np.inf):
            C = gn.navigation_map(pk, method=method, max_gap=max_gap)
            assert pair_set(C.pairs) == want
            deg = np.bincount(C.pairs.ravel(), minlength=pk.n)
            interior = ((x > 0) & (x < x.max())).all(axis=1)
            assert (deg[interior] == 2 * dim).all()
    # face_tol=0: the triangulation's own pairs, diagonals among them
    assert len(pair_set(gn.navigation_map(pk, method=method, face_tol=0).pairs)) > len(want)


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("seed, pair", [(199, (57, 61)), (46, (12, 16)), (58, (114, 118)),
                                        (154, (43, 63))])
def test_rotations_that_kept_a_vanishing_diagonal(method, seed, pair):
    """Rotations (found by scanning 400 random ones) under which 'delaunay' and 'set' kept one
    face diagonal. qhull (the compiled triangulation declines the degenerate input) closes the
    edge's ring of tetrahedra with a flat one on the square (volume 6e-16; the neighbour cube
    took the square's other diagonal), so the common neighbours leave the face open and the
    whole cells cut it, among them grains whose bisectors meet the face's plane in one line;
    the second of these cut an edge along the first (two lines parallel to round-off) at
    their "intersection" far off the edge, and the segment face measured 5e14 (seed 199)."""
    x = lattice(3)
    R = rotation(3, seed)
    pk = gn.Packing(x @ R.T, 1.0, down=R @ np.r_[0.0, 0.0, -1.0], floor=None)
    if method == "delaunay":  # the diagonal is among the triangulation's pairs
        assert pair in pair_set(gn.navigation_map(pk, method=method, face_tol=0).pairs)
    for max_gap in (None, np.inf):
        C = gn.navigation_map(pk, method=method, max_gap=max_gap)
        assert pair_set(C.pairs) == face_sharing(x, 2.0)
        interior = ((x > 0) & (x < x.max())).all(axis=1)
        assert (np.bincount(C.pairs.ravel(), minlength=pk.n)[interior] == 6).all()


def crystal(kind, m):
    """Centres of m cells a side of a cubic, fcc or bcc (3D) or square (2D) lattice, nearest
    neighbours 2 apart, the cubic cell's side, and the measure of the Voronoi face shared with
    the neighbours at each distance (closed forms: cubic cells are cubes with square faces
    a x a; fcc cells rhombic dodecahedra whose rhombi have diagonals a/sqrt(2) and a/2; bcc
    cells truncated octahedra of edge a/(2 sqrt(2)), hexagons towards the 8 nearest
    neighbours and squares towards the 6 second ones; square cells squares)."""
    dim = 2 if kind == "square" else 3
    cells = np.stack(np.meshgrid(*[np.arange(m)] * dim, indexing="ij"), -1).reshape(-1, dim)
    if kind in ("cubic", "square"):
        a, basis, faces = 2.0, np.zeros((1, dim)), {2.0: 4.0 if dim == 3 else 2.0}
    elif kind == "fcc":
        a = 2.0 * np.sqrt(2.0)
        basis = np.array([[0, 0, 0], [0.5, 0.5, 0], [0.5, 0, 0.5], [0, 0.5, 0.5]])
        faces = {2.0: a * a / (4 * np.sqrt(2.0))}
    else:
        a = 4.0 / np.sqrt(3.0)
        basis = np.array([[0, 0, 0], [0.5, 0.5, 0.5]])
        edge = a / (2 * np.sqrt(2.0))
        faces = {2.0: 1.5 * np.sqrt(3.0) * edge**2, a: edge**2}
    x = ((cells[:, None, :] + basis[None]) * a).reshape(-1, dim)
    return x, a, faces


def inner_grains(x, a):
    """Grains at least one cubic cell inside the lattice's bounding box."""
    return ((x >= x.min(0) + a - 1e-9) & (x <= x.max(0) - a + 1e-9)).all(axis=1)


def rotated(x, seed):
    return x @ rotation(x.shape[1], seed).T


@pytest.mark.parametrize("kind", ["cubic", "fcc", "bcc", "square"])
@settings(max_examples=10, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_plane_faces_of_rotated_crystals_are_the_closed_forms(kind, seed):
    """Every pair within twice the farthest face-sharing distance (a superset of the
    neighbours, many of whose bisectors cut the face along the same line, or through the same
    vertex): a face-sharing pair measures its closed form, every other pair (the diagonals of
    squares and cubes, the fcc pairs across an octahedral hole: a segment, a point or nothing)
    is below 1e-12."""
    x, a, faces = crystal(kind, 5)
    n = len(x)
    d = np.linalg.norm(x[:, None] - x[None], axis=2)
    i, j = np.nonzero(np.triu(d < 2 * max(faces) + 1e-9, 1))
    meas = plane_faces(rotated(x, seed), np.zeros(n), i * n + j, n)
    inner = inner_grains(x, a)
    both = inner[i] & inner[j]
    want = np.zeros(i.size)
    for dist, area in faces.items():
        want[np.isclose(d[i, j], dist)] = area
    assert (both & (want > 0)).sum() >= inner.sum()  # each inner grain: a face at least
    np.testing.assert_allclose(meas[both & (want > 0)], want[both & (want > 0)], rtol=1e-9)
    assert (meas[both & (want == 0)] < 1e-12).all()
    assert (both & (want == 0)).any()


@pytest.mark.parametrize("kind, shell", [("cubic", 6), ("fcc", 12), ("bcc", 14)])
@pytest.mark.parametrize("method", METHODS)
@settings(max_examples=5, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_rotated_crystals_have_their_face_sharing_shell(kind, shell, method, seed):
    """Every grain one cell inside a rotated lattice has exactly the neighbours that share a
    face of its Voronoi cell (cubic 6, fcc 12, bcc 8 + 6); BFS shells over C from the middle
    grain are those of the lattice (fcc 10 j^2 + 2, MODEL.md; cubic 4 j^2 + 2, the sites at
    L1 distance j)."""
    x, a, faces = crystal(kind, 4 if kind == "fcc" else 5)
    d = np.linalg.norm(x[:, None] - x[None], axis=2)
    want = np.zeros(d.shape, bool)
    for dist in faces:
        want |= np.isclose(d, dist)
    R = rotation(3, seed)
    pk = gn.Packing(x @ R.T, 1.0, down=R @ np.r_[0.0, 0.0, -1.0], floor=None)
    C = gn.navigation_map(pk, method=method)
    got = np.zeros(d.shape, bool)
    got[C.pairs[:, 0], C.pairs[:, 1]] = True
    got |= got.T
    inner = inner_grains(x, a)
    assert (got[inner] == want[inner]).all()
    assert (got[inner].sum(axis=1) == shell).all()
    if kind != "bcc":
        mid = np.argmin(((x - x.mean(0)) ** 2).sum(1))
        counts = np.bincount(gn.shells(C, [mid]))
        law = (lambda j: 10 * j * j + 2) if kind == "fcc" else (lambda j: 4 * j * j + 2)
        assert [counts[j] for j in (1, 2)] == [law(1), law(2)]


def test_contacts_are_kept_when_their_face_vanishes():
    x = lattice(2, m=2)  # one square: the diagonals have a point face
    pk = gn.Packing(x, 1.0, floor=None)
    K = gn.Contacts(pk.n, [[0, 3]])
    C = gn.navigation_map(pk, contacts=K, method="delaunay", faces=True)
    assert (0, 3) in pair_set(C.pairs) and (1, 2) not in pair_set(C.pairs)
    assert pair_set(C.pairs) - {(0, 3)} == face_sharing(x, 2.0)


def test_face_tol_is_checked():
    pk = gn.Packing(lattice(2, m=2), 1.0)
    for bad in (-1.0, np.nan, "x"):
        with pytest.raises(gn.InputError, match="face_tol"):
            gn.navigation_map(pk, face_tol=bad)


def test_plane_faces_match_scipy_voronoi_lengths():
    g = np.random.default_rng(3)
    x = g.uniform(0, 10, (60, 2))
    v = Voronoi(x)
    keys, length = [], []
    for (a, b), ridge in zip(v.ridge_points, v.ridge_vertices):
        if -1 in ridge:
            continue
        keys.append(min(a, b) * len(x) + max(a, b))
        length.append(np.linalg.norm(v.vertices[ridge[0]] - v.vertices[ridge[1]]))
    every = np.unique(np.sort(v.ridge_points, axis=1) @ [len(x), 1])
    meas = plane_faces(x, np.zeros(len(x)), every, len(x))
    pos = np.searchsorted(every, keys)
    np.testing.assert_allclose(meas[pos], length, rtol=1e-9, atol=1e-12)
    open_ = np.setdiff1d(every, keys)
    assert np.isinf(meas[np.searchsorted(every, open_)]).all()


def _deposition(dim, n, seed):
    pk, K = gn.generate.deposition(n, dim=dim, radii=1.0, seed=seed, progress=False)
    return pk.centres, pk.radii, K


@pytest.mark.parametrize("dim,n", [(2, 500), (3, 700)])
@pytest.mark.parametrize("method", ["delaunay", "set"])
@settings(max_examples=3, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_rotated_deposition_has_the_same_neighbours_and_layers(dim, n, method, seed):
    """Equal radii: many grains on one sphere. The floor turns with the packing
    (found again, "auto"); the box is dropped (periodic axes cannot turn)."""
    c, r, K = _deposition(dim, n, 1)
    R = rotation(dim, seed)
    down = R @ np.r_[np.zeros(dim - 1), -1.0]
    a = gn.Packing(c, r)
    b = gn.Packing(c @ R.T, r, down=down)
    assert (a.on_floor == b.on_floor).all()
    for max_gap in (None, np.inf):
        Ca = gn.navigation_map(a, contacts=K, method=method, max_gap=max_gap)
        Cb = gn.navigation_map(b, contacts=K, method=method, max_gap=max_gap)
        assert pair_set(Ca.pairs) == pair_set(Cb.pairs)
    # one T for both (the transmissions' own orientation of contacts at equal heights
    # turns with round-off, which is not the navigation map's business)
    T = gn.transmission(a, K, orientation="supports")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", gn.GranetWarning)  # few thick layers: equal radii
        la, lb = gn.layers(Ca, T), gn.layers(Cb, T)
    assert (la.layer == lb.layer).all()


@pytest.mark.parametrize("method", METHODS)
def test_permuted_ids_give_the_same_neighbours(method):
    c, r, _ = _deposition(3, 700, 2)
    p = np.random.default_rng(5).permutation(len(r))
    a = gn.navigation_map(gn.Packing(c, r), method=method)
    b = gn.navigation_map(gn.Packing(c[p], r[p]), method=method)
    back = np.sort(p[b.pairs], axis=1)
    assert pair_set(a.pairs) == pair_set(back)


def voronoi_faces_of_copies(x, r, L):
    """Face length of every pair of scipy's Voronoi of three copies (shifted by -L, 0, L along x),
    for the pairs that touch the middle copy, folded back to grain indices (independent of granet)."""
    n = len(x)
    pts = np.vstack([x + [s * L, 0.0] for s in (-1, 0, 1)])
    vor = Voronoi(pts)
    out = {}
    for (a, b), verts in zip(vor.ridge_points, vor.ridge_vertices):
        if not ((n <= a < 2 * n) or (n <= b < 2 * n)) or a % n == b % n:
            continue
        length = np.inf if -1 in verts else float(np.linalg.norm(np.subtract(*vor.vertices[verts])))
        key = (min(a % n, b % n), max(a % n, b % n))
        out[key] = max(out.get(key, 0.0), length)
    return out


@pytest.mark.parametrize("case", ["lattice", "random"])
def test_periodic_map_drops_exactly_the_vanishing_faces(case):
    """Across a periodic side as inside: a pair whose Voronoi face (scipy, of whole copies) is
    clearly above face_tol * (r_i + r_j) is a neighbour, one clearly below is not. Pairs at the
    open top and bottom are left out: there the Voronoi of three copies is not that of the
    infinite periodic strip (its hull differs)."""
    if case == "lattice":  # every square's diagonals have a point face, across the side too
        x = lattice(2, m=6).astype(float) + 1.0
        r = np.ones(len(x))
    else:
        from builders import random_packing

        pk0 = random_packing(80, dim=2, seed=11, periodic=True, rmin=0.3, rmax=0.5)
        x, r = pk0.centres, pk0.radii
    L = 12.0 if case == "lattice" else float(pk0.box[0])
    perm = np.random.default_rng(4).permutation(len(x))  # grains in arbitrary order
    pk = gn.Packing(x[perm], r[perm], box=[L], floor=None)
    y = pk.centres[:, 1]
    inner = (y > y.min() + 2.0) & (y < y.max() - 2.0)
    faces = {p: f for p, f in voronoi_faces_of_copies(pk.centres, pk.radii, L).items()
             if inner[list(p)].all()}
    got = {p for p in pair_set(gn.navigation_map(pk, method="delaunay", max_gap=np.inf).pairs)
           if inner[list(p)].all()}
    size = {p: pk.radii[p[0]] + pk.radii[p[1]] for p in faces}
    clearly_in = {p for p, f in faces.items() if f > 1e-6 * size[p]}
    clearly_out = {p for p, f in faces.items() if f < 1e-12 * size[p]}
    assert clearly_in <= got
    assert not (clearly_out & got)
    assert got <= set(faces)
    across = {p for p in got if abs(pk.centres[p[0], 0] - pk.centres[p[1], 0]) > L / 2}
    assert across  # pairs across the periodic side are among those checked
    if case == "lattice":  # qhull merges the co-circular vertices: the diagonals have no ridge
        want = {p for p in face_sharing_periodic(pk.centres, 2.0, L) if inner[list(p)].all()}
        assert got == want == clearly_in
        full = pair_set(gn.navigation_map(pk, method="delaunay", max_gap=np.inf, face_tol=0).pairs)
        assert len({p for p in full if inner[list(p)].all()}) > len(want)  # the diagonals


def face_sharing_periodic(x, spacing, L):
    d = x[:, None] - x[None]
    d[..., 0] -= L * np.round(d[..., 0] / L)
    i, j = np.nonzero(np.triu(np.isclose(np.linalg.norm(d, axis=2), spacing), 1))
    return set(zip(i.tolist(), j.tolist()))


def power_faces(x, w, rows, owner, cells):
    """Face measure of the power cell of each row of ``cells`` with every other row, from
    scipy's HalfspaceIntersection of the half-spaces |y - x_i|^2 - w_i <= |y - x_j|^2 - w_j
    (independent of granet): ``{(grain, grain): measure}`` (area in 3D, length in 2D) for the
    faces with a vertex, and the largest distance of a cell's vertex from its centre."""
    from scipy.spatial import ConvexHull, HalfspaceIntersection

    dim = x.shape[1]
    out, reach = {}, 0.0
    for i in cells:
        j = rows[np.linalg.norm(x[rows] - x[i], axis=1) > 0]
        a = 2.0 * (x[j] - x[i])
        b = (x[i] ** 2).sum() - (x[j] ** 2).sum(axis=1) - w[i] + w[j]
        v = HalfspaceIntersection(np.column_stack([a, b]), x[i]).intersections
        reach = max(reach, float(np.linalg.norm(v - x[i], axis=1).max()))
        on = np.abs(v @ a.T + b) <= 1e-9 * np.linalg.norm(a, axis=1) * (1 + np.abs(v).max())
        for q in np.flatnonzero(on.sum(axis=0) >= dim):
            p = v[on[:, q]]
            if dim == 2:
                meas = float(np.ptp(p @ [-a[q, 1], a[q, 0]]) / np.linalg.norm(a[q]))
            else:
                u = np.linalg.svd(p - p.mean(0))[2][:2]  # the face's plane
                try:
                    meas = float(ConvexHull((p - p.mean(0)) @ u.T).volume)
                except Exception:  # collinear vertices (qhull cannot build a hull): a segment
                    meas = 0.0
            key = (min(owner[i], owner[j[q]]), max(owner[i], owner[j[q]]))
            out[key] = max(out.get(key, 0.0), meas)
    return out, reach


def jittered(dim, m, seed, box=False):
    """Polydisperse grains that do not overlap (each centre inside its power cell): a cubic
    lattice of spacing 2 jittered by up to 0.4 per axis, radii uniform in [0.3, 0.6]."""
    g = np.random.default_rng(seed)
    x = lattice(dim, m) + g.uniform(-0.4, 0.4, (m**dim, dim)) + 1.0
    return x, g.uniform(0.3, 0.6, m**dim), 2.0 * m


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("method", ["delaunay", "radical"])
@pytest.mark.parametrize("periodic", [False, True])
def test_random_packings_keep_every_face_of_an_independent_power_diagram(dim, method, periodic):
    """Random polydisperse packings, open and periodic: granet's face measure equals scipy's
    (HalfspaceIntersection of the cells, images side by side when periodic) and C holds the
    pairs with a face of the inner grains, nothing else."""
    x, r, L = jittered(dim, 7 if dim == 3 else 12, seed=dim + 2 * periodic)
    n = len(x)
    w = r * r if method == "radical" else np.zeros(n)
    if periodic:
        shifts = np.stack(np.meshgrid(*[[-L, 0.0, L]] * (dim - 1), indexing="ij"), -1)
        shifts = np.column_stack([shifts.reshape(-1, dim - 1), np.zeros(3 ** (dim - 1))])
        rows = np.vstack([x + s for s in shifts])
        owner, wr = np.tile(np.arange(n), len(shifts)), np.tile(w, len(shifts))
        pk = gn.Packing(x, r, box=[L] * (dim - 1), floor=None)
    else:
        rows, owner, wr = x, np.arange(n), w
        pk = gn.Packing(x, r, floor=None)
    top = x[:, -1]
    lo, hi = x.min(0) + 2.5, x.max(0) - 2.5  # bounded cells
    inner = (top > lo[-1]) & (top < hi[-1])
    if not periodic:
        inner &= ((x > lo) & (x < hi)).all(axis=1)
    cells = np.flatnonzero(inner) + (n * (len(rows) // n // 2) if periodic else 0)
    ref, reach = power_faces(rows, wr, np.arange(len(rows)), owner, cells)
    assert reach < L / 4  # the cells are far inside one period: the images around hold their cutters
    C = gn.navigation_map(pk, method=method, max_gap=np.inf)
    got = {p for p in pair_set(C.pairs) if inner[list(p)].any()}
    assert got == set(ref)
    if periodic:  # pairs across the periodic sides are among those checked
        assert any(np.abs(x[p[0], :-1] - x[p[1], :-1]).max() > L / 2 for p in got)
    keys = np.array(sorted(p[0] * n + p[1] for p in pair_set(C.pairs)))
    meas = plane_faces(x, w, keys, n, box=pk.box if periodic else None)
    pos = np.searchsorted(keys, [p[0] * n + p[1] for p in ref])
    np.testing.assert_allclose(meas[pos], list(ref.values()), rtol=1e-9)
    assert min(ref.values()) > 1e-8  # no face near face_tol: the decisions are not close calls


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("dim", [2, 3])
def test_periodic_lattice_has_its_face_sharing_shell_across_the_sides(dim, method):
    """A square (cubic) lattice periodic along its horizontal axes, at a spacing and offset
    that floats do not hold exactly (2.2, 0.37): every grain has its 2 D face-sharing
    neighbours (minimum images), across the sides too, and no diagonal."""
    s, m = 2.2, 6
    x = lattice(dim, m, spacing=s) + 0.37
    L = s * m
    pk = gn.Packing(x, 1.0, box=[L] * (dim - 1), floor=None)
    d = x[:, None] - x[None]
    d[..., :-1] -= L * np.round(d[..., :-1] / L)
    i, j = np.nonzero(np.triu(np.isclose(np.linalg.norm(d, axis=2), s), 1))
    want = set(zip(i.tolist(), j.tolist()))
    assert any(abs(x[p, 0] - x[q, 0]) > L / 2 for p, q in want)  # pairs across a side
    for max_gap in (None, np.inf):
        C = gn.navigation_map(pk, method=method, max_gap=max_gap)
        assert pair_set(C.pairs) == want
    assert len(pair_set(gn.navigation_map(pk, method=method, face_tol=0,
                                          max_gap=np.inf).pairs)) > len(want)  # the diagonals
