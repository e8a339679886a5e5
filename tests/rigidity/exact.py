"""Exact rigidity references for the tests: integer rigidity matrices, their rank and
null space in exact integer arithmetic (fraction-free Gauss-Jordan elimination,
Bareiss' exact divisions, Python integers), and rigid components read off the
exact infinitesimal motions. Independent of granet's pebble game.

Frameworks have integer coordinates (generic: random). Bodies are *points* (2
velocity components) or *rigid bodies* (vx, vy, ω: velocity ``v + ω ẑ×(p − x)``
at a point ``p``). Constraints:

- ``bar(i, j)`` between points: (x_i − x_j)·(u_i − u_j) = 0;
- a bar from a point to a body, or between bodies, attached at integer points;
- ``pin(A, B, p)``: the two bodies' velocities agree at p (2 rows: a sticking
  frictional contact); ``slide(A, B, p, n)``: along n only (1 row).
"""

import numpy as np


def field_row(dofs, body, kind, x, p, d):
    """Coefficients of d·(velocity of ``body`` at point p) in the dof vector."""
    row = {}
    if kind[body] == "point":
        row[dofs[body]] = d[0]
        row[dofs[body] + 1] = d[1]
    else:
        r = (p[0] - x[body][0], p[1] - x[body][1])
        row[dofs[body]] = d[0]
        row[dofs[body] + 1] = d[1]
        row[dofs[body] + 2] = -r[1] * d[0] + r[0] * d[1]      # d·(ω ẑ × r)
    return row


class Framework:
    def __init__(self, x, kind):
        self.x = [tuple(int(c) for c in v) for v in x]
        self.kind = list(kind)
        self.dofs, k = [], 0
        for t in self.kind:
            self.dofs.append(k)
            k += 2 if t == "point" else 3
        self.n_dof = k
        self.rows = []

    def _rel(self, a, b, p, d):
        ra = field_row(self.dofs, a, self.kind, self.x, p, d)
        rb = field_row(self.dofs, b, self.kind, self.x, p, d)
        row = dict(ra)
        for c, v in rb.items():
            row[c] = row.get(c, 0) - v
        self.rows.append(row)

    def bar(self, a, b, pa=None, pb=None):
        """A bar from a's attachment point pa (its centre for a point) to b's pb."""
        pa = self.x[a] if pa is None else pa
        pb = self.x[b] if pb is None else pb
        d = (pa[0] - pb[0], pa[1] - pb[1])
        ra = field_row(self.dofs, a, self.kind, self.x, pa, d)
        rb = field_row(self.dofs, b, self.kind, self.x, pb, d)
        row = dict(ra)
        for c, v in rb.items():
            row[c] = row.get(c, 0) - v
        self.rows.append(row)

    def pin(self, a, b, p):
        self._rel(a, b, p, (1, 0))
        self._rel(a, b, p, (0, 1))

    def slide(self, a, b, p, n):
        self._rel(a, b, p, n)

    def matrix(self):
        M = np.zeros((len(self.rows), self.n_dof), dtype=object)
        M[:] = 0
        for r, row in enumerate(self.rows):
            for c, v in row.items():
                M[r, c] += int(v)
        return M


def rref_int(M):
    """Fraction-free Gauss-Jordan elimination: returns (D, pivots, det) with D = det · RREF(M)."""
    A = M.copy()
    rows, cols = A.shape
    prev, r, piv = 1, 0, []
    for c in range(cols):
        if r == rows:
            break
        nz = [i for i in range(r, rows) if A[i, c] != 0]
        if not nz:
            continue
        k = nz[0]
        if k != r:
            A[[r, k]] = A[[k, r]]
        p = A[r, c]
        for i in range(rows):
            if i == r:
                continue
            num = p * A[i] - A[i, c] * A[r]
            q = num // prev
            assert (q * prev == num).all(), "Bareiss division must be exact"
            A[i] = q
        prev = p
        piv.append(c)
        r += 1
    return A, piv, prev


def rank_and_flexes(M):
    """Exact rank of the integer matrix M and an integer basis of its null space (columns)."""
    rows, cols = M.shape
    if rows == 0:
        return 0, np.eye(cols, dtype=object)
    A, piv, det = rref_int(M)
    free = [c for c in range(cols) if c not in set(piv)]
    N = np.zeros((cols, len(free)), dtype=object)
    N[:] = 0
    for k, f in enumerate(free):
        N[f, k] = det
        for r, c in enumerate(piv):
            N[c, k] = -A[r, f]
    assert not (M.dot(N) != 0).any(), "null vectors must be exact"
    return len(piv), N


def rigid_pair(fw, N, a, b):
    """Bodies a and b move as one rigid body under every motion in N (exact)."""
    rows = []
    ka, kb = fw.kind[a], fw.kind[b]
    if ka == "point" and kb == "point":
        fw2 = Framework(fw.x, fw.kind)
        fw2.bar(a, b)
        rows = fw2.rows
    else:
        body, other = (a, b) if ka == "body" else (b, a)
        fw2 = Framework(fw.x, fw.kind)
        p = fw.x[other]
        fw2.pin(other, body, p)             # the other's reference point moves with the body
        if fw.kind[other] == "body":       # and their rotations agree
            fw2.rows.append({fw.dofs[other] + 2: 1, fw.dofs[body] + 2: -1})
        rows = fw2.rows
    C = np.zeros((len(rows), fw.n_dof), dtype=object)
    C[:] = 0
    for r, row in enumerate(rows):
        for c, v in row.items():
            C[r, c] += int(v)
    return not (C.dot(N) != 0).any()


def components(fw, N, bonds):
    """Rigid components holding each bond (a, b): frozenset of bodies, or None when the
    pair itself moves. In the plane, body w belongs to the component of a rigid pair
    (a, b) when w is rigid with a and with b."""
    n = len(fw.kind)
    out = []
    cache = {}

    def rp(u, v):
        key = (min(u, v), max(u, v))
        if key not in cache:
            cache[key] = rigid_pair(fw, N, u, v)
        return cache[key]

    for a, b in bonds:
        if not rp(a, b):
            out.append(None)
            continue
        out.append(frozenset([a, b] + [w for w in range(n) if w not in (a, b) and rp(a, w) and rp(b, w)]))
    return out
