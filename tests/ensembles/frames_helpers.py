"""Frame sequences on disk for the analyze_frames tests, and references read from the raw text.

The references never call granet: the PeGS tables are parsed here with plain Python, and the
contact transitions and runs are Python set arithmetic.
"""

import gzip
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # tests/ for frame_sequences

from frame_sequences import base, sequence  # noqa: E402

SHEAR = Path(__file__).resolve().parents[1] / "data" / "lammps" / "shear2d"


def write_pegs(folder, n_frames=8, n=60, seed=3):
    """A PeGS positions table and an adjacency table (frame column first; both sides of every
    contact, as the solver lists them), of a sequence with permuted ids and shuffled rows, and
    its horizontal period (the deposition is periodic in x)."""
    frames, _, _ = sequence(n_frames=n_frames, n=n, seed=seed, forces=True, jitter=0.01)
    rng = np.random.default_rng(seed)
    pos, adj = [], []
    for label, pk, K, forces in frames:
        for i in rng.permutation(pk.n):
            x, y = pk.centres[i]
            pos.append(f"{label},{pk.ids[i]},{float(x)!r},{float(y)!r},{float(pk.radii[i])!r},0")
        p = np.asarray(K.pairs)
        fn = np.linalg.norm(forces, axis=1) if forces is not None else np.zeros(len(p))
        rows = []
        for (a, b), f in zip(p, fn):
            rows += [f"{label},{pk.ids[a]},{pk.ids[b]},0,{float(f)!r}", f"{label},{pk.ids[b]},{pk.ids[a]},0,{float(f)!r}"]
        adj += [rows[k] for k in rng.permutation(len(rows))]
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "positions.csv").write_text("\n".join(pos) + "\n")
    (folder / "adjacency.csv").write_text("\n".join(adj) + "\n")
    return folder / "positions.csv", folder / "adjacency.csv", [float(v) for v in base(n, seed)[0].box]


def pegs_raw(positions, adjacency):
    """(labels in file order, {label: grain count}, {label: set of unordered id pairs})."""
    labels, grains = [], {}
    for line in Path(positions).read_text().split():
        t = int(line.split(",")[0])
        if t not in grains:
            labels.append(t)
            grains[t] = 0
        grains[t] += 1
    pairs = {t: set() for t in labels}
    for line in Path(adjacency).read_text().split():
        t, i, j = (int(v) for v in line.split(",")[:3])
        pairs[t].add((min(i, j), max(i, j)))
    return labels, grains, pairs


def lammps_raw(path):
    """[(timestep, rows as lists of str, columns)] of a (gzipped) LAMMPS dump, plain Python."""
    opener = gzip.open if str(path).endswith(".gz") else open
    with opener(path, "rt") as fh:
        lines = fh.read().splitlines()
    out, k = [], 0
    while k < len(lines):
        t, n = int(lines[k + 1]), int(lines[k + 3])
        cols = lines[k + 8].split()[2:]
        out.append((t, [s.split() for s in lines[k + 9:k + 9 + n]], cols))
        k += 9 + n
    return out


def shear_raw():
    """(timesteps, {t: grain count}, {t: set of unordered id pairs}) of the shear2d fixture."""
    grains = lammps_raw(SHEAR / "grains.dump.gz")
    steps = [t for t, _, _ in grains]
    count = {t: len(rows) for t, rows, _ in grains}
    pairs = {}
    for t, rows, cols in lammps_raw(SHEAR / "contacts.dump.gz"):
        a, b = cols.index("c_pl[1]"), cols.index("c_pl[2]")
        pairs[t] = {tuple(sorted((int(r[a]), int(r[b])))) for r in rows}
    return steps, count, pairs


def transitions(labels, pairs):
    """[(frame, contacts, kept, made, broken)], the first frame against an empty one."""
    out, prev = [], set()
    for t in labels:
        s = pairs[t]
        out.append((t, len(s), len(s & prev), len(s - prev), len(prev - s)))
        prev = s
    return out


def runs(labels, pairs):
    """Every uninterrupted run of a contact: sorted (i, j, first, last, frames, censored)."""
    out, start = [], {}
    for k, t in enumerate(labels):
        s = pairs[t]
        for p in s:
            start.setdefault(p, k)
        for p in [p for p in start if p not in s]:
            out.append((p, start.pop(p), k - 1))
    out += [(p, k0, len(labels) - 1) for p, k0 in start.items()]
    last = len(labels) - 1
    return sorted((p[0], p[1], labels[a], labels[b], b - a + 1, a == 0 or b == last)
                  for p, a, b in out)
