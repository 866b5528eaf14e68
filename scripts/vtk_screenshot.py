#!/usr/bin/env python3
"""One frame of a `run --vtk` series drawn by VTK, as ParaView would show it: the bodies coloured by
their displacement, the colliding points red, stage 4's points blue, the probe translucent yellow.
Debian's VTK draws through X: run it under xvfb-run on a machine without a display.

    xvfb-run -a /usr/bin/python3 scripts/vtk_screenshot.py DIR/series.pvd --frame 15 \
        --scene scenes/fig6_kidney_probe.json --out shot.png
"""
import argparse
import json
import xml.etree.ElementTree as ET
from pathlib import Path

import vtkmodules.all as vtk
from vtkmodules.util.numpy_support import numpy_to_vtk, vtk_to_numpy

ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
ap.add_argument("pvd")
ap.add_argument("--frame", type=int, default=-1, help="frame index (default: the last)")
ap.add_argument("--scene", help="the scene file, for its camera")
ap.add_argument("--size", default="1280x720")
ap.add_argument("--out", default="shot.png")
args = ap.parse_args()

pvd = Path(args.pvd)
frames = {}
for d in ET.parse(pvd).getroot().iter("DataSet"):
    frames.setdefault(d.get("timestep"), []).append(d)
t, sets = list(frames.items())[args.frame]

ren = vtk.vtkRenderer()
ren.SetBackground(0.93, 0.93, 0.94)
lut = vtk.vtkLookupTable()
lut.SetHueRange(0.33, 0.33)  # grey (still) to green (moved): the red and blue points stand out on both
lut.SetSaturationRange(0.0, 0.85)
lut.SetValueRange(0.85, 0.65)
lut.Build()
vmax = 1e-9
for d in sets:
    r = vtk.vtkXMLUnstructuredGridReader()
    r.SetFileName(str(pvd.parent / d.get("file")))
    r.Update()
    g = r.GetOutput()
    if d.get("name") == "probe":
        m = vtk.vtkDataSetMapper()
        m.SetInputData(g)
        a = vtk.vtkActor()
        a.SetMapper(m)
        a.GetProperty().SetColor(0.98, 0.82, 0.10)
        a.GetProperty().SetOpacity(0.35)
        ren.AddActor(a)
        continue
    u = vtk_to_numpy(g.GetPointData().GetArray("displacement"))
    mag = numpy_to_vtk((u ** 2).sum(axis=1) ** 0.5 * 1e3, deep=True)  # mm
    mag.SetName("|displacement| (mm)")
    g.GetPointData().AddArray(mag)
    g.GetPointData().SetActiveScalars("|displacement| (mm)")
    vmax = max(vmax, mag.GetRange()[1])
    surf = vtk.vtkDataSetSurfaceFilter()
    surf.SetInputData(g)
    m = vtk.vtkPolyDataMapper()
    m.SetInputConnection(surf.GetOutputPort())
    m.SetLookupTable(lut)
    m.SetScalarModeToUsePointData()
    a = vtk.vtkActor()
    a.SetMapper(m)
    ren.AddActor(a)
    for flag, colour in (("colliding", (0.86, 0.08, 0.08)), ("stage4", (0.10, 0.25, 0.92))):
        on = vtk_to_numpy(g.GetPointData().GetArray(flag)).nonzero()[0]
        if on.size == 0:
            continue
        pts = vtk.vtkPoints()
        x = vtk_to_numpy(g.GetPoints().GetData())
        for i in on:
            pts.InsertNextPoint(*x[i])
        pd = vtk.vtkPolyData()
        pd.SetPoints(pts)
        glyph = vtk.vtkVertexGlyphFilter()
        glyph.SetInputData(pd)
        pm = vtk.vtkPolyDataMapper()
        pm.SetInputConnection(glyph.GetOutputPort())
        pa = vtk.vtkActor()
        pa.SetMapper(pm)
        pa.GetProperty().SetColor(*colour)
        pa.GetProperty().SetPointSize(9)
        pa.GetProperty().SetRenderPointsAsSpheres(True)
        ren.AddActor(pa)
for a in ren.GetActors():
    if a.GetMapper().GetLookupTable() is lut:
        a.GetMapper().SetScalarRange(0, vmax)
bar = vtk.vtkScalarBarActor()
bar.SetLookupTable(lut)
bar.SetTitle("|displacement| (mm)")
bar.SetNumberOfLabels(4)
bar.GetTitleTextProperty().SetColor(0.1, 0.1, 0.1)
bar.GetLabelTextProperty().SetColor(0.1, 0.1, 0.1)
bar.SetWidth(0.08)
ren.AddActor2D(bar)
label = vtk.vtkTextActor()
label.SetInput(f"VTK: {pvd.name}, t = {float(t):.3f} s   colliding red, stage 4 blue, probe yellow")
label.GetTextProperty().SetColor(0.1, 0.1, 0.1)
label.GetTextProperty().SetFontSize(18)
label.SetPosition(12, 12)
ren.AddActor2D(label)
lut.SetRange(0, vmax)

cam = ren.GetActiveCamera()
if args.scene:
    c = json.load(open(args.scene))["render"]["camera"]
    cam.SetPosition(*c["position"])
    cam.SetFocalPoint(*c["target"])
    cam.SetViewUp(*c.get("up", [0, 0, 1]))
    cam.SetViewAngle(c.get("fov_deg", 35))
    ren.ResetCameraClippingRange()
else:
    ren.ResetCamera()
w, h = (int(v) for v in args.size.split("x"))
win = vtk.vtkRenderWindow()
win.SetOffScreenRendering(1)
win.SetSize(w, h)
win.SetMultiSamples(4)
win.AddRenderer(ren)
win.Render()
grab = vtk.vtkWindowToImageFilter()
grab.SetInput(win)
grab.Update()
png = vtk.vtkPNGWriter()
png.SetFileName(args.out)
png.SetInputConnection(grab.GetOutputPort())
png.Write()
print(args.out)
