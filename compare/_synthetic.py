"""Synthetic run directories in exactly the solvers' formats, for tests and demonstrations.

The water body follows the paper's nappe equations: upper surface y/h = Eq. 1 (x/h) + s, lower nappe
y/h = Eq. 2 (x/h) + s, with a dimensionless shift s per frame, the reservoir surface blending smoothly from
Eq. 1 at x/h = -1 to y = h (flat) for x/h < -2.2, so the gauge at x = -1.5 m reads h when h < 0.68 m.
Downstream of x/h = 1.5 the jet keeps the thickness it has there.
"""
from __future__ import annotations

import json
from pathlib import Path
from typing import Sequence

import numpy as np
import pyvista as pv

from weirlab.reference import FLUME_WIDTH, lower_nappe, upper_nappe
from weirlab.settle import settle

RHO0 = 1000.0  # reference density [kg/m^3]
_G = 9.81  # [m/s^2]


def upper_surface(x: np.ndarray, h: float, s: float = 0.0) -> np.ndarray:
    """Upper free surface y [m] of the synthetic flow at x [m] (head h [m], shift s [-])."""
    xh = np.asarray(x, dtype=float) / h
    y1 = upper_nappe(xh) + s
    a = upper_nappe(-1.0) + s
    u = np.clip((-1.0 - xh) / 1.2, 0.0, 1.0)  # 0 at x/h = -1, 1 at x/h = -2.2
    blend = u * u * (3.0 - 2.0 * u)  # smoothstep
    return h * np.where(xh < -1.0, a + (1.0 - a) * blend, y1)


def lower_surface(x: np.ndarray, h: float, s: float = 0.0) -> np.ndarray:
    """Lower nappe y [m] at x >= 0 [m]; NaN upstream of the crest."""
    xh = np.asarray(x, dtype=float) / h
    thick = upper_nappe(1.5) - lower_nappe(1.5)
    y2 = np.where(xh <= 1.5, lower_nappe(xh) + s, upper_nappe(xh) + s - thick)
    return np.where(xh >= 0.0, h * y2, np.nan)


def _vertical_distance(x: np.ndarray, y: np.ndarray, h: float, s: float) -> np.ndarray:
    """Signed vertical distance [m] to the water body: < 0 in water, > 0 in air."""
    up = y - upper_surface(x, h, s)
    low = lower_surface(x, h, s) - y
    return np.where(x < 0.0, up, np.maximum(up, np.nan_to_num(low, nan=-np.inf)))


def head_series(t: np.ndarray, h: float) -> np.ndarray:
    """Gauge record [m]: rising from h/2 to h with a 0.5 s time constant."""
    return h * (1.0 - 0.5 * np.exp(-t / 0.5))


def _steady_dict(t: np.ndarray, y: np.ndarray, window: float, tol: float, t_min: float) -> dict:
    return settle(t, y, window, tol, t_min).as_dict()


def write_sph_run(path: Path, h: float = 0.5, dx: float = 0.02, Q: float = 0.156,
                  times: Sequence[float] = (8.0, 9.0, 10.0), shifts: Sequence[float] | None = None,
                  bounds: tuple[float, float, float, float] = (-1.7, -1.0, 1.2, 0.8),
                  t_end: float = 10.0, solver_key: bool = True, P: float = 2.8) -> Path:
    """Write an SPH run directory (sph/SCENE.md) whose particles fill the synthetic water body on a square
    lattice of spacing dx (rows at y = h - (k + 1/2) dx), one snapshot per time with shift shifts[i]; the
    scene's wall polyline puts the reservoir floor at y = -P."""
    path = Path(path)
    (path / "snapshots").mkdir(parents=True, exist_ok=True)
    shifts = list(shifts) if shifts is not None else [0.0] * len(times)
    x0, y0, x1, y1 = bounds
    xs = (np.arange(np.floor(x0 / dx), np.ceil(x1 / dx)) + 0.5) * dx
    ys = h - (np.arange(0, np.ceil((h - y0) / dx) + 1) + 0.5) * dx
    ys = ys[ys > y0]
    X, Y = np.meshgrid(xs, ys)
    X, Y = X.ravel(), Y.ravel()
    wall = np.column_stack([np.full(40, 0.001), np.linspace(-0.8, -0.02, 40)])  # plate particles (kind 1)
    pvd = []
    for n, (t, s) in enumerate(zip(times, shifts)):
        d = _vertical_distance(X, Y, h, s)
        m = d < 0
        fx = np.concatenate([X[m], wall[:, 0]])
        fy = np.concatenate([Y[m], wall[:, 1]])
        kind = np.concatenate([np.zeros(m.sum(), np.int32), np.ones(len(wall), np.int32)])
        pts = np.column_stack([fx, fy, np.zeros_like(fx)])
        poly = pv.PolyData(pts)
        pres = np.where((kind == 0) & (fx < 0), RHO0 * _G * (upper_surface(fx, h, s) - fy), 0.0)
        poly.point_data["velocity"] = np.zeros((len(fx), 3))
        poly.point_data["pressure"] = pres
        poly.point_data["density"] = np.full(len(fx), RHO0)
        poly.point_data["kind"] = kind
        poly.point_data["id"] = np.arange(len(fx), dtype=np.int64)
        name = f"snapshots/particles_{n:06d}.vtp"
        poly.save(path / name, binary=True)
        pvd.append(f'    <DataSet timestep="{t:.9g}" group="" part="0" file="{name}"/>')
    (path / "series.pvd").write_text(
        '<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">\n'
        "  <Collection>\n" + "\n".join(pvd) + "\n  </Collection>\n</VTKFile>\n")
    t = np.round(np.arange(0.0, t_end + 1e-9, 0.01), 10)
    y = head_series(t, h)
    with open(path / "probes.csv", "w") as f:
        f.write("t,step,dt,n_fluid,n_injected,n_removed,n_lost,ekin,vmax,rho_err,head\n")
        for ti, yi in zip(t, y):
            f.write(f"{ti:.6g},0,1e-4,1000,0,0,0,0,0,0,{yi:.9g}\n")
    steady_cfg = {"probe": "head", "window": 1.0, "tol": 0.003, "t_min": 4.0}
    scene = {"format": "weirlab-sph-scene/1", "name": path.name, "source": "synthetic",
             "numerics": {"dx": dx, "h_over_dx": 1.3},
             "run": {"t_end": t_end, "steady": steady_cfg},
             "walls": [{"name": "walls+weir", "polyline": [[x0, y1], [x0, -P], [0.0, -P], [0.0, 0.0],
                                                          [0.002, 0.0], [0.002, -P]]}],
             "inlets": [{"name": "inlet", "q": Q / FLUME_WIDTH}],
             "probes": [{"name": "head", "x": -1.5}]}
    (path / "scene.json").write_text(json.dumps(scene, indent=1))
    summary = {"status": "steady", "dx": dx,
               "steady": _steady_dict(t, y, steady_cfg["window"], steady_cfg["tol"], steady_cfg["t_min"])}
    if solver_key:
        summary["solver"] = "sph"
    (path / "summary.json").write_text(json.dumps(summary, indent=1))
    return path


_FOAM_HEADER = """FoamFile
{{
    version     2.0;
    format      ascii;
    class       {cls};
    location    "{loc}";
    object      {obj};
}}
"""


def _foam_file(path: Path, cls: str, obj: str, body: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(_FOAM_HEADER.format(cls=cls, loc=path.parent.name, obj=obj) + body)


def _foam_list(items: Sequence[str]) -> str:
    return f"{len(items)}\n(\n" + "\n".join(items) + "\n)\n"


def write_foam_run(path: Path, h: float = 0.5, cell: float = 0.02, Q: float = 0.156,
                   times: Sequence[float] = (8.0, 9.0, 10.0), shifts: Sequence[float] | None = None,
                   bounds: tuple[float, float, float, float] = (-1.7, -1.0, 1.2, 0.8),
                   t_end: float = 10.0, width: float = FLUME_WIDTH) -> Path:
    """Write a real (ASCII) OpenFOAM case of a one-cell-thick slab of square cells, alpha.water set from
    the signed vertical distance d to the synthetic water body, alpha = clip(1/2 - d / cell, 0, 1), so its
    0.5 iso-line is the body's surface; p_rgh hydrostatic below the upper surface, U zero."""
    path = Path(path)
    x0, y0, x1, y1 = bounds
    nx, ny = int(round((x1 - x0) / cell)), int(round((y1 - y0) / cell))
    xs = x0 + cell * np.arange(nx + 1)
    ys = y0 + cell * np.arange(ny + 1)

    def p(i: int, j: int, k: int) -> int:
        return i + (nx + 1) * (j + (ny + 1) * k)

    points = [f"({xs[i]:.9g} {ys[j]:.9g} {k * width:.9g})" for k in (0, 1) for j in range(ny + 1)
              for i in range(nx + 1)]
    faces, owner, neigh = [], [], []
    for j in range(ny):
        for i in range(nx):
            c = i + nx * j
            if i < nx - 1:  # +x face
                faces.append((p(i + 1, j, 0), p(i + 1, j + 1, 0), p(i + 1, j + 1, 1), p(i + 1, j, 1)))
                owner.append(c)
                neigh.append(c + 1)
            if j < ny - 1:  # +y face
                faces.append((p(i, j + 1, 0), p(i, j + 1, 1), p(i + 1, j + 1, 1), p(i + 1, j + 1, 0)))
                owner.append(c)
                neigh.append(c + nx)
    n_internal = len(faces)
    sides_start = len(faces)
    for j in range(ny):  # x = x0 (-x) and x = x1 (+x)
        faces.append((p(0, j, 0), p(0, j, 1), p(0, j + 1, 1), p(0, j + 1, 0)))
        owner.append(nx * j)
        faces.append((p(nx, j, 0), p(nx, j + 1, 0), p(nx, j + 1, 1), p(nx, j, 1)))
        owner.append(nx - 1 + nx * j)
    for i in range(nx):  # y = y0 (-y) and y = y1 (+y)
        faces.append((p(i, 0, 0), p(i + 1, 0, 0), p(i + 1, 0, 1), p(i, 0, 1)))
        owner.append(i)
        faces.append((p(i, ny, 0), p(i, ny, 1), p(i + 1, ny, 1), p(i + 1, ny, 0)))
        owner.append(i + nx * (ny - 1))
    fb_start = len(faces)
    for j in range(ny):
        for i in range(nx):
            faces.append((p(i, j, 0), p(i, j + 1, 0), p(i + 1, j + 1, 0), p(i + 1, j, 0)))
            owner.append(i + nx * j)
            faces.append((p(i, j, 1), p(i + 1, j, 1), p(i + 1, j + 1, 1), p(i, j + 1, 1)))
            owner.append(i + nx * j)
    mesh_dir = path / "constant" / "polyMesh"
    _foam_file(mesh_dir / "points", "vectorField", "points", _foam_list(points))
    _foam_file(mesh_dir / "faces", "faceList", "faces", _foam_list([f"4({a} {b} {c} {d})" for a, b, c, d in faces]))
    note = f"nPoints:{len(points)}  nCells:{nx * ny}  nFaces:{len(faces)}  nInternalFaces:{n_internal}"
    _foam_file(mesh_dir / "owner", "labelList", "owner", f"// {note}\n" + _foam_list([str(o) for o in owner]))
    _foam_file(mesh_dir / "neighbour", "labelList", "neighbour",
               f"// {note}\n" + _foam_list([str(o) for o in neigh]))
    _foam_file(mesh_dir / "boundary", "polyBoundaryMesh", "boundary",
               "2\n(\n"
               f"    sides {{ type patch; nFaces {fb_start - sides_start}; startFace {sides_start}; }}\n"
               f"    frontAndBack {{ type empty; inGroups 1(empty); nFaces {len(faces) - fb_start}; "
               f"startFace {fb_start}; }}\n)\n")
    _foam_file(path / "system" / "controlDict", "dictionary", "controlDict",
               "application interFoam;\nstartFrom startTime;\nstartTime 0;\nstopAt endTime;\n"
               f"endTime {t_end:g};\ndeltaT 0.001;\nwriteControl adjustable;\nwriteInterval 1;\n")
    (path / "case.foam").write_text("")
    XC = (xs[:-1] + xs[1:]) / 2
    YC = (ys[:-1] + ys[1:]) / 2
    X, Y = np.meshgrid(XC, YC)  # cell order i + nx j: x fastest
    X, Y = X.ravel(), Y.ravel()
    shifts = list(shifts) if shifts is not None else [0.0] * len(times)
    bf_scalar = ("boundaryField\n{\n    sides { type zeroGradient; }\n    frontAndBack { type empty; }\n}\n")
    for t, s in zip([0.0, *times], [shifts[0] if shifts else 0.0, *shifts]):
        d = _vertical_distance(X, Y, h, s)
        alpha = np.clip(0.5 - d / cell, 0.0, 1.0)
        prgh = RHO0 * _G * np.maximum(upper_surface(X, h, s) - Y, 0.0) * (X < 0)
        tdir = path / f"{t:g}"
        for name, vals in (("alpha.water", alpha), ("p_rgh", prgh)):
            _foam_file(tdir / name, "volScalarField", name,
                       f"dimensions [0 0 0 0 0 0 0];\ninternalField nonuniform List<scalar>\n"
                       + _foam_list([f"{v:.9g}" for v in vals]) + ";\n" + bf_scalar)
        _foam_file(tdir / "U", "volVectorField", "U",
                   "dimensions [0 1 -1 0 0 0 0];\ninternalField uniform (0 0 0);\n"
                   "boundaryField\n{\n    sides { type noSlip; }\n    frontAndBack { type empty; }\n}\n")
    t = np.round(np.arange(0.0, t_end + 1e-9, 0.01), 10)
    y = head_series(t, h)
    with open(path / "head.csv", "w") as f:
        f.write("t,head\n")
        for ti, yi in zip(t, y):
            f.write(f"{ti:.6g},{yi:.9g}\n")
    summary = {"solver": "openfoam", "name": path.name, "Q": Q, "cell": cell, "cells": nx * ny,
               "wall_time_s": 0.0, "steady": _steady_dict(t, y, 1.0, 0.003, 4.0)}
    (path / "summary.json").write_text(json.dumps(summary, indent=1))
    return path
