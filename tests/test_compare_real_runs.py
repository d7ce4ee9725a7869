"""compare on the real runs under runs/ (read end to end), skipped with a reason while none exists.

Looks for the smallest completed run of each solver (a summary.json in runs/{sph,foam}/* or
runs/*/{sph,foam}/*, e.g. the sweep's; another
root with COMPARE_RUNS=DIR); reads it, analyses two frames of its window and scores it."""
import json
import math
import os
from pathlib import Path

import numpy as np
import pytest

from compare.analysis import analyse
from compare.readers import RunError, read_run
from compare.scores import score_run

RUNS = Path(os.environ.get("COMPARE_RUNS", Path(__file__).resolve().parents[1] / "runs"))


def _finished(summary: Path) -> bool:
    """A run that ended normally (not 'failed' or 'interrupted'), its summary readable."""
    try:
        return json.loads(summary.read_text()).get("status") not in ("failed", "interrupted")
    except (OSError, ValueError):
        return False


def _smallest(solver_dir: str) -> Path | None:
    cands = [p.parent for pat in (f"{solver_dir}/*/summary.json", f"*/{solver_dir}/*/summary.json")
             for p in RUNS.glob(pat) if _finished(p)]  # runs/sph/NAME, and runs/sweep/sph/NAME
    if not cands:
        return None
    return min(cands, key=lambda p: sum(f.stat().st_size for f in p.rglob("*") if f.is_file()))


@pytest.mark.parametrize("solver_dir,solver", [("sph", "sph"), ("foam", "openfoam")])
def test_a_real_run_reads_end_to_end(solver_dir, solver):
    path = _smallest(solver_dir)
    if path is None:
        pytest.skip(f"no finished {solver} run yet: no {RUNS / solver_dir}/*/summary.json "
                    f"(make run-{solver_dir})")
    try:
        run = read_run(path)
    except RunError as exc:
        if "missing" in str(exc):
            pytest.skip(f"{path}: run still being written ({exc})")
        raise
    assert run.solver == solver
    a = analyse(run, max_frames=2)
    s = score_run(a)
    assert math.isfinite(s.head) and 0.1 < s.head < 1.0, f"{path}: head {s.head} m"
    assert np.isfinite(a.profiles.head).any(), f"{path}: the surface never crosses the gauge"
    assert s.upper is not None and s.upper.coverage > 0.5, f"{path}: upper nappe found on too few stations"
