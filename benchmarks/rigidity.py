"""Rigidity and topology at scale: the pebble game against one connected-components pass.

    PYTHONPATH=. python benchmarks/rigidity.py [--n 100000]

A jittered triangular lattice of N disks with 35 % of its bonds removed at random
(near the rigidity threshold, where the game does the most work) is played with the
(2,3) game and, with random forces, the (3,3) frictional game; each time is compared with
one ``scipy.sparse.csgraph.connected_components`` of the same contacts. The persistence of
the contact network (flag complex, gudhi) is timed on the same network. Every run is
repeated on randomly permuted grain ids and the answers checked equal. Kernels are
compiled at a warm-up (GRANET_INTERPRET_SECONDS=0).

Measured (2-core machine shared by ~7 sessions, N = 99856, 193391 contacts): one
connected_components 0.015 s; the (2,3) game 1.3 s (ratio 87; largest cluster 2639 grains);
the (3,3) game 101 s (ratio 6800; largest cluster 80683 grains: the rigid-component search
repeats pebble searches across the giant cluster, the known super-linear case of the game);
persistence 1.1 s (ratio 75). At N = 2·10⁴ the (3,3) game took 1.5 s.
"""

import argparse
import os
import time

os.environ.setdefault("GRANET_INTERPRET_SECONDS", "0")

import numpy as np  # noqa: E402
import scipy.sparse as sp  # noqa: E402
from scipy.sparse.csgraph import connected_components  # noqa: E402

import granet as gn  # noqa: E402
from granet.analysis import force_topology  # noqa: E402
from granet.rigidity import rigid_clusters  # noqa: E402


def network(n, seed=0, keep=0.65):
    g = np.random.default_rng(seed)
    L = int(round(np.sqrt(n)))
    i, j = np.meshgrid(np.arange(L), np.arange(L), indexing="ij")
    idx = (i * L + j)
    x = np.c_[2.0 * i.ravel() + (j.ravel() % 2), np.sqrt(3.0) * j.ravel()]
    x += g.normal(0, 0.01, x.shape)
    e = [np.c_[idx[:-1, :].ravel(), idx[1:, :].ravel()], np.c_[idx[:, :-1].ravel(), idx[:, 1:].ravel()]]
    odd = (j[:-1, :-1] % 2 == 1)
    e.append(np.c_[np.where(odd, idx[:-1, :-1] + L, idx[:-1, :-1]).ravel(),
                   np.where(odd, idx[:-1, 1:], idx[1:, 1:]).ravel()])
    p = np.vstack(e)
    p = p[g.random(len(p)) < keep]
    f = g.exponential(1.0, len(p))
    return x, p, f, g.uniform(0, 0.6, len(p))


def build(x, p, fn, ft, perm=None):
    n = len(x)
    perm = np.arange(n) if perm is None else perm
    inv = np.argsort(perm)
    pk = gn.Packing(x[perm], 1.0, ids=np.arange(n)[perm])
    return pk, gn.Contacts(n, inv[p], attrs={"fn": fn, "ft": ft}, packing=pk)


def timed(fn, *a, **k):
    t = time.perf_counter()
    out = fn(*a, **k)
    return out, time.perf_counter() - t


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=100_000)
    args = ap.parse_args()
    x, p, fn, ft = network(args.n)
    small = network(400, seed=1)
    rigid_clusters(*build(*small))                 # warm-up: compile the kernels
    rigid_clusters(*build(*small), mu=0.5)
    perm = np.random.default_rng(7).permutation(len(x))
    for label, pm in (("ids in order", None), ("permuted ids", perm)):
        pk, K = build(x, p, fn, ft, pm)
        A = sp.coo_matrix((np.ones(K.n_pairs), (K.pairs[:, 0], K.pairs[:, 1])), shape=(pk.n, pk.n))
        (_, _), t_cc = timed(connected_components, A, directed=False)
        r2, t2 = timed(rigid_clusters, pk, K)
        r3, t3 = timed(rigid_clusters, pk, K, mu=0.5)
        top, tt = timed(force_topology, K)
        print(f"{label}: N={pk.n} contacts={K.n_pairs}: connected_components {t_cc:.3f} s; "
              f"(2,3) game {t2:.2f} s (ratio {t2 / t_cc:.0f}), largest {r2.summary.largest_grains[0]}, "
              f"floppy {r2.floppy_modes}; (3,3) game {t3:.2f} s (ratio {t3 / t_cc:.0f}), largest "
              f"{r3.summary.largest_grains[0]}; persistence {tt:.2f} s (ratio {tt / t_cc:.0f}), "
              f"{len(top.diagram)} classes")
        if pm is None:
            ref = (r2.clusters.grains.tolist(), r3.clusters.grains.tolist(), r2.floppy_modes,
                   top.diagram[["dim", "birth", "death"]].to_numpy())
        else:
            assert r2.clusters.grains.tolist() == ref[0] and r3.clusters.grains.tolist() == ref[1]
            assert r2.floppy_modes == ref[2]
            assert np.array_equal(top.diagram[["dim", "birth", "death"]].to_numpy(), ref[3])
            print("permuted ids: same clusters, floppy modes and diagrams")


if __name__ == "__main__":
    main()
