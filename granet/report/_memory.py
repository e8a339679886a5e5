"""Returning freed memory to the system between the report's stages."""

__all__ = ["release_memory"]

_LIBC = []


def release_memory():
    """Give the freed heap memory back to the system (glibc's ``malloc_trim``; elsewhere
    nothing). Between the report's stages: numpy's freed temporaries below glibc's (growing)
    mmap threshold stay in the heap, and they add to the peak of every later stage."""
    if not _LIBC:
        import ctypes
        import ctypes.util
        import sys

        fn = None
        if sys.platform.startswith("linux"):
            try:
                fn = getattr(ctypes.CDLL(ctypes.util.find_library("c") or None), "malloc_trim",
                             None)
            except OSError:
                fn = None
        _LIBC.append(fn)
    if _LIBC[0] is not None:
        _LIBC[0](0)
