"""Launching a solver's CLI for one rung: in its own session, stopped at a wall-time cap (the SPH with
SIGTERM to its group, foam_cases with SIGINT, which writes its summary), with its CPU time."""
from __future__ import annotations

import os
import resource
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from .model import Rung

REPO = Path(__file__).resolve().parent.parent.parent
PY = sys.executable


def sph_command(case: str, rung: Rung, threads: int, out: Path) -> list[str]:
    """The `python -m sph weir` command line of a rung."""
    return [PY, "-m", "sph", "weir", "--case", case, "--dx", f"{rung.resolution:g}", "--domain", rung.scene,
            "--threads", str(threads), "--quiet", "--force", "-o", str(out)]


def foam_command(case: str, rung: Rung, out: Path) -> list[str]:
    """The `python -m foam_cases` command line of a rung."""
    return [PY, "-m", "foam_cases", "--case", case, "--cell", f"{rung.resolution:g}", "--quiet", "--force",
            "-o", str(out)]


@dataclass
class Launch:
    rc: int | None
    wall_s: float
    cpu_s: float | None
    stopped: bool  # stopped by the sweep at its time cap


def launch(cmd: list[str], cap_s: float, kind: str, log: Path) -> Launch:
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
    return Launch(proc.returncode, wall, cpu if not stopped else None, stopped)
