"""The state of an SPH run's nappe over its settled window: what the water in the jet feels, read off the particles.

A ventilated nappe is a free jet: air at the atmosphere's pressure on both faces, so the water in it is near
zero (gauge) pressure once it has left the crest, and its thickness follows from Eqs. 1-2. An SPH jet held by
suction (negative pressure: the tensile side of the equation of state, particles pulled towards each other and
towards the wall) is drawn in towards the weir, thinner and lower, and passes the discharge at a lower head.
This module measures that, per run, over the frames of the settled window (the fluid particles, kind 0):

- the crest zone, 0 <= x < 0.25 h, and the jet, 0.25 h <= x < 1.5 h (Eq. 2's range), each the fluid between
  0.3 h below Eq. 2 and 0.3 h above Eq. 1 (spray further off is left out): the mean pressure [Pa], its 5 %
  quantile, the share of particles under suction (p < -0.01 rho0 g h, the hydrostatic pressure of 1 % of the
  head), the mean density error rho / rho0 - 1, and the mean Bernoulli head E = y + |u|^2 / (2 g) + p / (rho0 g)
  above the crest in units of h;
- the same in the approach, the fluid column within 0.25 h of the head gauge (x = GAUGE_X): an inviscid flow
  carries its approach's Bernoulli head (h plus the approach velocity's head) into the jet, so the jet's E
  below the approach's is head lost on the way, to the scheme's dissipation or to suction in the nappe;
- the nappe's thickness (upper minus lower nappe of the time-mean profiles, compare.surfaces) at x = 0.5 h and
  1.0 h, in units of h, beside Eqs. 1-2's;
- how hard the wall pushes on the water that turns over the crest [Pa], over the wall within 2 h of the crest:
  a dynamic wall's particles carry a pressure (their mean); a repulsive wall's (Monaghan 1994, sph/
  boundary_repulsive.h) carry none, so its push is the Lennard-Jones force of those wall particles on the fluid,
  m_i |f_i| summed over the fluid particles, per length of that wall (its particles times their spacing r0);
- how far the water keeps from the plate's upstream face below the crest (y/h in FACE_ROWS): per row of
  height dx the fluid particle nearest the face, the mean of their distances from it in units of that
  particle's own spacing. Fluid and wall on one lattice with the wall line half-way read 0.5; more is a gap that
  the wall's pressure holds open (dynamic boundary particles are known for one, English et al. 2021), and moves
  the face, where the flow turns up towards the crest, upstream by the excess.

dx is the run's numerics.dx. A snapshot with particle refinement carries each particle's smoothing length "h"
[m] and mass "mass" [kg/m] (spacing h / (h/dx): dx/2 inside a refinement box); the push then takes each fluid
particle's own m_i and the face distance its own spacing. Without them every particle has spacing dx and the
mass summary.json records (numerics.mass, else rho0 dx^2).
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from .analysis import Analysis
from weirlab.reference import CREST, GAUGE_X, G, lower_nappe, upper_nappe

CREST_ZONE = (0.0, 0.25)  # [x/h] the water turning over the crest
JET_ZONE = (0.25, 1.5)  # [x/h] the free jet, to the end of Eq. 2's range
APPROACH = 0.25  # [h] half-width of the approach column around the head gauge
MARGIN = 0.3  # [h] the band around Eqs. 1-2 the particles are taken from
SUCTION = 0.01  # [rho0 g h] a particle below -SUCTION rho0 g h is under suction
STATIONS = (0.5, 1.0)  # [x/h] where the thickness is read
FACE_ROWS = (-0.5, -0.05)  # [y/h] the rows beside the plate's upstream face where the water's distance is read
FRAMES = 10  # frames of the settled window read (evenly spread)
RHO0 = 1000.0  # [kg/m^3] physics.rho0 of a run whose summary.json does not record it


@dataclass(frozen=True)
class Zone:
    n: int  # particle samples over the frames
    p_mean: float  # [Pa]
    p_q05: float  # [Pa] 5 % quantile
    suction: float  # [-] share of the samples with p < -SUCTION rho0 g h
    rho_err: float  # [-] mean rho / rho0 - 1
    energy: float  # [h] mean Bernoulli head y + |u|^2 / (2 g) + p / (rho0 g) above the crest, over h


@dataclass(frozen=True)
class NappeState:
    frames: int
    approach: Zone
    crest: Zone
    jet: Zone
    thickness: dict[str, float]  # "x/h" -> (upper - lower) / h of the mean profiles
    thickness_eq: dict[str, float]  # the same of Eqs. 1-2
    wall_p_crest: float  # [Pa] the wall's push within 2 h of the crest (module doc; NaN: a wall that carries none)
    # [particle spacing] the water's mean distance from the upstream face below the crest (0.5: none), each row's
    # in units of the spacing of the particle nearest the face (dx; dx/2 inside a refinement box)
    face_gap: float = math.nan

    def to_json(self) -> dict:
        """a plain dict, NaN as None (the record is strict JSON)"""
        def clean(v):
            if isinstance(v, dict):
                return {k: clean(x) for k, x in v.items()}
            return None if isinstance(v, float) and not math.isfinite(v) else v
        return clean(asdict(self))


def _zone(x: np.ndarray, y: np.ndarray, p: np.ndarray, rho: np.ndarray, e: np.ndarray, h: float, rho0: float,
          sel: np.ndarray) -> Zone:
    n = int(sel.sum())
    if n == 0:
        return Zone(0, math.nan, math.nan, math.nan, math.nan, math.nan)
    ps = p[sel]
    return Zone(n, float(ps.mean()), float(np.quantile(ps, 0.05)), float(np.mean(ps < -SUCTION * rho0 * G * h)),
                float(np.mean(rho[sel] / rho0 - 1.0)), float(np.mean(e[sel]) / h))


def _in_nappe(x: np.ndarray, y: np.ndarray, h: float, zone: tuple[float, float]) -> np.ndarray:
    """the particles of x/h in zone, between MARGIN below Eq. 2 and MARGIN above Eq. 1"""
    xh, yh = x / h, y / h
    sel = (xh >= zone[0]) & (xh < zone[1])
    return sel & (yh > lower_nappe(np.clip(xh, 0.0, None)) - MARGIN) & (yh < upper_nappe(xh) + MARGIN)


def repulsive_push(fluid: np.ndarray, wall: np.ndarray, D: float, r0: float, mass: float | np.ndarray) -> float:
    """The push [Pa] of repulsive wall particles at wall (n, 2) [m] on fluid particles at fluid (m, 2) [m] of
    mass [kg/m] (one for all, or per fluid particle, (m,)): sum_i m_i |f_i|, f_i = sum_b D [(r0/r)^12 - (r0/r)^4]
    r_ib / r^2 for r < r0 (Monaghan 1994, sph/boundary_repulsive.h; D [m^2/s^2], r0 [m]), over the wall's length
    n r0. NaN without wall particles."""
    if len(wall) == 0:
        return math.nan
    d = fluid[:, None, :] - wall[None, :, :]  # r_ib
    r2 = np.sum(d * d, axis=2)
    with np.errstate(divide="ignore", invalid="ignore"):
        s2 = (r0 * r0 / r2) ** 2
        k = np.where((r2 < r0 * r0) & (r2 > 0), D * (s2 ** 3 - s2) / r2, 0.0)
    f = np.sum(k[:, :, None] * d, axis=1)  # per unit mass, on each fluid particle [m/s^2]
    fa = np.hypot(f[:, 0], f[:, 1])
    total = mass * np.sum(fa) if np.ndim(mass) == 0 else np.sum(np.asarray(mass, dtype=float) * fa)
    return float(total / (len(wall) * r0))


def face_gap(x: np.ndarray, y: np.ndarray, h: float, dx: float, spacing: np.ndarray | None = None) -> float:
    """The mean distance from the plate's upstream face (x = 0) of the fluid particle nearest to it, over the
    rows of height dx [m] with y/h in FACE_ROWS (x, y [m] from the crest; the particles of one frame; h [m] the
    head), each in units of that particle's spacing [m] (spacing, per particle; None: dx for all) [-]. NaN where
    no row holds water within h of the face."""
    near = (x < 0.0) & (x > -h)
    d: list[float] = []  # [m] per row
    own: list[float] = []  # [m] the spacing of that row's particle
    for y0 in np.arange(FACE_ROWS[0] * h, FACE_ROWS[1] * h - 0.5 * dx, dx):
        row = np.flatnonzero(near & (y >= y0) & (y < y0 + dx))
        if row.size:
            k = row[np.argmax(x[row])]
            d.append(-float(x[k]))
            own.append(dx if spacing is None else float(spacing[k]))
    if not d:
        return math.nan
    return float(np.mean(d) / dx) if spacing is None else float(np.mean(np.asarray(d) / np.asarray(own)))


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
    # the coarse kernel's reach (an SPH run always has h / dx): the wall zone at the crest, of one size in metres
    # with or without refinement (with it the coarse level's is the largest reach)
    support = 2.0 * run.h_over_dx * run.resolution
    num = run.summary.get("numerics") or {}
    lj = None  # (D, r0, mass) of a repulsive wall, as summary.json records them
    if num.get("boundary") == "repulsive" and "repulsive_D" in num and "repulsive_r0" in num:
        lj = (float(num["repulsive_D"]), float(num["repulsive_r0"]), float(num.get("mass", rho0 * run.resolution ** 2)))
    parts: dict[str, list[np.ndarray]] = {k: [] for k in ("x", "y", "p", "rho", "u2")}
    wall: list[float] = []
    gaps: list[float] = []
    for i in idx:
        m = run.sph_particles(int(i))
        kind = np.asarray(m.point_data["kind"])
        xy = np.asarray(m.points)[:, :2] - np.asarray(CREST)
        p = np.asarray(m.point_data["pressure"], float)
        rho = np.asarray(m.point_data["density"], float)
        u = np.asarray(m.point_data["velocity"], float)[:, :2]
        fl = kind == 0
        # particle refinement: each particle's own spacing [m] and mass [kg/m] (module doc); else dx and lj's
        own_s = np.asarray(m.point_data["h"], float) / run.h_over_dx if "h" in m.point_data else None
        own_m = np.asarray(m.point_data["mass"], float) if "mass" in m.point_data else None
        for k, v in (("x", xy[fl, 0]), ("y", xy[fl, 1]), ("p", p[fl]), ("rho", rho[fl]),
                     ("u2", np.sum(u[fl] ** 2, axis=1))):
            parts[k].append(v)
        # the local particles at the face: their own spacing (dx/2 in a refinement box), rows of height dx
        gaps.append(face_gap(xy[fl, 0], xy[fl, 1], h, run.resolution, None if own_s is None else own_s[fl]))
        r = np.hypot(xy[:, 0], xy[:, 1])  # from the crest
        near = (kind == 1) & (r < support)
        if lj is not None and near.any():
            close = fl & (r < support + lj[1])
            mass = lj[2] if own_m is None else own_m[close]
            wall.append(repulsive_push(xy[close], xy[near], lj[0], lj[1], mass))
        elif near.any() and np.any(p[near] != 0.0):
            wall.append(float(p[near].mean()))
    x, y, p, rho, u2 = (np.concatenate(parts[k]) for k in ("x", "y", "p", "rho", "u2"))
    e = y + u2 / (2.0 * G) + p / (rho0 * G)  # [m] Bernoulli head above the crest
    st = a.profiles
    up, lo = st.stat("upper")[0], st.stat("lower")[0]
    thick, thick_eq = {}, {}
    for s in STATIONS:
        j = int(np.argmin(np.abs(st.x - s * h)))
        thick[f"{s:g}"] = float((up[j] - lo[j]) / h)
        thick_eq[f"{s:g}"] = float(upper_nappe(s) - lower_nappe(s))
    approach = np.abs(x - (GAUGE_X - CREST[0])) < APPROACH * h
    return NappeState(int(idx.size), _zone(x, y, p, rho, e, h, rho0, approach),
                      _zone(x, y, p, rho, e, h, rho0, _in_nappe(x, y, h, CREST_ZONE)),
                      _zone(x, y, p, rho, e, h, rho0, _in_nappe(x, y, h, JET_ZONE)),
                      thick, thick_eq, float(np.mean(wall)) if wall else math.nan,
                      float(np.nanmean(gaps)) if np.isfinite(gaps).any() else math.nan)
