"""`python -m studies weir-runs` (`make weir-runs`): the SPH weir runs the validation page reads.

The SPH weir at the given Table 1 cases and further discharges, at each spacing, one `python -m sph weir` each
(one after the other) into runs/sph/; a run directory that holds a finished run is kept.
`python -m compare validation` (`make validation`) then writes docs/validation.md from them.
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

from weirlab.reference import CASES, START_MARGIN, start_of

REPO = Path(__file__).resolve().parent.parent


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m studies weir-runs",
                                 description="Run the SPH weir at each case or discharge and spacing (one "
                                             "`python -m sph weir` each, one after the other); a run directory "
                                             "that holds a finished run is kept.")
    ap.add_argument("--cases", nargs="*", default=list(CASES), help="Table 1 cases")
    ap.add_argument("--Q", nargs="*", type=float, default=[0.056, 0.133, 0.2], metavar="m3/s",
                    help=f"further discharges (z from the weir equations' head plus {START_MARGIN} m)")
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
            z = start_of(Q)[1]  # [m] depth above the full reservoir's floor
            jobs.append((f"Q{Q:g}-dx{dx:g}-{a.domain}{sfx}", ["--Q", repr(Q), "--z", f"{z:.3f}", "--dx", repr(dx)]))
    failed = 0
    for name, args in jobs:
        run = REPO / "runs" / "sph" / name
        summ = run / "summary.json"
        if summ.is_file() and json.loads(summ.read_text()).get("status") in ("steady", "completed"):
            print(f"studies weir-runs: {name}: kept (finished)")
            continue
        cmd = [sys.executable, "-m", "sph", "weir", *args, "--domain", a.domain, "--threads", str(a.threads),
               "--quiet", "-o", str(run)] + (["--force"] if run.exists() else []) + (["--start", a.start] if a.start else []) + \
            [x for s in a.set for x in ("--set", s)]
        print("studies weir-runs: " + " ".join(cmd[2:]), flush=True)
        r = subprocess.run(cmd, cwd=REPO)
        failed += r.returncode != 0
    return 1 if failed else 0
