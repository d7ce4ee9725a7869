"""What the front ends guarantee (README "What is guaranteed"): run directories created fresh or refused,
--force only over an earlier run of the same tool, checked run names, compare never writing into a run,
hostile values stopped at input naming the file and key, size limits with the estimate, signals passed
on to the solver's process group, write errors ending with a message, cut records said."""
from __future__ import annotations

import json
import math
import os
import resource
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from foamlib import FoamFile

from compare._synthetic import write_sph_run
from compare.cli import main as compare_main
from foam_cases import case as FC
from foam_cases import post as FP
from sph import scene as S
from sph.__main__ import is_sph_run
from sph.__main__ import main as sph_main
from studies.sweep import main as sweep_main

REPO = Path(__file__).resolve().parent.parent
DAMBREAK = REPO / "sph" / "scenes" / "dambreak.toml"
CORE = REPO / "build" / "sph"
needs_core = pytest.mark.skipif(not CORE.is_file(), reason="the SPH core is not built (make build/sph)")
ENV = {**os.environ, "OMP_NUM_THREADS": "1"}


def _sph(*args: str, **kw) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "sph", *args], cwd=REPO, capture_output=True, text=True,
                          env=ENV, timeout=120, **kw)


def _short(run: Path, *extra: str) -> subprocess.CompletedProcess:
    return _sph("run", str(DAMBREAK), "-o", str(run), "--threads", "1", "--quiet", "--max-steps", "2", *extra)


# ----------------------------------------------------------------------------------- run directories
@needs_core
def test_a_run_directory_is_created_fresh_or_refused_and_force_replaces_only_an_sph_run(tmp_path):
    run = tmp_path / "r"
    assert _short(run).returncode == 0 and is_sph_run(run)
    before = (run / "summary.json").read_bytes()
    r = _short(run)
    assert r.returncode == 2 and f"{run}: exists" in r.stderr and "--force" in r.stderr
    assert (run / "summary.json").read_bytes() == before  # untouched
    r = _short(run, "--force")
    assert r.returncode == 0 and "replacing the earlier SPH run" in r.stderr
    (run / "notes.txt").write_text("mine")
    r = _short(run, "--force")
    assert r.returncode == 2 and "not an SPH run directory" in r.stderr
    assert (run / "notes.txt").read_text() == "mine" and (run / "summary.json").exists()


@needs_core
def test_force_never_replaces_a_directory_that_only_looks_like_a_run(tmp_path):
    d = tmp_path / "mixed"
    (d / "system").mkdir(parents=True)
    (d / "summary.json").write_text('{"format": "weirlab-sph-summary/1"}')
    (d / "system" / "controlDict").write_text("an OpenFOAM case")
    r = _short(d, "--force")
    assert r.returncode == 2
    assert (d / "system" / "controlDict").read_text() == "an OpenFOAM case"


@pytest.mark.parametrize("name", ["../..", "/abs/path", "a/b", "..", ".", "", "x" * 64, "a,b"])
def test_run_names_are_one_plain_path_component(tmp_path, name):
    f = tmp_path / "s.toml"
    f.write_text(DAMBREAK.read_text().replace('name = "dambreak"', f"name = {json.dumps(name)}"))
    with pytest.raises(S.SceneError, match=rf"{f}: name: a name is 1 to 63"):
        S.resolve(S.load(f), f)


# ----------------------------------------------------------------------------- hostile input values
def _hostile(tmp_path: Path, text: str | bytes) -> Path:
    f = tmp_path / "hostile.toml"
    f.write_bytes(text if isinstance(text, bytes) else text.encode())
    return f


BASE = DAMBREAK.read_text()
HOSTILE = [
    ("non-UTF-8", BASE.encode().replace(b"[physics]", b"[physics]\n# \xff\xfe"), "-", "not UTF-8"),
    ("400-digit integer", BASE.replace("dx = 0.02 ", "dx = " + "7" * 400 + " "), "numerics.dx", "too large"),
    ("dx 1e-308", BASE.replace("dx = 0.02 ", "dx = 1e-308 "), "numerics.dx", "must be >= 1e-05"),
    ("dx 1e308", BASE.replace("dx = 0.02 ", "dx = 1e308 "), "numerics.dx", "<= 10"),
    ("5,000-deep nesting", BASE + "\nx = " + "[" * 5000 + "]" * 5000 + "\n", "-", "nested too deeply"),
    ("delta 2.0 (the core's range)", BASE.replace("dx = 0.02 ", "dx = 0.02\ndelta = 2.0 "), "numerics.delta",
     "<= 1"),
    ("probe_interval 1e-9", BASE.replace("probe_interval = 0.005", "probe_interval = 1e-9"), "run.probe_interval",
     ">= 1e-07"),
    ("probe name with a comma", BASE.replace('name = "column"\nx = 0.01', 'name = "a,b"\nx = 0.01'),
     "probes[0].name", "a name is"),
    ("no gravity, c0 automatic", BASE.replace("gravity = [0.0, -9.81]", "gravity = [0.0, 0.0]"), "physics.c0",
     "automatic c0"),
    ("fluid outside the domain", BASE.replace('description', 'domain = [10.0, 10.0, 12.0, 12.0]\ndescription'),
     "domain", "wholly outside the domain"),
    ("duplicated fluid region", BASE.replace("[[walls]]", '[[fluid]]\nname = "again"\nbox = [0.0, 0.0, 0.5, 1.0]\n'
                                             "\n[[walls]]"), "fluid[1].polygon", "overlaps fluid region"),
    ("wall across the water", BASE + '\n[[walls]]\nname = "cut"\npolyline = [[0.25, -0.5], [0.25, 2.5]]\n',
     "fluid[0].polygon", "lies across wall"),
    ("1e-5 m: the particle estimate", BASE.replace("dx = 0.02 ", "dx = 1e-5 "), "numerics.dx", "particles"),
    ("snapshots", BASE.replace("snapshot_interval = 0.05", "snapshot_interval = 1e-6").replace(
        "t_end = 1.0", "t_end = 1000.0"), "run.snapshot_interval", "snapshots"),
]


@pytest.mark.parametrize("case,text,key,what", HOSTILE, ids=[h[0] for h in HOSTILE])
def test_hostile_values_stop_at_input_naming_the_file_and_key(tmp_path, capsys, case, text, key, what):
    f = _hostile(tmp_path, text)
    rc = sph_main(["run", str(f), "-o", str(tmp_path / "run"), "--check"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1, err
    assert err[0].startswith(f"{f}: {key}: ") and what in err[0], err[0]
    assert not (tmp_path / "run").exists()


@pytest.mark.parametrize("overrides,key,what", [
    (["numerics.dx=1e-5"], "numerics.dx", r"needs up to 5e\+09 particles \(fluid lattice 5e\+09.*GiB of memory"),
    (["domain=[-1e5, -1e5, 1e5, 1e5]", "numerics.dx=0.01"], "domain", r"needs [0-9.e+]+ cells"),
    (["run.t_end=1e6", "run.snapshot_interval=10", "run.probe_interval=10"], "run.t_end",
     r"at least [0-9.e+]+ time steps"),
    (['inlets=[{p0 = [0.5, 0.0], p1 = [0.5, 1.0], q = 1e4}]', "run.t_end=1e4", "run.snapshot_interval=1",
      "run.probe_interval=1", "physics.c0=1.0"], "run.t_end", r"inflow over run.t_end 2.5e\+11"),
])
def test_size_limits_refuse_before_anything_is_allocated_with_the_estimate(overrides, key, what):
    with pytest.raises(S.SceneError, match=rf"{DAMBREAK}: {key}: .*{what}"):
        S.resolve(S.load(DAMBREAK, overrides), DAMBREAK)


def test_dev_zero_and_a_directory_are_not_scenes(capsys):
    for p, what in (("/dev/zero", "not a regular file"), (str(REPO), "Is a directory")):
        assert sph_main(["run", p, "--check"]) == 2
        assert f"{p}: -: " in (err := capsys.readouterr().err) and what in err, err


def test_the_self_crossing_check_scales():
    n = 100_000
    circle = [[math.cos(2 * math.pi * i / n), math.sin(2 * math.pi * i / n)] for i in range(n)]
    assert S._self_crossing(circle, closed=True) == ""
    bowtie = circle[: n // 2] + [[0.5, -2.0], [-0.5, 2.0]]  # a closing edge across the half disc
    assert S._self_crossing(bowtie, closed=True) != ""


# -------------------------------------------------------------------------------- signals and writes
def _core_of(run: Path) -> list[int]:
    """PIDs of cores running in `run`."""
    out = []
    for p in Path("/proc").iterdir():
        if p.name.isdigit():
            try:
                cmd = (p / "cmdline").read_bytes().split(b"\0")
            except OSError:
                continue
            if cmd and cmd[0].endswith(b"build/sph") and str(run / "scene.json").encode() in cmd:
                out.append(int(p.name))
    return out


def _start_long(run: Path) -> subprocess.Popen:
    p = subprocess.Popen([sys.executable, "-m", "sph", "run", str(DAMBREAK), "-o", str(run), "--threads", "1",
                          "--quiet", "--set", "run.t_end=30"], cwd=REPO, env=ENV, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    t0 = time.monotonic()
    while not (run / "probes.csv").exists() and time.monotonic() - t0 < 60:
        time.sleep(0.1)
    assert (run / "probes.csv").exists()
    return p


@needs_core
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_a_signal_stops_the_core_keeps_the_run_and_exits_non_zero(tmp_path, sig):
    run = tmp_path / "r"
    p = _start_long(run)
    p.send_signal(sig)
    _, err = p.communicate(timeout=90)
    assert p.returncode == 128 + sig, err
    assert "Traceback" not in err and f"{sig.name} received" in err
    assert (run / "probes.csv").exists() and (run / "scene.json").exists()
    assert not _core_of(run)


@needs_core
def test_killing_the_front_end_kills_the_core(tmp_path):
    run = tmp_path / "r"
    p = _start_long(run)
    assert _core_of(run)
    p.kill()
    p.wait(timeout=30)
    t0 = time.monotonic()
    while _core_of(run) and time.monotonic() - t0 < 30:
        time.sleep(0.1)
    assert not _core_of(run)


def test_a_write_error_ends_with_a_message_and_leaves_nothing_half_written(tmp_path):
    out = tmp_path / "scene.json"

    def small_files():  # writes past 512 bytes fail (EFBIG), as on a full disk
        resource.setrlimit(resource.RLIMIT_FSIZE, (512, 512))

    r = subprocess.run([sys.executable, "-m", "sph", "resolve", str(DAMBREAK), "-o", str(out)], cwd=REPO,
                       capture_output=True, text=True, preexec_fn=small_files, timeout=60)
    assert r.returncode == 1 and "cannot write" in r.stderr and "Traceback" not in r.stderr, r.stderr
    assert not out.exists() and not (tmp_path / "scene.json.tmp").exists()


def test_resolve_replaces_only_a_scene_json(tmp_path, capsys):
    other = tmp_path / "notes.txt"
    other.write_text("mine")
    assert sph_main(["resolve", str(DAMBREAK), "-o", str(other)]) == 2
    assert other.read_text() == "mine"
    sj = tmp_path / "scene.json"
    assert sph_main(["resolve", str(DAMBREAK), "-o", str(sj)]) == 0
    assert sph_main(["resolve", str(DAMBREAK), "-o", str(sj)]) == 0  # its own file: replaced


@needs_core
def test_resume_refuses_a_foreign_directory_and_another_scene(tmp_path, capsys):
    assert sph_main(["run", str(DAMBREAK), "--resume", str(tmp_path), "--check"]) == 2
    assert "--resume: not an SPH run" in capsys.readouterr().err
    run = tmp_path / "r"
    assert _short(run).returncode == 0
    assert sph_main(["run", str(DAMBREAK), "--resume", str(run), "--set", "numerics.cfl=0.1", "--check"]) == 2
    assert "differs from the run's scene.json at numerics.cfl" in capsys.readouterr().err
    assert sph_main(["run", str(DAMBREAK), "--resume", str(run), "--check"]) == 0
    # whether the resumed run stops at the steady rule is the command line's, not the scene's
    assert sph_main(["run", str(DAMBREAK), "--resume", str(run), "--until-steady", "--check"]) == 0


# ----------------------------------------------------------------------------------------- compare
@pytest.fixture
def sph_run(tmp_path):
    return write_sph_run(tmp_path / "runs" / "sph", times=(8.0, 9.0), dx=0.05, bounds=(-1.7, -0.3, 0.3, 0.6))


@pytest.mark.parametrize("where", ["run", "inside", "parent", "foreign"])
def test_compare_never_writes_into_or_over_a_run_or_a_foreign_directory(tmp_path, sph_run, capsys, where):
    out = {"run": sph_run, "inside": sph_run / "snapshots" / "rep", "parent": sph_run.parent,
           "foreign": tmp_path / "mine"}[where]
    if where == "foreign":
        out.mkdir()
        (out / "notes.txt").write_text("mine")
    before = sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*"))
    assert compare_main([str(sph_run), "-o", str(out)]) == 2
    assert "-o" in capsys.readouterr().err
    assert sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*")) == before


@pytest.mark.parametrize("cut", ["mid-row", "half"])
def test_a_cut_probes_csv_is_said_on_stderr_and_in_the_report(tmp_path, sph_run, capsys, cut):
    p = sph_run / "probes.csv"
    t = p.read_text()
    p.write_text(t[:-5] if cut == "mid-row" else t[: len(t) // 2])
    out = tmp_path / "rep"
    assert compare_main([str(sph_run), "-o", str(out), "--max-frames", "1"]) == 0
    err = capsys.readouterr().err
    word = "is cut" if cut == "mid-row" else "the record is cut"
    assert word in err
    assert word in (out / "report.md").read_text()


@pytest.mark.parametrize("file,edit,key", [
    ("summary.json", lambda d: d.setdefault("steady", {}).update(settled=True, window=["a", 9]), "steady.window[0]"),
    ("scene.json", lambda d: d["numerics"].update(h_over_dx="wide"), "numerics.h_over_dx"),
    ("scene.json", lambda d: d.update(walls=[{"polyline": [[0.0], [1.0, "x"]]}]), "walls[0].polyline"),
])
def test_malformed_run_files_name_the_file_and_key(sph_run, tmp_path, capsys, file, edit, key):
    f = sph_run / file
    d = json.loads(f.read_text())
    edit(d)
    f.write_text(json.dumps(d))
    assert compare_main([str(sph_run), "-o", str(tmp_path / "rep")]) == 1
    err = capsys.readouterr().err
    assert f"{f}: {key}" in err and "Traceback" not in err


def test_a_non_numeric_pvd_timestep_names_the_file(sph_run, tmp_path, capsys):
    pvd = sph_run / "series.pvd"
    pvd.write_text(pvd.read_text().replace('timestep="8', 'timestep="x8', 1))
    assert compare_main([str(sph_run), "-o", str(tmp_path / "rep")]) == 1
    assert f"{pvd}: DataSet" in capsys.readouterr().err


def test_a_resumed_probe_record_reads_as_one(sph_run):
    from compare.readers import read_run

    p = sph_run / "probes.csv"
    lines = p.read_text().splitlines()
    header, rows = lines[0], lines[1:]
    k = len(rows) // 2
    p.write_text("\n".join([header] + rows[:k + 3] + [header] + rows[k:]) + "\n")  # resumed from row k
    r = read_run(sph_run)
    assert r.probe_t.size == len(rows) and (r.probe_t[1:] > r.probe_t[:-1]).all()


# -------------------------------------------------------------------------------------- foam_cases
def _foam(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "foam_cases", *args], cwd=REPO, capture_output=True, text=True,
                          timeout=60)


@pytest.mark.parametrize("argv,words", [
    (["--t-end", "inf"], ["--t-end", "got inf"]),
    (["--cell", "1e-6"], ["lc", "cells", "GiB", "got 1e-06"]),
    (["--np", "100000"], ["nProcs", "got 100000"]),
    (["--grow", "nan"], ["--grow", "got nan"]),
])
def test_foam_bad_options_stop_before_anything_is_written(tmp_path, argv, words):
    out = tmp_path / "run"
    r = _foam(*argv, "-o", str(out), "--quiet")
    assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr
    assert all(w in r.stderr for w in words), r.stderr
    assert not out.exists()


def test_foam_run_directories_fresh_refused_or_forced(tmp_path):
    p = FC.Parameters()
    run = FC.prepare(tmp_path / "f", p)
    assert FC.is_foam_run(run)
    with pytest.raises(FC.RunDirError, match="exists; .*--force"):
        FC.prepare(run, p)
    FC.prepare(run, p, force=True)
    (run / "notes.txt").write_text("mine")
    with pytest.raises(FC.RunDirError, match="not a foam_cases run"):
        FC.prepare(run, p, force=True)
    assert (run / "notes.txt").read_text() == "mine"
    other = tmp_path / "other"
    other.mkdir()
    (other / "data.csv").write_text("1,2")
    with pytest.raises(FC.RunDirError):
        FC.prepare(other, p, force=True)
    assert (other / "data.csv").exists()


def test_foam_resume_keeps_the_parameters_and_the_logs(tmp_path):
    p = FC.Parameters()
    run = FC.prepare(tmp_path / "f", p)
    with pytest.raises(FC.RunDirError, match="--resume: not a meshed"):
        FC.prepare_resume(run, p)
    (run / "constant" / "polyMesh").mkdir()
    (run / "log.interFoam").write_text("first part")
    cd = run / "system" / "controlDict"
    cd.write_text(cd.read_text().replace("stopAt          endTime;", "stopAt          writeNow;"))
    with pytest.raises(FC.RunDirError, match="Q differs"):
        FC.prepare_resume(run, FC.Parameters(Q=0.111))
    FC.prepare_resume(run, FC.Parameters(endTime=40.0))
    assert (run / "log.interFoam.1").read_text() == "first part" and not (run / "log.interFoam").exists()
    assert FoamFile(cd)["stopAt"] == "endTime"
    assert "endTime       40;" in (run / "system" / "parameters").read_text()


def test_a_killed_interfoam_is_reported_as_killed_not_as_a_numerical_failure(tmp_path):
    run = FC.prepare(tmp_path / "f", FC.Parameters())
    (run / "log.interFoam").write_text("Time = 0.5\nCourant Number mean: 0.1 max: 0.8\n")
    (run / "log.Allrun").write_text("Running interFoam\ninterFoam failed (exit status 137): see log.interFoam\n")
    f = FP._failure(run, {}, None, 0.01)
    assert f["kind"] == "killed" and f["signal"] == "SIGKILL" and "maxCo" not in f["hint"]
    (run / "log.Allrun").write_text("Running interFoam\ninterFoam failed (exit status 1): see log.interFoam\n")
    assert FP._failure(run, {}, None, 0.01)["kind"] == "solver_error"


@needs_core
def test_an_interrupted_run_resumes_to_the_end_and_compare_reads_it_as_one(tmp_path):
    from compare.readers import read_run

    run = tmp_path / "r"
    p = subprocess.Popen([sys.executable, "-m", "sph", "run", str(DAMBREAK), "-o", str(run), "--threads", "1",
                          "--quiet", "--set", "run.t_end=0.4"], cwd=REPO, env=ENV, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    t0 = time.monotonic()
    while time.monotonic() - t0 < 60:
        probes = run / "probes.csv"
        if probes.exists() and probes.read_text().count("\n") > 10:
            break
        time.sleep(0.05)
    p.send_signal(signal.SIGTERM)
    p.communicate(timeout=60)
    assert p.returncode == 128 + signal.SIGTERM
    s = json.loads((run / "summary.json").read_text())
    assert s["status"] == "interrupted" and (run / "checkpoint.bin").is_file()
    r = _sph("run", str(DAMBREAK), "--resume", str(run), "--threads", "1", "--quiet", "--set", "run.t_end=0.4")
    assert r.returncode == 0, r.stderr
    s = json.loads((run / "summary.json").read_text())
    assert s["status"] == "completed" and s["resumed"]["times"] == 1 and s["t"] >= 0.4 - 1e-9
    rr = read_run(run)
    assert not rr.warnings and (rr.probe_t[1:] > rr.probe_t[:-1]).all() and rr.probe_t[-1] >= 0.39


def test_the_sweep_page_never_goes_into_a_run_directory(sph_run, tmp_path, capsys):
    foreign = tmp_path / "mine"
    foreign.mkdir()
    (foreign / "notes.txt").write_text("mine")
    for out in (sph_run, sph_run / "snapshots", foreign):
        assert sweep_main(["--runs", str(sph_run), "-o", str(out)]) == 2
        assert "-o" in capsys.readouterr().err
    assert (foreign / "notes.txt").read_text() == "mine" and (sph_run / "summary.json").is_file()


def test_a_crash_of_interfoam_itself_is_not_reported_as_killed(tmp_path):
    run = FC.prepare(tmp_path / "f", FC.Parameters())
    (run / "log.interFoam").write_text("Time = 0.5\n#0  Foam::error::printStack\nFloating point exception\n")
    (run / "log.Allrun").write_text("interFoam failed (exit status 136): see log.interFoam\n")  # SIGFPE
    f = FP._failure(run, {}, None, 0.01)
    assert f["kind"] == "solver_error" and "maxCo" in f["hint"]


def _fake_core(tmp_path: Path, body: str) -> dict:
    core = tmp_path / "fake_sph"
    core.write_text("#!/bin/sh\n" + body + "\n")
    core.chmod(0o755)
    return {**ENV, "SPH_CORE": str(core)}


def test_a_scene_the_core_refuses_leaves_what_was_there(tmp_path):
    env = _fake_core(tmp_path, 'echo "scene.json: numerics.dx: refused (got 1)" >&2; exit 2')
    fresh, empty = tmp_path / "fresh", tmp_path / "empty"
    empty.mkdir()
    for run in (fresh, empty):
        r = subprocess.run([sys.executable, "-m", "sph", "run", str(DAMBREAK), "-o", str(run), "--quiet"], cwd=REPO,
                           env=env, capture_output=True, text=True, timeout=60)
        assert r.returncode == 2 and "Traceback" not in r.stderr
    assert not fresh.exists()
    assert empty.is_dir() and not any(empty.iterdir())  # the user's empty directory stays


def test_a_core_killed_by_a_signal_is_said_and_its_run_kept(tmp_path):
    env = _fake_core(tmp_path, 'echo t > "$(dirname "$1")/probes.csv"; kill -SEGV $$')
    run = tmp_path / "r"
    r = subprocess.run([sys.executable, "-m", "sph", "run", str(DAMBREAK), "-o", str(run), "--quiet"], cwd=REPO,
                       env=env, capture_output=True, text=True, timeout=60)
    assert r.returncode == 128 + signal.SIGSEGV and "killed by SIGSEGV" in r.stderr and "Traceback" not in r.stderr
    assert (run / "probes.csv").exists() and (run / "scene.json").exists()
