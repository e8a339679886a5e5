"""A generated corpus of malformed and edge-case inputs, and how to judge what granet did with each.

Every case is a :class:`Case`: a function that takes a fresh folder, writes
its input files there and runs one reader, API call or ``granet`` command,
and what must happen:

- ``"error"``: a :class:`granet.GranetError` of the given class whose
  message names every string of ``names`` (the file, the line, the column,
  the user's grain id or the argument);
- ``"ok"``: a valid result (possibly empty), no exception;
- ``"warn"``: a valid result and a :class:`granet.GranetWarning` naming ``names``.

A numpy/scipy ``RuntimeWarning`` reaching the caller (or printed by ``granet``)
is a bad outcome whatever the case expects.

:func:`judge` runs a case and returns one outcome: ``clear`` (the expected
error, well named), ``ok``, ``warned`` (good outcomes) or ``raw`` (an
exception that is not a GranetError, or a RuntimeWarning), ``silent`` (accepted although
malformed, or no warning), ``vague`` (a GranetError not naming what and
where), ``refused`` (a valid input refused) (bad outcomes).

The cases are built from a neutral description of a small packing (ids
deliberately not 0..N-1 and not in order) rendered in every format granet
reads, times every kind of defect, so new readers or defects add rows, not
code.
"""

import contextlib
import io
import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

import granet as gn

GOOD = ("clear", "ok", "warned")


@dataclass
class Case:
    name: str
    run: object
    expect: str = "error"
    exc: type = gn.GranetError
    names: tuple = ()
    check: object = None  # optional extra check of an accepted result: result -> None or raise
    tags: tuple = field(default_factory=tuple)
    known: str = ""  # a known bug (where it is): the case runs as a strict xfail until it is fixed


def judge(case, folder):
    """Run ``case`` in ``folder``; returns ``(outcome, detail)``."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            result = case.run(folder)
        except gn.GranetError as e:
            msg = str(e)
            if case.expect != "error":
                return "refused", f"{type(e).__name__}: {msg}"
            missing = [s for s in case.names if s.lower() not in msg.lower()]
            if not isinstance(e, case.exc) or missing:
                return "vague", f"{type(e).__name__}: {msg} (wanted {case.exc.__name__} naming {missing})"
            return "clear", msg
        except SystemExit as e:  # argparse usage errors exit 2 with a message
            return ("clear" if case.expect == "error" and e.code == 2 else "raw"), f"SystemExit {e.code}"
        except Exception as e:  # noqa: BLE001 - the point is to catch what escapes
            return "raw", f"{type(e).__name__}: {e}"
    ours = [w for w in caught if issubclass(w.category, gn.GranetWarning)]
    numpy = [w for w in caught if issubclass(w.category, RuntimeWarning)]
    if numpy:
        return "raw", f"a RuntimeWarning reached the caller: {numpy[0].message}"
    if isinstance(result, CliRun):
        return _judge_cli(case, result, ours)
    if case.expect == "error":
        return "silent", f"accepted: {_short(result)}"
    if case.check is not None:
        try:
            case.check(result)
        except AssertionError as e:
            return "silent", f"accepted, but wrong: {e}"
    if case.expect == "warn":
        text = " ".join(str(w.message) for w in ours)
        if not ours or any(s.lower() not in text.lower() for s in case.names):
            return "silent", f"no GranetWarning naming {case.names} (got {text!r})"
        return "warned", text
    return "ok", _short(result)


@dataclass
class CliRun:
    code: int
    err: str
    folder: Path
    out: str = ""


def cli(folder, argv):
    """Run ``granet`` in-process; returns a :class:`CliRun` (exit status and stderr)."""
    from granet.cli import main

    err, out = io.StringIO(), io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out), warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)  # one reaching the user: "internal error" (raw)
        try:
            code = main([str(a) for a in argv])
        except SystemExit as e:
            code = e.code if isinstance(e.code, int) else 2
    return CliRun(code, err.getvalue(), Path(folder), out.getvalue())


def _judge_cli(case, run, ours):
    text = run.err
    if "internal error" in text:
        return "raw", text.strip()
    if case.expect == "error":
        if run.code == 0:
            return "silent", f"exit 0: {text.strip()}"
        missing = [s for s in case.names if s.lower() not in text.lower()]
        if missing:
            return "vague", f"exit {run.code}: {text.strip()} (not naming {missing})"
        return "clear", text.strip()
    if run.code != 0:
        return "refused", f"exit {run.code}: {text.strip()}"
    if case.check is not None:
        try:
            case.check(run)
        except AssertionError as e:
            return "silent", f"exit 0, but: {e}"
    if case.expect == "warn":
        if not any(s.lower() in text.lower() for s in case.names):
            return "silent", f"no warning naming {case.names}: {text.strip()!r}"
        return "warned", text.strip()
    return "ok", text.strip()


def _short(result):
    if isinstance(result, pd.DataFrame):
        return f"DataFrame {result.shape}"
    if isinstance(result, tuple):
        return "(" + ", ".join(_short(r) for r in result) + ")"
    return type(result).__name__


# --------------------------------------------------------------------------------------------
# the neutral packing: three grains of a pyramid; ids 30, 10, 20 (not 0..N-1, not sorted)
# --------------------------------------------------------------------------------------------

H = 1.0 + 3 ** 0.5
BASE = [  # id, x, y, r
    ["30", "1.0", repr(H), "1.0"],
    ["10", "0.0", "1.0", "1.0"],
    ["20", "2.0", "1.0", "1.0"],
]
CBASE = [["30", "10", "1.0"], ["30", "20", "2.0"], ["10", "20", "0.5"]]  # i, j, fn


def _rows():
    return [list(r) for r in BASE]


# Defects of a grains table: name -> (edit(rows, header) -> (rows, header), expect, names).
# ``names`` may use {line} (file line of the bad row in a one-header-line CSV, data row 1 -> line 3)
# and {id} placeholders; renderers translate lines for their layout.
def _set(row, col, value):
    def edit(rows, header):
        rows[row][col] = value
        return rows, header
    return edit


def _extra_field(rows, header):
    rows[1].append("7.0")
    return rows, header


def _short_field(rows, header):
    rows[1] = rows[1][:-1]
    return rows, header


def _dup_id(rows, header):
    rows[2][0] = rows[1][0]
    return rows, header


GRAIN_DEFECTS = {
    # name: (edit, expect, what the message must name besides the file; "@" = the line of data row)
    "text-radius": (_set(1, 3, "abc"), "error", ("@", "abc")),
    "text-coordinate": (_set(1, 1, "1,5x"), "error", ("@",)),
    "nan-coordinate": (_set(1, 2, "nan"), "error", ("@",)),
    "inf-coordinate": (_set(1, 1, "inf"), "error", ("@",)),
    "negative-radius": (_set(1, 3, "-1.0"), "error", ("@", "10")),
    "zero-radius": (_set(1, 3, "0"), "error", ("@", "10")),
    "nan-radius": (_set(1, 3, "nan"), "error", ("@",)),
    "duplicate-id": (_dup_id, "error", ("@", "10")),
    "id-overflow": (_set(1, 0, "18446744073709551615"), "error", ("@", "18446744073709551615")),
    "id-overflow-by-one": (_set(1, 0, "9223372036854775808"), "error", ("@", "9223372036854775808")),
    "id-underflow": (_set(1, 0, "-9223372036854775809"), "error", ("@", "9223372036854775809")),
    "id-beyond-uint64": (_set(1, 0, "1" + "0" * 23), "error", ("@", "1" + "0" * 23)),
    "id-overflow-beside-float-id": (lambda rows, header: (rows[0].__setitem__(0, "30.0"),
                                                          rows[1].__setitem__(0, "-9223372036854775809"),
                                                          (rows, header))[-1],
                                    "error", ("@", "9223372036854775809")),
    "id-fraction": (_set(1, 0, "2.5"), "error", ("@", "2.5")),
    "id-exponent": (_set(1, 0, "1.23457e+06"), "error", ("@", "1.23457e+06")),
    "id-text": (_set(1, 0, "ten"), "error", ("@", "ten")),
    "id-nan": (_set(1, 0, "nan"), "error", ("@",)),
    "extra-field": (_extra_field, "error", ("@",)),
    "missing-field": (_short_field, "error", ("@",)),
    "overflow-coordinate": (_set(1, 2, "1e400"), "error", ("@",)),
    "blank-radius": (_set(1, 3, ""), "error", ("@",)),
    "negative-id": (_set(1, 0, "-10"), "ok", ()),
    "huge-id": (_set(1, 0, "9223372036854775807"), "ok", ()),
    "float-id": (_set(1, 0, "10.0"), "ok", ()),
}

CONTACT_DEFECTS = {
    "unknown-id": (lambda rows: (rows.__setitem__(0, ["30", "99", "1.0"]), rows)[1], "error", ("@", "99")),
    "self-contact": (lambda rows: (rows.__setitem__(0, ["30", "30", "1.0"]), rows)[1], "error", ("@", "30")),
    "duplicate-pair": (lambda rows: (rows.__setitem__(1, ["10", "30", "1.0"]), rows)[1], "error",
                       ("@", "10", "30")),
    "text-force": (lambda rows: (rows[0].__setitem__(2, "heavy"), rows)[1], "error", ("@", "heavy")),
    "inf-force": (lambda rows: (rows[0].__setitem__(2, "inf"), rows)[1], "error", ("@",)),
    "id-overflow": (lambda rows: (rows[0].__setitem__(1, "18446744073709551615"), rows)[1], "error",
                    ("@", "18446744073709551615")),
    "id-underflow": (lambda rows: (rows[0].__setitem__(1, "-9223372036854775809"), rows)[1], "error",
                     ("@", "9223372036854775809")),
    "id-beyond-uint64": (lambda rows: (rows[0].__setitem__(1, "1" + "0" * 23), rows)[1], "error",
                         ("@", "1" + "0" * 23)),
    "id-overflow-beside-float-id": (lambda rows: (rows[1].__setitem__(1, "20.0"),
                                                  rows[0].__setitem__(1, "-9223372036854775809"), rows)[-1],
                                    "error", ("@", "9223372036854775809")),
    "id-fraction": (lambda rows: (rows[0].__setitem__(1, "10.5"), rows)[1], "error", ("@", "10.5")),
    "extra-field": (lambda rows: (rows[0].append("5"), rows)[1], "error", ("@",)),
    "missing-field": (lambda rows: (rows.__setitem__(0, rows[0][:1]), rows)[1], "error", ("@",)),
}


# --------------------------------------------------------------------------------------------
# renderers: (rows, header) -> files; each returns (path to read, line of data row k)
# --------------------------------------------------------------------------------------------

def _csv(folder, rows, header, sep=",", name="grains.csv", head=True):
    lines = ([sep.join(header)] if head else []) + [sep.join(r) for r in rows]
    p = folder / name
    p.write_text("\n".join(lines) + "\n")
    return p, (lambda k: k + (2 if head else 1))


def _lammps(folder, rows, header, name="grains.dump"):
    body = [" ".join([*r[:3], "0", *r[3:]]) if len(r) >= 4 else " ".join(r) for r in rows]
    text = ("ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n%d\nITEM: BOX BOUNDS ff ff ff\n"
            "-10 10\n-10 10\n-0.5 0.5\nITEM: ATOMS id x y z radius\n" % len(rows)) + "\n".join(body) + "\n"
    p = folder / name
    p.write_text(text)
    return p, (lambda k: k + 10)


def _lammps_contacts(folder, rows, name="contacts.dump"):
    # the documented pattern: property/local patom1 patom2 + pair/local fx fy fz; fn goes to fy
    body = [" ".join([*r[:2], "0.0", *r[2:3], "0.0", *r[3:]] if len(r) >= 3 else r) for r in rows]
    text = ("ITEM: TIMESTEP\n0\nITEM: NUMBER OF ENTRIES\n%d\nITEM: BOX BOUNDS ff ff ff\n"
            "-10 10\n-10 10\n-0.5 0.5\nITEM: ENTRIES c_A[1] c_A[2] c_B[1] c_B[2] c_B[3]\n" % len(rows))
    text += "\n".join(body) + "\n"
    p = folder / name
    p.write_text(text)
    return p, (lambda k: k + 10)


def _pegs(folder, rows, header, name="particle_positions.txt"):
    body = [",".join(["1", *r[:4], "0", *r[4:]]) if len(r) >= 4 else ",".join(["1", *r]) for r in rows]
    p = folder / name
    p.write_text("\n".join(body) + "\n")
    return p, (lambda k: k + 1)


def _graphml(folder, rows, header, name="grains.graphml", edges=()):
    keys = "".join(f'<key id="{c}" for="node" attr.name="{c}" attr.type="double"/>' for c in ("x", "y", "r"))
    keys += '<key id="fn" for="edge" attr.name="fn" attr.type="double"/>'
    nodes = []
    for r in rows:
        data = "".join(f'<data key="{c}">{v}</data>' for c, v in zip(("x", "y", "r"), r[1:4]))
        nodes.append(f'<node id="{r[0]}">{data}</node>')
    es = "".join(f'<edge source="{a}" target="{b}"><data key="fn">{f}</data></edge>' for a, b, f in edges)
    text = ("<?xml version='1.0' encoding='utf-8'?>\n"
            '<graphml xmlns="http://graphml.graphdrawing.org/xmlns">' + keys +
            '<graph edgedefault="undirected">\n' + "\n".join(nodes) + "\n" + es + "</graph></graphml>\n")
    p = folder / name
    p.write_text(text)
    return p, (lambda k: None)


def _graphml_contacts(folder, rows, name="contacts.graphml"):
    edges = [(r[0], r[1], r[2] if len(r) > 2 else "") for r in rows]
    return _graphml(folder, _rows(), None, name=name, edges=edges)


def _parquet(folder, rows, header, name="grains.parquet"):
    cols = {h: [r[k] if k < len(r) else None for r in rows] for k, h in enumerate(header)}
    df = pd.DataFrame(cols)
    for h in header:  # numbers as numbers where they all parse, else keep the text (a mixed column)
        with contextlib.suppress(ValueError, TypeError, OverflowError):
            v = pd.to_numeric(df[h])
            df[h] = v
    p = folder / name
    df.to_parquet(p, index=False)
    return p, (lambda k: None)


GRAIN_RENDERERS = {
    "csv": lambda f, rows, h: _csv(f, rows, h),
    "tsv": lambda f, rows, h: _csv(f, rows, h, sep="\t", name="grains.tsv"),
    "whitespace": lambda f, rows, h: _csv(f, rows, h, sep=" ", name="grains.txt", head=False),
    "lammps": _lammps,
    "pegs": _pegs,
    "graphml": _graphml,
    "parquet": _parquet,
}

# ids a Parquet integer column (int64/uint64) cannot hold as written: the file would hold a float
PARQUET_CANNOT_HOLD = {"id-underflow", "id-beyond-uint64", "id-overflow-beside-float-id"}
# defects that do not exist in a format (its syntax cannot express them, or they mean something else)
NOT_IN = {
    "graphml": {"extra-field", "missing-field", "duplicate-id", "text-coordinate", "blank-radius"},
    "parquet": {"extra-field", "missing-field", "text-coordinate", "id-exponent", "overflow-coordinate",
                *PARQUET_CANNOT_HOLD},
    "pegs": set(),
}


def _read(fmt):
    return (lambda p: gn.io.read_grains(p, format=fmt)) if fmt in ("pegs",) else gn.io.read_grains


def grain_reader_cases():
    out = []
    for fmt, render in GRAIN_RENDERERS.items():
        for dname, (edit, expect, names) in GRAIN_DEFECTS.items():
            if dname in NOT_IN.get(fmt, ()):
                continue

            def run(folder, render=render, edit=edit, fmt=fmt, at={}):
                rows, header = edit(_rows(), ["id", "x", "y", "r"])
                path, line = render(folder, rows, header)
                at.update(path=path, line=line(1))
                return _read(fmt)(path)

            out.append(_with_names(Case(f"read-grains/{fmt}/{dname}", run, expect, gn.FormatError,
                                        names), run.__defaults__[-1]))
    return out


def _with_names(case, at):
    """Resolve ``@`` (the line of the bad row, where the format has lines) and add the file name."""
    base = case.run

    def wrapped(folder):
        try:
            return base(folder)
        finally:
            names = [Path(at["path"]).name]
            for s in case.names:
                if s == "@":
                    if at["line"] is not None:
                        names.append(f"line {at['line']}")
                else:
                    names.append(s)
            case.names = tuple(names)
    case.run = wrapped
    return case


def contact_reader_cases():
    out = []
    renderers = {
        "csv": lambda f, rows: _csv(f, rows, ["i", "j", "fn"], name="contacts.csv"),
        "tsv": lambda f, rows: _csv(f, rows, ["i", "j", "fn"], sep="\t", name="contacts.tsv"),
        "whitespace": lambda f, rows: _csv(f, rows, None, sep=" ", name="contacts.txt", head=False),
        "lammps": _lammps_contacts,
        "parquet": lambda f, rows: _parquet(f, rows, ["i", "j", "fn"], name="contacts.parquet"),
        "graphml": _graphml_contacts,
    }
    skip = {"parquet": {"extra-field", "missing-field", *PARQUET_CANNOT_HOLD},
            "graphml": {"extra-field", "missing-field", "text-force", "id-fraction", "duplicate-pair"}}
    for fmt, render in renderers.items():
        for dname, (edit, expect, names) in CONTACT_DEFECTS.items():
            if dname in skip.get(fmt, ()):
                continue
            def run(folder, render=render, edit=edit, dname=dname, at={}):
                grains, _ = _csv(folder, _rows(), ["id", "x", "y", "r"])
                cpath, line = render(folder, edit([list(r) for r in CBASE]))
                at.update(path=cpath, line=line(0 if dname != "duplicate-pair" else 1))
                return gn.io.from_tables(gn.io.read_grains(grains), gn.io.read_contacts(cpath))

            out.append(_with_names(Case(f"read-contacts/{fmt}/{dname}", run, expect, gn.FormatError,
                                        names), run.__defaults__[-1]))
    return out


# --------------------------------------------------------------------------------------------
# format-specific defects, written by hand
# --------------------------------------------------------------------------------------------

def _text(name, text, binary=False):
    def write(folder):
        p = folder / name
        (p.write_bytes if binary else p.write_text)(text)
        return p
    return write


def file_cases():
    cases = []

    def add(name, write, reader=gn.io.read_grains, expect="error", names=(), exc=gn.FormatError,
            check=None, **kw):
        def run(folder):
            p = write(folder)
            return reader(p, **kw)
        cases.append(Case(name, run, expect, exc, names, check))

    csv = "id,x,y,r\n30,1,2.7320508,1\n10,0,1,1\n20,2,1,1\n"
    add("file/csv/empty", _text("g.csv", ""), names=("g.csv", "empty"))
    add("file/csv/blank-lines-only", _text("g.csv", "\n\n  \n"), names=("g.csv", "empty"))
    add("file/csv/binary", _text("g.csv", bytes(range(256)) * 4, binary=True), names=("g.csv",))
    add("file/csv/duplicate-header", _text("g.csv", "id,x,y,r,r\n1,0,1,1,1\n"), names=("g.csv", "'r'", "line 1"))
    add("file/csv/header-only-grains", _text("g.csv", "id,x,y,r\n"), expect="warn",
        names=("g.csv", "no grain rows"), check=_empty_table("id", "x", "y", "r"))
    add("file/csv/header-only-grains-3d", _text("g.csv", "id,x,y,z,r\n"), expect="warn",
        names=("g.csv", "no grain rows"), check=_empty_table("id", "x", "y", "z", "r"))
    add("file/tsv/header-only-grains", _text("g.tsv", "id\tx\ty\tr\n"), expect="warn",
        names=("g.tsv", "no grain rows"), check=_empty_table("id", "x", "y", "r"))
    add("file/csv/header-only-contacts", _text("c.csv", "i,j,fn\n"), reader=gn.io.read_contacts,
        expect="warn", names=("c.csv", "no contact rows"), check=_empty_table("i", "j", "fn"))
    add("file/csv/no-radius", _text("g.csv", "id,x,y\n1,0,1\n"), names=("g.csv", "'r'"))
    add("file/csv/bom", _text("g.csv", "\ufeff" + csv), expect="ok",
        check=lambda df: _assert(df["id"].tolist() == [30, 10, 20], "ids read through a BOM"))
    add("file/csv/crlf", _text("g.csv", csv.replace("\n", "\r\n")), expect="ok",
        check=lambda df: _assert(df["id"].tolist() == [30, 10, 20], "CRLF line ends"))
    for v, want in (("", None), ("maybe", None), ("2", None)):
        add(f"file/csv/on-floor-{v or 'blank'}",
            _text("g.csv", f"id,x,y,r,on_floor\n30,1,2.7320508,1,0\n10,0,1,1,{v}\n20,2,1,1,1\n"),
            names=("g.csv", "line 3", "on_floor"))
    for v, flag in (("true", True), ("False", False), ("1", True), ("0", False), ("yes", True), ("no", False)):
        add(f"file/csv/on-floor-{v}",
            _text("g.csv", f"id,x,y,r,on_floor\n30,1,2.7320508,1,0\n10,0,1,1,{v}\n20,2,1,1,1\n"),
            expect="ok", check=lambda df, flag=flag: _assert(bool(df["on_floor"].iloc[1]) is flag,
                                                          f"on_floor read as {flag}"))
    add("file/csv/unknown-option", _text("g.csv", csv), names=("timestep",), exc=gn.InputError,
        timestep=5)
    add("file/csv/bad-columns-option", _text("g.csv", csv), names=("columns",), exc=gn.InputError,
        columns=["x"])
    add("file/missing", lambda f: f / "nope.csv", names=("nope.csv", "no such file"))
    add("file/directory", lambda f: f, names=("no such file",))
    add("file/csv/periods-text", _text("g.csv", "# granet periods: wide\n" + csv), names=("g.csv", "line 1"))
    # LAMMPS
    head = "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n3\nITEM: BOX BOUNDS ff ff ff\n-10 10\n-10 10\n-0.5 0.5\n"
    atoms = "ITEM: ATOMS id x y z radius\n30 1 2.7320508 0 1\n10 0 1 0 1\n20 2 1 0 1\n"
    add("file/lammps/bom", _text("g.dump", "\ufeff" + head + atoms), expect="ok",
        check=lambda df: _assert(df["id"].tolist() == [30, 10, 20], "a dump read through a BOM"))
    add("file/lammps/nan-column", _text("g.dump", head + atoms.replace("10 0 1 0 1", "10 nan 1 0 1")),
        names=("g.dump", "line 11", "nan"))
    add("file/lammps/truncated", _text("g.dump", head + atoms.rsplit("\n", 2)[0] + "\n"),
        names=("g.dump", "truncated"))
    add("file/lammps/count-text", _text("g.dump", head.replace("ATOMS\n3", "ATOMS\nthree") + atoms),
        names=("g.dump", "line 4"))
    add("file/lammps/bounds-text", _text("g.dump", head.replace("-10 10\n-10", "-10 ten\n-10") + atoms),
        names=("g.dump", "line 6"))
    add("file/lammps/no-radius", _text("g.dump", head + atoms.replace("radius", "q")),
        names=("g.dump", "radius"))
    add("file/lammps/unknown-timestep", _text("g.dump", head + atoms), names=("g.dump", "7"),
        exc=gn.GranetError, timestep=7)
    add("file/lammps/zero-atoms", _text("g.dump", head.replace("ATOMS\n3", "ATOMS\n0") +
                                        "ITEM: ATOMS id x y z radius\n"), expect="warn",
        names=("g.dump", "timestep 0", "no grain rows"), check=_empty_table("id", "x", "y", "r"))
    add("file/lammps/zero-entries", _text("c.dump", head.replace("ATOMS\n3", "ENTRIES\n0") +
                                          "ITEM: ENTRIES c_A[1] c_A[2] c_B[1] c_B[2] c_B[3]\n"),
        reader=gn.io.read_contacts, expect="warn", names=("c.dump", "timestep 0", "no contact rows"),
        check=_empty_table("i", "j"))
    # GraphML
    gm = ("<?xml version='1.0' encoding='utf-8'?>\n<graphml xmlns=\"http://graphml.graphdrawing.org/xmlns\">"
          '<key id="x" for="node" attr.name="x" attr.type="double"/>'
          '<key id="y" for="node" attr.name="y" attr.type="double"/>'
          '<key id="r" for="node" attr.name="r" attr.type="double"/>'
          '<graph edgedefault="undirected">\n{nodes}\n</graph></graphml>\n')

    def node(i, x, y, r):
        return f'<node id="{i}"><data key="x">{x}</data><data key="y">{y}</data><data key="r">{r}</data></node>'
    ok_nodes = [node(30, 1, H, 1), node(10, 0, 1, 1), node(20, 2, 1, 1)]
    add("file/graphml/duplicate-node", _text("g.graphml", gm.format(nodes="\n".join(ok_nodes + [node(10, 5, 5, 1)]))),
        names=("g.graphml", "10"))
    add("file/graphml/value-text", _text("g.graphml", gm.format(nodes="\n".join(
        [ok_nodes[0], node(10, 0, "one", 1), ok_nodes[2]]))), names=("g.graphml", "10"))
    add("file/graphml/node-without-x", _text("g.graphml", gm.format(nodes="\n".join(
        [ok_nodes[0], '<node id="10"><data key="y">1</data><data key="r">1</data></node>', ok_nodes[2]]))),
        names=("g.graphml", "node '10'", "'x'"))
    add("file/graphml/not-xml", _text("g.graphml", "<graphml><graph>"), names=("g.graphml",))
    add("file/graphml/dtd-bomb", _text("g.graphml", '<?xml version="1.0"?><!DOCTYPE l [<!ENTITY a "aaaa">]>'
                                       "<graphml>&a;</graphml>"), names=("g.graphml", "unsafe"))
    add("file/graphml/empty-graph", _text("g.graphml", gm.format(nodes="")), expect="warn",
        names=("g.graphml", "no grain rows"), check=_empty_table("id", "x", "y", "r"))
    for role, edge in (("target", '<edge source="30" target="99"/>'), ("source", '<edge source="99" target="10"/>')):
        for reader in (gn.io.read_grains, gn.io.read_contacts):
            add(f"file/graphml/edge-undeclared-{role}/{reader.__name__}",
                _text("g.graphml", gm.format(nodes="\n".join(ok_nodes) + '<edge source="30" target="10"/>' + edge)),
                reader=reader, names=("g.graphml", "edge 2", role, "'99'", "does not declare"))
    # PeGS
    add("file/pegs/wrong-columns", _text("particle_positions.txt", "1,2,3\n"), names=("particle_positions.txt", "line 1"))
    # RigidLibrary
    posvel = "1 2.7320508 0 0 0 0 2\n0 1 0 0 0 0 1\n2 1 0 0 0 0 1\n"

    def rigid(pos=posvel, init="0 0 0 1\n0 0 0 1\n0 0 0 1\n", params=None):
        def write(folder):
            (folder / "posinit.dat").write_text(init)
            if params is not None:
                (folder / "Parameters_final.dat").write_text(params)
            p = folder / "PosVel1.dat"
            p.write_text(pos)
            return p
        return write
    add("file/rigid/negative-radius", rigid(init="0 0 0 1\n0 0 0 -1\n0 0 0 1\n"), names=("posinit.dat", "line 2"))
    add("file/rigid/text-radius", rigid(init="0 0 0 1\n0 0 0 big\n0 0 0 1\n"), names=("posinit.dat", "line 2"))
    add("file/rigid/rows-mismatch", rigid(init="0 0 0 1\n"), names=("posinit.dat", "PosVel1.dat"))
    add("file/rigid/box-text", rigid(params="boxVec1x wide\nBCtype Periodic\n"),
        names=("Parameters_final.dat", "boxVec1x"))
    add("file/rigid/box-negative", rigid(params="boxVec1x -5\n"), names=("Parameters_final.dat", "boxVec1x"))
    add("file/rigid/box-ok", rigid(params="boxVec1x 10\n"), expect="ok",
        check=lambda df: _assert(df.attrs.get("periods") == [10.0], "period 10 read"))
    return cases


def _assert(cond, what):
    assert cond, what


def _empty_table(*columns):
    """The check of a file without rows: an empty table with (at least) these columns, ids int64."""
    def check(df):
        assert len(df) == 0, f"{len(df)} rows"
        assert set(columns) <= set(df.columns), f"columns {list(df.columns)}, wanted {columns}"
        for c in ("id", "i", "j"):
            if c in df.columns:
                assert df[c].dtype == np.int64, f"{c} is {df[c].dtype}"
    return check


# --------------------------------------------------------------------------------------------
# the Python API: arguments
# --------------------------------------------------------------------------------------------

def _pyr():
    return gn.Packing([[1.0, H], [0.0, 1.0], [2.0, 1.0]], 1.0, ids=[30, 10, 20])


def _grains_df():
    return pd.DataFrame({"id": [30, 10, 20], "x": [1.0, 0.0, 2.0], "y": [H, 1.0, 1.0], "r": 1.0})


def api_cases():
    cases = []

    def add(name, fn, expect="error", names=(), exc=gn.InputError, check=None):
        cases.append(Case(f"api/{name}", lambda folder, fn=fn: fn(), expect, exc, names, check))

    def T(**kw):
        pk = _pyr()
        return gn.transmission(pk, gn.contacts(pk), **kw)
    for bad in ("abc", 1.5, -1, [1, -2]):
        add(f"seed-{bad!r}", lambda bad=bad: T(rule="random", seed=bad), names=("seed",))
    add("seed-generator", lambda: T(rule="random", seed=np.random.default_rng(1)), expect="ok")
    for bad in (-1, 0, "abc", float("nan"), float("inf"), None):
        add(f"rule-dirichlet-{bad!r}", lambda bad=bad: T(rule=("dirichlet", bad)), names=("dirichlet",))
    add("rule-unknown", lambda: T(rule="magic"), names=("magic",))
    add("rule-tuple-long", lambda: T(rule=("dirichlet", 1, 2)), names=("dirichlet",))
    for bad in ("abc", -1.0, float("nan"), [1, 2]):
        add(f"contacts-tol-{bad!r}", lambda bad=bad: gn.contacts(_pyr(), tol=bad), names=("tol",))
    add("packing-none", lambda: gn.Packing(None, 1.0), names=("centres",))
    add("packing-text", lambda: gn.Packing("abc", 1.0), names=("centres",))
    add("packing-1d", lambda: gn.Packing([1.0, 2.0], 1.0), names=("centres",))
    add("packing-4d", lambda: gn.Packing([[1.0, 2.0, 3.0, 4.0]], 1.0), names=("centres",))
    add("packing-nan-centre", lambda: gn.Packing([[0.0, np.nan]], 1.0, ids=[7]), names=("centres", "7"))
    add("packing-radius-id", lambda: gn.Packing([[0, 1], [2, 1]], [1.0, -1.0], ids=[7, 9]),
        names=("radius", "9"))
    add("packing-weight-id", lambda: gn.Packing([[0, 1], [2, 1]], 1.0, weights=[1, -1], ids=[7, 9]),
        names=("weight", "9"))
    add("packing-nan-id", lambda: gn.Packing([[0, 1], [2, 1]], 1.0, ids=[7.0, np.nan]), names=("ids",))
    add("packing-dup-id", lambda: gn.Packing([[0, 1], [2, 1]], 1.0, ids=[7, 7]), names=("ids", "7"))
    add("packing-floor-nan", lambda: gn.Packing([[0, 1], [2, 1]], 1.0, floor=np.nan), names=("floor",))
    add("packing-floor-text", lambda: gn.Packing([[0, 1], [2, 1]], 1.0, floor="bottom"), names=("floor",))
    add("packing-floor-tol-nan", lambda: gn.Packing([[0, 1], [2, 1]], 1.0, floor_tol=np.nan),
        names=("floor_tol",))
    add("packing-floor-tol-negative", lambda: gn.Packing([[0, 1], [2, 1]], 1.0, floor_tol=-1),
        names=("floor_tol",))
    add("packing-on-floor-text", lambda: gn.Packing([[0, 1], [2, 1]], 1.0, on_floor=["maybe", "no"]),
        names=("on_floor", "maybe"))
    add("packing-on-floor-yes-no", lambda: gn.Packing([[0, 1], [2, 1]], 1.0, on_floor=["yes", "no"]),
        expect="ok", check=lambda pk: _assert(pk.on_floor.tolist() == [True, False], "yes/no read"))
    add("packing-on-floor-nan", lambda: gn.Packing([[0, 1], [2, 1]], 1.0, on_floor=[1.0, np.nan]),
        names=("on_floor",))
    add("packing-down-nan", lambda: gn.Packing([[0, 1], [2, 1]], 1.0, down=[0, np.nan]), names=("down",))
    add("packing-box-text", lambda: gn.Packing([[0, 1], [2, 1]], 1.0, box="wide"), names=("box",))
    add("contacts-overlap", lambda: gn.contacts(gn.Packing([[0, 1], [0.2, 1]], 1.0, ids=[7, 9])),
        expect="warn", names=("7", "9", "overlap"))
    add("from-tables-overlap", lambda: gn.io.from_tables(
        _grains_df().assign(x=[1.0, 0.0, 0.3]), pd.DataFrame({"i": [10], "j": [20]})), expect="warn",
        names=("10", "20", "overlap"))
    add("packing-empty", lambda: gn.Packing(np.zeros((0, 2)), 1.0), expect="ok")
    add("from-arrays-negative-n", lambda: gn.Transmission.from_arrays(-1, [], [], []), names=("n",))
    add("from-arrays-float-n", lambda: gn.Transmission.from_arrays(2.7, [1], [0], [1.0]), names=("2.7",))
    add("from-arrays-text-n", lambda: gn.Transmission.from_arrays("3", [1], [0], [1.0]), names=("n",))
    add("from-arrays-out-of-range", lambda: gn.Transmission.from_arrays(2, [5], [0], [1.0]), names=("5",))
    add("from-arrays-nan-q", lambda: gn.Transmission.from_arrays(2, [1], [0], [np.nan]), names=("fractions",))
    add("from-arrays-negative-q", lambda: gn.Transmission.from_arrays(2, [1], [0], [-0.5]), names=("fractions",))
    add("from-arrays-length", lambda: gn.Transmission.from_arrays(3, [1, 2], [0], [1.0]), names=("supporters",))
    add("from-tables-gravity-text", lambda: gn.io.from_tables(_grains_df().assign(mass=1.0), gravity="heavy"),
        names=("gravity",))
    add("from-tables-gravity-nan", lambda: gn.io.from_tables(_grains_df().assign(mass=1.0), gravity=np.nan),
        names=("gravity",))
    add("from-tables-gravity-negative", lambda: gn.io.from_tables(_grains_df().assign(mass=1.0), gravity=-1),
        names=("gravity",))
    add("from-tables-gravity-no-mass", lambda: gn.io.from_tables(_grains_df(), gravity=9.81), expect="warn",
        names=("gravity", "mass"))
    add("from-tables-not-frame", lambda: gn.io.from_tables([[1, 2, 3]]), names=("grains",))
    add("from-tables-images", lambda: gn.io.from_tables(_grains_df(), images="maybe"), names=("images",))
    add("from-tables-image-cos", lambda: gn.io.from_tables(_grains_df(), image_cos="x"), names=("image_cos",))
    add("from-tables-on-floor-text", lambda: gn.io.from_tables(_grains_df().assign(on_floor=["no", "maybe", "yes"])),
        names=("on_floor", "10", "maybe"))
    add("from-tables-nan-id", lambda: gn.io.from_tables(_grains_df().assign(id=[30.0, np.nan, 20.0])),
        names=("id",))
    add("from-tables-id-object-overflow",
        lambda: gn.io.from_tables(_grains_df().assign(id=[30, 10, 2 ** 64 - 1])), names=("18446744073709551615",))
    add("from-tables-empty", lambda: gn.io.from_tables(_grains_df().iloc[:0]), expect="ok")

    def prop(w0):
        pk = _pyr()
        return gn.propagate(gn.transmission(pk, gn.contacts(pk)), w0=w0)
    add("propagate-w0-negative", lambda: prop([1.0, -1.0, 1.0]), names=("w0", "10"))
    add("propagate-w0-nan", lambda: prop([1.0, np.nan, 1.0]), names=("w0",))
    add("propagate-w0-shape", lambda: prop([1.0, 1.0]), names=("w0",))
    add("propagate-load-negative", lambda: gn.propagate(T(), load=[0.0, -1.0, 0.0]), names=("load",))
    add("pressure-negative", lambda: gn.weights.pressure(_pyr(), -1.0), names=("total",))
    add("pressure-nan", lambda: gn.weights.pressure(_pyr(), np.nan), names=("total",))
    def cycle():
        pk = gn.Packing([[1.0, H], [0.0, 1.0], [2.0, 1.0]], 1.0, ids=[30, 10, 20], on_floor=[0, 0, 0])
        return gn.Transmission.from_arrays(3, [0, 1], [1, 0], [1.0, 1.0], packing=pk).levels
    add("cycle-names-ids", cycle, names=("30", "10"), exc=gn.CycleError)
    add("write-table-folder", lambda: _write_onto_folder(), names=("folder",))
    add("write-table-mixed-parquet", lambda: _write_mixed(), names=("mix", "parquet"))
    add("write-table-not-frame", lambda: gn.io.write_table("x.csv", [1, 2]), names=("DataFrame",))
    return cases


def _write_onto_folder():
    import tempfile
    d = Path(tempfile.mkdtemp())
    (d / "out.csv").mkdir()
    return gn.io.write_table(d / "out.csv", _grains_df())


def _write_mixed():
    import tempfile
    d = Path(tempfile.mkdtemp())
    return gn.io.write_table(d / "out.parquet", _grains_df().assign(mix=[1, "a", 2.5]))


# --------------------------------------------------------------------------------------------
# the command line (in-process) and degenerate-but-valid packings through `granet analyze`
# --------------------------------------------------------------------------------------------

def _grains_file(folder, rows, name="grains.csv", extra=""):
    p = folder / name
    p.write_text("id,x,y,r" + extra + "\n" + "".join(",".join(map(str, r)) + "\n" for r in rows))
    return p


def _report_says(*words):
    """The report folder is complete and report.html states every reason in ``words``."""
    def check(run):
        out = run.folder / "out"
        for f in ("report.html", "parameters.json", "grains.csv", "layers.parquet", "chains.csv",
                  "fits.csv"):
            assert (out / f).is_file(), f"the report folder lacks {f}"
        html = (out / "report.html").read_text(encoding="utf-8").lower()
        for w in words:
            assert w.lower() in html, f"report.html does not say {w!r}"
    return check


EMPTY = ("skipped (fits)", "skipped (chains)", "skipped (fragility)")
DEGENERATE = {
    # name: (grains rows, contacts text or None, words the report must contain)
    "zero-grains": ([], None, (*EMPTY, "no grains")),
    "one-grain": ([[5, 0.0, 1.0, 1.0]], None, (*EMPTY, "floor")),
    "one-layer-on-floor": ([[5, 0.0, 1.0, 1.0], [6, 2.0, 1.0, 1.0], [7, 4.0, 1.0, 1.0]], None,
                           (*EMPTY, "floor")),
    "all-one-height-no-floor": ([[5, 0.0, 1.0, 1.0], [6, 2.0, 1.0, 1.0]], "header", EMPTY),
    "header-only-contacts": ([[30, 1.0, H, 1.0], [10, 0.0, 1.0, 1.0], [20, 2.0, 1.0, 1.0]], "header",
                             (*EMPTY, "no contacts")),
    "pyramid": ([[30, 1.0, H, 1.0], [10, 0.0, 1.0, 1.0], [20, 2.0, 1.0, 1.0]], None,
                ("skipped (fits)", "skipped (chains)")),
}


def cli_cases():
    cases = []

    def add(name, argv, expect="error", names=(), check=None, setup=None, known=""):
        def run(folder):
            files = setup(folder) if setup else []
            args = [a.format(out=folder / "out") for a in argv]
            return cli(folder, [args[0], *files, *args[1:]])
        cases.append(Case(f"cli/{name}", run, expect, gn.GranetError, names, check, known=known))

    def pyramid(folder):
        return [_grains_file(folder, DEGENERATE["pyramid"][0])]
    fast = ["--n-boot", "0", "--no-fragility", "-q"]
    for flag, value, word in (("--load", "pressure:-1", "load"), ("--load", "pressure:nan", "load"),
                              ("--load", "point:inf", "load"), ("--load", "strip:5,1", "strip"),
                              ("--n-boot", "-1", "n-boot"), ("--rule", "dirichlet:-1", "dirichlet"),
                              ("--rule", "dirichlet:abc", "dirichlet"), ("--rule", "dirichlet:nan", "dirichlet"),
                              ("--rule", "magic", "magic"), ("--seed", "-3", "seed"),
                              ("--box", "0", "box"), ("--box", "nan", "box"), ("--frame", "5", "frame")):
        add(f"analyze{flag}={value}", ["analyze", flag, value, "-o", "{out}", "--n-boot", "0",
                                       "--no-fragility", "-q"] if flag != "--n-boot" else
            ["analyze", flag, value, "-o", "{out}", "--no-fragility", "-q"],
            names=(word,), setup=pyramid)
    add("analyze-missing-file", ["analyze", "nope.csv", "-o", "{out}", *fast], names=("nope.csv",))
    add("analyze-out-is-file", ["analyze", "-o", "{out}", *fast], names=("out",),
        setup=lambda f: (f.joinpath("out").write_text("x"), pyramid(f))[1])
    add("generate-negative-n", ["generate", "deposition", "-5", "-o", "{out}.csv"], names=())
    add("generate-bad-radii", ["generate", "deposition", "5", "--radii", "-1", "-o", "{out}.csv"],
        names=("radi",))
    add("convert-bad-ext", ["convert", "-o", "{out}.xyz"], names=("xyz",), setup=pyramid)
    for name, (rows, contacts, words) in DEGENERATE.items():
        def setup(folder, rows=rows, contacts=contacts):
            files = [_grains_file(folder, rows)]
            if contacts == "header":
                c = folder / "contacts.csv"
                c.write_text("i,j\n")
                files.append(c)
            return files
        add(f"analyze-degenerate/{name}", ["analyze", "-o", "{out}", "--n-boot", "0", "-q"], expect="ok",
            check=_report_says(*words), setup=setup)
    # files without rows: the command completes, says so (the reader's warning), writes whole outputs
    zero_atoms = ("ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n0\nITEM: BOX BOUNDS ff ff ff\n-10 10\n-10 10\n"
                  "-0.5 0.5\nITEM: ATOMS id x y z radius\n")

    def header_only(folder):
        return [_grains_file(folder, [])]

    def dump0(folder):
        (folder / "g.dump").write_text(zero_atoms)
        return [folder / "g.dump"]

    def says(text):
        def check(run):
            assert text in run.out, f"stdout {run.out!r} lacks {text!r}"
        return check

    def converted(run):
        out = run.folder / "out.csv"
        assert out.is_file() and out.read_text().splitlines()[-1] == "id,x,y,r", "the empty table written"
    for name, setup in (("header-only", header_only), ("zero-atoms", dump0)):
        add(f"info-{name}", ["info"], expect="warn", names=("no grain rows",), setup=setup,
            check=says("grains: 0 in 2D"))
        add(f"convert-{name}", ["convert", "-o", "{out}.csv"], expect="warn", names=("no grain rows",),
            setup=setup, check=converted)
        add(f"analyze-{name}", ["analyze", "-o", "{out}", "--n-boot", "0"], expect="warn",
            names=("no grain rows",), setup=setup, check=_report_says(*EMPTY, "no grains"))
    return cases


def all_cases():
    return grain_reader_cases() + contact_reader_cases() + file_cases() + api_cases() + cli_cases()
