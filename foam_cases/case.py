"""The interFoam weir case's driver: run directory, Allrun, watching the head, stopping once settled.

The template `foam_cases/weir/` is an ordinary OpenFOAM case (0.orig, constant, system, Allrun, Allclean)
whose every value comes from ONE dictionary, `system/parameters` (foam_cases.parameters). This module copies
the template into a run directory (foamlib's FoamCase.copy), runs `Allrun` (gmsh + gmshToFoam +
changeDictionary + setFields + interFoam, or decomposePar + mpirun + reconstructPar), watches the head at
the gauge while it runs, stops it once the head has settled by the rule of `weirlab.settle` (controlDict's
stopAt, edited with foamlib's FoamFile), and writes `head.csv` and `summary.json` (foam_cases.post).
The run-directory rule is weirlab.rundir's.
"""
from __future__ import annotations

import ctypes
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from foamlib import FoamCase, FoamFile

from weirlab import rundir
from weirlab.settle import settle

from .parameters import (CASES, SETTLE, ParameterError, Parameters, parameters_text, rehbock_head,  # noqa: F401
                         rehbock_start)
from .post import HeadReader, _signame, git_source, read_fluxes, read_head, read_health, summarize  # noqa: F401

__all__ = [
    "CASES", "SETTLE", "Parameters", "ParameterError", "RunDirError", "rehbock_head", "rehbock_start",
    "parameters_text", "prepare", "run", "read_head", "read_fluxes", "read_health", "summarize", "is_foam_run",
    "check_run_dir",
]

TEMPLATE = Path(__file__).resolve().parent / "weir"
REPO = Path(__file__).resolve().parent.parent
GEOMETRY = REPO / "meshes" / "weir.geo"
FOAM_DIR = "/usr/share/openfoam"  # WM_PROJECT_DIR of Debian's openfoam (v1912)


class RunDirError(rundir.RunDirError, ParameterError):
    """A run directory that may not be used (it exists and is not a foam_cases run, or --resume has none)."""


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
    try:
        rundir.claim(run_dir, force, is_foam_run, "foam_cases", make=False)
    except rundir.RunDirError as e:
        raise RunDirError(f"run directory {e}") from None
    if run_dir.is_dir():  # an empty directory: the whole case is renamed onto it
        run_dir.rmdir()
    run_dir.parent.mkdir(parents=True, exist_ok=True)
    tmp = run_dir.with_name(f".{run_dir.name}.tmp-{os.getpid()}")
    try:
        FoamCase(TEMPLATE).copy(tmp)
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
    try:
        what = rundir.check(run_dir, force, is_foam_run, "foam_cases")
    except rundir.RunDirError as e:
        raise RunDirError(f"run directory {e}") from None
    return "create" if what == "empty" else what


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
    rundir.write_atomic(run_dir / "system" / "parameters", parameters_text(p))
    _set_stop(run_dir, "endTime")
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


def _set_stop(run_dir: Path, stop_at: str) -> None:
    """controlDict's stopAt (endTime, or writeNow: the running solver re-reads it, runTimeModifiable and
    stops at the next step): edited with foamlib on a copy renamed over it, so that the solver never reads
    a half-written file."""
    cd = Path(run_dir) / "system" / "controlDict"
    tmp = cd.with_name(cd.name + ".tmp")
    try:
        shutil.copy2(cd, tmp)
        FoamFile(tmp)["stopAt"] = stop_at
        os.replace(tmp, cd)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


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
    _set_stop(run_dir, "writeNow")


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
    heads = HeadReader(run_dir)
    t0 = time.monotonic()
    source = git_source()  # the source this run (or resumed segment) runs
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
    return summarize(run_dir, p, case, time.monotonic() - t0, status, _signame(got[0]) if got else None, killed,
                     source)
