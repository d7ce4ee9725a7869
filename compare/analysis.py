"""One run analysed over its window: the frames' surfaces read off on stations, the run's head."""
from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass

import numpy as np

from .readers import Run, RunError
from weirlab.reference import GAUGE_X, WEIR_EQUATIONS, measured_head
from .surfaces import Profiles, Surface, foam_surface, read_off, sph_surface

N_STATIONS = 221  # stations over x in [-1.2 H, 2.2 H] [-]
MAX_FRAMES = 200  # at most this many frames per window, evenly spread [-]


@dataclass
class Analysis:
    """A run over its window: surfaces, profiles on stations, the head (probe and surface)."""

    run: Run
    window: tuple[float, float]  # [s]
    window_source: str  # where the window came from
    frames: np.ndarray  # indices of the frames used
    profiles: Profiles
    last_surface: Surface  # the surface of the last frame used (for the field figures)
    head_probe: float  # [m] mean of the run's gauge record over the window (NaN if none)
    head_probe_std: float  # [m]
    head_surface: float  # [m] mean over the frames of the surface's elevation at the gauge
    min_thickness: float  # [m] thinnest water column kept (2 dx or 2 cells)
    occupancy: np.ndarray | None = None  # SPH: frames with a fluid particle in each dx-square bin, (ny, nx)
    occupancy_extent: tuple[float, float, float, float] | None = None  # its (xmin, xmax, ymin, ymax) [m]

    @property
    def head(self) -> float:
        """The run's own head [m]: its gauge record over the window, else the surfaces' gauge elevation."""
        return self.head_probe if math.isfinite(self.head_probe) else self.head_surface


def _progress(msg: str) -> None:
    if sys.stderr.isatty():
        sys.stderr.write("\r" + msg)
        sys.stderr.flush()


def head_scale(run: Run, head_probe: float) -> float:
    """A length H [m] that bounds the heads expected for this run (for stations and grids)."""
    cands = [head_probe] if math.isfinite(head_probe) else []
    hm = measured_head(run.Q)
    if hm:
        cands.append(hm)
    if run.Q:
        cands.append(WEIR_EQUATIONS[0].head(run.Q))
    if not cands:
        raise RunError(f"{run.path}: no head in the gauge record and no discharge Q: cannot place stations")
    return max(cands)


def analyse(run: Run, window: tuple[float, float] | None = None, max_frames: int = MAX_FRAMES,
            n_stations: int = N_STATIONS) -> Analysis:
    """Surfaces of the frames in the window (default: the run's settled window) read off on stations."""
    win, source = run.window(window)
    idx = run.frames_in(win)
    if idx.size == 0:
        ft = run.frame_times
        have = f"{ft[0]:g}..{ft[-1]:g} s" if ft.size else "none"
        raise RunError(f"{run.path}: no frame in the window {win[0]:g}..{win[1]:g} s ({source}); frames: {have}")
    if idx.size > max_frames:
        idx = idx[np.unique(np.linspace(0, idx.size - 1, max_frames).round().astype(int))]
    sel = (run.probe_t >= win[0] - 1e-9) & (run.probe_t <= win[1] + 1e-9) & np.isfinite(run.probe_head)
    hp = float(np.mean(run.probe_head[sel])) if sel.any() else math.nan
    hs = float(np.std(run.probe_head[sel])) if sel.any() else math.nan
    H = head_scale(run, hp)
    x = np.linspace(-1.2 * H, 2.2 * H, n_stations)
    bounds = (min(GAUGE_X, x[0]) - 0.1, -2.0 * H - 0.1, x[-1] + 0.1, 1.3 * H + 0.1)
    min_thick = 2.0 * run.resolution  # the nominal dx (numerics.dx, the coarse level with refinement boxes)
    surfaces: list[Surface] = []
    occ = None
    if run.solver == "sph":  # superposition of the fluid particles over the window (the paper's Fig. 6), bins of
        # the nominal dx also where refinement boxes hold particles at dx/2
        ex = (bounds[0], bounds[2], bounds[1], bounds[3])
        bx = np.arange(ex[0], ex[1] + run.resolution, run.resolution)
        by = np.arange(ex[2], ex[3] + run.resolution, run.resolution)
        occ = np.zeros((by.size - 1, bx.size - 1), dtype=np.int32)
    t_start = time.monotonic()
    for n, i in enumerate(idx):
        t = float(run.frame_times[i])
        if run.solver == "sph":
            particles = run.sph_particles(int(i))
            s, _ = sph_surface(particles, t, run.resolution, run.h_over_dx or 1.3, bounds)
            xy = np.asarray(particles.points)[np.asarray(particles.point_data["kind"]) == 0, :2]
            hist, _, _ = np.histogram2d(xy[:, 1], xy[:, 0], bins=(by, bx))
            occ += hist > 0
        else:
            s, _ = foam_surface(run.foam_mesh(int(i)), t)
        surfaces.append(s)
        el = time.monotonic() - t_start
        eta = el / (n + 1) * (idx.size - n - 1)
        _progress(f"compare: {run.name}: frame {n + 1}/{idx.size} (t={t:g} s), ETA {eta:.0f} s   ")
    _progress("\n")
    prof = read_off(surfaces, x, min_thick)
    hsurf = float(np.nanmean(prof.head)) if np.isfinite(prof.head).any() else math.nan
    return Analysis(run, win, source, idx, prof, surfaces[-1], hp, hs, hsurf, min_thick, occ,
                    (bx[0], bx[-1], by[0], by[-1]) if occ is not None else None)
