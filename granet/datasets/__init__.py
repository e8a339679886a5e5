"""Small packings made by granet's own generators, stored in granet's CSV normal form.

Each dataset is a folder ``<name>/`` with ``grains.csv`` (``id, x, y[, z],
r, mass, on_floor``; ``mass`` is the proper weight w0) and ``contacts.csv`` (``i, j, sender`` and, for the q-model,
``q``), described in ``manifest.json`` with the exact command and seed that
made it (see :data:`RECIPES`). ``sender`` is the grain of the pair that
rests on the other (the generator's exact orientation; -1 when the pair
carries nothing).

The files are looked for in ``$GRANET_DATASETS``, then in
``granet/datasets/data`` (the copy installed with the package), then in the
``datasets/`` folder of a source checkout.

Examples
--------
>>> import granet as gn
>>> gn.datasets.names()
['bidisperse-2d', 'deposition-2d', 'deposition-3d', 'qmodel-2d']
>>> pk, K = gn.datasets.load()          # the default, "deposition-2d"
>>> pk.n, pk.dim, K.n_pairs == 2 * int((~pk.on_floor).sum())
(2000, 2, True)
"""

import json
import os
from pathlib import Path

import numpy as np

from .._errors import InputError
from ._recipes import DEFAULT, RECIPES, build

__all__ = ["load", "names", "info", "transmission", "stored_transmission", "folder", "make",
           "DEFAULT", "RECIPES"]


def _candidates():
    env = os.environ.get("GRANET_DATASETS")
    if env:
        yield Path(env)
    here = Path(__file__).resolve().parent
    yield here / "data"
    yield here.parents[1] / "datasets"


def folder():
    """The folder holding ``manifest.json`` and the dataset subfolders."""
    for c in _candidates():
        if (c / "manifest.json").is_file():
            return c
    tried = ", ".join(str(c) for c in _candidates())
    raise InputError(f"granet's datasets are not installed (looked in {tried}); set GRANET_DATASETS "
                     "to a folder made by `python datasets/make.py`")


def _manifest():
    with open(folder() / "manifest.json") as fh:
        return json.load(fh)


def names():
    """Names of the bundled datasets, sorted."""
    return sorted(_manifest()["datasets"])


def info(name=DEFAULT):
    """The manifest entry of a dataset: description, command, seed, counts, box, files."""
    man = _manifest()["datasets"]
    if name not in man:
        raise InputError(f"no dataset {name!r}; there are {sorted(man)}")
    return dict(man[name])


def load(name=DEFAULT):
    """A bundled packing and its contacts.

    Parameters
    ----------
    name : str, default :data:`DEFAULT` (``"deposition-2d"``)
        One of :func:`names`.

    Returns
    -------
    pk : Packing
        With the stored periodic ``box`` and floor flags.
    K : Contacts
        ``attrs["sender"]``: grain index that rests on the other (-1: none);
        for ``"qmodel-2d"`` also ``attrs["q"]``, its fraction (see
        :func:`transmission`). ``attrs["normal"]``: unit vector from
        ``pairs[:, 0]`` to ``pairs[:, 1]``.
    """
    from ..io import from_tables, read_contacts, read_grains

    meta = info(name)
    base = folder() / name
    grains = read_grains(base / "grains.csv")
    contacts = read_contacts(base / "contacts.csv")
    pk, K, _ = from_tables(grains, contacts, box=meta["box"], floor="auto", images="error")
    return pk, K


def transmission(name="qmodel-2d"):
    """The stored transmission Q of a dataset that records fractions (the q-model lattice).

    Returns
    -------
    pk : Packing
    T : Transmission
        Edges ``sender → other grain of the pair`` with the stored fractions.

    Examples
    --------
    >>> import granet as gn
    >>> pk, T = gn.datasets.transmission("qmodel-2d")
    >>> res = gn.propagate(T)
    >>> res.weights.reshape(64, 64).mean(axis=1)[[0, 9, 63]].round(9).tolist()  # <w> = depth
    [1.0, 10.0, 64.0]
    """
    pk, K = load(name)
    if "q" not in K.attrs:
        raise InputError(f"dataset {name!r} stores contacts only; build Q with gn.transmission(pk, K)")
    return pk, stored_transmission(pk, K)


def stored_transmission(pk, K):
    """The transmission Q stored with contacts: edge ``sender → other grain`` with fraction ``q``.

    Parameters
    ----------
    pk : Packing
    K : Contacts
        With ``attrs["sender"]`` (grain index of the pair that passes weight
        to the other, -1 for a pair that carries nothing) and ``attrs["q"]``
        (the fraction), as loaded by :func:`load` or written by
        ``granet generate qmodel``. This is the ``"stored"`` rule of
        :func:`granet.report.analyze` and ``granet analyze --rule stored``.

    Returns
    -------
    Transmission
        The stored fractions as they are (rows are checked, not renormalised:
        see ``T.report``).

    Examples
    --------
    >>> import granet as gn
    >>> pk, K = gn.datasets.load("qmodel-2d")
    >>> T = gn.datasets.stored_transmission(pk, K)
    >>> T.n_edges == int((K.attrs["q"] > 0).sum())
    True
    """
    from ..transmissions import Transmission

    missing = [a for a in ("sender", "q") if a not in K.attrs]
    if missing:
        raise InputError(f"stored fractions need contact attributes 'sender' and 'q'; missing {missing}")
    s = np.asarray(K.attrs["sender"])
    q = np.asarray(K.attrs["q"], dtype=float)
    use = (s >= 0) & (q > 0)
    p = K.pairs[use]
    src = s[use]
    if not np.all((p[:, 0] == src) | (p[:, 1] == src)):
        k = int(np.flatnonzero(use)[np.flatnonzero((p[:, 0] != src) & (p[:, 1] != src))[0]])
        raise InputError(f"the sender of contact {k} is grain {s[k]}, not one of the pair {K.pairs[k].tolist()}")
    dst = np.where(p[:, 0] == src, p[:, 1], p[:, 0])
    return Transmission.from_arrays(pk.n, src, dst, q[use], packing=pk)


def make(target, which=None):
    """Regenerate datasets from their recipes into ``target`` (with ``manifest.json``).

    This is how the bundled files were made (``python datasets/make.py``).
    """
    from ..io import to_tables, write_table

    target = Path(target)
    target.mkdir(parents=True, exist_ok=True)
    man_path = target / "manifest.json"
    man = json.loads(man_path.read_text()) if man_path.is_file() else {"datasets": {}}
    for name in (which or sorted(RECIPES)):
        pk, K = build(name)
        grains, contacts = to_tables(pk, K)
        contacts = contacts[["i", "j", "sender"] + (["q"] if "q" in contacts.columns else [])]
        (target / name).mkdir(exist_ok=True)
        write_table(target / name / "grains.csv", grains)
        write_table(target / name / "contacts.csv", contacts)
        r = RECIPES[name]
        man["datasets"][name] = {
            "description": r["description"], "command": r["command"], "seed": r["seed"],
            "n_grains": int(pk.n), "n_contacts": int(K.n_pairs), "dim": int(pk.dim),
            "box": None if pk.box is None else [float(v) for v in pk.box],
            "files": ["grains.csv", "contacts.csv"],
        }
    man["default"] = DEFAULT
    man["format"] = ("granet normal form CSV: grains id,x,y[,z],r,mass,on_floor (mass = proper weight w0), "
                     "periodic ones with a first line '# granet periods: L...'; contacts i,j,sender[,q]; "
                     "floats as the shortest decimal that reads back as the same double")
    from ..io._api import atomic_path

    with atomic_path(man_path) as tmp:
        tmp.write_text(json.dumps(man, indent=1, sort_keys=True) + "\n")
    return man
