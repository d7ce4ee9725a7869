"""weirlab.rundir: the one run-directory rule of both solvers. Yardstick: the guarantee of README.md,
"Nothing is deleted that the tools did not write": created fresh, an empty one used, refused otherwise,
and --force replaces only what the tool's own test recognises as its earlier run."""
from __future__ import annotations

import pytest

from weirlab import rundir


def ours(run):
    return (run / "marker").is_file() and {p.name for p in run.iterdir()} <= {"marker", "out.txt"}


def test_fresh_empty_refused_and_replaced(tmp_path):
    run = tmp_path / "a" / "run"
    assert rundir.check(run, False, ours, "SPH") == "create" and not run.exists()
    assert rundir.claim(run, False, ours, "SPH") == "create" and run.is_dir()
    assert rundir.claim(run, False, ours, "SPH") == "empty"
    (run / "marker").write_text("")
    (run / "out.txt").write_text("x")
    with pytest.raises(rundir.RunDirError, match=r"exists; .*--force to replace an earlier SPH run"):
        rundir.claim(run, False, ours, "SPH")
    assert rundir.claim(run, True, ours, "SPH") == "replace" and run.is_dir() and not any(run.iterdir())


def test_force_never_deletes_what_is_not_the_tools(tmp_path):
    run = tmp_path / "run"
    run.mkdir()
    (run / "marker").write_text("")
    (run / "thesis.tex").write_text("mine")
    for tool, article in (("SPH", "an"), ("foam_cases", "a")):
        with pytest.raises(rundir.RunDirError, match=f"is not {article} {tool} run directory"):
            rundir.claim(run, True, ours, tool)
    assert (run / "thesis.tex").read_text() == "mine"
    f = tmp_path / "file"
    f.write_text("x")
    with pytest.raises(rundir.RunDirError):
        rundir.claim(f, True, ours, "SPH")
    assert f.read_text() == "x"


def test_write_atomic_leaves_the_old_file_whole_on_failure(tmp_path):
    p = tmp_path / "summary.json"
    rundir.write_atomic(p, "one")
    assert p.read_text() == "one" and not (tmp_path / "summary.json.tmp").exists()
    with pytest.raises(TypeError):
        rundir.write_atomic(p, None)  # type: ignore[arg-type]
    assert p.read_text() == "one" and not (tmp_path / "summary.json.tmp").exists()
