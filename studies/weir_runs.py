"""`python -m studies weir-runs` (`make weir-runs`): the SPH weir runs the validation page reads.

The SPH weir at the given Table 1 cases and further discharges, at each spacing, one `python -m sph weir` each
into runs/sph/, dispatched as independent jobs through studies.engine (--jobs at a time, local or Slurm); a
run directory that holds a finished run is kept, an interrupted one continued.
`python -m compare validation` (`make validation`) then writes docs/validation.md from them.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from weirlab.reference import CASES, START_MARGIN, start_of

from .engine import Job, JobResult, add_cli_options, cli_options, run_jobs

REPO = Path(__file__).resolve().parent.parent


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m studies weir-runs",
                                 description="Run the SPH weir at each case or discharge and spacing (one "
                                             "`python -m sph weir` each, --jobs at a time); a run directory "
                                             "that holds a finished run is kept.")
    ap.add_argument("--cases", nargs="*", default=list(CASES), help="Table 1 cases")
    ap.add_argument("--Q", nargs="*", type=float, default=[0.056, 0.133, 0.2], metavar="m3/s",
                    help=f"further discharges (z from the weir equations' head plus {START_MARGIN} m)")
    ap.add_argument("--dx", nargs="+", type=float, default=[0.04], metavar="m")
    ap.add_argument("--domain", default="trim", choices=("trim", "full"))
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--start", choices=("table", "weir_equations"), default=None, help="as python -m sph weir --start")
    ap.add_argument("--refine", type=float, default=None, metavar="R",
                    help="as python -m sph weir --refine: particles of dx / 2 over the crest zone and the jet")
    ap.add_argument("--refine-depth", type=float, default=None, metavar="D",
                    help="as python -m sph weir --refine-depth (with --refine)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="scene overrides")
    add_cli_options(ap)
    a = ap.parse_args(argv)
    try:
        engine = cli_options(a)
    except ValueError as exc:
        print(f"studies weir-runs: {exc}", file=sys.stderr)
        return 2
    if a.refine_depth is not None and a.refine is None:
        print("studies weir-runs: --refine-depth needs --refine", file=sys.stderr)
        return 2
    from sph.__main__ import refine_suffix  # noqa: PLC0415 - the front end's run names (studies: the layer above)
    sfx = ("-warm" if a.start == "weir_equations" else "") + refine_suffix(a.refine or 0.0, a.refine_depth or 0.0)
    refine = ([] if a.refine is None else ["--refine", repr(a.refine)]) + \
        ([] if a.refine_depth is None else ["--refine-depth", repr(a.refine_depth)])
    jobs = []
    for dx in a.dx:
        for c in a.cases:
            jobs.append((f"{c}-dx{dx:g}-{a.domain}{sfx}", ["--case", c, "--dx", repr(dx)]))
        for Q in a.Q:
            z = start_of(Q)[1]  # [m] depth above the full reservoir's floor
            jobs.append((f"Q{Q:g}-dx{dx:g}-{a.domain}{sfx}", ["--Q", repr(Q), "--z", f"{z:.3f}", "--dx", repr(dx)]))
    todo = []
    for name, args in jobs:
        run = REPO / "runs" / "sph" / name
        cmd = [sys.executable, "-m", "sph", "weir", *args, "--domain", a.domain, "--threads", str(a.threads),
               "--quiet"] + (["--start", a.start] if a.start else []) + refine + [x for s in a.set for x in ("--set", s)]
        todo.append(Job(name, tuple(cmd + ["-o", str(run)]), run, threads=a.threads, cwd=REPO,
                        resume=tuple(cmd + ["--resume", str(run)])))

    def said(r: JobResult) -> None:
        print(f"studies weir-runs: {r.job.name}: {'kept (finished)' if r.status == 'reused' else r.status}"
              + (f" ({r.message})" if r.message and r.status != "reused" else ""), flush=True)

    results = run_jobs(todo, on_result=said, **engine)
    if any(r.status == "interrupted" for r in results):
        return 130
    return 1 if any(r.status == "failed" for r in results) else 0
