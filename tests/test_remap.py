"""A run's last state mapped onto a finer lattice (sph/remap.py, ``python -m sph weir --from RUN``).

Yardsticks: a block of n old particles at spacing dx_old maps onto exactly (dx_old / dx)^2 n new ones (each old
particle stands for its square: the mass is kept); Shepard averages reproduce a uniform velocity exactly and a
hydrostatic pressure to within the kernel's smoothing; the free surface written for each particle gives back
its pressure, p = rho0 g (free_surface - y); the mask is obeyed; a run of another discharge is refused.
"""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
RHO0, G = 1000.0, 9.81


def fake_run(run: Path, dx: float, nx: int, ny: int, q: float = 0.78, extra_t: float = 1.0) -> Path:
    """An SPH run directory with two snapshots; the last holds an nx x ny block of fluid at rest in x, moving
    at (0.3, -0.1) m/s, hydrostatic below y = ny dx, and two wall particles (kind 1) that must be ignored."""
    import pyvista as pv

    (run / "snapshots").mkdir(parents=True)
    X, Y = np.meshgrid((np.arange(nx) + 0.5) * dx, (np.arange(ny) + 0.5) * dx)
    x = np.concatenate([X.ravel(), [0.5 * dx, 1.5 * dx]])
    y = np.concatenate([Y.ravel(), [-0.5 * dx, -0.5 * dx]])
    kind = np.concatenate([np.zeros(X.size, dtype=np.int8), np.ones(2, dtype=np.int8)])
    n = len(x)
    for k, t in enumerate((0.0, extra_t)):
        m = pv.PolyData(np.column_stack([x, y, np.zeros(n)]))
        m.point_data["velocity"] = np.tile([0.3, -0.1, 0.0], (n, 1)) * (k == 1)
        m.point_data["pressure"] = RHO0 * G * np.clip(ny * dx - y, 0.0, None)
        m.point_data["density"] = np.full(n, RHO0)
        m.point_data["kind"] = kind
        m.point_data["id"] = np.arange(n)
        m.save(run / "snapshots" / f"particles_{k:06d}.vtp")
    (run / "series.pvd").write_text(
        '<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1"><Collection>\n'
        + "".join(f'<DataSet timestep="{t}" group="" part="0" file="snapshots/particles_{k:06d}.vtp"/>\n'
                  for k, t in enumerate((0.0, extra_t)))
        + "</Collection></VTKFile>\n")
    (run / "scene.json").write_text(json.dumps({"numerics": {"dx": dx, "h_over_dx": 1.3},
                                                "inlets": [{"q": q}]}))
    return run


def test_a_block_maps_onto_four_times_its_particles_with_its_velocity_and_pressure(tmp_path):
    from sph.remap import as_fluid_regions, map_run
    dx0, nx, ny = 0.04, 20, 10
    run = fake_run(tmp_path / "coarse", dx0, nx, ny)
    m = map_run(run, dx0 / 2, (0.0, 0.0), (-1.0, -1.0, 2.0, 2.0), lambda x, y: np.ones_like(x, dtype=bool))
    assert m.n_old == nx * ny and len(m.x) == 4 * nx * ny and m.t == pytest.approx(1.0)
    assert m.x.min() == pytest.approx(0.01) and m.x.max() == pytest.approx(nx * dx0 - 0.01)
    assert np.allclose(m.vx, 0.3) and np.allclose(m.vy, -0.1)
    deep = (m.y > 3 * dx0) & (m.y < (ny - 3) * dx0)  # beyond the kernel's reach of the block's edges
    assert np.allclose(m.p[deep], RHO0 * G * (ny * dx0 - m.y[deep]), rtol=0, atol=0.02 * RHO0 * G * dx0)
    regions = as_fluid_regions(m, dx0 / 2, RHO0, G)
    assert len(regions) == len(m.x) and regions[0]["name"] == "mapped0"
    for r, x, y, p in zip(regions[:50], m.x, m.y, m.p):
        xs = sorted({a for a, _ in r["polygon"]})
        assert xs == pytest.approx([x - 0.01, x + 0.01]) and r["velocity"] == pytest.approx([0.3, -0.1])
        assert RHO0 * G * (r["free_surface"] - y) == pytest.approx(max(p, 0.0), abs=1e-3)


def test_the_mask_and_the_box_limit_the_new_particles(tmp_path):
    from sph.remap import map_run
    run = fake_run(tmp_path / "coarse", 0.04, 10, 10)
    m = map_run(run, 0.02, (0.0, 0.0), (0.0, 0.0, 0.2, 1.0), lambda x, y: y > 0.1)
    assert len(m.x) and m.x.max() < 0.2 and m.y.min() > 0.1
    assert len(m.x) == 10 * 15  # x: 0.01 .. 0.19 (box), y: 0.11 .. 0.39 (mask)


def test_a_directory_that_is_no_run_is_refused_by_name(tmp_path):
    from sph.remap import RemapError, map_run
    with pytest.raises(RemapError, match="series.pvd"):
        map_run(tmp_path, 0.02, (0.0, 0.0), (0, 0, 1, 1), lambda x, y: x == x)


def weir(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "sph", "weir", "--check", *args], cwd=ROOT, capture_output=True,
                          text=True, timeout=300)


def test_the_weir_refuses_a_run_of_another_discharge_and_start_with_from(tmp_path):
    run = fake_run(tmp_path / "other-q", 0.04, 4, 4, q=0.5)
    r = weir("--case", "A2", "--from", str(run))
    assert r.returncode == 2 and "weir.start_run" in r.stderr and "same discharge" in r.stderr, r.stderr
    r = weir("--case", "A2", "--from", str(run), "--start", "table")
    assert r.returncode == 2 and "not both" in r.stderr, r.stderr


def test_the_weir_maps_a_run_onto_its_lattice_where_the_scene_holds_water(tmp_path):
    """A block in the corner of the trimmed weir's reservoir (x_in = -3 m, floor y = -2 m) and one beside the
    plate under the crest: the first lands on the weir's lattice (x_in + (i + 1/2) dx, y_floor + (j + 1/2) dx),
    four new particles per old one; the second in the plate's wall layers, where the scene holds no water."""
    from sph import scene as _scene
    from sph.weir import build
    run = tmp_path / "coarse"
    fake_run(run, 0.04, 4, 4, q=0.156 / 0.2)
    # move the block to the reservoir floor's corner (x -3 .. -2.84, y -2 .. -1.84) and beside the plate
    import pyvista as pv
    snap = run / "snapshots" / "particles_000001.vtp"
    m = pv.read(snap)
    pts = np.array(m.points)
    fl = m.point_data["kind"] == 0
    pts[fl, 0] += -3.0
    pts[fl, 1] += -2.0
    pts[-1] = [0.03, -0.05, 0.0]  # a wall particle made fluid, under the crest beside the plate
    m.point_data["kind"][-1] = 0
    m.points = pts
    m.save(snap)
    sc = _scene.load(ROOT / "sph" / "scenes" / "weir.toml",
                     ['weir.case="A2"', "numerics.dx=0.02", 'weir.start="run"', f"weir.start_run={json.dumps(str(run))}"])
    b = build(sc, ROOT / "sph" / "scenes" / "weir.toml")
    xs = np.array([np.mean([p[0] for p in f["polygon"]]) for f in b.fluid])
    ys = np.array([np.mean([p[1] for p in f["polygon"]]) for f in b.fluid])
    assert len(b.fluid) == 4 * 16 and xs.max() < -2.8  # nothing from the particle beside the plate
    on = lambda v: np.allclose(v, np.round(v), atol=1e-6)  # noqa: E731
    assert on((xs + 3.0) / 0.02 - 0.5) and on((ys + 2.0) / 0.02 - 0.5) and ys.min() == pytest.approx(-1.99)
    assert b.info["mapped"]["n_old"] == 17 and b.t_min == pytest.approx(b.info["t_turnover"])
    res = _scene.resolve(sc, ROOT / "sph" / "scenes" / "weir.toml")
    assert res["run"]["steady"]["t_min"] == pytest.approx(b.info["t_turnover"])  # the rule waits one turnover
    # weir.steady_after sets the rule's t_min itself, below the start's own (and the run's name says so)
    sc = _scene.load(ROOT / "sph" / "scenes" / "weir.toml",
                     ['weir.case="A2"', "numerics.dx=0.02", 'weir.start="run"', f"weir.start_run={json.dumps(str(run))}",
                      "weir.steady_after=1.5"])
    assert _scene.resolve(sc, ROOT / "sph" / "scenes" / "weir.toml")["run"]["steady"]["t_min"] == pytest.approx(1.5)


def test_steady_after_sets_the_rule_of_a_table_start_and_names_the_run():
    from sph import scene as _scene
    from sph.__main__ import run_name
    scene = ROOT / "sph" / "scenes" / "weir.toml"
    base = ['weir.case="A2"', "numerics.dx=0.04"]
    t_own = _scene.resolve(_scene.load(scene, base), scene)["run"]["steady"]["t_min"]
    assert t_own == pytest.approx(6.0)  # the scene's (weirlab.settle.RULE)
    res = _scene.resolve(_scene.load(scene, base + ["weir.steady_after=0"]), scene)
    assert res["run"]["steady"]["t_min"] == 0.0
    with pytest.raises(_scene.SceneError, match="weir.steady_after"):
        _scene.load(scene, base + ["weir.steady_after=-2"])
    assert run_name("A2", 0.01, "trim", "run", "/x/A2-dx0.02-trim", 0.0) == "A2-dx0.01-trim-from-A2-dx0.02-trim-after0"
    assert run_name("A2", 0.02, "trim") == "A2-dx0.02-trim"


def test_the_tiled_neighbour_search_gives_the_brute_force_averages(tmp_path):
    """map_run searches the old particles tile by tile; against the sum over every old particle (brute force)
    on a jittered block with varying velocity and pressure, mapped onto a lattice whose tiles cut it."""
    import pyvista as pv
    from sph import remap
    from sph.remap import map_run, wendland_c2
    dx0 = 0.04
    run = fake_run(tmp_path / "coarse", dx0, 30, 12)
    snap = run / "snapshots" / "particles_000001.vtp"
    m = pv.read(snap)
    rng = np.random.default_rng(7)
    pts = np.array(m.points)
    pts[:, :2] += rng.uniform(-0.3, 0.3, (len(pts), 2)) * dx0
    m.points = pts
    m.point_data["velocity"] = np.column_stack([np.sin(pts[:, 0] * 7), np.cos(pts[:, 1] * 5), 0 * pts[:, 0]])
    m.point_data["pressure"] = 1e3 * (1 + pts[:, 0] * pts[:, 1])
    m.save(snap)
    fl = np.asarray(m.point_data["kind"]) == 0
    old, vel, pre = pts[fl, :2], np.asarray(m.point_data["velocity"])[fl], np.asarray(m.point_data["pressure"])[fl]
    old_tile = remap.TILE_H
    try:
        remap.TILE_H = 2.0  # tiles of 2 h_old (the 4 dx floor: 0.08 m) cut the 1.2 m block many times
        got = map_run(run, 0.02, (0.0, 0.0), (-1.0, -1.0, 2.0, 2.0), lambda x, y: np.ones_like(x, dtype=bool))
    finally:
        remap.TILE_H = old_tile
    h = 1.3 * dx0
    d2 = (got.x[:, None] - old[None, :, 0]) ** 2 + (got.y[:, None] - old[None, :, 1]) ** 2
    assert np.all(d2.min(axis=1) <= 0.5 * dx0 ** 2)
    w = wendland_c2(np.sqrt(d2) / h)
    assert np.allclose(got.vx, w @ vel[:, 0] / w.sum(axis=1), rtol=0, atol=1e-12)
    assert np.allclose(got.vy, w @ vel[:, 1] / w.sum(axis=1), rtol=0, atol=1e-12)
    assert np.allclose(got.p, w @ pre / w.sum(axis=1), rtol=1e-12, atol=0)
    gx, gy = np.meshgrid((np.arange(-5, 70) + 0.5) * 0.02, (np.arange(-5, 35) + 0.5) * 0.02)
    lx, ly = gx.ravel(), gy.ravel()
    wet = ((lx[:, None] - old[None, :, 0]) ** 2 + (ly[:, None] - old[None, :, 1]) ** 2).min(axis=1) <= 0.5 * dx0 ** 2
    assert len(got.x) == wet.sum()  # every wet lattice point, none twice
