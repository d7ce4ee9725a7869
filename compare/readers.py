"""Reading run directories of both solvers.

SPH (sph/SCENE.md): `summary.json`, `scene.json`, `series.pvd` -> `snapshots/*.vtp`, `probes.csv` (column `head`).
OpenFOAM (foam_cases): `summary.json` (solver "openfoam"), `case.foam` (pyvista's OpenFOAMReader), time
directories with alpha.water / p_rgh / U, `head.csv` (t,head).
Which solver wrote a run: `summary.json` "solver" if present, else the files.
"""
from __future__ import annotations

import json
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np
import pyvista as pv

from weirlab.readers import parse_pvd
from weirlab.reference import FLUME_WIDTH
from weirlab.settle import Steady

Solver = Literal["sph", "openfoam"]


class RunError(Exception):
    """A run directory that is missing, incomplete or malformed; the message names the file."""


@dataclass
class Run:
    """One run directory, read. Times in s, lengths in m, discharge in m^3/s."""

    path: Path
    solver: Solver
    name: str  # the run directory's name
    summary: dict
    Q: float | None  # discharge over the flume [m^3/s] (a 2D run carries q = Q / FLUME_WIDTH)
    resolution: float  # SPH particle spacing dx or OpenFOAM base cell size [m]
    h_over_dx: float | None  # SPH smoothing length / dx [-]; None for OpenFOAM
    probe_t: np.ndarray  # [s] head-gauge sample times
    probe_head: np.ndarray  # [m] free-surface elevation at the gauge (head above the crest)
    steady: Steady  # as the run reported it in summary.json
    frame_times: np.ndarray  # [s] times of the snapshots (SPH) or written time directories (OpenFOAM)
    frame_files: list[Path] = field(default_factory=list)  # SPH: one .vtp per frame time
    P: float | None = None  # weir height of the model [m] (a trimmed domain may be shallower than 2.8 m)
    warnings: list[str] = field(default_factory=list)  # what is wrong with the run's record (cut, unfinished)
    _reader: pv.OpenFOAMReader | None = field(default=None, repr=False, compare=False)

    @property
    def label(self) -> str:
        """Short label: solver, name and resolution."""
        return f"{'SPH' if self.solver == 'sph' else 'VOF'} {self.name} ({self.resolution_label})"

    @property
    def resolution_label(self) -> str:
        return f"dx={self.resolution:g} m" if self.solver == "sph" else f"cell={self.resolution:g} m"

    def window(self, override: tuple[float, float] | None = None) -> tuple[tuple[float, float], str]:
        """The averaging window [s] and where it came from: --window, else summary.json steady.window,
        else (run not settled) the second half of the gauge record."""
        if override is not None:
            t0, t1 = float(override[0]), float(override[1])
            if not t1 > t0:
                raise RunError(f"--window: T1 must be > T0 (got {t0} {t1})")
            return (t0, t1), "--window"
        if self.steady.settled and self.steady.window:
            t0, t1 = float(self.steady.window[0]), float(self.steady.window[1])
            # the window runs to the end of the run: a frame written at the very end, after the last
            # gauge sample, belongs to it
            if self.probe_t.size and t1 >= self.probe_t[-1] - 1e-9 and self.frame_times.size:
                t1 = max(t1, float(self.frame_times[-1]))
            return (t0, t1), "summary.json steady.window"
        t = self.probe_t if self.probe_t.size else self.frame_times
        if t.size == 0:
            raise RunError(f"{self.path}: no gauge samples and no frames: no window to average over")
        t0, t1 = float(t[0]), float(t[-1])
        return (0.5 * (t0 + t1), t1), "NOT SETTLED: second half of the run"

    def frames_in(self, window: tuple[float, float]) -> np.ndarray:
        """Indices of the frames with window[0] <= t <= window[1] (1e-9 s slack)."""
        t0, t1 = window
        return np.flatnonzero((self.frame_times >= t0 - 1e-9) & (self.frame_times <= t1 + 1e-9))

    def sph_particles(self, i: int) -> pv.PolyData:
        """SPH frame i: the particles (points, point data velocity/pressure/density/kind; with particle refinement
        also h [m] and mass [kg/m] per particle)."""
        if self.solver != "sph":
            raise TypeError("sph_particles: not an SPH run")
        path = self.frame_files[i]
        try:
            mesh = pv.read(path)
        except Exception as exc:  # a truncated or foreign file
            raise RunError(f"{path}: cannot read ({exc})") from exc
        for key in ("kind",):
            if key not in mesh.point_data:
                raise RunError(f"{path}: no point data '{key}'")
        return mesh

    def foam_mesh(self, i: int) -> pv.UnstructuredGrid:
        """OpenFOAM frame i: the internal mesh with cell and point data (alpha.water, p_rgh, U, ...)."""
        if self.solver != "openfoam":
            raise TypeError("foam_mesh: not an OpenFOAM run")
        if self._reader is None:
            self._reader = _foam_reader(self.path)
            try:  # the internal mesh only: no boundary patches
                self._reader.disable_all_patch_arrays()
                self._reader.enable_patch_array("internalMesh")
            except (KeyError, ValueError, AttributeError):
                pass
        reader = self._reader
        reader.set_active_time_value(float(self.frame_times[i]))
        data = reader.read()
        mesh = data["internalMesh"]
        if "alpha.water" not in mesh.cell_data:
            raise RunError(f"{self.path}: time {self.frame_times[i]:g} has no alpha.water")
        return mesh


def _need(path: Path) -> Path:
    if not path.is_file():
        raise RunError(f"{path}: missing (incomplete run?)")
    return path


def _text(path: Path) -> str:
    try:
        return _need(path).read_text()
    except UnicodeDecodeError as exc:
        raise RunError(f"{path}: not UTF-8 text ({exc.reason} at byte {exc.start})") from exc
    except OSError as exc:
        raise RunError(f"{path}: cannot read ({exc.strerror or exc})") from exc


def _json(path: Path) -> dict:
    try:
        data = json.loads(_text(path))
    except json.JSONDecodeError as exc:
        raise RunError(f"{path}: not valid JSON ({exc})") from exc
    except RecursionError as exc:
        raise RunError(f"{path}: not valid JSON (nested too deeply)") from exc
    if not isinstance(data, dict):
        raise RunError(f"{path}: expected a JSON object")
    return data


def _number(v, where: str, positive: bool = False, none_ok: bool = False) -> float | None:
    """v as a finite float (> 0 with positive), else RunError naming `where` (None passes with none_ok)."""
    if v is None and none_ok:
        return None
    try:
        f = float(v) if not isinstance(v, bool) else math.nan
    except (TypeError, ValueError, OverflowError):
        f = math.nan
    if not math.isfinite(f) or (positive and not f > 0):
        raise RunError(f"{where}: expected a finite number{' > 0' if positive else ''} (got {v!r:.80})")
    return f


def _csv(path: Path, column: str, warnings: list[str] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Columns t and `column` of a CSV file with a header row. A last row cut by a writer that stopped is
    left out and said in `warnings`; a resumed run's rows (a repeated header, times that go back to the
    checkpoint) replace the rows they overlap, so the record reads as one run."""
    text = _text(path)
    lines = text.splitlines()
    if not lines:
        raise RunError(f"{path}: empty")
    header = [h.strip() for h in lines[0].split(",")]
    for key in ("t", column):
        if key not in header:
            raise RunError(f"{path}: no column '{key}' (header: {','.join(header)})")
    it, ic = header.index("t"), header.index(column)
    cut = not text.endswith("\n")
    t, y = [], []
    for n, line in enumerate(lines[1:], start=2):
        if not line.strip() or [c.strip() for c in line.split(",")] == header:
            continue
        cells = line.split(",")
        last = n == len(lines)
        if len(cells) != len(header) or (last and cut):
            if last:  # a row cut short by a writer that stopped (or is still writing)
                if warnings is not None:
                    warnings.append(f"{path.name}: the last row (line {n}) is cut: left out")
                continue
            raise RunError(f"{path}: line {n}: {len(cells)} columns, header has {len(header)}")
        try:
            tv, yv = float(cells[it]), float(cells[ic])
        except ValueError as exc:
            raise RunError(f"{path}: line {n}: {exc}") from exc
        while t and tv <= t[-1]:  # resumed from an earlier time: the new rows replace the old ones
            t.pop()
            y.pop()
        t.append(tv)
        y.append(yv)
    return np.array(t), np.array(y)


def _steady(summary: dict, path: Path) -> Steady:
    s = summary.get("steady")
    if not isinstance(s, dict):
        return Steady(False, None, None, None, None)
    win = s.get("window")
    if win is not None and (not isinstance(win, (list, tuple)) or len(win) != 2):
        raise RunError(f"{path}: steady.window: expected [t0, t1] (got {win!r:.80})")
    w = (_number(win[0], f"{path}: steady.window[0]"), _number(win[1], f"{path}: steady.window[1]")) if win else None
    return Steady(bool(s.get("settled", False)), _number(s.get("t_settled"), f"{path}: steady.t_settled", none_ok=True),
                  w, _number(s.get("mean"), f"{path}: steady.mean", none_ok=True),
                  _number(s.get("std"), f"{path}: steady.std", none_ok=True))


def _pvd(path: Path) -> tuple[np.ndarray, list[Path]]:
    try:
        items = parse_pvd(_text(path), path)
    except ValueError as exc:
        raise RunError(str(exc)) from exc
    for _, f in items:
        _need(f)
    return np.array([t for t, _ in items]), [f for _, f in items]


def _foam_reader(path: Path) -> pv.OpenFOAMReader:
    foam = path / "case.foam"
    if not foam.is_file():
        raise RunError(f"{foam}: missing (incomplete run?)")
    reader = pv.OpenFOAMReader(str(foam))
    reader.cell_to_point_creation = True
    reader.skip_zero_time = True
    if not any(p.is_dir() and _is_number(p.name) and float(p.name) > 0 for p in path.iterdir()) and \
            (path / "processor0").is_dir():
        reader.case_type = "decomposed"
    return reader


def _is_number(s: str) -> bool:
    try:
        return math.isfinite(float(s))
    except ValueError:
        return False


def detect_solver(path: Path) -> Solver:
    """The solver that wrote the run directory `path`."""
    path = Path(path)
    if not path.is_dir():
        raise RunError(f"{path}: no such run directory")
    summary = path / "summary.json"
    if summary.is_file():
        data = _json(summary)
        solver = data.get("solver")
        if solver is None and str(data.get("format", "")).startswith("weirlab-sph"):
            solver = "sph"  # the SPH core's summary: "format": "weirlab-sph-summary/1"
        if solver in ("sph", "openfoam"):
            return solver
        if solver is not None:
            raise RunError(f"{summary}: solver: expected 'sph' or 'openfoam' (got {solver!r})")
    if (path / "series.pvd").is_file() or (path / "scene.json").is_file():
        return "sph"
    if (path / "case.foam").is_file() or (path / "system" / "controlDict").is_file():
        return "openfoam"
    raise RunError(f"{path}: neither an SPH run (series.pvd, scene.json) nor an OpenFOAM run (case.foam)")


def read_run(path: str | Path) -> Run:
    """Read a run directory of either solver (frames are loaded later, one at a time)."""
    path = Path(path)
    solver = detect_solver(path)
    return _read_sph(path) if solver == "sph" else _read_foam(path)


def _table(d: dict, key: str, where: Path) -> dict:
    v = d.get(key, {})
    if not isinstance(v, dict):
        raise RunError(f"{where}: {key}: expected an object (got {v!r:.80})")
    return v


def _tables(d: dict, key: str, where: Path) -> list[dict]:
    v = d.get(key, [])
    if not isinstance(v, list) or not all(isinstance(e, dict) for e in v):
        raise RunError(f"{where}: {key}: expected a list of objects (got {v!r:.80})")
    return v


def _cut_warning(warnings: list[str], summary: dict, t: np.ndarray, what: str, t_key: str) -> None:
    """Say it when the gauge record ends well before the time the run's summary (or its last snapshot)
    says it reached."""
    try:
        t_run = float(summary.get(t_key if t_key in summary else "t"))
    except (TypeError, ValueError):
        return
    dt = float(np.median(np.diff(t))) if t.size > 2 else 0.0
    t_last = float(t[-1]) if t.size else 0.0
    if math.isfinite(t_run) and t_run - t_last > max(3 * dt, 1e-6 * max(t_run, 1.0)):
        src = f"summary.json {t_key}" if t_key in summary else t_key
        warnings.append(f"{what} ends at t = {t_last:.4g} s but the run reached t = {t_run:.4g} s "
                        f"({src}): the record is cut, scored as far as it goes")


def _check_summary(summary: dict, where: Path) -> dict:
    """The tables of a summary.json that the report reads are tables (else RunError naming the key)."""
    for key in ("health", "particles", "failure", "mass_balance", "steady", "parameters", "interrupted"):
        if summary.get(key) is not None and not isinstance(summary[key], dict):
            raise RunError(f"{where}: {key}: expected an object (got {summary[key]!r:.80})")
    h = summary.get("health") or {}
    if h.get("warnings") is not None and not isinstance(h["warnings"], list):
        raise RunError(f"{where}: health.warnings: expected a list (got {h['warnings']!r:.80})")
    return summary


def _read_sph(path: Path) -> Run:
    warnings: list[str] = []
    if (path / "summary.json").is_file():
        summary = _check_summary(_json(path / "summary.json"), path / "summary.json")
    else:
        summary = {}
        warnings.append("no summary.json: the run did not finish (killed?); read as far as it got, not settled")
    scene = _json(path / "scene.json")
    num = _table(scene, "numerics", path / "scene.json")
    if "dx" not in num:
        raise RunError(f"{path / 'scene.json'}: numerics.dx: missing or not a number")
    dx = _number(num["dx"], f"{path / 'scene.json'}: numerics.dx", positive=True)
    h_over_dx = _number(num.get("h_over_dx", 1.3), f"{path / 'scene.json'}: numerics.h_over_dx", positive=True)
    Q = _number(summary.get("Q"), f"{path / 'summary.json'}: Q", none_ok=True)
    inlets = _tables(scene, "inlets", path / "scene.json")
    if Q is None:
        qs = [_number(i.get("q", 0.0), f"{path / 'scene.json'}: inlets[{k}].q") for k, i in enumerate(inlets)]
        Q = sum(qs) * FLUME_WIDTH if qs else None  # q per unit width [m^2/s] -> Q over the flume [m^3/s]
    probe = _table(_table(scene, "run", path / "scene.json"), "steady", path / "scene.json").get("probe", "head")
    t, y = _csv(path / "probes.csv", str(probe), warnings)
    times, files = _pvd(path / "series.pvd")
    _cut_warning(warnings, summary if "t" in summary else {"t": float(times[-1]) if times.size else None}, t,
                 "probes.csv", "t" if "t" in summary else "the last snapshot's time")
    # weir height: the crest (y = 0) above the lowest wall point (the reservoir floor)
    ys = []
    for k, w in enumerate(_tables(scene, "walls", path / "scene.json")):
        line = w.get("polyline", [])
        where = f"{path / 'scene.json'}: walls[{k}].polyline"
        if not isinstance(line, list) or not all(isinstance(pt, list) and len(pt) == 2 for pt in line):
            raise RunError(f"{where}: expected [[x, y], ...] (got {line!r:.80})")
        ys += [_number(pt[1], where) for pt in line]
    P = -min(ys) if ys and min(ys) < 0 and inlets else None
    steady = _steady(summary, path / "summary.json")
    for w in warnings:
        print(f"compare: warning: {path}: {w}", file=sys.stderr)
    return Run(path, "sph", path.resolve().name, summary, Q, dx,
               h_over_dx, t, y, steady, times, files, P=P, warnings=warnings)


def _read_foam(path: Path) -> Run:
    summary = _check_summary(_json(path / "summary.json"), path / "summary.json")
    warnings: list[str] = []
    t, y = _csv(path / "head.csv", "head", warnings)
    _cut_warning(warnings, summary, t, "head.csv", "t_end")
    for w in warnings:
        print(f"compare: warning: {path}: {w}", file=sys.stderr)
    reader = _foam_reader(path)
    times = np.array(sorted(float(v) for v in reader.time_values))
    if times.size == 0:
        raise RunError(f"{path}: no written time directories (besides 0)")
    cell = summary.get("cell")
    if cell is None:
        raise RunError(f"{path / 'summary.json'}: cell: missing")
    cell = _number(cell, f"{path / 'summary.json'}: cell", positive=True)
    Q = _number(summary.get("Q"), f"{path / 'summary.json'}: Q", none_ok=True)
    P = summary.get("parameters", {}).get("P") if isinstance(summary.get("parameters"), dict) else None
    P = _number(P, f"{path / 'summary.json'}: parameters.P", none_ok=True)
    return Run(path, "openfoam", path.resolve().name, summary, Q, cell, None, t, y,
               _steady(summary, path / "summary.json"), times, P=P, warnings=warnings)
