"""The tracking plot: its curves are the table's columns, rearrangements shaded."""

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402

import granet as gn  # noqa: E402
from frame_sequences import sequence  # noqa: E402


def test_plot_draws_the_counts_and_the_rearrangements():
    frames, _, _ = sequence(n_frames=12, seed=1, drop=0.05, back=0.5)
    lab, pk, K, _ = frames[7]
    frames[7] = (lab, pk, gn.Contacts(pk.n, np.asarray(K.pairs)[::2], packing=pk), None)
    tr = gn.frames.track(frames)
    ax = tr.plot()
    f = tr.frames
    lines = {ln.get_label(): ln for ln in ax.get_lines()}
    assert set(lines) == {"kept", "made", "broken"}
    assert lines["broken"].get_xdata().tolist() == f.frame.astype(float).tolist()
    assert lines["broken"].get_ydata().tolist() == f.contacts_broken.tolist()
    assert len(ax.patches) == int(f.rearrangement.sum()) >= 1
    assert gn.plot.tracking(tr, ax=ax) is ax
