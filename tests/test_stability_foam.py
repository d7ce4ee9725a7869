"""The OpenFOAM driver at the edges: extreme time-step limits and discharges on the coarsest mesh,
and interFoam's own failure caught and reported by the driver (python -m foam_cases / foam_cases.run)."""
from __future__ import annotations

import json
import math
import os
import shutil
import stat
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from foam_cases.case import Parameters, read_head, run

REPO = Path(__file__).resolve().parent.parent
pytestmark = [pytest.mark.foam, pytest.mark.skipif(shutil.which("interFoam") is None, reason="no interFoam on PATH")]


def _coarse(**kw) -> Parameters:
    return Parameters.for_cell(0.08, **{"endTime": 1.0, "writeInterval": 0.5, **kw})


@pytest.mark.parametrize("maxCo", [pytest.param(0.2, marks=pytest.mark.slow), 50.0])
def test_courant_limit_from_small_to_far_beyond_one_stays_bounded(tmp_path, maxCo):
    """maxCo = maxAlphaCo = 0.2 and 50 (with maxDeltaT 0.1 s), 1 s on 8 cm cells: interFoam either
    completes with a bounded head (between the floor and the top of the domain, finite) and alpha.water
    in [0, 1] to 1 %, or the driver stops it with a diagnosis. Measured: at 50 the head stays bounded but
    alpha.water reached -0.037 (MULES unbounded): runTimeControl now stops the run there (alphaTol)."""
    p = _coarse(maxCo=maxCo, maxAlphaCo=maxCo, maxDeltaT=0.1)
    s = run(tmp_path / "r", p, case="co", stop_at_steady=False, progress=False)
    if s["status"] == "failed":  # reported: acceptable at the extreme, if it says what, where and when
        f = s["failure"]
        print(f"maxCo {maxCo}: stopped: {f.get('what')}; {f['hint']}")
        assert f["kind"] in ("alpha_unbounded", "non_finite", "solver_error") and f["time"] is not None, f
        assert f["hint"] and (f["kind"] != "alpha_unbounded" or "maxAlphaCo" in f["hint"])
        t, h = read_head(tmp_path / "r")
        assert np.isfinite(h).all()  # what was written stays readable
        return
    assert s["status"] == "ok"
    t, h = read_head(tmp_path / "r")
    assert t.size and np.isfinite(h).all() and (h > -p.P).all() and (h < p.y_top).all()
    steps = sum(1 for line in (tmp_path / "r" / "log.interFoam").read_text().splitlines() if line.startswith("Time ="))
    hl = s["health"]  # the fieldMinMax record of every step
    print(f"maxCo {maxCo}: {steps} time steps for 1 s, last head {h[-1]:.3f} m; max |U| {hl['U_max']:.2f} m/s at "
          f"{hl['U_max_at']}, alpha.water in [{hl['alpha_min']:.3g}, {hl['alpha_max']:.6g}]")
    assert math.isfinite(hl["U_max"]) and hl["U_max"] < 2 * math.sqrt(2 * 9.81 * (p.y_top + p.P))  # < 2x free fall
    assert -0.01 < hl["alpha_min"] and hl["alpha_max"] < 1.01  # MULES keeps alpha bounded


@pytest.mark.parametrize("Q", [0.056, 0.2])
def test_lowest_and_above_highest_discharge_run_and_stay_bounded(tmp_path, Q):
    p = _coarse(Q=Q, endTime=2.0, writeInterval=1.0)
    s = run(tmp_path / "r", p, case="q", stop_at_steady=False, progress=False)
    assert s["status"] == "ok"
    t, h = read_head(tmp_path / "r")
    assert np.isfinite(h).all() and (h > 0).all() and (h < p.y_top).all()


def test_zero_discharge_is_refused_before_meshing(tmp_path):
    out = tmp_path / "q0"
    r = subprocess.run([sys.executable, "-m", "foam_cases", "--Q", "0", "-o", str(out), "--quiet"], cwd=REPO,
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "--Q" in r.stderr and "0" in r.stderr
    assert not out.exists()


@pytest.fixture(scope="module")
def crashed(tmp_path_factory):
    """One weir run whose interFoam dies of SIGFPE after 4 s of wall time (the real solver under `timeout`,
    as `trapFpe` ends a blow-up); both crash tests read it. Returns (CompletedProcess, run directory)."""
    tmp = tmp_path_factory.mktemp("crash")
    real = shutil.which("interFoam")
    fake = tmp / "bin"
    fake.mkdir()
    w = fake / "interFoam"
    w.write_text(f"#!/bin/sh\nexec timeout --preserve-status -s FPE 4 {real} \"$@\"\n")
    w.chmod(w.stat().st_mode | stat.S_IEXEC)
    out = tmp / "crash"
    env = {**os.environ, "PATH": f"{fake}{os.pathsep}{os.environ['PATH']}"}
    r = subprocess.run([sys.executable, "-m", "foam_cases", "--cell", "0.08", "--t-end", "30", "-o", str(out),
                        "--quiet"], cwd=REPO, capture_output=True, text=True, timeout=300, env=env)
    return r, out


def test_an_interfoam_crash_is_caught_and_reported(crashed):
    """interFoam dying of a floating-point exception mid-run (simulated: the real solver killed with
    SIGFPE after a few seconds, as `trapFpe` does on a blow-up): exit non-zero, summary.json status
    'failed', what was written (head.csv, case.foam, the time directories) stays readable."""
    r, out = crashed
    assert r.returncode != 0
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "failed"
    assert "failed" in (r.stdout + r.stderr)
    assert "interFoam failed" in (out / "log.Allrun").read_text()
    t, h = read_head(out)
    assert (out / "head.csv").read_text().startswith("t,head")
    assert t.size == 0 or np.isfinite(h).all()
    assert (out / "case.foam").exists()
    f = s["failure"]  # where and when: the application, time, step, the last max |U| and its cell centre
    print(f"crash: {f}")
    assert f["application"] == "interFoam" and f["time"] > 0 and f["step"] >= 1 and f["courant_max"] is not None
    assert len(f["U_max_last_at"]) == 2 and "maxCo" in f["hint"] and "near (" in f["hint"]


def test_an_interfoam_crash_is_diagnosed_on_stderr(crashed):
    r, _ = crashed
    assert r.returncode != 0
    assert "interFoam" in r.stderr and "log.interFoam" in r.stderr and "(step " in r.stderr, r.stderr
