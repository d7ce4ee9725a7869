"""python -m compare: in-process (main) and as a subprocess; the report files; errors."""
import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from compare._synthetic import write_foam_run, write_sph_run
from compare.cli import main

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    d = tmp_path_factory.mktemp("cli")
    return (write_sph_run(d / "sph-A", dx=0.04, times=(8.0, 9.0)),
            write_foam_run(d / "foam-A", cell=0.04, times=(8.0, 9.0)))


def test_main_writes_the_report(runs, tmp_path, capsys):
    out = tmp_path / "rep"
    assert main([str(runs[0]), str(runs[1]), "-o", str(out)]) == 0
    assert "wrote" in capsys.readouterr().out
    names = {p.name for p in out.iterdir()}
    assert {"index.html", "report.md", "scores.json", "profiles.png", "profiles_measured.png", "heads.png"} <= names
    assert any(n.startswith("pressure_sph_") for n in names) and any(n.startswith("fields_vof_") for n in names)
    page = (out / "index.html").read_text()
    srcs = re.findall(r'<img src="([^"]*)"', page)
    assert srcs and all(s.startswith("data:image/png;base64,") for s in srcs)  # one self-contained file
    md = (out / "report.md").read_text()
    for png in re.findall(r"!\[[^]]*\]\(([^)]+)\)", md):
        assert (out / png).is_file()
    data = json.loads((out / "scores.json").read_text())
    assert [r["solver"] for r in data["runs"]] == ["sph", "openfoam"]
    assert data["pairs"][0]["a"] == "sph-A" and data["pairs"][0]["b"] == "foam-A"
    for r in data["runs"]:
        assert r["head"] == pytest.approx(0.5, abs=1e-4)
        assert r["window_source"] == "summary.json steady.window"
        assert r["upper"]["rms"] < 0.02 and r["lower"]["rms"] < 0.03
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temporary left behind


def test_window_override_and_replacing_a_report(runs, tmp_path):
    out = tmp_path / "rep"
    out.mkdir()
    (out / "index.html").write_text("old")
    (out / "stale.png").write_text("old")  # an earlier report: replaced as a whole
    assert main([str(runs[1]), "-o", str(out), "--window", "8.5", "9.5"]) == 0
    assert not (out / "stale.png").exists()
    r = json.loads((out / "scores.json").read_text())["runs"][0]
    assert r["window"] == [8.5, 9.5] and r["window_source"] == "--window" and r["n_frames"] == 1


def test_errors_name_the_missing_file_and_write_nothing(runs, tmp_path, capsys):
    out = tmp_path / "rep"
    assert main([str(tmp_path / "nowhere"), "-o", str(out)]) == 1
    assert "nowhere: no such run directory" in capsys.readouterr().err
    assert main([str(runs[0]), "-o", str(out), "--window", "20", "30"]) == 1
    assert "no frame in the window 20..30 s" in capsys.readouterr().err
    assert not out.exists()
    for cmd in ("sweep", "weir-runs"):  # they run the solvers: studies, the layer above compare
        assert main([cmd]) == 2
        assert f"python -m studies {cmd}" in capsys.readouterr().err


def test_help_and_subprocess(runs, tmp_path):
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    h = subprocess.run([sys.executable, "-m", "compare", "--help"], capture_output=True, text=True, env=env)
    assert h.returncode == 0 and "--window" in h.stdout and "RUN" in h.stdout
    out = tmp_path / "sub"
    p = subprocess.run([sys.executable, "-m", "compare", str(runs[1]), "-o", str(out), "--max-frames", "1"],
                       capture_output=True, text=True, env=env)
    assert p.returncode == 0, p.stderr
    assert (out / "index.html").is_file() and "foam-A: h = 0.5000 m" in p.stdout
    bad = subprocess.run([sys.executable, "-m", "compare", str(runs[1] / "nope")], capture_output=True,
                         text=True, env=env)
    assert bad.returncode == 1 and "nope: no such run directory" in bad.stderr


def test_an_unmeasured_discharge_scores_against_the_weir_equations_only(tmp_path):
    run = write_sph_run(tmp_path / "q56", h=0.29, dx=0.04, Q=0.056, times=(9.0,), bounds=(-1.7, -0.8, 0.8, 0.5))
    out = tmp_path / "rep"
    assert main([str(run), "-o", str(out)]) == 0
    assert not (out / "profiles_measured.png").exists()
    r = json.loads((out / "scores.json").read_text())["runs"][0]
    assert [x["kind"] for x in r["head_refs"]] == ["weir equation"] * 3 + ["weir band"]
    assert r["head_refs"][0]["head"] == pytest.approx(0.2862, abs=1e-4)  # Rehbock 1929 at 56 l/s, P = 2.8 m
    lo, hi = r["head_refs"][3]["band"]
    assert lo == pytest.approx(0.2860, abs=1e-4) and hi == pytest.approx(0.2882, abs=1e-4)  # SIA, K-C
    assert r["upper_measured"] is None
    assert len(r["profile"]["upper_mean"]) == len(r["profile"]["x"])


def test_the_report_lists_each_runs_health(runs, tmp_path):
    """The core's health record (sph/SCENE.md "Health checks") and the VOF mass balance reach the report:
    status, peaks, and the solver's warnings, verbatim."""
    import shutil

    sph = tmp_path / "sph-warned"
    shutil.copytree(runs[0], sph)
    s = json.loads((sph / "summary.json").read_text())
    s["health"] = {"rho_err_max": 0.25, "t_rho_err_max": 1.0, "mach_max": 0.31, "t_mach_max": 1.0,
                   "energy_check": False, "energy_check_off": "open", "warnings": ["density error 0.25 > 0.2"]}
    s["particles"] = {"lost": 0, "crossed_wall": 0}
    (sph / "summary.json").write_text(json.dumps(s))
    foam = tmp_path / "foam-A"
    shutil.copytree(runs[1], foam)
    f = json.loads((foam / "summary.json").read_text())
    f["mass_balance"] = {"error_with_storage": -4.3e-7}
    f["health"] = {"U_max": 9.06, "U_max_at": [1.05, -2.72], "t_U_max": 0.8, "alpha_min": -5.5e-6, "alpha_max": 1.0000068}
    (foam / "summary.json").write_text(json.dumps(f))
    out = tmp_path / "rep"
    assert main([str(sph), str(foam), "-o", str(out)]) == 0
    md = (out / "report.md").read_text()
    table = md[md.index("## Run health"):]
    row = next(ln for ln in table.splitlines() if ln.startswith("| sph-warned"))
    assert "max rho_err 25.00 %" in row and "max Mach 0.310" in row and "density error 0.25 > 0.2" in row
    assert "energy off (open scene)" in row
    vof = next(ln for ln in table.splitlines() if ln.startswith("| foam-A"))
    assert "-0.0000 %" in vof and r"max \|U\| 9.06 m/s" in vof and "alpha.water in [-5.5e-06, 1.00001]" in vof
    assert "Run health" in (out / "index.html").read_text()


def test_the_report_links_the_sweep_page_beside_it(runs, tmp_path):
    out = tmp_path / "reports" / "default"
    assert main([str(runs[0]), str(runs[1]), "-o", str(out)]) == 0
    assert "`make sweep` writes it" in (out / "report.md").read_text()
    sweep = tmp_path / "reports" / "sweep"
    sweep.mkdir()
    (sweep / "index.html").write_text("<html></html>")
    assert main([str(runs[0]), str(runs[1]), "-o", str(out)]) == 0
    assert "[../sweep/index.html](../sweep/index.html)" in (out / "report.md").read_text()
    assert '<a href="../sweep/index.html">' in (out / "index.html").read_text()
