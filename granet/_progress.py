"""Progress bars: on a terminal only, with one switch (private).

Whether a function draws its tqdm bar (on stderr), in this order:

1. its ``progress=True`` or ``progress=False`` argument (the command line's
   ``--progress on/off``, and ``-q``);
2. else the environment variable ``GRANET_PROGRESS``: ``1`` draws every bar,
   ``0`` none (also ``on/off``, ``true/false``, ``yes/no``);
3. else (``progress=None``, the default everywhere, and ``--progress auto``):
   only when stderr is a terminal, so that pipes, log files and notebooks get no
   ``\\r`` lines; a function that counts grains draws its bar from
   :data:`AUTO_MIN_GRAINS` grains on (a small packing is done before a bar says
   anything).
"""

import os
import sys

from ._errors import InputError

ENV = "GRANET_PROGRESS"
#: In automatic mode, bars of computations over grains are drawn from this many grains on.
AUTO_MIN_GRAINS = 100_000
_ON, _OFF = ("1", "on", "true", "yes"), ("0", "off", "false", "no")


def wanted(progress=None, grains=None):
    """Whether to draw a bar: ``progress`` if it is not None, else ``GRANET_PROGRESS``, else
    whether stderr is a terminal (and ``grains`` >= :data:`AUTO_MIN_GRAINS` when given)."""
    if progress is not None:
        return bool(progress)
    env = os.environ.get(ENV, "").strip().lower()
    if env in _ON:
        return True
    if env in _OFF:
        return False
    if env:
        raise InputError(f"the environment variable {ENV} must be 1 (progress bars) or 0 (none), "
                         f"got {os.environ[ENV]!r}")
    if grains is not None and grains < AUTO_MIN_GRAINS:
        return False
    return terminal()


def terminal(stream=None):
    """Whether ``stream`` (default: the current ``sys.stderr``) is a terminal."""
    stream = sys.stderr if stream is None else stream
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError, OSError):  # no isatty, or a closed stream
        return False


def bar(progress=None, grains=None, **kwargs):
    """A tqdm bar (``tqdm.auto``, loaded on first use), disabled unless :func:`wanted`."""
    from tqdm.auto import tqdm

    return tqdm(disable=not wanted(progress, grains), **kwargs)


def from_cli(quiet, choice="auto"):
    """The ``progress`` argument meant by the command line's ``-q`` and ``--progress
    auto/on/off``: False, True or None (automatic)."""
    if quiet or choice == "off":
        return False
    return True if choice == "on" else None
