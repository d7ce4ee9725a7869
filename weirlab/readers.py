"""Readers of run-directory files that more than one layer needs: the SPH core's probes.csv and
summary.json, and interFoam's solver log (its time steps and execution times).
"""
from __future__ import annotations

import csv
import json
import math
import re
import xml.etree.ElementTree as ET
from pathlib import Path


# SPH scene.json: the fluid regions of a start mapped from another run's state (sph/remap.py) are named
# mapped0, mapped1, ...: the readers tell that start by it
MAPPED_REGION_PREFIX = "mapped"


def parse_pvd(text: str, path: Path) -> list[tuple[float, Path]]:
    """The (time [s], snapshot file) pairs of an SPH run's series.pvd (text read from ``path``), by time; a
    resumed run lists a time again, and the later entry (the one written last) counts. ValueError naming
    the file for a document that is not a VTK collection or a time that is not a finite number."""
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise ValueError(f"{path}: not a VTK collection ({exc})") from exc
    by_t: dict[float, Path] = {}
    for ds in root.iter("DataSet"):
        v = ds.get("timestep")
        try:
            t = float(v)
        except (TypeError, ValueError, OverflowError):
            t = math.nan
        if not math.isfinite(t):
            raise ValueError(f"{path}: DataSet file={ds.get('file', '')!r}: timestep: expected a finite number "
                             f"(got {v!r:.80})")
        by_t[t] = path.parent / ds.get("file", "")
    return sorted(by_t.items())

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
