"""Run fuzz cases the way the CLIs run and classify the outcomes.

Each case runs the CLI's own ``main(argv)`` (what ``python -m sph|compare|foam_cases`` calls) in a forked
child of this process (the imports and the weir geometry are paid for once), with an address-space cap
(``resource.setrlimit(RLIMIT_AS)``, inherited by the SPH core the front end starts) and a timeout.

Outcome classes:

* ``clean``: exit 2 with a message naming the user's file and key (scene cases: one line
  ``SCENE.toml: KEY: ...``; CLI cases: argparse's or the tool's own message)
* ``core``: exit 2 from the SPH core, naming scene.json instead of the user's file
* ``unnamed``: exit 2 without a message naming the file and key
* ``traceback``: a Python traceback (an exception the front end did not handle)
* ``signal``: killed by a signal (the front end, or the core as the front end reports it)
* ``hang``: ran past the timeout
* ``ran``: exit 0, or 1 with a message (a run that stopped itself, an unreadable run, a write error)
"""
from __future__ import annotations

import io
import os
import re
import resource
import shutil
import signal
import sys
import time
import traceback
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

from .generate import REPO, Case

CLASSES = ("clean", "core", "ran", "unnamed", "traceback", "signal", "hang")
BAD = ("core", "unnamed", "traceback", "signal", "hang")  # the targets: none of these
AS_CAP = 4 * 2**30  # [bytes] address space of each case (and of the core it starts)
TIMEOUT_S = 60.0  # [s] an accepted case sets up its particles and runs 3 steps: seconds
_TRACEBACK_RC = 99
_KEY = re.compile(r"\S(.*\S)?")  # a key as the scene spells it (TOML keys may be digits or quoted text)


@dataclass
class Outcome:
    case: Case
    cls: str
    rc: int | None
    err: str
    seconds: float


class Runner:
    """Holds the CLIs' main functions, a pristine synthetic SPH run for the compare cases, and a scratch
    directory; :meth:`run` runs one case."""

    def __init__(self, scratch: Path, timeout_s: float = TIMEOUT_S, as_cap: int = AS_CAP, max_steps: int = 3):
        os.environ.setdefault("OMP_NUM_THREADS", "1")
        os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
        from compare._synthetic import write_sph_run  # noqa: PLC0415
        from compare.cli import main as compare_main  # noqa: PLC0415
        from foam_cases.__main__ import main as foam_main  # noqa: PLC0415
        from sph import scene as S  # noqa: PLC0415
        from sph.__main__ import main as sph_main  # noqa: PLC0415

        self.mains = {"sph": sph_main, "compare": compare_main, "foam": foam_main}
        self.scratch = Path(scratch)
        self.scratch.mkdir(parents=True, exist_ok=True)
        self.timeout_s, self.as_cap, self.max_steps = timeout_s, as_cap, max_steps
        weir = REPO / "sph" / "scenes" / "weir.toml"
        for dom in ("trim", "full"):  # the weir geometry (gmsh, a child process each) read once, inherited
            S.resolve(S.load(weir, [f'weir.domain="{dom}"']), weir)
        self.pristine = write_sph_run(self.scratch / "pristine" / "sph", times=(8.0, 9.0), dx=0.05,
                                      bounds=(-1.7, -0.3, 0.3, 0.6))
        self.scene = REPO / "sph" / "scenes" / "dambreak.toml"
        self.n = 0

    # ------------------------------------------------------------------------------------------- one case
    def _prepare(self, case: Case, work: Path) -> tuple[list[str], Path]:
        work.mkdir(parents=True)
        scene = work / "scene.toml"
        if case.scene is not None:
            scene.write_bytes(case.scene)
        else:
            shutil.copy(self.scene, scene)
        runs = work / "runs"
        if case.target == "compare":
            shutil.copytree(self.pristine.parent, runs)
            damage(runs / "sph", case.setup.get("damage", "none"))
        sub = {"{scene}": str(scene), "{run}": str(work / "run"), "{out}": str(work / "report"),
               "{runs}": str(runs)}
        argv = []
        for a in case.argv:
            for k, v in sub.items():
                a = a.replace(k, v)
            argv.append(a)
        if case.target == "sph" and argv[:1] == ["run"] and case.scene is not None:
            argv += ["--threads", "1", "--quiet", "--max-steps", str(self.max_steps)]
        return argv, scene

    def run(self, case: Case) -> Outcome:
        self.n += 1
        work = self.scratch / f"case{self.n:06d}"
        argv, scene = self._prepare(case, work)
        out_f, err_f = work / "stdout", work / "stderr"
        main = self.mains[case.target]
        t0 = time.monotonic()
        pid = os.fork()
        if pid == 0:  # pragma: no cover - the child
            _child(main, argv, out_f, err_f, self.as_cap, work)
        timed_out, status = False, 0
        while True:
            done, status = os.waitpid(pid, os.WNOHANG)
            if done:
                break
            if time.monotonic() - t0 > self.timeout_s:
                timed_out = True
                os.kill(pid, signal.SIGKILL)  # the core it started gets SIGTERM (PR_SET_PDEATHSIG)
                _, status = os.waitpid(pid, 0)
                break
            time.sleep(0.005)
        dt = time.monotonic() - t0
        err = err_f.read_text(errors="replace") if err_f.exists() else ""
        rc = os.waitstatus_to_exitcode(status)
        cls = classify(case, rc, timed_out, err, scene)
        shutil.rmtree(work, ignore_errors=True)
        return Outcome(case, cls, rc, err[-2000:], dt)


def _child(main, argv: list[str], out_f: Path, err_f: Path, as_cap: int, cwd: Path) -> None:  # pragma: no cover
    rc = _TRACEBACK_RC
    try:
        for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
            signal.signal(sig, signal.SIG_DFL)
        resource.setrlimit(resource.RLIMIT_AS, (as_cap, as_cap))
        fo = os.open(out_f, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
        fe = os.open(err_f, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
        os.dup2(fo, 1)
        os.dup2(fe, 2)
        sys.stdout = io.TextIOWrapper(os.fdopen(1, "wb", closefd=False), write_through=True)
        sys.stderr = io.TextIOWrapper(os.fdopen(2, "wb", closefd=False), write_through=True)
        os.chdir(cwd)  # relative paths land in the case's own directory
        try:
            r = main(argv)
            rc = r if isinstance(r, int) else 0
        except SystemExit as e:
            if e.code is None or isinstance(e.code, int):
                rc = e.code or 0
            else:
                print(e.code, file=sys.stderr)
                rc = 1
        except BaseException:  # noqa: BLE001 - the point: anything unhandled is a traceback
            traceback.print_exc()
            rc = _TRACEBACK_RC
        sys.stdout.flush()
        sys.stderr.flush()
    finally:
        os._exit(rc if 0 <= rc < 256 else _TRACEBACK_RC)


def classify(case: Case, rc: int, timed_out: bool, err: str, scene: Path) -> str:
    """The outcome class of one case (see the module's doc)."""
    if timed_out:
        return "hang"
    if rc < 0:
        return "signal"
    if "Traceback (most recent call last)" in err or rc == _TRACEBACK_RC:
        return "traceback"
    if rc > 128:
        return "signal"
    lines = [ln for ln in err.strip().splitlines() if ln.strip()]
    if rc == 2:
        if not lines:
            return "unnamed"
        last = lines[-1]
        if case.target == "sph" and case.scene is not None:
            prefix = f"{scene}: "
            if last.startswith(prefix):
                key = last[len(prefix):].split(": ", 1)[0]
                one = sum(ln.startswith(prefix) for ln in lines) == 1
                return "clean" if one and _KEY.fullmatch(key) and ": " in last[len(prefix):] else "unnamed"
            if "scene.json: " in last:
                return "core"
            return "unnamed"
        return "clean"
    if rc in (0, 1):
        return "ran" if rc == 0 or lines else "unnamed"
    return "unnamed"


# -------------------------------------------------------------------------------------- compare damage
def damage(run: Path, how: str) -> None:
    """Damage a synthetic SPH run directory one way (what a crash, a full disk or an editor leaves)."""
    import json  # noqa: PLC0415

    summ, scene = run / "summary.json", run / "scene.json"
    if how == "none":
        return
    if how in ("health_text", "particles_text", "failure_text"):
        s = json.loads(summ.read_text())
        s.update({"health_text": {"health": {"energy_check": True, "energy_gain_max": "x", "mach_max": [1],
                                             "warnings": "w"}},
                  "particles_text": {"particles": "many"},
                  "failure_text": {"failure": {"time": "soon", "kind": 3, "what": None}}}[how])
        summ.write_text(json.dumps(s))
    elif how in ("window_text", "window_short", "mean_text"):
        s = json.loads(summ.read_text())
        st = s.setdefault("steady", {})
        st["settled"] = True
        if how == "window_text":
            st["window"] = ["a", "b"]
        elif how == "window_short":
            st["window"] = [1.0]
        else:
            st["window"] = [8.0, 9.0]
            st["mean"] = "high"
        summ.write_text(json.dumps(s))
    elif how in ("timestep_text", "pvd_garbage"):
        pvd = run / "series.pvd"
        t = pvd.read_text()
        pvd.write_text(re.sub(r'timestep="[^"]*"', 'timestep="soon"', t, count=1) if how == "timestep_text"
                       else t[: len(t) // 2])
    elif how in ("h_over_dx_text", "dx_zero", "wall_bad", "wall_text", "q_text"):
        s = json.loads(scene.read_text())
        if how == "h_over_dx_text":
            s["numerics"]["h_over_dx"] = "wide"
        elif how == "dx_zero":
            s["numerics"]["dx"] = 0
        elif how == "wall_bad":
            s["walls"] = [{"polyline": [[0.0], [1.0, "x", 3]]}]
        elif how == "wall_text":
            s["walls"] = "walls"
        else:
            s["inlets"] = [{"q": "lots"}]
        scene.write_text(json.dumps(s))
    elif how in ("probes_cut_row", "probes_half"):
        p = run / "probes.csv"
        t = p.read_text()
        p.write_text(t[:-7] if how == "probes_cut_row" else t[: len(t) // 2])
    elif how == "summary_missing":
        summ.unlink()
    elif how == "summary_nonutf8":
        summ.write_bytes(b'{"solver": "sph\xff"}')
    elif how == "summary_deep":
        summ.write_text("[" * 100000)


# --------------------------------------------------------------------------------------------- report
def tally(outcomes: list[Outcome]) -> Counter:
    return Counter(o.cls for o in outcomes)


def report(outcomes: list[Outcome], title: str = "fuzz") -> str:
    """Counts by class, overall and per target, and the first few bad cases."""
    lines = [f"{title}: {len(outcomes)} cases, {sum(o.seconds for o in outcomes):.0f} s"]
    hdr = f"{'target':<8}" + "".join(f"{c:>10}" for c in ("cases",) + CLASSES)
    lines.append(hdr)
    for target in ("sph", "compare", "foam", "all"):
        sel = [o for o in outcomes if target == "all" or o.case.target == target]
        c = tally(sel)
        lines.append(f"{target:<8}{len(sel):>10}" + "".join(f"{c.get(k, 0):>10}" for k in CLASSES))
    bad = [o for o in outcomes if o.cls in BAD]
    for o in bad[:15]:
        tail = " | ".join(o.err.strip().splitlines()[-3:])[:400]
        lines.append(f"  {o.cls}: {o.case.what[:160]} (exit {o.rc}): {tail}")
    return "\n".join(lines)
