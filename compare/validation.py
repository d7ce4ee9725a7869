"""The validation document: every measured head of the project, regenerated from run directories.

``python -m compare validation [RUN ...] [-o docs/validation.md]`` (``make validation``) reads each run directory
(default: every run under ``runs/sph`` and ``runs/foam`` that has a summary.json) and writes one Markdown page:
per run the solver, case, discharge, domain and its weir height P, resolution, scheme, status, the settled head
(the steady rule's value; for a run that ran its whole t_end, also the mean over its last ``--tail`` seconds),
the weir-equation band at the run's own P (Rehbock, Kindsvater-Carter, SIA: compare.reference) and the
head's distance to it, the measured head and the paper's SPH head where there are ones, the time to the
settled head, the core-seconds, the particle books, and the commit and date of the run.

``python -m compare weir-runs`` (``make weir-runs``) makes such run directories: the SPH weir at the given cases or
discharges and spacings, one ``python -m sph weir`` each, skipping a run directory that holds a finished run.
"""
from __future__ import annotations

import argparse
import datetime as _dt
import json
import math
import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .readers import RunError, read_run
from .reference import MEASURED_HEAD, PAPER_SPH, WEIR_HEIGHT, band_error, weir_band

REPO = Path(__file__).resolve().parent.parent
DEFAULT_OUT = REPO / "docs" / "validation.md"
TAIL_S = 6.0  # [s] mean over the last TAIL_S of a run that ran its whole t_end (a fixed-length run)


@dataclass
class Row:
    run: str
    solver: str
    case: str
    Q: float | None
    P: float | None
    domain: str
    resolution: float
    scheme: str
    start: str
    status: str
    head: float | None
    t_settled: float | None
    t_end: float | None
    tail: float | None
    band: tuple[float, float] | None
    measured: float | None
    paper: float | None
    core_s: float | None
    particles: str
    commit: str
    date: str


band = weir_band  # the name this page's callers and tests use


def _case(name: str, Q: float | None) -> str:
    for r in PAPER_SPH:
        if name.startswith(r.name + "-") and Q is not None and abs(Q - r.Q) < 1e-6:
            return r.name
    return ""


def read_row(path: Path, tail_s: float = TAIL_S) -> Row:
    run = read_run(path)
    s = run.summary
    num = s.get("numerics", {}) if run.solver == "sph" else {}
    start = "-"
    if run.solver == "sph":
        scheme = f"{num.get('preset', '?')} ({num.get('integrator', '?')}, {num.get('boundary', '?')} walls)"
        try:
            scene = json.loads((path / "scene.json").read_text())
            inl = (scene.get("inlets") or [{}])[0]
            start = ("warm (weir equations)" if len(scene.get("fluid", [])) > 1 else "table (at rest)") + (
                ", inflow over the water column" if inl.get("follow_level") else
                f", inflow below y = {inl.get('p1', [0, 0])[1]:g} m")
        except (OSError, ValueError, AttributeError, IndexError):
            start = "?"
        core_s = s.get("cpu_time_s")
        pc = s.get("particles", {})
        particles = (f"{pc.get('fluid_final', '?')} fluid, lost {pc.get('lost', '?')}, "
                     f"through a wall {pc.get('crossed_wall', '?')}")
    else:
        scheme = "interFoam (VOF)"
        core_s = s.get("cpu_time_s") or (s.get("wall_time_s", 0) * s.get("np", 1) if s.get("wall_time_s") else None)
        particles = f"{s.get('cells', '?')} cells"
    P = run.P if run.P is not None else WEIR_HEIGHT
    domain = "full" if abs(P - WEIR_HEIGHT) < 1e-6 else "trim"
    st = run.steady
    t, y = np.asarray(run.probe_t, float), np.asarray(run.probe_head, float)
    ok = np.isfinite(t) & np.isfinite(y)
    t, y = t[ok], y[ok]
    t_end = float(t[-1]) if t.size else None
    tail = None
    if t.size and s.get("status") == "completed" and t_end is not None and t_end > tail_s:
        tail = float(np.mean(y[t >= t_end - tail_s]))
    date = ""
    sj = path / "summary.json"
    if sj.exists():
        date = _dt.datetime.fromtimestamp(sj.stat().st_mtime, _dt.timezone.utc).strftime("%Y-%m-%d")
    return Row(run.name, "SPH" if run.solver == "sph" else "VOF", _case(run.name, run.Q), run.Q, P, domain,
               run.resolution, scheme, start, str(s.get("status", "?")), st.mean if st.settled else None,
               st.t_settled if st.settled else None, t_end, tail,
               band(run.Q, P) if run.Q else None, MEASURED_HEAD.get(round(run.Q, 3)) if run.Q else None,
               next((r.head for r in PAPER_SPH if r.name == _case(run.name, run.Q)), None),
               core_s, particles, str(s.get("git_commit", "?"))[:10], date)


def _f(v, fmt=".4f") -> str:
    return "-" if v is None or (isinstance(v, float) and not math.isfinite(v)) else format(v, fmt)


def _pct(v) -> str:
    return "-" if v is None else f"{100 * v:+.1f} %"


def render(rows: list[Row]) -> str:
    lines = ["# Validation: every measured head, from run directories", "",
             "Generated by `make validation` (`python -m compare validation`) from the run directories listed; "
             "regenerate it after new runs. Heads are the free-surface elevation above the crest 1.5 m upstream. "
             "`settled` is the steady rule's value (compare/settle.py); `tail` the mean over the last "
             f"{TAIL_S:g} s of a run that ran its whole t_end. The yardstick of a model is the band of the "
             "weir equations (Rehbock 1929, Kindsvater-Carter, SIA) at the model's OWN weir height P (the trimmed "
             "domain's is 2.0 m, the full one's 2.8 m): `vs band` is 0 inside it. The measured heads (0.565 / 0.474 / "
             "0.406 m at 156 / 111 / 89 l/s) sit 4-6 % above every weir equation at 89 and 111 l/s: they are shown, "
             "not used as targets. core-s = CPU seconds of the solver (all threads).", ""]
    hdr = ["run", "solver", "case", "Q [l/s]", "domain (P [m])", "dx / cell [m]", "scheme", "start, inflow", "status",
           "settled head [m]", "t_settled [s]", "tail head [m] (t_end)", "band at P [m]", "settled vs band",
           "tail vs band", "measured [m] (vs)", "paper SPH [m]", "core-s", "particles", "commit", "date"]
    lines.append("| " + " | ".join(hdr) + " |")
    lines.append("|" + "---|" * len(hdr))
    key = lambda r: (r.solver, r.Q or 0, r.domain, -r.resolution, r.run)  # noqa: E731
    for r in sorted(rows, key=key):
        h = r.head if r.head is not None else r.tail
        meas = f"{r.measured:.3f} ({_pct((h - r.measured) / r.measured)})" if (r.measured and h) else "-"
        lines.append("| " + " | ".join([
            r.run, r.solver, r.case or "-", _f(r.Q * 1000 if r.Q else None, ".0f"), f"{r.domain} ({_f(r.P, 'g')})",
            f"{r.resolution:g}", r.scheme, r.start, r.status, _f(r.head), _f(r.t_settled, ".1f"),
            f"{_f(r.tail)} ({_f(r.t_end, '.0f')} s)" if r.tail is not None else "-",
            f"{r.band[0]:.4f}-{r.band[1]:.4f}" if r.band else "-", _pct(band_error(r.head, r.band)),
            _pct(band_error(r.tail, r.band)), meas, _f(r.paper, ".3f"), _f(r.core_s, ".0f"), r.particles,
            r.commit, r.date]) + " |")
    lines.append("")
    return "\n".join(lines)


def _default_runs() -> list[Path]:
    out = []
    for sub in ("sph", "foam"):
        d = REPO / "runs" / sub
        if d.is_dir():
            out += sorted(p for p in d.iterdir() if (p / "summary.json").is_file())
    return out


def write_atomic(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "w") as f:
        f.write(text)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def main_validation(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(prog="python -m compare validation",
                                 description="Write the validation page (every head, its yardsticks) from run "
                                             "directories.")
    ap.add_argument("runs", nargs="*", type=Path, metavar="RUN", help="run directories (default: runs/sph/*, runs/foam/*)")
    ap.add_argument("-o", "--out", type=Path, default=DEFAULT_OUT, help="the page (default: docs/validation.md)")
    a = ap.parse_args(argv)
    runs = a.runs or _default_runs()
    if not runs:
        print("compare validation: no run directory (make weir-runs, make run-sph, make run-foam)", file=sys.stderr)
        return 1
    rows, bad = [], []
    for p in runs:
        try:
            rows.append(read_row(p))
        except (RunError, OSError, ValueError, KeyError) as exc:
            bad.append(f"{p}: {exc}")
    for b in bad:
        print(f"compare validation: skipped {b}", file=sys.stderr)
    if not rows:
        return 1
    write_atomic(a.out, render(rows))
    print(f"compare validation: {len(rows)} runs -> {a.out}")
    return 0


def main_weir_runs(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(prog="python -m compare weir-runs",
                                 description="Run the SPH weir at each case or discharge and spacing (one "
                                             "`python -m sph weir` each, one after the other); a run directory "
                                             "that holds a finished run is kept.")
    ap.add_argument("--cases", nargs="*", default=["A1", "A2", "A3", "B1", "B2"], help="Table 1 cases")
    ap.add_argument("--Q", nargs="*", type=float, default=[0.056, 0.133, 0.2], metavar="m3/s",
                    help="further discharges (z from the weir equations' head plus 0.05 m)")
    ap.add_argument("--dx", nargs="+", type=float, default=[0.04], metavar="m")
    ap.add_argument("--domain", default="trim", choices=("trim", "full"))
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--start", choices=("table", "weir_equations"), default=None, help="as python -m sph weir --start")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="scene overrides")
    a = ap.parse_args(argv)
    sfx = "-warm" if a.start == "weir_equations" else ""
    jobs = []
    for dx in a.dx:
        for c in a.cases:
            jobs.append((f"{c}-dx{dx:g}-{a.domain}{sfx}", ["--case", c, "--dx", repr(dx)]))
        for Q in a.Q:
            z = band(Q, WEIR_HEIGHT)[1] + WEIR_HEIGHT + 0.05  # [m] depth above the full reservoir's floor
            jobs.append((f"Q{Q:g}-dx{dx:g}-{a.domain}{sfx}", ["--Q", repr(Q), "--z", f"{z:.3f}", "--dx", repr(dx)]))
    failed = 0
    for name, args in jobs:
        run = REPO / "runs" / "sph" / name
        summ = run / "summary.json"
        if summ.is_file() and json.loads(summ.read_text()).get("status") in ("steady", "completed"):
            print(f"compare weir-runs: {name}: kept (finished)")
            continue
        cmd = [sys.executable, "-m", "sph", "weir", *args, "--domain", a.domain, "--threads", str(a.threads),
               "--quiet", "-o", str(run)] + (["--force"] if run.exists() else []) + (["--start", a.start] if a.start else []) + \
            [x for s in a.set for x in ("--set", s)]
        print("compare weir-runs: " + " ".join(cmd[2:]), flush=True)
        r = subprocess.run(cmd, cwd=REPO)
        failed += r.returncode != 0
    return 1 if failed else 0
