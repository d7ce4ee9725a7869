"""`python -m compare sweep`: the speed-accuracy trade of both solvers, measured (`make sweep`).

The weir (one Table 1 case, default A2) is run at a ladder of resolutions: the SPH at particle spacings dx
(each for the trimmed and the full, paper's, domain) and interFoam at surface cell sizes. For each rung:
particles or cells, core-seconds to a settled head (wall time x threads or ranks, up to t_settled), the
head error against the measured head and against Rehbock (1929), the RMS of the nappes against the paper's
Eqs. 1-2 (y/h) and the SPH-VOF distance between time-mean profiles, all from the compare package's API
(`read_run`, `analyse`, `score_run`, `profile_distance`).

A rung predicted to take longer than `--budget-s` (wall) is not run to the end: it runs for at most
`--short-s` and is stopped, and its cost to settle is ESTIMATED from that short run's cost and the shape of
the cost curve of the finest settled run of the same solver and scene (work up to its t_settled over work
up to the short run's simulated time; work = particle-steps for the SPH, interFoam's execution time for
VOF). Estimates are marked as such in the table, the JSON and the plot (hollow markers); their head error,
when shown, is the fitted convergence law h(dx) = h0 + C dx^p at that resolution, never a measurement.

    python -m compare sweep -o reports/sweep                  # the default ladder (make sweep)
    python -m compare sweep --solvers foam --foam-cell 0.08,0.04,0.02
    python -m compare sweep --runs RUN [RUN ...] -o DIR       # score existing run directories only

Writes DIR/index.html (self-contained), DIR/sweep.md, DIR/sweep.png, DIR/sweep.json; the directory is
written under a temporary name and renamed at the end.
"""
from __future__ import annotations

import argparse
import base64
import datetime as _dt
import html
import json
import math
import os
import re
import resource
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from .readers import RunError, read_run
from .reference import MEASURED_HEAD, PAPER_SPH, WEIR_EQUATIONS, measured_head

REPO = Path(__file__).resolve().parent.parent
PY = sys.executable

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


# ------------------------------------------------------------------------------------------- data model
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
def fit_order(res: list[float], head: list[float]) -> dict | None:
    """Fit h(res) = h0 + C res^p (least squares over p in [0.25, 6], h0 and C linear at each p) to three or
    more (resolution [m], head [m]) pairs. Returns {'p', 'h0', 'C', 'rms', 'n', 'at_bound'} or None."""
    r = np.asarray(res, dtype=float)
    h = np.asarray(head, dtype=float)
    ok = np.isfinite(r) & np.isfinite(h) & (r > 0)
    r, h = r[ok], h[ok]
    if r.size < 3 or np.unique(r).size < 3:
        return None
    best = None
    for p in np.linspace(0.25, 6.0, 2301):
        A = np.column_stack([np.ones_like(r), r ** p])
        coef, *_ = np.linalg.lstsq(A, h, rcond=None)
        rms = float(np.sqrt(np.mean((A @ coef - h) ** 2)))
        if best is None or rms < best[0] - 1e-15:
            best = (rms, float(p), float(coef[0]), float(coef[1]))
    rms, p, h0, C = best
    return {"p": p, "h0": h0, "C": C, "rms": rms, "n": int(r.size), "at_bound": p <= 0.25 + 1e-9 or p >= 6.0 - 1e-9}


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
    from sph.__main__ import read_probes  # noqa: PLC0415 (the SPH front end's reader of its own file)

    p = read_probes(Path(run) / "probes.csv")
    t = np.asarray(p["t"], dtype=float)
    steps = np.asarray(p["step"], dtype=float)
    nf = np.asarray(p["n_fluid"], dtype=float)
    other = 0.0
    sj = Path(run) / "summary.json"
    if sj.is_file():
        try:
            pc = json.loads(sj.read_text()).get("particles", {})
            other = float(pc.get("boundary", 0) or 0) + float(pc.get("buffer", 0) or 0)
        except (ValueError, TypeError):
            pass
    n = nf + other
    w = np.concatenate([[0.0], np.cumsum(np.diff(steps) * n[1:])]) if t.size else np.zeros(0)
    return t, w, n


_TIME_RE = re.compile(r"^Time = ([0-9.eE+-]+)\s*$")
_EXEC_RE = re.compile(r"^ExecutionTime = ([0-9.eE+-]+) s\s+ClockTime = ([0-9.eE+-]+) s")


def foam_work(run: Path) -> tuple[np.ndarray, np.ndarray]:
    """(t [s], interFoam's cumulative execution time [s]) from log.interFoam (one pair per time step)."""
    log = Path(run) / "log.interFoam"
    ts, es = [], []
    if log.is_file():
        cur = None
        for line in log.read_text(errors="replace").splitlines():
            m = _TIME_RE.match(line)
            if m:
                cur = float(m.group(1))
                continue
            m = _EXEC_RE.match(line)
            if m and cur is not None:
                ts.append(cur)
                es.append(float(m.group(1)))
                cur = None
    return np.asarray(ts), np.asarray(es)


def _foam_clock(run: Path) -> float:
    """interFoam's last ClockTime [s] (wall) in log.interFoam, 0 if none."""
    log = Path(run) / "log.interFoam"
    last = 0.0
    if log.is_file():
        for line in log.read_text(errors="replace").splitlines():
            m = _EXEC_RE.match(line)
            if m:
                last = float(m.group(2))
    return last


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


# ---------------------------------------------------------------------------------- the solvers' runs
def _sph_args(case: str, rung: Rung) -> list[str]:
    return ["--case", case, "--dx", f"{rung.resolution:g}", "--domain", rung.scene]


def _sph_wanted(case: str, rung: Rung) -> dict | None:
    """The resolved scene.json `python -m sph weir` would write for this rung (None if it cannot say)."""
    try:
        from sph import scene as _scene  # noqa: PLC0415
        from sph.__main__ import WEIR_SCENE  # noqa: PLC0415

        ov = [f'weir.case="{case}"', f"numerics.dx={rung.resolution!r}", f'weir.domain="{rung.scene}"']
        return _scene.resolve(_scene.load(WEIR_SCENE, ov), WEIR_SCENE)
    except Exception as exc:  # the front end is someone else's: never let it stop the sweep
        print(f"compare sweep: cannot resolve the SPH scene of {rung.label} ({exc}); no reuse", file=sys.stderr)
        return None


def _strip_sph(sc: dict) -> dict:
    d = json.loads(json.dumps(sc))
    for k in ("name", "source", "description"):
        d.pop(k, None)
    for k in ("until_steady", "t_end"):
        d.get("run", {}).pop(k, None)
    return d


def _close(a, b) -> bool:
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_close(a[k], b[k]) for k in a)
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(_close(x, y) for x, y in zip(a, b))
    if isinstance(a, (int, float)) and isinstance(b, (int, float)) and not isinstance(a, bool):
        return math.isclose(float(a), float(b), rel_tol=1e-9, abs_tol=1e-12)
    return a == b


def sph_matches(candidate: Path, wanted: dict) -> bool:
    """A run directory holds this rung: same resolved scene but for name, source, t_end, until_steady."""
    try:
        got = json.loads((Path(candidate) / "scene.json").read_text())
    except (OSError, ValueError):
        return False
    return _close(_strip_sph(got), _strip_sph(wanted))


_FOAM_IGNORE = ("endTime", "writeInterval", "nProcs")


def _foam_wanted(case: str, rung: Rung) -> dict | None:
    try:
        from foam_cases.case import CASES, Parameters  # noqa: PLC0415

        Q, z = CASES[case]
        return Parameters.for_cell(rung.resolution, Q=Q, z=z).as_dict()
    except Exception as exc:
        print(f"compare sweep: cannot build the OpenFOAM parameters of {rung.label} ({exc}); no reuse",
              file=sys.stderr)
        return None


def foam_matches(candidate: Path, wanted: dict) -> bool:
    try:
        got = json.loads((Path(candidate) / "summary.json").read_text()).get("parameters", {})
    except (OSError, ValueError):
        return False
    a = {k: v for k, v in got.items() if k not in _FOAM_IGNORE}
    b = {k: v for k, v in wanted.items() if k not in _FOAM_IGNORE}
    return _close(a, b)


def _candidates(dirs: list[Path]) -> list[Path]:
    out = []
    for d in dirs:
        if not d.is_dir():
            continue
        for sub in sorted(d.iterdir()):
            if sub.is_dir():
                out.append(sub)
                if sub.name in ("sph", "foam"):
                    out += [s for s in sorted(sub.iterdir()) if s.is_dir()]
    return out


def _summary(run: Path) -> dict:
    try:
        return json.loads((Path(run) / "summary.json").read_text())
    except (OSError, ValueError):
        return {}


def _settled_run(run: Path) -> bool:
    s = _summary(run)
    st = s.get("steady") or {}
    return bool(st.get("settled")) and s.get("status") in ("steady", "completed", "ok")


@dataclass
class _Launch:
    rc: int | None
    wall_s: float
    cpu_s: float | None
    stopped: bool  # stopped by the sweep at its time cap


def _launch(cmd: list[str], cap_s: float, kind: str, log: Path) -> _Launch:
    """Run a solver CLI in its own session; stop it after cap_s: the SPH (CLI + core) with SIGTERM to its
    group (the run directory stays as it is), foam_cases with SIGINT (it stops interFoam and writes its
    summary, status 'interrupted')."""
    ru0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.monotonic()
    with open(log, "w") as f:
        proc = subprocess.Popen(cmd, cwd=REPO, stdout=f, stderr=subprocess.STDOUT, start_new_session=True)
        stopped = False
        try:
            while True:
                try:
                    proc.wait(timeout=1.0)
                    break
                except subprocess.TimeoutExpired:
                    pass
                if not stopped and time.monotonic() - t0 > cap_s:
                    stopped = True
                    if kind == "foam":
                        os.kill(proc.pid, signal.SIGINT)
                    else:
                        os.killpg(proc.pid, signal.SIGTERM)
                    t_stop = time.monotonic()
                if stopped and time.monotonic() - t_stop > 120:
                    os.killpg(proc.pid, signal.SIGKILL)
        except KeyboardInterrupt:
            if kind == "foam":
                os.kill(proc.pid, signal.SIGINT)
            else:
                os.killpg(proc.pid, signal.SIGTERM)
            proc.wait(timeout=120)
            raise
    wall = time.monotonic() - t0
    ru1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (ru1.ru_utime - ru0.ru_utime) + (ru1.ru_stime - ru0.ru_stime)
    return _Launch(proc.returncode, wall, cpu if not stopped else None, stopped)


# ------------------------------------------------------------------------------------ points from runs
def sph_point(run: Path, rung: Rung) -> Point:
    """A point from an SPH run directory: settled -> measured cost (core-s up to t_settled)."""
    s = _summary(run)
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
    s = _summary(run)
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
    from .analysis import analyse  # noqa: PLC0415
    from .scores import profile_distance, score_run  # noqa: PLC0415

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
        if not f or f["at_bound"] or not (0.3 <= f["p"] <= 5.0):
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
    pr = next((r for r in PAPER_SPH if r.name == case), PAPER_SPH[1])
    hm = MEASURED_HEAD.get(pr.Q)
    hr = WEIR_EQUATIONS[0].head(pr.Q)
    return Point("paper", "full", PAPER_DX, "paper", n=PAPER_PARTICLES, core_s=float(PAPER_CORE_S), threads=6,
                 head=pr.head, err_measured=(pr.head - hm) / hm if hm else None, err_rehbock=(pr.head - hr) / hr,
                 note=f"Lodomez et al. 2014: {pr.name}, ~24 h on a 6-core CPU, ~175,000 particles")


# ----------------------------------------------------------------------------------------- the ladder
@dataclass
class Options:
    case: str = "A2"
    solvers: tuple[str, ...] = ("sph", "foam")
    scenes: tuple[str, ...] = ("trim", "full")
    sph_dx: tuple[float, ...] = DEFAULT_SPH_DX
    foam_cell: tuple[float, ...] = DEFAULT_FOAM_CELL
    budget_s: float = 300.0  # [s] wall per rung
    short_s: float = 45.0  # [s] wall of a short run
    reuse: bool = True
    run: bool = True  # False: reuse only, run nothing
    runs_dir: Path = field(default_factory=lambda: REPO / "runs" / "sweep")
    reuse_from: tuple[Path, ...] = ()
    threads: int = 2
    max_frames: int = 40


def ladder(o: Options) -> list[Rung]:
    """The rungs, coarse first (all series interleaved by resolution, so every coarse rung runs before
    any fine one)."""
    rungs = []
    if "sph" in o.solvers:
        rungs += [Rung("sph", s, dx) for s in o.scenes for dx in o.sph_dx]
    if "foam" in o.solvers:
        rungs += [Rung("foam", "vof", c) for c in o.foam_cell]
    order = {"trim": 0, "vof": 1, "full": 2}
    return sorted(rungs, key=lambda r: (-r.resolution, order.get(r.scene, 3)))


def _rung_dir(o: Options, r: Rung) -> Path:
    if r.solver == "sph":
        return o.runs_dir / "sph" / f"{o.case}-dx{r.resolution:g}-{r.scene}"
    return o.runs_dir / "foam" / f"{o.case}-cell{r.resolution:g}"


def _marker(d: Path) -> dict:
    try:
        return json.loads((d / "sweep_rung.json").read_text())
    except (OSError, ValueError):
        return {}


def _say(msg: str) -> None:
    print(f"compare sweep: {msg}", flush=True)


def _eta(msg: str) -> None:
    if sys.stderr.isatty():
        sys.stderr.write("\r" + msg + "   ")
        sys.stderr.flush()


def run_ladder(o: Options, on_point=None) -> list[Point]:
    """Run (or reuse, or estimate) every rung, coarse first; on_point(points, rungs) after each one (the
    partial report)."""
    rungs = ladder(o)
    points: list[Point] = []
    works: dict[int, tuple[np.ndarray, np.ndarray]] = {}
    search = [o.runs_dir / "sph", o.runs_dir / "foam", REPO / "runs" / "sph", REPO / "runs" / "foam",
              *o.reuse_from]
    cands = _candidates(search) if o.reuse else []
    t_start = time.monotonic()
    for i, r in enumerate(rungs):
        same = [p for p in points if p.solver == r.solver and p.scene == r.scene]
        head = f"[{i + 1}/{len(rungs)}] {r.label}"
        d = _rung_dir(o, r)
        p = None
        if o.reuse:
            p = _reuse(o, r, d, cands)
            if p is not None:
                _say(f"{head}: reused {p.path} ({p.kind}"
                     + (f", {p.core_s:.0f} core-s" if p.core_s else "") + ")")
        if p is None and not o.run:
            p = Point(r.solver, r.scene, r.resolution, "skipped", note="no matching run (--no-run)")
            _say(f"{head}: skipped (no matching run, --no-run)")
        if p is None:
            pred = predict_core_s(same, r)
            nthreads = o.threads if r.solver == "sph" else 1
            pred_wall = pred / nthreads if pred else None
            full = pred_wall is None or pred_wall <= o.budget_s
            cap = (o.budget_s * 1.5 if pred_wall else o.budget_s) if full else o.short_s
            what = (f"predicted {pred_wall:.0f} s wall" if pred_wall else "no prediction yet") + \
                   (f", run to a settled head (stopped at {cap:.0f} s)" if full else
                    f" > budget {o.budget_s:.0f} s: short run of {cap:.0f} s, cost estimated")
            _say(f"{head}: {what}")
            _eta(f"sweep: rung {i + 1}/{len(rungs)}, {time.monotonic() - t_start:.0f} s so far")
            p = _run_rung(o, r, d, cap)
            _say(f"{head}: {p.kind}" + (f", {p.core_s:.0f} core-s" if p.core_s else "")
                 + (f" (t = {p.t_reached:.2f} s simulated)" if p.t_reached else "") + (f"; {p.note}" if p.note else ""))
        if p.kind == "short" and p.core_s:
            _finish_estimate(o, p, points, works)
        points.append(p)
        if p.kind == "measured" and p.path:
            works[id(p)] = (sph_work(Path(p.path))[:2] if p.solver == "sph" else foam_work(Path(p.path)))
        if on_point is not None and i + 1 < len(rungs):
            on_point(points, rungs)
    return points


def _reuse(o: Options, r: Rung, d: Path, cands: list[Path]) -> Point | None:
    """A settled matching run (the sweep's own directory first, then runs/sph, runs/foam, --reuse-from),
    else the sweep's own short run of this rung."""
    wanted = _sph_wanted(o.case, r) if r.solver == "sph" else _foam_wanted(o.case, r)
    if wanted is None:
        return None
    match = sph_matches if r.solver == "sph" else foam_matches
    for c in [d] + [c for c in cands if c != d]:
        if (c / "summary.json").is_file() and _settled_run(c) and match(c, wanted):
            return sph_point(c, r) if r.solver == "sph" else foam_point(c, r)
    m = _marker(d)
    if m.get("kind") == "short" and match(d, wanted):
        p = _short_point(r, d, m)
        return p
    return None


def _short_point(r: Rung, d: Path, m: dict) -> Point:
    p = Point(r.solver, r.scene, r.resolution, "short", path=str(d), wall_s=m.get("wall_s"), cpu_s=m.get("cpu_s"),
              threads=m.get("threads"))
    if r.solver == "sph":
        t, _, n = sph_work(d) if (d / "probes.csv").is_file() else (np.zeros(0), None, np.zeros(0))
        p.t_reached = float(t[-1]) if t.size else None
        p.n = int(n[-1]) if n.size else None
        p.core_s = (p.wall_s or 0) * (p.threads or 1)
        m.setdefault("overhead_core_s", 0.0)
    else:
        t, e = foam_work(d)
        s = _summary(d)
        p.n = s.get("cells")
        p.t_reached = float(t[-1]) if t.size else None
        p.core_s = (p.wall_s or 0) * (p.threads or 1)
        loop = _foam_clock(d)  # interFoam's own wall time; the rest (meshing, start) is not scaled
        m.setdefault("overhead_core_s", max((p.wall_s or 0) - loop, 0.0) * (p.threads or 1))
    p.estimate = {"overhead_core_s": m.get("overhead_core_s", 0.0)}
    return p


def _run_rung(o: Options, r: Rung, d: Path, cap: float) -> Point:
    d.parent.mkdir(parents=True, exist_ok=True)
    log = d.parent / f"{d.name}.log"
    if r.solver == "sph":
        cmd = [PY, "-m", "sph", "weir", *_sph_args(o.case, r), "--threads", str(o.threads), "--quiet", "--force",
               "-o", str(d)]
    else:
        cmd = [PY, "-m", "foam_cases", "--case", o.case, "--cell", f"{r.resolution:g}", "--quiet", "--force",
               "-o", str(d)]
    L = _launch(cmd, cap, r.solver, log)
    threads = o.threads if r.solver == "sph" else 1
    if not L.stopped:
        p = sph_point(d, r) if r.solver == "sph" else foam_point(d, r)
        p.cpu_s = p.cpu_s or L.cpu_s
        if p.kind != "measured" and L.rc not in (0, None) and p.kind != "failed":
            p.kind = "failed"
            p.note = f"exit status {L.rc}; see {log}"
        return p
    m = {"kind": "short", "wall_s": L.wall_s, "cpu_s": L.cpu_s, "threads": threads, "cap_s": cap,
         "command": cmd, "when": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")}
    if d.is_dir():
        tmp = d / "sweep_rung.json.tmp"
        tmp.write_text(json.dumps(m, indent=1))
        os.replace(tmp, d / "sweep_rung.json")
    return _short_point(r, d, m)


def _finish_estimate(o: Options, p: Point, points: list[Point], works: dict) -> None:
    ref = None
    same = [q for q in points if q.solver == p.solver and q.kind == "measured" and q.t_settled and id(q) in works]
    pref = [q for q in same if q.scene == p.scene] or same
    if pref:
        ref = min(pref, key=lambda q: q.resolution)
    floor = None
    if p.solver == "sph" and p.path:
        try:
            st = json.loads((Path(p.path) / "scene.json").read_text())["run"]["steady"]
            floor = st["t_min"] + 2 * st["window"]
        except (OSError, ValueError, KeyError):
            floor = None
    else:
        try:
            from foam_cases.case import SETTLE  # noqa: PLC0415

            floor = SETTLE["t_min"] + 2 * SETTLE["window"]
        except ImportError:
            floor = None
    overhead = (p.estimate or {}).get("overhead_core_s", 0.0)
    estimate_from_short(p, ref, works.get(id(ref)) if ref else None, overhead, floor)
    if ref is not None and ref.scene != p.scene and p.estimate:
        p.estimate["note"] = f"reference from the {ref.scene} scene (none settled in {p.scene})"


# --------------------------------------------------------------------------------------------- report
_STYLE = {"SPH trim": ("tab:brown", "o"), "SPH full": ("0.3", "s"), "VOF": ("tab:blue", "D")}


def _fmt(v, f="{:.3g}", none="-") -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return none
    return f.format(v)


def _pct(v) -> str:
    return _fmt(None if v is None else 100 * v, "{:+.1f}%")


def _kind_label(p: Point) -> str:
    if p.kind == "estimated":
        lb = " (lower bound)" if (p.estimate or {}).get("lower_bound") else ""
        return "ESTIMATE" + lb + (", head from fit" if (p.estimate or {}).get("head_from_fit") else "")
    return p.kind


def _figure(points: list[Point], paper: Point, out: Path) -> None:
    from matplotlib.figure import Figure  # noqa: PLC0415 (Agg canvas without pyplot)

    fig = Figure(figsize=(11, 4.6), layout="constrained")
    axs = fig.subplots(1, 2)
    panels = ((axs[0], "err_measured", "|head error| vs measured [-]"),
              (axs[1], "nappe_rms", "nappe RMS vs Eqs. 1-2, worse of upper/lower [y/h]"))
    for ax, metric, ylabel in panels:
        for series in sorted({p.series for p in points}):
            col, mk = _STYLE.get(series, ("k", "^"))
            ser = sorted([p for p in points if p.series == series and p.core_s], key=lambda p: p.core_s)
            meas = [p for p in ser if p.kind == "measured" and getattr(p, metric) is not None]
            est = [p for p in ser if p.kind == "estimated" and getattr(p, metric) is not None]
            if meas:
                ax.plot([p.core_s for p in meas], [abs(getattr(p, metric)) for p in meas], "-", color=col,
                        marker=mk, label=f"{series} (measured)")
                for p in meas:
                    ax.annotate(f"{p.resolution:g}", (p.core_s, abs(getattr(p, metric))), fontsize=7,
                                xytext=(3, 3), textcoords="offset points", color=col)
            if est:
                ax.plot([p.core_s for p in est], [abs(getattr(p, metric)) for p in est], ":", color=col,
                        marker=mk, mfc="none", label=f"{series} (ESTIMATED cost, head from fit)")
                for p in est:
                    ax.annotate(f"{p.resolution:g}", (p.core_s, abs(getattr(p, metric))), fontsize=7,
                                xytext=(3, -9), textcoords="offset points", color=col)
            uns = [p for p in ser if p.kind == "unsettled" and getattr(p, metric) is not None]
            if uns:
                ax.plot([p.core_s for p in uns], [abs(getattr(p, metric)) for p in uns], "x", color=col, ms=8,
                        ls="none", label=f"{series} (never settled)")
            nomet = [p for p in ser if p.kind == "estimated" and getattr(p, metric) is None]
            for p in nomet:  # cost known (estimated), accuracy unknown: a tick on the cost axis
                ax.axvline(p.core_s, color=col, ls=(0, (1, 4)), lw=0.8)
                ax.annotate(f"{series} {p.resolution:g} (est. cost)", (p.core_s, 0.02),
                            xycoords=("data", "axes fraction"),
                            rotation=90, fontsize=6, color=col, va="bottom", ha="right")
        v = getattr(paper, metric)
        if v is not None:
            ax.plot([paper.core_s], [abs(v)], "*", ms=14, color="tab:red", label="paper (24 h x 6 cores, dx 0.01)")
        else:
            ax.axvline(paper.core_s, color="tab:red", ls="--", lw=1, label="paper's cost (24 h x 6 cores)")
        levels = HEAD_LEVELS if metric == "err_measured" else NAPPE_LEVELS
        for lv in levels:
            ax.axhline(lv, color="0.8", lw=0.8, zorder=0)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("core-seconds to a settled head (wall x threads or ranks)")
        ax.set_ylabel(ylabel)
        ax.grid(True, which="both", color="0.93")
        ax.legend(fontsize=7, loc="best")
    fig.suptitle("Speed-accuracy trade of the weir models (filled: measured; hollow: estimated cost)", fontsize=10)
    fig.savefig(out, dpi=110)


def _rows(points: list[Point]) -> tuple[list[str], list[list[str]]]:
    header = ["series", "resolution [m]", "kind", "particles / cells", "core-s", "wall [s]", "CPU [s]",
              "t_settled [s]", "head [m]", "err vs measured", "err vs Rehbock at the run's P", "upper RMS", "lower RMS",
              "SPH-VOF dist.", "note"]
    rows = []
    for p in points:
        note = p.note
        if p.estimate and p.kind == "estimated":
            e = p.estimate
            if e.get("reference"):
                why = (f"work ratio of {Path(e['reference']).name} up to its t_settled = "
                       f"{e.get('reference_t_settled', 0):.3g} s")
            else:
                why = f"earliest t_settled the rule allows, {e.get('reference_t_settled', 0):.3g} s: a lower bound"
            note = (f"short run: {e.get('short_core_s', 0):.0f} core-s to t = {e.get('short_t', 0):.3g} s, x "
                    f"{e.get('work_ratio', 0):.3g} ({why})" + (f"; {e['note']}" if e.get("note") else "")
                    + (f"; {note}" if note else ""))
        rows.append([p.series if p.solver != "paper" else "paper (SPH full)", f"{p.resolution:g}", _kind_label(p),
                     _fmt(p.n, "{:,}"), _fmt(p.core_s, "{:,.0f}"), _fmt(p.wall_s, "{:.0f}"), _fmt(p.cpu_s, "{:.0f}"),
                     _fmt(p.t_settled, "{:.2f}"), _fmt(p.head, "{:.4f}"), _pct(p.err_measured), _pct(p.err_rehbock),
                     _fmt(p.upper_rms, "{:.4f}"), _fmt(p.lower_rms, "{:.4f}"), _fmt(p.vof_distance, "{:.4f}"), note])
    return header, rows


def _cheapest_rows(points: list[Point]) -> tuple[list[str], list[list[str]]]:
    header = ["series", "target", "cheapest run", "core-s", "kind", "value"]
    rows = []
    series = sorted({p.series for p in points if p.solver != "paper"})
    targets = [("err_measured", lv, f"head within {100 * lv:g}% of measured") for lv in HEAD_LEVELS] + \
              [("err_rehbock", lv, f"head within {100 * lv:g}% of Rehbock at the run's P") for lv in HEAD_LEVELS] + \
              [("nappe_rms", lv, f"nappe RMS <= {lv:g}") for lv in NAPPE_LEVELS]
    for s in series + ["paper (SPH full)"]:
        pts = [p for p in points
               if (p.series == s and p.solver != "paper") or (s.startswith("paper") and p.solver == "paper")]
        for metric, lv, text in targets:
            c = cheapest(pts, metric, lv)
            if c is None:
                vals = [abs(getattr(p, metric)) for p in pts if getattr(p, metric) is not None]
                rows.append([s, text, "not reached" + (f" (best {min(vals):.3g})" if vals else ""), "-", "-", "-"])
                continue
            v = getattr(c, metric)
            rows.append([s, text, f"{'dx' if c.solver != 'foam' else 'cell'} = {c.resolution:g} m",
                         f"{c.core_s:,.0f}", _kind_label(c), _pct(v) if metric != "nappe_rms" else f"{v:.4f}"])
    return header, rows


def _md_table(header, rows) -> str:
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(str(c).replace("|", "/") for c in r) + " |" for r in rows]
    return "\n".join(out)


def _html_table(header, rows) -> str:
    h = "".join(f"<th>{html.escape(c)}</th>" for c in header)
    b = "".join("<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in r) + "</tr>" for r in rows)
    return f"<table><thead><tr>{h}</tr></thead><tbody>{b}</tbody></table>"


def _fits_text(fits: dict) -> list[str]:
    lines = []
    for s, e in fits.items():
        f = e["fit"]
        if f:
            lines.append(f"{s}: head(res) = {f['h0']:.4f} m + {f['C']:.3g} res^{f['p']:.2f} over {f['n']} measured "
                         f"runs (fit RMS {1000 * f['rms']:.1f} mm)" + (" - p at the search bound: not in the "
                                                                       "asymptotic range" if f["at_bound"] else ""))
        else:
            lines.append(f"{s}: {e['n_measured']} measured run(s): too few (3 needed) for an observed order")
        if e["slope_err_vs_dx"] is not None:
            lines.append(f"{s}: slope of log|head error vs measured| against log resolution: "
                         f"{e['slope_err_vs_dx']:.2f}; against log core-s: {_fmt(e['slope_err_vs_cost'], '{:.2f}')}")
    return lines


def write_sweep_report(points: list[Point], out: Path, case: str, fits: dict | None = None,
                       meta: dict | None = None) -> Path:
    """Write index.html, sweep.md, sweep.png and sweep.json into out (replaced as a whole)."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    paper = paper_point(case)
    fits = fits if fits is not None else apply_fits(points)
    allp = points + [paper]
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.tmp-", dir=out.parent))
    try:
        _figure(points, paper, tmp / "sweep.png")
        header, rows = _rows(allp)
        ch, crows = _cheapest_rows(allp)
        fit_lines = _fits_text(fits)
        Q = next((r.Q for r in PAPER_SPH if r.name == case), None)
        intro = (f"Weir case {case} (Q = {Q} m^3/s, measured head {MEASURED_HEAD.get(Q)} m, Rehbock "
                 f"{WEIR_EQUATIONS[0].head(Q):.4f} m at P = 2.8 m (full domain), {WEIR_EQUATIONS[0].head(Q, 2.0):.4f} m "
                 f"at P = 2.0 m (trimmed domain); each row's Rehbock error is at that run's own P). Core-seconds: wall time x threads (SPH) "
                 f"or MPI ranks (VOF) up to the first time the steady rule held (t_settled). 'ESTIMATE': "
                 f"the run was stopped after a short time and its cost to settle extrapolated (see the "
                 f"note); an estimated run's head, when shown, comes from the fitted convergence law, not "
                 f"from a run. The paper's point: ~24 h on 6 cores = {PAPER_CORE_S:,} core-s, dx = 0.01 m, "
                 f"full domain, its SPH head for {case}.")
        if meta and meta.get("partial"):
            intro = f"PARTIAL: {meta['partial']}; the sweep is still running. " + intro
        if meta and meta.get("load"):
            intro += (f" The machine was shared while the sweep ran (load average {meta['load']}); wall "
                      f"times, hence core-seconds, include that contention; CPU [s] is the CPU time the "
                      f"sweep's own processes used (runs it completed).")
        md = ["# Speed-accuracy sweep", "", intro, "", "![sweep](sweep.png)", "", "## Runs", "",
              _md_table(header, rows), "", "## Cheapest run reaching each accuracy level", "",
              _md_table(ch, crows), "", "## Observed order of convergence", ""] + [f"- {x}" for x in fit_lines] + [""]
        (tmp / "sweep.md").write_text("\n".join(md))
        b64 = base64.b64encode((tmp / "sweep.png").read_bytes()).decode("ascii")
        page = ("<!DOCTYPE html><html><head><meta charset='utf-8'><title>weir sweep</title><style>"
                "body{font-family:sans-serif;max-width:1400px;margin:1em auto;font-size:14px}"
                "table{border-collapse:collapse;font-size:12px}td,th{border:1px solid #ccc;padding:2px 5px}"
                "img{max-width:100%}</style></head><body><h1>Speed-accuracy sweep</h1>"
                f"<p>{html.escape(intro)}</p><img src='data:image/png;base64,{b64}' alt='error against core-seconds'>"
                f"<h2>Runs</h2>{_html_table(header, rows)}<h2>Cheapest run reaching each accuracy level</h2>"
                f"{_html_table(ch, crows)}<h2>Observed order of convergence</h2><ul>"
                + "".join(f"<li>{html.escape(x)}</li>" for x in fit_lines) + "</ul></body></html>")
        (tmp / "index.html").write_text(page)
        data = {"format": "weirlab-sweep/1", "case": case, "written": _dt.datetime.now(_dt.timezone.utc).isoformat(
            timespec="seconds"), "meta": meta or {}, "paper": asdict(paper),
                "points": [asdict(p) for p in points], "fits": fits,
                "cheapest": [dict(zip(ch, r)) for r in crows]}
        (tmp / "sweep.json").write_text(json.dumps(data, indent=1, default=str) + "\n")
        if out.exists():
            old = out.with_name(f".{out.name}.old-{os.getpid()}")
            os.replace(out, old)
            os.replace(tmp, out)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(tmp, out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return out


# ------------------------------------------------------------------------------------------------ CLI
def _floats(text: str, key: str) -> tuple[float, ...]:
    try:
        vals = tuple(float(v) for v in text.split(",") if v.strip())
    except ValueError:
        raise SystemExit(_usage_error(f"{key}: a comma-separated list of numbers [m] (got {text!r})")) from None
    if not vals or any(not (math.isfinite(v) and v > 0) for v in vals):
        raise SystemExit(_usage_error(f"{key}: every value must be > 0 [m] (got {text!r})"))
    return vals


def _usage_error(msg: str) -> int:
    print(f"compare sweep: {msg}", file=sys.stderr)
    return 2


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="python -m compare sweep",
        description="The speed-accuracy trade of the weir models: run the weir at a ladder of resolutions for "
                    "each solver (SPH: trimmed and full domain; VOF: interFoam), record particles or cells, "
                    "core-seconds to a settled head, the head error (vs measured, vs Rehbock), the nappe RMS "
                    "and the SPH-VOF distance, and write DIR/index.html, sweep.md, sweep.png, sweep.json.",
        epilog="Rungs predicted to exceed --budget-s run for --short-s only; their cost is estimated (and marked). "
               "Existing settled runs of a rung are reused (runs/sweep, runs/sph, runs/foam, --reuse-from) "
               "unless --fresh.")
    ap.add_argument("-o", "--out", default="reports/sweep", type=Path, metavar="DIR",
                    help="report directory, replaced as a whole (default: %(default)s)")
    ap.add_argument("--case", default="A2", help="Table 1 case: A1 A2 A3 B1 B2 (default %(default)s)")
    ap.add_argument("--solvers", default="sph,foam", help="comma-separated: sph, foam (default %(default)s)")
    ap.add_argument("--scenes", default="trim,full", help="SPH domains: trim, full (default %(default)s)")
    ap.add_argument("--sph-dx", default=",".join(f"{v:g}" for v in DEFAULT_SPH_DX), metavar="DX,...",
                    help="SPH particle spacings [m] (default %(default)s)")
    ap.add_argument("--foam-cell", default=",".join(f"{v:g}" for v in DEFAULT_FOAM_CELL), metavar="CELL,...",
                    help="VOF surface cell sizes [m] (default %(default)s)")
    ap.add_argument("--budget-s", type=float, default=300.0, metavar="S",
                    help="wall seconds a rung may take; a rung predicted to exceed it runs --short-s and is "
                         "estimated (default %(default)s)")
    ap.add_argument("--short-s", type=float, default=45.0, metavar="S",
                    help="wall seconds of a short run for an estimate (default %(default)s)")
    g = ap.add_mutually_exclusive_group()
    g.add_argument("--reuse", dest="reuse", action="store_true", default=True,
                   help="reuse matching run directories (default)")
    g.add_argument("--fresh", dest="reuse", action="store_false", help="redo every rung")
    ap.add_argument("--no-run", action="store_true", help="run nothing: reuse matching runs, skip the rest")
    ap.add_argument("--runs-dir", type=Path, default=REPO / "runs" / "sweep", metavar="DIR",
                    help="where the sweep's runs go (default: runs/sweep)")
    ap.add_argument("--reuse-from", type=Path, action="append", default=[], metavar="DIR",
                    help="also look for matching runs in DIR (repeatable)")
    ap.add_argument("--threads", type=int, default=2, help="SPH OpenMP threads (default %(default)s)")
    ap.add_argument("--max-frames", type=int, default=40, help="frames per run scored (default %(default)s)")
    ap.add_argument("--runs", nargs="+", type=Path, metavar="RUN",
                    help="score these run directories only (no ladder; each run measured as it is)")
    return ap


def _point_of(run: Path) -> Point:
    """A point from any run directory (for --runs): solver, scene and resolution from its files."""
    run = Path(run)
    r = read_run(run)
    if r.solver == "sph":
        sc = json.loads((run / "scene.json").read_text())
        name = str(sc.get("name", run.name))
        scene = "full" if name.endswith("-full") else "trim"
        return sph_point(run, Rung("sph", scene, r.resolution))
    return foam_point(run, Rung("foam", "vof", r.resolution))


def main(argv: list[str] | None = None) -> int:
    a = _parser().parse_args(argv)
    from .cli import check_out  # noqa: PLC0415

    bad = check_out(Path(a.out), [Path(r) for r in (getattr(a, "runs", None) or [])])
    if bad:
        return _usage_error(f"-o {a.out}: {bad}")
    solvers = tuple(s.strip() for s in a.solvers.split(",") if s.strip())
    scenes = tuple(s.strip() for s in a.scenes.split(",") if s.strip())
    if not solvers or any(s not in ("sph", "foam") for s in solvers):
        return _usage_error(f"--solvers: sph and/or foam (got {a.solvers!r})")
    if not scenes or any(s not in ("trim", "full") for s in scenes):
        return _usage_error(f"--scenes: trim and/or full (got {a.scenes!r})")
    if a.case not in {r.name for r in PAPER_SPH}:
        return _usage_error(f"--case: one of {', '.join(r.name for r in PAPER_SPH)} (got {a.case!r})")
    for key, v in (("--budget-s", a.budget_s), ("--short-s", a.short_s)):
        if not (math.isfinite(v) and v > 0):
            return _usage_error(f"{key}: must be > 0 [s] (got {v})")
    if a.threads < 1 or a.max_frames < 1:
        return _usage_error(f"--threads and --max-frames: must be >= 1 (got {a.threads}, {a.max_frames})")
    try:
        sph_dx = _floats(a.sph_dx, "--sph-dx")
        foam_cell = _floats(a.foam_cell, "--foam-cell")
    except SystemExit as e:
        return int(e.code)
    _SWEEP_Q[:] = [next(r.Q for r in PAPER_SPH if r.name == a.case)]
    meta = {"argv": list(argv) if argv is not None else sys.argv[1:]}
    try:
        meta["load"] = ", ".join(f"{v:.2f}" for v in os.getloadavg())
    except OSError:
        pass
    if a.runs:
        try:
            points = [_point_of(r) for r in a.runs]
        except (RunError, OSError, ValueError) as exc:
            return _usage_error(str(exc)) - 1
    else:
        o = Options(a.case, solvers, scenes, sph_dx, foam_cell, a.budget_s, a.short_s, a.reuse, not a.no_run,
                    a.runs_dir if a.runs_dir.is_absolute() else Path.cwd() / a.runs_dir,
                    tuple(p if p.is_absolute() else Path.cwd() / p for p in a.reuse_from), a.threads, a.max_frames)
        def partial(pts: list[Point], rungs: list[Rung]) -> None:
            try:
                score_points(pts, a.max_frames)
                fits = apply_fits(pts)
                write_sweep_report(pts, a.out, a.case, fits,
                                   {**meta, "partial": f"{len(pts)} of {len(rungs)} rungs done"})
            except Exception as exc:  # a partial report is a convenience: never stop the ladder for it
                print(f"compare sweep: partial report not written ({type(exc).__name__}: {exc})", file=sys.stderr)

        try:
            points = run_ladder(o, partial)
        except KeyboardInterrupt:
            print("\ncompare sweep: interrupted; nothing written", file=sys.stderr)
            return 130
    _say(f"scoring {sum(p.kind == 'measured' for p in points)} settled run(s)")
    score_points(points, a.max_frames)
    fits = apply_fits(points)
    out = write_sweep_report(points, a.out, a.case, fits, meta)
    for p in points:
        _say(f"{p.rung.label}: {_kind_label(p)}, " + (f"{p.core_s:,.0f} core-s" if p.core_s else "no cost")
             + (f", head {p.head:.4f} m ({_pct(p.err_measured)} vs measured)" if p.head is not None else ""))
    _say(f"wrote {out}/index.html, sweep.md, sweep.png, sweep.json")
    return 0
