"""The job engine of the studies: independent solver runs dispatched through Dask distributed.

A study (the rating curve, a sweep) is a list of independent jobs, each one command line that writes one run
directory (``python -m sph weir ... -o RUN``, ``python -m foam_cases ... -o RUN``). ``run_jobs`` runs them:

- ``cluster="local"``: ``workers = 1`` runs them one after the other in this process (no cluster); more
  workers start a ``distributed.LocalCluster`` of that many single-threaded worker processes, one job at a
  time each.
- ``cluster="slurm"``: a ``dask_jobqueue.SLURMCluster``, one Slurm job per worker (``cores`` = the jobs'
  threads), scaled to ``workers``; the keyword options (``queue``, ``account``, ``walltime``, ``memory``,
  ``job_extra_directives``, ...) go to SLURMCluster as they are. The run directories must be on a file system
  that the nodes share.

Guarantees (tests/test_engine.py):
- A job whose run directory holds a finished run (summary.json status steady / completed / ok) is reused, not
  rerun. One holding an interrupted run is continued with ``Job.resume`` where the job has one (the solvers'
  ``--resume RUN``), else rerun, as is any other unfinished run, with ``Job.force`` appended (the solvers'
  ``--force`` replaces only their own earlier run).
- A failed job (non-zero exit status) is reported (its summary.json ``failure.what`` or the last line of its
  log) and does not stop the others.
- SIGINT (Ctrl-C), SIGTERM and SIGHUP stop the study: every running solver gets SIGINT (its front end stops
  the solver and writes summary.json with status ``interrupted``; SIGTERM after ``GRACE_S``, SIGKILL to its
  process group after twice that), jobs not started are not started, the workers are closed, and each job is
  reported (``interrupted``: its run directory is kept; the next study reruns it). A solver whose worker dies
  gets SIGTERM from the kernel (``PR_SET_PDEATHSIG``) and stops the same way.
- A job with a wall cap (``Job.cap_s``) is stopped when it has run that long, as on a signal (SIGINT, the
  solver writes summary.json status ``interrupted``, its run directory is kept): status ``capped``. The sweep
  uses it for its short runs.
- Each result carries the job's CPU seconds (``JobResult.cpu_s``: the solver and its children, all threads),
  measured by the process that ran it (one job at a time per worker).
- The results are those of running the jobs one after the other: each job is its own process with its own
  thread count, and the results come back in the order of ``jobs``. A solver run by a Dask worker gets the
  environment of the process that started the study, not the one Dask's nanny gives its workers
  (``distributed.nanny.pre-spawn-environ``: MALLOC_TRIM_THRESHOLD_=65536 and one BLAS/OpenMP thread). That
  trim threshold makes glibc hand the heap back to the kernel after every free above 64 KiB: interFoam, whose
  fields at 1 cm cells are a few hundred KiB, then spent more time in page faults than in its solver.
"""
from __future__ import annotations

import contextlib
import ctypes
import json
import os
import resource
import signal
import subprocess
import sys
import time
import uuid
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterator, Literal

FINISHED = ("steady", "completed", "ok")  # summary.json statuses of a finished run (SPH; OpenFOAM)
GRACE_S = 60.0  # [s] after SIGINT, a solver gets SIGTERM; after twice that, SIGKILL to its process group
POLL_S = 0.5  # [s] how often a running job checks for a stop

Status = Literal["reused", "done", "failed", "interrupted", "capped"]


@dataclass(frozen=True)
class Job:
    """One run: ``argv`` writes the run directory ``run_dir``; ``threads`` OpenMP threads (OMP_NUM_THREADS and
    the cores a Slurm worker asks for). Output goes to ``log`` (default: ``RUN_DIR.log`` beside it)."""

    name: str
    argv: tuple[str, ...]
    run_dir: Path
    threads: int = 1
    cwd: Path | None = None
    log: Path | None = None
    force: tuple[str, ...] = ("--force",)  # appended when run_dir holds an unfinished run of the solver
    resume: tuple[str, ...] | None = None  # the command instead, when run_dir holds an interrupted run
    cap_s: float | None = None  # [s] wall time after which the job is stopped (status capped); None: no cap
    reuse: bool = True  # False: run even when run_dir holds a finished run (the caller has judged it)

    @property
    def log_path(self) -> Path:
        return self.log if self.log is not None else self.run_dir.parent / (self.run_dir.name + ".log")

    def summary(self) -> dict:
        """run_dir/summary.json ({} when there is none or it does not parse)."""
        try:
            d = json.loads((self.run_dir / "summary.json").read_text())
        except (OSError, ValueError):
            return {}
        return d if isinstance(d, dict) else {}

    def finished(self) -> bool:
        """The run directory holds a finished run that the job reuses."""
        return self.reuse and self.summary().get("status") in FINISHED


@dataclass(frozen=True)
class JobResult:
    job: Job
    status: Status
    returncode: int | None  # the command's exit status (None: reused, or never started)
    message: str = ""
    wall_s: float | None = None  # [s] wall time of the command (None: reused or not started)
    cpu_s: float | None = None  # [s] CPU time of the command and its children (None: reused or not started)


@dataclass
class _Stop:
    """Whether the study was told to stop (a signal in this process)."""

    signum: int | None = None

    def __call__(self) -> bool:
        return self.signum is not None


def _child_setup() -> None:  # runs in the child between fork and exec
    # SIGINT as the solver expects it (a Dask worker process ignores it: see _run_dask), and SIGTERM when the
    # worker running it dies
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    try:
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG = 1
    except OSError:
        pass


def _failure_message(job: Job) -> str:
    f = job.summary().get("failure")
    if isinstance(f, dict) and (f.get("what") or f.get("kind")):
        return f"{f.get('kind', 'failed')}: {f.get('what') or f.get('hint', '')}".strip()
    try:
        lines = [ln for ln in job.log_path.read_text(errors="replace").splitlines() if ln.strip()]
    except OSError:
        lines = []
    return lines[-1].strip() if lines else "no message (see the log)"


def dask_worker_environ() -> dict[str, str | None]:
    """The variables Dask's nanny sets in its worker processes, with this process's own values of them (None:
    not set here): what a job run by a worker restores (``execute(environ=...)``). Call it before starting a
    LocalCluster: its nannies set them in the process that starts them as well."""
    import dask  # noqa: PLC0415
    import distributed  # noqa: F401, PLC0415  (registers the distributed.* configuration)

    keys = set()
    for name in ("distributed.nanny.pre-spawn-environ", "distributed.nanny.environ"):
        keys |= set(dask.config.get(name, None) or {})
    return {k: os.environ.get(k) for k in sorted(keys)}


def execute(job: Job, stop: Callable[[], bool] = lambda: False,
            environ: dict[str, str | None] | None = None) -> JobResult:
    """Run one job here and now (a finished run is reused); ``stop()`` is polled every POLL_S while it runs.
    ``environ``: variables to set (a value) or unset (None) in the solver's environment beside this process's
    (a Dask worker passes the study's own values of what its nanny changed: ``dask_worker_environ``)."""
    if job.finished():
        return JobResult(job, "reused", None, f"{job.run_dir}: finished run ({job.summary().get('status')})")
    if stop():
        return JobResult(job, "interrupted", None, "not started: the study was stopped")
    argv = list(job.argv)
    if job.resume and job.summary().get("status") == "interrupted":
        argv = list(job.resume)
    elif job.run_dir.exists() and any(job.run_dir.iterdir()):
        argv += list(job.force)
    env = dict(os.environ)
    for k, v in (environ or {}).items():
        if v is None:
            env.pop(k, None)
        else:
            env[k] = v
    env["OMP_NUM_THREADS"] = str(job.threads)
    job.log_path.parent.mkdir(parents=True, exist_ok=True)
    ru0 = resource.getrusage(resource.RUSAGE_CHILDREN)  # this process runs one job at a time
    t0 = time.monotonic()
    with open(job.log_path, "w") as log:
        log.write("$ " + " ".join(argv) + "\n")
        log.flush()
        proc = subprocess.Popen(argv, cwd=job.cwd, env=env, stdout=log, stderr=subprocess.STDOUT,
                                stdin=subprocess.DEVNULL, start_new_session=True, preexec_fn=_child_setup)
        t_stop = None
        capped = False
        sent = 0
        try:
            while True:
                try:
                    proc.wait(timeout=POLL_S)
                    break
                except subprocess.TimeoutExpired:
                    pass
                if t_stop is None and job.cap_s is not None and time.monotonic() - t0 > job.cap_s:
                    capped = True
                if t_stop is None and (capped or stop()):
                    t_stop = time.monotonic()
                    _signal(proc, signal.SIGINT, group=False)
                if t_stop is not None:
                    late = time.monotonic() - t_stop
                    if late > 2 * GRACE_S and sent < 2:
                        _signal(proc, signal.SIGKILL, group=True)
                        sent = 2
                    elif late > GRACE_S and sent < 1:
                        _signal(proc, signal.SIGTERM, group=False)
                        sent = 1
        except BaseException:  # KeyboardInterrupt in a serial study: the solver stops too
            _signal(proc, signal.SIGINT, group=False)
            try:
                proc.wait(timeout=2 * GRACE_S)
            except subprocess.TimeoutExpired:
                _signal(proc, signal.SIGKILL, group=True)
                proc.wait()
            raise
    wall = time.monotonic() - t0
    ru1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (ru1.ru_utime - ru0.ru_utime) + (ru1.ru_stime - ru0.ru_stime)
    rc = proc.returncode
    if capped:
        return JobResult(job, "capped", rc, f"stopped at its wall cap of {job.cap_s:g} s; {job.run_dir} kept",
                         wall, cpu)
    if t_stop is not None or (rc is not None and rc in (128 + signal.SIGINT, 128 + signal.SIGTERM, -signal.SIGINT,
                                                         -signal.SIGTERM) and stop()):
        return JobResult(job, "interrupted", rc, f"stopped (exit status {rc}); {job.run_dir} kept", wall, cpu)
    if rc == 0:
        return JobResult(job, "done", rc, f"{job.run_dir}: {job.summary().get('status', 'no summary.json')}", wall,
                         cpu)
    return JobResult(job, "failed", rc, _failure_message(job), wall, cpu)


def _signal(proc: subprocess.Popen, sig: int, group: bool) -> None:
    with contextlib.suppress(ProcessLookupError, PermissionError):
        if group:
            os.killpg(proc.pid, sig)
        else:
            os.kill(proc.pid, sig)


@contextlib.contextmanager
def _stop_on_signals(stop: _Stop) -> Iterator[None]:
    """SIGINT, SIGTERM, SIGHUP set ``stop`` (the main thread only; elsewhere nothing is installed)."""
    import threading  # noqa: PLC0415

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    sigs = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)

    def handler(signum, frame):  # noqa: ARG001
        if stop.signum is None:
            stop.signum = signum
            print(f"studies: {signal.Signals(signum).name}: stopping the running jobs (they write their "
                  "summary.json) and starting no more", file=sys.stderr, flush=True)

    old = {s: signal.signal(s, handler) for s in sigs}
    try:
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h)


def _check(jobs: list[Job]) -> None:
    seen: dict[Path, str] = {}
    for j in jobs:
        if not j.argv:
            raise ValueError(f"job {j.name}: empty command")
        if j.threads < 1:
            raise ValueError(f"job {j.name}: threads must be >= 1 (got {j.threads})")
        if j.cap_s is not None and not j.cap_s > 0:
            raise ValueError(f"job {j.name}: cap_s must be > 0 [s] (got {j.cap_s})")
        r = Path(j.run_dir).resolve()
        if r in seen:
            raise ValueError(f"jobs {seen[r]} and {j.name} write the same run directory {j.run_dir}")
        seen[r] = j.name


def slurm_cluster(threads: int = 1, **options):
    """A dask_jobqueue.SLURMCluster of single-process workers with ``threads`` cores each (one job at a time),
    the options as SLURMCluster takes them (queue, account, walltime, memory, job_extra_directives, ...).
    Constructing it submits nothing; ``scale(jobs=N)`` does."""
    from dask_jobqueue import SLURMCluster  # noqa: PLC0415

    opts = dict(cores=threads, processes=1, memory="4GB", walltime="02:00:00",
                scheduler_options={"dashboard_address": ":0"})
    opts.update(options)
    # a worker runs one job at a time whatever its cores: the job itself uses them (OMP_NUM_THREADS)
    opts.setdefault("worker_extra_args", [])
    opts["worker_extra_args"] = list(opts["worker_extra_args"]) + ["--nthreads", "1"]
    return SLURMCluster(**opts)


def add_cli_options(ap, what: str = "runs") -> None:
    """The engine's options of a study's command line (--jobs, --cluster and the Slurm worker options); read
    them back with ``cli_options``."""
    ap.add_argument("--jobs", type=int, default=1, metavar="N",
                    help=f"{what} at a time (Dask workers; default 1: one after the other, no cluster)")
    ap.add_argument("--cluster", choices=("local", "slurm"), default="local",
                    help="local: a LocalCluster of --jobs single-threaded workers; slurm: a SLURMCluster of "
                         "--jobs Slurm jobs (dask_jobqueue)")
    ap.add_argument("--queue", help="Slurm partition (SLURMCluster queue)")
    ap.add_argument("--account", help="Slurm account (SLURMCluster account)")
    ap.add_argument("--walltime", default="02:00:00", help="Slurm time limit of each worker job (default %(default)s)")
    ap.add_argument("--memory", default="4GB", help="memory of each Slurm worker job (default %(default)s)")
    ap.add_argument("--sbatch", action="append", default=[], metavar="DIRECTIVE",
                    help="an extra #SBATCH directive, e.g. --sbatch=--constraint=skylake (repeatable)")


def cli_options(a) -> dict:
    """``run_jobs`` keywords (workers, cluster and the SLURMCluster options) from the options of
    ``add_cli_options``; ValueError names a bad one."""
    if a.jobs < 1:
        raise ValueError(f"--jobs: must be >= 1 (got {a.jobs})")
    o: dict = {"workers": a.jobs, "cluster": a.cluster}
    if a.cluster == "slurm":
        o.update(walltime=a.walltime, memory=a.memory)
        if a.queue:
            o["queue"] = a.queue
        if a.account:
            o["account"] = a.account
        if a.sbatch:
            o["job_extra_directives"] = list(a.sbatch)
    return o


def _remote(job: Job, event_name: str, environ: dict[str, str | None] | None = None) -> JobResult:
    """What a Dask worker runs: the job, with the study's environment (``environ``), stopped when the study's
    Event is set."""
    from distributed import Event  # noqa: PLC0415

    ev = Event(event_name)
    last = [0.0, False]

    def stop() -> bool:
        now = time.monotonic()
        if not last[1] and now - last[0] >= 1.0:  # ask the scheduler at most once a second
            last[0] = now
            with contextlib.suppress(Exception):
                last[1] = bool(ev.is_set())
        return last[1]

    return execute(job, stop, environ)


def run_jobs(jobs: list[Job], workers: int = 1, cluster: Literal["local", "slurm"] = "local",
             on_result: Callable[[JobResult], None] | None = None, **cluster_options) -> list[JobResult]:
    """Run the jobs (a finished run is reused), at most ``workers`` at a time, and return one JobResult per
    job in the order of ``jobs``. ``on_result`` is called as each job ends. A signal stops them (see the
    module's docstring); the results then say ``interrupted`` for the jobs stopped or never started."""
    jobs = list(jobs)
    _check(jobs)
    if workers < 1:
        raise ValueError(f"workers must be >= 1 (got {workers})")
    if cluster not in ("local", "slurm"):
        raise ValueError(f"cluster must be 'local' or 'slurm' (got {cluster!r})")
    stop = _Stop()
    results: dict[int, JobResult] = {}

    def done(i: int, r: JobResult) -> None:
        results[i] = r
        if on_result:
            on_result(r)

    # finished runs are reused without asking a worker
    todo = []
    for i, j in enumerate(jobs):
        if j.finished():
            done(i, execute(j))
        else:
            todo.append(i)
    with _stop_on_signals(stop):
        if todo and cluster == "local" and (workers == 1 or len(todo) == 1):
            for i in todo:
                done(i, execute(jobs[i], stop))
        elif todo:
            _run_dask(jobs, todo, workers, cluster, cluster_options, stop, done)
    return [results.get(i) or JobResult(j, "interrupted", None, "not started: the study was stopped")
            for i, j in enumerate(jobs)]


def _run_dask(jobs: list[Job], todo: list[int], workers: int, cluster: str, options: dict, stop: _Stop,
              done: Callable[[int, JobResult], None]) -> None:
    from distributed import Client, Event, LocalCluster  # noqa: PLC0415

    threads = max(jobs[i].threads for i in todo)
    environ = dask_worker_environ()  # before a LocalCluster's nannies set them in this process too
    # the worker processes are started with SIGINT ignored (inherited through exec): Ctrl-C at a terminal goes
    # to the whole foreground process group, and it is this process that stops the jobs, through the Event
    old = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        if cluster == "local":
            opts = dict(n_workers=min(workers, len(todo)), threads_per_worker=1, processes=True,
                        dashboard_address=":0")  # any free port: several studies may run at once
            opts.update(options)
            cl = LocalCluster(**opts)
        else:
            cl = slurm_cluster(threads=threads, **options)
            cl.scale(jobs=workers)
    finally:
        signal.signal(signal.SIGINT, old)
    event_name = f"weirlab-stop-{uuid.uuid4().hex}"
    try:
        with Client(cl) as client:
            ev = Event(event_name, client=client)
            futs = {client.submit(_remote, jobs[i], event_name, environ, key=f"job-{i}-{uuid.uuid4().hex[:8]}",
                                  pure=False, retries=0): i for i in todo}
            pending = set(futs)
            stopping = None
            while pending:
                if stop() and stopping is None:
                    stopping = time.monotonic()  # running jobs stop, jobs not started return at once (execute)
                    ev.set()
                if stopping is not None and time.monotonic() - stopping > 2 * GRACE_S + 30:
                    for f in pending:  # a worker that does not answer: closing it stops its solver (PDEATHSIG)
                        done(futs[f], JobResult(jobs[futs[f]], "interrupted", None, "its worker did not answer"))
                    break
                for f in [f for f in pending if f.done()]:
                    pending.discard(f)
                    done(futs[f], _future_result(f, jobs[futs[f]], stop))
                if pending:
                    time.sleep(0.2)
    finally:
        with contextlib.suppress(Exception):
            cl.close()


def _future_result(f, job: Job, stop: _Stop) -> JobResult:
    try:
        return f.result()
    except Exception as exc:  # the worker died, or the task raised
        if stop():
            return JobResult(job, "interrupted", None, f"stopped with its worker ({type(exc).__name__})")
        return JobResult(job, "failed", None, f"the worker failed: {type(exc).__name__}: {exc}")
