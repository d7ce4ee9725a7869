"""Post-processing of an interFoam weir run: the readers of its postProcessing/ records and logs, and the
summary (RUN/head.csv and RUN/summary.json).

OpenFOAM v1912 writes the gauge column as `sets` .xy files, the fluxes and the water volume as
surfaceFieldValue / volFieldValue .dat tables and the health record as fieldMinMax.dat (`location true`:
parenthesised cell centres). They are read here with numpy and a regular expression (foamlib's table
readers are its optional part, which needs pandas); the solver log through weirlab.readers.
"""
from __future__ import annotations

import json
import re
import signal
import subprocess
from pathlib import Path

import numpy as np

from weirlab.readers import foam_log_steps
from weirlab.reference import measured_head
from weirlab.rundir import write_atomic
from weirlab.settle import settle

from .parameters import SETTLE, Parameters, rehbock_head

REPO = Path(__file__).resolve().parent.parent

# ---------------------------------------------------------------------------------------------- results

def _read_xy(path: Path) -> np.ndarray:
    a = np.loadtxt(path, ndmin=2)
    return a[np.argsort(a[:, 0])]


def _head_of(sample_dir: Path) -> float | None:
    """Free-surface elevation [m] from one sample of the gauge column: the bottom face plus the sum of
    alpha times the cell height, cell by cell (the cells below the column are under water)."""
    try:
        faces = _read_xy(sample_dir / "faces_alpha.water.xy")[:, 0]
        cells = _read_xy(sample_dir / "cells_alpha.water.xy")
    except (OSError, ValueError, IndexError):
        return None
    if faces.size < 2 or cells.shape[0] != faces.size - 1:
        return None
    return float(faces[0] + np.sum(np.clip(cells[:, 1], 0.0, 1.0) * np.diff(faces)))


class HeadReader:
    """Incremental reader of postProcessing/gauge/<time>/ (a sample is complete once a later one exists
    or the run has ended)."""

    def __init__(self, run_dir: Path):
        self.root = Path(run_dir) / "postProcessing" / "gauge"
        self.seen: dict[str, float] = {}
        self.t: list[float] = []
        self.h: list[float] = []

    def update(self, final: bool = False) -> None:
        if not self.root.is_dir():
            return
        names = []
        for d in self.root.iterdir():
            try:
                names.append((float(d.name), d.name))
            except ValueError:
                continue
        names.sort()
        if not final:
            names = names[:-1]
        for tv, name in names:
            if name in self.seen:
                continue
            h = _head_of(self.root / name)
            if h is None:
                continue
            self.seen[name] = tv
            self.t.append(tv)
            self.h.append(h)
        order = np.argsort(self.t)
        self.t = [self.t[i] for i in order]
        self.h = [self.h[i] for i in order]


_MINMAX = re.compile(r"^(\S+)\s+(\S+)\s+(\S+)\s+\(([^)]*)\)\s+(\S+)\s+\(([^)]*)\)")


def _minmax_row(line: str) -> tuple[str, float, float, list[float], float, list[float]] | None:
    """One row of fieldMinMax.dat (`location true`): (field, t, min, min_at, max, max_at), the locations
    cell centres [x, y, z] [m]; None for a header, a partial or a malformed line."""
    m = _MINMAX.match(line)
    if not m:
        return None
    try:
        return (m[2], float(m[1]), float(m[3]), [float(x) for x in m[4].split()], float(m[5]),
                [float(x) for x in m[6].split()])
    except ValueError:
        return None


def read_head(run_dir: Path) -> tuple[np.ndarray, np.ndarray]:
    """Head series (t [s], head above the crest [m]) at the gauge of a run."""
    r = HeadReader(run_dir)
    r.update(final=True)
    return np.asarray(r.t), np.asarray(r.h)


def _read_dat(path: Path) -> np.ndarray:
    rows = []
    for line in path.read_text().splitlines():
        if not line.strip() or line.startswith("#"):
            continue
        try:
            rows.append([float(x) for x in line.split()])
        except ValueError:
            continue
    return np.asarray(rows, dtype=float).reshape(-1, len(rows[0]) if rows else 1)


def _series(run_dir: Path, name: str) -> np.ndarray:
    """Concatenate postProcessing/<name>/<start>/*.dat over restarts, by time."""
    root = Path(run_dir) / "postProcessing" / name
    parts = [_read_dat(f) for f in sorted(root.glob("*/*.dat"))] if root.is_dir() else []
    parts = [a for a in parts if a.size]
    if not parts:
        return np.zeros((0, 3))
    a = np.concatenate(parts)
    _, idx = np.unique(a[:, 0], return_index=True)
    return a[idx]


def read_fluxes(run_dir: Path) -> dict[str, np.ndarray]:
    """Water fluxes [m^3/s] by time step: 't', 'inflow' (into the domain at the inlet), 'outflow' (out
    through the outlet, the atmosphere and the vent), and 'volume' [m^3] of water in the domain."""
    inl = _series(run_dir, "inletFlux")
    out = _series(run_dir, "outletFlux")
    atm = _series(run_dir, "atmosphereFlux")
    vent = _series(run_dir, "ventFlux")
    vol = _series(run_dir, "waterVolume")
    if min(len(inl), len(out), len(atm), len(vol)) == 0:
        return {"t": np.zeros(0), "inflow": np.zeros(0), "outflow": np.zeros(0), "volume": np.zeros(0)}
    t = inl[:, 0]
    o = np.interp(t, out[:, 0], out[:, 2]) + np.interp(t, atm[:, 0], atm[:, 2])
    if len(vent):
        o = o + np.interp(t, vent[:, 0], vent[:, 2])
    return {"t": t, "inflow": -inl[:, 2], "outflow": o, "volume": np.interp(t, vol[:, 0], vol[:, 1])}


def read_health(run_dir: Path) -> dict[str, dict[str, np.ndarray]]:
    """The fieldMinMax record (postProcessing/health/<start>/fieldMinMax.dat, every time step) by field
    ('mag(U)', 'p_rgh', 'alpha.water'): arrays 't', 'min', 'min_at' (n x 3 cell centres [m]), 'max', 'max_at'."""
    rows: dict[str, list] = {}
    root = Path(run_dir) / "postProcessing" / "health"
    for f in sorted(root.glob("*/fieldMinMax.dat")) if root.is_dir() else []:
        for line in f.read_text(errors="replace").splitlines():
            row = _minmax_row(line)
            if row is not None:
                rows.setdefault(row[0], []).append(row[1:])
    out = {}
    for name, r in rows.items():
        t, lo, lo_at, hi, hi_at = zip(*r)
        out[name] = {"t": np.array(t), "min": np.array(lo), "min_at": np.array(lo_at), "max": np.array(hi),
                     "max_at": np.array(hi_at)}
    return out


def _health_summary(hl: dict[str, dict[str, np.ndarray]]) -> dict:
    """Peaks of the run: the largest |U| and where, and the bounds of alpha.water (MULES keeps it in
    [0, 1] up to round-off)."""
    out: dict = {}
    u = hl.get("mag(U)")
    if u is not None and u["t"].size:
        k = int(np.nanargmax(np.where(np.isfinite(u["max"]), u["max"], -np.inf)))
        out.update(U_max=float(u["max"][k]), U_max_at=[float(c) for c in u["max_at"][k][:2]], t_U_max=float(u["t"][k]))
    a = hl.get("alpha.water")
    if a is not None and a["t"].size:
        out.update(alpha_min=float(np.nanmin(a["min"])), alpha_max=float(np.nanmax(a["max"])))
    return out


def _violation(hl: dict[str, dict[str, np.ndarray]], tol: float) -> dict | None:
    """The first recorded step at which alpha.water left [-tol, 1 + tol] (interFoam's runTimeControl
    stops there, controlDict `boundedLow`/`boundedHigh`) or |U| was not finite; None if there is none."""
    found = []
    a = hl.get("alpha.water")
    if a is not None:
        for vals, at, bad in ((a["min"], a["min_at"], a["min"] < -tol), (a["max"], a["max_at"], a["max"] > 1 + tol)):
            if bad.any():
                k = int(np.argmax(bad))
                found.append({"kind": "alpha_unbounded", "time": float(a["t"][k]), "value": float(vals[k]),
                              "at": [float(c) for c in at[k][:2]]})
    u = hl.get("mag(U)")
    if u is not None and (~np.isfinite(u["max"])).any():
        k = int(np.argmax(~np.isfinite(u["max"])))
        found.append({"kind": "non_finite", "time": float(u["t"][k]), "value": float(u["max"][k]),
                      "at": [float(c) for c in u["max_at"][k][:2]]})
    return min(found, key=lambda v: v["time"]) if found else None


def _failure(run_dir: Path, hl: dict[str, dict[str, np.ndarray]], violation: dict | None, tol: float,
             killed: int | None = None) -> dict:
    """Where and when a failed run stopped: the kind (a health limit of the record, else the solver's own
    error), the application (the newest log.*), its last time and step, the last Courant numbers and
    deltaT, the last recorded max |U| and its cell centre, and a hint."""
    logs = [f for f in run_dir.glob("log.*") if f.name != "log.Allrun"]
    last = max(logs, key=lambda f: f.stat().st_mtime) if logs else run_dir / "log.Allrun"
    out: dict = {"application": last.name.removeprefix("log.") if logs else "Allrun", "log": str(last),
                 "time": None, "step": None, "courant_max": None, "interface_courant_max": None, "deltaT": None}
    steps = 0
    try:
        for line in last.read_text(errors="replace").splitlines():
            if line.startswith("Time = "):
                steps += 1
                out["time"] = float(line.split("=", 1)[1])
            elif line.startswith("Courant Number mean:"):
                out["courant_max"] = float(line.rsplit("max:", 1)[1])
            elif line.startswith("Interface Courant Number mean:"):
                out["interface_courant_max"] = float(line.rsplit("max:", 1)[1])
            elif line.startswith("deltaT = "):
                out["deltaT"] = float(line.split("=", 1)[1])
    except (OSError, ValueError, IndexError):
        pass
    out["step"] = steps or None
    u = hl.get("mag(U)")
    where = ""
    if u is not None and u["t"].size:
        out["U_max_last"] = float(u["max"][-1])
        out["U_max_last_at"] = [float(c) for c in u["max_at"][-1][:2]]
        where = " near ({:.3g}, {:.3g}) m".format(*out["U_max_last_at"])
    if violation is not None:
        v = violation
        out["kind"] = v["kind"]
        where = " near ({:.3g}, {:.3g}) m".format(*v["at"]) if len(v["at"]) == 2 else ""
        if v["kind"] == "alpha_unbounded":
            out["what"] = (f"alpha.water reached {v['value']:.4g} at t = {v['time']:.6g} s{where} (allowed "
                           f"[{-tol:g}, {1 + tol:g}], alphaTol); interFoam stopped at that step (runTimeControl) "
                           f"and wrote it")
            out["hint"] = ("the time step is too large for MULES to keep alpha.water bounded: lower maxAlphaCo "
                           "(<= 1) and maxCo in system/parameters")
        else:
            out["what"] = f"|U| became {v['value']} at t = {v['time']:.6g} s{where}"
            out["hint"] = "lower maxCo / maxAlphaCo (system/parameters) or refine or smooth the mesh there"
        return out
    sig = killed if killed in _EXTERNAL else _killed_by(run_dir, last)
    if sig is not None:
        name = _signame(sig)
        out["kind"] = "killed"
        out["signal"] = name
        out["what"] = (f"{out['application']} was killed by {name} at t = {out['time']} s (step {out['step']}): "
                       "stopped from outside, not a numerical failure")
        oom = " (often the out-of-memory killer)" if sig == signal.SIGKILL else ""
        out["hint"] = (f"{out['application']} received {name}{oom}; the "
                       "fields written so far are kept: python -m foam_cases ... --resume RUN continues from the "
                       "latest written time")
        return out
    out["kind"] = "solver_error"
    if out["application"] == "interFoam":
        out["hint"] = (f"interFoam stopped at t = {out['time']} s (step {out['step']}); the largest |U| of the "
                       f"last recorded step was{where}: lower maxCo / maxAlphaCo (system/parameters) or refine "
                       f"or smooth the mesh there; see {last.name}")
    else:
        out["hint"] = f"{out['application']} failed before or around the solver: see {last.name} and log.Allrun"
    return out


def _signame(n: int) -> str:
    try:
        return signal.Signals(n).name
    except ValueError:
        return f"signal {n}"


# signals sent from outside (a user, a job scheduler, the out-of-memory killer); SIGFPE, SIGSEGV, SIGABRT
# are the solver's own crash (OpenFOAM's sigFpe, a FatalError abort): a numerical failure, not a kill
_EXTERNAL = (signal.SIGKILL, signal.SIGTERM, signal.SIGINT, signal.SIGHUP, signal.SIGQUIT, signal.SIGPIPE)


def _killed_by(run_dir: Path, last_log: Path) -> int | None:
    """The signal that killed the solver from outside, from Allrun's exit-status line (sh: 128 + signal)
    or mpirun's report in the solver's log; None if it was not killed (a crash of its own included)."""
    texts = []
    for f in (run_dir / "log.Allrun", last_log):
        try:
            texts.append(f.read_text(errors="replace")[-20000:])
        except OSError:
            pass
    for t in texts:
        m = re.search(r"failed \(exit status (\d+)\)", t)
        if m and int(m.group(1)) - 128 in _EXTERNAL:
            return int(m.group(1)) - 128
        m = re.search(r"exited on signal (\d+)", t) or re.search(r"killed by signal (\d+)", t)
        if m and int(m.group(1)) in _EXTERNAL:
            return int(m.group(1))
    return None


def _time_mean(t: np.ndarray, y: np.ndarray, t0: float, t1: float) -> float | None:
    sel = (t >= t0) & (t <= t1)
    if sel.sum() < 2:
        return None
    ts, ys = t[sel], y[sel]
    return float(np.trapezoid(ys, ts) / (ts[-1] - ts[0]))


def _cells(run_dir: Path) -> int | None:
    log = Path(run_dir) / "log.checkMesh"
    if log.exists():
        m = re.search(r"^\s*cells:\s+(\d+)", log.read_text(), re.M)
        if m:
            return int(m.group(1))
    return None


def _solver_cpu(run_dir: Path, nprocs: int) -> float | None:
    """CPU seconds of interFoam: the last ExecutionTime (the master rank's CPU time) of its log and of each
    earlier log of a resumed run (log.interFoam.N: each segment counts from 0 again), times the ranks; None
    without a log."""
    run_dir = Path(run_dir)
    logs = [run_dir / "log.interFoam"] + [f for f in run_dir.glob("log.interFoam.*") if f.suffix[1:].isdigit()]
    total, found = 0.0, False
    for log in logs:
        _, cpu, _ = foam_log_steps(log)
        if cpu:
            total, found = total + cpu[-1], True
    return total * nprocs if found else None


def summarize(run_dir: Path, p: Parameters, case: str, wall_time_s: float, status: str,
              signal_name: str | None = None, killed: int | None = None,
              source: tuple[str | None, bool | None] | None = None) -> dict:
    """Write RUN/head.csv and RUN/summary.json (atomically) and return the summary. ``signal_name``: the
    signal that interrupted the driver; ``killed``: the signal that killed the solver's shell; ``source``:
    git_source() when the run started (default: now)."""
    run_dir = Path(run_dir)
    t, h = read_head(run_dir)
    write_atomic(run_dir / "head.csv", "t,head\n" + "".join(f"{a:.6g},{b:.6f}\n" for a, b in zip(t, h)))
    st = settle(t, h, **SETTLE)
    fx = read_fluxes(run_dir)
    hl = read_health(run_dir)
    violation = _violation(hl, p.alphaTol)
    if violation is not None and status == "ok":  # interFoam ends normally when runTimeControl stops it
        status = "failed"
    mass = {"inflow": None, "outflow": None, "storage_rate": None, "error": None, "error_with_storage": None}
    if st.settled and fx["t"].size:
        t0, t1 = st.window
        qi = _time_mean(fx["t"], fx["inflow"], t0, t1)
        qo = _time_mean(fx["t"], fx["outflow"], t0, t1)
        sel = (fx["t"] >= t0) & (fx["t"] <= t1)
        if qi and qo is not None and sel.sum() >= 2:
            tv, vv = fx["t"][sel], fx["volume"][sel]
            dvdt = float((vv[-1] - vv[0]) / (tv[-1] - tv[0]))
            mass = {"inflow": qi, "outflow": qo, "storage_rate": dvdt, "error": (qi - qo) / qi,
                    "error_with_storage": (qi - qo - dvdt) / qi}
    summary = {
        "solver": "openfoam",
        "solver_version": "interFoam, OpenFOAM v1912",
        "case": case,
        "Q": p.Q,
        "q": p.Q / p.width,
        "z": p.z,
        "cell": p.lc,
        "cells": _cells(run_dir),
        "np": p.nProcs,
        "t_end": float(t[-1]) if t.size else None,
        "t_end_requested": p.endTime,
        "wall_time_s": wall_time_s,
        "cpu_time_s": _solver_cpu(run_dir, p.nProcs),
        "steady": st.as_dict(),
        "settle_rule": dict(SETTLE),
        "head": st.mean,
        "head_measured": measured_head(p.Q),
        "head_rehbock": rehbock_head(p.Q, p.P, p.width),
        "mass_balance": mass,
        "health": _health_summary(hl),
        "parameters": p.as_dict(),
        "status": status,
    }
    summary["git_commit"], dirty = source if source is not None else git_source()
    if dirty is not None:
        summary["git_dirty"] = dirty
    if signal_name:
        summary["signal"] = signal_name
    if status == "failed":
        summary["failure"] = _failure(run_dir, hl, violation, p.alphaTol, killed)
    write_atomic(run_dir / "summary.json", json.dumps(summary, indent=2) + "\n")
    return summary


def git_source() -> tuple[str | None, bool | None]:
    """(the repository's commit, whether its tracked files differ from it); None for what git cannot tell.
    Read when a run starts: a summary names the source that ran, not the one checked out when it ended."""
    def git(*args: str) -> subprocess.CompletedProcess | None:
        try:
            return subprocess.run(["git", "-C", str(REPO), *args], capture_output=True, text=True, timeout=10)
        except (OSError, subprocess.SubprocessError):
            return None
    head = git("rev-parse", "HEAD")
    if head is None or head.returncode != 0 or not head.stdout.strip():
        return None, None
    commit = head.stdout.strip()
    st = git("status", "--porcelain", "--untracked-files=no")
    return commit, (st.stdout.strip() != "" if st is not None and st.returncode == 0 else None)
