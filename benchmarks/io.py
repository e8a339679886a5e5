"""Reading 10^6 contacts: granet's readers against plain pandas.read_csv on the same file.

Run: python benchmarks/io.py [n_contacts] [n_disks]

Two files are written to a temporary folder: a CSV contacts table
(``i,j,fn,ft,nx,ny``) and a LAMMPS ``dump local`` with the documented
``property/local patom1 patom2`` + ``pair/local dist fx fy fz`` columns. Each
is read by ``gn.io.read_contacts`` (which validates ids, numbers and NaNs,
and for the dump locates the timestep, recognises the columns and converts
the force convention) and by ``pandas.read_csv`` (the baseline: the same
bytes parsed as a plain table, nothing checked). The target is a ratio <= 2.
A third file is a ``dump local`` of ``pair granular`` with the user's own
compute names, read through the run's input script (``log=``): the columns
are mapped from the ``compute`` commands and the normal and tangential force
vectors summed.
Peak memory is the process's maximum resident set size (ru_maxrss).

The dense-matrix route writes the three PeGS matrices of ``n_disks`` disks
(``*_NormWeightedAdjacencyMatrix.dlm``, ``Tan…``, ``Binary…``: N x N CSV,
about 6 contacts per disk, asymmetric values, 2 % one-sided) and reads them
with ``gn.io.read_contacts`` (checks, pairing of the two fits, merging)
against ``pandas.read_csv(header=None)`` of the same three files.
"""

import os
import resource
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("GRANET_INTERPRET_SECONDS", "0")  # kernels compile at the warm-up (granet._jit)

import numpy as np
import pandas as pd

import granet.io as gio


def best_of(fn, repeat=3):
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return min(times), out


def make_files(folder, m, seed=0):
    g = np.random.default_rng(seed)
    n = m // 2
    i = g.integers(1, n + 1, m)
    j = (i + g.integers(1, 50, m) - 1) % n + 1
    ang = g.random(m) * 2 * np.pi
    fn = g.exponential(1.0, m)
    ft = g.normal(0, 0.1, m)
    csv = folder / "contacts.csv"
    pd.DataFrame({"i": i, "j": j, "fn": fn, "ft": ft, "nx": np.cos(ang), "ny": np.sin(ang)}).to_csv(
        csv, index=False, float_format="%.10g")
    dump = folder / "contacts.dump"
    with open(dump, "w") as fh:
        fh.write(f"ITEM: TIMESTEP\n1000\nITEM: NUMBER OF ENTRIES\n{m}\nITEM: BOX BOUNDS pp ff pp\n"
                 "0 100\n0 100\n-0.5 0.5\n"
                 "ITEM: ENTRIES index c_pl[1] c_pl[2] c_pf[1] c_pf[2] c_pf[3] c_pf[4] \n")
        body = pd.DataFrame({"index": np.arange(1, m + 1), "a": i, "b": j, "d": 0.9 + 0.1 * g.random(m),
                             "fx": fn * np.cos(ang), "fy": fn * np.sin(ang), "fz": 0.0})
        body.to_csv(fh, sep=" ", header=False, index=False, float_format="%.10g")
    return csv, dump


LOG_SCRIPT = """dimension 2
pair_style granular
compute pl all property/local patom1 patom2 cutoff radius
compute pf all pair/local dist eng force fx fy fz p1 p2 p3 p4 p10 p11 p12 cutoff radius
dump c all local 1000 granular.dump index c_pl[1] c_pl[2] {cols}
"""


def make_log_mapped(folder, m, seed=1):
    """A pair-granular dump local (15 columns) and the input script that defines its computes."""
    g = np.random.default_rng(seed)
    n = m // 2
    i = g.integers(1, n + 1, m)
    j = (i + g.integers(1, 50, m) - 1) % n + 1
    cols = " ".join(f"c_pf[{k}]" for k in range(1, 14))
    (folder / "in.granular").write_text(LOG_SCRIPT.format(cols=cols))
    dump = folder / "granular.dump"
    with open(dump, "w") as fh:
        fh.write(f"ITEM: TIMESTEP\n1000\nITEM: NUMBER OF ENTRIES\n{m}\nITEM: BOX BOUNDS pp ff pp\n"
                 f"0 100\n0 100\n-0.5 0.5\nITEM: ENTRIES index c_pl[1] c_pl[2] {cols}\n")
        body = {"index": np.arange(1, m + 1), "a": i, "b": j}
        for k in range(1, 14):
            body[k] = 0.0 if k in (6, 9, 13) else g.normal(0, 1, m)
        pd.DataFrame(body).to_csv(fh, sep=" ", header=False, index=False, float_format="%.10g")
    return dump, folder / "in.granular"


def make_matrices(folder, n, seed=0):
    g = np.random.default_rng(seed)
    m = 3 * n
    i = g.integers(0, n, m)
    j = (i + g.integers(1, 40, m)) % n
    fn = np.zeros((n, n))
    fn[i, j] = g.uniform(0.1, 2.0, m)
    fn[j, i] = fn[i, j] * g.uniform(0.8, 1.2, m)
    lone = g.random(m) < 0.02
    fn[j[lone], i[lone]] = 0.0
    ft = np.where(fn > 0, g.normal(0, 0.1, (n, n)), 0.0)
    paths = []
    for suffix, a in (("Norm", fn), ("Tan", ft), ("Binary", (fn > 0).astype(float))):
        p = folder / f"frame_{suffix}WeightedAdjacencyMatrix.dlm".replace("BinaryWeighted", "Binary")
        np.savetxt(p, a, delimiter=",", fmt="%.5g")
        paths.append(p)
    return paths


def matrices(folder, n):
    paths = make_matrices(folder, n)
    size = sum(p.stat().st_size for p in paths) / 2**20
    print(f"{n} disks: three PeGS {n} x {n} matrices, {size:.1f} MiB")
    t_pd, _ = best_of(lambda: [pd.read_csv(p, header=None) for p in paths])
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        t_gn, ours = best_of(lambda: gio.read_contacts(paths[0]))
    print(f"PeGS dense pandas.read_csv {t_pd:6.3f} s   gn.io.read_contacts {t_gn:6.3f} s   "
          f"ratio {t_gn / t_pd:5.2f}  (target <= 2; {len(ours)} contacts)")


def main(m=1_000_000, n_disks=2000):
    with tempfile.TemporaryDirectory() as tmp:
        csv, dump = make_files(Path(tmp), m)
        print(f"{m} contacts: CSV {csv.stat().st_size / 2**20:.1f} MiB, "
              f"dump local {dump.stat().st_size / 2**20:.1f} MiB")
        t_pd, base = best_of(lambda: pd.read_csv(csv))
        t_gn, ours = best_of(lambda: gio.read_contacts(csv))
        assert len(ours) == len(base) == m
        print(f"CSV        pandas.read_csv {t_pd:6.3f} s   gn.io.read_contacts {t_gn:6.3f} s   "
              f"ratio {t_gn / t_pd:5.2f}  (target <= 2)")
        t_pd2, base2 = best_of(lambda: pd.read_csv(dump, sep=r"\s+", skiprows=9, header=None))
        t_gn2, ours2 = best_of(lambda: gio.read_contacts(dump))
        assert len(ours2) == len(base2) == m
        print(f"dump local pandas.read_csv {t_pd2:6.3f} s   gn.io.read_contacts {t_gn2:6.3f} s   "
              f"ratio {t_gn2 / t_pd2:5.2f}  (target <= 2)")
        gdump, script = make_log_mapped(Path(tmp), m)
        t_pd3, base3 = best_of(lambda: pd.read_csv(gdump, sep=r"\s+", skiprows=9, header=None))
        t_gn3, ours3 = best_of(lambda: gio.read_contacts(gdump, log=script))
        assert len(ours3) == len(base3) == m and ours3.attrs["report"]["columns_from"] == "log"
        print(f"log-mapped pandas.read_csv {t_pd3:6.3f} s   gn.io.read_contacts {t_gn3:6.3f} s   "
              f"ratio {t_gn3 / t_pd3:5.2f}  (target <= 2; dump local of pair granular + input script)")
        matrices(Path(tmp), n_disks)
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"peak resident memory {peak:.0f} MiB")


if __name__ == "__main__":
    main(int(float(sys.argv[1])) if len(sys.argv) > 1 else 1_000_000,
         int(float(sys.argv[2])) if len(sys.argv) > 2 else 2000)
