"""granet's kernels: plain Python on small inputs, numba-compiled on large ones (private).

A kernel is a function written for numba's nopython mode, decorated with
:func:`njit` from here. It is a :class:`Kernel`, which decides at each call:

- while the kernel is not compiled in this process, the call gives it at most
  ``interpret=`` array elements (default :data:`INTERPRET`) and the kernel
  has run as plain Python for less than :data:`INTERPRET_SECONDS` in this
  process, it runs its Python function (:func:`interpreted`). Compiling one
  kernel costs 0.1-1 s, and interpreted code about 1 µs per element, so a
  first ``granet analyze`` on the 2000-grain demo compiles nothing (its
  kernels run in 0.2 s together), a 10⁶-grain run compiles every kernel on
  its first call, and a session of many mid-sized calls pays at most
  :data:`INTERPRET_SECONDS` per kernel before compiling it (the environment
  variable ``GRANET_INTERPRET_SECONDS`` sets it; 0 compiles every kernel on
  its first call);
- otherwise it calls its numba dispatcher, which compiles on the first call
  and caches the machine code on disk (``cache=True``).

Both give the same results: the kernels use IEEE float64/int64 arithmetic and
``math`` functions (numba calls the same C library as Python; numpy's own
``np.sin``, ``np.arctan2`` ... may differ in the last bit, so kernels do not
use them), and the tests compare both ways bit for bit.

numba itself (0.3 s to import) is imported when the first kernel is compiled,
so ``import granet`` and small sessions never import it.

The on-disk cache needs a writable folder: numba tries ``$NUMBA_CACHE_DIR``,
then ``__pycache__`` beside granet's sources, then a per-user folder
(``~/.cache/numba``). When none is writable, numba refuses ``cache=True``; the
kernels are then compiled without a disk cache (every process compiles
again) and a :class:`granet.GranetWarning` says to set ``NUMBA_CACHE_DIR``.

Use: ``from .._jit import njit`` then ``@njit(cache=True)``; a module written
for numba (``import numba as nb`` and ``@nb.njit(...)``) switches with
``from .. import _jit as nb``. ``interpret=0`` always compiles (kernels whose
work per element is large, or that decide for themselves, as the deposition
engine does with :func:`interpreted` and :func:`compiled`).
"""

import functools
import os
import sys
import threading
import time
import types
import warnings

__all__ = ["njit", "interpreted", "compiled", "empty", "INTERPRET", "INTERPRET_SECONDS"]

INTERPRET = 1 << 16  # array elements of a call that a kernel may take as plain Python


def _seconds(default=0.25):
    """Time a kernel may run as plain Python per process: ``$GRANET_INTERPRET_SECONDS``
    (0: compile on the first call, as the benchmarks do at their warm-up) or 0.25 s."""
    try:
        return max(float(os.environ.get("GRANET_INTERPRET_SECONDS", default)), 0.0)
    except ValueError:
        return default


INTERPRET_SECONDS = _seconds()  # CPU seconds of the calling threads
_kernels = []        # every kernel, for _load and the benchmarks
_lock = threading.Lock()  # kernels may first be called on several threads at once


def _np():
    import numpy

    return numpy


def _work(args):
    """Elements in the array arguments of a call."""
    w = 0
    for a in args:
        s = getattr(a, "size", None)
        if type(s) is int:
            w += s
    return w


class Kernel:
    """A kernel: its Python function on small work, its numba dispatcher otherwise."""

    def __init__(self, func, options, budget):
        functools.update_wrapper(self, func)
        self.py_func = func
        self.options = options
        self.budget = budget      # elements of a call it may take as plain Python
        self.work = 0             # elements it took as plain Python so far
        self.spent = 0.0          # seconds it ran as plain Python so far
        self.dispatcher = None    # made when numba is loaded
        self.ready = False        # compiled (or read from the disk cache) in this process

    def __call__(self, *args, **kwargs):
        if not self.ready:
            w = _work(args)
            if w <= self.budget and self.spent < INTERPRET_SECONDS and not compiled(self):
                self.work += w
                t = time.thread_time()  # this thread's CPU time: kernels may run on a pool
                try:
                    # compiled code raises no floating-point warnings (inf - inf is nan, silently,
                    # as the kernels' finiteness tests rely on): the plain-Python run neither
                    with _np().errstate(all="ignore"):
                        return interpreted(self)(*args, **kwargs)
                finally:
                    self.spent += time.thread_time() - t
            if self.dispatcher is None:
                _load()
            self.ready = True
        return self.dispatcher(*args, **kwargs)

    def __getattr__(self, name):  # dispatcher attributes (signatures, inspect_types, ...)
        if name.startswith("__") or name in ("py_func", "options", "dispatcher", "budget",
                                             "work", "spent", "ready"):
            raise AttributeError(name)
        if self.dispatcher is None:
            _load()
        return getattr(self.dispatcher, name)

    def __reduce__(self):  # pickled by reference, as a function is
        return _resolve, (self.py_func.__module__, self.py_func.__qualname__)

    def __repr__(self):
        return f"<granet kernel {self.py_func.__module__}.{self.py_func.__qualname__}>"


_Lazy = Kernel  # the former name


def _resolve(module, qualname):
    obj = sys.modules.get(module) or __import__(module, fromlist=["_"])
    for part in qualname.split("."):
        obj = getattr(obj, part)
    return obj


_warned = []


def _dispatcher(numba, func, options):
    """``numba.njit(**options)(func)``; without the disk cache when no cache folder is writable."""
    try:
        return numba.njit(**options)(func)
    except RuntimeError as e:  # numba: "cannot cache function ...: no locator available ..."
        if not options.get("cache") or "cannot cache" not in str(e):
            raise
        if not _warned:
            _warned.append(True)
            from ._errors import GranetWarning

            warnings.warn("numba finds no writable folder for its compilation cache (granet's "
                          "__pycache__, ~/.cache/numba): granet's kernels are compiled again in "
                          "every process. Set NUMBA_CACHE_DIR to a writable folder to keep them "
                          f"({e})", GranetWarning, stacklevel=4)
        return numba.njit(**dict(options, cache=False))(func)


def _load():
    """Import numba and make the dispatcher of every kernel that has none.

    The kernels stay in their modules' namespaces: a kernel compiled by numba
    that calls another one types it as that kernel's dispatcher.
    """
    import numba
    from numba.extending import typeof_impl

    from ._prefetch import register

    register()  # before any kernel compiles: kernels call granet._prefetch.prefetch
    with _lock:
        if not getattr(_load, "registered", False):
            @typeof_impl.register(Kernel)
            def _typeof_kernel(val, c):
                if val.dispatcher is None:
                    _load()
                return numba.typeof(val.dispatcher)

            _load.registered = True
        for k in _kernels:
            if k.dispatcher is None:
                k.dispatcher = _dispatcher(numba, k.py_func, k.options)


def njit(*args, interpret=None, **options):
    """``numba.njit(**options)`` as a :class:`Kernel` (``interpret``: the most array
    elements of a call it takes as plain Python, default :data:`INTERPRET`; 0: always
    compiled)."""
    if args and callable(args[0]):  # bare @njit
        return njit(interpret=interpret, **options)(args[0])
    if args:
        raise TypeError("granet._jit.njit takes options only (no explicit signatures)")

    def wrap(func):
        k = Kernel(func, options, INTERPRET if interpret is None else int(interpret))
        with _lock:
            _kernels.append(k)
        return k

    return wrap


def compiled(kernel):
    """Whether ``kernel`` has a compiled specialisation in this process (made or read from
    the disk cache); does not import numba."""
    if isinstance(kernel, Kernel):
        if kernel.ready:
            return True
        kernel = kernel.dispatcher
    return kernel is not None and bool(getattr(kernel, "signatures", ()))


_plain = {}


def interpreted(kernel):
    """``kernel`` as plain Python: its Python function, calling the Python functions of
    the kernels of its own module (kernels of other modules decide for themselves).

    For work too small to pay for a compilation (a compiled kernel is about a
    hundred times faster, but its first compilation can take seconds). The
    results are the same as the compiled kernel's when the kernel does only
    what both evaluate identically: IEEE arithmetic on float64 and int64,
    ``math`` functions, no integer overflow, no index out of bounds and no
    division by zero. Kernels calling LAPACK (``np.linalg``: numba's and
    numpy's libraries may round differently) are declared ``interpret=0``.
    """
    func = kernel.py_func if hasattr(kernel, "py_func") else kernel
    name = func.__module__
    with _lock:
        space = _plain.get(name)
        if space is None:
            space = dict(vars(sys.modules[name]))
            for key, val in list(space.items()):
                f = getattr(val, "py_func", None) if isinstance(val, Kernel) else None
                if isinstance(f, types.FunctionType) and f.__module__ == name:
                    space[key] = types.FunctionType(f.__code__, space, f.__name__,
                                                    f.__defaults__, f.__closure__)
            _plain[name] = space
    return space[func.__name__]


def empty(shape, dtype=float):
    """``np.empty``, for the big arrays that compiled kernels fill: kernels take them as
    arguments rather than allocating them. numpy asks Linux for transparent huge pages
    on large allocations, numba's allocator does not, and first touching memory costs
    one page fault per 4 kB page: about 0.7 ms per MB allocated by numba against 0.1 ms
    by numpy (measured at 50 MB; granet's O(N + E) kernels spend a third to half of
    their time there otherwise)."""
    import numpy as np

    return np.empty(shape, dtype)
