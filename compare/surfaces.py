"""Free surfaces of both solvers as 0.5 iso-lines, and what is read off them.

OpenFOAM: the alpha.water = 0.5 contour (pyvista) of the mid-plane slice (z at the middle of the slab) of
the internal mesh, alpha interpolated to the points by the reader (cell-to-point).

SPH: the particle volume fraction  c(x) = sum_j V_j W(|x - x_j|, h_j),  V_j = m_j / rho_j,
over the FLUID particles only (kind 0; boundary and inlet-buffer particles excluded), W the 2D cubic B-spline
(Monaghan & Lattanzio 1985, the paper's Eq. 12 with the 1/6 factor restored), sampled on a square grid and
contoured at 0.5 with pyvista. A snapshot of one resolution (no point data "h" and "mass"): m_j = rho0 dx^2,
h_j = (h/dx) dx of the run (1.3 dx by default), grid spacing dx/2. A snapshot that carries "h" and "mass"
(particle refinement: spacing dx/2, a quarter of the mass and half the smoothing length inside the refinement
boxes): each particle's own m_j and h_j, its spacing h_j / (h/dx), grid spacing half the smallest of them. c is
1 in the bulk (to within the lattice sum of the kernel, 1 +- 0.5 %), 0 in empty space, and crosses 0.5 half a
spacing above the last particle row of a flat surface, where the lattice's own free surface lies. A lone
particle gives c(0) = (2/3) alpha_d dx^2 = 0.27 < 0.5 at either level: splashes drop out by themselves. Across
a change of level c, a sum of kernels of two widths, departs from 1 by up to 0.17 within a coarse support, and
a flat surface's 0.5 crossing by up to 0.17 of the coarse spacing.

From a surface: the head at the gauge (topmost crossing of x = GAUGE_X) and, on vertical stations, the
upper nappe (top of the topmost water column) and the lower nappe (bottom of that column). Air gaps thinner
than `min_thickness` (default 2 dx or 2 cells) inside a column are closed (bubbles, sparse particles) and
columns thinner than it are ignored (droplets, spray).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pyvista as pv

from weirlab.reference import GAUGE_X


def cubic_spline_2d(q: np.ndarray, h: float | np.ndarray) -> np.ndarray:
    """Cubic B-spline kernel W(q = r/h) in 2D [1/m^2] (Monaghan & Lattanzio 1985; the paper's Eq. 12 with
    the correct outer branch (2 - q)^3 / 6): alpha_d [2/3 - q^2 + q^3/2] for q < 1, alpha_d (2 - q)^3 / 6 for
    1 <= q < 2, 0 beyond; alpha_d = 15 / (7 pi h^2). h [m]: a scalar or an array of q's shape."""
    q = np.asarray(q, dtype=float)
    a = 15.0 / (7.0 * math.pi * h * h)
    inner = 2.0 / 3.0 - q * q + 0.5 * q ** 3
    outer = (2.0 - q) ** 3 / 6.0
    return a * np.where(q < 1.0, inner, np.where(q < 2.0, outer, 0.0))


@dataclass(frozen=True)
class Surface:
    """A free surface at time t: the segments of the 0.5 iso-line in the x-y plane [m], shape (n, 2, 2)."""

    t: float
    segments: np.ndarray

    def crossings(self, x: float) -> np.ndarray:
        """Elevations y [m] where the iso-line crosses the vertical x, highest first."""
        s = self.segments
        if s.size == 0:
            return np.empty(0)
        xa, xb = s[:, 0, 0], s[:, 1, 0]
        ya, yb = s[:, 0, 1], s[:, 1, 1]
        # half-open rule: a vertex lying on x counts once
        hit = ((xa <= x) & (x < xb)) | ((xb <= x) & (x < xa))
        f = (x - xa[hit]) / (xb[hit] - xa[hit])
        return np.sort(ya[hit] + f * (yb[hit] - ya[hit]))[::-1]

    def column(self, x: float, min_thickness: float = 0.0) -> tuple[float, float]:
        """(top, bottom) [m] of the topmost water column at x, taking the iso-line crossings from the top as
        alternately air->water and water->air (air above the flow). Water columns separated by an air gap
        thinner than min_thickness (a bubble, a sparse patch of particles) are one column; columns thinner
        than min_thickness (droplets, spray) are skipped. NaN where there is no crossing (top) or no
        closing crossing (bottom)."""
        c = self.crossings(x)
        cols: list[list[float]] = []
        for k in range(0, len(c), 2):
            top = float(c[k])
            bottom = float(c[k + 1]) if k + 1 < len(c) else math.nan
            if cols and not math.isnan(cols[-1][1]) and cols[-1][1] - top < min_thickness:
                cols[-1][1] = bottom  # close the thin air gap
            else:
                cols.append([top, bottom])
        for top, bottom in cols:
            if math.isnan(bottom) or top - bottom >= min_thickness:
                return top, bottom
        return math.nan, math.nan


def surface_from_contour(contour: pv.PolyData, t: float) -> Surface:
    """The line cells of a pyvista contour as segments in the x-y plane."""
    pts = np.asarray(contour.points)[:, :2] if contour.n_points else np.empty((0, 2))
    lines = np.asarray(contour.lines) if contour.n_lines else np.empty(0, dtype=int)
    segs = []
    i = 0
    while i < len(lines):
        n = int(lines[i])
        ids = lines[i + 1:i + 1 + n]
        segs.extend(zip(ids[:-1], ids[1:]))
        i += n + 1
    if not segs:
        return Surface(t, np.empty((0, 2, 2)))
    idx = np.asarray(segs)
    return Surface(t, np.stack([pts[idx[:, 0]], pts[idx[:, 1]]], axis=1))


def particle_indicator(xy: np.ndarray, volume: np.ndarray | float, h: float | np.ndarray, spacing: float,
                       bounds: tuple[float, float, float, float]) -> pv.ImageData:
    """The fluid volume fraction c = sum_j V_j W(|x - x_j|, h_j) [-] of particles at xy [m] (n, 2) with volumes
    V_j [m^2] and smoothing lengths h_j [m] (one for all, or one per particle, (n,)), on a grid of the given
    spacing [m] covering bounds (xmin, ymin, xmax, ymax) [m]; point data 'indicator'. Particles farther than
    2 h_j outside the bounds are ignored."""
    x0, y0, x1, y1 = bounds
    nx = int(math.ceil((x1 - x0) / spacing)) + 1
    ny = int(math.ceil((y1 - y0) / spacing)) + 1
    xy = np.asarray(xy, dtype=float).reshape(-1, 2)
    volume = np.broadcast_to(np.asarray(volume, dtype=float), (len(xy),))
    hs = np.broadcast_to(np.asarray(h, dtype=float), (len(xy),))
    keep = ((xy[:, 0] > x0 - 2 * hs) & (xy[:, 0] < x1 + 2 * hs) & (xy[:, 1] > y0 - 2 * hs)
            & (xy[:, 1] < y1 + 2 * hs))
    px, py, pv_, ph = xy[keep, 0], xy[keep, 1], volume[keep], hs[keep]
    ip = np.floor((px - x0) / spacing).astype(np.int64)
    jp = np.floor((py - y0) / spacing).astype(np.int64)
    reach = np.ceil(2.0 * ph / spacing).astype(np.int64)  # grid points within a particle's support, per side
    field = np.zeros(nx * ny)
    for r in np.unique(reach):  # one pass per reach: each particle visits only the grid points it can reach
        g = reach == r
        _add_kernels(field, nx, ny, x0, y0, spacing, int(r), px[g], py[g], pv_[g], ph[g], ip[g], jp[g])
    grid = pv.ImageData(dimensions=(nx, ny, 1), spacing=(spacing, spacing, 1.0), origin=(x0, y0, 0.0))
    grid.point_data["indicator"] = field
    return grid


def _add_kernels(field: np.ndarray, nx: int, ny: int, x0: float, y0: float, spacing: float, reach: int,
                 px: np.ndarray, py: np.ndarray, vol: np.ndarray, h: np.ndarray, ip: np.ndarray,
                 jp: np.ndarray) -> None:
    """Add V_j W(|x - x_j|, h_j) of the particles at (px, py) [m] in grid cell (ip, jp) to field (nx * ny, the
    grid's points x-fastest) in place, over the grid points within reach cells of each particle."""
    for di in range(-reach, reach + 2):
        gi = ip + di
        ddx = x0 + gi * spacing - px
        okx = (gi >= 0) & (gi < nx) & (np.abs(ddx) < 2.0 * h)
        for dj in range(-reach, reach + 2):
            gj = jp + dj
            ddy = y0 + gj * spacing - py
            ok = okx & (gj >= 0) & (gj < ny)
            r2 = ddx * ddx + ddy * ddy
            ok &= r2 < 4.0 * h * h
            if not ok.any():
                continue
            hk = h[ok]
            w = cubic_spline_2d(np.sqrt(r2[ok]) / hk, hk) * vol[ok]
            field += np.bincount(gi[ok] + nx * gj[ok], weights=w, minlength=nx * ny)


def _fluid_particles(particles: pv.PolyData, dx: float, h_over_dx: float,
                     rho0: float) -> tuple[np.ndarray, np.ndarray, float | np.ndarray]:
    """The fluid particles (kind 0) of a snapshot: positions xy [m] (n, 2), volumes V_j = m_j / rho_j [m^2] and
    smoothing lengths [m] (the module doc): per particle from the point data "mass" [kg/m] and "h" [m] where the
    snapshot carries both, else m_j = rho0 dx^2 and h = h_over_dx dx for all (a float). rho_j is the point data
    "density" where present and positive, else rho0."""
    pd = particles.point_data
    fluid = np.asarray(pd["kind"]) == 0
    xy = np.asarray(particles.points)[fluid, :2]
    rho = np.asarray(pd["density"], dtype=float)[fluid] if "density" in pd else None
    if "h" in pd and "mass" in pd:
        h = np.asarray(pd["h"], dtype=float)[fluid]
        mass = np.asarray(pd["mass"], dtype=float)[fluid]
        if not (np.all(np.isfinite(h)) and np.all(h > 0) and np.all(np.isfinite(mass)) and np.all(mass > 0)):
            raise ValueError("snapshot point data 'h' / 'mass': a fluid particle's is not a positive number")
        vol = mass / (rho0 if rho is None else np.where(rho > 0, rho, rho0))
        return xy, vol, h
    if rho is not None:
        vol = dx * dx * rho0 / np.where(rho > 0, rho, rho0)  # V = m / rho, m = rho0 dx^2 (per unit depth)
    else:
        vol = np.full(len(xy), dx * dx)
    return xy, vol, h_over_dx * dx


def sph_surface(particles: pv.PolyData, t: float, dx: float, h_over_dx: float = 1.3,
                bounds: tuple[float, float, float, float] | None = None, spacing: float | None = None,
                rho0: float = 1000.0) -> tuple[Surface, pv.ImageData]:
    """The 0.5 iso-line of the fluid volume fraction of an SPH snapshot (see the module doc) and the grid.
    dx [m], h_over_dx [-]: the run's; bounds default to the fluid particles' bounding box plus 3h (the largest
    h_j with per-particle h), spacing to dx/2 (half the smallest particle spacing h_j / h_over_dx)."""
    xy, vol, h = _fluid_particles(particles, dx, h_over_dx, rho0)
    if bounds is None:
        if len(xy) == 0:
            return Surface(t, np.empty((0, 2, 2))), pv.ImageData()
        margin = 3 * float(np.max(h))
        lo, hi = xy.min(axis=0) - margin, xy.max(axis=0) + margin
        bounds = (lo[0], lo[1], hi[0], hi[1])
    if not spacing:
        spacing = 0.5 * float(np.min(h)) / h_over_dx if isinstance(h, np.ndarray) and h.size else 0.5 * dx
    grid = particle_indicator(xy, vol, h, spacing, bounds)
    return surface_from_contour(grid.contour([0.5], scalars="indicator"), t), grid


def foam_slice(mesh: pv.DataSet, z: float | None = None) -> pv.PolyData:
    """The mid-plane slice (normal z, at z or the middle of the slab) of an OpenFOAM internal mesh."""
    zmid = 0.5 * (mesh.bounds[4] + mesh.bounds[5]) if z is None else z
    return mesh.slice(normal="z", origin=(0.0, 0.0, zmid))


def foam_surface(mesh: pv.DataSet, t: float, z: float | None = None) -> tuple[Surface, pv.PolyData]:
    """The alpha.water = 0.5 iso-line of the mid-plane slice of an OpenFOAM internal mesh, and the slice."""
    sl = foam_slice(mesh, z)
    if "alpha.water" not in sl.point_data:
        sl = sl.cell_data_to_point_data(pass_cell_data=True)
    return surface_from_contour(sl.contour([0.5], scalars="alpha.water"), t), sl


@dataclass(frozen=True)
class Profiles:
    """Surfaces read off on stations x [m] over the frames of a window: head at the gauge [m] per frame,
    upper and lower nappe elevations y [m] per frame and station (NaN where not found)."""

    t: np.ndarray  # (n_frames,) [s]
    x: np.ndarray  # (n_stations,) [m]
    head: np.ndarray  # (n_frames,) [m]
    upper: np.ndarray  # (n_frames, n_stations) [m]
    lower: np.ndarray  # (n_frames, n_stations) [m]

    def stat(self, which: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Time mean, min and max (the envelope) over the frames of 'upper' or 'lower', per station;
        NaN where no frame found it."""
        a = getattr(self, which)
        ok = np.isfinite(a).any(axis=0)
        mean = np.full(a.shape[1], np.nan)
        lo = mean.copy()
        hi = mean.copy()
        if ok.any():
            mean[ok] = np.nanmean(a[:, ok], axis=0)
            lo[ok] = np.nanmin(a[:, ok], axis=0)
            hi[ok] = np.nanmax(a[:, ok], axis=0)
        return mean, lo, hi


def read_off(surfaces: list[Surface], x: np.ndarray, min_thickness: float = 0.0,
             x_gauge: float = GAUGE_X) -> Profiles:
    """Head at x_gauge and upper / lower nappe at stations x [m] (lower only for x > 0) of each surface."""
    x = np.asarray(x, dtype=float)
    n = len(surfaces)
    head = np.full(n, np.nan)
    upper = np.full((n, len(x)), np.nan)
    lower = np.full((n, len(x)), np.nan)
    for i, s in enumerate(surfaces):
        head[i] = s.column(x_gauge, min_thickness)[0]
        for k, xk in enumerate(x):
            top, bottom = s.column(float(xk), min_thickness)
            upper[i, k] = top
            if xk > 0.0:
                lower[i, k] = bottom
    return Profiles(np.array([s.t for s in surfaces]), x, head, upper, lower)
