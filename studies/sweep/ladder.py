"""The ladder: the rungs of the sweep, coarse first, each reused, run, or run short and estimated."""
from __future__ import annotations

import datetime as _dt
import json
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from weirlab.readers import read_summary
from weirlab.settle import RULE

from weirlab.rundir import write_atomic

from ..engine import Job, JobResult, run_jobs
from .launch import REPO, foam_command, sph_command
from .matching import candidates, foam_matches, foam_wanted, settled_run, sph_matches, sph_wanted
from .model import (DEFAULT_FOAM_CELL, DEFAULT_SPH_DX, Point, Rung, estimate_from_short, foam_clock, foam_point,
                    foam_work, predict_core_s, sph_point, sph_work)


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
    engine: dict = field(default_factory=dict)  # run_jobs keywords: workers, cluster, the cluster's options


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


def say(msg: str) -> None:
    print(f"studies sweep: {msg}", flush=True)


def _eta(msg: str) -> None:
    if sys.stderr.isatty():
        sys.stderr.write("\r" + msg + "   ")
        sys.stderr.flush()


def _waves(rungs: list[Rung]) -> list[list[tuple[int, Rung]]]:
    """The rungs grouped by resolution, coarse first: the rungs of one wave are independent jobs (one per
    solver and scene), each predicted from the coarser waves only."""
    waves: list[list[tuple[int, Rung]]] = []
    for i, r in enumerate(rungs):
        if waves and waves[-1][0][1].resolution == r.resolution:
            waves[-1].append((i, r))
        else:
            waves.append([(i, r)])
    return waves


def run_ladder(o: Options, on_point=None) -> list[Point]:
    """Run (or reuse, or estimate) every rung, coarse first; on_point(points, rungs) after each one (the
    partial report). The rungs of one resolution are dispatched together through studies.engine (o.jobs at
    a time; o.engine: the cluster and its options); the points are those of running them one after the
    other. A signal stops the study: KeyboardInterrupt."""
    rungs = ladder(o)
    points: list[Point] = []
    works: dict[int, tuple[np.ndarray, np.ndarray]] = {}
    search = [o.runs_dir / "sph", o.runs_dir / "foam", REPO / "runs" / "sph", REPO / "runs" / "foam",
              *o.reuse_from]
    cands = candidates(search) if o.reuse else []
    t_start = time.monotonic()
    for wave in _waves(rungs):
        found: dict[int, Point] = {}
        planned: list[tuple[int, Rung, Path, Job]] = []
        for i, r in wave:
            same = [p for p in points if p.solver == r.solver and p.scene == r.scene]
            head = f"[{i + 1}/{len(rungs)}] {r.label}"
            d = _rung_dir(o, r)
            p = _reuse(o, r, d, cands) if o.reuse else None
            if p is not None:
                say(f"{head}: reused {p.path} ({p.kind}" + (f", {p.core_s:.0f} core-s" if p.core_s else "") + ")")
            elif not o.run:
                p = Point(r.solver, r.scene, r.resolution, "skipped", note="no matching run (--no-run)")
                say(f"{head}: skipped (no matching run, --no-run)")
            if p is not None:
                found[i] = p
                continue
            pred = predict_core_s(same, r)
            nthreads = o.threads if r.solver == "sph" else 1
            pred_wall = pred / nthreads if pred else None
            full = pred_wall is None or pred_wall <= o.budget_s
            cap = (o.budget_s * 1.5 if pred_wall else o.budget_s) if full else o.short_s
            what = (f"predicted {pred_wall:.0f} s wall" if pred_wall else "no prediction yet") + \
                   (f", run to a settled head (stopped at {cap:.0f} s)" if full else
                    f" > budget {o.budget_s:.0f} s: short run of {cap:.0f} s, cost estimated")
            say(f"{head}: {what}")
            planned.append((i, r, d, _job(o, r, d, cap)))
        if planned:
            _eta(f"sweep: rungs {planned[0][0] + 1}-{planned[-1][0] + 1} of {len(rungs)}, "
                 f"{time.monotonic() - t_start:.0f} s so far")
            results = run_jobs([j for *_, j in planned], **o.engine)
            if any(res.status == "interrupted" for res in results):
                raise KeyboardInterrupt
            for (i, r, d, job), res in zip(planned, results):
                p = _point_of_job(o, r, d, job, res)
                say(f"[{i + 1}/{len(rungs)}] {r.label}: {p.kind}" + (f", {p.core_s:.0f} core-s" if p.core_s else "")
                    + (f" (t = {p.t_reached:.2f} s simulated)" if p.t_reached else "") + (f"; {p.note}" if p.note else ""))
                found[i] = p
        for i, _ in wave:  # in the order of the rungs, as one after the other
            p = found[i]
            if p.kind == "short" and p.core_s:
                _finish_estimate(o, p, points, works)
            points.append(p)
            if p.kind == "measured" and p.path:
                works[id(p)] = (sph_work(Path(p.path))[:2] if p.solver == "sph" else foam_work(Path(p.path)))
            if on_point is not None and len(points) < len(rungs):
                on_point(points, rungs)
    return points


def _reuse(o: Options, r: Rung, d: Path, cands: list[Path]) -> Point | None:
    """A settled matching run (the sweep's own directory first, then runs/sph, runs/foam, --reuse-from),
    else the sweep's own short run of this rung."""
    wanted = sph_wanted(o.case, r) if r.solver == "sph" else foam_wanted(o.case, r)
    if wanted is None:
        return None
    match = sph_matches if r.solver == "sph" else foam_matches
    for c in [d] + [c for c in cands if c != d]:
        if (c / "summary.json").is_file() and settled_run(c) and match(c, wanted):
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
        s = read_summary(d)
        p.n = s.get("cells")
        p.t_reached = float(t[-1]) if t.size else None
        p.core_s = (p.wall_s or 0) * (p.threads or 1)
        loop = foam_clock(d)  # interFoam's own wall time; the rest (meshing, start) is not scaled
        m.setdefault("overhead_core_s", max((p.wall_s or 0) - loop, 0.0) * (p.threads or 1))
    p.estimate = {"overhead_core_s": m.get("overhead_core_s", 0.0)}
    return p


def _job(o: Options, r: Rung, d: Path, cap: float) -> Job:
    cmd = sph_command(o.case, r, o.threads, d) if r.solver == "sph" else foam_command(o.case, r, d)
    d.parent.mkdir(parents=True, exist_ok=True)
    # the solvers' --force replaces only their own earlier run; the command already carries it
    return Job(f"{o.case} {r.label}", tuple(cmd), d, threads=o.threads if r.solver == "sph" else 1, cwd=REPO,
               force=(), cap_s=cap, reuse=False)  # the sweep matched (or refused) what run_dir holds


def _point_of_job(o: Options, r: Rung, d: Path, job: Job, res: JobResult) -> Point:
    threads = job.threads
    if res.status != "capped":
        p = sph_point(d, r) if r.solver == "sph" else foam_point(d, r)
        p.cpu_s = p.cpu_s or res.cpu_s
        if p.kind != "measured" and res.returncode not in (0, None) and p.kind != "failed":
            p.kind = "failed"
            p.note = f"exit status {res.returncode}; see {job.log_path}"
        return p
    m = {"kind": "short", "wall_s": res.wall_s, "cpu_s": None, "threads": threads, "cap_s": job.cap_s,
         "command": list(job.argv), "when": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")}
    if d.is_dir():
        write_atomic(d / "sweep_rung.json", json.dumps(m, indent=1))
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
        floor = RULE["t_min"] + 2 * RULE["window"]
    overhead = (p.estimate or {}).get("overhead_core_s", 0.0)
    estimate_from_short(p, ref, works.get(id(ref)) if ref else None, overhead, floor)
    if ref is not None and ref.scene != p.scene and p.estimate:
        p.estimate["note"] = f"reference from the {ref.scene} scene (none settled in {p.scene})"
