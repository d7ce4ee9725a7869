"""A pvpython script that opens an SPH and a VOF run in ParaView with the same view.

``python -m compare.paraview_view RUN_SPH RUN_FOAM -o view.py`` (``python -m compare RUN ... --animate`` writes
``paraview_view.py`` into the report) writes a script holding the absolute paths of ``RUN_SPH/series.pvd`` and
``RUN_FOAM/case.foam``. It shows, side by side in one layout with linked cameras (the same view of the crest):
the SPH particles coloured by pressure; the VOF mid-plane coloured by alpha.water with its 0.5 iso-line; on both,
Eq. 1 (upper nappe, -1 < x/h < 2) and Eq. 2 (lower nappe, 0 < x/h < 1.5) at each run's own head.

    paraview --script=view.py                              # interactive
    pvpython --force-offscreen-rendering view.py --screenshot view.png [--time T]

ParaView is not one of the project's dependencies (Debian's ``paraview`` is about 440 MB installed); the script
needs only ``paraview.simple``.
"""
from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from .animate import VIEW, head_of, nappes
from .readers import RunError, read_run

TEMPLATE = '''\
"""ParaView view of an SPH and a VOF run of the weir, written by compare/paraview_view.py.

paraview --script={name}   or   pvpython --force-offscreen-rendering {name} --screenshot view.png [--time T]
"""
import argparse
import os
import sys

from paraview.simple import (AddCameraLink, CellDatatoPointData, ColorBy, Contour, CreateLayout, CreateView,
                             GetAnimationScene, GetColorTransferFunction, OpenFOAMReader, PolyLineSource,
                             PVDReader, Render, SaveScreenshot, Show, Slice, Text)

SPH_PVD = {sph_pvd!r}
FOAM_CASE = {foam_case!r}
SPH_LABEL = {sph_label!r}
FOAM_LABEL = {foam_label!r}
# Eq. 1 (upper nappe) and Eq. 2 (lower nappe) in metres at each run's own head: x0, y0, 0, x1, y1, 0, ...
SPH_EQ1 = {sph_eq1!r}
SPH_EQ2 = {sph_eq2!r}
FOAM_EQ1 = {foam_eq1!r}
FOAM_EQ2 = {foam_eq2!r}
VIEW = {view!r}  # x0, x1, y0, y1 [m]
Z_MID = {z_mid!r}  # the VOF slab's mid-plane [m]


def main(argv):
    ap = argparse.ArgumentParser(description="The SPH and the VOF run side by side, the same view.")
    ap.add_argument("--screenshot", help="save the layout to this PNG and stop")
    ap.add_argument("--time", type=float, help="simulated time [s] (default: the last)")
    a, _ = ap.parse_known_args(argv)
    for f in (SPH_PVD, FOAM_CASE):
        if not os.path.exists(f):
            sys.exit("paraview view: " + f + ": not found (the run directory moved?)")
    sph = PVDReader(FileName=SPH_PVD)
    foam = OpenFOAMReader(FileName=FOAM_CASE)
    foam.MeshRegions = ["internalMesh"]
    mid = Slice(Input=CellDatatoPointData(Input=foam))
    mid.SliceType = "Plane"
    mid.SliceType.Origin = [0.0, 0.0, Z_MID]
    mid.SliceType.Normal = [0.0, 0.0, 1.0]
    iso = Contour(Input=mid, ContourBy=["POINTS", "alpha.water"], Isosurfaces=[0.5])

    layout = CreateLayout("weirlab: SPH | VOF")
    left, right = CreateView("RenderView"), CreateView("RenderView")
    layout.SplitHorizontal(0, 0.5)
    layout.AssignView(1, left)
    layout.AssignView(2, right)
    d = Show(sph, left)
    d.SetRepresentationType("Points")
    d.PointSize = 3.0
    ColorBy(d, ("POINTS", "pressure"))
    d.SetScalarBarVisibility(left, True)
    d = Show(mid, right)
    ColorBy(d, ("POINTS", "alpha.water"))
    GetColorTransferFunction("alpha.water").RescaleTransferFunction(0.0, 1.0)
    d.SetScalarBarVisibility(right, True)
    d = Show(iso, right)
    d.ColorArrayName = ["POINTS", ""]
    d.AmbientColor = d.DiffuseColor = [0.0, 0.0, 0.0]
    d.LineWidth = 2.0
    for view, eq1, eq2, label in ((left, SPH_EQ1, SPH_EQ2, SPH_LABEL), (right, FOAM_EQ1, FOAM_EQ2, FOAM_LABEL)):
        for pts in (eq1, eq2):
            d = Show(PolyLineSource(Points=pts), view)
            d.ColorArrayName = ["POINTS", ""]
            d.AmbientColor = d.DiffuseColor = [1.0, 0.0, 0.0]
            d.LineWidth = 2.0
        Show(Text(Text=label + "; red: Eqs. 1-2"), view).FontSize = 12
        view.OrientationAxesVisibility = 0
        view.CameraParallelProjection = 1
        xc, yc = 0.5 * (VIEW[0] + VIEW[1]), 0.5 * (VIEW[2] + VIEW[3])
        view.CameraFocalPoint = [xc, yc, Z_MID]
        view.CameraPosition = [xc, yc, Z_MID + 10.0]
        view.CameraViewUp = [0.0, 1.0, 0.0]
        view.CameraParallelScale = 0.55 * (VIEW[3] - VIEW[2])
    AddCameraLink(left, right, "weirlab-camera")
    scene = GetAnimationScene()
    scene.UpdateAnimationUsingDataTimeSteps()
    if a.time is not None:
        scene.AnimationTime = a.time
    else:
        scene.GoToLast()
    Render(left)
    Render(right)
    if a.screenshot:
        SaveScreenshot(a.screenshot, layout, ImageResolution=[1600, 600])
        print("paraview view: wrote " + a.screenshot)


if __name__ == "__main__":
    main(sys.argv[1:])
'''


def _flat(x, y, z: float = 0.15) -> list[float]:  # z [m]: in front of the SPH plane (0) and the VOF mid-plane
    return [round(float(v), 5) for xy in zip(x, y) for v in (xy[0], xy[1], z)]


def script_text(sph_run: str | Path, foam_run: str | Path, name: str = "paraview_view.py") -> str:
    """The pvpython script for the run pair (absolute paths; Eqs. 1-2 at each run's own head)."""
    s, f = read_run(sph_run), read_run(foam_run)
    if s.solver != "sph" or f.solver != "openfoam":
        raise RunError(f"give an SPH run and then an OpenFOAM run (got {s.solver} {s.path}, {f.solver} {f.path})")
    pvd, foam = (Path(s.path) / "series.pvd").resolve(), (Path(f.path) / "case.foam").resolve()
    for p in (pvd, foam):
        if not p.is_file():
            raise RunError(f"{p}: missing")
    hs, hf = head_of(s), head_of(f)
    su, sl = nappes(hs)[:2], nappes(hs)[2:]
    fu, fl = nappes(hf)[:2], nappes(hf)[2:]
    width = float((f.summary.get("parameters") or {}).get("width", 0.2))
    return TEMPLATE.format(name=name, sph_pvd=str(pvd), foam_case=str(foam),
                           sph_label=f"SPH {s.name} (h = {hs:.3f} m)", foam_label=f"VOF {f.name} (h = {hf:.3f} m)",
                           sph_eq1=_flat(*su), sph_eq2=_flat(*sl), foam_eq1=_flat(*fu), foam_eq2=_flat(*fl),
                           view=tuple(VIEW), z_mid=0.5 * width)


def write_view(sph_run: str | Path, foam_run: str | Path, out: str | Path) -> Path:
    """Write the script to out (atomically) and return its path."""
    out = Path(out)
    text = script_text(sph_run, foam_run, out.name)
    tmp = out.with_name(f".{out.name}.tmp")
    tmp.write_text(text)
    os.replace(tmp, out)
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m compare.paraview_view",
                                 description="Write a pvpython script that opens an SPH and a VOF run side by "
                                             "side in ParaView with the same view.")
    ap.add_argument("sph", metavar="RUN_SPH")
    ap.add_argument("foam", metavar="RUN_FOAM")
    ap.add_argument("-o", "--out", default="paraview_view.py", metavar="SCRIPT")
    a = ap.parse_args(argv)
    out = Path(a.out)
    if out.suffix != ".py":
        print(f"compare.paraview_view: -o: must end in .py (got {a.out})", file=sys.stderr)
        return 2
    if out.exists() and (not out.is_file() or "written by compare/paraview_view.py" not in
                         out.read_text(errors="replace")[:300]):
        print(f"compare.paraview_view: -o {a.out}: exists and is not a script this tool wrote; not replacing it",
              file=sys.stderr)
        return 2
    try:
        write_view(a.sph, a.foam, out)
    except RunError as exc:
        print(f"compare.paraview_view: {exc}", file=sys.stderr)
        return 1
    print(f"compare.paraview_view: wrote {out} (pvpython --force-offscreen-rendering {out} --screenshot view.png)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
