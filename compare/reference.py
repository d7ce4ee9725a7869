"""Reference data: the paper's nappe equations, the measured and the paper's SPH heads, the classical
sharp-crested weir equations. Every number carries its source; see /work/shared/reference/validation-data.md.

Coordinates are the paper's: origin at the crest, x downstream, y up, both divided by the upstream head h.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

G = 9.81  # gravity [m/s^2] (the value the reference table's heads were solved with)
WEIR_HEIGHT = 2.8  # P, weir height above the reservoir floor [m] (paper, section 2.1)
FLUME_WIDTH = 0.2  # b, flume / spillway width [m] (paper, section 2.1); a 2D run carries q = Q / b
GAUGE_X = -1.5  # head-gauge station [m] (paper: h measured 1.5 m upstream of the crest)

UPPER_RANGE = (-1.0, 2.0)  # validity of Eq. 1 in x/h [-] (open interval)
LOWER_RANGE = (0.0, 1.5)  # validity of Eq. 2 in x/h [-] (open interval)

# Measured upstream heads [m] by discharge [m^3/s] (paper, sections 2 and 4, Table 2).
MEASURED_HEAD: dict[float, float] = {0.156: 0.565, 0.111: 0.474, 0.089: 0.406}


@dataclass(frozen=True)
class PaperRun:
    """One of the paper's SPH simulations (Table 1) and the head it reported (section 4, Table 2)."""

    name: str
    Q: float  # discharge [m^3/s]
    z: float  # initial water depth above the reservoir floor [m]
    head: float  # the paper's SPH upstream head [m]


PAPER_SPH: tuple[PaperRun, ...] = (
    PaperRun("A1", 0.156, 3.3, 0.562),
    PaperRun("A2", 0.156, 3.0, 0.559),
    PaperRun("A3", 0.156, 2.8, 0.554),
    PaperRun("B1", 0.089, 2.8, 0.391),
    PaperRun("B2", 0.111, 3.0, 0.451),
)

# WES / USBR standard crest as a lower nappe, in sharp-crest units (validation-data.md: a recollection,
# not a quote): apex about 0.11 h above the crest at about x = 0.25 h.
WES_APEX = (0.25, 0.11)  # (x/h, y/h) [-]

_EQ1 = (-0.0455, -0.2269, -0.2217, 0.8729)  # Eq. 1 coefficients, highest power first
_EQ2 = (-0.2871, 1.1018, -1.9044, 0.8773, 0.0217)  # Eq. 2 coefficients, highest power first


def upper_nappe(xh: np.ndarray | float) -> np.ndarray:
    """Eq. 1 (cubic): the UPPER nappe y/h at x/h, valid for -1 < x/h < 2 (not checked here)."""
    return np.polyval(_EQ1, np.asarray(xh, dtype=float))


def lower_nappe(xh: np.ndarray | float) -> np.ndarray:
    """Eq. 2 (quartic): the LOWER nappe y/h at x/h, valid for 0 < x/h < 1.5 (not checked here)."""
    return np.polyval(_EQ2, np.asarray(xh, dtype=float))


def lower_nappe_apex() -> tuple[float, float]:
    """The apex (x/h, y/h) of Eq. 2 inside its validity range: the root of dy/dx with negative curvature."""
    d1 = np.polyder(_EQ2)
    d2 = np.polyder(_EQ2, 2)
    for r in np.roots(d1):
        if abs(r.imag) < 1e-12 and LOWER_RANGE[0] < r.real < LOWER_RANGE[1] and np.polyval(d2, r.real) < 0:
            return float(r.real), float(np.polyval(_EQ2, r.real))
    raise RuntimeError("Eq. 2 has no apex in its validity range")  # cannot happen with the printed coefficients


@dataclass(frozen=True)
class WeirEquation:
    """A sharp-crested weir equation Q = Cd (2/3) sqrt(2g) b (h + dh)^1.5 with Cd = cd(h, P)."""

    name: str
    source: str
    validity: str
    cd: Callable[[float, float], float]  # discharge coefficient [-] from head h [m] and weir height P [m]
    dh: float = 0.0  # head correction [m] (Kindsvater-Carter: +0.001 m)

    def discharge(self, h: float, P: float = WEIR_HEIGHT, b: float = FLUME_WIDTH) -> float:
        """Q [m^3/s] over a weir of height P [m] and width b [m] at head h [m]."""
        return self.cd(h, P) * (2.0 / 3.0) * math.sqrt(2.0 * G) * b * (h + self.dh) ** 1.5

    def head(self, Q: float, P: float = WEIR_HEIGHT, b: float = FLUME_WIDTH) -> float:
        """The head h [m] at discharge Q [m^3/s], solved by bisection (Q(h) increases with h)."""
        if not Q > 0:
            raise ValueError(f"{self.name}: discharge must be > 0 (got Q={Q})")
        lo, hi = 1e-4, 0.01
        while self.discharge(hi, P, b) < Q:
            hi *= 2.0
            if hi > 1e3:
                raise ValueError(f"{self.name}: no head found for Q={Q}")
        for _ in range(200):
            mid = 0.5 * (lo + hi)
            if self.discharge(mid, P, b) < Q:
                lo = mid
            else:
                hi = mid
            if hi - lo < 1e-12:
                break
        return 0.5 * (lo + hi)


WEIR_EQUATIONS: tuple[WeirEquation, ...] = (
    WeirEquation("Rehbock 1929", "common textbooks", "textbook form",
                 lambda h, P: 0.611 + 0.08 * h / P),
    WeirEquation("Kindsvater-Carter", "Kindsvater & Carter 1957 (via Blevins), full width",
                 "h > 0.03 m, h/P < 2",
                 lambda h, P: 0.602 + 0.075 * h / P, dh=0.001),
    WeirEquation("SIA", "SIA 1924; Suez water handbook", "0.025 < h < 0.80 m, P > h",
                 lambda h, P: 0.615 * (1.0 + 1.0 / (1000.0 * h + 1.6)) * (1.0 + 0.5 * (h / (h + P)) ** 2)),
)


def weir_band(Q: float, P: float = WEIR_HEIGHT, b: float = FLUME_WIDTH) -> tuple[float, float]:
    """(lowest, highest) head [m] of the weir equations at Q [m^3/s] over a weir of height P [m]."""
    hs = [e.head(Q, P, b) for e in WEIR_EQUATIONS]
    return min(hs), max(hs)


def band_error(h: float | None, band: tuple[float, float] | None) -> float | None:
    """Relative distance of a head h to a band (lo, hi): 0 inside, (h - lo)/lo below, (h - hi)/hi above."""
    if h is None or band is None:
        return None
    lo, hi = band
    return (h - lo) / lo if h < lo else ((h - hi) / hi if h > hi else 0.0)


def measured_head(Q: float | None, rtol: float = 0.01) -> float | None:
    """The measured head [m] at discharge Q [m^3/s] if Q is one of the measured ones (within rtol), else None."""
    if Q is None:
        return None
    for q, h in MEASURED_HEAD.items():
        if abs(Q - q) <= rtol * q:
            return h
    return None


def paper_sph(Q: float | None, rtol: float = 0.01) -> tuple[PaperRun, ...]:
    """The paper's SPH runs at discharge Q [m^3/s] (within rtol)."""
    if Q is None:
        return ()
    return tuple(r for r in PAPER_SPH if abs(Q - r.Q) <= rtol * r.Q)
