"""The picture ``paraview_attached.png``: a deposit written by colloidem, opened in
ParaView from the XDMF sidecar of its run file and coloured by the per-particle dataset
``attached``. 32 polystyrene spheres (4.2 µm) over a PDMS floor: the lower layer touches
the floor, half of the upper one touches the lower layer (attached by the chain), the
other half floats 12 µm above (free).

Two steps, the run with colloidem's Python and the picture with ParaView's::

    python docs/images/paraview_attached.py deposit.h5
    xvfb-run -a pvpython docs/images/paraview_attached.py deposit.xdmf paraview_attached.png
"""

from __future__ import annotations

import sys

A = 2.1e-6  # m, particle radius
SIDE = 40e-6  # m, the periodic box's side


def write_run(path: str) -> None:
    """The deposit's run file (and its XDMF sidecar) at ``path``."""
    import numpy as np

    import colloidem as cd

    ps = cd.materials.get("aps").with_(young=3.6e9, poisson=0.45, density=1000)
    sim = cd.Simulation(
        medium=cd.Water(celsius=20, salt_molar=0.1),
        species=[cd.Species("ps", diameter=2 * A, material=ps)],
        walls=[
            cd.walls.Plane(point=(0, 0, 0), normal=(0, 0, 1), material=cd.materials.get("pdms"))
        ],
        domain=cd.Domain(lo=(0, 0, 0), hi=(SIDE, SIDE, SIDE), periodic=(True, True, False)),
        gravity=(0, 0, -9.81e4),
        dt=2e-10,
        events=cd.Events(every=100, bond_gap=5e-9, wall_gap=5e-9),
    )
    g = (np.arange(4) + 0.5) * 10e-6
    x = [
        (a, b, A * 1.0001 + k * (2 * A + (1e-9 if (i + j) % 2 == 0 else 12e-6)))
        for i, a in enumerate(g)
        for j, b in enumerate(g)
        for k in range(2)
    ]
    sim.add_particles("ps", positions=x)
    sim.run(until=1.2e-7, output=cd.Output(path, every=4e-8, overwrite=True), progress=False)


def render(xdmf: str, png: str) -> None:
    """Opens ``xdmf`` in ParaView, draws its last frame's particles as spheres of their
    radius coloured by ``attached`` over the floor, and saves ``png``."""
    import paraview.simple as pv

    reader = pv.XDMFReader(FileNames=[xdmf])
    reader.UpdatePipelineInformation()
    last = reader.TimestepValues[-1]
    reader.UpdatePipeline(last)
    print("arrays:", ", ".join(reader.PointData.keys()))
    print("attached range:", reader.PointData["attached"].GetRange())
    view = pv.CreateView("RenderView")
    view.ViewSize = [900, 560]
    view.ViewTime = last
    view.Background = [1, 1, 1]
    if hasattr(view, "UseColorPaletteForBackground"):
        view.UseColorPaletteForBackground = 0
    floor = pv.Plane(Origin=[0, 0, 0], Point1=[SIDE, 0, 0], Point2=[0, SIDE, 0])
    floor_shown = pv.Show(floor, view)
    floor_shown.DiffuseColor = [0.75, 0.75, 0.75]
    floor_shown.Opacity = 0.6
    spheres = pv.Glyph(Input=reader, GlyphType="Sphere")
    spheres.ScaleArray = ["POINTS", "radius"]
    spheres.ScaleFactor = 2.0  # the sphere source's radius is 0.5
    spheres.GlyphMode = "All Points"
    spheres.GlyphType.ThetaResolution = 24
    spheres.GlyphType.PhiResolution = 24
    shown = pv.Show(spheres, view)
    pv.ColorBy(shown, ("POINTS", "attached"))
    lut = pv.GetColorTransferFunction("attached")
    lut.RGBPoints = [0.0, 0.12, 0.47, 0.71, 1.0, 0.84, 0.15, 0.16]
    lut.NumberOfTableValues = 2
    lut.RescaleTransferFunction(0.0, 1.0)
    bar = pv.GetScalarBar(lut, view)
    bar.Title = "attached"
    bar.ComponentTitle = ""
    bar.TitleColor = bar.LabelColor = [0, 0, 0]
    bar.RangeLabelFormat = "%-#.0f"
    shown.SetScalarBarVisibility(view, True)
    label = pv.Text(
        Text=f"colloidem run in ParaView, t = {last * 1e9:.0f} ns, coloured by attached"
    )
    label_shown = pv.Show(label, view)
    label_shown.Color = [0, 0, 0]
    label_shown.FontSize = 14
    label_shown.WindowLocation = "Upper Center"
    view.CameraFocalPoint = [SIDE / 2, SIDE / 2, 8e-6]
    view.CameraPosition = [SIDE / 2 + 30e-6, -70e-6, 40e-6]
    view.CameraViewUp = [0, 0, 1]
    view.ResetCamera()
    pv.Render(view)
    pv.SaveScreenshot(png, view, ImageResolution=[900, 560])
    print("wrote", png)


if __name__ == "__main__":
    if len(sys.argv) == 3:
        render(sys.argv[1], sys.argv[2])
    elif len(sys.argv) == 2:
        write_run(sys.argv[1])
    else:
        raise SystemExit(__doc__)
