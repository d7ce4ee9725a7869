"""studies.rating: the points of the rating curve, the reuse of runs by their resolved parameters, the page.

Runs are synthetic (compare._synthetic) with the resolved parameters of the real ones put in (the SPH
scene.json that `python -m sph weir` would write, the VOF summary.json parameters), at the heads the weir
equations give, so every number of the page has a known value.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from compare._synthetic import write_foam_run, write_sph_run
from weirlab.reference import G, WEIR_EQUATIONS, weir_band
from studies import rating

REHBOCK = WEIR_EQUATIONS[0]


def test_cd_of_the_rehbock_head_is_rehbocks_cd():
    """Yardstick: Rehbock 1929, Cd = 0.611 + 0.08 h/P with Q = (2/3) Cd b sqrt(2 g) h^1.5 (b = 0.2 m): the Cd
    of a run at Rehbock's head is that Cd, to 1e-9."""
    for Q, P in ((0.056, 2.0), (0.156, 2.8), (0.2, 2.0)):
        h = REHBOCK.head(Q, P)
        assert rating.cd_of(Q, h) == pytest.approx(0.611 + 0.08 * h / P, rel=1e-9)
        assert rating.cd_equations(h, P)["Rehbock 1929"] == pytest.approx(0.611 + 0.08 * h / P, rel=1e-9)
    # Kindsvater-Carter's +1 mm folded in: Cd_eff = (0.602 + 0.075 h/P) ((h + 0.001) / h)^1.5
    h, P = 0.5, 2.8
    assert rating.cd_equations(h, P)["Kindsvater-Carter"] == pytest.approx(
        (0.602 + 0.075 * h / P) * ((h + 0.001) / h) ** 1.5, rel=1e-12)
    assert rating.cd_of(0.156, 0.565) == pytest.approx(0.156 / ((2 / 3) * 0.2 * math.sqrt(2 * G) * 0.565 ** 1.5))


def test_start_depth_is_table_1_or_the_weir_equations_plus_a_margin():
    assert rating.start_of(0.156) == ("A2", 3.0)
    assert rating.start_of(0.111) == ("B2", 3.0)
    assert rating.start_of(0.089) == ("B1", 2.8)
    case, z = rating.start_of(0.2)
    assert case is None and z == pytest.approx(weir_band(0.2, 2.8)[1] + 2.8 + 0.05, abs=5e-4)
    assert rating.sph_name(0.2, 0.04, "trim") == f"Q0.2-z{z:g}-dx0.04-trim"
    assert rating.foam_name(0.056, 0.04).startswith("Q56-z3.1")


def _sph_run(path: Path, Q: float, dx: float, h: float, status: str = "steady") -> Path:
    write_sph_run(path, h=h, dx=0.04, Q=Q, times=(8.0, 10.0), t_end=10.0)
    scene = rating.sph_wanted(Q, dx, "trim")
    scene["name"] = path.name
    (path / "scene.json").write_text(json.dumps(scene))
    s = json.loads((path / "summary.json").read_text())
    s.update(status=status, Q=Q, cpu_time_s=12.0)
    (path / "summary.json").write_text(json.dumps(s))
    return path


def _foam_run(path: Path, Q: float, cell: float, h: float) -> Path:
    write_foam_run(path, h=h, cell=0.04, Q=Q, times=(8.0, 10.0), t_end=10.0)
    s = json.loads((path / "summary.json").read_text())
    p = rating.foam_wanted(Q, cell)
    p["endTime"] = 12.5  # ignored by the match, as writeInterval and nProcs
    s.update(status="ok", parameters=p, wall_time_s=20.0, np=1)
    (path / "summary.json").write_text(json.dumps(s))
    return path


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> Path:
    """Finished runs under odd names: SPH at 89 and 156 l/s (trimmed, P = 2.0 m), VOF at the same (P = 2.8 m),
    each at its model's Rehbock head."""
    d = tmp_path_factory.mktemp("runs")
    for Q in (0.089, 0.156):
        _sph_run(d / "sph" / f"mine-{Q}", Q, 0.04, REHBOCK.head(Q, 2.0))
        _foam_run(d / "foam" / f"other-{Q}", Q, 0.04, REHBOCK.head(Q, 2.8))
    return d


def test_runs_are_matched_by_their_resolved_parameters_not_by_name(runs, tmp_path):
    """A finished run with the wanted scene / parameters is reused under any name; another dx, cell or Q is
    not; a finished run of other parameters at the default name is never replaced (the new run gets -rating)."""
    sph = runs / "sph" / "mine-0.089"
    assert rating.sph_matches(sph, rating.sph_wanted(0.089, 0.04, "trim"))
    assert not rating.sph_matches(sph, rating.sph_wanted(0.089, 0.03, "trim"))
    assert not rating.sph_matches(sph, rating.sph_wanted(0.111, 0.04, "trim"))
    foam = runs / "foam" / "other-0.089"
    assert rating.foam_matches(foam, rating.foam_wanted(0.089, 0.04))
    assert not rating.foam_matches(foam, rating.foam_wanted(0.089, 0.02))
    assert not rating.foam_matches(foam, rating.foam_wanted(0.156, 0.04))

    new = tmp_path / "new"
    plans = rating.plan([0.089, 0.111], ["sph", "vof"], 0.04, "trim", 0.04, [runs], new, 1)
    got = {(p.solver, p.Q): p for p in plans}
    assert got["sph", 0.089].reused and got["sph", 0.089].run == sph
    assert got["vof", 0.089].reused and got["vof", 0.089].run == foam
    assert not got["sph", 0.111].reused and got["sph", 0.111].run == new / "sph" / "B2-dx0.04-trim"
    assert got["sph", 0.111].job.argv[-2:] == ("-o", str(new / "sph" / "B2-dx0.04-trim"))
    assert "--case" in got["sph", 0.111].job.argv and "B2" in got["sph", 0.111].job.argv
    assert got["vof", 0.111].run == new / "foam" / "B2-cell0.04"
    # a finished run of other parameters (dx 0.04 wanted, the one there was made at 0.05) at the default name
    _sph_run(new / "sph" / "B2-dx0.04-trim", 0.111, 0.05, 0.45)
    plans = rating.plan([0.111], ["sph"], 0.04, "trim", 0.04, [runs], new, 1)
    assert plans[0].run == new / "sph" / "B2-dx0.04-trim-rating" and not plans[0].reused


def test_the_page_has_every_number(runs, tmp_path, capsys):
    """Yardstick: runs at their model's Rehbock head are inside the weir-equation band at their own P (0 %),
    their Cd is Rehbock's at their h/P (to 0.2 %: the synthetic gauge record approaches h exponentially), the
    P read from each run is 2.0 m (trimmed SPH) and 2.8 m (VOF); the measured heads are beside."""
    out = tmp_path / "reports" / "rating"
    rc = rating.main(["--Q", "0.156", "0.089", "--runs", str(runs), "--new-runs", str(tmp_path / "none"),
                      "-o", str(out)])
    assert rc == 0, capsys.readouterr().err
    assert sorted(p.name for p in out.iterdir()) == sorted(rating.PAGE_FILES)
    data = json.loads((out / "rating.json").read_text())
    pts = {(p["solver"], p["Q"]): p for p in data["points"]}
    assert len(pts) == 4 and all(p["status"] == "reused" for p in pts.values())
    for (solver, Q), p in pts.items():
        P = 2.0 if solver == "sph" else 2.8
        assert p["P"] == pytest.approx(P)
        assert p["head"] == pytest.approx(REHBOCK.head(Q, P), rel=2e-3)
        assert p["cd"] == pytest.approx(0.611 + 0.08 * p["head"] / P, rel=2e-3)
        assert p["cd_rehbock"] == pytest.approx(0.611 + 0.08 * p["head"] / P, rel=1e-9)
        assert abs(p["vs_band"]) < 2e-3
        assert p["measured"] == {0.156: 0.565, 0.089: 0.406}[Q]
    md = (out / "rating.md").read_text()
    assert "| 156 | SPH | 0.04 | 2 | reused |" in md and "| 89 | VOF | 0.04 | 2.8 | reused |" in md
    assert "4-6 % above every weir equation" in md
    # SPH against VOF: each at its own model's Rehbock head, so they differ by Rehbock's P effect
    pair = next(line for line in md.split("## SPH against VOF")[1].splitlines() if line.startswith("| 156 |"))
    d = (REHBOCK.head(0.156, 2.0) - REHBOCK.head(0.156, 2.8)) / REHBOCK.head(0.156, 2.8)
    assert f"{100 * d:+.1f} %" in pair.split("|")[4], pair
    summary = md.split("## Summary")[1].split("## Every run")[0]
    assert "SPH: settled heads at 2 of 2 discharges" in summary and summary.count("of its band: yes") == 2
    assert "SPH against VOF at 2 of 2 discharges" in summary and "within 1 %: yes" in summary
    html = (out / "index.html").read_text()
    assert "SPH against VOF" in html and "<h2>Summary</h2>" in html
    assert html.count("data:image/png;base64,") == 2
    # a second page replaces the first; a directory of other files is refused
    assert rating.main(["--Q", "0.156", "--runs", str(runs), "--new-runs", str(tmp_path / "none"), "-o", str(out)]) == 0
    assert len(json.loads((out / "rating.json").read_text())["points"]) == 2
    other = tmp_path / "mine"
    other.mkdir()
    (other / "notes.txt").write_text("keep")
    assert rating.main(["--Q", "0.156", "--runs", str(runs), "--new-runs", str(tmp_path / "none"),
                        "-o", str(other)]) == 2
    assert (other / "notes.txt").read_text() == "keep"


def test_check_says_what_would_run_and_bad_options_stop_at_input(runs, tmp_path, capsys):
    new = tmp_path / "new"
    assert rating.main(["--Q", "0.156", "0.2", "--solvers", "sph", "--runs", str(runs), "--new-runs", str(new),
                        "--check"]) == 0
    out = capsys.readouterr().out
    assert f"SPH 156 l/s: reuse {runs / 'sph' / 'mine-0.156'}" in out
    assert "SPH 200 l/s: run -> " in out and "Q0.2-z3.517-dx0.04-trim" in out
    assert not new.exists()
    for bad, key in ((["--Q", "-0.1"], "--Q"), (["--Q", "nan"], "--Q"), (["--dx", "0"], "--dx"),
                     (["--jobs", "0"], "--jobs"), (["--Q", "0.1", "0.1"], "--Q")):
        assert rating.main([*bad, "--runs", str(runs), "--check"]) == 2
        assert f"studies.rating: {key}:" in capsys.readouterr().err
