"""Sequences of frames for the tracking tests, and an independent pure-Python reference.

A sequence is built from one generated packing: every frame keeps the grains (same ids,
positions jittered a little), drops a random part of the contacts and brings back some dropped
earlier, and lists its grains in a fresh random row order with the contacts renumbered.
"""

import numpy as np

import granet as gn


def base(n=80, seed=0, dim=2):
    pk, K = gn.generate.deposition(n, dim=dim, seed=seed)
    return pk, np.asarray(K.pairs)


def frame(label, centres, radii, ids, pairs_by_id, rng, fn=None, permute=True, wall=None):
    """One (label, packing, contacts, forces) frame with rows in a random order.

    ``pairs_by_id``: list of (id, id); ``fn``: dict frozenset(pair) -> normal force (optional);
    ``wall``: set of ids with a wall contact.
    """
    n = len(ids)
    perm = rng.permutation(n) if permute else np.arange(n)
    ids = np.asarray(ids)[perm]
    pk = gn.Packing(np.asarray(centres)[perm], np.asarray(radii)[perm], ids=ids)
    row = {v: k for k, v in enumerate(ids.tolist())}
    p = np.array([[row[a], row[b]] for a, b in pairs_by_id], np.int64).reshape(-1, 2)
    flip = rng.random(len(p)) < 0.5          # either direction in the input
    p[flip] = p[flip][:, ::-1]
    wf = None
    if wall is not None:
        wf = np.zeros((n, pk.dim))
        for g in wall:
            wf[row[g], -1] = 1.0
    K = gn.Contacts(n, p, packing=pk, wall_forces=wf)
    forces = None
    if fn is not None:
        q = np.asarray(K.pairs)
        branch = pk.displacement(q[:, 0], q[:, 1])
        unit = branch / np.linalg.norm(branch, axis=1)[:, None]
        f = np.array([fn[frozenset((ids[a].item(), ids[b].item()))] for a, b in q])
        forces = f[:, None] * unit
    return label, pk, K, forces


def sequence(n_frames=12, n=80, seed=0, drop=0.15, back=0.5, forces=False, walls=False, jitter=0.0,
             dim=2):
    """(frames, sets): the frames and, per frame, the set of frozenset id pairs."""
    rng = np.random.default_rng(seed)
    pk, pairs = base(n, seed, dim)
    ids = rng.permutation(np.arange(1000, 1000 + n))          # ids unrelated to the rows
    all_pairs = [frozenset((ids[a].item(), ids[b].item())) for a, b in pairs]
    present = set(all_pairs)
    frames, sets, walls_by = [], [], []
    for t in range(n_frames):
        if t:
            gone = [p for p in sorted(present, key=sorted) if rng.random() < drop]
            absent = [p for p in sorted(set(all_pairs) - present, key=sorted) if rng.random() < back]
            present = (present - set(gone)) | set(absent)
        cur = sorted(present, key=sorted)
        fn = {p: float(rng.exponential()) + 0.01 for p in cur} if forces else None
        wall = set(ids[rng.random(n) < 0.2].tolist()) if walls else None
        x = pk.centres + (jitter * rng.standard_normal(pk.centres.shape) if jitter else 0.0)
        frames.append(frame(10 * t, x, pk.radii, ids, [tuple(sorted(p)) for p in cur], rng, fn, wall=wall))
        sets.append(set(cur))
        walls_by.append(wall)
    return frames, sets, walls_by


def reference_counts(sets):
    """kept, made, broken per frame by Python set arithmetic (first frame against the empty set)."""
    out, prev = [], set()
    for s in sets:
        out.append((len(s & prev), len(s - prev), len(prev - s)))
        prev = s
    return out


def reference_runs(sets, labels):
    """Runs of every contact: sorted list of (i, j, first label, last label, frames, censored)."""
    runs, open_ = [], {}
    last = len(sets) - 1
    for t, s in enumerate(sets):
        for p in s:
            if p not in open_:
                open_[p] = t
        for p in list(open_):
            if p not in s:
                runs.append((p, open_.pop(p), t - 1))
    for p, t0 in open_.items():
        runs.append((p, t0, last))
    return sorted((min(p), max(p), labels[a], labels[b], b - a + 1, a == 0 or b == last)
                  for p, a, b in runs)
