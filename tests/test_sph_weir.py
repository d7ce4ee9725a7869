"""The CI regression of the SPH weir: `make run-sph`'s default run, the paper's A2 (156 l/s, z = 3.0 m) on the
trimmed weir at dx = 0.04 m with the scene's preset, must settle within 3 % of the measured 0.565 m head, keep
its particle books balanced and leak no particle into a wall."""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from compare.settle import settle
from sph.__main__ import read_probes

REPO = Path(__file__).resolve().parent.parent
SCENE = REPO / "sph" / "scenes" / "weir.toml"
CORE = Path(os.environ.get("SPH_CORE", REPO / "build" / "sph"))
H_MEASURED = 0.565  # [m] at 156 l/s, 1.5 m upstream (Lodomez et al. 2014, Sect. 4)
DX = 0.04           # [m] coarse: about 2.5 minutes on one thread (one thread: two spinning OpenMP threads crawl on a busy machine)
Z_START = 3.0       # [m] initial depth above the reservoir floor: Table 1's A2


@pytest.fixture(scope="module")
def weir_run(tmp_path_factory):
    if not CORE.is_file():
        pytest.skip("the SPH core is not built (make build/sph)")
    run = tmp_path_factory.mktemp("sph_weir") / "run"
    r = subprocess.run([sys.executable, "-m", "sph", "weir", "--Q", "0.156", "--z", str(Z_START), "--dx", str(DX),
                        "--domain", "trim",
                        "--threads", "1", "--quiet", "-o", str(run)], cwd=REPO, capture_output=True, text=True,
                       env={**os.environ, "SPH_CORE": str(CORE)})
    assert r.returncode == 0, r.stderr + r.stdout
    return run, r.stdout


def test_head_settles_near_the_measured_head(weir_run):
    run, out = weir_run
    res = json.loads((run / "scene.json").read_text())
    st = res["run"]["steady"]
    p = read_probes(run / "probes.csv")
    s = settle(np.array(p["t"]), np.array(p["head"]), st["window"], st["tol"], st["t_min"])
    assert s.settled, out
    assert s.mean == pytest.approx(H_MEASURED, rel=0.03), out
    summ = json.loads((run / "summary.json").read_text())
    assert summ["status"] == "steady"


def test_particle_books_balance(weir_run):
    run, _ = weir_run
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
    run, _ = weir_run
    p = read_probes(run / "probes.csv")
    t, lost = np.array(p["t"]), np.array(p["n_lost"])
    assert lost[-1] == lost[t <= 1.0][-1]
    assert lost[-1] <= 1e-3 * p["n_fluid"][0]


def test_no_particle_inside_a_wall(weir_run):
    import pyvista as pv

    run, _ = weir_run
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
