"""The SPH core against hostile input, signals, full disks and restarts (build/sph).

- bad scene.json files are refused with exit 2 and `scene.json: KEY: problem (got VALUE)`, before anything is
  allocated or written: invalid JSON of any size, a directory, /dev/zero, scenes too big for memory (with the
  estimate), coordinates far away, too many time steps, probe names that would corrupt probes.csv;
- nothing is cut silently: walls of more than 4,096 vertices, long scene paths;
- SIGINT / SIGTERM: the step is finished, checkpoint.bin, the last snapshot and summary.json ("interrupted")
  are written, exit status 3;
- a write error (a full disk, /dev/full) ends the run with exit 1, status failed, failure kind io_error and
  the path, and every output left is readable (nothing half-written under a final name);
- checkpoint and restart: a run killed with SIGKILL after a checkpoint and resumed with --resume ends with
  the same particles, bit for bit, and the same probes.csv and series.pvd as the run that was never
  interrupted, also when the thread count differs (the core's results do not depend on it).
"""
from __future__ import annotations

import csv
import json
import os
import random
import signal
import struct
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from sph import scene as S

ROOT = Path(__file__).resolve().parents[1]
SPH = Path(os.environ.get("SPH_TEST_CORE", ROOT / "build" / "sph")).resolve()  # make test-asan: build/asan/sph
NAMED = r"^scene\.json: [^:\n]+: .+\(got .*\)$"


@pytest.fixture(scope="module", autouse=True)
def _built() -> None:
    subprocess.run(["make", "-s", "-C", str(ROOT), "build/sph"], check=True, capture_output=True)


@pytest.fixture(scope="module")
def weir(tmp_path_factory) -> dict:
    """the coarse weir (A2, dx = 0.08 m, an inlet and an outlet), 0.6 s, resolved by the front end"""
    out = tmp_path_factory.mktemp("weir") / "scene.json"
    subprocess.run([sys.executable, "-m", "sph", "resolve", str(ROOT / "sph" / "scenes" / "weir.toml"), "-o", str(out),
                    "--set", "numerics.dx=0.08", "--set", "run.t_end=0.6", "--set", "run.snapshot_interval=0.1"],
                   check=True, capture_output=True, cwd=ROOT)
    sc = json.loads(out.read_text())
    assert sc["inlets"] and sc["outlets"]
    return sc


def core(run_dir: Path, *args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    return subprocess.run([str(SPH), str(run_dir / "scene.json"), "--quiet", "--threads", "1", *args],
                          capture_output=True, text=True, timeout=timeout)


def write_scene(run_dir: Path, sc: dict) -> Path:
    run_dir.mkdir(parents=True, exist_ok=True)
    (run_dir / "scene.json").write_text(json.dumps(sc))
    return run_dir


def refused(r: subprocess.CompletedProcess, key: str) -> str:
    import re

    line = r.stderr.strip()
    assert r.returncode == 2, (r.returncode, r.stderr[-500:])
    assert len(line.splitlines()) == 1 and re.match(NAMED, line), line
    assert line.startswith(f"scene.json: {key}: "), line
    return line


def read_checkpoint(path: Path) -> dict[str, np.ndarray]:
    """the records of checkpoint.bin (format: sph/SCENE.md, "Checkpoint and restart")"""
    b = path.read_bytes()
    assert b[:8] == b"WLSPHCK\n"
    ver, mark = struct.unpack_from("<II", b, 8)
    assert ver == 3 and mark == 0x01020304
    out, off = {}, 24
    dtypes = {1: np.int8, 4: np.int32, 8: None}
    while off < len(b):
        tag = b[off:off + 8].rstrip(b"\0").decode()
        count, size = struct.unpack_from("<QI", b, off + 8)
        off += 24
        raw = b[off:off + count * size]
        off += count * size
        if tag in ("I64", "id", "END"):
            out[tag] = np.frombuffer(raw, np.int64)
        elif size == 8:
            out[tag] = np.frombuffer(raw, np.float64)
        else:
            out[tag] = np.frombuffer(raw, dtypes[size])
    assert "END" in out
    return out


def outputs_readable(run_dir: Path) -> None:
    """summary.json parses; series.pvd parses and every snapshot it lists is a whole VTK file; probes.csv
    has whole rows only; no temporary file is left"""
    json.loads((run_dir / "summary.json").read_text())
    if (run_dir / "series.pvd").exists():
        for ds in ET.parse(run_dir / "series.pvd").getroot().iter("DataSet"):
            ET.parse(run_dir / ds.get("file"))
    text = (run_dir / "probes.csv").read_text()
    assert text == "" or text.endswith("\n")
    rows = list(csv.reader(text.splitlines()))
    assert all(len(r) == len(rows[0]) for r in rows)
    assert not list(run_dir.rglob("*.tmp"))


# ------------------------------------------------------------------------------------------ hostile input
def test_invalid_json_of_any_size_is_refused_cleanly(tmp_path: Path) -> None:
    for n in (10, 200_000):  # a file over 128 KB used to crash on a freed buffer
        (tmp_path / "scene.json").write_text('{"format": "weirlab-sph-scene/1", "name": [' + "x" * n)
        r = core(tmp_path)
        line = refused(r, "byte 43")
        assert "not valid JSON" in line and "xxxx" in line


@pytest.mark.parametrize("target", ["dir", "/dev/zero", "huge", "binary"])
def test_not_a_scene_is_refused(tmp_path: Path, target: str) -> None:
    if target == "dir":
        (tmp_path / "scene.json").mkdir()
    elif target == "/dev/zero":
        (tmp_path / "scene.json").symlink_to("/dev/zero")
    elif target == "huge":
        with open(tmp_path / "scene.json", "wb") as f:
            f.truncate(17 << 20)
    else:
        (tmp_path / "scene.json").write_bytes(b'{"name": "\xff\xfe"}')
    r = core(tmp_path)
    assert r.returncode == 2 and r.stderr.startswith("scene.json: ") and "(got " in r.stderr, r.stderr
    assert not (tmp_path / "log.txt").exists()


def test_size_limits_refuse_before_allocating_with_the_estimate(tmp_path: Path, weir: dict) -> None:
    sc = json.loads(json.dumps(weir))
    sc["numerics"]["dx"] = 1e-5  # ~1e11 particles: used to abort in realloc
    line = refused(core(write_scene(tmp_path / "dx", sc)), "numerics.dx")
    assert "particles" in line and "GB of memory" in line
    sc = json.loads(json.dumps(weir))
    sc["domain"] = [-1e4, -1e4, 1e4, 1e4]  # overflowed int in the cell grid
    line = refused(core(write_scene(tmp_path / "domain", sc)), "domain")
    assert "cells" in line
    sc = json.loads(json.dumps(weir))
    sc["run"]["t_end"] = 1e6  # the inflow over t_end cannot fit
    refused(core(write_scene(tmp_path / "t_end", sc)), "run.t_end")
    sc = json.loads(json.dumps(weir))
    line = refused(core(write_scene(tmp_path / "max", sc), "--max-particles", "100"), "numerics.dx")
    assert "(--max-particles)" in line
    for d in ("dx", "domain", "t_end", "max"):
        assert not (tmp_path / d / "log.txt").exists() and not (tmp_path / d / "snapshots").exists()


@pytest.mark.parametrize(("key", "value", "why"), [
    ("name", "a,b", "comma"), ("name", "x" * 64, "too long"), ("name", "t", "fixed probes.csv column"),
    ("name", "tab\there", "control character"), ("dup", "head", "duplicate")])
def test_probe_names_that_would_corrupt_probes_csv_are_refused(tmp_path: Path, weir: dict, key, value, why) -> None:
    sc = json.loads(json.dumps(weir))
    if key == "dup":
        sc["probes"].append(dict(sc["probes"][0]))
        i = len(sc["probes"]) - 1
    else:
        sc["probes"][0]["name"] = value
        sc["run"]["until_steady"] = False
        i = 0
    line = refused(core(write_scene(tmp_path, sc)), f"probes[{i}].name")
    assert why in line


def test_overlapping_fluid_regions_are_refused(tmp_path: Path, weir: dict) -> None:
    sc = json.loads(json.dumps(weir))
    sc["fluid"] = sc["fluid"] * 50  # 50 copies of each region: coincident particles, quadratic pair loops
    line = refused(core(write_scene(tmp_path, sc)), "fluid")
    assert "fluid regions overlap" in line and "0 m apart" in line


def test_threads_out_of_range_are_refused(tmp_path: Path, weir: dict) -> None:
    write_scene(tmp_path, weir)
    for v in ("100000", "2147483648", "0", "-1", "2x"):
        r = subprocess.run([str(SPH), str(tmp_path / "scene.json"), "--threads", v], capture_output=True, text=True)
        assert r.returncode == 2 and r.stderr.startswith("sph: --threads: must be an integer in [1, 1024]"), r.stderr


def test_walls_of_more_than_4096_vertices_are_kept_whole(tmp_path: Path, weir: dict) -> None:
    # a floor of 5,000 vertices 0.01 m apart (= the repulsive wall spacing dx/2) samples one particle per
    # segment: as many boundary particles as the same floor given by its two end points
    dx = 0.02
    base = json.loads(json.dumps(weir))  # every key of scene.json, then the floor scene's own values
    base.update(name="floor", domain=[-1, -1, 51, 1], inlets=[], outlets=[], probes=[],
                fluid=[{"name": "w", "polygon": [[0, 0], [0.2, 0], [0.2, 0.2], [0, 0.2]], "velocity": [0.0, 0.0],
                        "free_surface": 0.2}])
    base["numerics"].update(S.PRESETS["paper"], preset="paper", dx=dx)  # repulsive walls: one line of particles
    base["run"].update(t_end=0.001, probe_interval=0.001)
    counts = []
    for name, line in (("two", [[0.0, 0.0], [49.99, 0.0]]), ("many", [[0.01 * i, 0.0] for i in range(5000)])):
        sc = dict(base, walls=[{"name": "floor", "polyline": line}])
        r = core(write_scene(tmp_path / name, sc), "--max-steps", "1")
        assert r.returncode == 0, r.stderr
        counts.append(json.loads((tmp_path / name / "summary.json").read_text())["particles"]["boundary"])
    assert counts[0] == counts[1] == 5000, counts


def test_a_scene_path_too_long_is_refused_and_nothing_written_elsewhere(tmp_path: Path, weir: dict) -> None:
    ok = tmp_path.joinpath(*["d" * 200] * 6)  # ~1,250 characters: used to write into the parent directory
    write_scene(ok, weir)
    r = core(ok, "--max-steps", "2")
    assert r.returncode == 0, r.stderr
    assert (ok / "summary.json").exists() and not (ok.parent / "summary.json").exists()
    n = 4070 - len(str(tmp_path)) - len("/scene.json")  # a scene path of 4,070 characters (> 4,032)
    deep = tmp_path.joinpath(*["e" * 250] * (n // 251), "f" * (n % 251 - 1))
    write_scene(deep, weir)
    r = core(deep)
    assert r.returncode == 2 and "the scene path is too long" in r.stderr, r.stderr
    assert not (deep / "log.txt").exists() and not (deep.parent / "log.txt").exists()


# ------------------------------------------------------------------------------------------ write errors
def test_write_error_on_probes_csv_is_an_io_failure(tmp_path: Path, weir: dict) -> None:
    write_scene(tmp_path, weir)
    (tmp_path / "probes.csv").symlink_to("/dev/full")  # every write: ENOSPC
    r = core(tmp_path)
    assert r.returncode == 1, r.stderr
    summ = json.loads((tmp_path / "summary.json").read_text())
    assert summ["status"] == "failed" and summ["failure"]["kind"] == "io_error", summ.get("failure")
    assert summ["failure"]["path"].endswith("probes.csv") and "No space left" in summ["failure"]["what"]


@pytest.fixture
def small_tmpfs(tmp_path: Path):
    mnt = tmp_path / "full"
    mnt.mkdir()
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=400k", "tmpfs", str(mnt)], capture_output=True, text=True)
    if r.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {r.stderr.strip()}")
    try:
        yield mnt
    finally:
        subprocess.run(["umount", str(mnt)], check=True)


def test_a_full_disk_ends_the_run_with_io_error_and_readable_outputs(small_tmpfs: Path, weir: dict) -> None:
    sc = json.loads(json.dumps(weir))
    sc["run"]["snapshot_interval"] = 0.02  # ~110 KB a snapshot: the 400 KB file system fills in a few
    write_scene(small_tmpfs, sc)
    r = core(small_tmpfs)
    assert r.returncode == 1, r.stderr
    summ = json.loads((small_tmpfs / "summary.json").read_text())
    f = summ["failure"]
    assert summ["status"] == "failed" and f["kind"] == "io_error" and "No space left" in f["what"], f
    assert f["path"].startswith(str(small_tmpfs))
    outputs_readable(small_tmpfs)


# ------------------------------------------------------------------------------------------ signals
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_signal_finishes_the_step_and_writes_an_interrupted_summary(tmp_path: Path, weir: dict, sig) -> None:
    sc = json.loads(json.dumps(weir))
    sc["run"]["t_end"] = 30.0
    write_scene(tmp_path, sc)
    p = subprocess.Popen([str(SPH), str(tmp_path / "scene.json"), "--quiet", "--threads", "1"],
                         stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    while p.poll() is None and len((tmp_path / "probes.csv").read_text().splitlines()
                                   if (tmp_path / "probes.csv").exists() else []) < 4:
        time.sleep(0.02)
    p.send_signal(sig)
    _, err = p.communicate(timeout=120)
    assert p.returncode == 3, (p.returncode, err)
    summ = json.loads((tmp_path / "summary.json").read_text())
    assert summ["status"] == "interrupted", summ["status"]
    assert summ["interrupted"]["signal"] == sig.name and summ["interrupted"]["step"] == summ["steps"] > 0
    ck = read_checkpoint(tmp_path / "checkpoint.bin")
    assert ck["I64"][0] == summ["steps"]  # the checkpoint holds the state the run stopped in
    last = list(ET.parse(tmp_path / "series.pvd").getroot().iter("DataSet"))[-1]
    assert float(last.get("timestep")) == pytest.approx(summ["t"], abs=1e-8)
    outputs_readable(tmp_path)


# ------------------------------------------------------------------------------------------ restart
@pytest.fixture(scope="module")
def reference(tmp_path_factory, weir: dict) -> Path:
    """the uninterrupted run, checkpointed every 100 steps (and at its end)"""
    d = write_scene(tmp_path_factory.mktemp("reference"), weir)
    r = core(d, "--checkpoint-steps", "100")
    assert r.returncode == 0, r.stderr
    return d


def same_run(a: Path, b: Path) -> None:
    ca, cb = read_checkpoint(a / "checkpoint.bin"), read_checkpoint(b / "checkpoint.bin")
    assert ca["I64"][0] == cb["I64"][0]  # the same final step
    for k in ("x", "y", "vx", "vy", "rho", "ax", "ay", "drho", "p", "kind", "inlet", "id", "cells", "inlets"):
        assert ca[k].tobytes() == cb[k].tobytes(), f"{k} differs"
    assert (a / "probes.csv").read_bytes() == (b / "probes.csv").read_bytes()
    assert (a / "series.pvd").read_bytes() == (b / "series.pvd").read_bytes()
    for f in sorted((a / "snapshots").glob("*.vtp")):
        assert f.read_bytes() == (b / "snapshots" / f.name).read_bytes(), f.name
    sa, sb = (json.loads((d / "summary.json").read_text()) for d in (a, b))
    assert sa["particles"] == sb["particles"] and sa["steps"] == sb["steps"] and sa["t"] == sb["t"]
    assert sa["health"] == sb["health"] and sa["dt_min"] == sb["dt_min"] and sa["dt_max"] == sb["dt_max"]


def test_sigkill_after_a_checkpoint_then_resume_gives_the_same_particles_bit_for_bit(tmp_path: Path, weir: dict,
                                                                                     reference: Path) -> None:
    rng = random.Random()
    d = write_scene(tmp_path, weir)
    p = subprocess.Popen([str(SPH), str(d / "scene.json"), "--quiet", "--threads", "1", "--checkpoint-steps", "100"],
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    while p.poll() is None and not (d / "checkpoint.bin").exists():
        time.sleep(0.005)
    time.sleep(rng.uniform(0.0, 0.4))  # a random step after the first checkpoint
    p.kill()
    p.wait()
    assert p.returncode == -signal.SIGKILL, "the run ended before it could be killed"
    assert not (d / "summary.json").exists()
    killed_at = int(read_checkpoint(d / "checkpoint.bin")["I64"][0])
    r = core(d, "--checkpoint-steps", "100", "--resume")
    assert r.returncode == 0, r.stderr
    summ = json.loads((d / "summary.json").read_text())
    assert summ["resumed"] == {"times": 1, "from_step": killed_at}
    print(f"killed after the checkpoint of step {killed_at}, resumed to step {summ['steps']}")
    same_run(reference, d)


def stop_with_sigterm(d: Path, threads: int) -> None:
    """run the scene in d, checkpointed every 100 steps, and stop it with SIGTERM after 6 probe rows"""
    p = subprocess.Popen([str(SPH), str(d / "scene.json"), "--quiet", "--threads", str(threads), "--checkpoint-steps",
                          "100"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    while p.poll() is None and len((d / "probes.csv").read_text().splitlines()
                                   if (d / "probes.csv").exists() else []) < 6:
        time.sleep(0.01)
    p.send_signal(signal.SIGTERM)
    assert p.wait(timeout=120) == 3


def test_sigterm_then_resume_continues_the_same_run(tmp_path: Path, weir: dict, reference: Path) -> None:
    d = write_scene(tmp_path, weir)
    stop_with_sigterm(d, threads=1)
    r = core(d, "--checkpoint-steps", "100", "--resume")
    assert r.returncode == 0, r.stderr
    same_run(reference, d)


def test_the_run_does_not_depend_on_the_thread_count(tmp_path: Path, weir: dict, reference: Path) -> None:
    """The weir (inflow, outflow, walls) on 2 threads, and a run stopped on 2 threads and resumed on 1, end with
    the 1-thread reference's particles, probes and snapshots, bit for bit: the core's one floating-point sum
    over particles (the symmetric pair loop) adds each particle's terms in a fixed order on any thread count."""
    d = write_scene(tmp_path / "two", weir)
    r = subprocess.run([str(SPH), str(d / "scene.json"), "--quiet", "--threads", "2", "--checkpoint-steps", "100"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert json.loads((d / "summary.json").read_text())["threads"] == 2
    same_run(reference, d)
    e = write_scene(tmp_path / "resumed", weir)
    stop_with_sigterm(e, threads=2)
    r = core(e, "--checkpoint-steps", "100", "--resume")  # on 1 thread
    assert r.returncode == 0, r.stderr
    assert (e / "log.txt").read_text().count("not bit for bit") == 0
    same_run(reference, e)


def test_resume_refuses_a_checkpoint_of_another_scene_or_a_corrupt_one(tmp_path: Path, weir: dict,
                                                                       reference: Path) -> None:
    d = write_scene(tmp_path, weir)
    r = core(d, "--resume")
    assert r.returncode == 2 and "checkpoint.bin: cannot open" in r.stderr, r.stderr
    for name in ("probes.csv", "checkpoint.bin", "series.pvd"):
        (d / name).write_bytes((reference / name).read_bytes())
    sc = json.loads(json.dumps(weir))
    sc["numerics"]["cfl"] = 0.1
    write_scene(d, sc)
    r = core(d, "--resume")
    assert r.returncode == 2 and "written for another scene.json" in r.stderr, r.stderr
    write_scene(d, weir)
    b = bytearray((reference / "checkpoint.bin").read_bytes())
    b[len(b) // 2] ^= 0x40
    (d / "checkpoint.bin").write_bytes(bytes(b))
    r = core(d, "--resume")
    assert r.returncode == 2 and "corrupt checkpoint" in r.stderr, r.stderr
    (d / "checkpoint.bin").write_bytes((reference / "checkpoint.bin").read_bytes()[:5000])
    r = core(d, "--resume")
    assert r.returncode == 2 and "checkpoint" in r.stderr, r.stderr
    assert (d / "probes.csv").read_bytes() == (reference / "probes.csv").read_bytes()  # untouched when refused


def test_a_settled_run_goes_on_past_its_steady_stop_with_past_steady(tmp_path: Path, weir: dict) -> None:
    """--resume --past-steady: a run that stopped at the steady rule continues from its last checkpoint to
    t_end, keeping where the rule was first met (does the head stay there?)"""
    sc = json.loads(json.dumps(weir))
    sc["run"]["until_steady"] = True
    sc["run"]["t_end"] = 1.0
    sc["run"]["steady"].update({"window": 0.1, "tol": 10.0, "t_min": 0.2})  # met at once after t_min
    d = write_scene(tmp_path, sc)
    r = core(d)  # no periodic checkpoint: the stop itself is checkpointed
    assert r.returncode == 0, r.stderr
    first = json.loads((d / "summary.json").read_text())
    assert first["status"] == "steady" and first["t"] < 0.6 * sc["run"]["t_end"]
    rows_at_stop = (d / "probes.csv").read_text().splitlines()
    r = core(d, "--checkpoint-steps", "100", "--resume", "--past-steady")
    assert r.returncode == 0, r.stderr
    assert f"step {first['steps']}" in r.stderr or f"step {first['steps']}" in (d / "log.txt").read_text()
    assert (d / "probes.csv").read_text().splitlines()[:len(rows_at_stop)] == rows_at_stop  # from the stop on
    on = json.loads((d / "summary.json").read_text())
    assert on["status"] == "completed" and on["t"] >= sc["run"]["t_end"] - 1e-9
    assert on["run"]["until_steady"] is False and on["resumed"]["times"] == 1
    assert on["steady"]["settled"] and on["steady"]["t_settled"] == pytest.approx(first["steady"]["t_settled"])
    t = np.loadtxt(d / "probes.csv", delimiter=",", skiprows=1, usecols=0, ndmin=1)
    assert np.all(np.diff(t) > 0) and t[-1] >= sc["run"]["t_end"] - sc["run"]["probe_interval"]
    r = core(d, "--until-steady", "--past-steady")
    assert r.returncode == 2 and "--until-steady" in r.stderr, r.stderr
