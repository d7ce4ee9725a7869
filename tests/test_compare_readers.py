"""compare.readers: both solvers' run directories, the window, and errors that name the missing file."""
import json

import numpy as np
import pytest

from compare._synthetic import write_foam_run, write_sph_run
from compare.readers import RunError, detect_solver, read_run


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    d = tmp_path_factory.mktemp("runs")
    return write_sph_run(d / "sph", times=(8.0, 9.0)), write_foam_run(d / "foam", times=(8.0, 9.0), cell=0.05)


def test_reads_an_sph_run(runs):
    r = read_run(runs[0])
    assert r.solver == "sph" and r.resolution == 0.02 and r.h_over_dx == 1.3
    assert r.Q == pytest.approx(0.156)  # from scene.json inlets q [m^2/s] x 0.2 m
    assert list(r.frame_times) == [8.0, 9.0] and len(r.frame_files) == 2
    assert r.probe_t.size == r.probe_head.size == 1001
    p = r.sph_particles(1)
    assert {"velocity", "pressure", "density", "kind"} <= set(p.point_data.keys())
    assert r.steady.settled and r.window() == ((r.steady.window[0], 10.0), "summary.json steady.window")


def test_reads_an_openfoam_run(runs):
    r = read_run(runs[1])
    assert r.solver == "openfoam" and r.resolution == 0.05 and r.Q == 0.156
    assert list(r.frame_times) == [8.0, 9.0]  # time 0 skipped
    m = r.foam_mesh(0)
    assert {"alpha.water", "p_rgh", "U"} <= set(m.cell_data.keys())


def test_solver_from_summary_else_from_files(tmp_path, runs):
    assert detect_solver(runs[0]) == "sph" and detect_solver(runs[1]) == "openfoam"
    r = write_sph_run(tmp_path / "nokey", times=(9.0,), solver_key=False, bounds=(-1.7, -0.3, 0.3, 0.6))
    assert detect_solver(r) == "sph"
    (r / "series.pvd").rename(r / "x.pvd")
    (r / "scene.json").rename(r / "x.json")
    with pytest.raises(RunError, match="neither an SPH run"):
        detect_solver(r)
    (r / "summary.json").write_text(json.dumps({"format": "weirlab-sph-summary/1"}))  # the SPH core's own
    assert detect_solver(r) == "sph"
    (tmp_path / "other").mkdir()
    with pytest.raises(RunError, match="neither an SPH run"):
        detect_solver(tmp_path / "other")
    with pytest.raises(RunError, match="no such run directory"):
        read_run(tmp_path / "absent")
    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / "summary.json").write_text(json.dumps({"solver": "lbm"}))
    with pytest.raises(RunError, match=r"summary.json: solver: expected 'sph' or 'openfoam' \(got 'lbm'\)"):
        read_run(bad)


@pytest.mark.parametrize("missing", ["scene.json", "probes.csv", "series.pvd", "snapshots/particles_000001.vtp"])
def test_incomplete_sph_run_names_the_missing_file(tmp_path, missing):
    r = write_sph_run(tmp_path / "r", times=(8.0, 9.0), bounds=(-1.7, -0.3, 0.3, 0.6))
    (r / missing).unlink()
    with pytest.raises(RunError, match=f"{missing}: missing"):
        read_run(r)


@pytest.mark.parametrize("missing", ["head.csv", "case.foam", "summary.json"])
def test_incomplete_openfoam_run_names_the_missing_file(tmp_path, missing):
    r = write_foam_run(tmp_path / "f", times=(9.0,), cell=0.1)
    (r / missing).unlink()
    with pytest.raises(RunError, match=f"{missing}: missing"):
        read_run(r)


def test_window_override_and_unsettled_fallback(tmp_path, runs):
    r = read_run(runs[1])
    assert r.window((8.5, 9.5)) == ((8.5, 9.5), "--window")
    with pytest.raises(RunError, match="T1 must be > T0"):
        r.window((9.0, 8.0))
    assert list(r.frames_in((8.5, 9.5))) == [1]
    # a frame written at the end of the run, after the last gauge sample, belongs to the settled window
    q = write_foam_run(tmp_path / "late", times=(9.0, 10.02), cell=0.1)
    assert read_run(q).window()[0] == (read_run(q).steady.window[0], 10.02)
    p = write_sph_run(tmp_path / "u", times=(9.0,), bounds=(-1.7, -0.3, 0.3, 0.6))
    s = json.loads((p / "summary.json").read_text())
    s["steady"] = {"settled": False, "t_settled": None, "window": None, "mean": None}
    (p / "summary.json").write_text(json.dumps(s))
    win, source = read_run(p).window()
    assert win == (5.0, 10.0) and source.startswith("NOT SETTLED")


def test_a_row_cut_short_at_the_end_is_ignored(tmp_path):
    p = write_foam_run(tmp_path / "f", times=(9.0,), cell=0.1)
    with open(p / "head.csv", "a") as f:
        f.write("10.01")
    r = read_run(p)
    assert r.probe_t[-1] == 10.0 and np.isfinite(r.probe_head).all()
    with open(p / "head.csv", "a") as f:
        f.write("\n10.02,0.5\n")
    with pytest.raises(RunError, match="head.csv: line 1003: 1 columns"):
        read_run(p)


def test_an_sph_run_killed_before_its_summary_reads_with_a_warning(tmp_path, capsys):
    r = write_sph_run(tmp_path / "r", times=(8.0, 9.0), bounds=(-1.7, -0.3, 0.3, 0.6))
    (r / "summary.json").unlink()
    run = read_run(r)
    assert not run.steady.settled
    assert any("no summary.json" in w for w in run.warnings)
    assert "no summary.json" in capsys.readouterr().err
