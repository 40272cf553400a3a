"""Open a coupled run in ParaView: the flow's vorticity (or speed), the deformed structure and the
fluid's IBM markers, on one time axis (every series is SI: metres, seconds).

    paraview --script=scripts/paraview_demo.py          # the GUI, run folder out/demo
    FSI_OUT=/tmp/run paraview --script=scripts/paraview_demo.py
    pvpython scripts/paraview_demo.py OUT_DIR [--field speed] [--png FILE.png]
    xvfb-run -a -s "-screen 0 1920x1080x24" pvpython scripts/paraview_demo.py OUT_DIR --png shot.png  # no display
(Debian: apt-get install paraview python3-paraview xvfb; measured with ParaView 5.11 on Debian 12.
Under load an X server started by xvfb-run is sometimes not ready: "bad X server connection", run again.)

The structure's frames hold the deformed positions already: no Warp By Vector (it would bend the
flap twice). `displacement_m` is there to colour by.
"""
import os
import sys

from paraview.simple import (ColorBy, GetActiveViewOrCreate, GetAnimationScene, GetColorTransferFunction,  # noqa: E402
                             GetScalarBar, PVDReader, Render, ResetCamera, SaveScreenshot, Show)


def arguments():
    args = [a for a in sys.argv[1:]]
    out = os.environ.get("FSI_OUT", "out/demo")
    field, png = "vorticity", ""
    k = 0
    while k < len(args):
        a = args[k]
        if a == "--field":
            field, k = args[k + 1], k + 1
        elif a == "--png":
            png, k = args[k + 1], k + 1
        else:
            out = a
        k += 1
    return out, field, png


def main():
    out, field, png = arguments()
    view = GetActiveViewOrCreate("RenderView")
    view.InteractionMode = "2D"
    fluid = PVDReader(registrationName="fluid", FileName=os.path.join(out, "fluid.pvd"))
    fd = Show(fluid, view)
    if field == "speed":
        ColorBy(fd, ("CELLS", "velocity_m_s", "Magnitude"))
        lut = GetColorTransferFunction("velocity_m_s")
        lut.ApplyPreset("Viridis (matplotlib)", True)
    else:
        ColorBy(fd, ("POINTS", "vorticity_1_s"))
        lut = GetColorTransferFunction("vorticity_1_s")
        lut.ApplyPreset("Cool to Warm", True)
        lut.RescaleTransferFunction(-20.0, 20.0)  # 1/s: the wake's range; the flap's corners go beyond
        lut.AutomaticRescaleRangeMode = "Never"
    fd.SetScalarBarVisibility(view, True)
    bar = GetScalarBar(lut, view)
    bar.Title = "speed |u| (m/s)" if field == "speed" else "vorticity (1/s)"
    bar.ComponentTitle = ""
    bar.WindowLocation = "Any Location"
    bar.Orientation = "Horizontal"
    bar.Position = [0.62, 0.0]
    bar.ScalarBarLength = 0.33
    bar.TitleFontSize = bar.LabelFontSize = 6
    bar.ScalarBarThickness = 6
    structure_pvd = ""
    for name in sorted(os.listdir(out)):
        if name.endswith(".pvd") and name not in ("fluid.pvd", "fluid_markers.pvd"):
            structure_pvd = os.path.join(out, name)
            break
    def show_points(name, path, colour, size):  # a series drawn as plain coloured points
        d = Show(PVDReader(registrationName=name, FileName=path), view)
        d.ColorArrayName = [None, ""]
        d.AmbientColor = d.DiffuseColor = colour
        d.Representation = "Points"
        d.PointSize = size
    if structure_pvd:
        show_points("structure", structure_pvd, [0.15, 0.15, 0.15], 2.0)
    markers_pvd = os.path.join(out, "fluid_markers.pvd")
    if os.path.exists(markers_pvd):
        show_points("markers", markers_pvd, [1.0, 0.6, 0.0], 4.0)
    scene = GetAnimationScene()
    scene.UpdateAnimationUsingDataTimeSteps()
    scene.AnimationTime = scene.EndTime  # the last frame: the flap at its deflection
    view.OrientationAxesVisibility = 0
    view.CameraParallelProjection = 1
    ResetCamera(view)
    bounds = fluid.GetDataInformation().GetBounds()  # the channel (m): fit its width into the view
    cx, cy = 0.5 * (bounds[0] + bounds[1]), 0.5 * (bounds[2] + bounds[3])
    view.CameraPosition, view.CameraFocalPoint, view.CameraViewUp = [cx, cy - 0.12 * (bounds[3] - bounds[2]), 1.0], [cx, cy - 0.12 * (bounds[3] - bounds[2]), 0.0], [0, 1, 0]
    view.CameraParallelScale = max(0.5 * (bounds[3] - bounds[2]), 0.5 * (bounds[1] - bounds[0]) * 600 / 1600) * 1.25
    Render(view)
    if png:
        SaveScreenshot(png, view, ImageResolution=[1600, 600])
        print(png)


main()
