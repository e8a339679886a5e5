"""The committed LAMMPS dumps read with plain numpy/pandas (no granet): the independent reference
of tests/analysis/test_measured*.py.

Column meanings, from the input scripts (tests/data/lammps/*/in.deposit) and the LAMMPS manual:

- grains.dump: ``id type x y [z] radius mass fx fy [fz]`` then ``f_<wall>[k]`` of
  ``fix wall/gran ... contacts``: [1] contact flag, [2-4] force of the wall on the atom,
  [5-7] contact point (2D dumps omit [4] and [7]).
- contacts.dump (``compute property/local patom1 patom2`` + ``pair/local``): frictional runs
  ``dist eng force fx fy fz p1 p2 p3 p4 p10 p11 p12`` (pair granular: fx fy fz the normal force
  on atom 1, p1-p3 the tangential force on atom 1, p4 its magnitude, p10-p12 = x1 - x2);
  isostatic2d ``dist fx fy fz`` (gran/hooke, frictionless: the whole force on atom 1).
"""

import gzip
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pandas as pd

DATA = Path(__file__).resolve().parent / "data" / "lammps"
FOLDERS = {"2d": "friction2d", "3d": "friction3d", "isostatic2d": "isostatic2d"}


def _table(path, item):
    with gzip.open(path, "rt") as fh:
        lines = fh.read().splitlines()
    k = next(i for i, s in enumerate(lines) if s.startswith(f"ITEM: {item}"))
    cols = lines[k].split()[2:]
    box = np.array([[float(v) for v in s.split()[:2]] for s in lines[k - 3:k]])
    rows = np.array([s.split() for s in lines[k + 1:] if s.strip()], float)
    return pd.DataFrame(rows, columns=cols), lines[k - 4].split()[3:], box


def raw(name):
    """Grains and contacts of one run as plain arrays, aligned by LAMMPS atom id."""
    folder = DATA / FOLDERS[name]
    g, bc, box = _table(folder / "grains.dump.gz", "ATOMS")
    c, _, _ = _table(folder / "contacts.dump.gz", "ENTRIES")
    dim = 3 if "z" in g.columns else 2
    ax = "xyz"[:dim]
    g = g.astype({"id": int}).set_index("id")
    i, j = c["c_pl[1]"].astype(int).to_numpy(), c["c_pl[2]"].astype(int).to_numpy()
    if name == "isostatic2d":
        f_on_i = c[["c_pf[2]", "c_pf[3]", "c_pf[4]"][:dim]].to_numpy()
        d = g.loc[i, list(ax)].to_numpy() - g.loc[j, list(ax)].to_numpy()   # x_i - x_j (no periodic side)
        walls = ["floor", "sides"]
    else:
        normal = c[["c_pf[4]", "c_pf[5]", "c_pf[6]"][:dim]].to_numpy()
        tang = c[["c_pf[7]", "c_pf[8]", "c_pf[9]"][:dim]].to_numpy()
        f_on_i = normal + tang
        d = c[["c_pf[11]", "c_pf[12]", "c_pf[13]"][:dim]].to_numpy()           # x_i - x_j, minimum image
        walls = ["floor"]
    # wall contacts: one per (grain, wall fix) with the flag set
    wid, wf, wc = [], [], []
    fcols = [2, 3, 4][:dim]
    ccols = [5, 6, 7][:dim]
    for w in walls:
        on = g[f"f_{w}[1]"].to_numpy() == 1
        wid.append(g.index.to_numpy()[on])
        wf.append(g.loc[on, [f"f_{w}[{k}]" for k in fcols]].to_numpy())      # force of the wall ON the grain
        wc.append(g.loc[on, [f"f_{w}[{k}]" for k in ccols]].to_numpy())      # contact point
    wid, wf, wc = np.concatenate(wid), np.vstack(wf), np.vstack(wc)
    return SimpleNamespace(name=name, dim=dim, axes=ax, grains=g, i=i, j=j, f_on_i=f_on_i, d=d,
                           wall_id=wid, wall_force=wf, wall_point=wc, box=box, bc=bc)
