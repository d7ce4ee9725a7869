"""``python -m sph``: scenes -> resolved scene.json -> the C core (build/sph) -> the run directory.

Commands: ``run``, ``resolve``, ``weir`` (what ``make run-sph`` calls), ``bench`` (``make bench``),
``scene --help-keys`` (the schema). A bad scene prints one line ``FILE: KEY: what is wrong (got VALUE)`` and
exits with status 2 before any directory is created. ``--check`` stops after the validation.

Run directories: created fresh, or refused when they exist; ``--force`` replaces only a directory that is
recognisably an earlier SPH run (nothing but the files the core and this front end write), ``--resume RUN``
continues one from its checkpoint. SIGINT, SIGTERM and SIGHUP are passed on to the core (which writes its
last state and a summary.json with status ``interrupted``); the run directory is kept, and the exit status
is 128 + the signal number. The core runs in its own process group and dies with this process.
"""
from __future__ import annotations

import argparse
import ctypes
import itertools
import json
import math
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from weirlab import rundir
from weirlab.readers import read_probes
from weirlab.reference import band_error, measured_head, paper_sph, weir_band
from weirlab.rundir import RunDirError
from weirlab.settle import settle
from weirlab.sound import MACH_RULE

from . import scene as _scene
from .scene import REPO, SceneError
from .weir import cases_of, resolve_case

CORE = Path(os.environ.get("SPH_CORE", REPO / "build" / "sph"))  # the C core (make build/sph); SPH_CORE overrides
SCENES = Path(__file__).resolve().parent / "scenes"
WEIR_SCENE = SCENES / "weir.toml"


def start_overrides(start: str) -> list[str]:
    """The scene overrides of ``--start`` (the weir section sets the steady rule's t_min a start needs)."""
    return [f'weir.start="{start}"']
BENCH_SCENE = SCENES / "bench_dambreak.toml"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m sph", description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog="python -m sph COMMAND --help for each command's options")
    sub = ap.add_subparsers(dest="cmd", required=True, metavar="COMMAND")

    r = sub.add_parser("run", help="validate, resolve and run a scene",
                       description="Validate and resolve SCENE.toml, write RUN/scene.json, run build/sph.")
    r.add_argument("scene", type=Path, metavar="SCENE.toml")
    r.add_argument("-o", "--out", type=Path, metavar="RUN", help="run directory (default: runs/sph/<name>)")
    _common(r)

    s = sub.add_parser("resolve", help="write only the resolved scene.json",
                       description="Validate and resolve SCENE.toml into scene.json; run nothing.")
    s.add_argument("scene", type=Path, metavar="SCENE.toml")
    s.add_argument("-o", "--out", type=Path, required=True, metavar="scene.json")
    s.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scene key (dotted, e.g. numerics.dx=0.01); VALUE in TOML syntax")

    w = sub.add_parser("weir", help="the sharp-crested weir (make run-sph)",
                       description="Run the weir scene (sph/scenes/weir.toml) for a Table 1 case or any Q, z, dx; "
                                   "print the settled head beside the measured one and the paper's SPH head.")
    w.add_argument("--case", default=None, help="Table 1 case: A1 A2 A3 B1 B2 (default: the scene's, A2)")
    w.add_argument("--Q", type=float, default=None, metavar="m3/s", help="discharge (overrides the case)")
    w.add_argument("--z", type=float, default=None, metavar="m",
                   help="initial depth above the paper's reservoir floor (overrides the case)")
    w.add_argument("--dx", type=float, default=None, metavar="m", help="particle spacing (default 0.04)")
    w.add_argument("--domain", choices=("full", "trim"), default=None, help="the paper's domain or the trimmed one")
    w.add_argument("--start", choices=("table", "weir_equations"), default=None,
                   help="table: the reservoir at rest at depth z (the scene's default); weir_equations: a warm start "
                        "at the weir equations' head with the nappe of Eqs. 1-2 flowing, whose steady rule begins "
                        "only after one turnover of the reservoir, L (P + h) / q (sph/WEIR.md)")
    w.add_argument("--from", dest="start_run", type=Path, default=None, metavar="RUN",
                   help="start from the last state of the SPH weir run RUN (same domain and discharge, any dx, "
                        "e.g. a coarse settled one) mapped onto this run's lattice (sph/remap.py)")
    w.add_argument("--steady-after", type=float, default=None, metavar="s",
                   help="the steady rule may hold from this time on (its t_min; default: the start's own, 6 s "
                        "after a table start, one turnover after a warm or mapped start); the run is named "
                        "...-after<s>")
    w.add_argument("--mach", type=float, default=None, metavar="M",
                   help="the speed-of-sound lever: c0 = v_fall / M for the fastest expected particle (the jet at the "
                        "outlet) instead of the rule's 10 v_fall (M = 0.1); 0.1 to 0.5, the time step grows with M "
                        "(sph/WEIR.md); the run is named ...-mach<M>")
    w.add_argument("--refine", type=float, default=None, metavar="R",
                   help="particles of spacing dx / 2 over the crest zone (R heads upstream of the plate and below "
                        "the crest) and the jet, dx in the reservoir (sph/WEIR.md, Refinement); the run is named "
                        "...-refine<R>")
    w.add_argument("--refine-depth", type=float, default=None, metavar="D",
                   help="with --refine: the refined crest zone reaches D heads below the crest instead of the floor "
                        "(weir.refine_depth; fine water that sinks below it keeps the coarse h); the run is named "
                        "...-refine<R>-depth<D>")
    w.add_argument("--t-end", type=float, default=None, metavar="s", help="simulated time (default 30 s)")
    g = w.add_mutually_exclusive_group()
    g.add_argument("--until-steady", dest="steady", action="store_true", default=True,
                   help="stop when the head settles (the default)")
    g.add_argument("--fixed", dest="steady", action="store_false",
                   help="run the whole t_end instead of stopping when the head settles; with --resume, a "
                        "settled run goes on from its last checkpoint to t_end (does the head stay?)")
    w.add_argument("--scene", type=Path, default=WEIR_SCENE, help="weir scene file (default: %(default)s)")
    w.add_argument("-o", "--out", type=Path, metavar="RUN",
                   help="run directory (default: runs/sph/<case>-dx<dx>-<domain>)")
    _common(w, steady=False)

    b = sub.add_parser("bench", help="SPH throughput (make bench)",
                       description="Dam break (tank 4 m x 3 m, column 1 m x 2 m) at dx = 0.01 and 0.005 m, the weir "
                                   "(A2, trimmed) at dx = 0.02 m and the refined weir (dx 0.04 m, crest zone and jet at "
                                   "0.02 m), for a fixed number of steps, each scheme on 1 and 2 "
                                   "threads: particle-steps/s, force evaluations/s, simulated s per wall s, speed-ups.")
    b.add_argument("--steps", type=_steps, default=200, help="dam-break time steps per run (default %(default)s)")
    b.add_argument("--dx", type=float, nargs="+", default=[0.01, 0.005], metavar="m", help="dam-break spacings")
    b.add_argument("--weir-dx", type=float, default=0.02, metavar="m", help="weir spacing (0: no weir run)")
    b.add_argument("--weir-refined", type=float, default=0.04, metavar="m",
                   help="the refined weir's reservoir spacing, its crest zone (1.5 heads upstream, 1 head deep) and "
                        "jet at half of it, for the schemes with dynamic walls (0: no refined run; default %(default)s)")
    b.add_argument("--weir-steps", type=_steps, default=1500,
                   help="weir time steps per run (default %(default)s: the snapshots at both ends are written on one "
                        "thread, and in a run of 300 steps, about 1 s, they weigh on the 2-thread ratio)")
    b.add_argument("--threads", type=_threads, nargs="+", default=[1, 2])
    b.add_argument("--schemes", nargs="+", default=None, metavar="NAME",
                   help="schemes to compare (default: all of " + ", ".join(BENCH_SCHEMES) + ")")
    b.add_argument("--repeat", type=_steps, default=3, metavar="N",
                   help="runs of each case, interleaved with the others' (default %(default)s): the fastest counts, "
                        "as in timeit (the slower ones measure the other jobs on a shared machine)")
    b.add_argument("--baseline", type=Path, metavar="CORE",
                   help="another build of the core (e.g. an older commit's build/sph): each run is made with it "
                        "too, just before this core's, and the speed of this core against it is printed")

    k = sub.add_parser("scene", help="the scene schema", description="Document the scene file keys.")
    k.add_argument("--help-keys", action="store_true", help="print every key: type, unit, default, allowed, doc")

    a = ap.parse_args(argv)
    try:
        if a.cmd == "run":
            return _run(a)
        if a.cmd == "resolve":
            res = _scene.resolve(_scene.load(a.scene, a.set), a.scene)
            if not a.out.name or a.out.is_dir():
                raise RunDirError(f"{a.out}: -o: expected the path of a file to write (scene.json)")
            if (a.out.exists() or a.out.is_symlink()) and not _is_scene_json(a.out):
                raise RunDirError(f"{a.out}: -o: exists and is not a scene.json written by sph; not replacing it")
            a.out.parent.mkdir(parents=True, exist_ok=True)
            _scene.write_json(res, a.out)
            return 0
        if a.cmd == "weir":
            return _weir(a)
        if a.cmd == "bench":
            return _bench(a)
        if a.cmd == "scene":
            print(_scene.help_keys())
            return 0
    except SceneError as e:
        print(e, file=sys.stderr)
        return 2
    except RunDirError as e:
        print(f"sph: {e}", file=sys.stderr)
        return 2
    except OSError as e:  # a write error: full disk, read-only file system, no permission
        where = f"{e.filename}: " if e.filename else ""
        print(f"sph: {where}cannot write ({e.strerror or e})", file=sys.stderr)
        return 1
    except MemoryError:
        print("sph: out of memory while preparing the run (the address-space limit?)", file=sys.stderr)
        return 1
    except KeyboardInterrupt:  # Ctrl-C before the core started (the core's own run forwards it instead)
        print("sph: interrupted before the run started", file=sys.stderr)
        return 128 + signal.SIGINT
    return 1  # pragma: no cover


MAX_THREADS = int(_scene.CORE_LIMITS["SPH_MAX_THREADS"])  # the core's --threads limit
MAX_SCENE_PATH = int(_scene.CORE_LIMITS["SPH_MAX_PATH"]) - 64  # [bytes] longest RUN/scene.json path the core accepts (run.c keeps 64 for the output names)


def _steps(v: str) -> int:
    try:
        n = int(v)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer (got {v!r})") from None
    if not 1 <= n <= 10**9:
        raise argparse.ArgumentTypeError(f"must be 1 to 1e9 (got {v})")
    return n


def _threads(v: str) -> int:
    try:
        n = int(v)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer (got {v!r})") from None
    if not 1 <= n <= MAX_THREADS:
        raise argparse.ArgumentTypeError(f"must be 1 to {MAX_THREADS} (got {v})")
    return n


def _common(p: argparse.ArgumentParser, steady: bool = True) -> None:
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scene key (dotted, e.g. numerics.dx=0.01); VALUE in TOML syntax")
    if steady:
        p.add_argument("--until-steady", action="store_true", help="stop when the steady rule is met")
    p.add_argument("--threads", type=_threads, default=2, help="OpenMP threads (default %(default)s)")
    p.add_argument("--quiet", action="store_true", help="no progress output")
    p.add_argument("--force", action="store_true",
                   help="replace RUN if it is an earlier SPH run (only then; anything else is refused)")
    p.add_argument("--resume", type=Path, metavar="RUN", default=None,
                   help="continue the run RUN from its checkpoint (build/sph RUN/scene.json --resume): an "
                        "interrupted one, or a settled one past its steady stop (weir --fixed)")
    p.add_argument("--check", action="store_true",
                   help="validate and resolve the scene, check the run directory, then stop (nothing is written)")
    p.add_argument("--max-steps", type=_steps, default=None, metavar="N",
                   help="stop the core after N time steps (a smoke test; the run ends 'completed' early)")


# what an SPH run directory holds: the front end's scene.json, the core's outputs and their temporary
# names, its checkpoint, and the sweep's marker (studies.sweep)
RUN_FILES = frozenset({"scene.json", "summary.json", "probes.csv", "series.pvd", "log.txt", "sweep_rung.json"})
_RUN_EXTRA = re.compile(r"(checkpoint[A-Za-z0-9_.-]*|(scene|summary|series|probes|sweep_rung)\.[a-z]+\.tmp)")
_SNAPSHOT = re.compile(r"particles_\d+\.vtp(\.tmp)?")


def is_sph_run(run: Path) -> bool:
    """True if ``run`` is a directory that holds only what an SPH run writes, with its scene.json or the
    core's summary.json (the marker)."""
    try:
        if not run.is_dir() or run.is_symlink():
            return False
        names = {p.name: p for p in run.iterdir()}
    except OSError:
        return False
    for name, p in names.items():
        if name == "snapshots":
            if p.is_symlink() or not p.is_dir():
                return False
            try:
                if not all(_SNAPSHOT.fullmatch(q.name) and q.is_file() and not q.is_symlink() for q in p.iterdir()):
                    return False
            except OSError:
                return False
        elif not ((name in RUN_FILES or _RUN_EXTRA.fullmatch(name)) and p.is_file() and not p.is_symlink()):
            return False
    for marker, fmt in (("scene.json", _scene.FORMAT), ("summary.json", "weirlab-sph")):
        if marker in names:
            try:
                if str(json.loads(names[marker].read_text()).get("format", "")).startswith(fmt):
                    return True
            except (OSError, ValueError, AttributeError):
                pass
    return False


def _is_scene_json(path: Path) -> bool:
    """A regular file holding a resolved scene (what ``resolve`` may replace)."""
    try:
        if path.is_symlink() or not path.is_file() or path.stat().st_size > 2**28:
            return False
        return str(json.loads(path.read_text()).get("format", "")).startswith(_scene.FORMAT)
    except (OSError, ValueError, AttributeError):
        return False


def run_name_ok(name: str) -> bool:
    """A run name: one path component, no separator, not . or .., not absolute."""
    return bool(name) and _scene.NAME_RE.fullmatch(name) is not None and name not in (".", "..")


def claim(run: Path, force: bool) -> str:
    """Make ``run`` a fresh, empty run directory by the one run-directory rule (weirlab.rundir): create it,
    or (``force``) replace an earlier SPH run. Returns what was done ("created", "empty": an existing empty
    directory used, or "replaced"); RunDirError when the directory may not be used."""
    did = rundir.claim(run, force, is_sph_run, "SPH")
    return {"create": "created", "replace": "replaced"}.get(did, did)


def prepare(scene_path: Path, out: Path | None, overrides: list[str], until_steady: bool = False) -> tuple[dict, Path]:
    """Validate and resolve; return (resolved scene, run directory). Creates nothing."""
    sc = _scene.load(scene_path, overrides)
    res = _scene.resolve(sc, scene_path)
    if until_steady:
        res["run"]["until_steady"] = True
    if out is None:
        if not run_name_ok(res["name"]):  # pragma: no cover - the schema checks the name
            raise SceneError(scene_path, "name", "not a run name", res["name"])
        out = REPO / "runs" / "sph" / res["name"]
    return res, out


def _pdeathsig() -> None:  # pragma: no cover - runs in the child between fork and exec
    """The core gets SIGTERM when this process dies (Linux prctl PR_SET_PDEATHSIG)."""
    for sig in _FORWARD:  # the core handles them itself, even where this process was started ignoring them
        signal.signal(sig, signal.SIG_DFL)
    try:
        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGTERM, 0, 0, 0)
    except (OSError, AttributeError):
        pass
    if os.getppid() == 1:  # the parent died before the prctl
        os._exit(1)


_FORWARD = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


def run_core(cmd: list[str], silent: bool = False, grace_s: float = 60.0) -> tuple[int, int | None]:
    """Run the core in its own process group; SIGINT, SIGTERM and SIGHUP received meanwhile are passed on
    to that group (a second one, or grace_s without an exit, sends SIGKILL). The group is killed when this
    function leaves, whatever the reason. Returns (exit status, the signal received or None)."""
    out = subprocess.DEVNULL if silent else None  # silent: the core's own lines go to RUN/log.txt only
    got: list[int] = []
    proc = subprocess.Popen(cmd, stdout=out, stderr=out, process_group=0, preexec_fn=_pdeathsig)

    def forward(signum, _frame):
        got.append(signum)
        try:
            os.killpg(proc.pid, signal.SIGKILL if len(got) > 1 else signum)
        except ProcessLookupError:
            pass

    old = {sig: signal.signal(sig, forward) for sig in _FORWARD}
    t_sig = None
    try:
        while True:
            try:
                rc = proc.wait(timeout=0.5)
                break
            except subprocess.TimeoutExpired:
                if got and t_sig is None:
                    t_sig = time.monotonic()
                if t_sig is not None and time.monotonic() - t_sig > grace_s:
                    os.killpg(proc.pid, signal.SIGKILL)
    finally:
        for sig, h in old.items():
            signal.signal(sig, h)
        try:
            os.killpg(proc.pid, signal.SIGKILL)  # anything the core left in its group
        except (ProcessLookupError, PermissionError):
            pass
        if proc.returncode is None:
            proc.wait()
    return rc, (got[0] if got else None)


def execute(res: dict, run: Path, threads: int = 2, quiet: bool = False, extra: list[str] | None = None,
            scene_path: Path | str = "<scene>", silent: bool = False, force: bool = False,
            resume: bool = False, core: Path | None = None) -> int:
    """Create RUN (fresh, or replacing an earlier SPH run with ``force``), write scene.json and run the core
    (``core``, default CORE) in it; with ``resume`` continue the run in RUN instead. Returns the core's exit
    status (128 + the signal number when interrupted). A directory this call created is removed again only
    when the core refused the scene before writing anything else."""
    core = core or CORE
    if not core.is_file():
        raise SceneError(scene_path, "-", "the SPH core is not built: run make build/sph", str(core))
    _scene.check_limits(res, scene_path)
    text = None if resume else _scene.scene_text(res)  # a scene larger than the core reads fails here, first
    if len(os.fsencode(str(run / "scene.json"))) > MAX_SCENE_PATH:
        raise RunDirError(f"{run}: -o: the path is longer than the core accepts ({MAX_SCENE_PATH} bytes with "
                          "/scene.json)")
    if resume:
        _check_resume(run, res)
        did = "resumed"
    else:
        did = claim(run, force)
        if did == "replaced" and not silent:
            print(f"sph: replacing the earlier SPH run in {run} (--force)", file=sys.stderr)
        try:
            rundir.write_atomic(run / "scene.json", text)
        except OSError:
            if did == "created" and not any(p for p in run.iterdir()):
                run.rmdir()  # the directory this call made
            raise
    cmd = [str(core), str(run / "scene.json"), "--threads", str(threads)] + (["--quiet"] if quiet else [])
    if resume:  # the scene.json of the run is kept; whether to stop at the steady rule is the command line's
        cmd += ["--resume", "--until-steady" if res.get("run", {}).get("until_steady") else "--past-steady"]
    cmd += extra or []
    rc, sig = run_core(cmd, silent)
    if sig is not None:
        print(f"sph: {signal.Signals(sig).name} received: stopped the core (exit {rc}); the run is kept in "
              f"{run}", file=sys.stderr)
        return 128 + sig
    if rc < 0:
        print(f"sph: the core was killed by {_signame(-rc)}; what it wrote is kept in {run}", file=sys.stderr)
        return 128 - rc
    if rc == 2 and not resume and set(p.name for p in run.iterdir()) <= {"scene.json", "log.txt"}:
        # the core refused the scene: leave nothing half-written (what this call wrote, or made)
        for name in ("scene.json", "log.txt"):
            (run / name).unlink(missing_ok=True)
        if did != "empty":
            run.rmdir()
    return rc


def _signame(n: int) -> str:
    try:
        return signal.Signals(n).name
    except ValueError:
        return f"signal {n}"


def _first_difference(a, b, key: str = "") -> str | None:
    """The first key at which two JSON values differ, or None."""
    if isinstance(a, dict) and isinstance(b, dict):
        for k in list(a) + [k for k in b if k not in a]:
            d = _first_difference(a.get(k), b.get(k), f"{key}.{k}" if key else k)
            if d is not None:
                return d
        return None
    if isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        for i, (x, y) in enumerate(zip(a, b)):
            d = _first_difference(x, y, f"{key}[{i}]")
            if d is not None:
                return d
        return None
    return None if a == b else (key or "-")


def _check_resume(run: Path, res: dict) -> None:
    """--resume RUN: an SPH run whose scene.json is the scene given (the run continues as it started)."""
    if not is_sph_run(run) or not (run / "scene.json").is_file():
        raise RunDirError(f"{run}: --resume: not an SPH run directory with a scene.json")
    try:
        old = json.loads((run / "scene.json").read_text())
    except (OSError, ValueError) as e:
        raise RunDirError(f"{run / 'scene.json'}: --resume: unreadable ({e})") from None
    new = json.loads(json.dumps(res))
    for d in (old, new):
        d.pop("source", None)
        d.get("run", {}).pop("until_steady", None)  # the core's --until-steady / --past-steady decide it
    diff = _first_difference(old, new)
    if diff is not None:
        raise RunDirError(f"{run}: --resume: the scene differs from the run's scene.json at {diff}; a resumed "
                          "run continues the scene it started with")


def _run(a: argparse.Namespace) -> int:
    res, run = prepare(a.scene, a.out, a.set, a.until_steady)
    run = a.resume if a.resume is not None else run
    if a.check:
        _check_only(run, a.force, a.resume is not None, res)
        return 0
    return execute(res, run, a.threads, a.quiet, scene_path=a.scene, force=a.force, resume=a.resume is not None,
                   extra=_max_steps(a))


def _max_steps(a: argparse.Namespace) -> list[str]:
    return ["--max-steps", str(a.max_steps)] if a.max_steps is not None else []


def _check_only(run: Path, force: bool, resume: bool, res: dict) -> None:
    """--check: the run directory would be accepted (nothing is created)."""
    if resume:
        _check_resume(run, res)
    else:
        rundir.check(run, force, is_sph_run, "SPH")
    print(f"sph: scene valid; would {'resume' if resume else 'write'} {run}")


# ----------------------------------------------------------------------------------------------- weir
def _fmt(v: float) -> str:
    return f"{v:g}"


def refine_suffix(refine: float = 0.0, refine_depth: float = 0.0) -> str:
    """The run name's part for a refined crest and jet: -refine<R> (weir.refine), and -depth<D> where the crest
    zone ends D heads below the crest (weir.refine_depth); '' for one level."""
    if refine <= 0.0:
        return ""
    return f"-refine{_fmt(refine)}" + (f"-depth{_fmt(refine_depth)}" if refine_depth > 0.0 else "")


def run_name(tag: str, dx: float, domain: str, start: str | None = None, start_run: str = "",
             steady_after: float = -1.0, mach: float = MACH_RULE, refine: float = 0.0,
             refine_depth: float = 0.0) -> str:
    """``python -m sph weir``'s default run name: tag (the Table 1 case, or Q<Q>-z<z>), spacing, domain, and
    -warm after a warm start, -from-<run> after a start from another run's state, -after<s> where the steady
    rule's t_min is set (weir.steady_after), -mach<M> where the speed of sound is lowered (weir.mach),
    -refine<R> with the refined crest and jet (weir.refine), -depth<D> where the crest zone ends D heads below the
    crest (weir.refine_depth)."""
    suffix = {"weir_equations": "-warm", "run": f"-from-{Path(start_run).name}"}.get(start or "", "")
    if steady_after >= 0.0:
        suffix += f"-after{_fmt(steady_after)}"
    if mach > MACH_RULE:
        suffix += f"-mach{_fmt(mach)}"
    suffix += refine_suffix(refine, refine_depth)
    return f"{tag}-dx{_fmt(dx)}-{domain}{suffix}"


def _weir(a: argparse.Namespace) -> int:
    ov: list[str] = []
    if a.case is not None:
        ov.append(f'weir.case="{a.case}"')
    if a.Q is not None:
        ov.append(f"weir.Q={a.Q!r}")
    if a.z is not None:
        ov.append(f"weir.z={a.z!r}")
    if a.dx is not None:
        ov.append(f"numerics.dx={a.dx!r}")
    if a.domain is not None:
        ov.append(f'weir.domain="{a.domain}"')
    if a.start is not None and a.start_run is not None:
        raise SceneError(a.scene, "weir.start", "give --start or --from, not both", a.start)
    if a.start is not None:
        ov += start_overrides(a.start)
    if a.start_run is not None:
        ov += ['weir.start="run"', f"weir.start_run={json.dumps(str(a.start_run.resolve()))}"]
    if a.steady_after is not None:
        ov.append(f"weir.steady_after={a.steady_after!r}")
    if a.mach is not None:
        ov.append(f"weir.mach={a.mach!r}")
    if a.refine is not None:
        ov.append(f"weir.refine={a.refine!r}")
    if a.refine_depth is not None:
        ov.append(f"weir.refine_depth={a.refine_depth!r}")
    if a.t_end is not None:
        ov.append(f"run.t_end={a.t_end!r}")
    ov.append(f"run.until_steady={'true' if a.steady else 'false'}")
    ov += a.set
    sc = _scene.load(a.scene, ov)
    if "weir" not in sc:
        raise SceneError(a.scene, "weir", "missing table [weir]: not a weir scene")
    w = sc["weir"]
    Q, z, case = resolve_case(w, a.scene)
    c = cases_of(w).get(case, {})
    is_case = bool(case) and abs(c.get("Q", -1) - Q) < 1e-12 and abs(c.get("z", -1) - z) < 1e-12
    tag = case if is_case else f"Q{_fmt(Q)}-z{_fmt(z)}"
    name = run_name(tag, sc["numerics"]["dx"], w["domain"], w.get("start"), w.get("start_run", ""),
                    w["steady_after"], w["mach"], w["refine"], w["refine_depth"])
    sc["name"] = name
    res = _scene.resolve(sc, a.scene)
    run = a.out if a.out is not None else REPO / "runs" / "sph" / name
    if a.resume is not None:
        run = a.resume
    if a.check:
        _check_only(run, a.force, a.resume is not None, res)
        return 0
    t0 = time.time()
    rc = execute(res, run, a.threads, a.quiet, scene_path=a.scene, force=a.force, resume=a.resume is not None,
                 extra=_max_steps(a))
    wall = time.time() - t0
    if rc > 128:
        return rc
    if not (run / "probes.csv").exists():
        print(f"sph weir: the core failed (exit {rc}); see {run}/log.txt", file=sys.stderr)
        return rc or 1
    rep = weir_report(run, res, sc, Q, case if is_case else "")
    rep["wall_s_cli"] = wall
    print(format_report(rep))
    return rc


def weir_report(run: Path, res: dict, sc: dict, Q: float, case: str) -> dict:
    """Settled head (weirlab.settle on the head probe) beside the measured head and the paper's SPH."""
    P = _model_P(res)
    p = read_probes(run / "probes.csv")
    st = res["run"]["steady"]
    s = settle(p["t"], p[st["probe"]], st["window"], st["tol"], st["t_min"])
    summ = {}
    if (run / "summary.json").exists():
        summ = json.loads((run / "summary.json").read_text())
    t = p["t"]
    y = p[st["probe"]]
    tail = [v for tt, v in zip(t, y) if tt >= t[-1] - st["window"] and math.isfinite(v)]
    w = sc["weir"]
    return {
        "run": str(run), "case": case, "Q": Q, "dx": res["numerics"]["dx"], "domain": w["domain"],
        "settled": s.settled, "t_settled": s.t_settled, "head": s.mean if s.settled else None,
        "head_std": s.std, "head_tail": sum(tail) / len(tail) if tail else None, "t_end": t[-1],
        "measured": measured_head(Q),
        "h_sph_paper": next((r.head for r in paper_sph(Q) if r.name == case), None),
        "gauge_x": next((pr["x"] for pr in res["probes"] if pr["name"] == st["probe"]), None),
        "status": summ.get("status"), "wall_s": summ.get("wall_time_s"),
        "particles": summ.get("particles", {}), "n_fluid_end": p["n_fluid"][-1],
        "c0": summ.get("physics", {}).get("c0", res["physics"]["c0"]),
        "P": P, "band": weir_band(Q, P),
    }


def _model_P(res: dict) -> float:
    """The model's weir height [m]: the crest (y = 0) above the lowest wall point, the reservoir floor."""
    return -min(pt[1] for wl in res["walls"] for pt in wl["polyline"])


def format_report(r: dict) -> str:
    lines = [f"run {r['run']}: {r['case'] or 'Q = ' + _fmt(r['Q']) + ' m^3/s'}, dx = {_fmt(r['dx'])} m, "
             f"domain {r['domain']}, status {r['status']}, t = {r['t_end']:.2f} s, "
             f"{int(r['n_fluid_end'])} fluid particles, c0 = {r['c0']:.1f} m/s"
             + (f", wall {r['wall_s']:.0f} s" if r["wall_s"] else "")]
    pt = r["particles"]
    if pt:
        lines.append(f"particles: injected {pt.get('injected')}, removed {pt.get('removed')}, lost {pt.get('lost')}, "
                     f"boundary {pt.get('boundary')}")
    where = f"head at x = {r['gauge_x']:g} m" if r.get("gauge_x") is not None else "head"
    if r["settled"]:
        h = r["head"]
        lines.append(f"{where}: {h:.4f} m (settled at t = {r['t_settled']:.2f} s, std {r['head_std']:.4f} m)")
    else:
        h = r["head_tail"]
        lines.append(f"{where}: NOT SETTLED; mean of the last window {h:.4f} m" if h is not None
                     else f"{where}: no value (dry probe)")
    if h is not None and r.get("band"):
        lo, hi = r["band"]
        off = band_error(h, (lo, hi))
        lines.append(f"weir equations at the model's P = {r['P']:g} m (Rehbock, Kindsvater-Carter, SIA): "
                     f"{lo:.4f}-{hi:.4f} m ({100 * off:+.1f} % from the band)")
    if h is not None and r["measured"] is not None:
        lines.append(f"measured head for Q = {_fmt(r['Q'])} m^3/s: {r['measured']:.3f} m "
                     f"({100 * (h - r['measured']) / r['measured']:+.1f} %)")
    if h is not None and r["h_sph_paper"] is not None:
        lines.append(f"the paper's SPH ({r['case']}, dx = 0.01 m): {r['h_sph_paper']:.3f} m "
                     f"({100 * (h - r['h_sph_paper']) / r['h_sph_paper']:+.1f} %)")
    return "\n".join(lines)


# ---------------------------------------------------------------------------------------------- bench
# the schemes `make bench` compares: the paper's, the weir scene's before the one-evaluation integrator, and
# the weir scene's (sph/scenes/weir.toml)
BENCH_SCHEMES: dict[str, list[str]] = {
    "paper": ['numerics.preset="paper"'],
    "improved-rk2": ['numerics.preset="improved"', 'numerics.integrator="rk2"'],
    "improved-symplectic": ['numerics.preset="improved"', 'numerics.integrator="symplectic"'],
}
EVALS_PER_STEP = {"rk2": 2, "symplectic": 1}  # force evaluations per time step (sph/integrator.c)


def _bench_one(scene: Path, ov: list[str], run: Path, th: int, steps: int, core: Path | None = None) -> dict | None:
    res, _ = prepare(scene, None, ov)
    rc = execute(res, run, th, quiet=True, extra=["--max-steps", str(steps)], scene_path=scene, silent=True,
                 core=core)
    summ = json.loads((run / "summary.json").read_text()) if (run / "summary.json").exists() else {}
    if rc != 0 and not summ:
        return None
    n = res["numerics"]
    wall = summ.get("wall_time_s") or 0.0
    ps = summ.get("particle_steps") or 0.0
    ev = EVALS_PER_STEP[n["integrator"]]
    cpu = summ.get("cpu_time_s") or 0.0
    return {"fluid": summ.get("particles", {}).get("fluid_initial"), "steps": summ.get("steps"), "wall": wall,
            "pss": ps / wall if wall else None, "pscpu": ps / cpu if cpu else None, "fes": ev * ps / wall if wall else None,
            "sim_per_wall": summ.get("t", 0.0) / wall if wall else None, "integrator": n["integrator"],
            "scheme": (f"kernel {n['kernel']}, viscosity {n['viscosity']}, boundary {n['boundary']}, density "
                       f"{n['density']}, integrator {n['integrator']}, h/dx {n['h_over_dx']}, CFL {n['cfl']}")}


def _e(v: float | None) -> str:
    return "-" if v is None else f"{v:.3e}"


def _bench(a: argparse.Namespace) -> int:
    """Throughput of each scheme on the dam break and on the weir: particle-steps/s, force evaluations/s
    (particle-steps x evaluations per step) and simulated seconds per wall second, at each thread count, all
    in one invocation so that the ratios between schemes are measured on the same machine state."""
    schemes = a.schemes or list(BENCH_SCHEMES)
    if a.baseline is not None and not a.baseline.is_file():
        print(f"sph bench: --baseline: {a.baseline}: no such core (build one with make build/sph)", file=sys.stderr)
        return 2
    cores = [("baseline", a.baseline.resolve()), ("this", CORE)] if a.baseline else [("this", CORE)]
    for sc in schemes:
        if sc not in BENCH_SCHEMES:
            print(f"sph bench: --schemes: unknown scheme {sc!r}; known: {', '.join(BENCH_SCHEMES)}", file=sys.stderr)
            return 2
    rows = []
    # (case, scene, dx, overrides, the schemes it runs)
    jobs = [("dam break", BENCH_SCENE, dx, [f"numerics.dx={dx!r}"], schemes) for dx in a.dx]
    if a.weir_dx:
        jobs.append(("weir A2 trim", WEIR_SCENE, a.weir_dx, [f"numerics.dx={a.weir_dx!r}", 'weir.case="A2"'], schemes))
    if a.weir_refined:  # the fine level needs dynamic walls (sph/refine.c): not the paper's scheme
        jobs.append(("weir A2 refined", WEIR_SCENE, a.weir_refined,
                     [f"numerics.dx={a.weir_refined!r}", 'weir.case="A2"', "weir.refine=1.5", "weir.refine_depth=1.0"],
                     [sc for sc in schemes if sc != "paper"]))
    with tempfile.TemporaryDirectory(prefix="sph-bench-") as tmp:
        for what, scene, dx, ov, job_schemes in jobs:
            steps = a.steps if scene == BENCH_SCENE else a.weir_steps
            for sc in job_schemes:
                best: dict[tuple, dict] = {}
                # each thread count and core in turn, a.repeat times; the baseline just before this core: the
                # same machine state
                for rep, th, (cname, core) in itertools.product(range(a.repeat), a.threads, cores):
                    run = Path(tmp) / f"{what.replace(' ', '_')}-dx{_fmt(dx)}-{sc}-t{th}-{cname}-{rep}"
                    r = _bench_one(scene, ov + BENCH_SCHEMES[sc], run, th, steps, core)
                    if r is None:
                        print(f"sph bench: the core failed: {what} dx = {dx}, {sc}, {th} threads ({core})",
                              file=sys.stderr)
                        return 1
                    shutil.rmtree(run, ignore_errors=True)
                    if (th, cname) not in best or r["wall"] < best[(th, cname)]["wall"]:
                        best[(th, cname)] = r
                for th in a.threads:
                    for cname, _ in cores:
                        rows.append({"what": what, "dx": dx, "scheme_name": sc, "threads": th, "core": cname,
                                     **best[(th, cname)]})
    if a.baseline:
        print(f"baseline core: {a.baseline.resolve()}; this core: {CORE}")
    base_rows = [r for r in rows if r["core"] == "baseline"]
    rows = [r for r in rows if r["core"] == "this"]
    print(f"SPH bench: dam break (tank 4 m x 3 m, column 1 m x 2 m, {a.steps} steps)"
          + (f", the weir (A2, trimmed, {a.weir_steps} steps)" if a.weir_dx else "")
          + (f", the refined weir (A2, trimmed, dx {a.weir_refined:g} m, crest zone and jet at "
             f"{a.weir_refined / 2:g} m, {a.weir_steps} steps)" if a.weir_refined else "")
          + f"; the fastest of {a.repeat} interleaved runs of each")
    for sc in schemes:
        ex = next(r for r in rows if r["scheme_name"] == sc)
        print(f"  {sc}: {ex['scheme']}")
    hdr = (f"{'case':<15} {'dx [m]':>7} {'scheme':<20} {'threads':>7} {'fluid':>7} {'steps':>6} {'wall [s]':>8} "
           f"{'particle-steps/s':>16} {'per CPU s':>10} {'force-evals/s':>13} {'sim s/wall s':>12}")
    print(hdr)
    for r in rows:
        print(f"{r['what']:<15} {r['dx']:>7g} {r['scheme_name']:<20} {r['threads']:>7d} {r['fluid']!s:>7} "
              f"{r['steps']!s:>6} {r['wall']:>8.2f} {r['pss']:>16.3e} {_e(r['pscpu']):>10} {r['fes']:>13.3e} "
              f"{r['sim_per_wall']:>12.3e}")
    t1 = min(a.threads)
    for what, _, dx, _, job_schemes in jobs:
        for sc in job_schemes:
            base = next(r for r in rows if (r["what"], r["dx"], r["scheme_name"], r["threads"]) == (what, dx, sc, t1))
            for th in a.threads:
                if th == t1:
                    continue
                cur = next(r for r in rows if (r["what"], r["dx"], r["scheme_name"], r["threads"]) == (what, dx, sc, th))
                print(f"speed-up {what} dx = {dx:g} m, {sc}: {th} threads vs {t1}: {cur['pss'] / base['pss']:.2f}x")
        if "improved-rk2" in schemes and "improved-symplectic" in schemes:
            for th in a.threads:
                old = next(r for r in rows if (r["what"], r["dx"], r["scheme_name"], r["threads"])
                           == (what, dx, "improved-rk2", th))
                new = next(r for r in rows if (r["what"], r["dx"], r["scheme_name"], r["threads"])
                           == (what, dx, "improved-symplectic", th))
                print(f"weir scheme {what} dx = {dx:g} m, {th} thread(s): symplectic vs rk2: particle-steps/s "
                      f"{new['pss'] / old['pss']:.2f}x, simulated s per wall s {new['sim_per_wall'] / old['sim_per_wall']:.2f}x")
    for b in base_rows:
        cur = next(r for r in rows if (r["what"], r["dx"], r["scheme_name"], r["threads"])
                   == (b["what"], b["dx"], b["scheme_name"], b["threads"]))
        per_cpu = (f"; per CPU second {cur['pscpu']:.3e} vs {b['pscpu']:.3e}: {cur['pscpu'] / b['pscpu']:.2f}x"
                   if cur["pscpu"] and b["pscpu"] else "")
        print(f"this core vs baseline, {b['what']} dx = {b['dx']:g} m, {b['scheme_name']}, {b['threads']} thread(s): "
              f"particle-steps/s {cur['pss']:.3e} vs {b['pss']:.3e}: {cur['pss'] / b['pss']:.2f}x{per_cpu}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
