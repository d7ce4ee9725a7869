"""Whole runs of the SPH core (build/sph) at a coarse dx: still water, dam break, open boundaries, outputs.

Each test writes a resolved scene.json (sph/SCENE.md) into pytest's tmp_path and runs the core on it.
"""
from __future__ import annotations

import csv
import json
import math
import subprocess
from pathlib import Path

import numpy as np
import pytest

from sph.scene import PRESETS

ROOT = Path(__file__).resolve().parents[1]
SPH = ROOT / "build" / "sph"
G = 9.81
RHO0 = 1000.0

# Martin & Moyce (1952), column a x 2a: surge front Z = x/a against T = t sqrt(2 g / a)
# (/work/shared/reference/validation-data.md, Tables 2 and 6 of the paper)
MM_T = [0.41, 0.84, 1.19, 1.43, 1.63, 1.83, 1.98, 2.20, 2.32, 2.51, 2.65, 2.83, 2.98, 3.11, 3.33]
MM_Z = [1.11, 1.22, 1.44, 1.67, 1.89, 2.11, 2.33, 2.56, 2.78, 3.00, 3.22, 3.44, 3.67, 3.89, 4.11]


@pytest.fixture(scope="session", autouse=True)
def _built() -> None:
    subprocess.run(["make", "-s", "-C", str(ROOT), "build/sph"], check=True, capture_output=True)


def scene(
    *,
    fluid: list[list[float]],
    free_surface: float,
    walls: list[list[list[float]]],
    domain: list[float],
    dx: float,
    t_end: float,
    snapshot_interval: float = 0.05,
    probes: list[tuple[str, float]] = (),
    inlets: list[dict] = (),
    outlets: list[dict] = (),
    **numerics,
) -> dict:
    """A resolved scene (sph/SCENE.md) with the paper preset, overridable per key."""
    num = {"preset": "paper", "dx": dx, "h_over_dx": 1.3, "cfl": 0.2, "delta": 0.1, "smoothing_length": "constant",
           **PRESETS["paper"]}
    num.update(numerics)
    return {
        "format": "weirlab-sph-scene/1", "name": "test", "source": "tests/test_sph_core.py",
        "physics": {"rho0": RHO0, "gravity": [0.0, -G], "gamma": 7.0, "c0": 0.0, "c0_vmax": 0.0, "nu": 1e-6},
        "numerics": num,
        "checks": {"energy_gain": 0.01, "mach": 1.0, "density_error": 0.2},
        "run": {"t_end": t_end, "snapshot_interval": snapshot_interval, "probe_interval": 0.01,
                "until_steady": False, "steady": {"probe": probes[0][0] if probes else "head", "window": 2.0,
                                                  "tol": 0.003, "t_min": 4.0}},
        "domain": domain,
        "fluid": [{"name": "water", "polygon": fluid, "velocity": [0.0, 0.0], "free_surface": free_surface}],
        "walls": [{"name": f"wall{i}", "polyline": w} for i, w in enumerate(walls)],
        "inlets": [dict({"follow_level": False}, **i) for i in inlets], "outlets": list(outlets), "refine": [],
        "probes": [{"name": n, "x": x} for n, x in probes],
    }


def run(tmp: Path, sc: dict, *args: str) -> subprocess.CompletedProcess:
    tmp.mkdir(parents=True, exist_ok=True)
    (tmp / "scene.json").write_text(json.dumps(sc))
    return subprocess.run([str(SPH), str(tmp / "scene.json"), "--quiet", "--threads", "1", *args],
                          capture_output=True, text=True)


def snapshots(run_dir: Path):
    """(time, points, point data) for each snapshot of series.pvd, read with pyvista."""
    import pyvista as pv

    reader = pv.get_reader(str(run_dir / "series.pvd"))
    for t in reader.time_values:
        reader.set_active_time_value(t)
        mesh = reader.read()[0]
        yield t, np.asarray(mesh.points), {k: np.asarray(mesh[k]) for k in ("kind", "pressure", "density", "id")}


def probes(run_dir: Path) -> list[dict]:
    with open(run_dir / "probes.csv") as f:
        return list(csv.DictReader(f))


def tank(H: float, W: float, dx: float, t_end: float, **num) -> dict:
    return scene(fluid=[[0, 0], [W, 0], [W, H], [0, H]], free_surface=H, walls=[[[0, 2 * H], [0, 0], [W, 0], [W, 2 * H]]],
                 domain=[-0.2, -0.2, W + 0.2, 2 * H + 0.2], dx=dx, t_end=t_end, probes=[("level", W / 2)], **num)


@pytest.mark.parametrize("boundary", ["repulsive", "dynamic"])
def test_still_water_keeps_level_and_hydrostatic_pressure(tmp_path: Path, boundary: str) -> None:
    H, W, dx = 0.5, 1.0, 0.02
    r = run(tmp_path, tank(H, W, dx, 1.0, boundary=boundary))
    assert r.returncode == 0, r.stderr
    summ = json.loads((tmp_path / "summary.json").read_text())
    assert summ["status"] == "completed" and summ["particles"]["lost"] == 0
    assert summ["particles"]["crossed_wall"] == 0
    assert summ["particles"]["fluid_final"] == summ["particles"]["fluid_initial"]
    rows = probes(tmp_path)
    level = float(rows[-1]["level"])
    assert abs(level - H) < dx, f"level {level} m, expected {H} m"
    # layer means of p over the last 0.5 s, away from the bottom (2h) and side walls: p = rho g (H - y)
    h = 1.3 * dx
    errs = []
    snaps = list(snapshots(tmp_path))
    for t, pts, d in snaps[-10:]:
        f = d["kind"] == 0
        x, y, p = pts[f, 0], pts[f, 1], d["pressure"][f]
        assert y.min() > 0.0 and x.min() > 0.0 and x.max() < W, "a fluid particle crossed a wall"
        row = []
        for y0 in np.arange(2 * h, H - 0.1 + 1e-9, 0.05):
            s = (y >= y0) & (y < y0 + 0.05) & (x > 2 * h) & (x < W - 2 * h)
            row.append((p[s].mean() - RHO0 * G * (H - y[s].mean())) / (RHO0 * G * H))
        errs.append(row)
    err = np.abs(np.mean(errs, axis=0)).max()
    print(f"{boundary}: level {level:.4f} m, max layer error of the mean pressure {100 * err:.2f} % of rho g H")
    assert err < 0.03


def test_dam_break_front_follows_martin_moyce(tmp_path: Path) -> None:
    a, dx = 1.0, 0.04
    sc = scene(fluid=[[0, 0], [a, 0], [a, 2 * a], [0, 2 * a]], free_surface=2 * a,
               walls=[[[0, 3], [0, 0], [4, 0], [4, 3]]], domain=[-0.5, -0.5, 4.5, 3.5], dx=dx,
               t_end=2.5 / math.sqrt(2 * G / a) + 0.01, snapshot_interval=0.02)
    r = run(tmp_path, sc)
    assert r.returncode == 0, r.stderr
    worst = 0.0
    for t, pts, d in snapshots(tmp_path):
        T = t * math.sqrt(2 * G / a)
        if T < MM_T[0] or T > 2.5:
            continue
        Z = (pts[d["kind"] == 0, 0].max() + dx / 2) / a  # front = leading particle's edge
        Zmm = float(np.interp(T, MM_T, MM_Z))
        print(f"T = {T:.2f}: Z = {Z:.3f}, Martin & Moyce {Zmm:.3f}, {100 * (Z / Zmm - 1):+.1f} %")
        worst = max(worst, abs(Z / Zmm - 1))
    assert worst < 0.10


def test_inflow_injects_the_prescribed_flux_and_outflow_removes(tmp_path: Path) -> None:
    # a flat channel 0.3 m deep fed at q = 0.3 m^2/s (1 m/s) from the left, emptied into an outlet box
    dx, D, L, q = 0.02, 0.3, 2.0, 0.3
    sc = scene(fluid=[[0, 0], [L, 0], [L, D], [0, D]], free_surface=D, walls=[[[0, 0], [L + 0.5, 0]]],
               domain=[-0.5, -0.5, L + 0.6, 1.0], dx=dx, t_end=0.5,
               inlets=[{"name": "in", "p0": [0.0, 0.0], "p1": [0.0, D], "normal": [1.0, 0.0], "q": q,
                        "free_surface": D}],
               outlets=[{"name": "out", "box": [L + 0.2, -0.5, L + 0.6, 1.0]}])
    sc["fluid"][0]["velocity"] = [q / D, 0.0]
    r = run(tmp_path, sc)
    assert r.returncode == 0, r.stderr
    summ = json.loads((tmp_path / "summary.json").read_text())
    injected = summ["particles"]["injected"] * dx * dx  # [m^2]
    print(f"injected {injected:.4f} m^2 in {summ['t']:.3f} s, expected {q * summ['t']:.4f}; "
          f"removed {summ['particles']['removed']}, lost {summ['particles']['lost']}")
    assert abs(injected / (q * summ["t"]) - 1) < 0.05
    assert summ["particles"]["removed"] > 0


def test_outputs_open_and_summary_is_complete(tmp_path: Path) -> None:
    r = run(tmp_path, tank(0.2, 0.4, 0.02, 0.1))
    assert r.returncode == 0, r.stderr
    summ = json.loads((tmp_path / "summary.json").read_text())
    for key in ("status", "physics", "numerics", "particles", "steps", "dt_min", "dt_max", "wall_time_s",
                "particle_steps_per_s", "threads", "git_commit", "steady"):
        assert key in summ, key
    # the source that ran: the core's repository's commit, and whether its tracked files differed from it
    git = ["git", "-C", str(ROOT)]
    head = subprocess.run([*git, "rev-parse", "HEAD"], capture_output=True, text=True)
    if head.returncode == 0:
        dirty = subprocess.run([*git, "status", "--porcelain", "--untracked-files=no"], capture_output=True,
                               text=True).stdout.strip() != ""
        assert summ["git_commit"] == head.stdout.strip() and summ["git_dirty"] is dirty
    assert summ["physics"]["c0"] == pytest.approx(10 * math.sqrt(2 * G * 0.2))
    assert "c0 = 10 max" in summ["physics"]["c0_rule"]
    rows = probes(tmp_path)
    assert list(rows[0])[:10] == ["t", "step", "dt", "n_fluid", "n_injected", "n_removed", "n_lost", "ekin",
                                  "vmax", "rho_err"]
    snaps = list(snapshots(tmp_path))
    assert len(snaps) >= 2 and set(np.unique(snaps[0][2]["kind"])) == {0, 1}
    assert (tmp_path / "log.txt").read_text().startswith("sph:")


@pytest.mark.parametrize(
    ("path", "value", "key"),
    [(("numerics", "kernel"), "gaussian", "numerics.kernel"),
     (("numerics", "dx"), -0.1, "numerics.dx"),
     (("numerics", "boundary"), 3, "numerics.boundary"),
     (("run", "t_end"), "long", "run.t_end")],
)
def test_bad_scene_exits_2_naming_the_key(tmp_path: Path, path: tuple, value, key: str) -> None:
    sc = tank(0.2, 0.4, 0.02, 0.1)
    sc[path[0]][path[1]] = value
    r = run(tmp_path, sc)
    assert r.returncode == 2
    assert r.stderr.startswith(f"scene.json: {key}: ") and "(got " in r.stderr


def test_blow_up_stops_with_status_failed(tmp_path: Path) -> None:
    # an absurd initial velocity (Mach 1e297): the run must stop at once, before the first step, with status
    # failed, exit 1, the step, time, particle and a hint, and leave readable outputs
    sc = tank(0.2, 0.4, 0.02, 0.1)
    sc["fluid"][0]["velocity"] = [1e300, 0.0]
    r = run(tmp_path, sc)
    summ = json.loads((tmp_path / "summary.json").read_text())
    assert r.returncode == 1 and summ["status"] == "failed", (r.returncode, summ["status"])
    f = summ["failure"]
    assert f["step"] == 0 and f["time"] == 0.0 and f["particle"] is not None
    assert f["kind"] == "mach" and "physics.c0" in f["hint"] and "initial" in f["hint"], f
    assert "FAILED" in (tmp_path / "log.txt").read_text()
    assert len(list(snapshots(tmp_path))) >= 1


def test_an_inlet_that_follows_the_level_feeds_only_the_water_column_at_the_prescribed_flux(tmp_path: Path) -> None:
    """A 1 m tall inlet segment beside a 0.3 m deep channel (inlets[].follow_level): only the buffer rows below
    the tracked level feed the channel, all at q / (feeding rows x dx), so the injected volume is q t within
    1 % and no particle enters above the water (none higher than the level plus a spacing)."""
    dx, D, L, q = 0.02, 0.3, 2.0, 0.15
    sc = scene(fluid=[[0, 0], [L, 0], [L, D], [0, D]], free_surface=D, walls=[[[0, 0], [L + 0.5, 0]]],
               domain=[-0.5, -0.5, L + 0.6, 1.5], dx=dx, t_end=0.6,
               inlets=[{"name": "in", "p0": [0.0, 0.0], "p1": [0.0, 1.0], "normal": [1.0, 0.0], "q": q,
                        "free_surface": D, "follow_level": True}],
               outlets=[{"name": "out", "box": [L + 0.2, -0.5, L + 0.6, 1.5]}])
    sc["fluid"][0]["velocity"] = [q / D, 0.0]
    r = run(tmp_path, sc)
    assert r.returncode == 0, r.stderr
    summ = json.loads((tmp_path / "summary.json").read_text())
    injected = summ["particles"]["injected"] * dx * dx  # [m^2] at rho0
    print(f"follow_level: injected {injected:.4f} m^2 in {summ['t']:.3f} s, expected {q * summ['t']:.4f}")
    assert abs(injected / (q * summ["t"]) - 1) < 0.01
    *_, (_, xy, arrays) = list(snapshots(tmp_path))
    fluid = xy[arrays["kind"] == 0][:, :2]
    near = fluid[fluid[:, 0] < 0.3]
    assert near[:, 1].max() < D + 2 * dx  # nothing sprayed in above the water beside the inlet


def test_a_fixed_inlet_segment_feeds_its_whole_height(tmp_path: Path) -> None:
    """The same inlet without follow_level injects over the whole 1 m segment, above the water too: the rule
    that follow_level replaces for an inflow taller than the water."""
    dx, D, L, q = 0.02, 0.3, 2.0, 0.15
    sc = scene(fluid=[[0, 0], [L, 0], [L, D], [0, D]], free_surface=D, walls=[[[0, 0], [L + 0.5, 0]]],
               domain=[-0.5, -0.5, L + 0.6, 1.5], dx=dx, t_end=0.3,
               inlets=[{"name": "in", "p0": [0.0, 0.0], "p1": [0.0, 1.0], "normal": [1.0, 0.0], "q": q,
                        "free_surface": D}],
               outlets=[{"name": "out", "box": [L + 0.2, -0.5, L + 0.6, 1.5]}])
    r = run(tmp_path, sc)
    assert r.returncode == 0, r.stderr
    *_, (_, xy, arrays) = list(snapshots(tmp_path))
    fluid = xy[arrays["kind"] == 0][:, :2]
    assert fluid[fluid[:, 0] < 0.3][:, 1].max() > 0.8
