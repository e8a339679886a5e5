r"""Tracking a sequence of frames: grains, contacts, the strong network and force chains in time.

One pass over the frames, streaming: only the previous frame's keys (and, for position
matching, its centres) are held, with one compact record per uninterrupted run of a contact
(its key, first and last frame) and per chain. See :func:`track` for the definitions.
"""

import warnings

import numpy as np
import pandas as pd

from .._errors import GranetWarning, InputError
from ..network import Contacts
from ..packing import Packing
from ._chains import OVERLAP, match_chains
from ._keys import Codes, Grow, compare, pair_keys, split_keys
from ._match import by_position, displacement

__all__ = ["Tracking", "track"]

#: fewest compared frames (frames after the first with contacts before) for the rearrangement rule
MIN_REARRANGEMENT_FRAMES = 5
#: MAD → standard deviation of a normal distribution
_MAD_SCALE = 1.4826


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


class _Builder:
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
        self.hist_run, self.hist_df = [], []
        self.df2, self.df_n = 0.0, 0
        self.any_forces = False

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
            tid = ids.astype(np.int64) if ids.dtype.kind in "iu" else np.arange(pk.n, dtype=np.int64)
            self.next_id = int(tid.max()) + 1 if tid.size else 0
            return self.codes.codes(tid), self._report(pk.n, None, None, 0, 0), tid
        shift = self.max_shift
        if shift is None:
            shift = float(np.median(self.radii)) if self.radii.size else 1.0
        p, a = by_position(self.x, x, shift)
        tid = np.full(pk.n, -1, np.int64)
        tid[a] = self.track_ids[p]
        new = tid < 0
        tid[new] = self.next_id + np.arange(int(new.sum()))
        self.next_id += int(new.sum())
        d = np.linalg.norm(x[a] - self.x[p], axis=1)
        return (self.codes.codes(tid), self._report(pk.n, a.size, d, int(new.sum()), len(self.x) - a.size),
                tid)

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
            fn, F = fn[order], F[order]
            mean = float(fn.mean()) if fn.size else 0.0
            if self.strong:
                sk = key[fn > mean]
                row["strong"] = sk.size
                prev = self.strong_keys
                if prev is not None and prev.size:
                    row["strong_persistence"] = float(compare(sk, prev)[1].mean())
                self.strong_keys = sk
            if self.keep_forces:
                df = fn - mean
                self.hist_run.append(run)
                self.hist_df.append(df)
                self.df2 += float(np.dot(df, df))
                self.df_n += df.size
            if self.chains:
                inv = np.empty_like(order)
                inv[order] = np.arange(order.size)
                row.update(self._chains(pk, K, F[inv], code, t))
        else:
            self.strong_keys = None
            self.chain_grain = self.chain_local = self.chain_pid = np.zeros(0, np.int64)
        self.rows.append(row)
        self.matching.append({"frame": label, **report})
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


def _rearrangements(broken_fraction, k):
    """Frames whose broken fraction exceeds median + k · 1.4826 · MAD (granet's rule)."""
    b = np.asarray(broken_fraction, float)
    ok = np.isfinite(b)
    out = np.zeros(b.size, bool)
    if k is None:
        return out, np.nan
    if ok.sum() < MIN_REARRANGEMENT_FRAMES:
        warnings.warn(f"only {int(ok.sum())} frames compared with a previous frame that had contacts: "
                      f"the rearrangement rule needs at least {MIN_REARRANGEMENT_FRAMES}; no frame is "
                      "marked as a rearrangement", GranetWarning, stacklevel=3)
        return out, np.nan
    med = float(np.median(b[ok]))
    mad = float(np.median(np.abs(b[ok] - med)))
    if mad == 0:
        warnings.warn("the broken fraction has zero median absolute deviation (most frames break the "
                      "same fraction of contacts): every frame above the median is marked as a "
                      "rearrangement", GranetWarning, stacklevel=3)
    thr = med + k * _MAD_SCALE * mad
    out[ok] = b[ok] > thr
    return out, thr


class Tracking:
    """Grains, contacts, the strong network and force chains followed through a sequence.

    Made by :func:`track` (see there for every definition); a compute object in the manner of
    freud: the results are properties, :meth:`survival` and :meth:`force_autocorrelation`
    compute from the stored run records, :meth:`plot` draws the counts.

    Attributes
    ----------
    frames : DataFrame
        One row per frame (columns in :func:`track`).
    lifetimes : DataFrame
        One row per uninterrupted run of a grain-grain contact.
    chains : DataFrame
        One row per tracked force chain.
    matching : DataFrame
        How the grains of each frame were matched to the previous frame's.
    rearrangement_threshold : float
        The broken fraction above which a frame is a rearrangement (NaN when the rule could not
        be applied).

    Examples
    --------
    >>> import granet as gn
    >>> pk = gn.Packing([[0.0, 0.0], [2.0, 0.0], [4.0, 0.0]], 1.0, ids=[10, 11, 12])
    >>> seq = [(0, pk, gn.Contacts(3, [[0, 1]], packing=pk), None),
    ...        (1, pk, gn.Contacts(3, [[0, 1], [1, 2]], packing=pk), None)]
    >>> tr = gn.frames.track(seq, rearrangement_k=None)
    >>> tr.frames[["frame", "contacts", "contacts_kept", "contacts_made"]].to_numpy().tolist()
    [[0, 1, 0, 1], [1, 2, 1, 1]]
    """

    def __init__(self, builder, rearrangement_k):
        b = builder
        self._n_frames = len(b.labels)
        self._labels = pd.Series(b.labels).to_numpy()
        self._codes = b.codes
        frames = pd.DataFrame(b.rows)
        for col in ("strong", "chains", "chain_births", "chain_deaths"):
            frames[col] = frames[col].astype("Int64")
        frames["rearrangement"], self.rearrangement_threshold = _rearrangements(
            frames["broken_fraction"], rearrangement_k)
        self._frames = frames
        m = pd.DataFrame(b.matching)
        m["matched"] = m["matched"].astype("Int64")
        self._matching = m
        self._run_key = b.run_key.view().copy()
        self._run_first = b.run_first.view().copy()
        self._run_last = b.run_last.view().copy()
        self._ch = (b.ch_first.view().copy(), b.ch_last.view().copy(), b.ch_sum.view().copy(),
                    b.ch_max.view().copy())
        self._hist = (b.hist_run, b.hist_df, b.df2, b.df_n)
        self._any_forces = b.any_forces
        self._chains_on = b.chains

    # -- tables ------------------------------------------------------------------------------
    @property
    def frames(self):
        """DataFrame, one row per frame (see :func:`track` for the columns)."""
        return self._frames.copy()

    @property
    def matching(self):
        """DataFrame, one row per frame: ``frame``, ``grains``, ``matched`` (grains matched to one
        of the previous frame's; NA for the first frame), ``matched_fraction`` (matched /
        grains), ``mean_displacement``, ``max_displacement`` (of the matched grains' centres,
        minimum image along periodic axes for ``match="ids"``), ``new_grains``, ``lost_grains``
        (previous frame's grains left unmatched)."""
        return self._matching.copy()

    @property
    def lifetimes(self):
        """DataFrame, one row per uninterrupted run of a grain-grain contact.

        ``i``, ``j`` (external grain ids, ``i < j``; track ids for ``match="position"``),
        ``first_frame``, ``last_frame`` (frame labels), ``frames`` (number of frames of the
        run), ``censored`` (the run touches the first or the last frame), ``left_censored``
        (present in the first frame: its start is not seen), ``right_censored`` (present in
        the last frame: its end is not seen). Ordered by first frame, then by the grains' order of appearance (the
        first frame's grains by id, then each frame's new grains by id).
        """
        a, b = split_keys(self._run_key)
        ia, ib = self._codes.ids(a), self._codes.ids(b)
        swap = ~(ia <= ib) if ia.size else np.zeros(0, bool)
        i, j = np.where(swap, ib, ia), np.where(swap, ia, ib)
        left = self._run_first == 0
        right = self._run_last == self._n_frames - 1
        return pd.DataFrame({"i": i, "j": j, "first_frame": self._labels[self._run_first],
                             "last_frame": self._labels[self._run_last],
                             "frames": self._run_last - self._run_first + 1, "censored": left | right,
                             "left_censored": left, "right_censored": right})

    @property
    def chains(self):
        """DataFrame, one row per tracked force chain (empty without forces or ``chains=False``).

        ``chain`` (number, in order of birth; chains born together by their first grain in
        the order of :attr:`lifetimes`), ``first_frame``, ``last_frame`` (labels),
        ``frames`` (number of frames it lives; chains are matched between consecutive frames,
        so its frames are consecutive), ``size`` (mean number of grains over its frames),
        ``max_size``, ``censored`` (alive in the first or the last frame).
        """
        first, last, tot, big = self._ch
        nfr = last - first + 1
        return pd.DataFrame({"chain": np.arange(first.size), "first_frame": self._labels[first],
                             "last_frame": self._labels[last], "frames": nfr,
                             "size": tot / np.maximum(nfr, 1), "max_size": big,
                             "censored": (first == 0) | (last == self._n_frames - 1)})

    # -- statistics --------------------------------------------------------------------------
    def survival(self, left="drop"):
        r"""Kaplan–Meier survival function of contact lifetimes, right-censored at the end.

        Provenance: Kaplan & Meier, J. Am. Stat. Assoc. 53, 457 (1958). A run's lifetime is
        its number of frames :math:`\ell`; it is an *event* (the contact broke) unless the run
        is present in the last frame (right-censored: it lasted at least :math:`\ell`). With
        :math:`n_k` the runs of lifetime :math:`\ge \ell_k` (at risk) and :math:`d_k` the
        events of lifetime :math:`\ell_k`, :math:`S(\ell) = \prod_{\ell_k \le \ell}
        (1 - d_k / n_k)`, the probability that a contact lasts more than :math:`\ell`
        frames. A run censored at :math:`\ell_k` is at risk at :math:`\ell_k` (the standard
        convention: censoring after the events of the same time).

        Parameters
        ----------
        left : {"drop", "keep"}
            Runs present in the first frame (left-censored: their birth is not seen).
            ``"drop"`` (default) leaves them out, since their observed length understates
            their lifetime by an unknown amount and would bias S down (granet's choice; for
            a stationary process the runs born during the sequence are an unbiased sample).
            ``"keep"`` counts them with their observed length, as if born in the first frame.

        Returns
        -------
        DataFrame, one row per distinct lifetime
            ``lifetime`` (frames), ``at_risk``, ``events``, ``censored``, ``survival``
            (S after the events of that lifetime).

        Examples
        --------
        >>> import granet as gn
        >>> pk = gn.Packing([[0.0, 0.0], [2.0, 0.0], [4.0, 0.0]], 1.0)
        >>> K = [gn.Contacts(3, p, packing=pk) for p in ([], [[0, 1]], [[0, 1], [1, 2]], [[1, 2]])]
        >>> tr = gn.frames.track([(t, pk, k, None) for t, k in enumerate(K)], rearrangement_k=None)
        >>> tr.survival()[["lifetime", "at_risk", "events", "survival"]].to_numpy().tolist()
        [[2.0, 2.0, 1.0, 0.5]]
        """
        if left not in ("drop", "keep"):
            raise InputError(f"left must be 'drop' or 'keep', got {left!r}")
        life = self._run_last - self._run_first + 1
        event = self._run_last < self._n_frames - 1
        if left == "drop":
            use = self._run_first > 0
            life, event = life[use], event[use]
        cols = ["lifetime", "at_risk", "events", "censored", "survival"]
        if life.size == 0:
            warnings.warn("no contact run to estimate the survival function from"
                          + (" (every run starts in the first frame; left='keep' counts them)"
                             if left == "drop" and self._run_key.size else ""),
                          GranetWarning, stacklevel=2)
            return pd.DataFrame({c: np.zeros(0) for c in cols})
        times, inv = np.unique(life, return_inverse=True)
        events = np.bincount(inv, weights=event, minlength=times.size)
        total = np.bincount(inv, minlength=times.size)
        at_risk = life.size - np.concatenate([[0], np.cumsum(total)[:-1]])
        surv = np.cumprod(1.0 - events / at_risk)
        return pd.DataFrame({"lifetime": times, "at_risk": at_risk, "events": events.astype(np.int64),
                             "censored": total - events.astype(np.int64), "survival": surv})

    def force_autocorrelation(self, max_lag=None):
        r"""Autocorrelation of the normal forces of kept contacts, by lag in frames.

        granet's definition (the normalised time autocorrelation of the contact force
        fluctuations, as used for DEM force networks, e.g. Radjai & Roux, PRL 89, 064302
        (2002) for velocity fluctuations). With :math:`f_c(t)` the normal force of contact
        c in frame t (t the 0-based frame position) and :math:`\delta f_c(t) = f_c(t) -
        \bar f(t)` its deviation from the mean over the grain-grain contacts of frame t,

        .. math::

            C(\tau) = \frac{\langle \delta f_c(t)\,\delta f_c(t+\tau)\rangle_{(c,t)\in P_\tau}}
                           {\langle \delta f_c(t)^2\rangle_{\text{all } (c,t)}},

        where :math:`P_\tau` holds the (contact, frame) pairs with c present in *every* frame
        from t to t + τ (the same uninterrupted run: kept throughout, not broken and made
        again), and the denominator averages over every contact of every frame. So C(0) = 1.

        Parameters
        ----------
        max_lag : int, optional
            Largest lag in frames; default the length of the longest run minus one.

        Returns
        -------
        DataFrame, one row per lag
            ``lag`` (frames), ``pairs`` (size of :math:`P_\tau`), ``correlation`` (NaN where
            ``pairs`` is 0).

        Examples
        --------
        >>> import granet as gn
        >>> pk = gn.Packing([[0.0, 0.0], [2.0, 0.0], [4.0, 0.0]], 1.0)
        >>> K = gn.Contacts(3, [[0, 1], [1, 2]], packing=pk)
        >>> seq = [(t, pk, K, f) for t, f in enumerate([[1.0, 3.0], [3.0, 1.0], [1.0, 3.0]])]
        >>> tr = gn.frames.track(seq, chains=False, rearrangement_k=None)
        >>> tr.force_autocorrelation()[["lag", "pairs", "correlation"]].to_numpy().tolist()
        [[0.0, 6.0, 1.0], [1.0, 4.0, -1.0], [2.0, 2.0, 1.0]]
        """
        runs, dfs, df2, n = self._hist
        if not self._any_forces or not runs:
            raise InputError("no forces to correlate: the frames carry none, or track(..., "
                             "keep_forces=False) kept no history")
        run = np.concatenate(runs)
        df = np.concatenate(dfs)
        order = np.argsort(run, kind="stable")     # a run's frames are consecutive, in time order
        run, df = run[order], df[order]
        longest = int((self._run_last - self._run_first).max()) if self._run_key.size else 0
        if max_lag is None:
            max_lag = longest
        if isinstance(max_lag, bool) or not isinstance(max_lag, (int, np.integer)) or max_lag < 0:
            raise InputError(f"max_lag must be an integer >= 0, got {max_lag!r}")
        var = df2 / n if n else 0.0
        if not var > 0:
            warnings.warn("the contact forces do not fluctuate (<δf²> = 0): the autocorrelation "
                          "is undefined (NaN)", GranetWarning, stacklevel=2)
        lags = np.arange(int(max_lag) + 1)
        pairs = np.zeros(lags.size, np.int64)
        corr = np.full(lags.size, np.nan)
        for tau in lags:                          # one vectorised pass per lag
            if tau >= run.size:
                break
            same = run[tau:] == run[:run.size - tau]
            pairs[tau] = int(same.sum())
            if pairs[tau] and var > 0:
                corr[tau] = float(np.dot(df[tau:][same], df[:run.size - tau][same])) / pairs[tau] / var
        return pd.DataFrame({"lag": lags, "pairs": pairs, "correlation": corr})

    def plot(self, ax=None):
        """Contacts made, broken and kept per frame, rearrangement frames shaded.

        Draws with :func:`granet.plot.tracking` and returns its Axes.

        Examples
        --------
        >>> import matplotlib; matplotlib.use("Agg")
        >>> import granet as gn
        >>> pk = gn.Packing([[0.0, 0.0], [2.0, 0.0]], 1.0)
        >>> seq = [(t, pk, gn.Contacts(2, [[0, 1]], packing=pk), None) for t in range(2)]
        >>> gn.frames.track(seq, rearrangement_k=None).plot().get_ylabel()
        'contacts'
        """
        import granet   # the plot stage comes later: reached through the root's lazy attribute

        return granet.plot.tracking(self, ax=ax)

    def __repr__(self):
        return (f"Tracking({self._n_frames} frames, {self._run_key.size} contact runs, "
                f"{self._ch[0].size} chains)")


def track(frames, *, match="ids", strong=True, chains=True, max_shift=None,
          chain_overlap=OVERLAP, chain_angle=45.0, chain_min_grains=3, rearrangement_k=3.0,
          keep_forces=True):
    r"""Follow grains, contacts, the strong network and force chains through a sequence of frames.

    The sequence is read once, streaming: only the previous frame is held, with one record
    per uninterrupted run of a contact and per chain (and, with ``keep_forces``, one normal
    force per contact and frame for :meth:`Tracking.force_autocorrelation`).

    Definitions (granet's own unless cited):

    - *Grains* of consecutive frames are the same grain when they have the same id
      (``match="ids"``: ``packing.ids``, rows in any order in each frame), or when matched by
      position (``match="position"``: the one-to-one assignment of grains closer than
      ``max_shift`` that matches the most grains with the least total squared displacement,
      see :mod:`granet.frames._match`; for re-detected image particles). With
      ``match="position"`` grains carry *track ids*: the first frame's ids (its row numbers
      when the ids are not integers), then new ones from the largest plus one for grains no
      earlier grain matches.
    - A *contact* is an unordered pair of grain ids; K_t is frame t's set. Against the
      previous frame: kept = K_t ∩ K_{t-1}, made = K_t \ K_{t-1}, broken = K_{t-1} \ K_t.
      The first frame is compared with an empty frame (kept 0, broken 0, made = its contacts).
      A contact that breaks and forms again starts a new run.
    - *Wall contacts* are counted separately (``wall_*`` columns), never in ``contacts`` or
      the lifetimes: a grain has a wall contact when its total wall force
      (``contacts.wall_forces``) is non-zero, one per grain as in
      :func:`granet.analysis.contact_forces` (``walls="auto"``), keyed by the grain's id.
      The walls' names do not reach a Frame, so a grain sliding from one wall onto another
      keeps its wall contact. Without ``wall_forces`` a frame has none.
    - *Strong* contacts: :math:`f_n > \langle f_n\rangle`, the mean over the frame's
      grain-grain contacts (Radjai et al., PRL 80, 61 (1998)); f_n is the force along the
      stored normal (``contacts.attrs["normal"]``, else the branch vector), > 0 compressive.
      ``strong_persistence`` is the fraction of the previous frame's strong contacts that
      are strong in this frame (NaN for the first frame or when the previous had none).
    - *Force chains* per frame: Peters, Muthuswamy, Wibowo & Tordesillas, PRE 72, 041307
      (2005) on the measured vector forces (:func:`granet.analysis.peters_chains`, with
      ``chain_angle`` and ``chain_min_grains``), matched frame to frame by the Jaccard index
      of their grain sets ≥ ``chain_overlap`` (default 0.5; :mod:`granet.frames._chains`).
      A chain of the first frame is born there.
    - *Rearrangement*: frames whose broken fraction (broken / previous frame's contacts)
      exceeds median + k · 1.4826 · MAD over the frames compared (a robust outlier rule:
      k = ``rearrangement_k`` robust standard deviations; Hampel's identifier). With fewer than
      5 compared frames no frame is marked, with a :class:`granet.GranetWarning`.

    Parameters
    ----------
    frames : iterable of (label, packing, contacts, forces)
        E.g. :func:`granet.io.iter_frames`'s ``Frame`` tuples. ``label``: hashable, distinct;
        ``packing``: :class:`granet.Packing`; ``contacts``: :class:`granet.Contacts` over it;
        ``forces``: (M, D) force by ``pairs[:, 0]`` on ``pairs[:, 1]`` per contact (the third
        value of :func:`granet.io.from_tables`), (M,) normal forces, or None (then
        ``contacts.attrs["force"]`` or ``["fn"]`` when present; else no force measures).
    match : {"ids", "position"}
    strong, chains : bool
        Compute the strong-network persistence and the force chains (both need forces; chains
        need vector forces or normal forces with normals).
    max_shift : float, optional
        Largest displacement between frames for ``match="position"``; default the median
        radius of the previous frame's grains.
    chain_overlap : float in (0, 1]
    chain_angle, chain_min_grains
        Passed to :func:`granet.analysis.peters_chains` as ``angle`` and ``min_grains``.
    rearrangement_k : float or None
        Default 3. None: no frame is marked (and no warning for a short sequence).
    keep_forces : bool
        Keep each contact's normal force per frame (16 bytes per contact and frame) for
        :meth:`Tracking.force_autocorrelation`.

    Returns
    -------
    Tracking
        ``.frames``: one row per frame: ``frame`` (label), ``grains``, ``contacts``,
        ``contacts_kept``, ``contacts_made``, ``contacts_broken``, ``broken_fraction`` (NaN for
        the first frame), ``wall_contacts``, ``wall_kept``, ``wall_made``, ``wall_broken``,
        ``strong`` (number of strong contacts; NA without forces), ``strong_persistence``,
        ``chains``, ``chain_births``, ``chain_deaths`` (NA without forces),
        ``rearrangement`` (bool). ``.lifetimes``, ``.chains``, ``.matching``: see
        :class:`Tracking`.

    Examples
    --------
    >>> import granet as gn
    >>> pk = gn.Packing([[0.0, 0.0], [2.0, 0.0], [1.0, 1.7]], 1.0, ids=[7, 8, 9])
    >>> back = gn.Packing(pk.centres[::-1], 1.0, ids=[9, 8, 7])   # same grains, rows reversed
    >>> seq = [("a", pk, gn.Contacts(3, [[0, 1], [1, 2]], packing=pk), None),
    ...        ("b", back, gn.Contacts(3, [[0, 2], [1, 2]], packing=back), None)]
    >>> import warnings
    >>> with warnings.catch_warnings(record=True) as caught:
    ...     warnings.simplefilter("always")
    ...     tr = track(seq)
    >>> str(caught[0].message)[:40]   # one compared frame: too few for the rearrangement rule
    'only 1 frames compared with a previous f'
    >>> tr.frames[["contacts_kept", "contacts_made", "contacts_broken"]].to_numpy().tolist()
    [[0, 2, 0], [1, 1, 1]]
    >>> tr.lifetimes[["i", "j", "first_frame", "last_frame", "frames"]].to_numpy().tolist()
    [[7, 8, 'a', 'b', 2], [8, 9, 'a', 'a', 1], [7, 9, 'b', 'b', 1]]
    """
    if match not in ("ids", "position"):
        raise InputError(f"match must be 'ids' or 'position', got {match!r}")
    if max_shift is not None:
        max_shift = float(max_shift)
        if not (np.isfinite(max_shift) and max_shift > 0):
            raise InputError(f"max_shift must be a positive number, got {max_shift}")
    chain_overlap = float(chain_overlap)
    if not 0 < chain_overlap <= 1:
        raise InputError(f"chain_overlap must be in (0, 1], got {chain_overlap}")
    if rearrangement_k is not None:
        rearrangement_k = float(rearrangement_k)
        if not (np.isfinite(rearrangement_k) and rearrangement_k >= 0):
            raise InputError(f"rearrangement_k must be a number >= 0 or None, got {rearrangement_k}")
    try:
        items = iter(frames)
    except TypeError:
        raise InputError(f"frames must be an iterable of (label, packing, contacts, forces), got "
                         f"{type(frames).__name__}") from None
    b = _Builder(match, bool(strong), bool(chains), max_shift, chain_overlap, chain_angle,
                 chain_min_grains, bool(keep_forces))
    for item in items:
        b.add(item)
    if not b.labels:
        raise InputError("frames is empty: nothing to track")
    return Tracking(b, rearrangement_k)
