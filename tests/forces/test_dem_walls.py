"""A wall in the data is the floor (issue: a LAMMPS wall named by its fix id got a second floor).

Every LAMMPS input of tests/data/lammps, as committed and with its floor fix renamed
``wall`` (``fix wall all wall/gran ...``: the importer names wall rows by the fix id).
The reference count, the grains touching the floor wall, is read straight from the raw
grains dump: the contact flag ``f_<fix>[1]`` of the fix whose wall is the lower plane
along gravity (``yplane``/``zplane lo NULL``), found in the input script.
"""

import gzip
import re
from pathlib import Path

import numpy as np
import pytest

import granet as gn

LAMMPS = Path(__file__).resolve().parents[1] / "data" / "lammps"
#: folder -> (grains dump, contacts dump, log, mu, solve options)
INPUTS = {
    "friction2d": ("grains.dump.gz", "contacts.dump.gz", "log.lammps", 0.5, {}),
    "friction3d": ("grains.dump.gz", "contacts.dump.gz", "log.lammps", 0.5, {"torque_free": [272], "tol": 1e-7}),
    "isostatic2d": ("grains.dump.gz", "contacts.dump.gz", "log.lammps", 0.0, {}),
    ".": ("grains.dump", "contacts.dump", "log.lammps", 0.0, {}),  # floor particles, no wall
}


def _text(path):
    return gzip.open(path, "rt").read() if path.suffix == ".gz" else path.read_text()


def renamed(folder, tmp):
    """A copy of an input folder with the floor fix renamed ``wall`` (script, log and dumps)."""
    out = tmp / "renamed"
    out.mkdir()
    for f in folder.iterdir():
        if f.is_dir():
            continue
        t = re.sub(r"^(fix\s+)floor(\s)", r"\1wall\2", _text(f), flags=re.M).replace("f_floor[", "f_wall[")
        if f.suffix == ".gz":
            with gzip.open(out / f.name, "wt") as h:
                h.write(t)
        else:
            (out / f.name).write_text(t)
    return out


def grains_on_the_floor_wall(folder, grains, log):
    """Ids flagged by the lower wall's contact flag in the raw dump (no granet involved)."""
    script = Path(folder / log).read_text()
    dim = 2 if re.search(r"^dimension\s+2", script, flags=re.M) else 3
    axis = "xyz"[dim - 1]
    fixes = re.findall(rf"^fix\s+(\S+)\s+\S+\s+wall/gran\b.*\b{axis}plane\s+\S+\s+NULL", script, flags=re.M)
    lines = _text(folder / grains).splitlines()
    head = max(k for k, line in enumerate(lines) if line.startswith("ITEM: ATOMS"))
    cols = lines[head].split()[2:]
    data = np.array([line.split() for line in lines[head + 1:]], dtype=float)
    on = np.zeros(len(data), bool)
    for fix in fixes:
        on |= data[:, cols.index(f"f_{fix}[1]")] == 1
    return set(data[on, cols.index("id")].astype(int).tolist()), dim


def solved(folder, grains, contacts, log, mu, opts):
    g = gn.io.read_grains(folder / grains, log=folder / log)
    c = gn.io.read_contacts(folder / contacts, log=folder / log)
    pk, _, _ = gn.io.from_tables(g, c)
    has_wall = "wall" in c and (c["wall"] != "").any()
    fixed = None if has_wall else g["id"][g["type"] == 2].to_numpy()   # floor particles (fix setforce 0)
    return pk, gn.forces.solve(pk, c, mu=mu, fixed=fixed, **opts)


CASES = [(name, False) for name in INPUTS if name != "friction3d"] + [(name, True) for name in INPUTS]


@pytest.mark.parametrize("name, rename", CASES, ids=[f"{n}-{'wall' if r else 'asis'}" for n, r in CASES])
def test_one_floor_contact_per_grain_on_the_wall(name, rename, tmp_path):
    grains, contacts, log, mu, opts = INPUTS[name]
    folder = LAMMPS / name
    if rename:
        folder = renamed(folder, tmp_path)
    want, dim = grains_on_the_floor_wall(folder, grains, log)
    pk, F = solved(folder, grains, contacts, log, mu, opts)
    wall = F[F["j"] == -1]
    n = wall[["n" + a for a in "xyz"[:dim]]].to_numpy()
    under = n @ np.asarray(pk.down) > 1 - 1e-9            # floor rows, whatever their name
    ids = wall["i"].to_numpy()[under]
    assert len(ids) == len(want) and set(ids.tolist()) == want
    if want:
        assert set(wall["wall"][under]) == {"wall" if rename else "floor"}
        # the whole weight on that one floor (the side walls of isostatic2d are vertical)
        f = wall[["f" + a for a in "xyz"[:dim]]].to_numpy()[under]
        assert -(f @ np.asarray(pk.down)).sum() == pytest.approx(-pk.weights.sum(), rel=1e-9)


def test_on_floor_grains_off_the_data_wall_are_named():
    """A floor in the data and a floor flag on a grain that does not touch it: no second floor,
    a warning naming the grain (it then cannot be balanced: the error names it too)."""
    import warnings

    import pandas as pd

    pk = gn.Packing([[0.0, 1.0], [5.0, 1.0]], 1.0, weights=[1.0, 1.0], ids=[7, 9], on_floor=[True, True])
    walls = pd.DataFrame({"i": [7], "j": [-1], "wall": ["wall"], "nx": [0.0], "ny": [-1.0]})
    with pytest.warns(gn.GranetWarning, match=r"1 grain\(s\) with on_floor \(ids \[9\]\).*\['wall'\]"):
        with pytest.raises(gn.forces.ForceBalanceError) as err:
            gn.forces.solve(pk, None, mu=0, walls=walls)
    assert err.value.table["id"].tolist() == [9]
    one = gn.Packing([[0.0, 1.0]], 1.0, weights=[1.0], ids=[7], on_floor=[True])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        F = gn.forces.solve(one, None, mu=0.5, walls=walls)
    assert F["wall"].tolist() == ["wall"] and F["fn"].tolist() == pytest.approx([1.0])
