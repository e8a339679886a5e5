"""A .gz dump costs disk, not memory: a frame is read from a decompressed copy on disk (mapped),
so reading one frame of a long compressed dump holds about one frame (issue 27: memory bounded by
one frame whatever the file size)."""

import gzip
import tracemalloc

import numpy as np

import granet as gn


def _dump(path, frames, n, seed=0):
    g = np.random.default_rng(seed)
    with gzip.open(path, "wt") as fh:
        for t in range(frames):
            xy = g.uniform(0, 100, (n, 2))
            fh.write(f"ITEM: TIMESTEP\n{1000 * t}\nITEM: NUMBER OF ATOMS\n{n}\n"
                     "ITEM: BOX BOUNDS pp ff pp\n0 100\n0 100\n-0.5 0.5\nITEM: ATOMS id x y z radius\n")
            fh.write("".join(f"{k + 1} {x:.10f} {y:.10f} 0 0.5\n" for k, (x, y) in enumerate(xy)))
    return xy


def test_one_frame_of_a_long_gz_dump_holds_about_one_frame(tmp_path):
    warm = tmp_path / "warm.dump.gz"
    _dump(warm, frames=2, n=50, seed=1)
    next(gn.io.iter_frames(warm, frames=[1000]))   # every code path once (imports, caches)
    path = tmp_path / "grains.dump.gz"
    last = _dump(path, frames=80, n=2000)
    size = sum(len(line) for line in gzip.open(path, "rb"))   # decompressed bytes, ~6 MB
    tracemalloc.start()
    try:   # cold: the file is decompressed, indexed and one frame read, all inside the trace
        frame = next(gn.io.iter_frames(path, frames=[79000]))
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert frame.label == 79000
    at = np.argsort(frame.packing.ids)
    np.testing.assert_allclose(frame.packing.centres[at], last, atol=1e-9)
    # about 2 MB of fixed buffers (gzip, the 1 MB copy chunk); before: twice the content (12 MB)
    assert peak < size / 2, (peak, size)
