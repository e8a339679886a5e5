"""What a LAMMPS run's log says about gravity, as :func:`granet.io.from_tables` options.

Shared by :func:`granet.io.iter_frames` and the command line (``granet analyze --log``): one rule
for both.
"""

import numpy as np

__all__ = ["lammps_gravity"]


def lammps_gravity(grains, dim, user_down=False, notes=None):
    """``from_tables`` options (``down``, ``gravity``) from the LAMMPS log facts a reader stored.

    ``grains.attrs["report"]["run"]`` (see :func:`granet.io._lammps_log.run_facts`):
    the ``fix gravity`` direction becomes ``down`` unless the user gave one
    (``user_down``), and its magnitude multiplies the masses into weights
    (LAMMPS applies ``mass * magnitude``). Units and walls are only noted.
    What was taken from where is appended to ``notes`` (a list) when given.
    """
    run = (grains.attrs.get("report") or {}).get("run") or {}
    log = (grains.attrs.get("report") or {}).get("log", "the log")
    say = notes.append if notes is not None else (lambda _t: None)
    out = {}
    if "units" in run:
        say(f"units: {run['units']} (from {log}); granet converts nothing")
    for ident, text in (run.get("walls") or {}).items():
        say(f"wall: fix {ident} {text} (from {log})")
    g = run.get("gravity")
    if not g:
        return out
    if "unknown" in g:
        say(f"gravity: not taken from the log: {g['unknown']}")
        return out
    vec = np.asarray(g["down"], float)
    if vec.size != dim:
        say(f"gravity: the log's {g['source']} is {vec.size}D, the packing {dim}D: not used")
        return out
    if user_down:
        say(f"gravity: down from --down; the log's {g['source']} not used for the direction")
    else:
        out["down"] = vec
        say(f"gravity: down = ({', '.join(f'{v:g}' for v in vec)}) from {g['source']} of {log}")
    if "mass" in grains.columns:
        out["gravity"] = float(g["magnitude"])
        say(f"weights: mass * {g['magnitude']:g} (the magnitude of {g['source']})")
    return out
