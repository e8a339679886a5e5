"""A loop-by-loop reference of granet's force-chain definition (analysis/_chains.py).

Written from the definition in the module docstring, not from the vectorised code: a grain's
chain link is its largest-force out-edge when that edge is strong; at a grain where several
links arrive, the strongest continues the chain (ties: the supporter with the smallest external
id for the dominant out-edge, the sender with the smallest external id for the arrival), the others end there. Chains are the maximal
paths of links, numbered longest first (ties: by head grain id).
"""

import math

import numpy as np


def reference_chains(src, dst, f, strong, n, pos=None, down=None, box=None, layer=None, min_grains=2,
                     ids=None):
    """List of chain dicts (keys as force_chains' columns) and the grain -> chain map.

    ``box``: periods of the first D-1 axes (np.inf: open); steps are minimum images and the
    end-to-end vector is the sum of the steps. ``ids``: the grains' external ids (default:
    their indices), which decide ties between equal forces.
    """
    key = (lambda g: g) if ids is None else (lambda g: ids[g])
    src, dst, f = list(map(int, src)), list(map(int, dst)), [float(v) for v in f]
    dominant = {}
    for e, (s, v) in enumerate(zip(src, f)):
        if s not in dominant or v > f[dominant[s]] or (v == f[dominant[s]] and
                                                       key(dst[e]) < key(dst[dominant[s]])):
            dominant[s] = e
    arrival = {}
    for s in sorted(dominant):
        e = dominant[s]
        if not strong[e]:
            continue
        a = arrival.get(dst[e])
        if a is None or f[e] > f[a] or (f[e] == f[a] and key(s) < key(src[a])):
            arrival[dst[e]] = e
    succ, pred, link_of = {}, {}, {}
    for d, e in arrival.items():
        succ[src[e]], pred[d], link_of[src[e]] = d, src[e], e
    members = set(succ) | set(pred)
    chains = []
    for head in sorted(g for g in members if g not in pred):
        path, edges = [head], []
        while path[-1] in succ:
            edges.append(link_of[path[-1]])
            path.append(succ[path[-1]])
        c = {"head": head, "path": path, "start": head, "end": path[-1], "grains": len(path),
             "links": len(path) - 1, "mean_force": sum(f[e] for e in edges) / len(edges),
             "max_force": max(f[e] for e in edges),
             "layers": float(len({int(layer[g]) for g in path})) if layer is not None else math.nan}
        if pos is not None:
            steps = [_image(np.asarray(pos[b], float) - np.asarray(pos[a], float), box)
                     for a, b in zip(path, path[1:])]
            v = sum(steps)
            c["length"] = float(sum(math.sqrt(float(s @ s)) for s in steps))
            c["extent"] = math.sqrt(float(v @ v))
            cos = float(v @ np.asarray(down, float)) / c["extent"]
            c["angle"] = math.degrees(math.acos(max(-1.0, min(1.0, cos))))
        chains.append(c)
    chains = sorted((c for c in chains if c["grains"] >= min_grains), key=lambda c: (-c["grains"], c["head"]))
    grain_chain = np.full(n, -1)
    for k, c in enumerate(chains):
        grain_chain[c["path"]] = k
    return chains, grain_chain


def assert_chains_match(ch, ref, grain_chain, cols=("start", "end", "grains", "links", "mean_force",
                                                    "max_force")):
    """force_chains' table ``ch`` equals the reference, row by row."""
    assert len(ch) == len(ref)
    assert np.array_equal(ch.attrs["grain_chain"], grain_chain)
    assert ch.chain.tolist() == list(range(len(ref)))
    for c in cols:
        want = np.array([r[c] for r in ref], float)
        np.testing.assert_allclose(ch[c].to_numpy(float), want, rtol=1e-9, atol=1e-9, err_msg=c)


def local_strong(f, group):
    """f > the mean force of the edges in the same group (layer or level), group by group."""
    f, group = np.asarray(f, float), np.asarray(group)
    strong = np.zeros(f.size, bool)
    for g in set(group.tolist()):
        e = group == g
        strong[e] = f[e] > np.mean(f[e])
    return strong


def _image(d, box):
    """Minimum image of a centre-to-centre vector on the periodic axes."""
    if box is not None:
        for a, period in enumerate(box):
            if math.isfinite(period):
                d[a] -= period * round(d[a] / period)
    return d
