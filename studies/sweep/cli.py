"""`python -m studies sweep`: the command line of the sweep."""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
from pathlib import Path

from compare.cli import check_out
from compare.readers import RunError, read_run
from weirlab.reference import CASES

from ..engine import add_cli_options, cli_options
from .ladder import Options, run_ladder, say
from .launch import REPO
from .model import DEFAULT_FOAM_CELL, DEFAULT_SPH_DX, _SWEEP_Q, Point, Rung, apply_fits, foam_point, score_points, sph_point
from .page import kind_label, pct, write_sweep_report


def _floats(text: str, key: str) -> tuple[float, ...]:
    try:
        vals = tuple(float(v) for v in text.split(",") if v.strip())
    except ValueError:
        raise SystemExit(_usage_error(f"{key}: a comma-separated list of numbers [m] (got {text!r})")) from None
    if not vals or any(not (math.isfinite(v) and v > 0) for v in vals):
        raise SystemExit(_usage_error(f"{key}: every value must be > 0 [m] (got {text!r})"))
    return vals


def _usage_error(msg: str) -> int:
    print(f"studies sweep: {msg}", file=sys.stderr)
    return 2


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="python -m studies sweep",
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
    add_cli_options(ap, "rungs of one resolution")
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
    bad = check_out(Path(a.out), [Path(r) for r in (getattr(a, "runs", None) or [])])
    if bad:
        return _usage_error(f"-o {a.out}: {bad}")
    solvers = tuple(s.strip() for s in a.solvers.split(",") if s.strip())
    scenes = tuple(s.strip() for s in a.scenes.split(",") if s.strip())
    if not solvers or any(s not in ("sph", "foam") for s in solvers):
        return _usage_error(f"--solvers: sph and/or foam (got {a.solvers!r})")
    if not scenes or any(s not in ("trim", "full") for s in scenes):
        return _usage_error(f"--scenes: trim and/or full (got {a.scenes!r})")
    if a.case not in CASES:
        return _usage_error(f"--case: one of {', '.join(CASES)} (got {a.case!r})")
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
    try:
        engine = cli_options(a)
    except ValueError as exc:
        return _usage_error(str(exc))
    _SWEEP_Q[:] = [CASES[a.case].Q]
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
                    tuple(p if p.is_absolute() else Path.cwd() / p for p in a.reuse_from), a.threads, a.max_frames,
                    engine)
        def partial(pts: list[Point], rungs: list[Rung]) -> None:
            try:
                score_points(pts, a.max_frames)
                fits = apply_fits(pts)
                write_sweep_report(pts, a.out, a.case, fits,
                                   {**meta, "partial": f"{len(pts)} of {len(rungs)} rungs done"})
            except Exception as exc:  # a partial report is a convenience: never stop the ladder for it
                print(f"studies sweep: partial report not written ({type(exc).__name__}: {exc})", file=sys.stderr)

        try:
            points = run_ladder(o, partial)
        except KeyboardInterrupt:
            print("\nstudies sweep: interrupted; nothing written", file=sys.stderr)
            return 130
    say(f"scoring {sum(p.kind == 'measured' for p in points)} settled run(s)")
    score_points(points, a.max_frames)
    fits = apply_fits(points)
    out = write_sweep_report(points, a.out, a.case, fits, meta)
    for p in points:
        say(f"{p.rung.label}: {kind_label(p)}, " + (f"{p.core_s:,.0f} core-s" if p.core_s else "no cost")
             + (f", head {p.head:.4f} m ({pct(p.err_measured)} vs measured)" if p.head is not None else ""))
    say(f"wrote {out}/index.html, sweep.md, sweep.png, sweep.json")
    return 0
