"""VTK XML files (``.vtp`` PolyData, ``.vtu`` UnstructuredGrid): grains as points, contacts as lines.

Image-analysis pipelines of X-ray tomography (and DEM post-processors) write
grain centres as points with per-point data (radius, labels …) and contacts
as two-point line cells with per-cell data; ParaView reads and writes the
same. granet reads and writes these files through Kitware's own ``vtk``
Python package (the optional extra ``granet[vtk]``, ``pip install
"granet[vtk]"``). It was chosen over ``meshio``, which has no reader for
PolyData (``.vtp``) at all, and over ``pyvista``, a convenience layer on top
of the same ``vtk`` wheels that would add dependencies and nothing granet
needs: ``vtk`` reads every encoding of the XML formats (ASCII, inline or
appended, raw or base64, zlib/lz4/lzma compressed) and installs from PyPI
as a binary wheel.
"""

from pathlib import Path

import numpy as np
import pandas as pd

from .._errors import FormatError, InputError
from ._common import atomic_path
from .tables._csv import CONTACT_ALIASES, GRAIN_ALIASES
from .tables._meta import from_json, meta_of, to_json
from .tables._normal import check_contacts, check_grains

__all__ = ["read_vtk_grains", "read_vtk_contacts", "write_vtp"]

_VECTORS = {"force": "f", "f": "f", "normal": "n", "n": "n", "branch": "b", "b": "b",
            "contact_point": "c", "contact": "c", "c": "c"}
_VECTOR_NAMES = {"f": "force", "n": "normal", "b": "branch", "c": "contact_point"}
#: Point array of the periodic images ``write_vtp`` adds (index of the grain imaged; -1: a grain).
_IMAGE = "granet_image_of"
#: Cell array of the contact lines: 0 whole, 1 and 2 the halves of one split at a periodic side.
_SEGMENT = "granet_segment"


def _vtk():
    try:
        from vtkmodules import vtkCommonCore, vtkCommonDataModel, vtkIOXML
        from vtkmodules.util import numpy_support
    except ImportError:
        raise InputError("reading and writing VTK files needs the optional extra: "
                         "pip install 'granet[vtk]'") from None
    return vtkCommonCore, vtkCommonDataModel, vtkIOXML, numpy_support


class _Errors:
    def __init__(self):
        self.messages = []

    def __call__(self, obj, event, *args):
        self.messages.append(event)


def _load(path):
    """The dataset of a .vtp/.vtu file (the kind read from the file's own header)."""
    core, _, xml, _ = _vtk()
    path = Path(path)
    if not path.is_file():
        raise FormatError(f"{str(path)!r}: no such file")
    with open(path, "rb") as fh:
        head = fh.read(1024)
    if b'type="PolyData"' in head:
        reader = xml.vtkXMLPolyDataReader()
    elif b'type="UnstructuredGrid"' in head:
        reader = xml.vtkXMLUnstructuredGridReader()
    else:
        raise FormatError(f"{str(path)!r}: not a VTK XML PolyData (.vtp) or UnstructuredGrid (.vtu) file")
    errors = _Errors()
    reader.AddObserver("ErrorEvent", errors)
    reader.SetFileName(str(path))
    log, window = core.vtkLogger, core.vtkOutputWindow.GetInstance()
    cutoff = log.GetCurrentVerbosityCutoff()
    text = core.vtkStringOutputWindow()
    try:  # VTK's messages become the FormatError below instead of lines on stderr
        log.SetStderrVerbosity(log.VERBOSITY_OFF)
        core.vtkOutputWindow.SetInstance(text)
        reader.Update()
    finally:
        core.vtkOutputWindow.SetInstance(window)
        log.SetStderrVerbosity(cutoff)
    out = reader.GetOutput()
    if errors.messages or out is None:
        why = [ln.strip() for ln in text.GetOutput().splitlines() if "(0x" in ln]
        detail = why[0].split(": ", 1)[-1] if why else "corrupt or truncated data"
        raise FormatError(f"{str(path)!r}: VTK could not read the file ({detail})")
    return out


def _arrays(data, n):
    """``{name: ndarray}`` of a vtkPointData/vtkCellData holding ``n`` tuples."""
    _, _, _, ns = _vtk()
    out = {}
    for k in range(data.GetNumberOfArrays()):
        arr = data.GetAbstractArray(k)
        name = arr.GetName() or f"array{k}"
        if not hasattr(arr, "GetNumberOfComponents") or data.GetArray(k) is None:
            continue  # string arrays: not numbers
        v = ns.vtk_to_numpy(data.GetArray(k))
        if len(v) == n:
            out[name] = v
    return out


def _find(arrays, names):
    low = {k.lower(): k for k in arrays}
    for a in names:
        if a in low:
            return low[a]
    return None


def _points(ds):
    _, _, _, ns = _vtk()
    pts = ds.GetPoints()
    if pts is None or ds.GetNumberOfPoints() == 0:
        return np.zeros((0, 3))
    return ns.vtk_to_numpy(pts.GetData()).astype(np.float64)


def _grain_ids(arrays, n, id_base):
    name = _find({k: v for k, v in arrays.items() if v.ndim == 1}, GRAIN_ALIASES["id"] + ("ids", "globalids"))
    if name is None:
        return np.arange(n, dtype=np.int64) + int(id_base), None
    return arrays[name], name


def read_vtk_grains(path, radius="auto", dim="auto", id_base=0):
    """Grains from the points of a ``.vtp``/``.vtu`` file.

    Parameters
    ----------
    radius : "auto" or str
        Point-data array holding the radius. ``"auto"``: an array named
        ``r``/``radius``/``rad`` (case-insensitive), else one named
        ``d``/``diameter``/``diam`` (halved); otherwise the error lists the
        arrays. A name picks that scalar array (a diameter array is not
        halved then: name it ``diameter`` or give radii).
    dim : {"auto", 2, 3}
        ``"auto"``: 2 when every point has z = 0 exactly, else 3 (the choice is
        in ``attrs["report"]["dim"]``).
    id_base : int
        Ids when there is no ``id`` array: point number + ``id_base``.

    Returns
    -------
    DataFrame
        ``id, x, y [, z], r`` and every other one-component point array
        under its own name (multi-component ``name`` arrays as
        ``name_0 …``).
    """
    ds = _load(path)
    x = _points(ds)
    arrays = _arrays(ds.GetPointData(), len(x))
    real = _real_points(arrays, len(x))
    x = x[real]
    n = len(x)
    arrays = {k: v[real] for k, v in arrays.items()}
    ids, id_name = _grain_ids(arrays, n, id_base)
    scal = {k: v for k, v in arrays.items() if v.ndim == 1}
    if radius == "auto":
        rname = _find(scal, GRAIN_ALIASES["r"])
        dname = None if rname is not None else _find(scal, GRAIN_ALIASES["diameter"])
        if rname is None and dname is None:
            raise FormatError(f"{str(path)!r}: no radius among the point arrays {sorted(arrays)}; pass "
                              "radius='<array name>'")
        r = arrays[rname] if rname is not None else arrays[dname] / 2.0
        used = rname or dname
    else:
        if radius not in scal:
            raise FormatError(f"{str(path)!r}: no one-component point array {radius!r}; it has {sorted(arrays)}")
        r, used = scal[radius], radius
    if dim == "auto":
        dim = 2 if n and np.all(x[:, 2] == 0) else 3
    if dim not in (2, 3):
        raise InputError(f"dim must be 'auto', 2 or 3, got {dim!r}")
    cols = {"id": ids, "x": x[:, 0], "y": x[:, 1]}
    if dim == 3:
        cols["z"] = x[:, 2]
    cols["r"] = np.asarray(r, dtype=np.float64)
    for k, v in arrays.items():
        if k in (id_name, used) or k in cols:
            continue
        if v.ndim == 1:
            cols[k] = v
        else:
            for c in range(v.shape[1]):
                cols[f"{k}_{c}"] = v[:, c]
    g = pd.DataFrame(cols)
    g.attrs = {"source": str(path), "report": {"format": "VTK XML", "points": n, "dim": dim,
                                               "radius": used, "id": id_name or f"point number + {id_base}"},
               **_field_meta(ds, path, "grain")}
    return check_grains(g)


def _real_points(arrays, n):
    """Mask of the grain points (not the periodic images that ``write_vtp`` adds); drops the marker."""
    img = arrays.pop(_IMAGE, None)
    return np.ones(n, bool) if img is None else np.asarray(img) < 0


def _field_string(ds, name):
    arr = ds.GetFieldData().GetAbstractArray(name) if ds.GetFieldData() is not None else None
    if arr is None or arr.GetNumberOfValues() == 0 or not hasattr(arr, "GetValue"):
        return None
    return str(arr.GetValue(0))


def _field_meta(ds, path, kind):
    """``attrs`` recorded by :func:`write_vtp` in the field data: periods and metadata."""
    out = {}
    where = repr(str(path))
    if kind == "grain":
        per = _field_string(ds, "granet_periods")
        if per:
            try:
                out["periods"] = [float(v) for v in per.split()]
            except ValueError:
                raise FormatError(f"{where}: field data granet_periods is not numbers ({per!r})") from None
    text = _field_string(ds, f"granet_{kind}_meta")
    if text:
        out.update(from_json(text, f"{where} (field data granet_{kind}_meta)"))
    return out


def _line_cells(ds, path):
    """(first point, second point, cell index) of the two-point line cells (vectorised)."""
    core, dm, _, ns = _vtk()
    if isinstance(ds, dm.vtkPolyData):
        lines = ds.GetLines()
        offset = ds.GetNumberOfVerts()  # cell data order: verts, lines, polys, strips
    else:
        lines = ds.GetCells()
        offset = 0
    if lines is None or lines.GetNumberOfCells() == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0, np.int64)
    off = ns.vtk_to_numpy(lines.GetOffsetsArray()).astype(np.int64)
    conn = ns.vtk_to_numpy(lines.GetConnectivityArray()).astype(np.int64)
    size = np.diff(off)
    cell = np.arange(len(size), dtype=np.int64)
    if not isinstance(ds, dm.vtkPolyData):
        ver = (core.vtkVersion.GetVTKMajorVersion(), core.vtkVersion.GetVTKMinorVersion())
        # GetCellTypes() returns the array from VTK 9.6 (GetCellTypesArray is deprecated there);
        # before, GetCellTypes is the deprecated vtkCellTypes filler: choose by version, not by try
        types = ns.vtk_to_numpy(ds.GetCellTypes() if ver >= (9, 6) else ds.GetCellTypesArray())
        is_line = np.isin(types, (3, 4))  # VTK_LINE, VTK_POLY_LINE
        cell, size, start = cell[is_line], size[is_line], off[:-1][is_line]
    else:
        start = off[:-1]
    long = size != 2
    if long.any():
        k = int(cell[np.flatnonzero(long)[0]])
        raise FormatError(f"{str(path)!r}: line cell {k} has {int(size[long][0])} points; a contact is a "
                          "line between two grain centres")
    return conn[start], conn[start + 1], cell + offset


def read_vtk_contacts(path, id_base=0):
    """Contacts from the two-point line cells of a ``.vtp``/``.vtu`` file.

    ``i``, ``j`` are the grain ids of the two points (the ``id`` point array,
    else point number + ``id_base``, as :func:`read_vtk_grains`). Cell arrays
    become columns: one-component ones by the header aliases of
    :data:`granet.io.CONTACT_ALIASES` (``fn``, ``ft`` …) or their own name;
    three-component ``force``/``normal``/``branch``/``contact_point``
    arrays become ``fx fy [fz]``, ``nx ny [nz]``, ``bx …``, ``cx …`` (z
    dropped when every point has z = 0).
    """
    ds = _load(path)
    x = _points(ds)
    parrays = _arrays(ds.GetPointData(), len(x))
    img = parrays.get(_IMAGE)
    real = _real_points(parrays, len(x))
    grain = np.cumsum(real) - 1
    if img is not None:  # an image point stands for the grain it images
        grain = np.where(real, grain, np.asarray(img, np.int64))
    n = int(real.sum())
    ids, _ = _grain_ids({k: v[real] for k, v in parrays.items()}, n, id_base)
    a, b, cell = _line_cells(ds, path)
    cdata = _arrays(ds.GetCellData(), ds.GetNumberOfCells())
    seg = cdata.pop(_SEGMENT, None)
    if seg is not None:  # the second half of a contact split at a periodic side: the first says it all
        first = np.asarray(seg)[cell] != 2
        a, b, cell = a[first], b[first], cell[first]
    a, b = grain[a], grain[b]
    x = x[real]
    cols = {"i": ids[a], "j": ids[b]}
    flat = n and np.all(x[:, 2] == 0)
    for name, v in cdata.items():
        v = v[cell]
        low = name.lower()
        if v.ndim == 2 and low in _VECTORS and v.shape[1] in (2, 3):
            pre = _VECTORS[low]
            for c, ax in enumerate("xyz"[: (2 if flat else v.shape[1])]):
                cols[pre + ax] = v[:, c]
        elif v.ndim == 1:
            alias = next((k for k, al in CONTACT_ALIASES.items() if low in al), None)
            cols[alias if alias and alias not in cols else name] = v
        else:
            for c in range(v.shape[1]):
                cols[f"{name}_{c}"] = v[:, c]
    c = pd.DataFrame(cols)
    attrs = {"source": str(path), "report": {"format": "VTK XML", "lines": int(len(a))},
             **_field_meta(ds, path, "contact")}
    walls = _field_string(ds, "granet_wall_rows")
    if walls:
        from .graphml import _with_wall_rows

        c = _with_wall_rows(c, walls, repr(str(path)))
    c.attrs = attrs
    return check_contacts(c)


def _vtk_array(ns, core, name, v):
    v = np.ascontiguousarray(v)
    if v.dtype.kind == "b":
        v = v.astype(np.uint8)
    elif v.dtype.kind not in "iuf":
        return None
    arr = ns.numpy_to_vtk(v, deep=True)
    arr.SetName(str(name))
    return arr


def _split_at_sides(xyz, a, b, periods):
    """Lines of the contacts ``a``-``b``, those across a periodic side split in two.

    A contact whose minimum-image branch vector d differs from ``x_b - x_a`` becomes the lines
    ``a`` -> image of b at ``x_a + d`` and image of a at ``x_b - d`` -> ``b``. Returns the line
    ends, the contact row of each line, the segment marks (None when nothing is split) and the
    images (grain index, position).
    """
    none = (np.zeros(0, np.int64), np.zeros((0, 3)))
    m = len(a)
    if not periods or m == 0:
        return a, b, np.arange(m), None, none
    per = np.full(3, np.inf)
    per[:len(periods)] = np.asarray(periods, np.float64)
    raw = xyz[b] - xyz[a]
    d = raw.copy()
    wrap = np.isfinite(per)
    d[:, wrap] -= per[wrap] * np.round(d[:, wrap] / per[wrap])
    cross = np.flatnonzero(np.any(d != raw, axis=1))
    if cross.size == 0:
        return a, b, np.arange(m), None, none
    n = len(xyz)
    k = cross.size
    img_b = n + np.arange(k)          # image of b beside a
    img_a = n + k + np.arange(k)      # image of a beside b
    a2, b2 = a.copy(), b.copy()
    b2[cross] = img_b
    ends_a = np.concatenate([a2, img_a])
    ends_b = np.concatenate([b2, b[cross]])
    rows = np.concatenate([np.arange(m), cross])
    seg = np.zeros(m + k, np.int64)
    seg[cross] = 1
    seg[m:] = 2
    grains = np.concatenate([b[cross], a[cross]])
    where = np.vstack([xyz[a[cross]] + d[cross], xyz[b[cross]] - d[cross]])
    return ends_a, ends_b, rows, seg, (grains, where)


def _add_field_data(core, poly, gattrs, contacts, walls):
    """Periods, metadata and wall rows as field data (strings) of the dataset."""
    from .graphml import _wall_json

    def put(name, text):
        arr = core.vtkStringArray()
        arr.SetName(name)
        arr.InsertNextValue(text)
        poly.GetFieldData().AddArray(arr)

    if gattrs.get("periods"):
        put("granet_periods", " ".join(repr(float(v)) for v in gattrs["periods"]))
    if meta_of(gattrs):
        put("granet_grain_meta", to_json(meta_of(gattrs)))
    if contacts is not None and meta_of(contacts.attrs):
        put("granet_contact_meta", to_json(meta_of(contacts.attrs)))
    if walls is not None and len(walls):
        put("granet_wall_rows", _wall_json(walls))


def write_vtp(path, grains, contacts=None):
    """Write grains (points) and contacts or transmission edges (lines) as a ``.vtp`` for ParaView.

    The file is VTK XML PolyData with appended, base64-encoded,
    zlib-compressed data, written atomically.

    Parameters
    ----------
    path : path
    grains : DataFrame
        ``id, x, y [, z], r`` (a normal-form grains table or
        :func:`granet.io.grain_results`); every numeric or boolean column
        becomes a point array under its own name (z = 0 in 2D).
    contacts : DataFrame, optional
        Rows with ``i``, ``j`` grain ids (a contacts table,
        :func:`granet.io.contact_results` or
        :func:`granet.io.transmission_table`); each becomes a line cell and
        every other numeric column a cell array; ``fx fy [fz]``, ``nx ny
        [nz]``, ``bx …``, ``cx …`` become three-component ``force``,
        ``normal``, ``branch``, ``contact_point`` arrays. Wall rows (``j =
        -1``) join no second point and are left out.

    Returns
    -------
    Path

    Examples
    --------
    >>> import granet as gn, pandas as pd, tempfile, os
    >>> grains = pd.DataFrame({"id": [1, 2], "x": [0.0, 2.0], "y": [1.0, 1.0], "r": 1.0})
    >>> contacts = pd.DataFrame({"i": [1], "j": [2], "fn": [0.5]})
    >>> path = gn.io.write_vtp(os.path.join(tempfile.mkdtemp(), "pk.vtp"), grains, contacts)
    >>> gn.io.read_contacts(path).values.tolist()
    [[1.0, 2.0, 0.5]]
    """
    from ._args import file_path, kind_of

    file_path("write_vtp", path, "path, grains, contacts=None", grains)
    kind_of("write_vtp", "grains", grains, pd.DataFrame, "a grains DataFrame (granet.io.to_tables)")
    kind_of("write_vtp", "contacts", contacts, pd.DataFrame, "a contacts DataFrame", optional=True)
    core, dm, xml, ns = _vtk()
    g = check_grains(grains)
    walls = None
    n = len(g)
    xyz = np.zeros((n, 3))
    for k, ax in enumerate("xyz"):
        if ax in g.columns:
            xyz[:, k] = g[ax].to_numpy(np.float64)
    poly = dm.vtkPolyData()
    pts = core.vtkPoints()
    pts.SetData(ns.numpy_to_vtk(xyz, deep=True))
    poly.SetPoints(pts)
    for col in g.columns:
        if col in ("x", "y", "z"):
            continue
        arr = _vtk_array(ns, core, col, g[col].to_numpy())
        if arr is not None:
            poly.GetPointData().AddArray(arr)
    if contacts is not None:
        c = contacts
        if "wall" in c.columns or ("j" in c.columns and (c["j"] == -1).any()):
            wall = (c["j"] == -1).to_numpy().copy()
            if "wall" in c.columns:
                wall |= (c["wall"].notna() & (c["wall"].astype(str) != "")).to_numpy()
            walls = c[wall]
            c = c[~wall]
        miss = [k for k in ("i", "j") if k not in c.columns]
        if miss:
            raise InputError(f"contacts lack column(s) {miss}")
        index = pd.Index(g["id"].to_numpy())
        a = index.get_indexer(c["i"].to_numpy())
        b = index.get_indexer(c["j"].to_numpy())
        bad = (a < 0) | (b < 0)
        if bad.any():
            k = int(np.flatnonzero(bad)[0])
            raise InputError(f"contact row {c.index[k]} refers to grain {c['i'].iloc[k]} or "
                             f"{c['j'].iloc[k]}, not in the grains table")
        a, b, rows, seg, images = _split_at_sides(xyz, a, b, g.attrs.get("periods"))
        if len(images[0]):  # image points: copies of the grains they image, marked
            xyz = np.vstack([xyz, images[1]])
            pts.SetData(ns.numpy_to_vtk(xyz, deep=True))
            pd_ = poly.GetPointData()
            for k in range(pd_.GetNumberOfArrays()):
                old = ns.vtk_to_numpy(pd_.GetArray(k))
                arr = _vtk_array(ns, core, pd_.GetArray(k).GetName(), np.concatenate([old, old[images[0]]]))
                pd_.AddArray(arr)  # replaces the array of that name
            mark = np.concatenate([np.full(n, -1, np.int64), images[0]])
            pd_.AddArray(_vtk_array(ns, core, _IMAGE, mark))
        c = c.iloc[rows]
        cells = dm.vtkCellArray()
        offsets = np.arange(0, 2 * len(a) + 1, 2, dtype=np.int64)
        conn = np.column_stack([a, b]).ravel().astype(np.int64)
        cells.SetData(ns.numpy_to_vtkIdTypeArray(offsets, deep=True),
                      ns.numpy_to_vtkIdTypeArray(conn, deep=True))
        poly.SetLines(cells)
        if seg is not None:
            poly.GetCellData().AddArray(_vtk_array(ns, core, _SEGMENT, seg))
        done = {"i", "j", "wall"}
        vectors = {}
        for pre, name in _VECTOR_NAMES.items():
            comps = [pre + ax for ax in "xyz" if pre + ax in c.columns]
            if len(comps) >= 2 and comps[:2] == [pre + "x", pre + "y"]:
                vectors[pre + "x"] = (name, comps)
        for col in c.columns:  # in column order (a vector at its x component): read back in that order
            if col in done:
                continue
            if col in vectors:
                name, comps = vectors[col]
                v = np.zeros((len(c), 3))
                for k, comp in enumerate(comps):
                    v[:, k] = c[comp].to_numpy(np.float64)
                poly.GetCellData().AddArray(_vtk_array(ns, core, name, v))
                done.update(comps)
                continue
            arr = _vtk_array(ns, core, col, c[col].to_numpy())
            if arr is not None:
                poly.GetCellData().AddArray(arr)
    _add_field_data(core, poly, g.attrs, contacts, walls)
    path = Path(path)
    with atomic_path(path) as tmp:
        w = xml.vtkXMLPolyDataWriter()
        w.SetFileName(str(tmp))
        w.SetInputData(poly)
        w.SetDataModeToAppended()
        w.EncodeAppendedDataOn()
        w.SetCompressorTypeToZLib()
        if w.Write() != 1:
            raise InputError(f"VTK could not write {str(path)!r}")
    return path
