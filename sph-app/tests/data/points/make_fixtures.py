"""Writes the VTK point files that sph-app/tests/vtk_points.rs reads back.

Each file holds the same 12 points: a 4 x 3 lattice of spacing 0.1 at z = 0, corner (0.05, 0.05),
written by VTK itself (the `vtk` Python package) in each of its encodings, so the reader is checked
against the files ParaView and VTK users actually have. Run from this folder:
    python3 make_fixtures.py
"""
import vtk

points = vtk.vtkPoints()
points.SetDataTypeToDouble()
for j in range(3):
    for i in range(4):
        points.InsertNextPoint(0.05 + 0.1 * i, 0.05 + 0.1 * j, 0.0)


def polydata(float32=False):
    pts = points
    if float32:
        pts = vtk.vtkPoints()
        pts.SetDataTypeToFloat()
        pts.DeepCopy(points)
    pd = vtk.vtkPolyData()
    pd.SetPoints(pts)
    rho = vtk.vtkDoubleArray()
    rho.SetName("rho")
    for k in range(points.GetNumberOfPoints()):
        rho.InsertNextValue(1000.0 + k)
    pd.GetPointData().AddArray(rho)
    return pd


def xml(writer, name, data, mode, encode=False, zlib=False, header64=False):
    writer.SetFileName(name)
    writer.SetInputData(data)
    {"ascii": writer.SetDataModeToAscii, "binary": writer.SetDataModeToBinary,
     "appended": writer.SetDataModeToAppended}[mode]()
    writer.SetEncodeAppendedData(1 if encode else 0)
    if zlib:
        writer.SetCompressorTypeToZLib()
    else:
        writer.SetCompressorTypeToNone()
    if header64:
        writer.SetHeaderTypeToUInt64()
    else:
        writer.SetHeaderTypeToUInt32()
    assert writer.Write() == 1, name


xml(vtk.vtkXMLPolyDataWriter(), "ascii.vtp", polydata(), "ascii")
xml(vtk.vtkXMLPolyDataWriter(), "binary.vtp", polydata(True), "binary")
xml(vtk.vtkXMLPolyDataWriter(), "binary_zlib.vtp", polydata(), "binary", zlib=True, header64=True)
xml(vtk.vtkXMLPolyDataWriter(), "appended_raw_zlib.vtp", polydata(), "appended", zlib=True)
xml(vtk.vtkXMLPolyDataWriter(), "appended_base64.vtp", polydata(True), "appended", encode=True, header64=True)
xml(vtk.vtkXMLPolyDataWriter(), "appended_base64_zlib.vtp", polydata(), "appended", encode=True, zlib=True)

grid = vtk.vtkUnstructuredGrid()
grid.SetPoints(points)
xml(vtk.vtkXMLUnstructuredGridWriter(), "appended_raw.vtu", grid, "appended", header64=True)

for name, binary in (("legacy_ascii.vtk", False), ("legacy_binary.vtk", True)):
    w = vtk.vtkPolyDataWriter()
    w.SetFileName(name)
    w.SetInputData(polydata())
    if binary:
        w.SetFileTypeToBinary()
    else:
        w.SetFileTypeToASCII()
    assert w.Write() == 1, name
