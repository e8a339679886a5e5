"""What the columns of a LAMMPS dump mean, read from the run's log.lammps or input script.

A ``dump local`` or ``dump custom`` names its columns ``c_ID[k]`` / ``f_ID[k]``
after the computes and fixes that produced them. The ``compute``, ``fix``,
``pair_style``, ``dimension`` and ``dump`` commands of the run (echoed into
``log.lammps``, or in the input script) say what each column is; this module
maps them by the LAMMPS documentation of those styles:

- ``compute property/local``: the k-th attribute (``patom1``/``patom2`` are the
  atom ids of a pair);
- ``compute pair/local dist eng force fx fy fz pN``: ``force`` is the signed
  pair force (repulsive > 0), ``fx fy fz`` its components **on atom I** (for the
  granular pair styles the *normal* part only), ``pN`` the extra quantities of
  the pair style's ``single()``:

  - ``pair_style granular`` (12): p1-p3 tangential force on I, p4 its
    magnitude, p5-p7 rolling torque, p8 its magnitude, p9 twisting torque,
    p10-p12 ``x_I - x_J``;
  - ``gran/hooke``, ``gran/hooke/history``, ``gran/hertz/history`` (10): p1-p3
    tangential force on I, p4 its magnitude, p5-p7 relative normal velocity,
    p8-p10 relative tangential velocity;

- LIGGGHTS ``compute pair/gran/local``: its keywords (fixed column order);
- ``fix wall/gran ... contacts`` (and ``wall/gran/region``): per-atom array of
  8 columns: contact flag, force of the wall on the atom (3), contact point
  (3), radius.

The log also gives the run's ``units``, ``boundary``, the ``fix ... gravity``
acceleration (:func:`gravity_of`) and each dump's ``every`` and
``dump_modify thresh`` / ``sort`` options (a dump thresholded on a wall fix's
contact flag holds only atoms touching that wall).
"""

import re
from pathlib import Path

import numpy as np

from ..._errors import FormatError

__all__ = ["RunLog", "read_log", "find_log", "resolve_log", "run_meanings", "gravity_of", "run_facts",
           "flag_threshold", "PAIR_EXTRAS", "LIGGGHTS_KEYWORDS", "LIGGGHTS_DEFAULT"]

#: Documented ``single()`` extra quantities (``pair/local pN``) of the granular pair styles.
PAIR_EXTRAS = {
    "granular": ("ftx", "fty", "ftz", "ft_mag", "rollx", "rolly", "rollz", "roll_mag", "twist",
                 "dx", "dy", "dz"),
    "gran/hooke": ("ftx", "fty", "ftz", "ft_mag", "vnx", "vny", "vnz", "vtx", "vty", "vtz"),
}
for _s in ("gran/hooke/history", "gran/hertz/history"):
    PAIR_EXTRAS[_s] = PAIR_EXTRAS["gran/hooke"]

#: Columns of the per-atom array of ``fix wall/gran ... contacts``.
WALL_COLUMNS = ("flag", "fx", "fy", "fz", "cx", "cy", "cz", "radius")

#: LIGGGHTS ``compute pair/gran/local`` writes its keywords in this fixed order
#: whatever order the command gives them; (name, number of columns).
LIGGGHTS_KEYWORDS = (("pos", 6), ("vel", 6), ("id", 3), ("force", 3), ("force_normal", 3),
                     ("force_tangential", 3), ("torque", 3), ("history", None), ("contactArea", 1),
                     ("contactPoint", 3), ("delta", 1), ("heatFlux", 1))
LIGGGHTS_DEFAULT = ("pos", "vel", "id", "force", "torque", "history", "contactArea")

_PAIR_LOCAL = {"dist": "dist", "eng": "eng", "force": "force", "fx": "fx", "fy": "fy", "fz": "fz"}

_COMMANDS = ("compute", "fix", "unfix", "uncompute", "dump", "undump", "dimension", "pair_style",
             "pair_coeff", "units", "boundary", "dump_modify", "write_data", "read_data")


class RunLog:
    """The commands of one LAMMPS run that give dump columns their meaning.

    Attributes
    ----------
    path : Path
    dimension : int or None
    units, boundary : str or None
        The ``units`` style (``lj``, ``si``...) and the ``boundary`` flags.
    data_files : list of str
        The files of its ``write_data`` and ``read_data`` commands.
    dumps : list of dict
        One per ``dump`` command, in order: ``id``, ``style``, ``every``,
        ``file``, ``columns``, ``line``, ``thresh`` (list of ``(attribute,
        operator, value, line)`` of its ``dump_modify thresh``), ``sort``,
        and the state when it was issued: ``computes``, ``fixes`` (``{ID:
        (style, args, line)}``), ``pair_style`` (name, args), ``dimension``,
        ``units``.
    computes, fixes, pair_style
        The state at the end of the file.
    """

    def __init__(self, path):
        self.path = Path(path)
        self.dimension = None
        self.units = None
        self.boundary = None
        self.data_files = []
        self.pair_style = None
        self.computes = {}
        self.fixes = {}
        self.dumps = []

    def dump_for(self, path, columns):
        """The ``dump`` command that wrote ``path`` (by file name, else by identical columns)."""
        name = _base(Path(path).name)
        by_name = [d for d in self.dumps if _name_matches(_base(Path(d["file"]).name), name)]
        if by_name:
            return by_name[-1]
        by_cols = [d for d in self.dumps if d["columns"] == list(columns)]
        return by_cols[-1] if by_cols else None

    def writes_data(self, path):
        """Whether a ``write_data``/``read_data`` command names the file ``path`` (its base name)."""
        name = _base(Path(path).name)
        return any(_name_matches(_base(Path(f).name), name) for f in self.data_files)

    def state(self, dump=None):
        """(computes, fixes, pair_style, dimension) when ``dump`` was issued (default: at the end)."""
        if dump is None:
            return self.computes, self.fixes, self.pair_style, self.dimension
        return dump["computes"], dump["fixes"], dump["pair_style"], dump["dimension"]


def _base(name):
    for ext in (".gz", ".zst", ".bz2", ".xz"):
        if name.endswith(ext):
            return name[: -len(ext)]
    return name


def _name_matches(pattern, name):
    """LAMMPS dump file names may hold ``*`` (the timestep) and ``%`` (the processor)."""
    if "*" not in pattern and "%" not in pattern:
        return pattern == name
    rx = re.escape(pattern).replace(r"\*", r"\d+").replace("%", r"\d+")
    return re.fullmatch(rx, name) is not None


def _commands(path):
    """(line number, words) of the commands in a log or input script (comments, '&' joined)."""
    try:
        text = Path(path).read_text(errors="replace")
    except OSError as exc:
        raise FormatError(f"{str(path)!r}: cannot read the LAMMPS log/input ({exc})") from None
    out = []
    pending, start = "", None
    for k, raw in enumerate(text.splitlines(), 1):
        line = raw.split("#", 1)[0].rstrip()
        if pending:
            line = pending + " " + line.strip()
        elif line.strip():
            start = k
        if line.endswith("&"):
            pending = line[:-1]
            continue
        pending = ""
        words = line.split()
        if words and words[0] in _COMMANDS:
            out.append((start, words))
    return out


def read_log(path):
    """Parse a ``log.lammps`` (or LIGGGHTS log) or an input script into a :class:`RunLog`."""
    path = Path(path)
    if not path.is_file():
        raise FormatError(f"{str(path)!r}: no such LAMMPS log or input script")
    run = RunLog(path)
    for line, w in _commands(path):
        cmd = w[0]
        if cmd == "dimension" and len(w) > 1:
            try:
                run.dimension = int(w[1])
            except ValueError:
                raise FormatError(f"{str(path)!r} line {line}: dimension {w[1]!r} is not 2 or 3") from None
        elif cmd == "units" and len(w) > 1:
            run.units = w[1]
        elif cmd == "boundary" and len(w) > 1:
            run.boundary = " ".join(w[1:4])
        elif cmd in ("write_data", "read_data") and len(w) > 1:
            run.data_files.append(w[1])
        elif cmd == "dump_modify" and len(w) > 2:
            _dump_modify(run, w, line)
        elif cmd == "pair_style" and len(w) > 1:
            run.pair_style = (w[1], w[2:])
        elif cmd in ("compute", "fix") and len(w) >= 4:
            table = run.computes if cmd == "compute" else run.fixes
            table[w[1]] = (w[3], w[4:], line)
        elif cmd in ("uncompute", "unfix") and len(w) >= 2:
            (run.computes if cmd == "uncompute" else run.fixes).pop(w[1], None)
        elif cmd == "dump" and len(w) >= 6:
            run.dumps.append({"id": w[1], "style": w[3], "every": w[4], "file": w[5], "columns": w[6:],
                              "line": line, "text": " ".join(w[:6]), "thresh": [], "sort": None,
                              "computes": dict(run.computes), "fixes": dict(run.fixes),
                              "pair_style": run.pair_style, "dimension": run.dimension,
                              "units": run.units})
    return run


_THRESH_OPS = ("<", "<=", ">", ">=", "==", "!=", "|^")


def _dump_modify(run, w, line):
    """``dump_modify ID thresh ATTR OP VALUE`` / ``thresh none`` / ``sort ...`` of the last dump ``ID``."""
    dump = next((d for d in reversed(run.dumps) if d["id"] == w[1]), None)
    if dump is None:
        return
    k = 2
    while k < len(w):
        if w[k] == "thresh" and k + 1 < len(w) and w[k + 1] == "none":
            dump["thresh"] = []
            k += 2
        elif w[k] == "thresh" and k + 3 < len(w) and w[k + 2] in _THRESH_OPS:
            dump["thresh"].append((w[k + 1], w[k + 2], w[k + 3], line))
            k += 4
        elif w[k] == "sort" and k + 1 < len(w):
            dump["sort"] = w[k + 1]
            k += 2
        else:
            k += 1


def _passes(op, x, value):
    return {"<": x < value, "<=": x <= value, ">": x > value, ">=": x >= value, "==": x == value,
            "!=": x != value}.get(op, False)


def flag_threshold(dump, ident):
    """The ``dump_modify thresh`` of ``dump`` that keeps exactly the atoms touching wall fix ``ident``.

    A contact flag ``f_ID[1]`` is 1 for an atom touching the wall and 0 for
    the others; a threshold on it that keeps 1 and drops 0 (``> 0.5``,
    ``== 1``, ``!= 0``, ...) makes every dumped row a wall contact. Returns
    the text ``"dump_modify <dump> thresh f_ID[1] > 0.5 (line N)"`` or None.
    """
    if dump is None:
        return None
    for attr, op, value, line in dump.get("thresh", []):
        if attr != f"f_{ident}[1]":
            continue
        try:
            v = float(value)
        except ValueError:
            continue
        if _passes(op, 1.0, v) and not _passes(op, 0.0, v):
            return f"dump_modify {dump['id']} thresh {attr} {op} {value} (line {line})"
    return None


def _number(text):
    try:
        return float(text)
    except (TypeError, ValueError):
        return None


def gravity_of(fixes, dim):
    """The gravity of a run's ``fix ID group gravity MAG style args``: a dict or None.

    Directions by the LAMMPS documentation (and ``FixGravity::set_acceleration``):
    ``vector x y z`` normalised (in 2D its x, y only); ``spherical phi theta``
    (degrees): 3D ``(sin θ cos φ, sin θ sin φ, cos θ)``, 2D ``(sin θ, cos θ)``;
    ``chute angle``: ``spherical 0 (180 - angle)``. A negative magnitude
    reverses the direction. Returns ``{"magnitude", "down" (unit vector, one
    component per axis), "source" (the fix and its line)}``, or
    ``{"unknown": why}`` when a value is a variable (``v_name``), the style is
    another (``gradient``) or two gravity fixes differ; None without one.
    """
    found = [(ident, f) for ident, f in fixes.items() if f[0] == "gravity"]
    if not found:
        return None
    dim = dim or 3
    outs = []
    for ident, (style, args, line) in found:
        src = f"fix {ident} gravity {' '.join(args)} (line {line})"
        mag = _number(args[0]) if args else None
        kind = args[1] if len(args) > 1 else None
        vals = [_number(a) for a in args[2:]]
        need = {"vector": 3, "spherical": 2, "chute": 1}.get(kind)
        if mag is None or need is None or len(vals) < need or any(v is None for v in vals[:need]):
            return {"unknown": f"{src}: granet reads a numeric magnitude and the vector, spherical or "
                               "chute style, not variables; pass --down (and gravity=) yourself",
                    "source": src}
        if kind == "vector":
            d = np.array(vals[:dim], float)
        else:
            phi, theta = (0.0, 180.0 - vals[0]) if kind == "chute" else vals[:2]
            p, t = np.radians(phi), np.radians(theta)
            d = (np.array([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)]) if dim == 3
                 else np.array([np.sin(t), np.cos(t)]))
        n = float(np.linalg.norm(d))
        if not n > 0:
            return {"unknown": f"{src}: the direction is the zero vector in {dim}D", "source": src}
        d = d / n * (1.0 if mag >= 0 else -1.0)
        d[np.abs(d) < 1e-15] = 0.0
        outs.append({"magnitude": abs(mag), "down": d, "source": src})
    if len(outs) > 1 and any(abs(o["magnitude"] - outs[0]["magnitude"]) > 0 or
                             not np.allclose(o["down"], outs[0]["down"]) for o in outs[1:]):
        return {"unknown": "the run has several gravity fixes that differ (" +
                           "; ".join(o["source"] for o in outs) + "); pass --down yourself",
                "source": "; ".join(o["source"] for o in outs)}
    return outs[0]


def run_facts(run, dump=None):
    """What a run's log says about units, gravity and walls, for ``attrs["report"]["run"]``.

    ``{"units": ..., "boundary": ..., "gravity": {...} (see :func:`gravity_of`),
    "walls": {fix ID: "wall/gran ... yplane 0.0 NULL (line N)"}}``; missing
    entries are left out.
    """
    computes, fixes, pair, dim = run.state(dump)
    out = {}
    units = dump.get("units") if dump is not None else run.units
    if units or run.units:
        out["units"] = units or run.units
    if run.boundary:
        out["boundary"] = run.boundary
    g = gravity_of(fixes, dim)
    if g is not None:
        out["gravity"] = g
    walls = {}
    for ident, (style, args, line) in fixes.items():
        if style.startswith("wall"):
            geo = [a for a in args if re.fullmatch(r"[xyz]plane|[xyz]cylinder|region", a)]
            k = args.index(geo[0]) if geo else None
            walls[ident] = f"{style} " + (" ".join(args[k:k + 3]) if k is not None else "") + f" (line {line})"
    if walls:
        out["walls"] = walls
    return out


def find_log(dump_path):
    """``log.lammps`` (or ``log.liggghts``) beside a dump file, or None."""
    folder = Path(dump_path).parent
    for name in ("log.lammps", "log.liggghts"):
        p = folder / name
        if p.is_file():
            return p
    return None


def _ref(col):
    """``c_ID[k]`` -> ('c', ID, k); ``f_ID`` -> ('f', ID, None); other names -> None."""
    m = re.fullmatch(r"([cf])_([^\[\]]+)(?:\[(\d+)\])?", col)
    if not m:
        return None
    return m.group(1), m.group(2), None if m.group(3) is None else int(m.group(3))


def _strip_keywords(args, keywords):
    """Arguments up to the first optional keyword (``cutoff``, ``reduce``...)."""
    out = []
    for a in args:
        if a in keywords:
            break
        out.append(a)
    return out


def column_meanings(columns, computes, fixes, pair_style):
    """``{column: (source, meaning)}`` for the ``c_``/``f_`` columns the run's commands explain.

    ``source`` names the command (``"compute pf pair/local"``); ``meaning`` is
    one of ``patom1``, ``patom2``, ``dist``, ``eng``, ``force``, ``fx``,
    ``fy``, ``fz``, the pair style extras of :data:`PAIR_EXTRAS`, LIGGGHTS
    ``pair/gran/local`` parts (``liggghts:<keyword>:<k>``), the wall columns
    ``wall:<fix ID>:<part>`` or ``unknown:...`` (a style granet does not read).
    """
    out = {}
    pair = pair_style[0] if pair_style else None
    if pair in ("hybrid", "hybrid/overlay", "hybrid/scaled"):
        pair = "hybrid"
    ligg = {}
    for col in columns:
        ref = _ref(col)
        if ref is None:
            continue
        kind, ident, k = ref
        table = computes if kind == "c" else fixes
        if ident not in table:
            continue
        style, args, _ = table[ident]
        source = f"{'compute' if kind == 'c' else 'fix'} {ident} {style}"
        if kind == "c" and style == "property/local":
            attrs = _strip_keywords(args, ("cutoff",))
            meaning = _nth(attrs, k)
        elif kind == "c" and style == "pair/local":
            attrs = _strip_keywords(args, ("cutoff",))
            word = _nth(attrs, k)
            if word is None:
                meaning = None
            elif word in _PAIR_LOCAL:
                meaning = _PAIR_LOCAL[word]
            elif re.fullmatch(r"p\d+", word):
                extras = PAIR_EXTRAS.get(pair)
                n = int(word[1:])
                if extras is None:
                    meaning = f"unknown:{word} of pair_style {pair}"
                elif not 1 <= n <= len(extras):
                    meaning = f"unknown:{word} (pair_style {pair} has {len(extras)} extras)"
                else:
                    meaning = extras[n - 1]
            else:
                meaning = f"unknown:{word}"
        elif kind == "c" and style == "pair/gran/local":
            if ident not in ligg:
                ligg[ident] = _liggghts_parts(args, [c for c in columns if _ref(c)[:2] == ("c", ident)
                                                     if _ref(c)])
            meaning = ligg[ident].get(k)
        elif kind == "f" and style in ("wall/gran", "wall/gran/region") and "contacts" in args:
            meaning = None if k is None or not 1 <= k <= 8 else f"wall:{ident}:{WALL_COLUMNS[k - 1]}"
        else:
            meaning = f"unknown:{style}"
        if meaning is not None:
            out[col] = (source, meaning)
    return out


def _nth(items, k):
    if k is None:
        return items[0] if len(items) == 1 else None
    return items[k - 1] if 1 <= k <= len(items) else None


def _liggghts_parts(args, cols):
    """Column number -> ``liggghts:<keyword>:<part>`` for a pair/gran/local compute."""
    keys = set(a for a in args if a in {k for k, _ in LIGGGHTS_KEYWORDS}) or set(LIGGGHTS_DEFAULT)
    fixed = sum(n for kw, n in LIGGGHTS_KEYWORDS if kw in keys and n is not None)
    hist = max(len(cols) - fixed, 0) if "history" in keys else 0
    out, pos = {}, 1
    for kw, n in LIGGGHTS_KEYWORDS:
        if kw not in keys:
            continue
        for part in range(hist if n is None else n):
            out[pos] = f"liggghts:{kw}:{part}"
            pos += 1
    return out


def pair_has_friction(pair_style, coeffs=()):
    """Whether the run's granular pair style has a tangential (friction) force."""
    if pair_style is None:
        return False
    name, args = pair_style
    if name.startswith("gran/"):
        try:
            return float(args[4]) != 0.0  # Kn Kt gamma_n gamma_t xmu dampflag
        except (IndexError, ValueError):
            return True
    return name == "granular"


#: Contact meanings granet uses, and the normal-form column each goes to.
_AXES = "xyz"


def local_spec(meanings, dim):
    """Normal-form spec ``{name: [(sign, column), ...]}`` of a dump local from its column meanings.

    Returns ``(spec, unused, notes)``: the columns granet reads (summed with
    signs: the pair force on atom I is turned into the force *by i on j*),
    the documented columns granet does not need, and remarks for the report.
    """
    by = {}
    for col, (source, meaning) in meanings.items():
        by.setdefault(meaning, []).append(col)
    spec, notes, unused = {}, [], {}
    for key, meaning in (("i", "patom1"), ("j", "patom2")):
        if meaning in by:
            spec[key] = [(1.0, by[meaning][0])]
    axes = _AXES[:dim] if dim else _AXES
    normal = {a: by.get("f" + a, []) for a in _AXES}
    tang = {a: by.get("ft" + a, []) for a in _AXES}
    if any(normal[a] for a in axes) or any(tang[a] for a in axes):
        for a in axes:
            parts = [(-1.0, c) for c in normal[a] + tang[a]]
            if parts:
                spec["f" + a] = parts
    for a in _AXES:
        if by.get("d" + a):  # x_I - x_J: the branch vector from i to j is its negative
            spec["b" + a] = [(-1.0, by["d" + a][0])]
    if "force" in by:
        spec["fn"] = [(1.0, by["force"][0])]
    if "dist" in by:
        spec["dist"] = [(1.0, by["dist"][0])]
    used = {c for parts in spec.values() for _, c in parts}
    for col, (source, meaning) in meanings.items():
        if col in used:
            continue
        if dim == 2 and meaning in ("fz", "ftz", "dz"):
            notes.append(f"{col} ({meaning}) is the z part of a 2D run: not used")
        elif not meaning.startswith("wall:"):
            unused[col] = f"{source}: {meaning}"
    return spec, unused, notes


def wall_spec(meanings, dim):
    """``{fix ID: {part: column}}`` of the ``fix wall/gran ... contacts`` columns present."""
    out = {}
    for col, (source, meaning) in meanings.items():
        if meaning.startswith("wall:"):
            _, ident, part = meaning.split(":")
            out.setdefault(ident, {})[part] = col
    return out


def floor_axis(fix_args, dim):
    """For a plane wall fix, ``("lo" | "hi" | "both", value...)`` along the vertical (last) axis, else None."""
    plane = "xyz"[dim - 1] + "plane"
    if plane not in fix_args:
        return None
    k = fix_args.index(plane)
    lo, hi = (fix_args[k + 1:k + 3] + ["NULL", "NULL"])[:2]
    if lo != "NULL" and hi != "NULL":
        return "both"
    return "lo" if lo != "NULL" else "hi"


def resolve_log(path, log, cols):
    """(RunLog or None, the dump command or None, report notes) for a dump file."""
    if log is None or log is False:
        return None, None, {}
    explicit = not (isinstance(log, str) and log == "auto")
    where_ = Path(log) if explicit else find_log(path)
    if where_ is None:
        return None, None, {}
    run = read_log(where_)
    dump = run.dump_for(path, cols)
    if dump is None and not explicit:
        return None, None, {"log_ignored": f"{str(where_)!r} has no dump command writing "
                                           f"{Path(path).name!r} or these columns"}
    rep = {"log": str(where_)}
    if dump is not None:
        rep["dump_command"] = f"{dump['text']} ... (line {dump['line']} of {where_.name})"
    return run, dump, rep


def run_meanings(run, dump, cols):
    computes, fixes, pair, dimension = run.state(dump)
    return column_meanings(cols, computes, fixes, pair), dimension, pair
