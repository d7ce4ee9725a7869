"""sph.weir: the weir scene from meshes/weir.geo (physical groups, -setnumber overrides) and its open
boundaries in a short run of the core (inflow flux, outflow removal)."""
from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from sph import scene as S
from sph import weir as W
from weirlab.reference import CASES, measured_head
from weirlab.settle import RULE

REPO = Path(__file__).resolve().parent.parent
GEO = REPO / "meshes" / "weir.geo"
SCENE = REPO / "sph" / "scenes" / "weir.toml"
CORE = Path(os.environ.get("SPH_CORE", REPO / "build" / "sph"))


def _resolve(*overrides: str) -> dict:
    return S.resolve(S.load(SCENE, list(overrides)), SCENE)


def test_geometry_from_physical_groups():
    g = W.read_geo(GEO)
    P, L, t = g.params["P"], g.params["L_res"], g.params["t_plate"]
    assert set(W.GROUPS) <= set(g.curves)
    (floor,) = g.curves["walls"]
    assert floor == ((-L, -P), (0.0, -P))  # the reservoir floor, downstream: water above (on the left)
    plate = W._chain(g.curves["weir"])[0]
    assert plate == [(0.0, -P), (0.0, 0.0), (t, 0.0), (t, g.params["y_down"])]
    (inlet,) = g.curves["inlet"]
    assert inlet[0][0] == inlet[1][0] == -L
    (outlet,) = g.curves["outlet"]
    assert outlet[0][1] == outlet[1][1] == g.params["y_down"] == -P  # the default: the full fall


def test_full_domain_scene_is_built_from_the_groups():
    r = _resolve('weir.domain="full"', 'numerics.preset="paper"')
    g = W.read_geo(GEO)
    P, L, t = g.params["P"], g.params["L_res"], g.params["t_plate"]
    (wall,) = [w for w in r["walls"] if w["name"] == "walls+weir"]
    assert wall["polyline"][0][0] < -L and wall["polyline"][0][1] == -P  # under the inflow buffer
    assert wall["polyline"][1:] == [[0.0, -P], [0.0, 0.0], [t, 0.0], [t, -P]]  # paper preset: both faces
    (inl,) = r["inlets"]
    # the inflow spans the domain's height in whole spacings and feeds the water column below the level
    dx = r["numerics"]["dx"]
    top = inl["p1"][1]
    assert inl["p0"] == [-L, -P] and inl["p1"][0] == -L and inl["normal"] == [1.0, 0.0]
    assert g.params["y_top"] - dx < top <= g.params["y_top"] and (top + P) / dx == pytest.approx(round((top + P) / dx))
    assert inl["follow_level"] is True and inl["free_surface"] == pytest.approx(3.0 - P)  # the initial level
    assert inl["q"] == pytest.approx(0.156 / g.params["width"])  # A2: q = Q / 0.2 m
    caps = [w for w in r["walls"] if w["name"] == "inlet_cap"]
    assert all(c["polyline"] == [[-L, g.params["y_top"]], [-L, top]] for c in caps)  # what the segment leaves
    (out,) = r["outlets"]
    x_down = S.load(SCENE)["weir"]["full"]["geo"]["x_down"]  # the scene widens the full domain for the jet
    assert out["box"][0] == t and out["box"][2] == x_down and out["box"][3] == -P
    (fl,) = r["fluid"]
    want = [[-L, -P], [0.0, -P], [0.0, 3.0 - P], [-L, 3.0 - P]]  # A2: z = 3.0 m
    assert [c for p in fl["polygon"] for c in p] == pytest.approx([c for p in want for c in p])
    assert r["probes"] == [{"name": "head", "x": g.params["x_gauge"]}]
    assert r["run"]["steady"]["probe"] == "head"
    d = r["domain"]
    h = r["numerics"]["h_over_dx"] * r["numerics"]["dx"]
    # the removal box: 4h beyond the geometry on the left, below and above (spray over the top falls back)
    assert d[0] < -L and d[1] < -P and d[2] == x_down and d[3] == pytest.approx(g.params["y_top"] + 4 * h)


def test_dynamic_walls_drop_the_downstream_face():
    r = _resolve('numerics.preset="improved"', 'weir.domain="full"')
    g = W.read_geo(GEO)
    (wall,) = [w for w in r["walls"] if w["name"] == "walls+weir"]
    assert wall["polyline"][-1] == [g.params["t_plate"], 0.0]  # ends after the crest


def test_setnumber_overrides_reach_the_scene():
    r = _resolve('weir.domain="trim"', "weir.trim.geo.L_res=2.5", "weir.trim.geo.P=1.5",
                 "weir.trim.geo.y_down=-0.6")
    (fl,) = r["fluid"]
    xs = [p[0] for p in fl["polygon"]]
    ys = [p[1] for p in fl["polygon"]]
    assert min(xs) == -2.5 and min(ys) == -1.5
    # z is the depth above the FULL reservoir's floor: the initial level above the crest is kept
    assert max(ys) == pytest.approx(3.0 - W.read_geo(GEO).params["P"])
    assert r["inlets"][0]["p0"] == [-2.5, -1.5]
    assert r["outlets"][0]["box"][3] == -0.6
    # the trimmed c0: 10 max(sqrt(2 g (y_top - y_down)), sqrt(g (y_top - floor)))
    y_top = W.read_geo(GEO).params["y_top"]
    assert r["physics"]["c0"] == pytest.approx(10 * max(math.sqrt(2 * 9.81 * (y_top + 0.6)),
                                                        math.sqrt(9.81 * (y_top + 1.5))))


def test_cases_and_bad_weir_keys(tmp_path):
    r = _resolve('weir.case="B1"')
    assert r["inlets"][0]["q"] == pytest.approx(0.089 / 0.2)
    with pytest.raises(S.SceneError, match=r"weir\.case: no such case"):
        _resolve('weir.case="C9"')
    with pytest.raises(S.SceneError, match=r"weir\.trim\.geo\.Lres: not a parameter of weir\.geo"):
        _resolve("weir.trim.geo.Lres=2.0")
    with pytest.raises(S.SceneError, match=r"weir\.z: initial level"):
        _resolve("weir.z=9.0")
    f = tmp_path / "w.toml"
    f.write_text(SCENE.read_text().replace('domain = "trim"', 'domain = "trim"\n[[fluid]]\nbox = [0, 0, 1, 1]\n[weir.x]'))
    with pytest.raises(S.SceneError):
        S.load(f)


def _core_or_skip():
    if not CORE.is_file():
        pytest.skip("the SPH core is not built (make build/sph)")


def test_inflow_flux_and_outflow(tmp_path):
    """A small weir (1 m reservoir 0.4 m deep, 0.3 m fall, dx = 0.02 m, inflow 2 dx high so that many layers
    enter in a short run): over the window the injected particles carry q within 1 % (slope of n_injected dx^2
    against t), the outlet removes the jet, nothing else leaves the domain, and the books balance."""
    _core_or_skip()
    run = tmp_path / "run"
    ov = ['weir.domain="trim"', 'numerics.preset="paper"', "weir.trim.geo.L_res=1.0", "weir.trim.geo.P=0.4",
          "weir.trim.geo.y_down=-0.3", "weir.trim.geo.x_gauge=-0.5", "weir.trim.geo.x_down=0.6",
          "weir.trim.geo.y_top=0.4", "weir.Q=0.01", "weir.z=2.85", "weir.inflow_top=-0.36", "numerics.dx=0.02",
          "run.t_end=2.0", "run.snapshot_interval=1.0", "run.probe_interval=0.01"]
    r = subprocess.run([sys.executable, "-m", "sph", "run", str(SCENE), "-o", str(run), "--quiet", "--threads", "1",
                        *[a for o in ov for a in ("--set", o)]], cwd=REPO, capture_output=True, text=True,
                       env={**os.environ, "SPH_CORE": str(CORE)})
    assert r.returncode == 0, r.stderr
    res = json.loads((run / "scene.json").read_text())
    inl = res["inlets"][0]
    q, dx = inl["q"], res["numerics"]["dx"]
    assert q == pytest.approx(0.01 / 0.2)
    assert inl["p1"][1] - inl["p0"][1] == pytest.approx(2 * dx)  # rounded to whole spacings
    from weirlab.readers import read_probes

    p = read_probes(run / "probes.csv")
    t, ninj = np.array(p["t"]), np.array(p["n_injected"])
    sel = t >= 0.5
    flux = np.polyfit(t[sel], ninj[sel] * dx * dx, 1)[0]  # [m^2/s] volume flux at rho0
    assert flux == pytest.approx(q, rel=0.01)
    assert p["n_removed"][-1] > 0  # the jet reached the outlet and was removed there
    assert p["n_lost"][-1] == 0
    # bookkeeping: fluid count change = injected - removed - lost
    assert p["n_fluid"][-1] - p["n_fluid"][0] == (ninj[-1] - ninj[0]) - (p["n_removed"][-1] - p["n_removed"][0])


def test_weir_cli_without_core_creates_nothing(tmp_path):
    run = tmp_path / "run"
    r = subprocess.run([sys.executable, "-m", "sph", "weir", "--case", "B1", "-o", str(run)], cwd=REPO,
                       capture_output=True, text=True, env={**os.environ, "SPH_CORE": str(tmp_path / "no_core")})
    assert r.returncode == 2 and "make build/sph" in r.stderr
    assert not run.exists()
    r = subprocess.run([sys.executable, "-m", "sph", "weir", "--case", "Z9", "-o", str(run)], cwd=REPO,
                       capture_output=True, text=True)
    assert r.returncode == 2 and "weir.case: no such case" in r.stderr and not run.exists()


def test_weir_help():
    r = subprocess.run([sys.executable, "-m", "sph", "weir", "--help"], cwd=REPO, capture_output=True, text=True)
    assert r.returncode == 0 and "--until-steady" in r.stdout and "--fixed" in r.stdout


def test_warm_start_is_the_weir_equations_head_with_the_nappe_flowing(tmp_path):
    """weir.start = "weir_equations": the reservoir stands at the weir equations' head for q at the model's P
    (their mean) far upstream, drawn down along Eq. 1 to the crest, and moves at the inflow's approach
    velocity q / (P + h) (no surge from the inlet); the nappe strips between Eqs. 2 and 1 move
    along their mid-line at the Bernoulli speed of their mid-point; a short run of it starts and stays clean."""
    from weirlab.reference import WEIR_EQUATIONS, lower_nappe, upper_nappe

    r = _resolve('weir.case="B1"', 'weir.start="weir_equations"', "numerics.dx=0.08")
    q, P, g = 0.089 / 0.2, 2.0, 9.81
    h = sum(e.head(0.089, P) for e in WEIR_EQUATIONS) / 3
    res, *nappe = r["fluid"]
    assert res["free_surface"] == pytest.approx(h)
    assert res["velocity"] == pytest.approx([q / (P + h), 0.0])
    top = {round(x, 9): y for x, y in res["polygon"] if y > -P + 1e-9}
    assert top[round(min(top), 9)] == pytest.approx(h)  # far upstream: the head
    assert top[0.0] == pytest.approx(h * float(upper_nappe(0.0)))  # at the crest: Eq. 1
    assert len(nappe) >= 3
    H = h + (q / (P + h)) ** 2 / (2 * g)
    for f in nappe:
        xs = [p[0] for p in f["polygon"]]
        xm = 0.5 * (min(xs) + max(xs))
        ym = 0.5 * h * (float(lower_nappe(xm / h)) + float(upper_nappe(xm / h)))
        assert math.hypot(*f["velocity"]) == pytest.approx(math.sqrt(2 * g * (H - ym)), rel=1e-9)
    assert r["inlets"][0]["follow_level"] is True
    # the steady rule begins after one turnover of the reservoir, L (P + h) / q, not before (the warm start's
    # uniform approach flow plateaus below the steady head until then); the table start keeps the rule's t_min
    L = 3.0  # [m] the trimmed reservoir (sph/scenes/weir.toml)
    assert r["run"]["steady"]["t_min"] == pytest.approx(L * (P + h) / q)
    assert _resolve('weir.case="B1"', "numerics.dx=0.08")["run"]["steady"]["t_min"] == RULE["t_min"]
    _core_or_skip()
    run = tmp_path / "warm"
    out = subprocess.run([sys.executable, "-m", "sph", "weir", "--case", "B1", "--dx", "0.08", "--start",
                          "weir_equations", "--fixed", "--t-end", "0.5", "--threads", "1", "--quiet", "-o", str(run)],
                         cwd=REPO, capture_output=True, text=True, env={**os.environ, "SPH_CORE": str(CORE)})
    assert out.returncode == 0, out.stderr + out.stdout
    summ = json.loads((run / "summary.json").read_text())
    assert summ["status"] == "completed" and summ["particles"]["crossed_wall"] == 0 and summ["particles"]["lost"] == 0


def test_the_weir_scene_takes_the_paper_and_the_steady_rule_from_weirlab():
    """weirlab is the one source of the paper's Table 1 and of the steady rule: the cases weir.case names
    are its rows, the resolved weir scene (scene.json, what the core applies) carries its rule, and the head
    reported beside the measured and the paper's SPH head is weirlab's."""
    from sph.weir import cases_of

    w = S.load(SCENE)["weir"]
    assert not w.get("cases"), "the shipped scene repeats Table 1 instead of taking it from weirlab"
    assert {n: (c["Q"], c["z"]) for n, c in cases_of(w).items()} == {n: (r.Q, r.z) for n, r in CASES.items()}
    for name, r in CASES.items():
        res = _resolve(f'weir.case="{name}"')
        assert {k: res["run"]["steady"][k] for k in RULE} == RULE
        assert res["inlets"][0]["q"] == pytest.approx(r.Q / 0.2, rel=1e-12)
    b = W.build(S.load(SCENE, ['weir.case="B1"']), SCENE)
    assert b.info["measured"] == measured_head(CASES["B1"].Q) and b.info["h_sph_paper"] == CASES["B1"].head
    assert b.probes[0]["x"] == W.read_geo(GEO).params["x_gauge"]


def test_the_mach_lever_sets_the_speed_of_sound_from_the_fall_speed():
    """weir.mach = v_fall / c0: 0.1 keeps each domain's rule (trimmed: 10 max(v_fall, sqrt(g H)); full: the core's
    automatic rule), above 0.1 the scene carries c0 = v_fall / mach for either domain, and the run is named for
    it; out of [0.1, 0.5] the key fails at input."""
    from sph.__main__ import run_name
    base = _resolve('weir.case="A2"')
    v_fall, c0 = base["physics"]["c0_vmax"], base["physics"]["c0"]
    assert c0 == pytest.approx(10.0 * v_fall)  # trimmed: the jet at the outlet is the fastest particle
    slow = _resolve('weir.case="A2"', "weir.mach=0.2")
    assert slow["physics"]["c0"] == pytest.approx(v_fall / 0.2) and slow["physics"]["c0_vmax"] == v_fall
    full = _resolve('weir.case="A2"', 'weir.domain="full"', "weir.mach=0.25")
    assert full["physics"]["c0"] == pytest.approx(full["physics"]["c0_vmax"] / 0.25)
    assert not _resolve('weir.case="A2"', 'weir.domain="full"')["physics"].get("c0")  # the core's rule
    for bad in ("0.05", "0.6"):
        with pytest.raises(S.SceneError, match="weir.mach"):
            _resolve('weir.case="A2"', f"weir.mach={bad}")
    assert run_name("A2", 0.02, "trim", mach=0.2) == "A2-dx0.02-trim-mach0.2"
    assert run_name("A2", 0.02, "trim", mach=0.1) == "A2-dx0.02-trim"


def test_refinement_boxes_cover_the_crest_zone_and_the_jet_and_fail_loudly_when_they_cannot():
    """weir.refine = R: a crest box from R h (the weir equations' head) upstream of the plate's face over the
    whole depth, and a jet box over everything downstream of the face; the gauge and the inlet stay coarse, and
    a reach that would take them in, or walls that are not dynamic, fail at input."""
    from sph.__main__ import run_name
    from weirlab.reference import weir_equation_head
    base = _resolve('weir.case="A2"', 'numerics.preset="improved"')
    assert base["refine"] == []
    r = _resolve('weir.case="A2"', 'numerics.preset="improved"', "weir.refine=1.5")
    crest, jet = r["refine"]
    P = -min(p[1] for p in r["fluid"][0]["polygon"])  # the trimmed domain's weir height (its floor at -P)
    reach = 1.5 * weir_equation_head(0.156, P)
    assert crest["box"][0] == pytest.approx(-reach) and crest["box"][1] < -P  # the whole depth
    m = 4 * 1.3 * r["numerics"]["dx"]  # past the plate's wall layers
    assert crest["box"][2] == pytest.approx(m) and jet["box"][0] == pytest.approx(m)
    assert jet["box"][2:] == r["domain"][2:]
    gauge = r["probes"][0]["x"]
    assert crest["box"][0] > gauge
    assert not any(x0 <= r["inlets"][0]["p0"][0] <= x1 for x0, _, x1, _ in (b["box"] for b in r["refine"]))
    with pytest.raises(S.SceneError, match="weir.refine"):  # 2.6 h = 1.46 m: the gauge at 1.5 m, less 2 h
        _resolve('weir.case="A2"', 'numerics.preset="improved"', "weir.refine=2.6")
    with pytest.raises(S.SceneError, match="refine"):  # the paper's repulsive walls have no fine level
        _resolve('weir.case="A2"', 'numerics.preset="paper"', "weir.refine=1.0")
    with pytest.raises(S.SceneError, match="weir.refine"):
        _resolve('weir.case="A2"', "weir.refine=-1")
    assert run_name("A2", 0.04, "trim", refine=1.5) == "A2-dx0.04-trim-refine1.5"
    # weir.refine_depth = D: the crest box ends D h below the crest (at y = 0) instead of below the floor
    d = _resolve('weir.case="A2"', 'numerics.preset="improved"', "weir.refine=1.5", "weir.refine_depth=1.0")
    assert d["refine"][0]["box"][1] == pytest.approx(-weir_equation_head(0.156, P))
    assert d["refine"][0]["box"][0] == pytest.approx(-reach) and d["refine"][1] == jet
    assert run_name("A2", 0.04, "trim", refine=1.5, refine_depth=1.0) == "A2-dx0.04-trim-refine1.5-depth1"


def test_a_refined_weir_splits_the_water_that_enters_and_keeps_count(tmp_path):
    """a short refined weir run (dx = 0.08 m, fine 0.04 m): coarse water entering the crest box is split, none
    is lost or crosses a wall, the particle count closes with the splits, and the snapshots carry h and mass."""
    _core_or_skip()
    import pyvista as pv
    out = tmp_path / "run"
    p = subprocess.run([sys.executable, "-m", "sph", "weir", "--case", "A2", "--dx", "0.08", "--refine", "1.0",
                        "--t-end", "1.0", "--fixed", "-o", str(out), "--threads", "1", "--quiet"],
                       cwd=REPO, capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr
    s = json.loads((out / "summary.json").read_text())
    pc = s["particles"]
    print(pc)
    assert pc["split"] > 0 and pc["lost"] == 0 and pc["crossed_wall"] == 0
    assert pc["fluid_final"] == pc["fluid_initial"] + pc["injected"] + 3 * pc["split"] - pc["removed"] - pc["lost"]
    assert s["numerics"]["dx_fine"] == 0.04 and len(s["numerics"]["refine"]) == 2
    last = sorted((out / "snapshots").glob("particles_*.vtp"))[-1]
    m = pv.read(last)
    h, mass, kind = (np.asarray(m.point_data[k]) for k in ("h", "mass", "kind"))
    hc = s["numerics"]["h"]
    fine = (kind == 0) & (mass < 0.5 * s["numerics"]["mass"])
    assert fine.any() and np.allclose(mass[fine], s["numerics"]["mass_fine"])
    # the fine h: h / 2 deeper than the graded band inside the boxes, up to h at the crest box's upstream edge
    x = np.asarray(m.points[:, 0])
    x0 = s["numerics"]["refine"][0]["box"][0]
    assert np.all((h[fine] >= 0.5 * hc * (1 - 1e-6)) & (h[fine] <= hc * (1 + 1e-6)))
    band = s["numerics"]["refine_band"]
    assert band == pytest.approx(4.0 * hc)
    assert np.allclose(h[fine & (x > x0 + band + 0.5 * hc)], 0.5 * hc, rtol=1e-6)
    edge = fine & (x < x0 + 0.1 * hc)
    assert not edge.any() or np.all(h[edge] > 0.9 * hc)
