"""The state of an SPH run's nappe over its settled window: what the water in the jet feels, read off the particles.

A ventilated nappe is a free jet: air at the atmosphere's pressure on both faces, so the water in it is near
zero (gauge) pressure once it has left the crest, and its thickness follows from Eqs. 1-2. An SPH jet held by
suction (negative pressure: the tensile side of the equation of state, particles pulled towards each other and
towards the wall) is drawn in towards the weir, thinner and lower, and passes the discharge at a lower head.
This module measures that, per run, over the frames of the settled window (the fluid particles, kind 0):

- the crest zone, 0 <= x < 0.25 h, and the jet, 0.25 h <= x < 1.5 h (Eq. 2's range), each the fluid between
  0.3 h below Eq. 2 and 0.3 h above Eq. 1 (spray further off is left out): the mean pressure [Pa], its 5 %
  quantile, the share of particles under suction (p < -0.01 rho0 g h, the hydrostatic pressure of 1 % of the
  head), the mean density error rho / rho0 - 1;
- the nappe's thickness (upper minus lower nappe of the time-mean profiles, compare.surfaces) at x = 0.5 h and
  1.0 h, in units of h, beside Eqs. 1-2's;
- the boundary particles' mean pressure within 2 h of the crest (dynamic walls carry a pressure; other walls
  NaN): how hard the wall pushes on the water that turns over the crest.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from .analysis import Analysis
from weirlab.reference import CREST, G, lower_nappe, upper_nappe

CREST_ZONE = (0.0, 0.25)  # [x/h] the water turning over the crest
JET_ZONE = (0.25, 1.5)  # [x/h] the free jet, to the end of Eq. 2's range
MARGIN = 0.3  # [h] the band around Eqs. 1-2 the particles are taken from
SUCTION = 0.01  # [rho0 g h] a particle below -SUCTION rho0 g h is under suction
STATIONS = (0.5, 1.0)  # [x/h] where the thickness is read
FRAMES = 10  # frames of the settled window read (evenly spread)
RHO0 = 1000.0  # [kg/m^3] physics.rho0 of a run whose summary.json does not record it


@dataclass(frozen=True)
class Zone:
    n: int  # particle samples over the frames
    p_mean: float  # [Pa]
    p_q05: float  # [Pa] 5 % quantile
    suction: float  # [-] share of the samples with p < -SUCTION rho0 g h
    rho_err: float  # [-] mean rho / rho0 - 1


@dataclass(frozen=True)
class NappeState:
    frames: int
    crest: Zone
    jet: Zone
    thickness: dict[str, float]  # "x/h" -> (upper - lower) / h of the mean profiles
    thickness_eq: dict[str, float]  # the same of Eqs. 1-2
    wall_p_crest: float  # [Pa] mean pressure of the boundary particles within 2 h of the crest (NaN: none carry one)

    def to_json(self) -> dict:
        """a plain dict, NaN as None (the record is strict JSON)"""
        def clean(v):
            if isinstance(v, dict):
                return {k: clean(x) for k, x in v.items()}
            return None if isinstance(v, float) and not math.isfinite(v) else v
        return clean(asdict(self))


def _zone(x: np.ndarray, y: np.ndarray, p: np.ndarray, rho: np.ndarray, h: float, rho0: float,
          zone: tuple[float, float]) -> Zone:
    xh, yh = x / h, y / h
    sel = (xh >= zone[0]) & (xh < zone[1])
    sel &= (yh > lower_nappe(np.clip(xh, 0.0, None)) - MARGIN) & (yh < upper_nappe(xh) + MARGIN)
    n = int(sel.sum())
    if n == 0:
        return Zone(0, math.nan, math.nan, math.nan, math.nan)
    ps = p[sel]
    return Zone(n, float(ps.mean()), float(np.quantile(ps, 0.05)), float(np.mean(ps < -SUCTION * rho0 * G * h)),
                float(np.mean(rho[sel] / rho0 - 1.0)))


def nappe_state(a: Analysis, frames: int = FRAMES) -> NappeState:
    """The nappe's state of an analysed SPH run (compare.analysis.analyse over its settled window)."""
    run = a.run
    if run.solver != "sph":
        raise ValueError(f"{run.name}: the nappe state is read off SPH particles")
    h = a.head
    idx = a.frames
    if idx.size > frames:
        idx = idx[np.unique(np.linspace(0, idx.size - 1, frames).round().astype(int))]
    rho0 = float((run.summary.get("physics") or {}).get("rho0", RHO0))
    support = 2.0 * run.h_over_dx * run.resolution  # the kernel's reach (an SPH run always has h / dx)
    parts: dict[str, list[np.ndarray]] = {k: [] for k in ("x", "y", "p", "rho")}
    wall: list[float] = []
    for i in idx:
        m = run.sph_particles(int(i))
        kind = np.asarray(m.point_data["kind"])
        xy = np.asarray(m.points)[:, :2] - np.asarray(CREST)
        p = np.asarray(m.point_data["pressure"], float)
        rho = np.asarray(m.point_data["density"], float)
        fl = kind == 0
        for k, v in (("x", xy[fl, 0]), ("y", xy[fl, 1]), ("p", p[fl]), ("rho", rho[fl])):
            parts[k].append(v)
        near = (kind == 1) & (np.hypot(xy[:, 0], xy[:, 1]) < support)
        if near.any() and np.any(p[near] != 0.0):
            wall.append(float(p[near].mean()))
    x, y, p, rho = (np.concatenate(parts[k]) for k in ("x", "y", "p", "rho"))
    st = a.profiles
    up, lo = st.stat("upper")[0], st.stat("lower")[0]
    thick, thick_eq = {}, {}
    for s in STATIONS:
        j = int(np.argmin(np.abs(st.x - s * h)))
        thick[f"{s:g}"] = float((up[j] - lo[j]) / h)
        thick_eq[f"{s:g}"] = float(upper_nappe(s) - lower_nappe(s))
    return NappeState(int(idx.size), _zone(x, y, p, rho, h, rho0, CREST_ZONE), _zone(x, y, p, rho, h, rho0, JET_ZONE),
                      thick, thick_eq, float(np.mean(wall)) if wall else math.nan)
