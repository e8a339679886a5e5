"""Small argument checks shared by every stage (private)."""

import os

import numpy as np

from ._errors import InputError


def readonly(a):
    """Return ``a`` as an array that cannot be written to (a view if possible)."""
    a = np.asarray(a)
    if a.flags.writeable:
        a = a.view()
        a.flags.writeable = False
    return a


def as_float_array(value, name, shape=None, finite=True):
    """Convert ``value`` to a float64 array, checking shape and finiteness."""
    try:
        a = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} must be numeric: {exc}") from None
    if shape is not None:
        if a.ndim != len(shape) or any(s is not None and s != t for s, t in zip(shape, a.shape)):
            want = "(" + ", ".join("?" if s is None else str(s) for s in shape) + ")"
            raise InputError(f"{name} must have shape {want}, got {a.shape}")
    if finite and a.size and not np.all(np.isfinite(a)):
        bad = int(np.flatnonzero(~np.isfinite(a).reshape(a.shape[0], -1).all(axis=1))[0])
        raise InputError(f"{name} has a non-finite value at row {bad}")
    return a


def as_index_array(value, name, n=None):
    """Convert ``value`` to an int64 array of grain indices, checking range."""
    a = np.asarray(value)
    if a.size == 0:
        return np.zeros(a.shape, dtype=np.int64)
    if not np.issubdtype(a.dtype, np.integer):
        if np.issubdtype(a.dtype, np.floating) and np.all(np.isfinite(a)) and np.all(a == np.round(a)):
            a = a.astype(np.int64)
        else:
            raise InputError(f"{name} must hold integer grain indices, got dtype {a.dtype}")
    a = a.astype(np.int64, copy=False)
    if n is not None:
        bad = (a < 0) | (a >= n)
        if bad.any():
            k = int(np.flatnonzero(bad.ravel())[0])
            raise InputError(
                f"{name} refers to grain {int(a.ravel()[k])}, outside 0..{n - 1} (entry {k})"
            )
    return a


def rng(seed):
    """A numpy Generator from a seed, a Generator or None."""
    if isinstance(seed, np.random.Generator):
        return seed
    return np.random.default_rng(seed)


def per_grain(value, name, n, finite=True):
    """A float64 array of length ``n`` from a scalar or an (n,) array, or a clear InputError."""
    a = as_float_array(value, name, finite=finite)
    if a.ndim > 1 or (a.ndim == 1 and a.shape[0] not in (1, n)):
        raise InputError(f"{name} must be a number or have shape ({n},), got shape {a.shape}")
    return np.broadcast_to(a, (n,)).astype(np.float64)


def threads(workers):
    """Number of threads: ``workers``, or the cores this process may use (at least 1)."""
    if workers is None:
        workers = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
        return max(1, int(workers or 1))
    try:
        whole = int(workers)
        if whole != workers:
            raise ValueError
    except (TypeError, ValueError):
        raise InputError(f"workers must be a whole number, got {workers!r}") from None
    workers = whole
    if workers < 1:
        raise InputError(f"workers must be >= 1, got {workers}")
    return workers
