"""Observed order of convergence of a head in the resolution (particle spacing or cell size).

``fit_order(res, head)`` fits h(res) = h0 + C res^p to three or more (resolution [m], head [m]) pairs: for
exactly three it is the generalised Richardson extrapolation of Roache (1998) and Celik et al. (2008, J.
Fluids Eng. 130, 078001: the ASME procedure), which needs no constant refinement ratio; for more it is the
least-squares fit. ``gci_fine`` is Celik et al.'s grid convergence index of the finest head (Eq. 5 there,
safety factor 1.25): a band around the finest head that holds the extrapolated one for an asymptotic
sequence. ``extrapolate_two`` is the two-resolution Richardson extrapolation with an order observed elsewhere
(Roache 1998: then the safety factor is 3). The sequence is ``monotone`` when the successive differences keep their sign, ``oscillatory``
when they alternate (no order is defined: p and h0 are then None), ``flat`` when the heads agree to round-off.

The validation page (compare.validation) and the sweep (studies.sweep) both call it.
"""
from __future__ import annotations

import numpy as np

P_RANGE = (0.25, 6.0)  # [-] the orders searched; a fit at either end says the heads are not asymptotic
GCI_SAFETY = 1.25  # [-] Celik et al. (2008), three or more grids
GCI_SAFETY_TWO = 3.0  # [-] Roache (1998), two grids with an order not observed on them


def _kind(r: np.ndarray, h: np.ndarray) -> str:
    o = np.argsort(r)
    d = np.diff(h[o])
    if np.all(np.abs(d) <= 1e-12 * max(1.0, float(np.max(np.abs(h))))):
        return "flat"
    s = np.sign(d[np.abs(d) > 0])
    return "monotone" if np.all(s == s[0]) else "oscillatory"


def fit_order(res: list[float], head: list[float]) -> dict | None:
    """Fit h(res) = h0 + C res^p (least squares over p in P_RANGE, h0 and C linear at each p) to three or
    more (resolution [m], head [m]) pairs with distinct resolutions. Returns {'p', 'h0', 'C', 'rms', 'n',
    'at_bound', 'kind', 'gci_fine'} or None (fewer than three resolutions). For an oscillatory sequence 'p',
    'h0', 'C' and 'gci_fine' are None; for a flat one p is None and h0 the common head."""
    r = np.asarray(res, dtype=float)
    h = np.asarray(head, dtype=float)
    ok = np.isfinite(r) & np.isfinite(h) & (r > 0)
    r, h = r[ok], h[ok]
    if r.size < 3 or np.unique(r).size < 3:
        return None
    kind = _kind(r, h)
    out = {"p": None, "h0": None, "C": None, "rms": None, "n": int(r.size), "at_bound": False, "kind": kind,
           "gci_fine": None}
    if kind == "flat":
        out.update(h0=float(np.mean(h)), rms=0.0, gci_fine=0.0)
        return out
    if kind == "oscillatory" and r.size == 3:
        return out
    best = None
    for p in np.linspace(P_RANGE[0], P_RANGE[1], 2301):
        A = np.column_stack([np.ones_like(r), r ** p])
        coef, *_ = np.linalg.lstsq(A, h, rcond=None)
        rms = float(np.sqrt(np.mean((A @ coef - h) ** 2)))
        if best is None or rms < best[0] - 1e-15:
            best = (rms, float(p), float(coef[0]), float(coef[1]))
    rms, p, h0, C = best
    o = np.argsort(r)
    r1, r2, h1, h2 = float(r[o[0]]), float(r[o[1]]), float(h[o[0]]), float(h[o[1]])
    ratio = r2 / r1
    gci = GCI_SAFETY * abs((h2 - h1) / h1) / (ratio ** p - 1.0) if h1 and ratio ** p > 1.0 else None  # Eq. 5
    out.update(p=p, h0=h0, C=C, rms=rms, at_bound=p <= P_RANGE[0] + 1e-9 or p >= P_RANGE[1] - 1e-9,
               gci_fine=gci)
    return out


def extrapolate_two(res: list[float], head: list[float], p: float) -> dict | None:
    """h0 = h1 + (h1 - h2) / (r^p - 1) from two (resolution [m], head [m]) pairs, h1 the finer and r the
    refinement ratio, with an order p observed on another sequence; and the GCI of the finer head with
    Roache's safety factor for two grids, GCI_SAFETY_TWO |h2 - h1| / h1 / (r^p - 1). Returns {'h0',
    'gci_fine', 'p'} or None (not two distinct resolutions, or p <= 0)."""
    pts = sorted((float(r), float(h)) for r, h in zip(res, head) if np.isfinite(r) and np.isfinite(h) and r > 0)
    if len(pts) != 2 or pts[0][0] == pts[1][0] or not p > 0:
        return None
    (r1, h1), (r2, h2) = pts
    k = (r2 / r1) ** p - 1.0
    return {"h0": h1 + (h1 - h2) / k, "gci_fine": GCI_SAFETY_TWO * abs((h2 - h1) / h1) / k if h1 else None,
            "p": float(p)}


def describe(f: dict | None) -> str:
    """One line for a table: the order and the extrapolated head, or why there is none."""
    if f is None:
        return "-"
    if f["kind"] == "flat":
        return "flat (the heads agree)"
    if f["p"] is None:
        return f"{f['kind']}: no order"
    bound = " (at the search bound: not asymptotic)" if f["at_bound"] else ""
    return f"p = {f['p']:.2f}{bound}"
