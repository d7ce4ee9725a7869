"""studies.engine: reuse, failures, signals, and results independent of the number of workers.

The jobs are a fake solver (written below into tmp_path) with the solvers' run-directory rules: it refuses an
existing non-empty run directory unless --force, writes out.txt (a deterministic function of its arguments)
and summary.json (status completed, or failed with a failure.what), and on SIGINT / SIGTERM writes summary.json
with status interrupted and exits 128 + the signal, as `python -m sph` and `python -m foam_cases` do.
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from studies.engine import Job, run_jobs, slurm_cluster

FAKE = textwrap.dedent('''
    import argparse, json, os, signal, sys, time
    from pathlib import Path
    ap = argparse.ArgumentParser()
    ap.add_argument("-o", type=Path)
    ap.add_argument("--n", type=int, default=1000)
    ap.add_argument("--sleep", type=float, default=0.0)
    ap.add_argument("--fail", action="store_true")
    ap.add_argument("--force", action="store_true")
    ap.add_argument("--resume", type=Path)
    a = ap.parse_args()
    if a.resume:
        if json.loads((a.resume / "summary.json").read_text())["status"] != "interrupted":
            sys.exit(2)
        (a.resume / "resumed").write_text("1")
        (a.resume / "summary.json").write_text(json.dumps({"status": "completed"}))
        sys.exit(0)
    if a.o.exists() and any(a.o.iterdir()) and not a.force:
        print(f"fake: {a.o}: exists", file=sys.stderr); sys.exit(2)
    a.o.mkdir(parents=True, exist_ok=True)
    for p in a.o.iterdir():
        p.unlink()
    (a.o / "pid").write_text(str(os.getpid()))
    (a.o / "threads").write_text(os.environ.get("OMP_NUM_THREADS", "?"))
    (a.o / "env.json").write_text(json.dumps({k: os.environ.get(k) for k in
                                              ("MALLOC_TRIM_THRESHOLD_", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")}))
    def stop(signum, frame):
        (a.o / "summary.json").write_text(json.dumps({"status": "interrupted", "signal": signum}))
        sys.exit(128 + signum)
    signal.signal(signal.SIGINT, stop)
    signal.signal(signal.SIGTERM, stop)
    (a.o / "started").write_text("1")
    t0 = time.monotonic()
    while time.monotonic() - t0 < a.sleep:
        time.sleep(0.05)
    # a deterministic result of the arguments: the logistic map, n steps
    x = 0.3
    for _ in range(a.n):
        x = 3.9 * x * (1.0 - x)
    (a.o / "out.txt").write_text(repr(x) + "\\n")
    if a.fail:
        (a.o / "summary.json").write_text(json.dumps({"status": "failed", "failure": {"kind": "blow_up",
                                                      "what": "the fake solver failed on purpose"}}))
        sys.exit(1)
    (a.o / "summary.json").write_text(json.dumps({"status": "completed"}))
''')


@pytest.fixture
def fake(tmp_path: Path) -> Path:
    p = tmp_path / "fake_solver.py"
    p.write_text(FAKE)
    return p


def _jobs(fake: Path, root: Path, ns=(100, 2000, 3000, 40000), **kw) -> list[Job]:
    return [Job(f"n{n}", (sys.executable, str(fake), "--n", str(n), "-o", str(root / f"n{n}")), root / f"n{n}",
                **kw) for n in ns]


def _outputs(root: Path) -> dict[str, str]:
    return {p.parent.name: p.read_text() for p in sorted(root.glob("*/out.txt"))}


def test_two_workers_give_the_sequential_results_and_a_finished_run_is_reused(fake: Path, tmp_path: Path):
    """Yardstick: the out.txt of every job is byte-identical with 1 worker (one after the other) and with 2
    Dask workers; the results come back in the order of the jobs; a second study reruns nothing."""
    seq, par = tmp_path / "seq", tmp_path / "par"
    r1 = run_jobs(_jobs(fake, seq), workers=1)
    r2 = run_jobs(_jobs(fake, par), workers=2)
    assert [r.status for r in r1] == ["done"] * 4, [r.message for r in r1]
    assert [r.status for r in r2] == ["done"] * 4, [r.message for r in r2]
    assert [r.job.name for r in r2] == ["n100", "n2000", "n3000", "n40000"]
    assert _outputs(seq) == _outputs(par) and len(_outputs(seq)) == 4
    assert all(r.returncode == 0 for r in r1 + r2)
    mtimes = {p: p.stat().st_mtime_ns for p in par.glob("*/out.txt")}
    r3 = run_jobs(_jobs(fake, par), workers=2)
    assert [r.status for r in r3] == ["reused"] * 4
    assert {p: p.stat().st_mtime_ns for p in par.glob("*/out.txt")} == mtimes  # not rerun
    assert (par / "n100.log").read_text().startswith("$ ")  # the command's log beside its run directory
    assert (par / "n100" / "threads").read_text() == "1"  # OMP_NUM_THREADS = the job's threads


def test_a_solver_run_by_a_dask_worker_gets_the_studys_environment(fake: Path, tmp_path: Path, monkeypatch):
    """Dask's nanny sets MALLOC_TRIM_THRESHOLD_=65536 (and one BLAS thread) in its workers: a solver started
    by a worker gets the study's own values instead (unset stays unset, a user's value is kept). The trim
    threshold made interFoam at 1 cm cells spend more time in page faults than in its solver."""
    monkeypatch.delenv("MALLOC_TRIM_THRESHOLD_", raising=False)
    monkeypatch.delenv("MKL_NUM_THREADS", raising=False)
    monkeypatch.setenv("OPENBLAS_NUM_THREADS", "3")
    r = run_jobs(_jobs(fake, tmp_path / "par", ns=(100, 200)), workers=2)
    assert [x.status for x in r] == ["done"] * 2, [x.message for x in r]
    for n in (100, 200):
        env = json.loads((tmp_path / "par" / f"n{n}" / "env.json").read_text())
        assert env == {"MALLOC_TRIM_THRESHOLD_": None, "OPENBLAS_NUM_THREADS": "3", "MKL_NUM_THREADS": None}


def test_a_failed_job_is_reported_and_the_others_run(fake: Path, tmp_path: Path):
    """Yardstick: the failing job is 'failed' with its summary.json failure.what and exit status 1; the jobs
    after it still run ('done')."""
    jobs = _jobs(fake, tmp_path / "r", ns=(10, 20, 30))
    bad = Job("bad", (*jobs[0].argv[:2], "--fail", "-o", str(tmp_path / "r" / "bad")), tmp_path / "r" / "bad")
    for workers in (1, 2):
        root = tmp_path / f"w{workers}"
        js = [Job(j.name, tuple(a.replace(str(tmp_path / "r"), str(root)) for a in j.argv), root / j.run_dir.name)
              for j in [jobs[0], bad, jobs[1], jobs[2]]]
        res = run_jobs(js, workers=workers)
        assert [r.status for r in res] == ["done", "failed", "done", "done"]
        assert res[1].returncode == 1 and "failed on purpose" in res[1].message


def test_an_unfinished_run_is_rerun_with_force(fake: Path, tmp_path: Path):
    """Yardstick: a run directory whose summary.json says 'interrupted' is rerun (the fake solver refuses it
    without --force, so 'done' shows --force was appended) and then holds the finished run."""
    (j,) = _jobs(fake, tmp_path, ns=(50,))
    j.run_dir.mkdir()
    (j.run_dir / "summary.json").write_text(json.dumps({"status": "interrupted"}))
    (r,) = run_jobs([j])
    assert r.status == "done", r.message
    assert json.loads((j.run_dir / "summary.json").read_text())["status"] == "completed"


def test_an_interrupted_run_is_resumed_when_the_job_says_how(fake: Path, tmp_path: Path):
    """Yardstick: the fake solver's --resume leaves the marker 'resumed' and keeps what the run had written."""
    (j,) = _jobs(fake, tmp_path, ns=(60,))
    j = Job(j.name, j.argv, j.run_dir, resume=(sys.executable, str(fake), "--resume", str(j.run_dir)))
    j.run_dir.mkdir()
    (j.run_dir / "summary.json").write_text(json.dumps({"status": "interrupted"}))
    (j.run_dir / "probes.csv").write_text("t\n0\n")
    (r,) = run_jobs([j])
    assert r.status == "done", r.message
    assert (j.run_dir / "resumed").is_file() and (j.run_dir / "probes.csv").is_file()
    (j.run_dir / "summary.json").write_text(json.dumps({"status": "failed"}))  # failed: rerun, not resumed
    (r,) = run_jobs([j])
    assert r.status == "done" and not (j.run_dir / "resumed").exists()


def test_bad_jobs_are_refused_before_anything_runs(fake: Path, tmp_path: Path):
    js = _jobs(fake, tmp_path, ns=(1,))
    with pytest.raises(ValueError, match="same run directory"):
        run_jobs(js + js)
    with pytest.raises(ValueError, match="workers"):
        run_jobs(js, workers=0)
    with pytest.raises(ValueError, match="cluster"):
        run_jobs(js, cluster="pbs")  # type: ignore[arg-type]
    assert not js[0].run_dir.exists()


DRIVER = textwrap.dedent('''
    import sys
    from pathlib import Path
    from studies.engine import Job, run_jobs
    if __name__ == "__main__":  # Dask's worker processes import the main module
        fake, root, workers = sys.argv[1], Path(sys.argv[2]), int(sys.argv[3])
        jobs = [Job(f"s{i}", (sys.executable, fake, "--sleep", "120", "-o", str(root / f"s{i}")), root / f"s{i}")
                for i in range(3)]
        res = run_jobs(jobs, workers=workers)
        print("RESULTS", " ".join(r.status for r in res), flush=True)
        sys.exit(130 if any(r.status == "interrupted" for r in res) else 0)
''')


@pytest.mark.parametrize("workers", [1, 2])
def test_ctrl_c_stops_the_workers_and_their_solvers(fake: Path, tmp_path: Path, workers: int):
    """Yardstick: Ctrl-C (SIGINT to the study's process group, as a terminal sends it) ends the study within
    60 s; every solver that had started wrote summary.json status 'interrupted' and is gone; the job not
    started (3 jobs, `workers` at a time) was never started; the study reports them all 'interrupted'."""
    drv = tmp_path / "driver.py"
    drv.write_text(DRIVER)
    root = tmp_path / "runs"
    env = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parent.parent))
    proc = subprocess.Popen([sys.executable, str(drv), str(fake), str(root), str(workers)], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, start_new_session=True, env=env)
    try:
        t0 = time.monotonic()
        while len(list(root.glob("*/started"))) < workers:
            assert proc.poll() is None, proc.stdout.read()
            assert time.monotonic() - t0 < 90, "the jobs did not start"
            time.sleep(0.2)
        time.sleep(0.5)
        os.killpg(proc.pid, signal.SIGINT)
        out, _ = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 130, out
    assert "RESULTS interrupted interrupted interrupted" in out, out
    started = sorted(root.glob("*/started"))
    assert len(started) == workers, out
    for s in started:
        d = s.parent
        assert json.loads((d / "summary.json").read_text())["status"] == "interrupted", out
        pid = int((d / "pid").read_text())
        with pytest.raises(ProcessLookupError):
            os.kill(pid, 0)


def test_slurm_cluster_is_built_with_the_options_without_submitting():
    """No Slurm here: only the job script SLURMCluster would submit is checked (sbatch is never called)."""
    cl = slurm_cluster(threads=2, queue="compute", account="weirlab", walltime="01:30:00", memory="8GB",
                       job_extra_directives=["--constraint=skylake"])
    try:
        s = cl.job_script()
    finally:
        cl.close()
    for want in ("#SBATCH -p compute", "#SBATCH -A weirlab", "#SBATCH -t 01:30:00", "#SBATCH --cpus-per-task=2",
                 "#SBATCH --constraint=skylake", "--nthreads 1", "distributed.cli.dask_worker"):
        assert want in s, s
    assert "--memory-limit 8.00GB" in s or "--memory-limit 7.45GiB" in s, s


def test_a_job_past_its_wall_cap_is_stopped_and_kept(fake: Path, tmp_path: Path):
    """Yardstick: a 120 s job with a 1 s cap ends within 30 s as 'capped', its solver having written
    summary.json status 'interrupted' (the run directory kept); an uncapped job's result carries its CPU time
    (> 0, below its wall time on one thread plus the start of Python)."""
    root = tmp_path / "r"
    j = Job("slow", (sys.executable, str(fake), "--sleep", "120", "-o", str(root / "slow")), root / "slow", cap_s=1.0)
    t0 = time.monotonic()
    (r,) = run_jobs([j])
    assert time.monotonic() - t0 < 30
    assert r.status == "capped" and "wall cap" in r.message, r.message
    assert json.loads((j.run_dir / "summary.json").read_text())["status"] == "interrupted"
    assert (j.run_dir / "started").is_file()
    (r,) = run_jobs(_jobs(fake, root, ns=(200000,)))
    assert r.status == "done" and r.cpu_s is not None and 0.0 < r.cpu_s < r.wall_s + 1.0, r
    with pytest.raises(ValueError, match="cap_s"):
        run_jobs([Job("bad", j.argv, root / "bad", cap_s=0.0)])


def test_a_job_that_does_not_reuse_runs_over_a_finished_run(fake: Path, tmp_path: Path):
    """Yardstick: Job.reuse = False (the sweep judges a run directory itself) reruns a finished run (its
    out.txt is rewritten) where the default reuses it."""
    (j,) = _jobs(fake, tmp_path, ns=(70,))
    assert run_jobs([j])[0].status == "done"
    assert run_jobs([j])[0].status == "reused"
    (j.run_dir / "out.txt").write_text("stale\n")
    again = Job(j.name, (*j.argv, "--force"), j.run_dir, reuse=False)
    (r,) = run_jobs([again])
    assert r.status == "done" and (j.run_dir / "out.txt").read_text() != "stale\n"
