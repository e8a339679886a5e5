r"""Tracking a sequence of frames: grains, contacts, the strong network and force chains in time.

One pass over the frames, streaming: only the previous frame's keys (and, for position
matching, its centres) are held, with one compact record per uninterrupted run of a contact
(its key, first and last frame) and per chain (:mod:`._build`). See :func:`track` for the
definitions.
"""

import warnings

import numpy as np
import pandas as pd

from .._errors import GranetWarning, InputError
from ._build import MIN_MATCHED, Builder
from ._chains import OVERLAP
from ._keys import split_keys
from ._stats import autocorrelation, kaplan_meier, rearrangements

__all__ = ["Tracking", "track"]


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
        frames["rearrangement"], self.rearrangement_threshold = rearrangements(
            frames["broken_fraction"], rearrangement_k, stacklevel=3)
        self._frames = frames
        m = pd.DataFrame(b.matching)
        m["matched"] = m["matched"].astype("Int64")
        self._matching = m
        self._run_key = b.run_key.view().copy()
        self._run_first = b.run_first.view().copy()
        self._run_last = b.run_last.view().copy()
        self._ch = (b.ch_first.view().copy(), b.ch_last.view().copy(), b.ch_sum.view().copy(),
                    b.ch_max.view().copy())
        self._hist = (b.hist_run, b.hist_t, b.hist_df, b.df2, b.df_n)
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
        the last frame: its end is not seen). Ordered by first frame, then by the grains'
        order of appearance (the first frame's grains by id, then each frame's new grains by
        id).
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
        return kaplan_meier(life, event)

    def force_autocorrelation(self, max_lag=None):
        r"""Autocorrelation of the normal forces of kept contacts, by lag in frames.

        granet's definition: the normalised time autocorrelation of fluctuations (the
        time-series standard) taken over contacts that persist. With :math:`f_c(t)` the
        normal force of contact c in frame t (t the 0-based frame position) and :math:`\delta f_c(t) = f_c(t) -
        \bar f(t)` its deviation from the mean over the grain-grain contacts of frame t,

        .. math::

            C(\tau) = \frac{\langle \delta f_c(t)\,\delta f_c(t+\tau)\rangle_{(c,t)\in P_\tau}}
                           {\langle \delta f_c(t)^2\rangle_{\text{all } (c,t)}},

        where :math:`P_\tau` holds the (contact, frame) pairs with c present in *every* frame
        from t to t + τ (the same uninterrupted run: kept throughout, not broken and made
        again) and its force known at t and t + τ, and the denominator averages over every
        contact of every frame with forces. So C(0) = 1.

        Parameters
        ----------
        max_lag : int, optional
            Largest lag in frames; default the length of the longest run minus one (lags
            beyond the sequence, which have no pairs, are not listed).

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
        runs, ts, dfs, df2, n = self._hist
        if not self._any_forces or not runs:
            raise InputError("no forces to correlate: the frames carry none, or track(..., "
                             "keep_forces=False) kept no history")
        longest = int((self._run_last - self._run_first).max()) if self._run_key.size else 0
        if max_lag is None:
            max_lag = longest
        if isinstance(max_lag, bool) or not isinstance(max_lag, (int, np.integer)) or max_lag < 0:
            raise InputError(f"max_lag must be an integer >= 0, got {max_lag!r}")
        max_lag = min(int(max_lag), self._n_frames - 1)   # no pair is further apart
        var = df2 / n if n else 0.0
        if not var > 0:
            warnings.warn("the contact forces do not fluctuate (<δf²> = 0): the autocorrelation "
                          "is undefined (NaN)", GranetWarning, stacklevel=2)
        return autocorrelation(np.concatenate(runs), np.concatenate(ts), np.concatenate(dfs),
                               self._n_frames, var, max_lag)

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
      ``max_shift`` that minimises the total squared displacement minus ``2 max_shift²`` per
      matched pair, solved exactly as a sparse minimum-weight bipartite matching; centres are
      compared as given, without periodic images; for re-detected image particles). With
      ``match="position"`` grains carry *track ids*: the first frame's ids (their ranks in
      sorted order when the ids are not integers), then new ones from the largest plus one for
      grains no earlier grain matches (numbered in the order of their coordinates, x first).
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
      of their grain sets ≥ ``chain_overlap`` (default 0.5), one to one: candidate pairs
      taken by decreasing overlap (above 0.5 a chain has at most one partner, chains of one
      frame being disjoint). An unmatched chain is born (every chain of the first frame) or
      dies (an unmatched chain of the previous frame).

    - *Rearrangement*: frames whose broken fraction (broken / previous frame's contacts)
      exceeds median + k · 1.4826 · MAD over the frames compared, k = ``rearrangement_k``
      robust standard deviations (the Hampel identifier, after Hampel, J. Am. Stat. Assoc. 69,
      383 (1974); its use for rearrangements is granet's). With fewer than 5 compared frames
      no frame is marked, with a :class:`granet.GranetWarning`; a zero MAD is warned about.

    Degenerate frames are warned about (:class:`granet.GranetWarning`), once per call: frames
    with forces but no strong contact (all forces equal), and, with ``match="position"``,
    frames where fewer than half the grains found a match.

    Parameters
    ----------
    frames : iterable of (label, packing, contacts, forces)
        E.g. ``granet.io.iter_frames``'s ``Frame`` tuples. ``label``: hashable, distinct;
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
        Keep each contact's normal force per frame (24 bytes per contact and frame) for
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
    b = Builder(match, bool(strong), bool(chains), max_shift, chain_overlap, chain_angle,
                 chain_min_grains, bool(keep_forces))
    for item in items:
        b.add(item)
    if not b.labels:
        raise InputError("frames is empty: nothing to track")
    if b.no_strong:
        warnings.warn(f"{len(b.no_strong)} frame(s) with forces have no strong contact (every normal "
                      f"force equal to the mean), e.g. frame {b.no_strong[0]!r}: their strong "
                      "persistence is undefined", GranetWarning, stacklevel=2)
    if b.poor_match:
        warnings.warn(f"position matching matched fewer than {MIN_MATCHED:.0%} of the grains in "
                      f"{len(b.poor_match)} frame(s), e.g. frame {b.poor_match[0]!r} (see "
                      f".matching): the grains moved more than max_shift, or the frames are not "
                      "consecutive views of one packing", GranetWarning, stacklevel=2)
    return Tracking(b, rearrangement_k)
