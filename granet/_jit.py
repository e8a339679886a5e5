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
"""

import functools
import sys
import threading

__all__ = ["njit"]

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
            p.dispatcher = numba.njit(**p.options)(p.py_func)
        _pending.clear()
    for name, mod in list(sys.modules.items()):
        if (name == "granet" or name.startswith("granet.")) and mod is not None:
            space = vars(mod)
            for key, val in list(space.items()):
                if type(val) is _Lazy:
                    space[key] = val.dispatcher


def njit(*args, **options):
    """``numba.njit(*args, **options)``, deferred until a kernel is first called."""
    if "numba" in sys.modules and not _pending:
        import numba

        return numba.njit(*args, **options)
    if args and callable(args[0]):  # bare @njit
        return njit(**options)(args[0])
    if args:
        raise TypeError("granet._jit.njit takes options only (no explicit signatures)")

    def wrap(func):
        if "numba" in sys.modules and not _pending:
            import numba

            return numba.njit(**options)(func)
        p = _Lazy(func, options)
        _pending.append(p)
        return p

    return wrap
