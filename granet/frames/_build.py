"""The per-frame state of :func:`granet.frames.track`: the previous frame only, and compact
records of every contact run and chain.

Each frame's grains get dense codes (:mod:`._keys`), its contacts sorted int64 keys; made, kept
and broken contacts, wall contacts and strong contacts are look-ups of the sorted keys in the
previous frame's (:func:`numpy.searchsorted`); a kept contact continues its run, a made one
starts a new run record ``(key, first frame, last frame)``.
"""

import numpy as np
import pandas as pd

from .._errors import InputError
from ..network import Contacts
from ..packing import Packing
from ._chains import match_chains
from ._keys import Codes, Grow, compare, pair_keys
from ._match import by_position, displacement

__all__ = []

#: position matching below this matched fraction of a frame's grains is warned about
MIN_MATCHED = 0.5


def _normal_forces(pk, K, forces, where):
    """(fn (M,), vector forces (M, D)) aligned to K.pairs, or (None, None) without forces."""
    m, d = K.n_pairs, pk.dim
    F = forces
    if F is None:
        F = K.attrs.get("force", K.attrs.get("fn"))
    if F is None:
        return None, None
    F = np.asarray(F, float)
    if F.shape not in ((m,), (m, d)):
        raise InputError(f"{where}: forces must have shape ({m}, {d}) or ({m},) (one per contact), "
                         f"got {F.shape}")
    if not np.all(np.isfinite(F)):
        k = int(np.flatnonzero(~np.isfinite(F.reshape(m, -1)).all(axis=1))[0])
        raise InputError(f"{where}: the force of contact {k} is not finite")
    p = np.asarray(K.pairs, np.int64).reshape(-1, 2)
    n = pk.displacement(p[:, 0], p[:, 1]) if m else np.zeros((0, d))
    n = n / np.where((dist := np.linalg.norm(n, axis=1)) > 0, dist, 1.0)[:, None]
    if "normal" in K.attrs:
        stored = np.asarray(K.attrs["normal"], float).reshape(-1, d)
        good = np.isfinite(stored).all(axis=1)
        n[good] = stored[good]
    if F.ndim == 1:
        return F, F[:, None] * n
    return np.einsum("ij,ij->i", F, n), F


def _unpack(item, k):
    try:
        label, pk, K, forces = item
    except (TypeError, ValueError):
        raise InputError(f"frame {k} of the sequence is not a (label, packing, contacts, forces) "
                         f"tuple (gn.io.Frame): got {type(item).__name__}") from None
    where = f"frame {label!r} (position {k})"
    if not isinstance(pk, Packing):
        raise InputError(f"{where}: the packing must be a granet.Packing, got {type(pk).__name__}")
    if not hasattr(K, "pairs") or getattr(K, "n_grains", None) != pk.n:
        raise InputError(f"{where}: the contacts must be granet.Contacts over the packing's {pk.n} "
                         f"grains, got {getattr(K, 'n_grains', type(K).__name__)}")
    return label, pk, K, forces, where


def _peters(pk, K, F, angle, min_grains):
    """Peters et al. chain number of every grain (-1 outside), from vector forces F."""
    from ..analysis import peters_chains

    if pk.n == 0 or K.n_pairs == 0:
        return np.full(pk.n, -1, np.int64)
    Kf = Contacts(K.n_grains, K.pairs, attrs={"force": F}, packing=pk)
    return peters_chains(Kf, pk, angle=angle, min_grains=min_grains)["chain"].to_numpy()


class Builder:
    """The per-frame state of :func:`track` (the previous frame only) and the run records."""

    def __init__(self, match, strong, chains, max_shift, overlap, angle, min_grains, keep_forces):
        self.match, self.strong, self.chains = match, strong, chains
        self.max_shift, self.overlap = max_shift, overlap
        self.angle, self.min_grains, self.keep_forces = angle, min_grains, keep_forces
        self.codes = Codes()
        self.labels, self.rows, self.matching = [], [], []
        self.seen = set()
        # previous frame
        self.keys = np.zeros(0, np.int64)
        self.run = np.zeros(0, np.int64)
        self.walls = np.zeros(0, np.int64)
        self.strong_keys = None
        self.grain_codes = np.zeros(0, np.int64)
        self.x, self.radii = None, np.zeros(0)
        self.track_ids = None
        self.next_id = 0
        self.chain_grain = self.chain_local = self.chain_pid = np.zeros(0, np.int64)
        # records: contact runs, chains, force history
        self.run_key, self.run_first, self.run_last = Grow(np.int64), Grow(np.int64), Grow(np.int64)
        self.ch_first, self.ch_last = Grow(np.int64), Grow(np.int64)
        self.ch_sum, self.ch_max = Grow(np.int64), Grow(np.int64)
        self.hist_run, self.hist_t, self.hist_df = [], [], []
        self.df2, self.df_n = 0.0, 0
        self.any_forces = False
        self.no_strong, self.poor_match = [], []   # labels of degenerate frames, warned at the end

    # -- grains ------------------------------------------------------------------------------
    def _grain_ids(self, pk, t, where):
        """Ids naming the frame's grains across frames, and the matching report."""
        x = pk.centres
        if self.match == "ids":
            ids = pk.ids
            code = self.codes.codes(ids)
            if t == 0:
                return code, self._report(pk.n, None, None, 0, 0)
            row = np.full(len(self.codes), -1, np.int64)   # previous row of every code (dense)
            row[self.grain_codes] = np.arange(self.grain_codes.size)
            ip = row[code]
            ic = np.flatnonzero(ip >= 0)
            ip = ip[ic]
            d = np.linalg.norm(displacement(self.x[ip], x[ic], pk.box), axis=1)
            return code, self._report(pk.n, ic.size, d, pk.n - ic.size, self.grain_codes.size - ic.size)
        # position
        if self.x is not None and x.shape[1] != self.x.shape[1]:
            raise InputError(f"{where}: {x.shape[1]}D grains after {self.x.shape[1]}D ones")
        tid = np.zeros(pk.n, np.int64)
        if t == 0:
            ids = pk.ids
            if ids.dtype.kind in "iu":
                tid = ids.astype(np.int64)
            else:                                      # text ids: their rank in sorted order
                tid = np.empty(pk.n, np.int64)
                tid[np.argsort(ids, kind="stable")] = np.arange(pk.n)
            self.next_id = int(tid.max()) + 1 if tid.size else 0
            return self.codes.codes(tid), self._report(pk.n, None, None, 0, 0), tid
        shift = self.max_shift
        if shift is None:
            shift = float(np.median(self.radii)) if self.radii.size else 1.0
        p, a = by_position(self.x, x, shift)
        tid = np.full(pk.n, -1, np.int64)
        tid[a] = self.track_ids[p]
        new = np.flatnonzero(tid < 0)           # new grains numbered by position, not row
        new = new[np.lexsort(x[new].T[::-1])]
        tid[new] = self.next_id + np.arange(new.size)
        self.next_id += new.size
        d = np.linalg.norm(x[a] - self.x[p], axis=1)
        return self.codes.codes(tid), self._report(pk.n, a.size, d, new.size, len(self.x) - a.size), tid

    @staticmethod
    def _report(n, matched, d, new, lost):
        if matched is None:
            return dict(grains=n, matched=pd.NA, matched_fraction=np.nan, mean_displacement=np.nan,
                        max_displacement=np.nan, new_grains=n, lost_grains=0)
        return dict(grains=n, matched=matched, matched_fraction=matched / n if n else np.nan,
                    mean_displacement=float(d.mean()) if d.size else np.nan,
                    max_displacement=float(d.max()) if d.size else np.nan,
                    new_grains=new, lost_grains=lost)

    # -- one frame ---------------------------------------------------------------------------
    def add(self, item):
        t = len(self.labels)
        label, pk, K, forces, where = _unpack(item, t)
        try:
            repeated = label in self.seen
            self.seen.add(label)
        except TypeError:
            raise InputError(f"{where}: the frame label must be hashable") from None
        if repeated:
            raise InputError(f"{where}: the label {label!r} is repeated (frame labels name frames)")
        got = self._grain_ids(pk, t, where)
        code, report = got[0], got[1]
        row = {"frame": label, "grains": pk.n}
        p = np.asarray(K.pairs, np.int64).reshape(-1, 2)
        key = pair_keys(code[p[:, 0]], code[p[:, 1]])
        order = np.argsort(key)
        key = key[order]
        if key.size > 1 and np.any(key[1:] == key[:-1]):
            raise InputError(f"{where}: a pair of grains is listed twice in the contacts")
        pos, hit = compare(self.keys, key)
        kept = int(hit.sum())
        row.update(contacts=key.size, contacts_kept=kept, contacts_made=key.size - kept,
                   contacts_broken=self.keys.size - kept,
                   broken_fraction=(self.keys.size - kept) / self.keys.size if self.keys.size else np.nan)
        # contact runs
        run = np.empty(key.size, np.int64)
        run[hit] = self.run[pos[hit]]
        fresh = ~hit
        run[fresh] = self.run_key.n + np.arange(int(fresh.sum()))
        self.run_key.extend(key[fresh])
        self.run_first.extend(np.full(int(fresh.sum()), t))
        self.run_last.extend(np.full(int(fresh.sum()), t))
        self.run_last[run] = t
        # wall contacts: one per grain with a non-zero wall force (lumped, by grain id)
        wf = getattr(K, "wall_forces", None)
        walls = (np.sort(code[np.any(np.asarray(wf) != 0, axis=1)]) if wf is not None
                 else np.zeros(0, np.int64))
        wkept = int(compare(self.walls, walls)[1].sum())
        row.update(wall_contacts=walls.size, wall_kept=wkept, wall_made=walls.size - wkept,
                   wall_broken=self.walls.size - wkept)
        # forces: strong network, chains, history
        fn, F = _normal_forces(pk, K, forces, where)
        row.update(strong=pd.NA, strong_persistence=np.nan, chains=pd.NA, chain_births=pd.NA,
                   chain_deaths=pd.NA)
        if fn is not None:
            self.any_forces = True
            fn = fn[order]                     # in key order; F stays in K's order
            mean = float(fn.mean()) if fn.size else 0.0
            if self.strong:
                sk = key[fn > mean]
                row["strong"] = sk.size
                if key.size and not sk.size:
                    self.no_strong.append(label)
                prev = self.strong_keys
                if prev is not None and prev.size:
                    row["strong_persistence"] = float(compare(sk, prev)[1].mean())
                self.strong_keys = sk
            if self.keep_forces:
                df = fn - mean
                self.hist_run.append(run)
                self.hist_t.append(np.full(run.size, t, np.int64))
                self.hist_df.append(df)
                self.df2 += float(np.dot(df, df))
                self.df_n += df.size
            if self.chains:
                row.update(self._chains(pk, K, F, code, t))
        else:
            self.strong_keys = None
            self.chain_grain = self.chain_local = self.chain_pid = np.zeros(0, np.int64)
        self.rows.append(row)
        self.matching.append({"frame": label, **report})
        if self.match == "position" and report["matched_fraction"] < MIN_MATCHED:
            self.poor_match.append(label)
        self.labels.append(label)
        self.keys, self.run, self.walls, self.grain_codes = key, run, walls, code
        self.x, self.radii = pk.centres, pk.radii
        if self.match == "position":
            self.track_ids = got[2]

    def _chains(self, pk, K, F, code, t):
        lab = _peters(pk, K, F, self.angle, self.min_grains)
        inside = lab >= 0
        g, c = code[inside], lab[inside]
        srt = np.argsort(g, kind="stable")
        g, c = g[srt], c[srt]
        n_cur = int(c.max()) + 1 if c.size else 0
        n_prev = self.chain_pid.size
        old, new = match_chains(self.chain_grain, self.chain_local, g, c, n_prev, n_cur, self.overlap)
        pid = np.full(n_cur, -1, np.int64)
        pid[new] = self.chain_pid[old]
        born = pid < 0
        first = np.full(n_cur, np.iinfo(np.int64).max)   # new chains numbered by their first grain
        np.minimum.at(first, c, g)
        nb = np.flatnonzero(born)
        pid[nb[np.argsort(first[nb], kind="stable")]] = self.ch_first.n + np.arange(nb.size)
        self.ch_first.extend(np.full(int(born.sum()), t))
        self.ch_last.extend(np.full(int(born.sum()), t))
        self.ch_sum.extend(np.zeros(int(born.sum())))
        self.ch_max.extend(np.zeros(int(born.sum())))
        size = np.bincount(c, minlength=n_cur)
        self.ch_last[pid] = t
        self.ch_sum[pid] = self.ch_sum.view()[pid] + size
        self.ch_max[pid] = np.maximum(self.ch_max.view()[pid], size)
        self.chain_grain, self.chain_local, self.chain_pid = g, c, pid
        return {"chains": n_cur, "chain_births": int(born.sum()), "chain_deaths": n_prev - old.size}
