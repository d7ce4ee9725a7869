"""The SPH core at the edges of its operating envelope: each case either stays physical or stops
with a clear diagnosis. Small scenes (a still-water tank, the dam break, the coarse trimmed weir) so the
fast part takes seconds per case; long ones carry @pytest.mark.slow (make test-slow). The measured envelope
is written up in the README section "Stable operating envelope".

Physical yardsticks used here:
- still water of depth H: max |v| after the start-up transient < 0.05 sqrt(g H) (spurious currents);
- mechanical energy E = E_kin + sum m g y of the fluid particles never exceeds its initial value by more
  than 1 % of the potential energy the flow can release (no energy is created: a conservative scheme
  with dissipation can only lose it);
- the weakly-compressible density error rho_err = max |rho/rho0 - 1| (probes.csv) against the Tait
  hydrostatic compression (1 + gamma g H / c0^2)^(1/gamma) - 1 (Eq. 7, ~ g H / c0^2);
- no fluid particle ever leaves the tank through a wall (n_lost = 0 and every particle inside).
The core's own health checks (sph/health.c, SCENE.md "Health checks") stop runs that break these: the
tests below check that they fire where the physics breaks and stay quiet where it does not.
"""
from __future__ import annotations

import csv
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from sph.scene import PRESETS

REPO = Path(__file__).resolve().parent.parent
CORE = Path(os.environ.get("SPH_CORE", REPO / "build" / "sph"))
G = 9.81  # [m/s^2]
RHO0 = 1000.0  # [kg/m^3]
GAMMA = 7.0  # Tait exponent [-] (Eq. 7)
H_TANK, W_TANK = 0.5, 1.0  # still-water tank: depth and width [m]
SPURIOUS = 0.05  # bound on spurious currents in still water, in units of sqrt(g H) [-]


@pytest.fixture(scope="session", autouse=True)
def _built() -> None:
    r = subprocess.run(["make", "-s", "-C", str(REPO), "build/sph"], capture_output=True, text=True)
    if r.returncode != 0 or not CORE.is_file():
        pytest.skip(f"the SPH core does not build: {r.stderr[-500:]}")


# ------------------------------------------------------------------------------------------- helpers
def scene(fluid, free_surface, walls, domain, dx, t_end, probes=(), physics=None, velocity=(0.0, 0.0),
          snapshot_interval=0.1, **numerics) -> dict:
    """A resolved scene (sph/SCENE.md), the paper preset, overridable per key."""
    num = {"preset": "paper", "dx": dx, "h_over_dx": 1.3, "cfl": 0.2, "delta": 0.1, "smoothing_length": "constant",
           **PRESETS["paper"]}
    num.update(numerics)
    ph = {"rho0": RHO0, "gravity": [0.0, -G], "gamma": GAMMA, "c0": 0.0, "c0_vmax": 0.0, "nu": 1e-6}
    ph.update(physics or {})
    return {"format": "weirlab-sph-scene/1", "name": "stability", "source": "tests/test_stability.py",
            "physics": ph, "numerics": num, "checks": {"energy_gain": 0.01, "mach": 1.0, "density_error": 0.2},
            "run": {"t_end": t_end, "snapshot_interval": snapshot_interval, "probe_interval": 0.01,
                    "until_steady": False,
                    "steady": {"probe": probes[0][0], "window": 2.0, "tol": 0.003, "t_min": 4.0}},
            "domain": domain,
            "fluid": [{"name": "water", "polygon": fluid, "velocity": list(velocity), "free_surface": free_surface}],
            "walls": [{"name": f"wall{i}", "polyline": w} for i, w in enumerate(walls)],
            "inlets": [], "outlets": [], "refine": [], "probes": [{"name": n, "x": x} for n, x in probes]}


def tank(dx=0.05, t_end=2.0, **kw) -> dict:
    """Still water H_TANK deep in a tank W_TANK wide, walls 2 H high."""
    H, W = H_TANK, W_TANK
    return scene([[0, 0], [W, 0], [W, H], [0, H]], H, [[[0, 2 * H], [0, 0], [W, 0], [W, 2 * H]]],
                 [-0.2, -0.2, W + 0.2, 2 * H + 0.2], dx, t_end, probes=[("level", W / 2)], **kw)


def dambreak(dx=0.04, t_end=1.0, **kw) -> dict:
    """Martin & Moyce column a x 2a, a = 0.5 m, in a 4 m x 3 m tank."""
    return scene([[0, 0], [0.5, 0], [0.5, 1.0], [0, 1.0]], 1.0, [[[0, 3], [0, 0], [4, 0], [4, 3]]],
                 [-0.2, -0.2, 4.2, 3.2], dx, t_end, probes=[("column", 0.01)], **kw)


SCENES = {"still": tank, "dam": dambreak}  # the two closed test scenes, by the name the tests parametrize


def run_core(d: Path, sc: dict, timeout: float = 120.0) -> subprocess.CompletedProcess:
    d.mkdir(parents=True, exist_ok=True)
    (d / "scene.json").write_text(json.dumps(sc))
    return subprocess.run([str(CORE), str(d / "scene.json"), "--quiet", "--threads", "1"], capture_output=True,
                          text=True, timeout=timeout)


def stopped(d: Path, sc: dict, timeout: float = 120.0) -> tuple[subprocess.CompletedProcess, dict, dict]:
    """Run the core on a scene it must stop: exit 1, summary.json status failed. Returns (the process,
    summary.json, its failure record)."""
    r = run_core(d, sc, timeout)
    s = summary(d)
    assert r.returncode == 1 and s["status"] == "failed", r.stdout + r.stderr
    return r, s, s["failure"]


def probes(d: Path) -> dict[str, np.ndarray]:
    with open(d / "probes.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    return {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}


def summary(d: Path) -> dict:
    return json.loads((d / "summary.json").read_text())


def frames(d: Path, *fields: str):
    """(t, fluid xy, and the fluid's values of each of fields) of every snapshot, read through series.pvd with
    pyvista."""
    import pyvista as pv

    reader = pv.get_reader(str(d / "series.pvd"))
    for t in reader.time_values:
        reader.set_active_time_value(t)
        m = reader.read()[0]
        fl = np.asarray(m["kind"]).ravel() == 0
        yield (float(t), np.asarray(m.points)[fl, :2], *(np.asarray(m[f]).ravel()[fl] for f in fields))


def energy(d: Path) -> tuple[np.ndarray, np.ndarray, float]:
    """(t, E - E0) [J/m] of the mechanical energy E = E_kin + sum m g y over the snapshots, and the
    potential energy the fluid could release down to its lowest snapshot state [J/m] (the scale)."""
    s = summary(d)
    m = s["numerics"]["mass"]  # [kg/m] particle mass per unit width
    p = probes(d)
    ts, es, eps = [], [], []
    for t, xy in frames(d):
        ep = m * G * float(xy[:, 1].sum())
        ts.append(t)
        eps.append(ep)
        es.append(ep + float(np.interp(t, p["t"], p["ekin"])))
    es, eps = np.array(es), np.array(eps)
    return np.array(ts), es - es[0], float(eps[0] - eps.min())


def tait_rho_err(H: float, c0: float) -> float:
    """Hydrostatic density error at depth H [m] for the Tait equation with speed of sound c0 [m/s]
    (Eq. 7, B = c0^2 rho0 / gamma)."""
    return (1.0 + GAMMA * G * H / c0 ** 2) ** (1.0 / GAMMA) - 1.0


# ----------------------------------------------------------------------------- zero discharge: still water
def test_still_water_stays_still_over_a_long_run(tmp_path):
    """5 s of still water (about 10 sloshing periods of the tank): after the 1 s start-up transient of the
    repulsive walls, no spurious current beyond 0.05 sqrt(g H); the level and the books stay put."""
    d = tmp_path / "still"
    r = run_core(d, tank(dx=0.05, t_end=5.0))
    assert r.returncode == 0, r.stdout + r.stderr
    p = probes(d)
    late = p["t"] >= 1.0
    vmax_late = float(p["vmax"][late].max())
    print(f"still water 5 s, dx 0.05: max|v| after 1 s = {vmax_late:.4f} m/s = "
          f"{vmax_late / math.sqrt(G * H_TANK):.4f} sqrt(gH); start-up peak {p['vmax'].max():.3f} m/s")
    assert vmax_late < SPURIOUS * math.sqrt(G * H_TANK)
    assert p["vmax"][-20:].max() < p["vmax"][late][:20].max()  # decaying, not growing
    assert abs(p["level"][-1] - H_TANK) < 0.5 * 0.05  # level within dx/2
    assert p["n_lost"][-1] == 0 and p["n_fluid"][-1] == p["n_fluid"][0]
    c0 = summary(d)["physics"]["c0"]
    assert p["rho_err"][late].max() < 3.0 * tait_rho_err(H_TANK, c0) + 0.005
    t, dE, scale = energy(d)
    assert dE.max() <= 0.01 * max(scale, 1.0)  # no energy created


def test_zero_discharge_is_refused_at_input(tmp_path):
    """A weir with Q = 0 is still water, not a weir: refused with the key and the value, nothing written."""
    out = tmp_path / "q0"
    r = subprocess.run([sys.executable, "-m", "sph", "weir", "--Q", "0", "--dx", "0.08", "-o", str(out), "--quiet"],
                       cwd=REPO, capture_output=True, text=True, timeout=120)
    assert r.returncode == 2
    assert "weir.Q" in r.stderr and "0" in r.stderr, r.stderr
    assert not out.exists()


# ------------------------------------------------------------------------------------ time step (CFL)
def test_cfl_at_the_default_keeps_energy_and_beyond_one_is_refused(tmp_path):
    d = tmp_path / "dam"
    r = run_core(d, dambreak(cfl=0.2))
    assert r.returncode == 0, r.stdout + r.stderr
    t, dE, scale = energy(d)
    assert dE.max() <= 0.01 * scale, dE  # the collapse only loses energy
    sc = tank(cfl=1.5)
    r = run_core(tmp_path / "cfl15", sc)
    assert r.returncode == 2 and "numerics.cfl" in r.stderr, r.stderr


@pytest.mark.parametrize("case", ["still", "dam"])
def test_cfl_at_the_stability_limit_keeps_the_energy(tmp_path, case):
    """cfl = 0.4, the top of the stable range: the run completes, the core's energy check (health.c) sees no
    gain, and still water stays still."""
    d = tmp_path / case
    r = run_core(d, SCENES[case](cfl=0.4))
    assert r.returncode == 0, r.stdout + r.stderr
    h = summary(d)["health"]
    print(f"cfl 0.4 {case}: energy gain over its minimum {100 * h['energy_gain_max']:.3f} % of E_ref")
    assert h["energy_check"] and h["energy_gain_max"] < 0.002
    t, dE, scale = energy(d)
    assert dE.max() <= 0.01 * max(scale, 1.0)
    if case == "still":
        p = probes(d)
        assert p["vmax"][p["t"] >= 1.0].max() < SPURIOUS * math.sqrt(G * H_TANK)


@pytest.mark.parametrize("case", ["still", "dam"])
def test_cfl_beyond_the_stability_limit_stops_with_a_diagnosis(tmp_path, case):
    """cfl = 1.0: the RK2 step creates energy (without the check, still water gained +373 J/m and reached
    7 m/s, the dam break +147 J/m). The core stops within the first 0.1 s: exit 1, status failed, kind
    energy_growth, the hint names numerics.cfl; what was written so far opens."""
    d = tmp_path / case
    r, s, f = stopped(d, SCENES[case](cfl=1.0))
    print(f"cfl 1.0 {case}: stopped at t = {f['time']:.3f} s: {f['what']}")
    assert f["kind"] == "energy_growth" and "numerics.cfl" in f["hint"] and f["time"] < 0.1
    assert "FAILED (energy_growth)" in r.stderr
    assert len(list(frames(d))) >= 2 and probes(d)["t"].size >= 2  # t = 0 and the state it stopped in


# ---------------------------------------------------------------------------------- sound speed (c0)
def test_density_error_grows_as_the_sound_speed_falls(tmp_path):
    """rho_err against c0 for still water 0.5 m deep: the automatic c0 (10 sqrt(2 g H) = 31 m/s) keeps it
    near 1 %; c0 = 10 and 5 m/s raise it at least to the Tait hydrostatic compression (~ g H / c0^2). The core
    reports the peak in summary.json (health.rho_err_max) and warns above checks.density_error = 0.2."""
    res = {}
    for c0 in (0.0, 10.0, 5.0):
        d = tmp_path / f"c0_{c0:g}"
        r = run_core(d, tank(t_end=1.5, physics={"c0": c0}))
        assert r.returncode == 0, r.stdout + r.stderr
        p = probes(d)
        s = summary(d)
        c = s["physics"]["c0"]
        late = p["t"] >= 0.5
        res[c] = (float(p["rho_err"][late].mean()), float(p["rho_err"].max()), tait_rho_err(H_TANK, c))
        h = s["health"]
        assert h["rho_err_max"] == pytest.approx(p["rho_err"].max(), rel=1e-4)
        assert bool(h["warnings"]) == (h["rho_err_max"] > 0.2) and (("physics.c0" in r.stderr) == bool(h["warnings"]))
    print("c0 [m/s]: mean rho_err after 0.5 s, max, Tait hydrostatic: "
          + "; ".join(f"{c:.1f}: {a:.4f}, {b:.4f}, {h:.4f}" for c, (a, b, h) in sorted(res.items())))
    cs = sorted(res)
    means = [res[c][0] for c in cs]
    assert all(a > b for a, b in zip(means, means[1:]))  # lower c0, larger density error
    auto = cs[-1]
    assert res[auto][0] < 0.02  # about 1 % with the automatic rule
    for c in cs:
        assert res[c][0] >= 0.8 * res[c][2]  # at least the hydrostatic compression
    assert summary(tmp_path / "c0_5")["health"]["warnings"]  # 35 % at c0 = 5 m/s


def test_a_sound_speed_below_the_flow_speed_stops_the_run(tmp_path):
    """c0 = 2 m/s for still water 0.5 m deep (sqrt(2 g H) = 3.1 m/s): the start-up motion outruns the speed of
    sound (max |v| > c0) and the core stops: kind mach, the hint names physics.c0."""
    _, s, f = stopped(tmp_path / "c0_2", tank(t_end=1.5, physics={"c0": 2.0}))
    print(f"c0 = 2 m/s: stopped at t = {f['time']:.3f} s: {f['what']}")
    assert f["kind"] == "mach" and "physics.c0" in f["hint"]
    assert s["health"]["warnings"]  # the density error (78 %) was reported before


# ------------------------------------------------------------------------------ viscosity (alpha)
@pytest.mark.parametrize("alpha", [0.01, 1.0, 5.0])
def test_extreme_artificial_viscosity_creates_no_energy(tmp_path, alpha):
    """alpha from 0.01 (a tenth of the default) to 5 (strong dissipation): the dam break never gains energy,
    mechanical (snapshots) or total (the core's check, kinetic + potential + internal + wall)."""
    d = tmp_path / f"a{alpha:g}"
    r = run_core(d, dambreak(alpha=alpha))
    assert r.returncode == 0, r.stdout + r.stderr
    t, dE, scale = energy(d)
    print(f"alpha {alpha:g}: dam break energy change at 1 s {dE[-1]:+.0f} J/m, max {dE.max():+.1f} J/m")
    assert dE.max() <= 0.01 * scale
    assert summary(d)["health"]["energy_gain_max"] < 0.002
    assert probes(d)["n_lost"][-1] == 0


@pytest.mark.parametrize("case", ["still", "dam"])
def test_no_viscosity_at_all_grows_noise_and_is_stopped(tmp_path, case):
    """alpha = 0 with continuity density: nothing damps the acoustic noise, whose energy the RK2 step
    amplifies (the total energy climbs about 3 % of E_ref per second in the dam break while the mechanical
    energy falls: it goes into pressure noise, max |v| reached 8 m/s). The core stops it: kind
    energy_growth, and the hint names numerics.alpha and delta-SPH (either cures it)."""
    _, s, f = stopped(tmp_path / case, SCENES[case](alpha=0.0))
    print(f"alpha 0 {case}: stopped at t = {f['time']:.2f} s: {f['what']}")
    assert f["kind"] == "energy_growth" and "numerics.alpha" in f["hint"] and "delta" in f["hint"]
    cured = tmp_path / f"{case}_delta"
    assert run_core(cured, SCENES[case](alpha=0.0, density="delta")).returncode == 0


def test_still_water_without_viscosity_is_not_still(tmp_path):
    """alpha = 0: nothing damps the start-up transient; before the energy check stops the run (about 1.8 s)
    max |v| exceeds the spurious-current bound. alpha = 1 damps it below the bound."""
    out = {}
    for a in (0.0, 1.0):
        d = tmp_path / f"a{a:g}"
        r = run_core(d, tank(alpha=a))
        assert r.returncode == (1 if a == 0.0 else 0), r.stdout + r.stderr
        p = probes(d)
        out[a] = float(p["vmax"][p["t"] >= 1.0].max()) / math.sqrt(G * H_TANK)
    print(f"still water max|v| after 1 s / sqrt(gH): alpha 0: {out[0.0]:.3f}, alpha 1: {out[1.0]:.3f}")
    assert out[0.0] > SPURIOUS > out[1.0]


def test_viscosity_beyond_the_core_range_is_refused_naming_the_key(tmp_path):
    out = tmp_path / "run"
    r = subprocess.run([sys.executable, "-m", "sph", "run", str(REPO / "sph" / "scenes" / "still_water.toml"), "-o",
                        str(out), "--set", "numerics.alpha=50.0", "--quiet"], cwd=REPO, capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 2
    assert "numerics.alpha" in r.stderr and "50" in r.stderr, r.stderr
    assert not (out / "probes.csv").exists()


# ------------------------------------------------------------------------------- non-finite particles
def test_a_non_finite_particle_stops_the_run_with_step_time_particle_and_hint(tmp_path):
    """Initial velocity 1e300 m/s: the first step overflows. The core stops at once: exit 1, summary.json
    status failed with the step, time, particle and hint; series.pvd opens; probes.csv parses."""
    import pyvista as pv

    d = tmp_path / "nan"
    r = run_core(d, tank(t_end=0.5, velocity=(1e300, 0.0)), timeout=30)
    assert r.returncode == 1
    s = summary(d)
    assert s["status"] == "failed"
    f = s["failure"]
    assert f["step"] == 0 and f["time"] == 0 and isinstance(f["particle"], (int, float)) and f["hint"]
    assert "FAILED" in r.stdout + r.stderr and str(int(f["particle"])) in r.stdout + r.stderr
    reader = pv.get_reader(str(d / "series.pvd"))
    assert len(reader.time_values) >= 1
    reader.set_active_time_value(reader.time_values[0])
    assert reader.read()[0].n_points > 0
    p = probes(d)
    assert p["t"].size >= 1


def test_the_failure_message_is_on_stderr(tmp_path):
    r = run_core(tmp_path / "nan", tank(t_end=0.5, velocity=(1e300, 0.0)), timeout=30)
    assert r.returncode == 1
    assert "FAILED" in r.stderr


def test_an_infinite_speed_does_not_hang_the_core(tmp_path):
    """1e155 m/s: |v|^2 overflows and the time step would be 0 (the core used to loop for ever at t = 0):
    it must stop at once with status failed."""
    try:
        r = run_core(tmp_path / "inf", tank(t_end=0.1, velocity=(1e155, 0.0)), timeout=20)
    except subprocess.TimeoutExpired:
        pytest.fail("the core hung (dt = 0) for 20 s")
    assert r.returncode == 1 and summary(tmp_path / "inf")["status"] == "failed"


def test_the_failure_names_where_the_particle_was(tmp_path):
    d = tmp_path / "nan"
    run_core(d, tank(t_end=0.5, velocity=(1e300, 0.0)), timeout=30)
    f = summary(d)["failure"]
    assert 0 < f["x"] < W_TANK and 0 < f["y"] < H_TANK  # every particle started inside the water


# ------------------------------------------------------------------------------- fluid through a wall
def _plate_scene(v: float, dx: float = 0.05) -> dict:
    """Water thrown horizontally at v [m/s] (no gravity, c0 = 10 v) at a one-particle-line plate x = 0.5 m
    with empty space behind it, like the weir's 2 mm plate."""
    return scene([[0.1, 0.1], [0.4, 0.1], [0.4, 1.0], [0.1, 1.0]], 1.0, [[[0, 3], [0, 0], [2, 0], [2, 3]],
                                                                      [[0.5, 0.0], [0.5, 3.0]]],
                 [-0.2, -0.2, 2.2, 3.2], dx, 0.3, probes=[("p", 0.25)], velocity=(v, 0.0), snapshot_interval=0.005,
                 physics={"gravity": [0.0, 0.0], "c0": 10.0 * v})


def test_a_thin_plate_holds_water_thrown_at_it(tmp_path):
    """10 m/s into the one-line plate (about the jet speed of the weir at the outlet): snapshots every
    5 ms, no fluid particle ever past the plate."""
    d = tmp_path / "plate"
    r = run_core(d, _plate_scene(10.0), timeout=60)
    assert r.returncode == 0, r.stdout + r.stderr
    for t, xy in frames(d):
        assert not (xy[:, 0] > 0.5).any(), f"t = {t}: {(xy[:, 0] > 0.5).sum()} particles past the plate"


def test_fluid_across_a_wall_is_refused(tmp_path):
    """A fluid region cut by the plate is refused at input (exit 2) naming the region, the wall and where;
    nothing is run. A region whose edge lies on a wall (the tank) is accepted."""
    sc = _plate_scene(1.0)
    sc["fluid"][0]["polygon"] = [[0.3, 0.1], [0.7, 0.1], [0.7, 1.0], [0.3, 1.0]]  # straddles x = 0.5
    d = tmp_path / "across"
    r = run_core(d, sc, timeout=60)
    assert r.returncode == 2, r.stdout + r.stderr
    assert r.stderr.startswith("scene.json: fluid[0].polygon: lies across wall \"wall1\""), r.stderr
    assert not (d / "probes.csv").exists()
    sc["fluid"][0]["polygon"] = [[0.0, 0.0], [0.5, 0.0], [0.5, 1.0], [0.0, 1.0]]  # edges on the floor and plate
    assert run_core(tmp_path / "along", sc, timeout=60).returncode == 0


def test_fluid_across_a_wall_in_a_toml_scene_leaves_no_run_directory(tmp_path):
    toml = tmp_path / "across.toml"
    toml.write_text("""name = "across"
[numerics]
dx = 0.05
[run]
t_end = 0.1
[[fluid]]
box = [0.0, 0.0, 1.0, 0.5]
[[walls]]
name = "tank"
polyline = [[0.0, 1.0], [0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]
[[walls]]
name = "baffle"
polyline = [[0.5, 0.0], [0.5, 0.8]]
""")
    out = tmp_path / "run"
    r = subprocess.run([sys.executable, "-m", "sph", "run", str(toml), "-o", str(out), "--quiet", "--threads", "1"],
                       cwd=REPO, capture_output=True, text=True, timeout=120, env={**os.environ, "SPH_CORE": str(CORE)})
    assert r.returncode == 2 and "lies across wall \"baffle\"" in r.stderr, r.stderr
    assert not out.exists()


@pytest.mark.parametrize("contact", [0.0, 0.25])
def test_fluid_through_a_wall_stops_the_run_naming_the_wall(tmp_path, contact):
    """Water thrown at 10 m/s at the one-line plate with c0 = 12 m/s (Mach 0.83, far below the rule's
    10 x): the dynamic plate cannot hold it and a particle goes through. The core stops in that step:
    kind wall_crossing, the wall and the path in `what`, a hint naming the wall; the last snapshot shows the
    particle past the plate. With the wall-contact force at the improved preset's range (0.25 dx) too: the
    contact force keeps slow particles off the geometric wall, it does not hide a leak."""
    sc = _plate_scene(10.0)
    sc["physics"]["c0"] = 12.0
    sc["numerics"]["boundary"] = "dynamic"
    sc["numerics"]["wall_contact"] = contact
    d = tmp_path / f"through{contact:g}"
    _, s, f = stopped(d, sc, timeout=60)
    print(f"10 m/s at the plate, c0 = 12 m/s: stopped at t = {f['time']:.4f} s: {f['what']}")
    assert f["kind"] == "wall_crossing" and "crossed wall" in f["what"] and "wall" in f["hint"]
    assert s["particles"]["crossed_wall"] == 1
    t, xy = list(frames(d))[-1]
    assert t == pytest.approx(f["time"]) and (xy[:, 0] > 0.5).sum() + (xy[:, 1] < 0.0).sum() >= 1


def test_a_slam_on_the_floor_stays_in_the_tank(tmp_path):
    """The still-water column thrown down at 5 m/s (a 1.3 m drop) in a tank with 6 m walls: the spray
    rises, but no particle is ever below the floor or outside the side walls, none is lost, no energy is
    created. (With 1 m walls the spray leaves over the top and is counted lost: that is not a leak.)"""
    H, W, top = H_TANK, W_TANK, 6.0
    sc = scene([[0, 0], [W, 0], [W, H], [0, H]], H, [[[0, top], [0, 0], [W, 0], [W, top]]],
               [-0.2, -0.2, W + 0.2, top + 0.2], 0.05, 0.5, probes=[("level", W / 2)], velocity=(0.0, -5.0),
               snapshot_interval=0.02)
    d = tmp_path / "slam"
    r = run_core(d, sc, timeout=60)
    assert r.returncode == 0, r.stdout + r.stderr
    assert probes(d)["n_lost"][-1] == 0
    for t, xy in frames(d):
        assert (xy[:, 1] > 0).all() and (xy[:, 0] > 0).all() and (xy[:, 0] < W).all(), t
    t, dE, scale = energy(d)
    e_kin0 = 0.5 * summary(d)["numerics"]["mass"] * probes(d)["n_fluid"][0] * 25.0  # [J/m] at 5 m/s
    assert dE.max() <= 0.01 * (scale + e_kin0)


# ------------------------------------------------------------------------------------ the weir's edges
def _weir(tmp_path: Path, name: str, *args: str) -> Path:
    out = tmp_path / name
    r = subprocess.run([sys.executable, "-m", "sph", "weir", *args, "--domain", "trim", "--threads", "1", "--quiet",
                        "-o", str(out)], cwd=REPO, capture_output=True, text=True, timeout=1800,
                       env={**os.environ, "SPH_CORE": str(CORE)})
    assert r.returncode == 0, r.stdout + r.stderr
    return out


def _weir_physical(d: Path) -> dict:
    """Checks every weir run must pass; returns the last head and the removed count."""
    import pyvista as pv

    sc = json.loads((d / "scene.json").read_text())
    p = probes(d)
    s = summary(d)
    assert s["status"] in ("completed", "steady")
    # nothing leaves but through the outlet (a particle through a wall would have stopped the run:
    # status failed, failure.kind wall_crossing)
    assert s["particles"]["crossed_wall"] == 0 and p["n_lost"][-1] == 0, s["particles"]
    n, inj, rem, lost = p["n_fluid"], p["n_injected"], p["n_removed"], p["n_lost"]
    assert np.array_equal(n - n[0], (inj - inj[0]) - (rem - rem[0]) - (lost - lost[0]))
    y_top = sc["domain"][3]
    y_down = sc["outlets"][0]["box"][3]
    inl = sc["inlets"][0]
    v_in = inl["q"] / math.dist(inl["p0"], inl["p1"])
    v_bound = 1.3 * (math.sqrt(2 * G * (y_top - y_down)) + v_in)  # free fall from the top, plus the inflow
    assert p["vmax"].max() < v_bound, (p["vmax"].max(), v_bound)
    late = p["t"] > 0.5
    assert np.isfinite(p["head"][late]).all() and (p["head"][late] > 0).all() and (p["head"][late] < y_top).all()
    assert p["rho_err"][late].max() < 0.1
    # the ventilated pocket under the nappe stays dry (no fluid hugging the downstream face)
    m = pv.read(sorted((d / "snapshots").glob("particles_*.vtp"))[-1])
    kind = np.asarray(m.point_data["kind"]).ravel()
    xy = np.asarray(m.points)[kind == 0, :2]
    pocket = (xy[:, 0] > 0.002) & (xy[:, 0] < 0.1) & (xy[:, 1] < -0.3) & (xy[:, 1] > y_down)
    assert not pocket.any(), xy[pocket]
    return {"head": float(p["head"][-1]), "removed": int(rem[-1]), "vmax": float(p["vmax"].max())}


@pytest.mark.parametrize("Q", [0.056, 0.2])
def test_weir_from_the_lowest_to_above_the_highest_discharge(tmp_path, Q):
    """56 l/s (the paper's lowest) and 200 l/s (above its 156 l/s), coarse (dx 0.08 m), 2.5 s: a jet forms
    and reaches the outlet, no particle is lost, speeds stay below free fall from the top of the domain,
    the head stays finite and positive."""
    r = _weir_physical(_weir(tmp_path, f"q{Q}", "--Q", str(Q), "--z", "3.0", "--dx", "0.08", "--t-end", "2.5",
                             "--fixed"))
    print(f"Q = {Q}: head at 2.5 s {r['head']:.3f} m, removed {r['removed']}, vmax {r['vmax']:.2f} m/s")
    assert r["removed"] > 0


def test_coarsest_resolution_that_still_gives_a_jet(tmp_path):
    """dx = 0.16 m (the 156 l/s head is ~3.5 particles deep): still a jet over the crest into the outlet,
    the nappe's pocket dry, everything physical."""
    r = _weir_physical(_weir(tmp_path, "dx0.16", "--case", "A2", "--dx", "0.16", "--t-end", "3", "--fixed"))
    assert r["removed"] > 0


@pytest.mark.slow
@pytest.mark.parametrize("Q", [0.056, 0.2])
def test_weir_extreme_discharges_settle_near_rehbock(tmp_path, Q):
    """Until the head settles, dx = 0.06 m: within 8 % of Rehbock at the model's P (the trimmed domain's
    2 m weir); the classical equations sit within a few % of the measurements at 156 l/s."""
    from weirlab.reference import WEIR_EQUATIONS

    d = _weir(tmp_path, f"q{Q}", "--Q", str(Q), "--z", "3.0", "--dx", "0.06")
    _weir_physical(d)
    s = summary(d)
    assert s["steady"]["settled"], s["steady"]
    h = s["steady"]["mean"]
    hr = WEIR_EQUATIONS[0].head(Q, P=2.0)
    print(f"Q = {Q}: settled head {h:.4f} m, Rehbock at P = 2 m {hr:.4f} m ({100 * (h - hr) / hr:+.1f} %)")
    assert h == pytest.approx(hr, rel=0.08)


@pytest.mark.slow
def test_finest_resolution_the_machine_allows(tmp_path):
    """dx = 0.01 m (the paper's), trimmed domain: the scene resolves and the core takes 20 steps with
    finite state; reports particles and throughput."""
    sc_path = tmp_path / "fine" / "scene.json"
    r = subprocess.run([sys.executable, "-m", "sph", "resolve", str(REPO / "sph" / "scenes" / "weir.toml"), "-o",
                        str(sc_path), "--set", "numerics.dx=0.01"], cwd=REPO, capture_output=True, text=True,
                       timeout=600)
    assert r.returncode == 0, r.stderr
    r = subprocess.run([str(CORE), str(sc_path), "--quiet", "--threads", "2", "--max-steps", "20"],
                       capture_output=True, text=True, timeout=1200)
    assert r.returncode == 0, r.stdout + r.stderr
    s = summary(sc_path.parent)
    assert s["status"] == "completed" and s["steps"] == 20
    p = probes(sc_path.parent)
    assert np.isfinite(p["vmax"]).all() and p["rho_err"].max() < 0.05
    print(f"dx 0.01 trim: {s['particles']['fluid_initial']} fluid particles, "
          f"{s['particle_steps_per_s']:.3g} particle-steps/s, dt {s['dt_min']:.3g} s")


def test_a_falling_sheet_loses_its_pressure_with_delta_sph_and_not_without(tmp_path):
    """A sheet of water H = 0.2 m thick falling freely has zero pressure in the exact solution (a free jet, as a
    ventilated nappe). Started hydrostatic, the improved preset's delta-SPH (with its hydrostatic term) lets the
    pressure decay to within 1 % of rho0 g H in 0.6 s; the paper preset (continuity density, no diffusion) keeps
    it ringing, under suction at times by more than 5 % of rho0 g H (sph/WEIR.md, the paper's formulation)."""
    H = 0.2
    scale = RHO0 * G * H  # [Pa]
    out = {}
    for name in ("improved", "paper"):
        sc = scene([[0, 0], [0.6, 0], [0.6, H], [0, H]], H, [[[-1.0, -2.4], [2.0, -2.4]]], [-1.2, -2.6, 2.2, 0.6],
                   0.02, 0.6, probes=[("sheet", 0.3)], physics={"c0": 40.0}, **PRESETS[name])
        d = tmp_path / name
        r = run_core(d, sc)
        assert r.returncode == 0 and summary(d)["status"] == "completed", r.stderr
        out[name] = ps = [(t, p) for t, _, p in frames(d, "pressure")]
        assert ps[0][1].mean() > 0.4 * scale  # the hydrostatic start
    t_last, p_last = out["improved"][-1]
    assert t_last > 0.55 and abs(p_last.mean()) < 0.01 * scale and p_last.std() < 0.01 * scale
    assert min(p.mean() for t, p in out["paper"] if t >= 0.1) < -0.05 * scale
    assert out["paper"][-1][1].std() > 5 * p_last.std()
