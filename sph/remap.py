"""A finished SPH run's last state mapped onto the lattice of another spacing: the start of a finer run.

``map_run(run, dx, origin, allowed)`` reads the run's last snapshot (sph/SCENE.md: ``series.pvd`` ->
``snapshots/*.vtp``, point data velocity, pressure, kind) and returns the fluid particles of a square lattice
of spacing dx through ``origin`` (x = x0 + (i + 1/2) dx, y = y0 + (j + 1/2) dx, as the core fills a region
whose corner is the origin) that lie in the old run's water: within dx_old / sqrt(2) of an old fluid particle
(each old particle stands for its dx_old square), and where ``allowed`` says the new scene may hold water.
Each new particle gets the Shepard average (Wendland C2 kernel of the old run's h) of the old fluid
particles' velocity and pressure. ``as_fluid_regions`` writes them as fluid regions of scene.json, one
dx square per particle (the core places one particle at its centre with the region's velocity and the
hydrostatic density of the region's free_surface, so free_surface = y + p / (rho0 g)).
"""
from __future__ import annotations

import json
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from weirlab.readers import MAPPED_REGION_PREFIX, parse_pvd

CHUNK = 512  # new particles per block of the neighbour search (memory ~ CHUNK x old particles near the block)
TILE_H = 8.0  # the lattice is searched in square tiles of TILE_H old smoothing lengths (at least 4 new dx)


class RemapError(ValueError):
    """The run cannot be mapped (no snapshot, no fluid, not an SPH run); the message says which file."""


@dataclass
class Mapped:
    x: np.ndarray
    y: np.ndarray
    vx: np.ndarray
    vy: np.ndarray
    p: np.ndarray  # [Pa]
    t: float  # [s] the time of the snapshot mapped
    dx_old: float  # [m]
    n_old: int  # fluid particles of the snapshot
    snapshot: Path


def last_snapshot(run: Path) -> tuple[Path, float]:
    """The last snapshot of an SPH run directory (series.pvd) and its time."""
    pvd = run / "series.pvd"
    if not pvd.is_file():
        raise RemapError(f"{pvd}: no such file (the run to start from must be an SPH run directory)")
    try:
        items = parse_pvd(pvd.read_text(), pvd)
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise RemapError(f"{pvd}: unreadable ({exc})") from exc
    if not items:
        raise RemapError(f"{pvd}: lists no snapshot")
    t, snap = items[-1]
    return snap, t


def wendland_c2(q: np.ndarray) -> np.ndarray:
    """Wendland C2 kernel shape (1 - q/2)^4 (2 q + 1) for q < 2 (the constant cancels in Shepard sums)."""
    s = np.clip(1.0 - 0.5 * q, 0.0, None)
    return s ** 4 * (2.0 * q + 1.0)


def map_run(run: str | Path, dx: float, origin: tuple[float, float], box: tuple[float, float, float, float],
            allowed: Callable[[np.ndarray, np.ndarray], np.ndarray]) -> Mapped:
    """The last state of SPH run ``run`` on the lattice of spacing dx [m] through ``origin`` [m], inside
    ``box`` [xmin, ymin, xmax, ymax] [m] and where ``allowed(x, y)`` is true."""
    import pyvista as pv

    run = Path(run)
    snap, t = last_snapshot(run)
    try:
        scene = json.loads((run / "scene.json").read_text())
        dx_old = float(scene["numerics"]["dx"])
        h_old = float(scene["numerics"]["h_over_dx"]) * dx_old
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise RemapError(f"{run / 'scene.json'}: no numerics.dx and h_over_dx ({exc})") from exc
    try:
        mesh = pv.read(snap)
        kind = np.asarray(mesh.point_data["kind"])
        pts = np.asarray(mesh.points)[kind == 0, :2]
        vel = np.asarray(mesh.point_data["velocity"])[kind == 0, :2]
        pre = np.asarray(mesh.point_data["pressure"])[kind == 0]
    except (OSError, KeyError, ValueError) as exc:
        raise RemapError(f"{snap}: not an SPH snapshot with kind, velocity and pressure ({exc})") from exc
    if len(pts) == 0:
        raise RemapError(f"{snap}: holds no fluid particle")
    x0, y0 = origin
    i0 = math.ceil((max(box[0], pts[:, 0].min() - dx_old) - x0) / dx - 0.5)
    i1 = math.floor((min(box[2], pts[:, 0].max() + dx_old) - x0) / dx - 0.5)
    j0 = math.ceil((max(box[1], pts[:, 1].min() - dx_old) - y0) / dx - 0.5)
    j1 = math.floor((min(box[3], pts[:, 1].max() + dx_old) - y0) / dx - 0.5)
    gx, gy = np.meshgrid(x0 + (np.arange(i0, i1 + 1) + 0.5) * dx, y0 + (np.arange(j0, j1 + 1) + 0.5) * dx)
    cx, cy = gx.ravel(), gy.ravel()
    keep = np.asarray(allowed(cx, cy), dtype=bool)
    cx, cy = cx[keep], cy[keep]
    n = len(cx)
    dry = f"{snap}: no lattice point of dx = {dx:g} m lies in its water"
    if not n:
        raise RemapError(dry)
    r_keep2 = 0.5 * dx_old ** 2  # (dx_old / sqrt 2)^2: the old particle's square
    reach = 2.0 * h_old  # the kernel's support: every old particle that counts lies within it
    vals = {k: np.full(n, np.nan) for k in ("vx", "vy", "p")}
    wet_all = np.zeros(n, dtype=bool)
    # the lattice points in square tiles; each tile against the old particles within reach of it only
    tile = max(TILE_H * h_old, 4.0 * dx)
    ti = np.floor((cx - cx.min()) / tile).astype(np.int64)
    tj = np.floor((cy - cy.min()) / tile).astype(np.int64)
    key = ti * (int(tj.max()) + 1) + tj
    order = np.argsort(key, kind="stable")
    bounds = np.flatnonzero(np.diff(key[order])) + 1
    for grp in np.split(order, bounds):
        for a in range(0, len(grp), CHUNK):
            idx = grp[a:a + CHUNK]
            bx, by = cx[idx], cy[idx]
            near = ((pts[:, 0] >= bx.min() - reach) & (pts[:, 0] <= bx.max() + reach)
                    & (pts[:, 1] >= by.min() - reach) & (pts[:, 1] <= by.max() + reach))
            if not near.any():
                continue
            q, qv, qp = pts[near], vel[near], pre[near]
            d2 = (bx[:, None] - q[None, :, 0]) ** 2 + (by[:, None] - q[None, :, 1]) ** 2
            wet = d2.min(axis=1) <= r_keep2
            if not wet.any():
                continue
            w = wendland_c2(np.sqrt(d2[wet]) / h_old)
            sw = w.sum(axis=1)
            at = idx[wet]
            wet_all[at] = True
            vals["vx"][at] = w @ qv[:, 0] / sw
            vals["vy"][at] = w @ qv[:, 1] / sw
            vals["p"][at] = w @ qp / sw
    if not wet_all.any():
        raise RemapError(dry)
    return Mapped(cx[wet_all], cy[wet_all], vals["vx"][wet_all], vals["vy"][wet_all], vals["p"][wet_all], t, dx_old,
                  len(pts), snap)


def as_fluid_regions(m: Mapped, dx: float, rho0: float, g: float, digits: int = 9) -> list[dict]:
    """One fluid region of scene.json per mapped particle: the dx square around it, its velocity, and the
    free surface whose hydrostatic density gives its pressure (suction mapped to the free surface: p >= 0)."""
    hw = 0.5 * dx
    out = []
    for k in range(len(m.x)):
        x, y = float(m.x[k]), float(m.y[k])
        fs = y + max(float(m.p[k]), 0.0) / (rho0 * g)
        sq = [[x - hw, y - hw], [x + hw, y - hw], [x + hw, y + hw], [x - hw, y + hw]]
        out.append({"name": f"{MAPPED_REGION_PREFIX}{k}", "polygon": [[round(a, digits), round(b, digits)] for a, b in sq],
                    "velocity": [round(float(m.vx[k]), 6), round(float(m.vy[k]), 6)],
                    "free_surface": round(fs, digits)})
    return out
