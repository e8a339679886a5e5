"""Software prefetch for compiled kernels (private).

``prefetch(a, i)`` asks the CPU to bring the cache line of ``a[i]`` in (for
writing: x86 ``prefetchw``) without waiting for it. Kernels that walk a graph
whose grain ids are scattered (users' files) know the grains they will visit a
few steps ahead; prefetching their rows and counters lets those cache misses
overlap instead of stalling one after the other. A prefetch never faults and
changes no value, so results are the same with or without it.

As plain Python (granet's kernels run interpreted on small inputs, see
:mod:`granet._jit`) it does nothing; :func:`register` (called by
``granet._jit._load`` before any kernel is compiled) gives numba its
implementation, an ``llvm.prefetch`` intrinsic.
"""

__all__ = ["prefetch", "register"]


def prefetch(a, i):
    """Hint that ``a[i]`` (a 1-D array) will be read or written soon; no effect on values."""


def register():
    """Make :func:`prefetch` compilable by numba (idempotent)."""
    if getattr(register, "done", False):
        return
    from llvmlite import ir
    from numba import types
    from numba.core import cgutils
    from numba.extending import intrinsic, overload

    @intrinsic
    def _prefetch(typingctx, a, i):
        if not (isinstance(a, types.Array) and a.ndim == 1 and isinstance(i, types.Integer)):
            return None

        def codegen(context, builder, sig, args):
            aty, ity = sig.args
            arr = context.make_array(aty)(context, builder, args[0])
            idx = context.cast(builder, args[1], ity, types.intp)
            ptr = cgutils.get_item_pointer(context, builder, aty, arr, [idx], wraparound=False)
            i8p = ir.IntType(8).as_pointer()
            i32 = ir.IntType(32)
            fnty = ir.FunctionType(ir.VoidType(), [i8p, i32, i32, i32])
            fn = cgutils.get_or_insert_function(builder.module, fnty, "llvm.prefetch.p0i8")
            # write intent (the kernels update most of what they prefetch), keep in all caches
            builder.call(fn, [builder.bitcast(ptr, i8p), ir.Constant(i32, 1), ir.Constant(i32, 3),
                              ir.Constant(i32, 1)])
            return context.get_dummy_value()

        return types.void(a, i), codegen

    @overload(prefetch)
    def _prefetch_impl(a, i):
        if isinstance(a, types.Array) and a.ndim == 1 and isinstance(i, types.Integer):
            return lambda a, i: _prefetch(a, i)
        return None

    register.done = True
