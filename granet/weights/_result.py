"""The result of a propagation."""

import numpy as np
import pandas as pd

from .._validate import readonly

__all__ = ["Propagation"]


class Propagation:
    r"""Weights on a transmission DAG (the result of :func:`granet.propagate`).

    Attributes
    ----------
    weights : ndarray (N,)
        :math:`w_i`, the total vertical force each grain carries (its proper
        weight, its load and what it receives).
    w0, load : ndarray (N,)
        The proper weights and external loads that were applied.
    floor : ndarray (N,)
        Weight each grain passes to the floor (zero for grains not on it;
        :math:`w_j \cdot` ``floor_share[j]`` of the transmission, i.e. all
        of :math:`w_j` for a grain resting on the floor).
    unsupported : ndarray (N,)
        Weight stuck at grains with no support that are not on the floor.
    forces : ndarray (E,)
        :math:`w_j Q_{j,i}` for every edge of ``transmission`` (aligned with
        its ``senders`` and ``supporters``).
    transmission : Transmission
        The realised Q (with the fractions a non-linear rule produced).
    method : str
    conservation_error : float
        Relative difference between applied and collected weight.
    """

    def __init__(self, weights, w0, load, floor_grains, sink_grains, transmission, method,
                 floor_share):
        self.weights = readonly(weights)
        self.w0 = readonly(w0)
        self._load = None if load is None else readonly(load)  # float64 (propagate checks it)
        self._floor_idx = floor_grains
        self._floor_share = floor_share  # of each floor grain: its weight's fraction to the floor
        self._sink_idx = sink_grains
        self._floor = None
        self._unsupported = None
        self.transmission = transmission
        self.method = method
        self.conservation_error = float("nan")
        self._forces = None
        self._total = None

    def _per_grain(self, idx):
        a = np.zeros(self.weights.size)
        a[idx] = self.weights[idx]
        return readonly(a)

    @property
    def floor(self):
        """(N,) weight each grain passes to the floor (zero for grains not on it)."""
        if self._floor is None:
            a = np.zeros(self.weights.size)
            a[self._floor_idx] = self._floor_weights()
            self._floor = readonly(a)
        return self._floor

    def _floor_weights(self):
        return self.weights[self._floor_idx] * self._floor_share

    @property
    def unsupported(self):
        """(N,) weight stuck at grains with no support that are not on the floor."""
        if self._unsupported is None:
            self._unsupported = self._per_grain(self._sink_idx)
        return self._unsupported

    @property
    def floor_total(self):
        """Total weight reaching the floor, Σ floor."""
        return float(self._floor_weights().sum())

    @property
    def unsupported_total(self):
        """Total weight stuck at unsupported grains, Σ unsupported."""
        return float(self.weights[self._sink_idx].sum())

    @property
    def load(self):
        """(N,) external loads (zeros when none was applied)."""
        if self._load is None:
            self._load = readonly(np.zeros(self.w0.size))
        return self._load

    @property
    def total(self):
        """Σ w0 + Σ load: the weight that must reach the floor or stay unsupported."""
        if self._total is None:  # w0 and load are read-only: summed once (check and warning)
            extra = 0.0 if self._load is None else float(self._load.sum())
            self._total = float(self.w0.sum()) + extra
        return self._total

    @property
    def forces(self):
        r"""(E,) transmitted weight :math:`w_j Q_{j,i}` per edge."""
        if self._forces is None:
            T = self.transmission
            self._forces = readonly(self.weights[T.senders] * T.fractions)
        return self._forces

    def grains(self):
        """Per-grain DataFrame: ``grain``, ``id``, ``w0``, ``load``, ``weight``,
        ``floor``, ``unsupported``."""
        T = self.transmission
        n = T.n_grains
        ids = T.packing.ids if T.packing is not None else np.arange(n)
        return pd.DataFrame({"grain": np.arange(n), "id": ids, "w0": self.w0, "load": self.load,
                             "weight": self.weights, "floor": self.floor,
                             "unsupported": self.unsupported})

    def edges(self):
        """Per-edge DataFrame: ``sender``, ``supporter``, ``fraction``, ``force``."""
        T = self.transmission
        return pd.DataFrame({"sender": T.senders, "supporter": T.supporters,
                             "fraction": T.fractions, "force": self.forces})

    def __repr__(self):
        return (f"<Propagation N={self.weights.size} total={self.total:.6g} "
                f"floor={self.floor_total:.6g} unsupported={self.unsupported_total:.6g} "
                f"method={self.method}>")
