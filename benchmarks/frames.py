"""Sequences of frames: bounded memory, and the speed-up of 2 Dask workers over 1.

    python benchmarks/frames.py [--grains 20000] [--frames 240] [--speedup-frames 100] [--skip-speedup | --force-speedup]

A multi-snapshot LAMMPS dump pair is generated and streamed to disk one snapshot at a time
(never held whole): a 2D deposition of ``--grains`` disks whose grains jitter a little and whose
contacts break and re-form from frame to frame (each contact off with probability 0.02, back
with 0.5), with random compressive forces; ids randomly permuted (one map for the run) and the
rows of every snapshot shuffled, as users' dumps come.

Memory (each number measured in a fresh process, as peak RSS above the RSS after the imports):

Each process first imports everything on a tiny frame (so the numbers are not the imports').

- *all frames at once*: the whole sequence read into memory (``list(gn.io.iter_frames(...))``),
  what an analysis that holds its input would need;
- *one frame*: one frame read and analysed (:func:`granet.ensembles._frame_tables.frame_tables`);
- *analyze_frames*: the whole sequence analysed and tracked (serial), streaming, and the same
  for its first tenth, to show how its memory grows with the length.

Measured 2026-12-25 12:17-12:22 UTC on the shared 2-core machine (1-minute load average 4-5.5),
240 frames of 20000 grains (38256 contacts per frame, 769 MB of dumps): all frames held at once
906 MB (3.8 MB per frame), one frame read and analysed 19 MB, analyze_frames (serial) 88 MB on
the 240 frames (138 s): the sequence is 10.3x the memory analyze_frames holds, and
analyze_frames holds 4.6 one-frame analyses. On its first 24 frames it peaked at 145 MB: so
short a run keeps the force history (24 x 38256 x 16 B = 14 MB <= FORCE_HISTORY_BYTES) and
computes the force autocorrelation, the 240-frame run does not, so the printed "grows by" line
compares unlike runs there (150 frames of the same size: 81 MB, 7.1x). The speed-up, timed
right after (12:22-12:25 UTC, load average 1.1, ``--frames 100 --skip-memory``), 100 frames of
20000 grains: 1 worker 94.5 s, 2 workers 47.5 s, speed-up 1.99, with identical frames.csv equal
to the generator's counts (when the memory part ended the load was 3.5, and it said so).

What grows with the length (found 2026-12-25 with tracemalloc snapshots diffed between frames
50 and 150 of the tracking, 2000 grains, and ``gc.get_objects()`` counts by type): nothing in
the per-frame analysis (its RssAnon stays flat within 2 MB over 200 frames, no Python object
count grows); in the tracking only its output: the contact-run and chain records of
:mod:`granet.frames._build` (int64 arrays growing by amortised doubling, 4.4 kB per frame here:
~77 new contact runs and the chains born per frame) and the per-frame row of ``frames.csv``
(1 kB per frame): 5.5 kB per frame, O(contact runs + frames), which is what the run returns.
When the force history is kept (``keep_forces``, while 16 bytes x contacts x frames <=
FORCE_HISTORY_BYTES = 16 MB) it adds 16 bytes per contact and frame, bounded by that constant.
The earlier "~0.04 MB per frame" compared a 30-frame run that kept the force history with a
300-frame run that did not, plus the end-of-run tables (lifetimes, survival, report) whose size
is that of the output; no cache keyed by frame, warnings records or figures are retained.

The sequence is "N times longer than memory would hold" with N = all frames / analyze_frames:
the target is N >= 10; the benchmark also prints the length from which N >= 10 for frames of
this size (analyze_frames has a fixed cost of some tens of MB: imports' caches, Parquet and
matplotlib buffers, which a short sequence of small frames does not outweigh). Memory is the
process's own (anonymous) memory: the dumps are memory-mapped by gn.io, and their pages,
counted in the RSS, are the kernel's page cache. gn.io indexes each dump once (a transient of
the order of the file's size, printed separately).

Speed-up: ``analyze_frames`` of the first ``--speedup-frames`` frames on a ``LocalCluster`` of 1 and of 2
worker processes (each warmed up before the clock starts), wall times and their ratio (target
>= 1.7 on 2 free cores; the 1-minute load average is printed, since other processes on the
machine distort it), and the check that both wrote the same frames.csv, equal to the counts of
the generator's own contact sets. When the 1-minute load average is >= MAX_LOAD (3) the
speed-up is not timed (other sessions' processes would decide it) and the benchmark says so;
``--force-speedup`` times it anyway.
"""

import argparse
import json
import logging
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


#: above this 1-minute load average the 2-worker speed-up is reported as not measurable
MAX_LOAD = 3.0


def _status_mb(field):
    with open("/proc/self/status") as fh:
        for line in fh:
            if line.startswith(field + ":"):
                return int(line.split()[1]) / 1024
    return float("nan")


def _rss_mb():
    return _status_mb("VmRSS")


class AnonPeak:
    """The peak anonymous RSS (RssAnon: the process's own memory, not the pages of mapped files),
    sampled every 2 ms in a thread; :meth:`reset` starts afresh."""

    def __init__(self):
        import threading

        self.peak, self._stop = 0.0, threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self):
        while not self._stop.wait(0.002):
            self.peak = max(self.peak, _status_mb("RssAnon"))

    def reset(self):
        self.peak = _status_mb("RssAnon")
        return self.peak

    def stop(self):
        self._stop.set()
        self._thread.join()
        return max(self.peak, _status_mb("RssAnon"))


def _peak_mb():
    """Peak RSS since the last :func:`_reset_peak` (VmHWM), else of the process."""
    with open("/proc/self/status") as fh:
        for line in fh:
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def _reset_peak():
    """Start the peak RSS afresh (Linux >= 4.0: writing 5 to clear_refs resets VmHWM)."""
    try:
        with open("/proc/self/clear_refs", "w") as fh:
            fh.write("5")
        return True
    except OSError:
        return False


def write_dumps(folder, n, n_frames, seed=0):
    """The grains and contacts dumps, one snapshot at a time; returns their paths and, per frame,
    the (contacts, kept, made, broken) counts of the generator's contact sets."""
    import granet as gn

    rng = np.random.default_rng(seed)
    pk, K = gn.generate.deposition(n, seed=seed, radii=(0.8, 1.2))
    ids = rng.permutation(n) + 101                          # ids unrelated to the rows
    pairs = np.asarray(K.pairs)
    x0, r = np.asarray(pk.centres), np.asarray(pk.radii)
    W, H = float(pk.box[0]), float(x0[:, 1].max() + r.max())
    on = np.ones(len(pairs), bool)
    counts, prev = [], np.zeros(len(pairs), bool)
    g_path, c_path = Path(folder) / "grains.dump", Path(folder) / "contacts.dump"
    head = "ITEM: TIMESTEP\n{t}\nITEM: NUMBER OF {k}\n{m}\nITEM: BOX BOUNDS pp ff pp\n0 {W!r}\n0 {H!r}\n-0.5 0.5\n"
    with open(g_path, "w") as g, open(c_path, "w") as c:
        for f in range(n_frames):
            if f:
                flip = rng.random(len(pairs))
                on = np.where(on, flip >= 0.02, flip < 0.5)
            counts.append((int(on.sum()), int((on & prev).sum()), int((on & ~prev).sum()),
                           int((prev & ~on).sum())))
            prev = on.copy()
            x = x0 + 1e-4 * rng.standard_normal(x0.shape)
            order = rng.permutation(n)
            g.write(head.format(t=1000 * f, k="ATOMS", m=n, W=W, H=H) + "ITEM: ATOMS id x y z radius\n")
            np.savetxt(g, np.column_stack([ids[order], x[order], np.zeros(n), r[order]]),
                       fmt=["%d", "%.17g", "%.17g", "%d", "%.17g"])
            p = pairs[on]
            d = x[p[:, 1]] - x[p[:, 0]]
            d[:, 0] -= W * np.round(d[:, 0] / W)
            u = d / np.linalg.norm(d, axis=1)[:, None]
            fv = -(rng.exponential(size=len(p)) + 0.05)[:, None] * u   # on i by j (c_pf): compressive
            c.write(head.format(t=1000 * f, k="ENTRIES", m=len(p), W=W, H=H)
                    + "ITEM: ENTRIES c_pl[1] c_pl[2] c_pf[1] c_pf[2] c_pf[3]\n")
            k = rng.permutation(len(p))
            np.savetxt(c, np.column_stack([ids[p[k]], fv[k], np.zeros(len(p))]),
                       fmt=["%d", "%d", "%.17g", "%.17g", "%d"])
    return g_path, c_path, counts


def _warm_imports(tmp):
    """Everything a run imports (analysis, Parquet, the report's matplotlib), on a tiny frame."""
    import granet as gn
    from granet.ensembles._frame_tables import frame_tables
    from granet.ensembles._store import write_table

    pk, K = gn.generate.deposition(40, seed=1)
    p = np.asarray(K.pairs)
    d = pk.displacement(p[:, 0], p[:, 1])
    tables = frame_tables((0, pk, K, d / np.linalg.norm(d, axis=1)[:, None]), gravity=False)
    for name, df in tables.items():
        write_table(df, tmp, name, "warm")
    f = tables["summary"].assign(contacts_kept=0, contacts_made=1, contacts_broken=0)
    gn.report.render_frames(f, gn.frames.track([(0, pk, K, None)], rearrangement_k=None).survival())


def child(kind, g, c, out):
    """One measurement in this (fresh) process: prints a JSON line."""
    import gc
    import warnings

    import granet as gn
    from granet.ensembles._frame_tables import frame_tables

    warnings.simplefilter("ignore")
    _warm_imports(Path(out).parent / f"warm-{kind}")
    gc.collect()
    anon = AnonPeak()
    base0 = anon.reset()
    gn.io.iter_frames(g, c)                      # the dumps' index (gn.io keeps it per file)
    index = anon.peak - base0
    gc.collect()
    reset = _reset_peak()
    base = _rss_mb()
    base_anon = anon.reset()
    t0 = time.perf_counter()
    if kind == "all":
        held = list(gn.io.iter_frames(g, c))
        n = len(held)
    elif kind == "one":
        frame_tables(next(gn.io.iter_frames(g, c, frames=[0])), gravity=False)
        n = 1
    else:   # "analyze" (every frame) or "tenth" (the first tenth of them)
        sel = "all" if kind == "analyze" else f"0:{max(len(gn.io.frames(g)) // 10, 1)}"
        run = gn.ensembles.analyze_frames(g, c, out=out, scheduler="serial", progress=False,
                                          gravity=False, frames=sel)
        n = len(run.frames)
    seconds = time.perf_counter() - t0
    print(json.dumps({"kind": kind, "base": base, "peak": _peak_mb(), "frames": n,
                      "seconds": seconds, "reset": reset, "anon": anon.stop() - base_anon,
                      "index": index}))


def _measure(kind, g, c, out):
    res = subprocess.run([sys.executable, __file__, "--child", kind, str(g), str(c), str(out)],
                         capture_output=True, text=True, env={**os.environ, "PYTHONPATH": str(ROOT)})
    if res.returncode:
        raise SystemExit(f"{kind}: {res.stderr[-2000:]}")
    return json.loads(res.stdout.strip().splitlines()[-1])


def memory(g, c, tmp):
    rows = {k: _measure(k, g, c, tmp / f"mem-{k}") for k in ("all", "one", "tenth", "analyze")}
    if not all(v["reset"] for v in rows.values()):
        print("  (the peak RSS could not be reset after the imports: RSS numbers include them)")
    print(f"\nmemory above the imports (dumps {(g.stat().st_size + c.stat().st_size) / 2**20:.0f} MB "
          f"on disk); own = peak anonymous memory, RSS = peak RSS (also counts the pages of the "
          f"mapped dump files, which the kernel reclaims)")
    for k, what in (("all", "all frames held at once"), ("one", "one frame read + analysed"),
                    ("tenth", f"analyze_frames, {rows['tenth']['frames']} frames"),
                    ("analyze", f"analyze_frames, {rows['analyze']['frames']} frames")):
        r = rows[k]
        print(f"  {what:32s} own {r['anon']:7.1f} MB   RSS {r['peak'] - r['base']:7.1f} MB   "
              f"({r['seconds']:.1f} s)")
    print(f"  the dumps' index by gn.io (before the above, once per file): own "
          f"{rows['analyze']['index']:.1f} MB")
    own = rows["analyze"]["anon"]
    ratio = rows["all"]["anon"] / own if own > 0 else float("inf")
    per = rows["all"]["anon"] / rows["all"]["frames"]
    grow = (own - rows["tenth"]["anon"]) / (rows["analyze"]["frames"] - rows["tenth"]["frames"])
    print(f"  the sequence is {ratio:.1f}x the memory analyze_frames holds (target >= 10); "
          f"analyze_frames / one frame = {own / max(rows['one']['anon'], 1e-9):.2f}")
    n10 = _ten_times(rows["tenth"]["anon"], rows["tenth"]["frames"], grow, per)
    print(f"  a frame held takes {per:.3f} MB; analyze_frames grows by {grow:.4f} MB per frame; "
          + (f"at that rate the ratio passes 10 from about {n10} frames of this size" if n10
             else "at that rate the ratio stays below 10 for frames of this size"))


def _ten_times(own0, n0, grow, per):
    """The sequence length n with n * per >= 10 * (own0 + grow * (n - n0)), or None."""
    if per <= 10 * grow:
        return None
    return int(np.ceil(10 * (own0 - grow * n0) / (per - 10 * grow)))


def _warm(g, c):
    import granet as gn
    from granet.ensembles._frame_tables import frame_tables

    frame_tables(next(gn.io.iter_frames(g, c, frames=[0])), gravity=False)
    return True


def speedup(g, c, counts, tmp, n_frames):
    import warnings

    import pandas as pd
    from dask.distributed import Client, LocalCluster

    import granet as gn

    warnings.simplefilter("ignore")
    walls, tables = {}, {}
    for workers in (1, 2):
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                               dashboard_address=":0", silence_logs=logging.CRITICAL)
        client = Client(cluster)
        try:
            client.run(_warm, str(g), str(c))
            load = os.getloadavg()[0]
            t0 = time.perf_counter()
            gn.ensembles.analyze_frames(g, c, out=tmp / f"w{workers}", scheduler=client,
                                        frames=f"0:{n_frames}", progress=False, gravity=False)
            walls[workers] = time.perf_counter() - t0
        finally:
            client.close()
            cluster.close()
        tables[workers] = pd.read_csv(tmp / f"w{workers}" / "frames.csv")
        print(f"  {workers} worker(s): {walls[workers]:6.1f} s for {len(tables[workers])} frames "
              f"(load average before: {load:.1f})")
    print(f"  speed-up 2 / 1 workers: {walls[1] / walls[2]:.2f} (target >= 1.7 on 2 free cores)")
    cols = ["contacts", "contacts_kept", "contacts_made", "contacts_broken"]
    same = tables[1].drop(columns="seconds").equals(tables[2].drop(columns="seconds"))
    exact = [tuple(r) for r in tables[1][cols].itertuples(index=False)] == counts[:n_frames]
    print(f"  1 and 2 workers wrote the same frames.csv: {same}; counts equal the generator's: {exact}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--grains", type=int, default=20000)
    ap.add_argument("--frames", type=int, default=240)
    ap.add_argument("--speedup-frames", type=int, default=100, dest="speedup_frames")
    ap.add_argument("--skip-speedup", action="store_true")
    ap.add_argument("--skip-memory", action="store_true", dest="skip_memory")
    ap.add_argument("--force-speedup", action="store_true", dest="force_speedup",
                    help=f"time the workers even when the load average is >= {MAX_LOAD}")
    ap.add_argument("--keep", action="store_true", help="keep the temporary folder")
    ap.add_argument("--child", nargs=4, default=None, help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.child:
        return child(*a.child)
    tmp = Path(tempfile.mkdtemp(prefix="granet-frames-bench-"))
    try:
        t0 = time.perf_counter()
        g, c, counts = write_dumps(tmp, a.grains, a.frames)
        print(f"{a.frames} frames of {a.grains} grains (ids permuted, rows shuffled), "
              f"{np.mean([k[0] for k in counts]):.0f} contacts per frame; written in "
              f"{time.perf_counter() - t0:.1f} s")
        if not a.skip_memory:
            memory(g, c, tmp)
        load = os.getloadavg()[0]
        if a.skip_speedup:
            pass
        elif load >= MAX_LOAD and not a.force_speedup:
            print(f"\nspeed-up on Dask: not measurable on the loaded machine (1-minute load "
                  f"average {load:.1f} >= {MAX_LOAD}: other processes hold the cores); "
                  f"--force-speedup runs it anyway")
        else:
            print("\nspeed-up on Dask")
            speedup(g, c, counts, tmp, min(a.speedup_frames, a.frames))
    finally:
        if a.keep:
            print(f"kept {tmp}")
        else:
            shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
