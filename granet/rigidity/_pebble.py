"""Compiled kernels of the pebble game and its rigid-component search (private).

The (k, l) pebble game of Jacobs & Hendrickson (J. Comput. Phys. 137, 346
(1997)) and Lee & Streinu (Discrete Math. 308, 1425 (2008)), with a pebble
count ``cap[v]`` per body (2 for a point, 3 for a rigid body in the plane) and
``l`` = 3 trivial motions. Bonds are the edges of a multigraph (a frictional
contact is two bonds between the same bodies). A bond is *independent* when
``l + 1`` pebbles can be gathered on its two ends; it is then covered by one of
them (directed away from the body that gave the pebble). Pebbles move by
reversing the directed path to a free pebble: one depth-first search per
pebble, here an explicit stack in compiled code.

Rigid components (Lee & Streinu, Section 5): with exactly ``l`` pebbles
gathered on the ends u, v of an independent bond, a body w is rigid with u and
v exactly when no free pebble can be reached from w; the bodies reached by a
failed search are all rigid, those on the path of a successful one all floppy.
The component is grown from u, v over neighbours. When ``l + 1`` pebbles can
be gathered on u, v, no rigid component holds the bond.
"""

import numpy as np

from .. import _jit as nb


@nb.njit(cache=True)
def incidence(n, a, b):
    """CSR of the bonds incident to each body: ``ptr`` (n + 1,), ``inc`` (2m,)."""
    m = a.size
    ptr = np.zeros(n + 1, np.int64)
    for e in range(m):
        ptr[a[e] + 1] += 1
        ptr[b[e] + 1] += 1
    for v in range(n):
        ptr[v + 1] += ptr[v]
    fill = ptr[:n].copy()
    inc = np.empty(2 * m, np.int64)
    for e in range(m):
        inc[fill[a[e]]] = e
        fill[a[e]] += 1
        inc[fill[b[e]]] = e
        fill[b[e]] += 1
    return ptr, inc


@nb.njit(cache=True)
def _search(start, stamp, free, ptr, inc, a, b, src, seen, par, stack, state, rs, rmark):
    """Depth-first search along covered bonds from ``start`` for a body with a free pebble.

    Bodies already marked with ``stamp`` are not entered. In a component round
    (``rs`` > 0) a body marked rigid in this round (``state`` 1) is a dead end and
    one marked floppy (``state`` 2) counts as found. Returns the body found or -1;
    ``par[y]`` is the bond by which y was reached; ``stack[:k]`` the bodies visited
    are returned through ``seen`` only (caller re-walks with its own list).
    """
    top = 0
    stack[top] = start
    top += 1
    while top > 0:
        top -= 1
        x = stack[top]
        for q in range(ptr[x], ptr[x + 1]):
            e = inc[q]
            if src[e] != x:
                continue
            y = a[e] + b[e] - x
            if seen[y] == stamp:
                continue
            seen[y] = stamp
            par[y] = e
            if rs > 0 and rmark[y] == rs:
                if state[y] == 2:
                    return y
                continue            # rigid in this round: reaches no free pebble
            if free[y] > 0:
                return y
            stack[top] = y
            top += 1
    return -1


@nb.njit(cache=True)
def _move(found, start, free, a, b, src, par):
    """Bring the free pebble of ``found`` to ``start`` by reversing the path."""
    free[found] -= 1
    y = found
    while y != start:
        e = par[y]
        x = a[e] + b[e] - y
        src[e] = y
        y = x
    free[start] += 1


@nb.njit(cache=True)
def _gather(u, v, want, stamp, free, ptr, inc, a, b, src, seen, par, stack, state, rmark):
    """Gather pebbles on u and v until they hold ``want``; returns (held, stamp)."""
    while free[u] + free[v] < want:
        stamp += 1
        seen[u] = stamp
        seen[v] = stamp
        f = _search(u, stamp, free, ptr, inc, a, b, src, seen, par, stack, state, 0, rmark)
        if f >= 0:
            _move(f, u, free, a, b, src, par)
            continue
        f = _search(v, stamp, free, ptr, inc, a, b, src, seen, par, stack, state, 0, rmark)
        if f >= 0:
            _move(f, v, free, a, b, src, par)
            continue
        break
    return free[u] + free[v], stamp


@nb.njit(cache=True)
def pebble_game(n, cap, a, b, l):
    """Play the game on bonds (a[e], b[e]) in order; returns (independent (m,) bool,
    component (m,) int64: -1 or a label, free (n,) pebbles left)."""
    m = a.size
    ptr, inc = incidence(n, a, b)
    free = cap.copy()
    src = np.full(m, -1, np.int64)
    seen = np.zeros(n, np.int64)
    par = np.full(n, -1, np.int64)
    stack = np.empty(n + 1, np.int64)
    state = np.zeros(n, np.int64)
    rmark = np.zeros(n, np.int64)
    indep = np.zeros(m, np.bool_)
    stamp = np.int64(0)
    for e in range(m):
        u = a[e]
        v = b[e]
        held, stamp = _gather(u, v, l + 1, stamp, free, ptr, inc, a, b, src, seen, par, stack,
                              state, rmark)
        if held >= l + 1:
            if free[u] > 0:
                src[e] = u
                free[u] -= 1
            else:
                src[e] = v
                free[v] -= 1
            indep[e] = True
    comp = np.full(m, -1, np.int64)
    done = np.zeros(m, np.bool_)
    visit = np.empty(n + 1, np.int64)
    queue = np.empty(n, np.int64)
    label = np.int64(0)
    rs = np.int64(0)
    for e in range(m):
        if not indep[e] or done[e] or comp[e] >= 0:
            continue
        done[e] = True
        u = a[e]
        v = b[e]
        held, stamp = _gather(u, v, l + 1, stamp, free, ptr, inc, a, b, src, seen, par, stack,
                              state, rmark)
        if held > l:
            continue                  # the pair moves: no rigid component holds the bond
        rs += 1
        rmark[u] = rs
        rmark[v] = rs
        state[u] = 1
        state[v] = 1
        queue[0] = u
        queue[1] = v
        qn = 2
        qk = 0
        while qk < qn:
            x = queue[qk]
            qk += 1
            for q in range(ptr[x], ptr[x + 1]):
                w = a[inc[q]] + b[inc[q]] - x
                if rmark[w] == rs:
                    continue
                stamp += 1
                seen[u] = stamp
                seen[v] = stamp
                seen[w] = stamp
                f = w if free[w] > 0 else _search(w, stamp, free, ptr, inc, a, b, src, seen, par,
                                                  stack, state, rs, rmark)
                if f >= 0:            # floppy: w and the path to the pebble
                    y = f
                    while y != w:
                        if rmark[y] != rs:
                            rmark[y] = rs
                            state[y] = 2
                        ee = par[y]
                        y = a[ee] + b[ee] - y
                    rmark[w] = rs
                    state[w] = 2
                    continue
                # failed: every body reached from w is rigid with u, v
                nv = _reached(w, stamp, ptr, inc, a, b, src, seen, visit, rs, rmark)
                for t in range(nv):
                    y = visit[t]
                    if rmark[y] != rs:
                        rmark[y] = rs
                        state[y] = 1
                        queue[qn] = y
                        qn += 1
        for t in range(qn):
            x = queue[t]
            for q in range(ptr[x], ptr[x + 1]):
                f = inc[q]
                y = a[f] + b[f] - x
                if rmark[y] == rs and state[y] == 1 and comp[f] < 0:
                    comp[f] = label
                    done[f] = True
        label += 1
    return indep, comp, free


@nb.njit(cache=True)
def _reached(w, stamp, ptr, inc, a, b, src, seen, visit, rs, rmark):
    """The bodies marked ``stamp`` that are reachable from w along covered bonds
    (those the failed search visited), w included; returns their count in visit."""
    stamp2 = -stamp              # a second mark: seen holds stamp for the visited bodies
    nv = 0
    visit[nv] = w
    nv += 1
    seen[w] = stamp2
    k = 0
    while k < nv:
        x = visit[k]
        k += 1
        for q in range(ptr[x], ptr[x + 1]):
            e = inc[q]
            if src[e] != x:
                continue
            y = a[e] + b[e] - x
            if seen[y] == stamp and rmark[y] != rs:
                seen[y] = stamp2
                visit[nv] = y
                nv += 1
    return nv
