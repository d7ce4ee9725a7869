"""The sweep's data model and its small maths: rungs and points, the observed order of convergence, the
cost law, the work records of both solvers, the estimate from a short run, the points read from run
directories and scored with compare's API."""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from compare.analysis import analyse
from compare.convergence import fit_order
from compare.readers import read_run
from compare.scores import profile_distance, score_run
from weirlab.readers import foam_log_steps, read_probes, read_summary
from weirlab.reference import CASES, WEIR_EQUATIONS, measured_head

# The paper's cost (Lodomez et al. 2014, Sect. 3.3): "of the order of 24 hours on a 3.33 GHz 6-core
# processor" for ~175,000 particles at dx = 0.01 m, full domain.
PAPER_CORE_S = 24 * 3600 * 6  # [core-s] = 518,400
PAPER_DX = 0.01  # [m]
PAPER_PARTICLES = 175_000  # [-]

HEAD_LEVELS = (0.01, 0.02, 0.05)  # |relative head error| levels of the cheapest-run table [-]
NAPPE_LEVELS = (0.02, 0.05)  # nappe RMS levels [y/h]

DEFAULT_SPH_DX = (0.08, 0.06, 0.05, 0.04, 0.03, 0.02, 0.01)  # [m]
DEFAULT_FOAM_CELL = (0.08, 0.06, 0.04, 0.03, 0.02, 0.015, 0.01)  # [m]
# cost ~ resolution^-k when fewer than two rungs of a series are known: SPH N ~ dx^-2, steps ~ dx^-1;
# interFoam: cells ~ 1/cell (graded mesh, foam_cases/README.md), the time step set by the 2 mm plate column
_K_DEFAULT = {"sph": 3.0, "foam": 1.5}


@dataclass(frozen=True)
class Rung:
    """One run of the ladder: solver ('sph' | 'foam'), scene ('trim' | 'full' for the SPH, 'vof'), the
    resolution [m] (SPH dx or VOF surface cell size)."""

    solver: str
    scene: str
    resolution: float

    @property
    def series(self) -> str:
        return f"SPH {self.scene}" if self.solver == "sph" else "VOF"

    @property
    def label(self) -> str:
        return f"{self.series} {'dx' if self.solver == 'sph' else 'cell'}={self.resolution:g} m"


@dataclass
class Point:
    """What the sweep knows of one rung. kind: 'measured' (ran to a settled head), 'estimated' (cost from
    a short run), 'unsettled' (ran to its end without settling), 'failed', 'skipped'."""

    solver: str
    scene: str
    resolution: float  # [m]
    kind: str
    path: str | None = None
    n: int | None = None  # particles (SPH, at t_settled or the last row) or cells (VOF)
    core_s: float | None = None  # [core-s] to a settled head (measured or estimated)
    wall_s: float | None = None  # [s] wall time of what ran
    cpu_s: float | None = None  # [s] CPU time (user + sys) of what ran, when the sweep ran it
    threads: int | None = None  # threads (SPH) or MPI ranks (VOF)
    t_settled: float | None = None  # [s] simulated
    t_reached: float | None = None  # [s] simulated time the run reached
    head: float | None = None  # [m]
    head_std: float | None = None  # [m]
    err_measured: float | None = None  # (h - h_measured) / h_measured [-]
    err_rehbock: float | None = None  # (h - h_Rehbock(P)) / h_Rehbock [-], P the run's own weir height
    upper_rms: float | None = None  # [y/h] vs Eq. 1
    lower_rms: float | None = None  # [y/h] vs Eq. 2
    vof_distance: float | None = None  # [y/h] RMS distance of the time-mean profiles to the other solver
    vof_partner: str | None = None
    estimate: dict | None = None  # how the cost (and head, if any) was estimated
    note: str = ""

    @property
    def rung(self) -> Rung:
        return Rung(self.solver, self.scene, self.resolution)

    @property
    def series(self) -> str:
        return self.rung.series

    @property
    def nappe_rms(self) -> float | None:
        """The worse of the upper and lower nappe RMS [y/h]."""
        v = [x for x in (self.upper_rms, self.lower_rms) if x is not None and math.isfinite(x)]
        return max(v) if v else None


# ------------------------------------------------------------------------------------------ small maths
def loglog_slope(x: list[float], y: list[float]) -> float | None:
    """Least-squares slope of log|y| against log x (None with fewer than two usable points)."""
    xa, ya = np.asarray(x, dtype=float), np.abs(np.asarray(y, dtype=float))
    ok = np.isfinite(xa) & np.isfinite(ya) & (xa > 0) & (ya > 0)
    if ok.sum() < 2 or np.unique(xa[ok]).size < 2:
        return None
    return float(np.polyfit(np.log(xa[ok]), np.log(ya[ok]), 1)[0])


def cost_exponent(points: list[Point], solver: str) -> float:
    """k in core_s ~ resolution^-k from the two finest known rungs of a series, else the default."""
    known = sorted([p for p in points if p.core_s and p.core_s > 0], key=lambda p: p.resolution)
    if len(known) >= 2:
        a, b = known[0], known[1]
        if a.resolution < b.resolution:
            k = math.log(a.core_s / b.core_s) / math.log(b.resolution / a.resolution)
            return float(min(max(k, 0.5), 4.0))
    return _K_DEFAULT[solver]


def predict_core_s(points: list[Point], rung: Rung) -> float | None:
    """Predicted core-seconds of a rung from the closest coarser known rung of its series."""
    same = [p for p in points if p.solver == rung.solver and p.scene == rung.scene and p.core_s]
    if not same:
        return None
    ref = min(same, key=lambda p: abs(math.log(p.resolution / rung.resolution)))
    k = cost_exponent(same, rung.solver)
    return ref.core_s * (ref.resolution / rung.resolution) ** k


def cheapest(points: list[Point], metric: str, level: float) -> Point | None:
    """The cheapest point (lowest core_s) whose |metric| <= level ('err_measured', 'err_rehbock',
    'nappe_rms'); measured and estimated points alike (the caller shows which)."""
    ok = []
    for p in points:
        v = getattr(p, metric)
        if p.kind not in ("measured", "estimated", "paper"):
            continue
        if v is not None and math.isfinite(v) and abs(v) <= level and p.core_s:
            ok.append(p)
    return min(ok, key=lambda p: p.core_s) if ok else None


# --------------------------------------------------------------------------------- run records: work(t)


def sph_work(run: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(t [s], cumulative particle-steps [-], particles) of an SPH run from probes.csv (rows between
    probes: steps x particles of the later row; boundary and buffer particles from summary.json when it
    exists)."""
    p = read_probes(Path(run) / "probes.csv")
    t = np.asarray(p["t"], dtype=float)
    steps = np.asarray(p["step"], dtype=float)
    nf = np.asarray(p["n_fluid"], dtype=float)
    other = 0.0
    pc = read_summary(run).get("particles", {})
    try:
        other = float(pc.get("boundary", 0) or 0) + float(pc.get("buffer", 0) or 0)
    except (ValueError, TypeError, AttributeError):
        pass
    n = nf + other
    w = np.concatenate([[0.0], np.cumsum(np.diff(steps) * n[1:])]) if t.size else np.zeros(0)
    return t, w, n


def foam_work(run: Path) -> tuple[np.ndarray, np.ndarray]:
    """(t [s], interFoam's cumulative execution time [s]) from log.interFoam (one pair per time step)."""
    t, e, _ = foam_log_steps(Path(run) / "log.interFoam")
    return np.asarray(t), np.asarray(e)


def foam_clock(run: Path) -> float:
    """interFoam's last ClockTime [s] (wall) in log.interFoam, 0 if none."""
    _, _, c = foam_log_steps(Path(run) / "log.interFoam")
    return c[-1] if c else 0.0


def _work_at(t: np.ndarray, w: np.ndarray, tq: float) -> float:
    if t.size == 0:
        return math.nan
    return float(np.interp(tq, t, w))


def estimate_from_short(short: Point, ref: Point | None, ref_work: tuple[np.ndarray, np.ndarray] | None,
                        overhead_s: float = 0.0, t_settle_floor: float | None = None) -> Point:
    """Fill short.core_s (and .estimate) with the cost to settle: the short run's core-seconds times the
    reference run's work up to its t_settled over its work up to the short run's simulated time. Without a
    reference, the floor time (the steady rule's earliest possible t_settled) and a constant rate: a LOWER
    bound. overhead_s (set-up, meshing; core-s) is counted once, not scaled."""
    tr = short.t_reached
    if not short.core_s or not tr or tr <= 0:
        short.kind = "failed" if short.kind != "failed" else short.kind
        short.note = (short.note + "; " if short.note else "") + "no estimate: the short run reached no time"
        short.core_s = None
        return short
    loop = max(short.core_s - overhead_s, 0.0)
    if ref is not None and ref_work is not None and ref.t_settled:
        t, w = ref_work
        w1, w0 = _work_at(t, w, ref.t_settled), _work_at(t, w, min(tr, ref.t_settled))
        if math.isfinite(w1) and math.isfinite(w0) and w0 > 0:
            ratio = w1 / w0
            short.estimate = {
                "method": "short run x work ratio of the reference run",
                "short_core_s": short.core_s, "short_t": tr, "overhead_core_s": overhead_s,
                "reference": ref.path, "reference_resolution": ref.resolution,
                "reference_t_settled": ref.t_settled, "work_ratio": ratio, "lower_bound": False}
            short.core_s = overhead_s + loop * ratio
            short.t_settled = ref.t_settled
            short.kind = "estimated"
            return short
    if t_settle_floor:
        t_settle_floor = max(t_settle_floor, tr)  # it had not settled by the time it reached
        ratio = t_settle_floor / tr
        short.estimate = {"method": "short run x (earliest t_settled the steady rule allows / its time): "
                                    "a lower bound", "short_core_s": short.core_s, "short_t": tr,
                          "overhead_core_s": overhead_s, "reference": None, "reference_t_settled": t_settle_floor,
                          "work_ratio": ratio, "lower_bound": True}
        short.core_s = overhead_s + loop * ratio
        short.t_settled = t_settle_floor
        short.kind = "estimated"
        return short
    short.note = (short.note + "; " if short.note else "") + "no estimate: no reference run"
    short.core_s = None
    return short


def sph_point(run: Path, rung: Rung) -> Point:
    """A point from an SPH run directory: settled -> measured cost (core-s up to t_settled)."""
    s = read_summary(run)
    p = Point(rung.solver, rung.scene, rung.resolution, "unsettled", path=str(run))
    t, w, n = sph_work(run)
    p.t_reached = float(t[-1]) if t.size else None
    p.threads = int(s.get("threads") or 0) or None
    p.wall_s = s.get("wall_time_s")
    p.cpu_s = s.get("cpu_time_s")  # the core's own CPU time (user + sys), when it reports it
    st = s.get("steady") or {}
    pc = s.get("particles") or {}
    if pc.get("lost"):
        p.note = f"{int(pc['lost'])} particles lost" + (f" ({int(pc['crossed_wall'])} through a wall)"
                                                       if pc.get("crossed_wall") else "")
    if s.get("status") == "failed":
        p.kind = "failed"
        f = s.get("failure") or {}
        p.note = (f"failed ({f.get('kind', '?')}) at step {f.get('step')}, t = {f.get('time')} s: "
                  f"{f.get('what') or f.get('hint', '')}")
    if st.get("settled") and p.wall_s and p.threads:
        p.kind = "measured"
        p.t_settled = float(st["t_settled"])
        frac = _work_at(t, w, p.t_settled) / w[-1] if w.size and w[-1] > 0 else 1.0
        p.core_s = float(p.wall_s) * p.threads * min(frac, 1.0)
        k = int(np.searchsorted(t, p.t_settled))
        p.n = int(n[min(k, n.size - 1)]) if n.size else None
    else:
        if n.size:
            p.n = int(n[-1])
        if p.kind == "unsettled" and p.wall_s and p.threads:
            p.core_s = float(p.wall_s) * p.threads
            p.note = "never settled: core-s of the whole run; head averaged over its second half" + \
                (f"; {p.note}" if p.note else "")
    return p


def foam_point(run: Path, rung: Rung) -> Point:
    s = read_summary(run)
    p = Point(rung.solver, rung.scene, rung.resolution, "unsettled", path=str(run))
    p.n = s.get("cells")
    p.threads = int(s.get("np") or 1)
    p.wall_s = s.get("wall_time_s")
    t, e = foam_work(run)
    p.t_reached = float(t[-1]) if t.size else s.get("t_end")
    st = s.get("steady") or {}
    if s.get("status") == "failed":
        p.kind = "failed"
        p.note = "interFoam failed (see log.interFoam)"
    if st.get("settled") and p.wall_s:
        p.kind = "measured"
        p.t_settled = float(st["t_settled"])
        if e.size and e[-1] > 0:
            frac = _work_at(t, e, p.t_settled) / e[-1]
        else:
            frac = p.t_settled / p.t_reached if p.t_reached else 1.0
        p.core_s = float(p.wall_s) * p.threads * min(frac, 1.0)
    elif p.kind == "unsettled" and p.wall_s:
        p.core_s = float(p.wall_s) * p.threads
        p.note = "never settled: core-s of the whole run; head averaged over its second half"
    return p


_SCORED: dict = {}  # (run path, max_frames) -> (Analysis, RunScores): each run is analysed once


def score_points(points: list[Point], max_frames: int = 40) -> None:
    """Head errors, nappe RMS and the SPH-VOF distance of the measured points (compare's API)."""
    analyses = {}
    for p in points:
        if p.kind not in ("measured", "unsettled") or not p.path:
            continue
        key = (p.path, max_frames)
        try:
            if key not in _SCORED:
                a = analyse(read_run(p.path), max_frames=max_frames)
                _SCORED[key] = (a, score_run(a))
            a, s = _SCORED[key]
        except Exception as exc:  # one unreadable run must not cost the whole sweep its report
            if "not scored" not in p.note:
                p.note = (p.note + "; " if p.note else "") + f"not scored: {type(exc).__name__}: {exc}"
            continue
        analyses[id(p)] = a
        p.head, p.head_std = s.head, s.head_std
        for r in s.head_refs:
            if r["kind"] == "measurement":
                p.err_measured = r["rel_error"]
            if r["kind"] == "weir equation" and r["name"].startswith("Rehbock"):  # at the run's own P
                p.err_rehbock = r["rel_error"]
        p.upper_rms = s.upper.rms if s.upper else None
        p.lower_rms = s.lower.rms if s.lower else None
    # SPH-VOF distance: each run against the finest measured run of the other solver
    for p in points:
        if id(p) not in analyses:
            continue
        other = [q for q in points if id(q) in analyses and q.solver != p.solver]
        if not other:
            continue
        if p.solver == "foam":  # prefer the paper's full domain as the SPH partner
            full = [q for q in other if q.scene == "full"]
            other = full or other
        q = min(other, key=lambda q: q.resolution)
        a, b = (analyses[id(p)], analyses[id(q)]) if p.solver == "sph" else (analyses[id(q)], analyses[id(p)])
        try:
            d = profile_distance(a, b)
        except Exception as exc:
            p.note = (p.note + "; " if p.note else "") + f"no SPH-VOF distance: {exc}"
            continue
        parts = [(d[w]["rms"], d[w]["n"]) for w in ("upper", "lower") if d[w]["n"] and math.isfinite(d[w]["rms"])]
        if parts:
            p.vof_distance = float(math.sqrt(sum(r * r * n for r, n in parts) / sum(n for _, n in parts)))
            p.vof_partner = q.rung.label


def apply_fits(points: list[Point]) -> dict[str, dict]:
    """Observed order of convergence per series (measured points only); estimated points of a series with
    a fit get the fitted head and its errors (marked in .estimate)."""
    fits: dict[str, dict] = {}
    for series in sorted({p.series for p in points}):
        meas = [p for p in points if p.series == series and p.kind == "measured" and p.head is not None]
        f = fit_order([p.resolution for p in meas], [p.head for p in meas])
        entry = {"n_measured": len(meas), "fit": f,
                 "slope_err_vs_dx": loglog_slope([p.resolution for p in meas], [p.err_measured for p in meas]),
                 "slope_err_vs_cost": loglog_slope([p.core_s for p in meas], [p.err_measured for p in meas])}
        fits[series] = entry
        if not f or f["p"] is None or f["at_bound"] or not (0.3 <= f["p"] <= 5.0):
            continue
        Q = _series_Q(points)
        hm = measured_head(Q) if Q else None
        hr = WEIR_EQUATIONS[0].head(Q) if Q else None
        for p in points:
            if p.series == series and p.kind == "estimated" and p.head is None:
                p.head = f["h0"] + f["C"] * p.resolution ** f["p"]
                p.err_measured = (p.head - hm) / hm if hm else None
                p.err_rehbock = (p.head - hr) / hr if hr else None
                (p.estimate or {}).update({"head_from_fit": True})
    return fits


_SWEEP_Q: list[float] = []


def _series_Q(points: list[Point]) -> float | None:
    return _SWEEP_Q[0] if _SWEEP_Q else None


def paper_point(case: str) -> Point:
    """The paper's run: dx = 0.01 m, full domain, ~24 h on 6 cores, its SPH head for the case."""
    pr = CASES.get(case, CASES["A2"])
    hm = measured_head(pr.Q)
    hr = WEIR_EQUATIONS[0].head(pr.Q)
    return Point("paper", "full", PAPER_DX, "paper", n=PAPER_PARTICLES, core_s=float(PAPER_CORE_S), threads=6,
                 head=pr.head, err_measured=(pr.head - hm) / hm if hm else None, err_rehbock=(pr.head - hr) / hr,
                 note=f"Lodomez et al. 2014: {pr.name}, ~24 h on a 6-core CPU, ~175,000 particles")
