"""Frictional LAMMPS frames for benchmarks/forces.py, made once and cached outside the repository.

    python benchmarks/dem_frames.py [2d] [3d]     make the missing frames (needs ``lmp`` on PATH)

Each frame is a gravitational deposition by the input scripts of benchmarks/dem/
(``in.deposit2d``: 100 x 100 = 10⁴ disks; ``in.deposit3d``: 25 x 25 x 16 = 10⁴ spheres),
the protocol of the test references tests/data/lammps/friction2d and friction3d (Coulomb
μ = 0.5, a flat frictional floor, periodic sides, gravity 1; the same dumps) on a denser
initial lattice and with fewer steps. The dumps go to ``$GRANET_BENCH_CACHE`` (default
``~/.cache/granet-bench``)/``friction2d-10000`` and ``friction3d-10000``, gzip-compressed,
with the LAMMPS log; the benchmark reads them with :func:`granet.io.read_grains` /
:func:`granet.io.read_contacts`. A 3D frame takes about 45 minutes of one core, the 2D one
about 15 (LAMMPS 29 Sep 2021, Debian's ``lammps``; a shared 2-core machine).
"""

import os
import shutil
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent / "dem"
CACHE = Path(os.environ.get("GRANET_BENCH_CACHE", Path.home() / ".cache" / "granet-bench"))
#: name -> (input script, lattice counts)
FRAMES = {"2d": ("in.deposit2d", {"nx": 100, "ny": 100}),
          "3d": ("in.deposit3d", {"nx": 25, "ny": 25, "nz": 16})}
SEED = 20261225


def folder(name):
    script, counts = FRAMES[name]
    n = 1
    for v in counts.values():
        n *= v
    return CACHE / f"friction{name}-{n}"


def ready(name):
    f = folder(name)
    return all((f / k).exists() for k in ("grains.dump.gz", "contacts.dump.gz", "log.lammps"))


def make(name, lmp="lmp"):
    """Run the deposition of frame ``name`` ("2d" or "3d") unless it is cached; its folder."""
    f = folder(name)
    if ready(name):
        return f
    if shutil.which(lmp) is None:
        raise SystemExit(f"{lmp} not found: install LAMMPS (Debian package lammps) to make the DEM frames")
    f.mkdir(parents=True, exist_ok=True)
    script, counts = FRAMES[name]
    args = [lmp, "-in", str(HERE / script), "-log", "log.lammps", "-screen", "none", "-var", "seed", str(SEED)]
    for k, v in counts.items():
        args += ["-var", k, str(v)]
    subprocess.run(args, cwd=f, check=True)
    for k in ("grains.dump", "contacts.dump"):
        subprocess.run(["gzip", "-n", "-f", "-9", k], cwd=f, check=True)
    return f


def main():
    for name in sys.argv[1:] or sorted(FRAMES):
        print(f"{name}: {make(name)}", flush=True)


if __name__ == "__main__":
    main()
