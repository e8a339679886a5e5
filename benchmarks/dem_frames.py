"""Frictional LAMMPS frames for benchmarks/forces.py, made once and cached outside the repository.

    python benchmarks/dem_frames.py [2d] [3d]     make the missing frames (needs ``lmp`` on PATH)

Each frame is a gravitational deposition by the input scripts of benchmarks/dem/
(``in.deposit2d``: 100 x 100 = 10⁴ disks; ``in.deposit3d``: 25 x 25 x 16 = 10⁴ spheres),
the protocol of the test references tests/data/lammps/friction2d and friction3d (Coulomb
μ = 0.5, a flat frictional floor, periodic sides, gravity 1; the same dumps) on a denser
initial lattice: a fall under a weak drag (2D 60000 steps, 3D 30000), then a strong drag
(viscous 2.0) in blocks of 10000 steps, every rotation stopped after each block, until the
largest force on a grain (the log's ``fmax``) is below ``ftol`` = 1e-7 (at most 40 blocks).
The dumps go to ``$GRANET_BENCH_CACHE`` (default ``~/.cache/granet-bench``)/``friction2d-10000``
and ``friction3d-10000``, gzip-compressed, with the LAMMPS log; the benchmark reads them with
:func:`granet.io.read_grains` / :func:`granet.io.read_contacts` when they are static (final
``fmax`` ≤ :data:`STATIC_FMAX`), else the committed 2100-grain references.

Measured 2026-12-25 (LAMMPS 29 Sep 2021, Debian's ``lammps``, one process, ``nice -n 10``,
load average 12-25 on the 2 cores): 2D static after 12 blocks (180 000 steps; final fmax
7.1e-8, kinetic energy 1.8e-18), 353 CPU s (57 min wall), peak RSS 48 MB; 3D static after
37 blocks (400 000 steps; fmax 9.5e-8 at the last block), 1163 CPU s (77 min wall), 55 MB.
"""

import os
import re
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


#: A frame is static when the largest force on a grain at the end (the log's ``fmax``) is below
#: this (gravity 1: the smallest sphere weighs 0.27, the smallest disk 0.5).
STATIC_FMAX = 1e-3


def final_fmax(name):
    """The largest total force on a grain in the frame's final state (its log), or None."""
    log = folder(name) / "log.lammps"
    if not log.exists():
        return None
    m = re.findall(r"^kinetic energy: .*fmax ([-+0-9.eE]+)\s*$", log.read_text(), flags=re.M)
    return float(m[-1]) if m else None


def made(name):
    f = folder(name)
    return all((f / k).exists() for k in ("grains.dump.gz", "contacts.dump.gz", "log.lammps"))


def ready(name):
    """The frame is made and static (:data:`STATIC_FMAX`)."""
    fmax = final_fmax(name)
    return made(name) and fmax is not None and fmax <= STATIC_FMAX


def make(name, lmp="lmp"):
    """Run the deposition of frame ``name`` ("2d" or "3d") unless it is cached; its folder."""
    f = folder(name)
    if made(name):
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
        f = make(name)
        print(f"{name}: {f}, final fmax {final_fmax(name)}" + ("" if ready(name) else
              " (not static: benchmarks/forces.py uses the committed reference instead)"), flush=True)


if __name__ == "__main__":
    main()
