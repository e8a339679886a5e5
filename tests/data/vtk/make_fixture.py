"""How tomography_contacts.vtp was made (run from the repository root; needs vtk)."""
# writes tests/data/vtk/tomography_contacts.vtp with vtk itself (not granet): appended, base64, zlib
import numpy as np
from vtkmodules import vtkCommonCore as core, vtkCommonDataModel as dm, vtkIOXML as xml
from vtkmodules.util import numpy_support as ns
centres = np.array([[0.0, 0.0, 1.0], [2.0, 0.0, 1.0], [1.0, 1.7320508, 1.0], [1.0, 0.57735027, 2.6329932]])
poly = dm.vtkPolyData()
pts = core.vtkPoints(); pts.SetData(ns.numpy_to_vtk(centres, deep=True)); poly.SetPoints(pts)
for name, v in (("Label", np.array([11, 12, 13, 14], np.int32)), ("Radius", np.array([1.0, 1.0, 1.0, 1.0])),
                ("Volume", 4 / 3 * np.pi * np.ones(4))):
    a = ns.numpy_to_vtk(v, deep=True); a.SetName(name); poly.GetPointData().AddArray(a)
cells = dm.vtkCellArray()
pairs = np.array([[3, 0], [3, 1], [3, 2], [0, 1]], np.int64)
cells.SetData(ns.numpy_to_vtkIdTypeArray(np.arange(0, 9, 2, dtype=np.int64), deep=True),
              ns.numpy_to_vtkIdTypeArray(pairs.ravel(), deep=True))
poly.SetLines(cells)
area = ns.numpy_to_vtk(np.array([0.1, 0.2, 0.3, 0.05]), deep=True); area.SetName("ContactArea")
poly.GetCellData().AddArray(area)
w = xml.vtkXMLPolyDataWriter(); w.SetFileName("tests/data/vtk/tomography_contacts.vtp"); w.SetInputData(poly)
w.SetDataModeToAppended(); w.EncodeAppendedDataOn(); w.SetCompressorTypeToZLib(); assert w.Write() == 1
