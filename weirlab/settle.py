"""The steady-head rule, one definition for both solvers (the SPH core implements the same rule in C,
sph/steady.c, and gets its parameters from scene.json; the OpenFOAM driver applies this module).

A probe series y(t) has settled at the first sample time t >= t_min + 2 W (and t - t_first >= 2 W) at
which the means of y over the two consecutive windows [t - 2W, t - W) and [t - W, t] differ by less than
tol. The settled value is the mean of y over [t_settled - W, t_end]. Units: t and W in seconds, y and tol
in metres.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# The rule both solvers' weir runs use; sph/WEIR.md and foam_cases/README.md give the measurements behind it.
WINDOW = 2.0  # W [s]: about one seiche period of the reservoir, 2 L / sqrt(g (P + h)) = 1.2-2.3 s
TOL = 0.002  # [m]: above the SPH probe's noise of a difference of two 2 s means; the VOF head at the stop
             # is the same within 0.1 mm as with 0.5 mm (A2, 4 cm), 3 mm stops it 1.2 mm short
T_MIN = 6.0  # [s]: past the first slow dip of the SPH level after the start from Table 1's depth
RULE: dict[str, float] = {"window": WINDOW, "tol": TOL, "t_min": T_MIN}


@dataclass(frozen=True)
class Steady:
    settled: bool
    t_settled: float | None  # [s] first time the rule holds; None if never
    window: tuple[float, float] | None  # [s] averaging window [t_settled - W, t_end]
    mean: float | None  # [m] mean over the window
    std: float | None  # [m] standard deviation over the window

    def as_dict(self) -> dict:
        return {
            "settled": self.settled,
            "t_settled": self.t_settled,
            "window": list(self.window) if self.window else None,
            "mean": self.mean,
            "std": self.std,
        }


def settle(t: np.ndarray, y: np.ndarray, window: float, tol: float, t_min: float = 0.0) -> Steady:
    """Apply the steady rule to samples y(t) (NaN samples are ignored); ``settle(t, y, **RULE)`` is the
    weir runs' rule."""
    if window <= 0 or tol <= 0:
        raise ValueError(f"settle: window and tol must be > 0 (got window={window}, tol={tol})")
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if t.shape != y.shape:
        raise ValueError(f"settle: t and y differ in shape ({t.shape} vs {y.shape})")
    ok = np.isfinite(t) & np.isfinite(y)
    t, y = t[ok], y[ok]
    if t.size > 1 and np.any(np.diff(t) < 0):  # e.g. a restarted run's records: take the samples in time order
        order = np.argsort(t, kind="stable")
        t, y = t[order], y[order]
    if t.size == 0:
        return Steady(False, None, None, None, None)
    c = np.concatenate([[0.0], np.cumsum(y)])  # prefix sums for O(n) window means
    for k, tk in enumerate(t):
        if tk < t_min + 2.0 * window or tk - t[0] < 2.0 * window:
            continue
        i0 = np.searchsorted(t, tk - 2.0 * window, side="left")
        i1 = np.searchsorted(t, tk - window, side="left")
        i2 = k + 1
        if i1 <= i0 or i2 <= i1:
            continue
        m_old = (c[i1] - c[i0]) / (i1 - i0)
        m_new = (c[i2] - c[i1]) / (i2 - i1)
        if abs(m_new - m_old) < tol:
            sel = t >= tk - window
            return Steady(True, float(tk), (float(tk - window), float(t[-1])),
                          float(np.mean(y[sel])), float(np.std(y[sel])))
    return Steady(False, None, None, None, None)
