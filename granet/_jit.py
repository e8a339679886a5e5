"""numba's ``njit``, with numba imported on the first call of a compiled function (private).

Importing numba costs about 0.3 s, more than numpy; granet's kernels are
decorated with :func:`njit` from here so that ``import granet`` does not pay it
and a session that never calls a kernel never imports numba. Until then a
kernel is a :class:`_Lazy` proxy. Its first call imports numba, makes the
real dispatcher of *every* pending kernel (compilation itself still happens
per kernel, on its first call, and is cached on disk with ``cache=True``) and
replaces the proxies in the namespaces of the granet modules, so that kernels
calling kernels see numba dispatchers when they are compiled. Once numba is
loaded, :func:`njit` is ``numba.njit``.

Use: ``from .._jit import njit`` then ``@njit(cache=True)``; a module written
for numba (``import numba as nb`` and ``@nb.njit(...)``) switches with
``from .. import _jit as nb``.

The on-disk cache needs a writable folder: numba tries ``$NUMBA_CACHE_DIR``,
then ``__pycache__`` beside granet's sources, then a per-user folder
(``~/.cache/numba``). When none is writable, numba refuses ``cache=True``; the
kernels are then compiled without a disk cache (every process compiles
again) and a :class:`granet.GranetWarning` says to set ``NUMBA_CACHE_DIR``.

:func:`interpreted` runs a kernel as plain Python, for work too small to pay
for its compilation (the result is the same: see its docstring).
"""

import functools
import sys
import threading
import types
import warnings

__all__ = ["njit", "interpreted", "compiled"]

_pending = []
_lock = threading.Lock()  # kernels may first be called on several threads at once


class _Lazy:
    """A kernel whose numba dispatcher is made on its first call."""

    def __init__(self, func, options):
        functools.update_wrapper(self, func)
        self.py_func = func
        self.options = options
        self.dispatcher = None

    def __call__(self, *args, **kwargs):
        if self.dispatcher is None:
            _load()
        return self.dispatcher(*args, **kwargs)

    def __getattr__(self, name):  # dispatcher attributes (signatures, inspect_types, ...)
        if name.startswith("__") or name in ("py_func", "options", "dispatcher"):
            raise AttributeError(name)
        if self.dispatcher is None:
            _load()
        return getattr(self.dispatcher, name)

    def __reduce__(self):  # pickled by reference, as a function is
        return _resolve, (self.py_func.__module__, self.py_func.__qualname__)

    def __repr__(self):
        return f"<lazy numba kernel {self.py_func.__module__}.{self.py_func.__qualname__}>"


def _resolve(module, qualname):
    obj = sys.modules.get(module) or __import__(module, fromlist=["_"])
    for part in qualname.split("."):
        obj = getattr(obj, part)
    return obj


def _load():
    """Import numba and turn every pending proxy into its dispatcher."""
    import numba
    from numba.extending import typeof_impl

    @typeof_impl.register(_Lazy)
    def _typeof_lazy(val, c):  # a proxy captured before the swap still types as its kernel
        return numba.typeof(val.dispatcher)

    with _lock:
        for p in _pending:
            p.dispatcher = _dispatcher(numba, p.py_func, p.options)
        _pending.clear()
    for name, mod in list(sys.modules.items()):
        if (name == "granet" or name.startswith("granet.")) and mod is not None:
            space = vars(mod)
            for key, val in list(space.items()):
                if type(val) is _Lazy:
                    space[key] = val.dispatcher


_warned = []


def _dispatcher(numba, func, options):
    """``numba.njit(**options)(func)``; without the disk cache when no cache folder is writable."""
    # no C-callable wrapper (first-class function support, unused): ~0.05 s less per kernel
    options = dict({"no_cfunc_wrapper": True}, **options)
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
                          f"({e})", GranetWarning, stacklevel=3)
        return numba.njit(**dict(options, cache=False))(func)


def njit(*args, **options):
    """``numba.njit(*args, **options)``, deferred until a kernel is first called."""
    if args and callable(args[0]):  # bare @njit
        return njit(**options)(args[0])
    if args:
        raise TypeError("granet._jit.njit takes options only (no explicit signatures)")

    def wrap(func):
        if "numba" in sys.modules and not _pending:
            import numba

            return _dispatcher(numba, func, options)
        p = _Lazy(func, options)
        _pending.append(p)
        return p

    return wrap


def compiled(kernel):
    """Whether ``kernel`` has a compiled specialisation in this process (made or read from
    the disk cache); does not import numba."""
    if type(kernel) is _Lazy:
        kernel = kernel.dispatcher
    return kernel is not None and bool(getattr(kernel, "signatures", ()))


_plain = {}


def interpreted(kernel):
    """``kernel`` as plain Python: its Python function, calling the Python functions of
    the kernels of its own module.

    For work too small to pay for a compilation (a compiled kernel is about a
    hundred times faster, but its first compilation can take seconds). The
    results are the same as the compiled kernel's when the kernel does only
    what both evaluate identically: IEEE arithmetic on float64 and int64,
    ``math`` functions (numba calls the same C library as Python; numpy's own
    ``np.sin``, ``np.arctan2`` ... may differ in the last bit) and no
    integer overflow; granet tests this for each kernel it interprets.
    """
    func = kernel.py_func if hasattr(kernel, "py_func") else kernel
    name = func.__module__
    with _lock:
        space = _plain.get(name)
        if space is None:
            space = dict(vars(sys.modules[name]))
            for key, val in list(space.items()):
                f = getattr(val, "py_func", None)
                if isinstance(f, types.FunctionType) and f.__module__ == name:
                    space[key] = types.FunctionType(f.__code__, space, f.__name__,
                                                    f.__defaults__, f.__closure__)
            _plain[name] = space
    return space[func.__name__]
