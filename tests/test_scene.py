"""sph.scene: validation (one message naming the key, exit 2, no run dir), defaults, presets, --set."""
from __future__ import annotations

import json
import math
import os
import re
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
                      "walls", "inlets", "outlets", "probes", "refine"}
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
        "density": "continuity", "integrator": "rk2", "wall_contact": 0.0}  # the paper's formulation: no contact force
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
    for k in S.schema():  # the generic rows and the weir's section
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


# ------------------------------------------------------------------------------- one table, two readers
SPH = Path(os.environ.get("SPH_TEST_CORE", REPO / "build" / "sph")).resolve()
OPEN = GOOD + """
[[inlets]]
p0 = [0.0, 0.0]
p1 = [0.0, 0.4]
q = 0.2
[[outlets]]
box = [0.9, 0.0, 1.0, 0.1]
"""


@pytest.fixture(scope="module")
def resolved(tmp_path_factory) -> dict:
    """a resolved scene.json with one item in every array (the coarse weir: fluid, walls, an inlet, an
    outlet, a probe, refinement boxes), and the core built"""
    subprocess.run(["make", "-s", "-C", str(REPO), "build/sph"], check=True, capture_output=True)
    out = tmp_path_factory.mktemp("weir") / "scene.json"
    r = _cli("resolve", str(REPO / "sph" / "scenes" / "weir.toml"), "-o", str(out), "--set", "numerics.dx=0.08",
             "--set", "run.t_end=0.05", "--set", "weir.refine=1.0")
    assert r.returncode == 0, r.stderr
    sc = json.loads(out.read_text())
    assert all(sc[k] for k in ("fluid", "walls", "inlets", "outlets", "probes", "refine"))
    return sc


def _core(tmp: Path, sc: dict) -> subprocess.CompletedProcess:
    tmp.mkdir(parents=True, exist_ok=True)
    (tmp / "scene.json").write_text(json.dumps(sc))
    return subprocess.run([str(SPH), str(tmp / "scene.json"), "--quiet", "--threads", "1", "--max-steps", "1"],
                          capture_output=True, text=True, timeout=120)


def _concrete(key: str) -> tuple[list, str]:
    """the first instance of a schema key in a resolved scene: (path of dict keys / indices, its name in a
    message)"""
    path: list = []
    for part in key.split("."):
        if part.endswith("[]"):
            path += [part[:-2], 0]
        else:
            path.append(part)
    return path, key.replace("[]", "[0]")


def _parent(sc: dict, path: list):
    node = sc
    for p in path[:-1]:
        node = node[p]
    return node


def test_the_front_end_writes_every_key_of_the_table(resolved):
    """scene.json holds exactly the rows of sph/scene_keys.toml whose side is both or json (in their order)"""
    def keys(node, generic: str) -> list[str]:
        out = []
        for k, v in node.items():
            g = f"{generic}.{k}" if generic else k
            out.append(g)
            if isinstance(v, dict):
                out += keys(v, g)
            elif isinstance(v, list) and v and isinstance(v[0], dict):
                out += keys(v[0], g + "[]")
        return out

    assert keys(resolved, "") == [k.key for k in S.JSON_KEYS]


def test_the_core_requires_every_key_of_the_table(resolved, tmp_path):
    """each key of the table, dropped from a good scene.json, is refused by the core, naming it"""
    for i, k in enumerate(S.JSON_KEYS):
        sc = json.loads(json.dumps(resolved))
        path, name = _concrete(k.key)
        del _parent(sc, path)[path[-1]]
        r = _core(tmp_path / f"k{i}", sc)
        assert r.returncode == 2 and r.stderr.startswith(f"scene.json: {name}: missing"), (k.key, r.stderr)
    sc = json.loads(json.dumps(resolved))
    sc["numerics"]["kernal"] = "cubic_spline"  # one key more than the table
    r = _core(tmp_path / "unknown", sc)
    assert r.returncode == 2 and r.stderr.startswith("scene.json: numerics.kernal: unknown key"), r.stderr


def _outside(k) -> list[float]:
    """the values just outside a row's range: the excluded lower bound itself, or the next double below /
    above the included bound"""
    out = []
    if k.lo is not None and math.isfinite(k.lo):
        out.append(k.lo if k.lo_open else math.nextafter(k.lo, -math.inf))
    if k.hi is not None and math.isfinite(k.hi):
        out.append(math.nextafter(k.hi, math.inf))
    return out


def _with(value_of_row, k, v):
    """the value of a row with one number replaced by v (the first component; the last for an upper bound of
    a box, so that the box stays ordered)"""
    x = json.loads(json.dumps(value_of_row))
    if k.type == "float":
        return v
    if k.type in ("vec2", "box"):
        x[2 if k.type == "box" and v > 0 else 0] = v
        return x
    x[0][0] = v  # polygon, polyline: the first point's x
    return x


RANGED = [k for k in S.JSON_KEYS if _outside(k)]


def test_every_ranged_key_has_a_row():
    # the yardstick of the next test: the numbers of scene.json that have a range in the table
    assert {"numerics.dx", "numerics.delta", "run.steady.t_min", "run.snapshot_interval", "physics.gravity",
            "fluid[].polygon", "probes[].x", "inlets[].q"} <= {k.key for k in RANGED}


@pytest.mark.parametrize("k", RANGED, ids=[k.key for k in RANGED])
def test_core_and_front_end_refuse_the_same_values(resolved, tmp_path, k):
    """a value just outside the row's range: the core refuses it naming scene.json and the key, and the front
    end refuses it naming the scene file and the key (before the core runs)"""
    # OPEN with a refinement box, which needs dynamic walls (the improved preset)
    toml = _write(tmp_path, OPEN.replace("dx = 0.05", 'dx = 0.05\npreset = "improved"')
                  + "[[refine]]\nbox = [0.5, 0.0, 1.0, 1.0]\n")
    good = S.load(toml)  # the validated scene file (defaults filled in)
    for j, v in enumerate(_outside(k)):
        sc = json.loads(json.dumps(resolved))
        path, name = _concrete(k.key)
        _parent(sc, path)[path[-1]] = _with(_parent(sc, path)[path[-1]], k, v)
        r = _core(tmp_path / f"core{j}", sc)
        assert r.returncode == 2 and r.stderr.startswith(f"scene.json: {name}: "), (k.key, v, r.stderr)
        assert not (tmp_path / f"core{j}" / "log.txt").exists()
        # the front end, the same value in the scene file (a --set override of the user's TOML)
        base = _parent(good, path).get(path[-1])
        if base is None:  # computed during resolution (domain, free_surface, normal, polygon): the resolved one
            base = _parent(S.resolve(S.load(toml), toml), path)[path[-1]]
        if k.key == "fluid[].polygon":
            base = [list(p) for p in base]
        ov = ".".join(str(p) for p in path) + "=" + _toml(_with(base, k, v))
        with pytest.raises(S.SceneError) as e:
            S.resolve(S.load(toml, [ov]), toml)
        assert str(e.value).startswith(f"{toml}: {name}: "), (ov, str(e.value))


def _toml(v) -> str:
    if isinstance(v, list):
        return "[" + ", ".join(_toml(e) for e in v) + "]"
    return repr(float(v))


SCHEME_LINE = re.compile(r'^SCHEME\((\w+), *\w+, *"([^"]+)", *\w+\)')


def test_every_scheme_of_schemes_def_is_a_valid_scene_value(tmp_path):
    """each entry of sph/schemes.def (read here with its own pattern) is accepted by the front end for its
    group's key, and the scene.json it resolves to carries it"""
    entries = [m.groups() for m in map(SCHEME_LINE.match, (REPO / "sph" / "schemes.def").read_text().splitlines())
               if m]
    assert len(entries) >= 11 and {g for g, _ in entries} == {
        "KERNEL", "VISCOSITY", "BOUNDARY", "DENSITY", "INTEGRATOR", "SMOOTHING"}
    key_of = {k.schemes: k.key for k in S.SCHEMA if k.schemes}
    f = _write(tmp_path, GOOD)
    for group, name in entries:
        key = key_of[group]
        r = S.resolve(S.load(f, [f'{key}="{name}"']), f)
        assert r["numerics"][key.split(".")[1]] == name, (group, name)


def test_a_scheme_added_to_schemes_def_needs_no_python_edit(tmp_path):
    """a new SCHEME line makes its name an allowed value of its group's key (the table reads the file)"""
    from sph import schema

    d = tmp_path / "schemes.def"
    d.write_text((REPO / "sph" / "schemes.def").read_text()
                 + 'SCHEME(KERNEL, KERNEL_NOT_YET_WRITTEN, "not_yet_written", notyet)\n')
    rows, _ = schema.read_keys(schema.SCENE_KEYS, scheme_path=d)
    kernel = next(k for k in rows if k.key == "numerics.kernel")
    assert kernel.allowed[-1] == "not_yet_written" and set(S._BY_KEY["numerics.kernel"].allowed) < set(kernel.allowed)


def test_the_generic_scene_does_not_import_the_weir():
    """layers import downwards: schema.py imports nothing of the package, scene.py nothing of weir.py"""
    import ast

    def imports(name: str) -> set[str]:
        tree = ast.parse((REPO / "sph" / name).read_text())
        out = set()
        for n in ast.walk(tree):
            if isinstance(n, ast.ImportFrom):
                out.add("." * n.level + (n.module or "") + ":" + ",".join(a.name for a in n.names))
            elif isinstance(n, ast.Import):
                out |= {a.name for a in n.names}
        return out

    assert not any(i.split(":")[0] in (".weir", "sph.weir") or i.endswith(":weir") or ",weir" in i
                   for i in imports("scene.py")), imports("scene.py")
    assert not any(i.startswith(".") or i.startswith("sph") for i in imports("schema.py")), imports("schema.py")


def test_a_scene_larger_than_the_core_reads_is_written_compact_or_refused_before_any_run_dir(tmp_path, monkeypatch):
    """scene.json is indented; where that is more than the core reads (SPH_MAX_SCENE_BYTES: a start mapped
    from another run holds one region per particle) it is written compact, and where even that is too large
    the front end refuses it, naming the size, before it creates the run directory."""
    from sph import scene as _scene
    from sph.__main__ import execute
    res = _scene.resolve(_scene.load(REPO / "sph" / "scenes" / "dambreak.toml", []), REPO / "sph" / "scenes" / "dambreak.toml")
    indented = json.dumps(res, indent=2) + "\n"
    compact = json.dumps(res, separators=(",", ":")) + "\n"
    assert _scene.scene_text(res) == indented
    monkeypatch.setattr(_scene, "CORE_SCENE_BYTES", len(compact) + 1)
    assert _scene.scene_text(res) == compact and json.loads(compact) == res
    monkeypatch.setattr(_scene, "CORE_SCENE_BYTES", len(compact) - 1)
    with pytest.raises(_scene.SceneError, match="more than the core reads"):
        _scene.scene_text(res)
    with pytest.raises(_scene.SceneError, match="more than the core reads"):
        execute(res, tmp_path / "run", threads=1, silent=True)
    assert not (tmp_path / "run").exists()
