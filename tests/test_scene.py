"""sph.scene: validation (one message naming the key, exit 2, no run dir), defaults, presets, --set."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from sph import scene as S

REPO = Path(__file__).resolve().parent.parent
GOOD = """
name = "box"
[numerics]
dx = 0.05
[run]
t_end = 0.1
[[fluid]]
box = [0.0, 0.0, 0.5, 0.5]
[[walls]]
polyline = [[0.0, 1.0], [0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]
[[probes]]
name = "level"
x = 0.25
"""


def _write(tmp_path: Path, text: str, name: str = "scene.toml") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "sph", *args], cwd=REPO, capture_output=True, text=True)


# (case id, text transform of GOOD, key the message must name, fragment of the value it must show)
BAD = [
    ("unknown key", lambda s: s.replace("dx = 0.05", "dx = 0.05\nkernal = 'cubic_spline'"), "numerics.kernal",
     "'cubic_spline'"),
    ("wrong type", lambda s: s.replace("dx = 0.05", 'dx = "fine"'), "numerics.dx", "'fine'"),
    ("missing value", lambda s: s.replace("dx = 0.05", ""), "numerics.dx", None),
    ("negative dx", lambda s: s.replace("dx = 0.05", "dx = -0.05"), "numerics.dx", "-0.05"),
    ("zero dx", lambda s: s.replace("dx = 0.05", "dx = 0"), "numerics.dx", "0"),
    ("no fluid", lambda s: s.replace("[[fluid]]\nbox = [0.0, 0.0, 0.5, 0.5]\n", ""), "fluid", "[]"),
    ("self-crossing wall", lambda s: s.replace("[[0.0, 1.0], [0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]",
                                               "[[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]]"),
     "walls[0].polyline", "[[0.0, 0.0]"),
    ("wall folding back", lambda s: s.replace("[[0.0, 1.0], [0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]",
                                              "[[0.0, 0.0], [1.0, 0.0], [0.5, 0.0]]"), "walls[0].polyline", None),
    ("unknown preset", lambda s: s.replace("dx = 0.05", 'dx = 0.05\npreset = "magic"'), "numerics.preset",
     "'magic'"),
    ("unknown kernel", lambda s: s.replace("dx = 0.05", 'dx = 0.05\nkernel = "gaussian"'), "numerics.kernel",
     "'gaussian'"),
    ("unknown boundary", lambda s: s.replace("dx = 0.05", 'dx = 0.05\nboundary = "ghost"'), "numerics.boundary",
     "'ghost'"),
    ("empty box", lambda s: s.replace("box = [0.0, 0.0, 0.5, 0.5]", "box = [0.5, 0.0, 0.0, 0.5]"), "fluid[0].box",
     "[0.5"),
    ("self-crossing fluid polygon", lambda s: s.replace("box = [0.0, 0.0, 0.5, 0.5]",
                                                        "polygon = [[0, 0], [0.5, 0.5], [0.5, 0], [0, 0.5]]"),
     "fluid[0].polygon", None),
    ("bool for a number", lambda s: s.replace("t_end = 0.1", "t_end = true"), "run.t_end", "true"),
    ("missing table", lambda s: s.replace("[run]\nt_end = 0.1\n", ""), "run", None),
    ("unknown steady probe", lambda s: s.replace("t_end = 0.1", 't_end = 0.1\nsteady = {probe = "nope"}'),
     "run.steady.probe", "'nope'"),
    ("bad TOML", lambda s: s + "\n[[[", "-", None),
]


@pytest.mark.parametrize("case,edit,key,got", BAD, ids=[b[0] for b in BAD])
def test_bad_scene_stops_with_one_message(tmp_path, case, edit, key, got):
    f = _write(tmp_path, edit(GOOD))
    run = tmp_path / "run"
    r = _cli("run", str(f), "-o", str(run))
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert lines[0].startswith(f"{f}: {key}: "), lines[0]
    if got is not None:
        assert f"(got {got}" in lines[0], lines[0]
    assert not run.exists()
    assert r.stdout == ""


def test_bad_scene_resolve_writes_nothing(tmp_path):
    f = _write(tmp_path, GOOD.replace("dx = 0.05", "dx = -1"))
    out = tmp_path / "scene.json"
    r = _cli("resolve", str(f), "-o", str(out))
    assert r.returncode == 2 and "numerics.dx" in r.stderr
    assert not out.exists()


def test_bad_override(tmp_path):
    f = _write(tmp_path, GOOD)
    with pytest.raises(S.SceneError, match=r"numerics\.dx: must be >= 1e-05, <= 10 \[m\] \(got -0\.1\)"):
        S.load(f, ["numerics.dx=-0.1"])
    with pytest.raises(S.SceneError, match=r"numerics\.dxx: unknown key"):
        S.load(f, ["numerics.dxx=0.1"])


def test_defaults_fill_every_contract_key(tmp_path):
    f = _write(tmp_path, GOOD)
    r = S.resolve(S.load(f), f)
    assert r["format"] == S.FORMAT and r["name"] == "box"
    assert set(r) == {"format", "name", "source", "physics", "numerics", "checks", "run", "domain", "fluid",
                      "walls", "inlets", "outlets", "probes"}
    assert r["checks"] == {"energy_gain": 0.01, "mach": 1.0, "density_error": 0.2}  # SCENE.md "Health checks"
    assert r["physics"] == {"rho0": 1000.0, "gravity": [0.0, -9.81], "gamma": 7.0, "c0": 0.0, "c0_vmax": 0.0,
                            "nu": 1e-6}
    n = r["numerics"]
    assert (n["h_over_dx"], n["cfl"], n["integrator"], n["smoothing_length"]) == (1.3, 0.2, "rk2", "constant")
    assert r["run"]["steady"] == {"probe": "level", "window": 2.0, "tol": 0.003, "t_min": 0.0}
    assert r["fluid"][0]["free_surface"] == 0.5  # top of the region
    assert r["fluid"][0]["polygon"] == [[0.0, 0.0], [0.5, 0.0], [0.5, 0.5], [0.0, 0.5]]
    x0, y0, x1, y1 = r["domain"]  # bounding box of the geometry plus a margin
    assert x0 < 0.0 and y0 < 0.0 and x1 > 1.0 and y1 > 1.0
    # round trip through JSON (what the core reads)
    out = tmp_path / "scene.json"
    S.write_json(r, out)
    assert json.loads(out.read_text()) == r


def test_presets(tmp_path):
    f = _write(tmp_path, GOOD)
    paper = S.resolve(S.load(f), f)["numerics"]
    assert {k: paper[k] for k in S.PRESETS["paper"]} == {
        "kernel": "cubic_spline", "viscosity": "artificial", "alpha": 0.1, "beta": 0.0, "boundary": "repulsive",
        "density": "continuity", "integrator": "rk2", "wall_contact": 0.0,
        "volume_relax": 0.0}  # the paper's formulation: no contact force, no volume correction
    imp = S.resolve(S.load(f, ['numerics.preset="improved"']), f)["numerics"]
    assert (imp["kernel"], imp["viscosity"], imp["boundary"], imp["density"]) == (
        "wendland_c2", "laminar", "dynamic", "delta")
    assert (imp["integrator"], imp["wall_contact"]) == ("symplectic", 0.25)
    # a key given in the scene wins over its preset
    mix = S.resolve(S.load(f, ['numerics.preset="improved"', 'numerics.kernel="cubic_spline"']), f)["numerics"]
    assert mix["kernel"] == "cubic_spline" and mix["boundary"] == "dynamic"


def test_inlet_defaults_and_polygon_orientation(tmp_path):
    text = GOOD + """
[[inlets]]
p0 = [0.0, 0.0]
p1 = [0.0, 0.4]
q = 0.2
[[outlets]]
box = [0.9, 0.0, 1.0, 0.1]
"""
    text = text.replace("box = [0.0, 0.0, 0.5, 0.5]", "polygon = [[0, 0], [0, 0.5], [0.5, 0.5], [0.5, 0]]")
    f = _write(tmp_path, text)
    r = S.resolve(S.load(f), f)
    inl = r["inlets"][0]
    assert inl["normal"] == [-1.0, 0.0]  # left of p0 -> p1
    assert inl["free_surface"] == 0.4 and inl["q"] == 0.2
    assert S._area(r["fluid"][0]["polygon"]) > 0  # counter-clockwise after resolution
    assert r["outlets"][0]["box"] == [0.9, 0.0, 1.0, 0.1]


def test_self_crossing_detector():
    assert S._self_crossing([[0, 0], [1, 0], [1, 1], [0, 1]], closed=True) == ""
    assert S._self_crossing([[0, 0], [1, 1], [1, 0], [0, 1]], closed=True) != ""
    assert S._self_crossing([[0, 1], [0, 0], [1, 0], [1, 1]], closed=False) == ""
    assert S._self_crossing([[0, 0], [2, 0], [2, 1], [1, 1], [1, -1]], closed=False) != ""
    assert S._self_crossing([[0, 0], [1, 0], [1, 1], [0, 0]], closed=False) != ""  # touches its start


def test_help_keys_documents_every_key():
    r = _cli("scene", "--help-keys")
    assert r.returncode == 0
    for k in S.SCHEMA:
        assert k.key in r.stdout
    assert "numerics.preset" in r.stdout and "paper | improved" in r.stdout


def test_shipped_scenes_resolve(tmp_path):
    for name in ("still_water", "dambreak", "bench_dambreak", "weir"):
        f = REPO / "sph" / "scenes" / f"{name}.toml"
        r = S.resolve(S.load(f), f)
        assert r["fluid"] and r["walls"], name


def test_dambreak_is_martin_moyce_column():
    f = REPO / "sph" / "scenes" / "dambreak.toml"
    r = S.resolve(S.load(f), f)
    xs = [p[0] for p in r["fluid"][0]["polygon"]]
    ys = [p[1] for p in r["fluid"][0]["polygon"]]
    a = max(xs) - min(xs)
    assert max(ys) - min(ys) == pytest.approx(2 * a)  # column a x 2a (n^2 = 2)
