"""Readers of run-directory files that more than one layer needs: the SPH core's probes.csv and
summary.json, and interFoam's solver log (its time steps and execution times).
"""
from __future__ import annotations

import csv
import json
import math
import re
from pathlib import Path


# SPH scene.json: the fluid regions of a start mapped from another run's state (sph/remap.py) are named
# mapped0, mapped1, ...: the readers tell that start by it
MAPPED_REGION_PREFIX = "mapped"

def read_probes(path: str | Path) -> dict[str, list[float]]:
    """An SPH run's probes.csv as columns (NaN where dry; a row being written, shorter than the header,
    is left out)."""
    with open(path, newline="") as f:
        rd = csv.reader(f)
        head = next(rd)
        cols: dict[str, list[float]] = {h: [] for h in head}
        for row in rd:
            if len(row) != len(head):
                continue
            for h, v in zip(head, row):
                try:
                    cols[h].append(float(v))
                except ValueError:
                    cols[h].append(math.nan)
    return cols


def read_summary(run: str | Path) -> dict:
    """RUN/summary.json as a dict; {} when it is missing or unreadable (a run that did not finish)."""
    try:
        d = json.loads((Path(run) / "summary.json").read_text())
    except (OSError, ValueError):
        return {}
    return d if isinstance(d, dict) else {}


_TIME_RE = re.compile(r"^Time = ([0-9.eE+-]+)\s*$")
_EXEC_RE = re.compile(r"^ExecutionTime = ([0-9.eE+-]+) s\s+ClockTime = ([0-9.eE+-]+) s")


def foam_log_steps(log: str | Path) -> tuple[list[float], list[float], list[float]]:
    """(simulated time [s], cumulative ExecutionTime [s] (CPU), ClockTime [s] (wall)) of each completed
    time step of an OpenFOAM solver log (log.interFoam); empty lists when the log is missing."""
    ts: list[float] = []
    es: list[float] = []
    cs: list[float] = []
    log = Path(log)
    if not log.is_file():
        return ts, es, cs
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
            cs.append(float(m.group(2)))
            cur = None
    return ts, es, cs
