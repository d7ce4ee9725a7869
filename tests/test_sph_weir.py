"""The CI regression of the SPH weir at a high and a low discharge: `make run-sph`'s default run, the paper's A2
(156 l/s, z = 3.0 m), and B1 (89 l/s, z = 2.8 m), on the trimmed weir at dx = 0.04 m with the scene's preset.
Each must settle near the weir equations evaluated at the model's own weir height P (Rehbock,
Kindsvater-Carter, SIA: weirlab.reference), keep its particle books balanced, lose nothing and leak no
particle into a wall. The measured heads are not the yardstick at 89 l/s: they sit 4-6 % above every weir
equation there (compare/README.md)."""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from weirlab.readers import read_probes
from weirlab.reference import WEIR_EQUATIONS
from weirlab.settle import settle

REPO = Path(__file__).resolve().parent.parent
SCENE = REPO / "sph" / "scenes" / "weir.toml"
CORE = Path(os.environ.get("SPH_CORE", REPO / "build" / "sph"))
DX = 0.04  # [m] coarse: a few minutes on one thread (one thread: two spinning OpenMP threads crawl on a busy machine)
P_TRIM = 2.0  # [m] the trimmed domain's weir height (sph/scenes/weir.toml [weir.trim])
# case -> (Q [m^3/s], the largest distance of the settled head from the weir-equation band at P_TRIM allowed
# at dx = 0.04 m [-]: 2 %, the coarse resolution's share of the model error)
CASES = {"A2": (0.156, 0.02), "B1": (0.089, 0.02)}


def band(Q: float, P: float = P_TRIM) -> tuple[float, float]:
    """(lowest, highest) head of the weir equations at discharge Q over a weir of height P."""
    hs = [e.head(Q, P) for e in WEIR_EQUATIONS]
    return min(hs), max(hs)


@pytest.fixture(scope="module", params=sorted(CASES))
def weir_run(request, tmp_path_factory):
    if not CORE.is_file():
        pytest.skip("the SPH core is not built (make build/sph)")
    case = request.param
    run = tmp_path_factory.mktemp(f"sph_weir_{case}") / "run"
    r = subprocess.run([sys.executable, "-m", "sph", "weir", "--case", case, "--dx", str(DX), "--domain", "trim",
                        "--threads", "1", "--quiet", "-o", str(run)], cwd=REPO, capture_output=True, text=True,
                       env={**os.environ, "SPH_CORE": str(CORE)})
    assert r.returncode == 0, r.stderr + r.stdout
    return run, r.stdout, case


def test_head_settles_near_the_weir_equations(weir_run):
    run, out, case = weir_run
    Q, shortfall = CASES[case]
    res = json.loads((run / "scene.json").read_text())
    st = res["run"]["steady"]
    p = read_probes(run / "probes.csv")
    s = settle(np.array(p["t"]), np.array(p["head"]), st["window"], st["tol"], st["t_min"])
    assert s.settled, out
    lo, hi = band(Q)
    assert lo * (1.0 - shortfall) <= s.mean <= hi * (1.0 + shortfall), (case, s.mean, lo, hi, out)
    summ = json.loads((run / "summary.json").read_text())
    assert summ["status"] == "steady"
    assert summ["particles"]["crossed_wall"] == 0


def test_particle_books_balance(weir_run):
    run, _, _ = weir_run
    p = read_probes(run / "probes.csv")
    n, inj, rem, lost = (np.array(p[k]) for k in ("n_fluid", "n_injected", "n_removed", "n_lost"))
    assert np.array_equal(n - n[0], (inj - inj[0]) - (rem - rem[0]) - (lost - lost[0]))
    # at the steady state the outlet removes what the inlet injects (over the last steady window)
    res = json.loads((run / "scene.json").read_text())
    t = np.array(p["t"])
    sel = t >= t[-1] - res["run"]["steady"]["window"]
    d_inj = inj[sel][-1] - inj[sel][0]
    d_rem = rem[sel][-1] - rem[sel][0]
    assert d_rem == pytest.approx(d_inj, rel=0.1)


def test_nothing_is_lost(weir_run):
    """Once the start-up spill over the crest is over (t > 1 s) nothing leaves but through the outlet (a lost
    particle went through a wall or out of the domain); during it at most 0.1 % of the particles."""
    run, _, _ = weir_run
    p = read_probes(run / "probes.csv")
    t, lost = np.array(p["t"]), np.array(p["n_lost"])
    assert lost[-1] == lost[t <= 1.0][-1]
    assert lost[-1] <= 1e-3 * p["n_fluid"][0]


def test_no_particle_inside_a_wall(weir_run):
    import pyvista as pv

    run, _, _ = weir_run
    res = json.loads((run / "scene.json").read_text())
    snaps = sorted((run / "snapshots").glob("particles_*.vtp"))
    assert snaps
    m = pv.read(snaps[-1])
    kind = np.asarray(m.point_data["kind"]).ravel()
    xy = np.asarray(m.points)[kind == 0, :2]
    wall = next(w for w in res["walls"] if w["name"] == "walls+weir")["polyline"]
    y_floor = wall[0][1]
    x_face = wall[1][0]
    x_in = res["inlets"][0]["p0"][0]
    dx = res["numerics"]["dx"]
    assert (xy[:, 1] > y_floor).all()  # nobody below the floor
    assert (xy[:, 0] > x_in - dx).all()  # nobody upstream of the inflow
    # nobody behind the plate under the crest: the ventilated air pocket the jet springs over
    behind = (xy[:, 0] > x_face) & (xy[:, 0] < x_face + 0.1) & (xy[:, 1] < -0.1) & (xy[:, 1] > y_floor)
    assert not behind.any(), xy[behind]


def test_a_refined_crest_holds_its_density_where_the_zone_ends_beside_the_plate(tmp_path):
    """B1 with the crest zone at dx / 2 ending one head below the crest (weir.refine_depth = 1): the box's bottom
    edge meets the plate's upstream face, where the water and the wall change level. Over the first second (the
    reservoir filling, the first spill) the density stays within 2 % of rho0 and no particle crosses a wall. With
    a wall that left a quarter of a cell's wall line uncovered there (the passes' rows did not meet), the water
    beside the gap reached -5 % within 0.5 s."""
    if not CORE.is_file():
        pytest.skip("the SPH core is not built (make build/sph)")
    run = tmp_path / "run"
    r = subprocess.run([sys.executable, "-m", "sph", "weir", "--case", "B1", "--dx", str(DX), "--domain", "trim",
                        "--refine", "1.5", "--refine-depth", "1", "--t-end", "1.0", "--fixed", "--threads", "1",
                        "--quiet", "-o", str(run)], cwd=REPO, capture_output=True, text=True,
                       env={**os.environ, "SPH_CORE": str(CORE)})
    assert r.returncode == 0, r.stderr + r.stdout
    summ = json.loads((run / "summary.json").read_text())
    assert summ["status"] == "completed" and summ["t"] >= 1.0 - 1e-9
    assert summ["health"]["rho_err_max"] < 0.02, summ["health"]
    assert summ["particles"]["crossed_wall"] == 0 and summ["particles"]["lost"] == 0
