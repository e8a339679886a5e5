"""How each bundled dataset was made: the exact command (evaluated as written) and its seed."""

import numpy as np

__all__ = ["RECIPES", "DEFAULT", "build"]

#: name -> description and the Python expression that made it (``gn`` is granet).
RECIPES = {
    "deposition-2d": {
        "description": "2D sequential deposition (Visscher & Bolsterli) of 2000 equal disks of radius 1, "
                       "periodic sides; K = the supports each disk rests on (2 per disk off the floor).",
        "command": "gn.generate.deposition(2000, dim=2, radii=1.0, seed=20021)",
        "seed": 20021,
    },
    "bidisperse-2d": {
        "description": "2D sequential deposition of 2000 disks, half of radius 0.7 and half of radius 1.0 "
                       "in random order, periodic sides.",
        "command": "gn.generate.deposition(2000, dim=2, radii=('bidisperse', 0.7, 1.0, 0.5), seed=20022)",
        "seed": 20022,
    },
    "deposition-3d": {
        "description": "3D sequential deposition of 2000 equal spheres of radius 1, periodic in x and y; "
                       "3 supports per sphere off the floor.",
        "command": "gn.generate.deposition(2000, dim=3, radii=1.0, seed=20023)",
        "seed": 20023,
    },
    "qmodel-2d": {
        "description": "2D q-model lattice, 64 sites wide (periodic) and 64 rows deep, N = 2 supports, "
                       "fractions uniform on the simplex; contacts carry the sender and its fraction q.",
        "command": "gn.generate.qmodel(64, 64, supports=2, dim=2, law='uniform', seed=20024)",
        "seed": 20024,
    },
}

#: The dataset the README's main job uses.
DEFAULT = "deposition-2d"


def build(name):
    """Run a recipe: ``(pk, K)`` with ``K.attrs["sender"]`` (and ``"q"`` for the q-model)."""
    import granet as gn

    out = eval(RECIPES[name]["command"], {"gn": gn, "__builtins__": {}})  # noqa: S307 (our own constant)
    pk, second = out
    if isinstance(second, gn.Transmission):
        T = second
        K = T.contacts
        p = K.pairs
        n = np.int64(pk.n)
        kp = p[:, 0].astype(np.int64) * n + p[:, 1]
        src, dst = np.asarray(T.senders), np.asarray(T.supporters)
        ke = np.minimum(src, dst).astype(np.int64) * n + np.maximum(src, dst)
        pos = np.searchsorted(kp, ke)
        sender = np.full(K.n_pairs, -1, np.int64)
        q = np.zeros(K.n_pairs)
        sender[pos] = src
        q[pos] = T.fractions
        K = gn.Contacts(pk.n, p, attrs={"sender": sender, "q": q}, packing=pk)
    else:
        K = gn.Contacts(pk.n, second.pairs, attrs={"sender": np.asarray(second.attrs["sender"])},
                        packing=pk)
    return pk, K
