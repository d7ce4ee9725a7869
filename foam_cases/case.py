"""The interFoam weir case: parameters, run directory, post-processing.

The template `foam_cases/weir/` is an ordinary OpenFOAM case (0.orig, constant, system, Allrun, Allclean)
whose every value comes from ONE dictionary, `system/parameters`, `#include`d where needed. This module
writes that dictionary from typed `Parameters`, copies the template into a run directory, runs `Allrun`
(gmsh + gmshToFoam + changeDictionary + setFields + interFoam, or decomposePar + mpirun + reconstructPar),
watches the head at the gauge while it runs (optionally stopping once it has settled, by the rule of
`compare.settle`), and writes `head.csv` and `summary.json`.
"""
from __future__ import annotations

import ctypes
import dataclasses
import json
import math
import os
import re
import resource
import shutil
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from compare.settle import settle

__all__ = [
    "CASES", "MEASURED_HEAD", "SETTLE", "Parameters", "ParameterError", "rehbock_head", "rehbock_start",
    "parameters_text", "prepare", "run", "read_head", "read_fluxes", "summarize",
]

TEMPLATE = Path(__file__).resolve().parent / "weir"
REPO = Path(__file__).resolve().parent.parent
GEOMETRY = REPO / "meshes" / "weir.geo"
FOAM_DIR = "/usr/share/openfoam"  # WM_PROJECT_DIR of Debian's openfoam (v1912)

# Table 1 of Lodomez et al. (2014): discharge Q [m^3/s] over the 0.2 m flume, initial depth z [m]
CASES: dict[str, tuple[float, float]] = {
    "A1": (0.156, 3.3),
    "A2": (0.156, 3.0),
    "A3": (0.156, 2.8),
    "B1": (0.089, 2.8),
    "B2": (0.111, 3.0),
}
# measured heads 1.5 m upstream [m] by discharge [m^3/s] (the paper, section 4 and Table 2)
MEASURED_HEAD: dict[float, float] = {0.156: 0.565, 0.111: 0.474, 0.089: 0.406}
# the steady rule (compare.settle) as applied to the head series: window W [s], tol [m], t_min [s].
# W = 2 s spans about one seiche period of the reservoir (2 L / sqrt(g (P + h)) = 1.7 s). tol = 0.5 mm:
# the head approaches its limit exponentially with the reservoir time constant A h / (1.5 Q) ~ 2.4 s
# (A = L_res width), so a rise below tol per window leaves about tol/W * 2.4 s ~ 0.6 mm to go; 1 mm left
# runs ~1 mm short. t_min = 2 s skips the start.
SETTLE: dict[str, float] = {"window": 2.0, "tol": 5e-4, "t_min": 2.0}


class ParameterError(ValueError):
    """A bad run parameter; the message names the key and the value."""


class RunDirError(ParameterError):
    """A run directory that may not be used (it exists and is not a foam_cases run, or --resume has none)."""


MAX_END_TIME = 1e4  # [s] simulated time (the weir settles in 15-20 s)
MAX_TIME_DIRS = 10_000  # endTime / writeInterval: written time directories
MAX_NPROCS = 1024
BYTES_PER_CELL = 4096  # interFoam's fields, matrices and mesh per cell (two phases, PIMPLE), with room


def rehbock_head(Q: float, P: float = 2.8, width: float = 0.2, g: float = 9.81) -> float:
    """Head h [m] of Rehbock (1929): Q = Cd (2/3) sqrt(2 g) b h^1.5, Cd = 0.611 + 0.08 h / P."""
    h = (Q / (0.611 * 2.0 / 3.0 * math.sqrt(2.0 * g) * width)) ** (2.0 / 3.0)
    for _ in range(100):  # fixed point, contracts fast (h/P small)
        h = (Q / ((0.611 + 0.08 * h / P) * 2.0 / 3.0 * math.sqrt(2.0 * g) * width)) ** (2.0 / 3.0)
    return h


# (key, unit, comment) in the order written; values come from Parameters
_SPEC: list[tuple[str, str, str, str]] = [
    ("Flow", "Q", "m^3/s", "discharge over the flume (the slab is `width` thick: the inlet flow rate)"),
    ("", "z", "m", "initial water depth above the reservoir floor (Table 1)"),
    ("", "U0", "m/s", "initial x-velocity of the reservoir water (0: still water)"),
    ("Geometry (the names and meanings of meshes/weir.geo)", "P", "m", "weir height above the reservoir floor"),
    ("", "L_res", "m", "reservoir length upstream of the plate"),
    ("", "t_plate", "m", "plate thickness at the crest"),
    ("", "x_down", "m", "downstream extent of the domain from the crest"),
    ("", "y_down", "m", "level of the open downstream bottom (outlet)"),
    ("", "y_top", "m", "top of the domain above the crest"),
    ("", "x_gauge", "m", "head-gauge station"),
    ("", "width", "m", "flume width = slab thickness"),
    ("", "y_vent_top", "m", "top of the vent (the experiment's air pipe) on the plate's downstream face"),
    ("", "y_vent_bottom", "m", "bottom of the vent (= y_vent_top: no vent)"),
    ("Mesh (meshes/weir.geo, dim3 = 1)", "lc", "m", "cell size in the band above the crest (free surface, nappe)"),
    ("", "lc_far", "m", "largest cell, far from the surface and the jet"),
    ("", "lc_plate", "m", "width of the cells beside the plate"),
    ("", "grow", "-", "size ratio of neighbouring cells in the graded blocks"),
    ("Fluids (water and air at 20 C)", "rho_water", "kg/m^3", "water density"),
    ("", "nu_water", "m^2/s", "water kinematic viscosity"),
    ("", "rho_air", "kg/m^3", "air density"),
    ("", "nu_air", "m^2/s", "air kinematic viscosity"),
    ("", "sigma", "N/m", "surface tension"),
    ("", "g", "m/s^2", "gravity"),
    ("Time", "endTime", "s", "simulated time (the driver may stop earlier, once the head has settled)"),
    ("", "writeInterval", "s", "field output interval"),
    ("", "probeInterval", "s", "head sampling interval"),
    ("", "maxCo", "-", "Courant number limit"),
    ("", "maxAlphaCo", "-", "interface Courant number limit"),
    ("", "maxDeltaT", "s", "largest time step"),
    ("", "nProcs", "-", "MPI ranks (decomposePar, method simple: slabs along x)"),
    ("Health", "alphaTol", "-", "interFoam stops (runTimeControl) once alpha.water leaves [-alphaTol, 1 + alphaTol]"),
]

_DERIVED = """\
// Derived (#eval: #calc compiles code, and OpenFOAM refuses that as root)
level       #eval{ $z - $P };          // initial free-surface elevation above the crest [m]
xIn         #eval{ -$L_res - 1 };      // a point upstream of the inlet [m]
yLow        #eval{ -$P - 1 };          // a point below the floor [m]
zMid        #eval{ 0.5*$width };       // mid-plane of the slab [m]
gaugeBottom #eval{ -0.5*$P };          // lower end of the gauge column, always under water [m]
gaugeTop    #eval{ $y_top - 1e-6 };    // upper end of the gauge column [m]
gNeg        #eval{ -$g };              // [m/s^2]
ventX0      #eval{ 0.5*$t_plate };     // a box around the plate's downstream face, x = t_plate [m]
ventX1      #eval{ 1.5*$t_plate };
alphaLow    #eval{ -$alphaTol };       // bounds of alpha.water for runTimeControl (controlDict) [-]
alphaHigh   #eval{ 1 + $alphaTol };
"""


@dataclass(frozen=True)
class Parameters:
    """Every value of `system/parameters` (SI units; see _SPEC for each one's meaning)."""

    Q: float = 0.156
    z: float = 3.0
    U0: float = 0.0
    P: float = 2.8
    L_res: float = 5.0
    t_plate: float = 0.002
    x_down: float = 1.6
    y_down: float = -2.8
    y_top: float = 0.9
    x_gauge: float = -1.5
    width: float = 0.2
    y_vent_top: float = -0.1
    y_vent_bottom: float = -0.5
    lc: float = 0.04
    lc_far: float = 0.16
    lc_plate: float = 0.02
    grow: float = 1.15
    rho_water: float = 1000.0
    nu_water: float = 1e-6
    rho_air: float = 1.2
    nu_air: float = 1.5e-5
    sigma: float = 0.07
    g: float = 9.81
    endTime: float = 30.0
    writeInterval: float = 0.5
    probeInterval: float = 0.05
    maxCo: float = 0.9
    maxAlphaCo: float = 0.9
    maxDeltaT: float = 0.01
    nProcs: int = 1
    alphaTol: float = 0.01

    @classmethod
    def for_cell(cls, lc: float, **kw) -> "Parameters":
        """Parameters whose mesh sizes follow the surface cell size lc: lc_far = max(4 lc, 0.12 m)
        (capped at 0.16 m), lc_plate = lc/2."""
        far = min(max(4.0 * lc, 0.12), 0.16) if lc > 0 else lc
        return cls(lc=lc, lc_far=max(far, lc), lc_plate=lc / 2.0, **kw)

    def validate(self, source: str = "parameters") -> None:
        """Raise ParameterError naming the key and the value of the first bad one."""
        def bad(key: str, what: str) -> None:
            v = getattr(self, key)
            got = f"an integer of {v.bit_length()} bits" if isinstance(v, int) and v.bit_length() > 1000 else repr(v)
            raise ParameterError(f"{source}: {key}: {what} (got {got if len(got) <= 80 else got[:77] + '...'})")
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if f.name == "nProcs":
                continue
            if not (isinstance(v, (int, float)) and not isinstance(v, bool) and abs(v) < 1e300
                    and math.isfinite(v)):
                bad(f.name, "must be a finite number")
        for key in ("Q", "z", "P", "L_res", "t_plate", "x_down", "y_top", "width", "lc", "lc_far",
                    "lc_plate", "rho_water", "nu_water", "rho_air", "nu_air", "g", "endTime",
                    "writeInterval", "probeInterval", "maxCo", "maxAlphaCo", "maxDeltaT", "alphaTol"):
            v = getattr(self, key)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                bad(key, "must be a finite number > 0")
        for key, hi in (("Q", 100.0), ("z", 1e3), ("P", 1e3), ("L_res", 1e3), ("t_plate", 1.0), ("x_down", 1e3),
                        ("y_top", 1e3), ("width", 1e3), ("lc", 10.0), ("lc_far", 100.0), ("lc_plate", 10.0),
                        ("grow", 10.0), ("rho_water", 1e5), ("rho_air", 1e5), ("nu_water", 10.0), ("nu_air", 10.0),
                        ("sigma", 1e3), ("g", 1e3), ("maxCo", 1e3), ("maxAlphaCo", 1e3), ("maxDeltaT", 10.0),
                        ("alphaTol", 1.0), ("endTime", MAX_END_TIME)):
            if getattr(self, key) > hi:
                bad(key, f"must be <= {hi:g}")
        if not (math.isfinite(self.U0) and abs(self.U0) < 5.0):
            bad("U0", "must be finite and |U0| < 5 m/s")
        if self.sigma < 0:
            bad("sigma", "must be >= 0")
        if self.endTime / self.writeInterval > MAX_TIME_DIRS:
            bad("writeInterval", f"endTime / writeInterval = {self.endTime / self.writeInterval:.3g} time "
                f"directories, more than {MAX_TIME_DIRS:,}")
        if not self.y_down < 0:
            bad("y_down", "must be below the crest (< 0)")
        if self.y_down < -self.P:
            bad("y_down", f"must not be below the reservoir floor (-P = {-self.P})")
        if not -self.L_res < self.x_gauge < 0:
            bad("x_gauge", f"must lie in the reservoir (-L_res = {-self.L_res} < x_gauge < 0)")
        if self.z > self.P + self.y_top:
            bad("z", f"initial depth above the top of the domain (P + y_top = {self.P + self.y_top})")
        if self.z <= self.P / 2:
            bad("z", f"must keep the gauge column bottom (-P/2) and the inlet wet (> P/2 = {self.P / 2})")
        if not self.y_down < self.y_vent_bottom <= self.y_vent_top < 0:
            bad("y_vent_bottom",
                f"need y_down < y_vent_bottom <= y_vent_top < 0 (y_vent_top = {self.y_vent_top})")
        if self.lc_far < self.lc:
            bad("lc_far", f"must be >= lc = {self.lc}")
        if self.lc > self.y_top / 4:
            bad("lc", f"must resolve the band above the crest (<= y_top/4 = {self.y_top / 4})")
        if not self.grow >= 1.0:
            bad("grow", "must be >= 1")
        if not (isinstance(self.nProcs, int) and not isinstance(self.nProcs, bool) and 1 <= self.nProcs <= MAX_NPROCS):
            bad("nProcs", f"must be an integer 1 to {MAX_NPROCS}")
        if self.probeInterval > self.endTime:
            bad("probeInterval", f"must not exceed endTime = {self.endTime}")
        n = self.cells_estimate()
        budget = memory_budget()
        if n * BYTES_PER_CELL > 0.8 * budget or n > 2**31 - 1:
            bad("lc", f"the mesh would have about {n:.3g} cells (~{n * BYTES_PER_CELL / 2**30:.3g} GiB for "
                f"interFoam), more than this machine allows ({0.8 * budget / 2**30:.3g} GiB, 80 % of the memory "
                "or address-space limit): a larger cell size")

    def cells_estimate(self) -> float:
        """Cells of the graded mesh (measured: 2,829 / 6,049 / 11,304 at lc = 4 / 2 / 1 cm for the paper's
        domain, about 113 / lc), scaled with the domain's extent and the finest of lc and 2 lc_plate."""
        ext = (self.L_res + self.x_down + self.P + self.y_top) / 10.3
        return 125.0 * ext / min(self.lc, 2.0 * self.lc_plate) + 1000.0

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)


def memory_budget() -> int:
    """Bytes a run may use: the smaller of the physical memory and the address-space limit."""
    try:
        phys = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError):  # pragma: no cover - not Linux
        phys = 2**40
    soft, _ = resource.getrlimit(resource.RLIMIT_AS)
    return min(phys, soft) if soft != resource.RLIM_INFINITY else phys


def rehbock_start(Q: float, P: float = 2.8, width: float = 0.2, g: float = 9.81) -> dict[str, float]:
    """Still water at the Rehbock head above the crest. Measured (A2, 4 cm): it excites a seiche of
    +-3 cm that is still +-0.3 cm after 14 s, so it settles no sooner than Table 1's filling start.
    (Adding the approach velocity Q / (width (P + h)) as U0 was worse: the surge on the plate.)"""
    h = rehbock_head(Q, P, width, g)
    return {"z": P + h, "U0": 0.0}


def _fmt(v: float | int) -> str:
    return str(v) if isinstance(v, int) else f"{v:.10g}"


def parameters_text(p: Parameters) -> str:
    """The text of `system/parameters` for p (the template's own file is parameters_text(Parameters()))."""
    lines = [
        "/*--------------------------------*- C++ -*----------------------------------*\\",
        "  weirlab: interFoam (OpenFOAM v1912) model of the sharp-crested weir of Lodomez et al. (2014)",
        "\\*---------------------------------------------------------------------------*/",
        "FoamFile", "{", "    version     2.0;", "    format      ascii;", "    class       dictionary;",
        '    location    "system";', "    object      parameters;", "}",
        "// * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * //", "",
        "// The one parameter dictionary of the case: every dictionary that needs a value #includes this file,",
        "// and Allrun hands the geometry and mesh values to gmsh (meshes/weir.geo) through foamDictionary.",
        "// python -m foam_cases writes it for each run (foam_cases/case.py); these defaults: A2, coarse mesh.",
    ]
    for section, key, unit, comment in _SPEC:
        if section:
            lines += ["", f"// {section}"]
        lines.append(f"{key:<13} {_fmt(getattr(p, key)) + ';':<12} // {comment} [{unit}]")
    lines += ["", _DERIVED.rstrip("\n"), "",
              "// ************************************************************************* //", ""]
    return "\n".join(lines)


def _env(cwd: Path | None = None) -> dict[str, str]:
    """Environment for OpenFOAM and gmsh, run in cwd (OpenFOAM warns when PWD is not the cwd)."""
    env = dict(os.environ)
    if cwd is not None:
        env["PWD"] = str(Path(cwd).resolve())
    env.setdefault("WM_PROJECT_DIR", FOAM_DIR)
    venv_bin = REPO / ".venv" / "bin"
    if (venv_bin / "gmsh").exists():  # gmsh 4.15 of the venv before Debian's 4.8
        env["PATH"] = f"{venv_bin}{os.pathsep}{env.get('PATH', '')}"
    return env


_TOP = re.compile(r"(0|0\.orig|constant|system|Allrun|Allclean|case\.foam|postProcessing|processor\d+|"
                  r"log\.[A-Za-z0-9_.]+|head\.csv(\.tmp)?|summary\.json(\.tmp)?|sweep_rung\.json(\.tmp)?|"
                  r"dynamicCode|[0-9][0-9.e+-]*)")
_CONSTANT = re.compile(r"(g|transportProperties|turbulenceProperties|weir\.geo|weir\.msh|polyMesh|"
                       r"cellToRegion|[A-Za-z]+Properties)")


def is_foam_run(run_dir: Path) -> bool:
    """True if run_dir is recognisably a foam_cases run: the driver's system/parameters, and nothing at its
    top level or in constant/ and system/ that a run does not write."""
    run_dir = Path(run_dir)
    try:
        if not run_dir.is_dir() or run_dir.is_symlink():
            return False
        head = (run_dir / "system" / "parameters").read_text(errors="replace")[:400]
        if "weirlab: interFoam" not in head:
            return False
        system = {f.name for f in (TEMPLATE / "system").iterdir()}
        for e in run_dir.iterdir():
            if e.is_symlink() or not _TOP.fullmatch(e.name):
                return False
        for e in (run_dir / "constant").iterdir():
            if e.is_symlink() or not _CONSTANT.fullmatch(e.name):
                return False
        for e in (run_dir / "system").iterdir():
            if e.is_symlink() or not (e.name in system or e.name.removesuffix(".tmp") in system):
                return False
    except OSError:
        return False
    return True


def prepare(run_dir: Path, p: Parameters, force: bool = False) -> Path:
    """Validate p, then copy the template into run_dir and write its parameter dictionary and geometry.
    run_dir must not exist (or be empty); ``force`` replaces an earlier foam_cases run there, and only
    that. Nothing is created when p is bad or run_dir may not be used."""
    p.validate()
    run_dir = Path(run_dir)
    check_run_dir(run_dir, force)
    if run_dir.exists():
        shutil.rmtree(run_dir)
    run_dir.parent.mkdir(parents=True, exist_ok=True)
    tmp = run_dir.with_name(f".{run_dir.name}.tmp-{os.getpid()}")
    try:
        shutil.copytree(TEMPLATE, tmp)
        shutil.copy2(GEOMETRY, tmp / "constant" / "weir.geo")
        (tmp / "system" / "parameters").write_text(parameters_text(p))
        (tmp / "case.foam").touch()
        os.rename(tmp, run_dir)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return run_dir


def check_run_dir(run_dir: Path, force: bool = False, resume: bool = False) -> str:
    """What the run would do with run_dir: 'create', 'replace' (force, an earlier foam_cases run) or
    'resume'; RunDirError when it may not be used."""
    run_dir = Path(run_dir)
    try:
        run_dir.resolve().relative_to(TEMPLATE)
    except ValueError:
        pass
    else:
        raise RunDirError(f"run directory {run_dir}: inside the template {TEMPLATE}")
    if resume:
        if not is_foam_run(run_dir) or not (run_dir / "constant" / "polyMesh").is_dir():
            raise RunDirError(f"run directory {run_dir}: --resume: not a meshed foam_cases run")
        return "resume"
    if not (run_dir.exists() or run_dir.is_symlink()):
        return "create"
    if run_dir.is_dir() and not run_dir.is_symlink() and not any(run_dir.iterdir()):
        return "create"
    if not force:
        raise RunDirError(f"run directory {run_dir}: exists; give another -o, remove it, or --force to replace "
                          "an earlier foam_cases run there")
    if not is_foam_run(run_dir):
        raise RunDirError(f"run directory {run_dir}: exists and is not a foam_cases run (it holds other files); "
                          "not replacing it")
    return "replace"


def prepare_resume(run_dir: Path, p: Parameters) -> Path:
    """Make run_dir continue from its latest written time (controlDict startFrom latestTime): the same
    parameters except endTime and writeInterval, stopAt endTime again, the solver's earlier logs kept
    under log.<app>.<n>, so Allrun runs it again."""
    p.validate()
    run_dir = Path(run_dir)
    check_run_dir(run_dir, resume=True)
    old = (run_dir / "system" / "parameters").read_text(errors="replace")
    skip = re.compile(r"^(endTime|writeInterval)\s")
    a = [ln for ln in old.splitlines() if not skip.match(ln)]
    b = [ln for ln in parameters_text(p).splitlines() if not skip.match(ln)]
    if a != b:
        diff = next((y for x, y in zip(a, b) if x != y), "?").split()[0]
        raise RunDirError(f"run directory {run_dir}: --resume: {diff} differs from the run's system/parameters; "
                          "a resumed run continues with its own parameters (only --t-end may change)")
    _write_atomic(run_dir / "system" / "parameters", parameters_text(p))
    cd = run_dir / "system" / "controlDict"
    _write_atomic(cd, re.sub(r"^stopAt\s+\w+;", "stopAt          endTime;", cd.read_text(), count=1, flags=re.M))
    for app in ("interFoam", "mpirun", "reconstructPar"):
        log = run_dir / f"log.{app}"
        if log.exists():
            k = 1
            while (run_dir / f"log.{app}.{k}").exists():
                k += 1
            os.rename(log, run_dir / f"log.{app}.{k}")
    if p.nProcs > 1:  # decomposePar again from the reconstructed latest time
        for d in run_dir.glob("processor[0-9]*"):
            shutil.rmtree(d)
        log = run_dir / "log.decomposePar"
        if log.exists():
            os.rename(log, run_dir / "log.decomposePar.1" if not (run_dir / "log.decomposePar.1").exists()
                      else run_dir / f"log.decomposePar.{time.time_ns()}")
    return run_dir


def _write_atomic(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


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


class _HeadReader:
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
    r = _HeadReader(run_dir)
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


def summarize(run_dir: Path, p: Parameters, case: str, wall_time_s: float, status: str,
              signal_name: str | None = None, killed: int | None = None) -> dict:
    """Write RUN/head.csv and RUN/summary.json (atomically) and return the summary. ``signal_name``: the
    signal that interrupted the driver; ``killed``: the signal that killed the solver's shell."""
    run_dir = Path(run_dir)
    t, h = read_head(run_dir)
    tmp = run_dir / "head.csv.tmp"
    with tmp.open("w") as f:
        f.write("t,head\n")
        for a, b in zip(t, h):
            f.write(f"{a:.6g},{b:.6f}\n")
    os.replace(tmp, run_dir / "head.csv")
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
    q_key = min(MEASURED_HEAD, key=lambda k: abs(k - p.Q))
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
        "steady": st.as_dict(),
        "settle_rule": dict(SETTLE),
        "head": st.mean,
        "head_measured": MEASURED_HEAD[q_key] if abs(q_key - p.Q) < 5e-4 else None,
        "head_rehbock": rehbock_head(p.Q, p.P, p.width, p.g),
        "mass_balance": mass,
        "health": _health_summary(hl),
        "parameters": p.as_dict(),
        "status": status,
        "git_commit": _git_commit(),
    }
    if signal_name:
        summary["signal"] = signal_name
    if status == "failed":
        summary["failure"] = _failure(run_dir, hl, violation, p.alphaTol, killed)
    tmp = run_dir / "summary.json.tmp"
    tmp.write_text(json.dumps(summary, indent=2) + "\n")
    os.replace(tmp, run_dir / "summary.json")
    return summary


def _git_commit() -> str | None:
    try:
        return subprocess.run(["git", "-C", str(REPO), "rev-parse", "HEAD"], capture_output=True, text=True,
                              timeout=10).stdout.strip() or None
    except (OSError, subprocess.SubprocessError):
        return None


# -------------------------------------------------------------------------------------------------- run

@dataclass
class _Progress:
    enabled: bool
    t_end: float
    start: float = field(default_factory=time.monotonic)

    def show(self, t_sim: float | None, head: float | None, note: str = "") -> None:
        if not self.enabled:
            return
        el = time.monotonic() - self.start
        msg = f"  {note:<10}"
        if t_sim:
            eta = el / t_sim * max(self.t_end - t_sim, 0.0)
            msg += f" t = {t_sim:6.2f} / {self.t_end:g} s  wall {el:6.0f} s  ETA {eta:6.0f} s"
        else:
            msg += f" wall {el:6.0f} s"
        if head is not None:
            msg += f"  head {head:.4f} m"
        sys.stderr.write("\r" + msg + " " * 4)
        sys.stderr.flush()

    def done(self) -> None:
        if self.enabled:
            sys.stderr.write("\n")


def _stop_now(run_dir: Path) -> None:
    """Ask the running solver to write and stop (controlDict is re-read: runTimeModifiable)."""
    cd = run_dir / "system" / "controlDict"
    text = re.sub(r"^stopAt\s+\w+;", "stopAt          writeNow;", cd.read_text(), count=1, flags=re.M)
    tmp = cd.with_suffix(".tmp")
    tmp.write_text(text)
    os.replace(tmp, cd)


def _child_setup() -> None:  # pragma: no cover - runs in the child between fork and exec
    """Allrun's shell: default signal handling, and SIGTERM when the driver dies (PR_SET_PDEATHSIG)."""
    for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        signal.signal(sig, signal.SIG_DFL)
    try:
        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGTERM, 0, 0, 0)
    except (OSError, AttributeError):
        pass
    if os.getppid() == 1:
        os._exit(1)


# Allrun under a shell that stops its whole process group (Allrun, gmsh, interFoam, mpirun and its ranks)
# when it gets SIGTERM, SIGINT or SIGHUP: from the driver, or from the kernel when the driver dies
_ALLRUN = 'trap "trap - TERM; kill -TERM 0" TERM INT HUP; ./Allrun & wait $!; exit $?'


def run(run_dir: Path, p: Parameters, case: str = "custom", stop_at_steady: bool = True,
        progress: bool | None = None, force: bool = False, resume: bool = False) -> dict:
    """Prepare run_dir (fresh; ``force``: replacing an earlier foam_cases run; ``resume``: continuing it from
    its latest written time), mesh and run it (Allrun), stop once settled (if asked), summarize. Returns the
    summary; status is 'ok', 'failed' or 'interrupted' (then 'signal' names what stopped it). SIGINT,
    SIGTERM and SIGHUP stop the solver's process group; the run directory is kept."""
    run_dir = prepare_resume(run_dir, p) if resume else prepare(run_dir, p, force)
    if progress is None:
        progress = sys.stderr.isatty()
    prog = _Progress(progress, p.endTime)
    heads = _HeadReader(run_dir)
    t0 = time.monotonic()
    status = "failed"
    stop_requested = False
    got: list[int] = []
    with (run_dir / "log.Allrun").open("a" if resume else "w") as log:
        proc = subprocess.Popen(["sh", "-c", _ALLRUN], cwd=run_dir, env=_env(run_dir), stdout=log,
                                stderr=subprocess.STDOUT, start_new_session=True, preexec_fn=_child_setup)

        def forward(signum, _frame):
            got.append(signum)
            try:
                os.killpg(proc.pid, signal.SIGTERM if len(got) == 1 else signal.SIGKILL)
            except ProcessLookupError:
                pass

        old = {sig: signal.signal(sig, forward) for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)}
        t_sig = None
        try:
            while proc.poll() is None:
                time.sleep(0.5 if got else 1.0)
                if got:
                    t_sig = t_sig or time.monotonic()
                    if time.monotonic() - t_sig > 30:
                        os.killpg(proc.pid, signal.SIGKILL)
                    continue
                heads.update()
                if heads.t:
                    prog.show(heads.t[-1], heads.h[-1], "interFoam")
                else:
                    prog.show(None, None, "meshing")
                if stop_at_steady and not stop_requested and heads.t:
                    st = settle(np.asarray(heads.t), np.asarray(heads.h), **SETTLE)
                    # one more window after the rule holds, for the means of head and fluxes
                    if st.settled and heads.t[-1] >= st.t_settled + SETTLE["window"]:
                        _stop_now(run_dir)
                        stop_requested = True
            status = "interrupted" if got else ("ok" if proc.returncode == 0 else "failed")
        finally:
            for sig, h in old.items():
                signal.signal(sig, h)
            try:
                os.killpg(proc.pid, signal.SIGKILL)  # whatever is left of the group
            except (ProcessLookupError, PermissionError):
                pass
            if proc.returncode is None:
                proc.wait()
    prog.done()
    killed = -proc.returncode if proc.returncode is not None and proc.returncode < 0 and not got else None
    return summarize(run_dir, p, case, time.monotonic() - t0, status, _signame(got[0]) if got else None, killed)
