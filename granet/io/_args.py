"""Argument checks of the public writers and table builders: an InputError naming the function, the
argument, what it must be and what it got (instead of an AttributeError deep inside)."""

import os

import pandas as pd

from .._errors import InputError

__all__ = ["file_path", "kind_of"]


def _got(value):
    """``str 'grains.csv'``, ``DataFrame (3 rows)``, ``int 5``: what the caller passed, briefly."""
    name = type(value).__name__
    if isinstance(value, pd.DataFrame):
        return f"a DataFrame ({len(value)} rows)"
    if isinstance(value, (str, bytes, os.PathLike, int, float, bool)) or value is None:
        text = repr(os.fspath(value)) if isinstance(value, os.PathLike) else repr(value)
        return f"{name} {text[:60]}"
    return f"a {name}"


def _is_path(value):
    return isinstance(value, (str, os.PathLike)) and not isinstance(value, bytes)


def _looks_like_a_file(value):
    from pathlib import PurePath

    return isinstance(value, os.PathLike) or (isinstance(value, str) and (
        PurePath(value).suffix != "" or os.sep in value or "/" in value))


def file_path(fn, path, signature, other=None):
    """``path`` if it names a file (str or os.PathLike), else an InputError naming ``fn``; when the
    argument after it (``other``) is the path, the message says the two look swapped."""
    if _is_path(path):
        return path
    hint = (f"; the call is {fn}({signature}): were the arguments swapped?" if _is_path(other) else "")
    raise InputError(f"{fn}: argument path must be a file path (str or os.PathLike), got {_got(path)}{hint}")


def kind_of(fn, name, value, types, what, optional=False):
    """``value`` if it is one of ``types`` (or None when ``optional``), else an InputError saying
    ``fn: argument <name> must be <what>, got <what it is>``."""
    if (optional and value is None) or isinstance(value, types):
        return value
    hint = " (a file path: is it in the place of another argument?)" if _looks_like_a_file(value) else ""
    raise InputError(f"{fn}: argument {name} must be {what}{' or None' if optional else ''}, "
                     f"got {_got(value)}{hint}")
