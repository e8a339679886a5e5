"""Plain DEM contact lists with normals and forces: the RigidLibrary layout (Henkes' 2D DEM).

Files of one snapshot (whitespace separated, no header, row = particle index from 0):

- ``PosVel<t>.dat``: ``x, y, angle, dx, dy, dangle, z``;
- ``posinit.dat``: ``x0, y0, angle0, radius``;
- ``Contact<t>.dat``: ``i, j, nx, ny, fullmobi, fn, ft1, ft2`` with the unit
  normal from ``i`` to ``j`` and the tangential force ``ft1 + ft2``;
- ``Parameters_final.dat`` (optional): ``boxVec1x`` (box length) and ``BCtype``.

The box is periodic; with ``BCtype Periodic_Edwards`` (Lees-Edwards shear)
contacts across the sheared boundary join images shifted along x, which the
stored normals describe correctly and minimum-image distances do not; see
``images=`` in :func:`granet.io.from_tables`.
"""

from pathlib import Path

import numpy as np
import pandas as pd

from .._errors import FormatError
from ._common import fail, line_of, read_delimited, to_numeric
from .tables._normal import check_contacts, check_grains

__all__ = ["read_rigidlibrary_grains", "read_rigidlibrary_contacts", "rigidlibrary_parameters"]


def rigidlibrary_parameters(path):
    """The ``name value`` pairs of a RigidLibrary ``Parameters_final.dat`` as a dict of str."""
    out = {}
    with open(path, errors="replace") as fh:
        for raw in fh:
            parts = raw.split(None, 1)
            if len(parts) == 2:
                out[parts[0]] = parts[1].strip()
    return out


def _columns(path, n, names):
    df = read_delimited(path, delimiter=r"\s+", header=False)
    if df.shape[1] < n:
        fail(f"expected at least {n} columns ({', '.join(names)}), found {df.shape[1]}", path,
             df.attrs["line_offset"])
    return df


def read_rigidlibrary_grains(path, radii=None, parameters=None):
    """Grains of a RigidLibrary snapshot.

    Parameters
    ----------
    path : path
        ``PosVel<t>.dat`` (positions in columns 0, 1; contact number in 6).
    radii : path, optional
        The file whose 4th column holds the radii; default ``posinit.dat``
        beside ``path``.
    parameters : path, optional
        ``Parameters_final.dat``; default beside ``path`` if present. Its
        ``boxVec1x`` becomes ``attrs["periods"]`` (periodic x) and
        ``BCtype`` is kept in ``attrs["bc"]``.

    Returns
    -------
    DataFrame
        ``id`` (the row index, from 0), ``x``, ``y``, ``r``, ``z_dem`` (the
        simulation's contact number when present).
    """
    path = Path(path)
    pos = _columns(path, 2, ["x", "y"])
    rpath = Path(radii) if radii is not None else path.with_name("posinit.dat")
    if not rpath.is_file():
        raise FormatError(f"{str(rpath)!r}: no such file (the radii of {str(path)!r}; pass radii=)")
    rad = _columns(rpath, 4, ["x0", "y0", "angle0", "radius"])
    if len(rad) != len(pos):
        raise FormatError(f"{str(rpath)!r} has {len(rad)} rows but {str(path)!r} has {len(pos)} particles")
    r = to_numeric(rad, rad.columns[3], "radius")
    if np.any(~(r > 0)):  # named in the radii file, not the positions file
        k = int(np.flatnonzero(~(r > 0))[0])
        fail(f"radius of grain {k} must be > 0, got {r[k]}", rpath, line_of(rad, rad.index[k]))
    out = pd.DataFrame({"id": np.arange(len(pos), dtype=np.int64),
                        "x": to_numeric(pos, pos.columns[0], "x"),
                        "y": to_numeric(pos, pos.columns[1], "y"),
                        "r": r}, index=pos.index)
    if pos.shape[1] >= 7:
        out["z_dem"] = to_numeric(pos, pos.columns[6], "contact number", integer=True)
    out.attrs = dict(pos.attrs)
    ppath = Path(parameters) if parameters is not None else path.with_name("Parameters_final.dat")
    if ppath.is_file():
        par = rigidlibrary_parameters(ppath)
        if "boxVec1x" in par:
            try:
                L = float(par["boxVec1x"])
            except ValueError:
                L = np.nan
            if not (np.isfinite(L) and L > 0):
                raise FormatError(f"{str(ppath)!r}: boxVec1x (the periodic box length) must be a "
                                  f"number > 0, got {par['boxVec1x']!r}")
            out.attrs["periods"] = [L]
        if "BCtype" in par:
            out.attrs["bc"] = par["BCtype"]
    return check_grains(out)


def read_rigidlibrary_contacts(path):
    """Contacts of a RigidLibrary ``Contact<t>.dat``: ``i, j, nx, ny, fullmobi, fn, ft, ft1, ft2``.

    ``ft = ft1 + ft2`` as RigidLibrary's reader takes it; the parts are kept
    (in Henkes' data ``ft1`` alone obeys Coulomb, ``|ft1| = mu fn`` exactly
    where ``fullmobi = 1``; ``ft2`` is a small extra term). Ids are the
    0-based particle rows of the positions file.
    """
    df = _columns(path, 8, ["i", "j", "nx", "ny", "fullmobi", "fn", "ft1", "ft2"])
    c = df.columns
    out = pd.DataFrame({
        "i": to_numeric(df, c[0], "grain i", integer=True),
        "j": to_numeric(df, c[1], "grain j", integer=True),
        "nx": to_numeric(df, c[2], "normal x"), "ny": to_numeric(df, c[3], "normal y"),
        "fullmobi": to_numeric(df, c[4], "mobilisation flag", integer=True),
        "fn": to_numeric(df, c[5], "normal force"),
        "ft": to_numeric(df, c[6], "tangential force") + to_numeric(df, c[7], "tangential force"),
        "ft1": to_numeric(df, c[6], "tangential force"), "ft2": to_numeric(df, c[7], "tangential force"),
    }, index=df.index)
    out.attrs = dict(df.attrs)
    return check_contacts(out)
