"""The frictional LAMMPS reference depositions of tests/data/lammps/friction2d and friction3d.

Made by the project's own input scripts (``in.deposit``; regenerate with
``bash tests/data/lammps/run.sh``) with Debian's LAMMPS 29 Sep 2021: gravitational
depositions of 2100 polydisperse grains (diameters uniform in [0.8, 1.2]) with
Coulomb friction mu = 0.5 (``pair granular`` hooke + linear_history), on a flat
frictional wall (``fix floor wall/gran ... contacts``), periodic sides, relaxed
until static. Units lj, gravity 1 along -y (2D) / -z (3D), so weights = masses.

``"isostatic2d"`` (tests/data/lammps/isostatic2d) is a small frictionless run:
144 polydisperse disks in a box of flat frictionless walls (``fix floor`` and
``fix sides wall/gran``, xmu = 0), stiff Hookean contacts, relaxed until static
(largest dumped force 1e-10): an isostatic packing (287 contact forces for 287
independent balance equations), whose forces balance alone determines.

Usage (tests/ is on the path)::

    from lammps_refs import load_reference
    ref = load_reference("2d")
    T = gn.transmission(ref.packing, ref.contacts, rule="measured", forces=ref.forces)

Everything is aligned to ``ref.packing`` (grain k has id ``ref.packing.ids[k]``,
the LAMMPS atom id; the dumps list atoms in LAMMPS' own, unsorted order):

``packing``
    :class:`granet.Packing`: LAMMPS ids, weights = mass * 1, the periodic box,
    ``on_floor`` = the grains touching the wall (the fix's contact flag).
``contacts``, ``forces``
    :class:`granet.Contacts` K of the grain-grain contacts and the full contact
    force (normal + tangential) exerted by ``K.pairs[:, 0]`` on ``K.pairs[:, 1]``.
``table``
    The normal-form contacts table as ``gn.io.read_contacts`` gives it: grain-grain
    rows, then the wall rows (``j = -1``, ``wall`` = the fix ID, force by the grain on
    the wall, the dumped contact point; in the frictional runs also the wall normal
    ``nx ny [nz]`` the importer derives from the fix's ``yplane``/``zplane``).
``wall_force``
    (N, D): the force of the wall ON each grain (zero for grains off the wall).
``imbalance``
    (N, D): the total force LAMMPS dumped for each grain (gravity + contacts + wall),
    i.e. the residual of the static state.
``log_counts``
    ``{"grain_grain": ..., "grain_wall": ...}`` as the input script printed them
    (``compute contact/atom`` sum / 2 and ``compute reduce sum`` of the wall flag).
"""

import functools
import re
from pathlib import Path
from types import SimpleNamespace

import numpy as np

import granet as gn

DATA = Path(__file__).parent / "data" / "lammps"
#: name -> folder of a reference run (input script in.deposit, log.lammps, gzipped dumps)
REFERENCES = {"2d": DATA / "friction2d", "3d": DATA / "friction3d"}
#: the frictionless isostatic run (same layout, pair gran/hooke, walls floor and sides)
FRICTIONLESS = {"isostatic2d": DATA / "isostatic2d"}


def log_counts(log):
    """The contact counts the input script printed into its log."""
    text = Path(log).read_text()
    out = {}
    for key, label in (("grain_grain", "grain-grain contacts"), ("grain_wall", "grain-wall contacts")):
        m = re.findall(rf"^{label}: (\d+(?:\.0+)?)\s*$", text, flags=re.M)
        out[key] = int(float(m[-1]))
    return out


@functools.lru_cache(maxsize=None)
def load_reference(name):
    """Load one reference run (``"2d"``, ``"3d"`` or ``"isostatic2d"``); see the module docstring."""
    folder = {**REFERENCES, **FRICTIONLESS}[name]
    log = folder / "log.lammps"
    grains = gn.io.read_grains(folder / "grains.dump.gz", log=log)
    table = gn.io.read_contacts(folder / "contacts.dump.gz", log=log)
    pk, K, forces = gn.io.from_tables(grains, table)
    dim = pk.dim
    axes = "xyz"[:dim]
    index = {int(v): k for k, v in enumerate(np.asarray(pk.ids))}
    walls = table[table["wall"] != ""]
    rows = np.array([index[int(v)] for v in walls["i"]], dtype=np.int64)
    wall_force = np.zeros((pk.n, dim))
    np.add.at(wall_force, rows, -walls[["f" + a for a in axes]].to_numpy())  # table: by the grain on the wall
    imbalance = grains[["f" + a for a in axes]].to_numpy(dtype=float)
    return SimpleNamespace(name=name, folder=folder, log=log, grains=grains, table=table, packing=pk,
                           contacts=K, forces=forces, wall_force=wall_force, imbalance=imbalance,
                           log_counts=log_counts(log))


def net_forces(ref):
    """Per grain: weight (along -last axis) + the contact forces it receives + the wall force."""
    pk, K, F = ref.packing, ref.contacts, ref.forces
    total = np.zeros((pk.n, pk.dim))
    np.add.at(total, K.pairs[:, 1], F)   # F: by pairs[:, 0] on pairs[:, 1]
    np.add.at(total, K.pairs[:, 0], -F)
    total[:, -1] -= pk.weights
    return total + ref.wall_force
