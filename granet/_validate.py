"""Small argument checks shared by every stage (private)."""

import math
import os

import numpy as np

from . import _jit as nb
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
    if value is None or isinstance(value, (str, bytes)):
        raise InputError(f"{name} must be numeric, got {value!r}")
    try:
        a = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError, OverflowError) as exc:
        raise InputError(f"{name} must be numeric: {exc}") from None
    if shape is not None:
        if a.ndim != len(shape) or any(s is not None and s != t for s, t in zip(shape, a.shape)):
            want = "(" + ", ".join("?" if s is None else str(s) for s in shape) + ")"
            raise InputError(f"{name} must have shape {want}, got {a.shape}")
    if finite and a.size and not np.all(np.isfinite(a)):
        if a.ndim == 0:
            raise InputError(f"{name} must be finite, got {float(a)}")
        bad = int(np.flatnonzero(~np.isfinite(a).reshape(a.shape[0], -1).all(axis=1))[0])
        raise InputError(f"{name} has a non-finite value at row {bad}")
    return a


def number(value, name, lo=None, hi=None, lo_open=False, integer=False, allow_inf=False):
    """``value`` as a float (or int): a real number, finite unless ``allow_inf``, in [lo, hi].

    ``lo_open`` makes the lower bound strict (``> lo``). Booleans and text are
    refused; the :class:`InputError` names the argument.
    """
    kind = "a whole number" if integer else "a number"
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise InputError(f"{name} must be {kind}, got {value!r}")
    v = float(value)
    if math.isnan(v) or (math.isinf(v) and not allow_inf):
        raise InputError(f"{name} must be a finite number, got {value!r}")
    if integer:
        if v != round(v):
            raise InputError(f"{name} must be a whole number, got {value!r}")
        v = int(value)
    if lo is not None and (v <= lo if lo_open else v < lo):
        raise InputError(f"{name} must be {'>' if lo_open else '>='} {lo}, got {value!r}")
    if hi is not None and v > hi:
        raise InputError(f"{name} must be <= {hi}, got {value!r}")
    return v


_TRUE = {"1", "true", "t", "yes", "y"}
_FALSE = {"0", "false", "f", "no", "n"}


def as_bool_array(value, name, label=None):
    """A bool array from bools, 0/1 numbers or true/false/yes/no text; anything else is refused.

    ``label(k)`` names entry ``k`` in the message (e.g. the grain id or file line).
    """
    a = np.asarray(value)
    if a.dtype.kind == "b":
        return a
    if a.dtype.kind in "iuf":
        bad = ~np.isin(a, (0, 1))
        out = a == 1
    else:
        text = np.array([str(v).strip().lower() if v is not None else "" for v in a.ravel()]).reshape(a.shape)
        out = np.isin(text, list(_TRUE))
        bad = ~(out | np.isin(text, list(_FALSE)))
    if bad.any():
        k = int(np.flatnonzero(bad.ravel())[0])
        where = label(k) if label is not None else f"entry {k}"
        v = a.ravel()[k]
        v = v.item() if isinstance(v, np.generic) else v  # 2, not np.int64(2)
        raise InputError(f"{name} of {where} must be true/false (or 1/0, yes/no), got {v!r}")
    return out


def seed_value(seed, name="seed"):
    """Check a seed: None, a numpy Generator, a non-negative integer or a sequence of them."""
    if seed is None or isinstance(seed, (np.random.Generator, np.random.SeedSequence)):
        return seed
    vals = seed if isinstance(seed, (list, tuple, np.ndarray)) else [seed]
    for v in np.asarray(vals, dtype=object).ravel():
        if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, np.integer)) or v < 0:
            raise InputError(f"{name} must be None, a non-negative integer (or a sequence of them) "
                             f"or a numpy Generator, got {seed!r}")
    return seed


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
    if n is not None and (a.min() < 0 or a.max() >= n):  # two reductions, no mask to build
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
    return np.random.default_rng(seed_value(seed))


def per_grain(value, name, n, finite=True, twice=False):
    """A float64 array of length ``n`` from a scalar or an (n,) array (always a new one), or a
    clear InputError. ``twice``: two new copies ``(a, b)``, written in the same pass (for
    a caller that keeps one and overwrites the other)."""
    a = as_float_array(value, name, finite=False)
    if a.ndim > 1 or (a.ndim == 1 and a.shape[0] not in (1, n)):
        raise InputError(f"{name} must be a number or have shape ({n},), got shape {a.shape}")
    if a.ndim == 1 and a.shape[0] == n and n > 1:  # one pass: copy and finiteness check
        out, spare = np.empty(n), np.empty(n if twice else 0)
        if _copy_finite(a, out, spare) or not finite:
            return (out, spare) if twice else out
    else:
        out = np.broadcast_to(a, (n,)).astype(np.float64)
        if not finite or not out.size or np.all(np.isfinite(out)):
            return (out, out.copy()) if twice else out
    as_float_array(value, name)  # names the first non-finite value
    raise AssertionError("unreachable")  # pragma: no cover


@nb.njit(cache=True)
def _copy_finite(a, out, spare):
    """``out[:] = a`` (and ``spare[:] = a`` unless it is empty); whether every value is finite
    (per-grain arrays are copied on every propagation: one pass instead of a check and a
    copy)."""
    ok = True
    both = spare.size == a.size
    for i in range(a.size):
        x = a[i]
        out[i] = x
        if both:
            spare[i] = x
        ok &= x - x == 0.0  # False for inf and nan
    return ok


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


def grain_name(packing_or_ids, k):
    """``"grain <id>"`` for grain index ``k``: the external id where the user gave ids, else the index."""
    ids = getattr(packing_or_ids, "ids", packing_or_ids)
    if ids is None:
        return f"grain {int(k)}"
    return f"grain {np.asarray(ids)[int(k)].item()!r}"


def check_ids(ids, n, name="ids"):
    """External grain ids: shape (n,), integers (whole floats become int64) or text, unique."""
    ids = np.asarray(ids)
    if ids.shape != (n,):
        raise InputError(f"{name} must have shape ({n},), got {ids.shape}")
    if ids.dtype.kind == "f":
        bad = ~np.isfinite(ids) | (ids != np.round(ids))
        if bad.any():
            k = int(np.flatnonzero(bad)[0])
            raise InputError(f"{name} must be integers or text; entry {k} is {ids[k]!r}")
        ids = ids.astype(np.int64)
    elif ids.dtype.kind == "u" and ids.size and ids.max() > np.iinfo(np.int64).max:
        k = int(np.argmax(ids))
        raise InputError(f"{name} entry {k} ({ids[k].item()}) does not fit a 64-bit signed integer")
    elif ids.dtype.kind == "O":
        if any(v is None or (isinstance(v, float) and not math.isfinite(v)) for v in ids.tolist()):
            raise InputError(f"{name} must not be missing (None or NaN)")
    if n > 1:
        try:
            s = np.sort(ids)
        except TypeError:  # text mixed with numbers (an object array): no order, no repeat check
            vals = ids.tolist()
            k = next((k for k, v in enumerate(vals) if type(v) is not type(vals[0])), 1)
            raise InputError(f"{name} must be all integers or all text; entry 0 is {vals[0]!r} "
                             f"but entry {k} is {vals[k]!r}") from None
        rep = np.flatnonzero(s[1:] == s[:-1])
        if rep.size:
            raise InputError(f"{name} must be unique; id {s[rep[0]].item()!r} is repeated")
    return ids
