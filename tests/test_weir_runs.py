"""studies.weir_runs: the validation page's SPH runs are independent jobs of studies.engine."""
from __future__ import annotations

import importlib

from studies.engine import JobResult

wr = importlib.import_module("studies.weir_runs")


def test_weir_runs_are_one_engine_job_per_case_and_spacing(monkeypatch):
    """Yardstick: Table 1's cases and the further discharges at each dx become one job each, named as the run
    directory, resumable, with the engine options the command line gave; a failed job gives exit status 1."""
    calls = []

    def fake(jobs, on_result=None, **kw):
        calls.append((jobs, kw))
        res = [JobResult(j, "failed" if j.name.startswith("B1") else "done", 1 if j.name.startswith("B1") else 0)
               for j in jobs]
        for r in res:
            on_result(r)
        return res

    monkeypatch.setattr(wr, "run_jobs", fake)
    rc = wr.main(["--cases", "A2", "B1", "--Q", "0.056", "--dx", "0.04", "0.02", "--jobs", "2"])
    assert rc == 1
    (jobs, kw), = calls
    assert kw == {"workers": 2, "cluster": "local"}
    assert [j.name for j in jobs] == ["A2-dx0.04-trim", "B1-dx0.04-trim", "Q0.056-dx0.04-trim",
                                      "A2-dx0.02-trim", "B1-dx0.02-trim", "Q0.056-dx0.02-trim"]
    for j in jobs:
        assert j.argv[-2:] == ("-o", str(j.run_dir)) and j.run_dir.name == j.name
        assert j.resume[-2:] == ("--resume", str(j.run_dir))
    assert wr.main(["--jobs", "0"]) == 2
    # refined runs: the front end's options and its run names (sph.__main__.run_name)
    calls.clear()
    assert wr.main(["--cases", "A2", "--Q", "--dx", "0.02", "--refine", "1.5", "--refine-depth", "1"]) == 0
    (jobs, _), = calls
    (j,) = jobs
    assert j.name == "A2-dx0.02-trim-refine1.5-depth1"
    assert ("--refine", "1.5", "--refine-depth", "1.0") == j.argv[j.argv.index("--refine"):][:4]
    assert wr.main(["--refine-depth", "1"]) == 2  # a depth without a refinement
