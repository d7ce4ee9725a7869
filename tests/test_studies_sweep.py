"""studies.sweep: the speed-accuracy sweep's arithmetic (observed order, cost estimates from short runs,
cheapest run per accuracy level), its reuse rule, and its report on synthetic runs (no solver runs here;
the real ladder is `make sweep`)."""
from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from compare._synthetic import write_foam_run, write_sph_run
from studies import sweep
from weirlab.reference import CASES, MEASURED_HEAD, WEIR_EQUATIONS, measured_head

REPO = Path(__file__).resolve().parent.parent
HM = MEASURED_HEAD[0.156]  # [m] measured head at 156 l/s


def test_fit_order_recovers_a_known_law():
    dx = [0.08, 0.06, 0.04, 0.03, 0.02]
    h = [0.56 + 3.0 * d ** 1.5 for d in dx]
    f = sweep.fit_order(dx, h)
    assert f["p"] == pytest.approx(1.5, abs=0.01)
    assert f["h0"] == pytest.approx(0.56, abs=1e-4)
    assert f["C"] == pytest.approx(3.0, rel=0.02)
    assert not f["at_bound"]
    assert sweep.fit_order(dx[:2], h[:2]) is None  # three resolutions needed
    # first order from three points, noise-free
    f1 = sweep.fit_order([0.04, 0.02, 0.01], [0.60, 0.58, 0.57])
    assert f1["p"] == pytest.approx(1.0, abs=0.01) and f1["h0"] == pytest.approx(0.56, abs=1e-3)


def test_loglog_slope_and_cost_exponent():
    assert sweep.loglog_slope([1, 10, 100], [1.0, 0.1, 0.01]) == pytest.approx(-1.0)
    assert sweep.loglog_slope([1], [1]) is None
    pts = [sweep.Point("sph", "trim", r, "measured", core_s=100.0 * (0.08 / r) ** 3) for r in (0.08, 0.04)]
    assert sweep.cost_exponent(pts, "sph") == pytest.approx(3.0)
    assert sweep.predict_core_s(pts, sweep.Rung("sph", "trim", 0.02)) == pytest.approx(800.0 * 8)
    assert sweep.cost_exponent(pts[:1], "foam") == sweep._K_DEFAULT["foam"]  # one rung: the default law
    assert sweep.predict_core_s([], sweep.Rung("foam", "vof", 0.02)) is None


def test_estimate_scales_the_short_run_by_the_reference_work_ratio():
    # reference: work grows linearly to t = 2 s, then twice as fast; settled at 6 s
    t = np.linspace(0.0, 6.0, 601)
    w = np.where(t < 2.0, t, 2.0 + 2.0 * (t - 2.0))
    ref = sweep.Point("sph", "trim", 0.04, "measured", path="ref", t_settled=6.0, core_s=1000.0)
    short = sweep.Point("sph", "trim", 0.02, "short", core_s=120.0 + 10.0, t_reached=1.0)
    e = sweep.estimate_from_short(short, ref, (t, w), overhead_s=10.0)
    assert e.kind == "estimated" and e.t_settled == 6.0
    assert e.estimate["work_ratio"] == pytest.approx(10.0 / 1.0)  # w(6) = 10, w(1) = 1
    assert e.core_s == pytest.approx(10.0 + 120.0 * 10.0)  # the overhead counted once
    assert not e.estimate["lower_bound"]
    # no reference: the steady rule's earliest t_settled at the short run's rate, marked a lower bound
    lb = sweep.estimate_from_short(sweep.Point("foam", "vof", 0.01, "short", core_s=50.0, t_reached=0.5), None,
                                   None, 0.0, t_settle_floor=6.0)
    assert lb.kind == "estimated" and lb.estimate["lower_bound"] and lb.core_s == pytest.approx(600.0)
    # a short run that reached no time gives no estimate
    none = sweep.estimate_from_short(sweep.Point("sph", "full", 0.01, "short", core_s=50.0, t_reached=0.0), ref, (t, w))
    assert none.core_s is None and "no estimate" in none.note


def test_cheapest_picks_the_lowest_cost_within_the_level():
    pts = [sweep.Point("sph", "trim", 0.08, "measured", core_s=10, err_measured=-0.08),
           sweep.Point("sph", "trim", 0.04, "measured", core_s=100, err_measured=-0.03),
           sweep.Point("sph", "trim", 0.02, "estimated", core_s=1000, err_measured=-0.008),
           sweep.Point("sph", "trim", 0.01, "estimated", core_s=9000, err_measured=0.001)]
    assert sweep.cheapest(pts, "err_measured", 0.05).resolution == 0.04
    assert sweep.cheapest(pts, "err_measured", 0.01).resolution == 0.02
    assert sweep.cheapest(pts, "err_measured", 0.0001) is None


def test_paper_point_is_the_papers_run_of_each_case():
    """Yardstick, the paper (Sect. 3.3): dx = 0.01 m, the full domain, "of the order of 24 hours on a 3.33 GHz
    6-core processor"; its head for each case is Table 2's (weirlab.reference), scored like any run."""
    for name, r in CASES.items():
        p = sweep.paper_point(name)
        assert p.core_s == 24 * 3600 * p.threads and p.threads == 6 and p.scene == "full"
        assert p.resolution == 0.01 and p.head == r.head
        hm = measured_head(r.Q)
        assert p.err_measured == pytest.approx((r.head - hm) / hm)
        assert p.err_rehbock == pytest.approx((r.head - WEIR_EQUATIONS[0].head(r.Q)) / WEIR_EQUATIONS[0].head(r.Q))
    assert sweep.cheapest([sweep.paper_point("A2")], "err_measured", 0.02) is not None


def test_ladder_runs_coarse_first_and_every_series():
    o = sweep.Options(sph_dx=(0.04, 0.02, 0.01), foam_cell=(0.04, 0.01))
    rungs = sweep.ladder(o)
    assert [r.resolution for r in rungs] == sorted([r.resolution for r in rungs], reverse=True)
    assert {r.series for r in rungs} == {"SPH trim", "SPH full", "VOF"}
    assert len(rungs) == 3 * 2 + 2


def test_ladder_dispatches_each_resolution_as_one_wave_of_engine_jobs(monkeypatch, tmp_path):
    """Yardstick: the rungs of one resolution go to studies.engine together (with the engine options the
    command line gave), coarse waves first, each job capped at the rung's wall budget and judging its own
    run directory (reuse off: the sweep matched it); the points come back in the ladder's order."""
    import importlib

    from studies.engine import JobResult
    lad = importlib.import_module("studies.sweep.ladder")  # the module (studies.sweep.ladder is the function)

    calls = []

    def fake_run_jobs(jobs, **kw):
        calls.append(([j.name for j in jobs], [j.cap_s for j in jobs], [j.reuse for j in jobs], kw))
        return [JobResult(j, "done", 0, "", 1.0, 1.0) for j in jobs]

    monkeypatch.setattr(lad, "run_jobs", fake_run_jobs)
    monkeypatch.setattr(lad, "_point_of_job",
                        lambda o, r, d, job, res: sweep.Point(r.solver, r.scene, r.resolution, "failed", note="fake"))
    o = sweep.Options(sph_dx=(0.04, 0.02), foam_cell=(0.04, 0.02), reuse=False, runs_dir=tmp_path,
                      engine={"workers": 2, "cluster": "local"}, budget_s=100.0)
    points = lad.run_ladder(o)
    assert [len(names) for names, *_ in calls] == [3, 3]
    assert all(kw == {"workers": 2, "cluster": "local"} for *_, kw in calls)
    assert all(c == 100.0 for _, caps, _, _ in calls for c in caps)  # no prediction: the budget
    assert not any(r for _, _, reuse, _ in calls for r in reuse)
    assert [(p.solver, p.scene, p.resolution) for p in points] == \
        [(r.solver, r.scene, r.resolution) for r in sweep.ladder(o)]


def test_sph_reuse_matches_the_resolved_scene_but_not_another_dx(tmp_path):
    wanted = sweep.sph_wanted("A2", sweep.Rung("sph", "trim", 0.08))
    assert wanted is not None and wanted["numerics"]["dx"] == 0.08
    run = tmp_path / "r"
    run.mkdir()
    got = json.loads(json.dumps(wanted))
    got["name"] = "other-name"
    got["run"]["t_end"] = 12.0  # t_end and until_steady do not change what is computed up to t_settled
    got["run"]["until_steady"] = True
    (run / "scene.json").write_text(json.dumps(got))
    assert sweep.sph_matches(run, wanted)
    got["numerics"]["cfl"] = 0.3
    (run / "scene.json").write_text(json.dumps(got))
    assert not sweep.sph_matches(run, wanted)


def test_foam_reuse_ignores_end_time_only(tmp_path):
    wanted = sweep.foam_wanted("A2", sweep.Rung("foam", "vof", 0.04))
    run = tmp_path / "f"
    run.mkdir()
    (run / "summary.json").write_text(json.dumps({"parameters": {**wanted, "endTime": 12.0}}))
    assert sweep.foam_matches(run, wanted)
    (run / "summary.json").write_text(json.dumps({"parameters": {**wanted, "lc": 0.05}}))
    assert not sweep.foam_matches(run, wanted)


def _sph(path: Path, h: float, dx: float, wall: float) -> Path:
    write_sph_run(path, h=h, dx=dx)
    s = json.loads((path / "summary.json").read_text())
    s.update({"wall_time_s": wall, "threads": 2, "particles": {"boundary": 0, "buffer": 0}})
    (path / "summary.json").write_text(json.dumps(s))
    sc = json.loads((path / "scene.json").read_text())
    sc["name"] = f"A2-dx{dx:g}-trim"
    (path / "scene.json").write_text(json.dumps(sc))
    return path


def _foam(path: Path, h: float, cell: float, wall: float) -> Path:
    write_foam_run(path, h=h, cell=cell)
    s = json.loads((path / "summary.json").read_text())
    s.update({"wall_time_s": wall, "np": 1, "cells": 1000, "status": "ok"})
    (path / "summary.json").write_text(json.dumps(s))
    return path


@pytest.fixture(scope="module")
def synthetic_sweep(tmp_path_factory):
    """Synthetic SPH runs at dx 0.04/0.03/0.02 with heads converging to the measured one, two VOF runs."""
    d = tmp_path_factory.mktemp("sweep")
    runs = [_sph(d / f"sph{dx}", HM - dx, dx, 10.0 * (0.04 / dx) ** 3) for dx in (0.04, 0.03, 0.02)]
    runs += [_foam(d / f"foam{c}", HM - 0.004, c, 30.0 * 0.04 / c) for c in (0.04, 0.02)]
    out = d / "report"
    rc = sweep.main(["--runs", *map(str, runs), "-o", str(out), "--max-frames", "3"])
    assert rc == 0
    return out, json.loads((out / "sweep.json").read_text())


def test_report_records_every_run_measured_with_compare_scores(synthetic_sweep):
    out, data = synthetic_sweep
    for f in ("index.html", "sweep.md", "sweep.png", "sweep.json"):
        assert (out / f).stat().st_size > 0
    pts = data["points"]
    assert len(pts) == 5 and all(p["kind"] == "measured" for p in pts)
    sph = sorted([p for p in pts if p["solver"] == "sph"], key=lambda p: p["resolution"])
    for p in sph:
        h = HM - p["resolution"]
        assert p["head"] == pytest.approx(h, abs=0.003)  # the synthetic gauge record's settled head
        assert p["err_measured"] == pytest.approx((p["head"] - HM) / HM)
        hr = WEIR_EQUATIONS[0].head(0.156)
        assert p["err_rehbock"] == pytest.approx((p["head"] - hr) / hr)
        assert p["upper_rms"] < 0.02 and p["lower_rms"] < 0.02  # the Eq. 1-2 body scores near zero
        assert p["vof_distance"] is not None and p["vof_distance"] < 0.03
        assert p["core_s"] == pytest.approx(2 * 10.0 * (0.04 / p["resolution"]) ** 3)  # wall x threads
    assert data["paper"]["core_s"] == 518_400
    fit = data["fits"]["SPH trim"]["fit"]
    assert fit["p"] == pytest.approx(1.0, abs=0.35)  # the synthetic heads are first order in dx
    md = (out / "sweep.md").read_text()
    assert "518,400" in md and "Cheapest run" in md and "Observed order" in md


def test_estimates_are_marked_in_table_json_and_plot(tmp_path, synthetic_sweep):
    _, data = synthetic_sweep
    pts = [sweep.Point(**{k: v for k, v in p.items() if k in sweep.Point.__dataclass_fields__}) for p in data["points"]]
    est = sweep.Point("sph", "trim", 0.01, "estimated", core_s=80_000.0, t_settled=6.0,
                      estimate={"short_core_s": 90.0, "short_t": 0.01, "work_ratio": 800.0, "reference": "x/sph0.02",
                                "reference_t_settled": 6.0, "lower_bound": False})
    pts.append(est)
    sweep._SWEEP_Q[:] = [0.156]
    fits = sweep.apply_fits(pts)
    assert est.head is not None and est.estimate.get("head_from_fit")  # head from the fitted law, marked
    out = sweep.write_sweep_report(pts, tmp_path / "rep", "A2", fits)
    data2 = json.loads((out / "sweep.json").read_text())
    e = next(p for p in data2["points"] if p["resolution"] == 0.01)
    assert e["kind"] == "estimated" and e["estimate"]["work_ratio"] == 800.0
    md = (out / "sweep.md").read_text()
    row = next(line for line in md.splitlines() if line.startswith("| SPH trim | 0.01 |"))
    assert "ESTIMATE" in row and "80,000" in row
    # the head error the fit gives at dx = 0.01 makes it the cheapest SPH trim run within 2 % (-1.8 %), marked
    one = next(r for r in data2["cheapest"] if r["series"] == "SPH trim" and r["target"] == "head within 2% of measured")
    assert one["cheapest run"] == "dx = 0.01 m" and "ESTIMATE" in one["kind"]


def test_no_run_mode_skips_missing_rungs_and_still_reports(tmp_path):
    rc = sweep.main(["--no-run", "--fresh", "--solvers", "foam", "--foam-cell", "0.08", "--runs-dir",
                     str(tmp_path / "runs"), "-o", str(tmp_path / "rep")])
    assert rc == 0
    data = json.loads((tmp_path / "rep" / "sweep.json").read_text())
    assert [p["kind"] for p in data["points"]] == ["skipped"]


@pytest.mark.parametrize("argv,msg", [
    (["--sph-dx", "0.04,-0.01"], "--sph-dx: every value must be > 0"),
    (["--foam-cell", "abc"], "--foam-cell: a comma-separated list"),
    (["--solvers", "sph,lbm"], "--solvers"),
    (["--budget-s", "0"], "--budget-s: must be > 0"),
    (["--case", "Z9"], "--case"),
])
def test_bad_options_exit_2_naming_the_option(argv, msg, capsys, tmp_path):
    assert sweep.main([*argv, "--no-run", "-o", str(tmp_path / "x")]) == 2
    assert msg in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


def test_help_through_python_m_studies():
    r = subprocess.run([sys.executable, "-m", "studies", "sweep", "--help"], cwd=REPO, capture_output=True, text=True)
    assert r.returncode == 0 and "--budget-s" in r.stdout and "--fresh" in r.stdout
