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

Each file is also written with its grain ids randomly relabelled and its rows
shuffled (as users' files come) and read again: both ratios are printed, and
the permuted read is checked to equal the first after mapping ids back.

The dense-matrix route writes the three PeGS matrices of ``n_disks`` disks
(``*_NormWeightedAdjacencyMatrix.dlm``, ``Tan…``, ``Binary…``: N x N CSV,
about 6 contacts per disk, asymmetric values, 2 % one-sided) and reads them
with ``gn.io.read_contacts`` (checks, pairing of the two fits, merging)
against ``pandas.read_csv(header=None)`` of the same three files.
"""

import os
import resource
import sys
import warnings
import tempfile
import time
from pathlib import Path

os.environ.setdefault("GRANET_INTERPRET_SECONDS", "0")  # kernels compile at the warm-up (granet._jit)

import numpy as np
import pandas as pd

import granet.io as gio

sys.path.insert(0, str(Path(__file__).parent))
from _dags import inverse, permutation, same  # noqa: E402


def best_of(fn, repeat=3):
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return min(times), out


class Relabel:
    """Random new ids for grains 1..n (``new[old]``) and a random order of ``m`` rows."""

    def __init__(self, n, m, seed=7):
        self.new = np.r_[0, permutation(n, seed) + 1]
        self.old = np.r_[0, inverse(self.new[1:] - 1) + 1]  # old id of each new id
        self.rows = permutation(m, seed + 1)

    def ids(self, i):
        return self.new[i]

    def back(self, table):
        """A table read from the relabelled file with the ids and row order of the original."""
        t = table.copy()
        for c in ("i", "j"):
            t[c] = self.old[t[c].to_numpy()]
        out = t.iloc[inverse(self.rows)].reset_index(drop=True)
        out.attrs = {}
        return out


def same_table(a, b):
    """Same columns and values (ids exactly, floats to 1e-12)."""
    return list(a.columns) == list(b.columns) and all(same(a[c].to_numpy(), b[c].to_numpy()) for c in a.columns
                                                      if a[c].dtype.kind in "iufb")


def make_files(folder, m, seed=0, relabel=None):
    g = np.random.default_rng(seed)
    n = m // 2
    i = g.integers(1, n + 1, m)
    j = (i + g.integers(1, 50, m) - 1) % n + 1
    ang = g.random(m) * 2 * np.pi
    fn = g.exponential(1.0, m)
    ft = g.normal(0, 0.1, m)
    d = 0.9 + 0.1 * g.random(m)
    tag = ""
    if relabel is not None:
        r = relabel.rows
        i, j, ang, fn, ft, d = relabel.ids(i[r]), relabel.ids(j[r]), ang[r], fn[r], ft[r], d[r]
        tag = "_perm"
    csv = folder / f"contacts{tag}.csv"
    pd.DataFrame({"i": i, "j": j, "fn": fn, "ft": ft, "nx": np.cos(ang), "ny": np.sin(ang)}).to_csv(
        csv, index=False, float_format="%.10g")
    dump = folder / f"contacts{tag}.dump"
    with open(dump, "w") as fh:
        fh.write(f"ITEM: TIMESTEP\n1000\nITEM: NUMBER OF ENTRIES\n{m}\nITEM: BOX BOUNDS pp ff pp\n"
                 "0 100\n0 100\n-0.5 0.5\n"
                 "ITEM: ENTRIES index c_pl[1] c_pl[2] c_pf[1] c_pf[2] c_pf[3] c_pf[4] \n")
        body = pd.DataFrame({"index": np.arange(1, m + 1), "a": i, "b": j, "d": d,
                             "fx": fn * np.cos(ang), "fy": fn * np.sin(ang), "fz": 0.0})
        body.to_csv(fh, sep=" ", header=False, index=False, float_format="%.10g")
    return csv, dump


LOG_SCRIPT = """dimension 2
pair_style granular
compute pl all property/local patom1 patom2 cutoff radius
compute pf all pair/local dist eng force fx fy fz p1 p2 p3 p4 p10 p11 p12 cutoff radius
dump c all local 1000 granular.dump index c_pl[1] c_pl[2] {cols}
"""


def make_log_mapped(folder, m, seed=1, relabel=None):
    """A pair-granular dump local (15 columns) and the input script that defines its computes."""
    g = np.random.default_rng(seed)
    n = m // 2
    i = g.integers(1, n + 1, m)
    j = (i + g.integers(1, 50, m) - 1) % n + 1
    cols = " ".join(f"c_pf[{k}]" for k in range(1, 14))
    (folder / "in.granular").write_text(LOG_SCRIPT.format(cols=cols))
    body = {"index": np.arange(1, m + 1), "a": i, "b": j}
    for k in range(1, 14):
        body[k] = 0.0 if k in (6, 9, 13) else g.normal(0, 1, m)
    body = pd.DataFrame(body)
    tag = ""
    if relabel is not None:
        body = body.iloc[relabel.rows].reset_index(drop=True)
        body["index"] = np.arange(1, m + 1)
        body["a"], body["b"] = relabel.ids(body["a"].to_numpy()), relabel.ids(body["b"].to_numpy())
        tag = "_perm"
    dump = folder / f"granular{tag}.dump"
    with open(dump, "w") as fh:
        fh.write(f"ITEM: TIMESTEP\n1000\nITEM: NUMBER OF ENTRIES\n{m}\nITEM: BOX BOUNDS pp ff pp\n"
                 f"0 100\n0 100\n-0.5 0.5\nITEM: ENTRIES index c_pl[1] c_pl[2] {cols}\n")
        body.to_csv(fh, sep=" ", header=False, index=False, float_format="%.10g")
    return dump, folder / "in.granular"


def make_matrices(folder, n, seed=0, perm=None):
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
        if perm is not None:  # disk k of the permuted frame is disk perm[k]
            a = a[np.ix_(perm, perm)]
        name = f"frame{'_perm' if perm is not None else ''}_{suffix}WeightedAdjacencyMatrix.dlm"
        p = folder / name.replace("BinaryWeighted", "Binary")
        np.savetxt(p, a, delimiter=",", fmt="%.5g")
        paths.append(p)
    return paths


def pair_values(t, old=None):
    """Contacts of a dense-matrix read keyed by their (sorted) disk pair: {pair: (fn, sides)}."""
    i, j = t["i"].to_numpy(), t["j"].to_numpy()
    if old is not None:
        i, j = old[i], old[j]
    lo, hi = np.minimum(i, j), np.maximum(i, j)
    return dict(zip(zip(lo.tolist(), hi.tolist()), zip(t["fn"].round(12).tolist(), t["sides"].tolist())))


def matrices(folder, n):
    perm = permutation(n)
    runs = {}
    for tag, pm in (("as generated", None), ("ids permuted", perm)):
        paths = make_matrices(folder, n, perm=pm)
        size = sum(p.stat().st_size for p in paths) / 2**20
        t_pd, _ = best_of(lambda: [pd.read_csv(p, header=None) for p in paths])
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            t_gn, ours = best_of(lambda: gio.read_contacts(paths[0]))
        runs[tag] = ours
        print(f"{n} disks ({tag}): three PeGS {n} x {n} matrices, {size:.1f} MiB; pandas.read_csv "
              f"{t_pd:6.3f} s   gn.io.read_contacts {t_gn:6.3f} s   ratio {t_gn / t_pd:5.2f}  "
              f"(target <= 2; {len(ours)} contacts)")
    # ids are 1-based disk numbers: new disk k+1 is old disk perm[k]+1
    old = np.r_[0, perm + 1]
    print(f"PeGS dense, contacts equal after mapping ids: "
          f"{pair_values(runs['as generated']) == pair_values(runs['ids permuted'], old)}")


def compare(label, t_pd, t_gn, t_pd_p, t_gn_p, ours, ours_p, relabel, note=""):
    print(f"{label:10s} pandas.read_csv {t_pd:6.3f} s   gn.io.read_contacts {t_gn:6.3f} s   "
          f"ratio {t_gn / t_pd:5.2f}  (target <= 2{note})")
    print(f"{'':10s} ids permuted: pandas {t_pd_p:6.3f} s, granet {t_gn_p:6.3f} s, ratio {t_gn_p / t_pd_p:5.2f}; "
          f"equal after mapping ids: {same_table(ours, relabel.back(ours_p))}")


def main(m=1_000_000, n_disks=2000):
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        relabel = Relabel(m // 2, m)
        csv, dump = make_files(tmp, m)
        csv_p, dump_p = make_files(tmp, m, relabel=relabel)
        print(f"{m} contacts: CSV {csv.stat().st_size / 2**20:.1f} MiB, "
              f"dump local {dump.stat().st_size / 2**20:.1f} MiB")
        for label, files, read_pd in (
                ("CSV", (csv, csv_p), pd.read_csv),
                ("dump local", (dump, dump_p), lambda f: pd.read_csv(f, sep=r"\s+", skiprows=9, header=None))):
            t_pd, base = best_of(lambda: read_pd(files[0]))
            t_gn, ours = best_of(lambda: gio.read_contacts(files[0]))
            assert len(ours) == len(base) == m
            t_pd_p, _ = best_of(lambda: read_pd(files[1]))
            t_gn_p, ours_p = best_of(lambda: gio.read_contacts(files[1]))
            compare(label, t_pd, t_gn, t_pd_p, t_gn_p, ours, ours_p, relabel)
        gdump, script = make_log_mapped(tmp, m)
        gdump_p, _ = make_log_mapped(tmp, m, relabel=relabel)
        read_pd = lambda f: pd.read_csv(f, sep=r"\s+", skiprows=9, header=None)  # noqa: E731
        t_pd3, base3 = best_of(lambda: read_pd(gdump))
        t_gn3, ours3 = best_of(lambda: gio.read_contacts(gdump, log=script))
        assert len(ours3) == len(base3) == m and ours3.attrs["report"]["columns_from"] == "log"
        t_pd3p, _ = best_of(lambda: read_pd(gdump_p))
        t_gn3p, ours3p = best_of(lambda: gio.read_contacts(gdump_p, log=script))
        compare("log-mapped", t_pd3, t_gn3, t_pd3p, t_gn3p, ours3, ours3p, relabel,
                "; dump local of pair granular + input script")
        matrices(tmp, n_disks)
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"peak resident memory {peak:.0f} MiB")


if __name__ == "__main__":
    main(int(float(sys.argv[1])) if len(sys.argv) > 1 else 1_000_000,
         int(float(sys.argv[2])) if len(sys.argv) > 2 else 2000)
