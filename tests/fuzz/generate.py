"""Generators of hostile cases (deterministic: ``random.Random(seed)``).

A case is a :class:`Case`: which CLI (``sph``, ``compare``, ``foam``), its argument list with the
placeholders ``{scene}``, ``{run}``, ``{out}``, ``{runs}`` filled in by the runner, and for scene cases the
bytes of the scene file. Scene cases come from the real scenes (``sph/scenes/*.toml``):

* structure-aware: the scene as a table, one to three mutations (a schema key set to a hostile value, a
  key removed or added, a region duplicated or moved out of the domain, a many-vertex or self-crossing
  polygon, a wall across the water, too many probes, ...), written back as TOML;
* byte-level: the scene's text with bytes flipped, inserted, deleted, chunks repeated, cut, or non-UTF-8
  bytes put in;
* CLI arguments: each option of the three CLIs with hostile values, unknown options, odd paths.
"""
from __future__ import annotations

import copy
import json
import math
import random
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
SCENES = REPO / "sph" / "scenes"


@dataclass
class Case:
    """One hostile input: the CLI (``sph``, ``compare``, ``foam``), its arguments, the scene file's bytes."""

    target: str
    argv: list[str]
    scene: bytes | None = None
    what: str = ""
    setup: dict = field(default_factory=dict)  # compare cases: how to damage the synthetic runs


# ------------------------------------------------------------------------------------------------ values
def hostile_values(rng: random.Random) -> list:
    """Values that break naive validation: zeros, signs, extremes, non-finite, huge integers, wrong types,
    path-like and CSV-breaking strings, deep nesting."""
    deep = 0.5
    for _ in range(rng.choice((3, 60, 400))):
        deep = [deep]
    return [0, -1, 1, 2, 0.5, 2.0, -0.05, 1e-308, 5e-324, 1e-12, 1e-7, 1e-5, 1e-3, 1e3, 1e4, 1e5, 1e6, 1e7,
            1e300, 1e308, -1e308, math.inf, -math.inf, math.nan, 10**400, -(10**400), 2**31, 2**63 - 1,
            -(2**63), "", "x", "a" * 5000, "../..", "/abs/path", "a,b", 'q"uote', "é\u2028", "run/../..", True,
            False, [], [1], [1, 2], [0.0, 0.0, 1.0], [1, 2, 3, 4], [[0, 0], [1, 1]], [[0, 0]] * 3, {}, {"a": 1},
            deep, ["x", "y"], [math.nan, 1.0], [math.inf, 0.0, 1.0, 1.0]]


# --------------------------------------------------------------------------------------------- TOML out
_BARE = re.compile(r"[A-Za-z0-9_-]+")


def _key(k: str) -> str:
    return k if _BARE.fullmatch(k) else json.dumps(k)


def _val(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        if _deep_list(v):
            return _nested_text(v)
        return "[" + ", ".join(_val(e) for e in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_key(k)} = {_val(e)}" for k, e in v.items()) + "}"
    raise TypeError(type(v))


def _deep_list(v) -> bool:
    d = 0
    while isinstance(v, list) and v:
        v = v[0]
        d += 1
    return d > 200


def dumps(data: dict) -> str:
    """A table as TOML (tables as [headers], arrays of tables as [[headers]], the rest inline)."""
    out: list[str] = []

    def table(prefix: str, d: dict) -> None:
        subs = []
        for k, v in d.items():
            if isinstance(v, dict) and v and not prefix.count(".") > 3:
                subs.append(("t", k, v))
            elif isinstance(v, list) and v and all(isinstance(e, dict) for e in v):
                subs.append(("a", k, v))
            elif isinstance(v, list) and _deep_list(v):
                out.append(f"{_key(k)} = {_nested_text(v)}")
            else:
                out.append(f"{_key(k)} = {_val(v)}")
        for kind, k, v in subs:
            name = f"{prefix}.{_key(k)}" if prefix else _key(k)
            if kind == "t":
                out.append(f"\n[{name}]")
                table(name, v)
            else:
                for e in v:
                    out.append(f"\n[[{name}]]")
                    table(name, e)

    table("", data)
    return "\n".join(out) + "\n"


def _nested_text(v) -> str:
    d = 0
    while isinstance(v, list) and v:
        v = v[0]
        d += 1
    return "[" * d + _val(v) + "]" * d


# ---------------------------------------------------------------------------------------- scene mutation
def real_scenes() -> dict[str, dict]:
    """The real scenes, parsed (name -> table)."""
    return {p.stem: tomllib.loads(p.read_text()) for p in sorted(SCENES.glob("*.toml"))}


def schema_paths(scene: dict) -> list[str]:
    """Concrete dotted paths for the schema keys that apply to this scene (``fluid[]`` -> ``fluid.0``,
    ``*`` -> an existing name or a new one)."""
    from sph.scene import schema  # noqa: PLC0415 - the generic rows and the weir section's

    weir = "weir" in scene
    out = []
    for k in schema():
        top = k.key.split(".")[0].split("[")[0]
        if weir and top in ("fluid", "walls", "inlets", "outlets"):
            continue
        if not weir and top == "weir":
            continue
        path = k.key.replace("[]", ".0")
        if "*" in path:
            head = path.split(".*")[0]
            node = scene
            for p in head.split("."):
                node = node.get(p, {}) if isinstance(node, dict) else {}
            name = next(iter(node), "A2") if isinstance(node, dict) else "A2"
            path = path.replace("*", name, 1).replace("*", "Q")
        out.append(path)
    return out


def _set(d: dict, path: str, value) -> None:
    parts = path.split(".")
    node = d
    for p in parts[:-1]:
        if isinstance(node, list):
            i = int(p) if p.isdigit() else 0
            while len(node) <= i:
                node.append({})
            node = node[i]
            continue
        nxt = node.get(p)
        if nxt is None or not isinstance(nxt, (dict, list)):
            nxt = [] if parts[parts.index(p) + 1].isdigit() else {}
            node[p] = nxt
        node = nxt
    last = parts[-1]
    if isinstance(node, list):
        i = int(last) if last.isdigit() else 0
        while len(node) <= i:
            node.append({})
        node[i] = value
    elif isinstance(node, dict):
        node[last] = value


def _delete(d: dict, rng: random.Random) -> None:
    paths = []

    def walk(node, prefix):
        if isinstance(node, dict):
            for k, v in node.items():
                paths.append((node, k))
                walk(v, f"{prefix}.{k}")
        elif isinstance(node, list):
            for e in node:
                walk(e, prefix)

    walk(d, "")
    if paths:
        node, k = rng.choice(paths)
        del node[k]


def _circle(n: int, cx: float, cy: float, r: float) -> list[list[float]]:
    return [[cx + r * math.cos(2 * math.pi * i / n), cy + r * math.sin(2 * math.pi * i / n)] for i in range(n)]


def _structural(d: dict, rng: random.Random) -> str:
    """A mutation of the scene's structure; returns what it did."""
    weir = "weir" in d
    choices = ["dup_fluid", "fluid_out", "many_vertices", "self_cross", "wall_across", "many_probes",
               "probe_comma", "no_gravity", "far_coords", "zero_inlet", "tiny_domain", "huge_domain",
               "fine_dx", "long_name", "bad_name", "steady_probe"]
    if weir:
        choices = ["geo_zero", "geo_neg", "geo_huge", "fine_dx", "no_gravity", "bad_case", "long_name",
                   "bad_name", "inflow", "z_out"]
    m = rng.choice(choices)
    fl = d.setdefault("fluid", [{"box": [0.0, 0.0, 0.5, 0.5]}]) if not weir else None
    if m == "dup_fluid":
        fl.append(copy.deepcopy(fl[0]))
    elif m == "fluid_out":
        d["domain"] = [10.0, 10.0, 12.0, 12.0]
    elif m == "many_vertices":
        n = rng.choice((100, 3000, 4096, 4097, 6000))
        f = fl[0]
        f.pop("box", None)
        f["polygon"] = _circle(n, 0.3, 0.5, 0.25)
    elif m == "self_cross":
        f = fl[0]
        f.pop("box", None)
        f["polygon"] = [[0, 0], [0.5, 0.5], [0.5, 0], [0, 0.5]]
    elif m == "wall_across":
        d.setdefault("walls", []).append({"name": "cut", "polyline": [[0.25, -0.5], [0.25, 3.0]]})
    elif m == "many_probes":
        d["probes"] = [{"name": f"p{i}", "x": 0.1 * i} for i in range(rng.choice((16, 17, 100)))]
    elif m == "probe_comma":
        d["probes"] = [{"name": rng.choice(("a,b", "x" * 64, "t", "", "a\nb")), "x": 0.1}]
    elif m == "no_gravity":
        d.setdefault("physics", {})["gravity"] = [0.0, 0.0]
        d["physics"]["c0"] = 0.0
    elif m == "far_coords":
        s = rng.choice((1e4, 1e5, 1e6, 1e15))
        fl[0].pop("polygon", None)
        fl[0]["box"] = [s, s, s + 0.5, s + 0.5]
    elif m == "zero_inlet":
        d["inlets"] = [{"p0": [0.0, 0.0], "p1": [0.0, 0.0], "q": 0.1}]
    elif m == "tiny_domain":
        d["domain"] = [0.0, 0.0, 1e-9, 1e-9]
    elif m == "huge_domain":
        d["domain"] = [-1e5, -1e5, 1e5, 1e5]
    elif m == "fine_dx":
        d.setdefault("numerics", {})["dx"] = rng.choice((1e-5, 1e-4, 1e-3, 2e-3))
    elif m == "long_name":
        d["name"] = "n" * rng.choice((63, 64, 1100))
    elif m == "bad_name":
        d["name"] = rng.choice(("../..", "/tmp/x", "a/b", ".", "..", "", " ", "x\x00y", "-o"))
    elif m == "steady_probe":
        d.setdefault("run", {})["until_steady"] = True
        d["run"]["steady"] = {"probe": rng.choice(("nope", "", "column"))}
    elif m in ("geo_zero", "geo_neg", "geo_huge"):
        dom = d["weir"].get("domain", "trim")
        key = rng.choice(("width", "P", "L_res", "t_plate", "x_down", "y_down", "y_top", "x_gauge", "nope"))
        v = {"geo_zero": 0.0, "geo_neg": -rng.choice((0.1, 1.0, 5.0)), "geo_huge": rng.choice((5.0, 1e3, 1e9))}[m]
        d["weir"].setdefault(dom, {}).setdefault("geo", {})[key] = v
    elif m == "bad_case":
        d["weir"]["case"] = rng.choice(("C9", "", "A2 ", "a2"))
    elif m == "inflow":
        d["weir"][rng.choice(("inflow_top", "inflow_level"))] = rng.choice((-5.0, 0.0, 0.5, 50.0, math.nan))
    elif m == "z_out":
        d["weir"]["z"] = rng.choice((0.1, 1.0, 2.8, 3.7, 10.0))
    return m


def _edge_value(d: dict, rng: random.Random) -> tuple[str, float]:
    """A schema key with a range and a value at its edges (lo, hi, a hair inside or outside) or
    log-uniformly inside it; ('', 0) if the scene has no such key."""
    from sph.scene import schema  # noqa: PLC0415 - the generic rows and the weir section's

    keys = {k.key.replace("[]", ".0"): k for k in schema() if k.type == "float" and (k.lo is not None or k.hi is not None)}
    paths = [p for p in schema_paths(d) if p in keys]
    if not paths:
        return "", 0.0
    path = rng.choice(paths)
    k = keys[path]
    lo = k.lo if k.lo is not None else -1e6
    hi = k.hi if k.hi is not None else 1e6
    eps = 1e-9
    choices = [lo, hi, lo * (1 + eps) + eps, hi * (1 - eps), lo * (1 - eps) - eps, hi * (1 + eps) + eps]
    if lo > 0 and hi > lo:
        choices.append(math.exp(rng.uniform(math.log(lo), math.log(hi))))
    else:
        choices.append(rng.uniform(lo, hi))
    return path, float(rng.choice(choices))


def _tiny_run(d: dict) -> None:
    """Keep an accepted case short: little simulated time (the runner also caps the core's steps)."""
    r = d.setdefault("run", {})
    if isinstance(r, dict):
        t = r.get("t_end")
        if isinstance(t, (int, float)) and not isinstance(t, bool) and math.isfinite(t) and 0 < t:
            r["t_end"] = min(t, 0.05)


def scene_case(rng: random.Random, scenes: dict[str, dict], weir: bool = False) -> Case:
    """A structure-aware mutation of a real scene (the weir scene if ``weir``, else another one)."""
    names = [n for n in scenes if (n == "weir") == weir]
    name = rng.choice(names)
    d = copy.deepcopy(scenes[name])
    _tiny_run(d)
    whats = []
    for _ in range(rng.choice((1, 1, 1, 2, 3))):
        r = rng.random()
        if rng.random() < 0.25:  # mild: a number at, just inside or just outside its schema range
            path, v = _edge_value(d, rng)
            if path:
                _set(d, path, v)
                whats.append(f"{path}={v!r} (range edge)")
                continue
        if r < 0.55:
            path = rng.choice(schema_paths(d))
            v = rng.choice(hostile_values(rng))
            _set(d, path, copy.deepcopy(v))
            whats.append(f"{path}={_val(v)[:40]}")
        elif r < 0.65:
            _delete(d, rng)
            whats.append("delete")
        elif r < 0.7:
            _set(d, rng.choice(("numerics.kernal", "nope", "run.steady.x", "physics.rho")), 1.0)
            whats.append("unknown key")
        else:
            try:
                whats.append(_structural(d, rng))
            except (TypeError, AttributeError, KeyError, IndexError, ValueError):  # an earlier mutation broke
                whats.append("structural skipped")                               # the table it needs
    if "weir" in d:
        d.setdefault("weir", {})
        if isinstance(d["weir"], dict):
            d["weir"].setdefault("geometry", "meshes/weir.geo")
    try:
        text = dumps(d)
    except (TypeError, RecursionError):
        text = dumps(scenes[name])
    return Case("sph", ["run", "{scene}", "-o", "{run}"], text.encode("utf-8", "surrogatepass"),
                f"{name}: " + "; ".join(whats))


def byte_case(rng: random.Random, scenes: dict[str, dict]) -> Case:
    """A byte-level mutation of a real scene file."""
    path = rng.choice(sorted(SCENES.glob("*.toml")))
    b = bytearray(path.read_bytes())
    whats = []
    for _ in range(rng.choice((1, 2, 4, 8))):
        op = rng.choice(("flip", "insert", "delete", "repeat", "cut", "nonutf8", "nul", "bracket"))
        i = rng.randrange(len(b)) if b else 0
        if op == "flip" and b:
            b[i] ^= 1 << rng.randrange(8)
        elif op == "insert":
            b[i:i] = bytes(rng.choice(b"=[]{}\"'.,#\n 0123456789e+-_") for _ in range(rng.randrange(1, 6)))
        elif op == "delete" and b:
            del b[i:i + rng.randrange(1, 20)]
        elif op == "repeat" and b:
            j = min(len(b), i + rng.randrange(1, 200))
            b[i:i] = b[i:j] * rng.randrange(1, 5)
        elif op == "cut":
            del b[i:]
        elif op == "nonutf8":
            b[i:i] = bytes(rng.choice((b"\xff", b"\xc3\x28", b"\xed\xa0\x80", b"\xfe\xfe")))
        elif op == "nul":
            b[i:i] = b"\x00"
        elif op == "bracket":
            b[i:i] = b"x = " + b"[" * rng.choice((10, 1000, 5000))
        whats.append(op)
    return Case("sph", ["run", "{scene}", "-o", "{run}"], bytes(b), f"{path.stem} bytes: " + ",".join(whats))


# ---------------------------------------------------------------------------------------------- CLI args
_NUMS = ["0", "-1", "1", "0.04", "1e-6", "1e-308", "1e308", "inf", "-inf", "nan", "x", "", "1e400", "9" * 400,
         "100000", "2147483648", "-2147483649", "0x10", "1_000"]
# paths: the case's own directory and harmless ones (nothing here may be replaced even if a check failed)
_PATHS = ["{run}", "/", "/proc/self", "", "{run}/../..", "/nonexistent/dir/x", "{scene}", "a" * 5000]


def sph_cli_case(rng: random.Random) -> Case:
    """Arguments of ``python -m sph`` (the dam-break scene as the scene, a fresh run directory)."""
    cmd = rng.choice(("run", "weir", "resolve", "bench", "scene", "nope", ""))
    argv = [cmd] if cmd else []
    if cmd == "run":
        argv += [rng.choice(("{scene}", "/dev/zero", "/", "/nonexistent.toml", "{run}")), "-o", "{run}"]
    elif cmd == "resolve":
        argv += ["{scene}", "-o", rng.choice(("{run}/scene.json", "/", "{scene}", "{run}"))]
    elif cmd == "weir":
        argv += ["--check", "-o", "{run}"]
    elif cmd == "bench":
        argv += ["--steps", rng.choice(("1", "0", "-5", "x", "1e9")), "--dx", rng.choice(("0.2", "0", "nan", "1e-5")),
                 "--threads", rng.choice(("1", "0", "100000", "2147483648"))]
    elif cmd == "scene":
        argv += [rng.choice(("--help-keys", "--nope"))]
    opts = {"run": ["--threads", "--set", "--force", "--check", "--max-steps", "--until-steady", "--resume"],
            "weir": ["--case", "--Q", "--z", "--dx", "--domain", "--t-end", "--threads", "--set", "--fixed",
                     "--scene", "--resume"],
            "resolve": ["--set"]}.get(cmd, ["--nope"])
    for _ in range(rng.randrange(0, 4)):
        o = rng.choice(opts)
        argv.append(o)
        if o in ("--force", "--check", "--until-steady", "--fixed", "--nope"):
            continue
        if o == "--set":
            argv.append(rng.choice(("numerics.dx=0.05", "numerics.dx=nan", "=", "a..b=1", "numerics=1",
                                    "fluid.7.box=[0,0,1,1]", "run.t_end=[[[[1]]]]", "x" * 3000 + "=1",
                                    "numerics.dx=" + "[" * 3000, "name=\"../..\"")))
        elif o in ("--resume", "--scene"):
            argv.append(rng.choice(_PATHS))
        elif o == "--case":
            argv.append(rng.choice(("A2", "B1", "C9", "", "A2\"")))
        elif o == "--domain":
            argv.append(rng.choice(("trim", "full", "half")))
        else:
            argv.append(rng.choice(_NUMS))
    if cmd in ("run", "weir") and "--check" not in argv and "--max-steps" not in argv:
        argv += ["--check"]
    return Case("sph", argv, None, "sph cli: " + " ".join(argv)[:120])


def foam_cli_case(rng: random.Random) -> Case:
    """Arguments of ``python -m foam_cases`` (validation only: --check, interFoam is never started)."""
    argv = ["--check", "-o", rng.choice(("{run}", "{run}", "/", "/proc", "{scene}"))]
    opts = ["--case", "--Q", "--z", "--init", "--cell", "--np", "--t-end", "--no-stop", "--L-res", "--y-down",
            "--lc-far", "--lc-plate", "--grow", "--force", "--resume", "--nope"]
    for _ in range(rng.randrange(1, 5)):
        o = rng.choice(opts)
        argv.append(o)
        if o in ("--no-stop", "--force", "--nope"):
            continue
        if o == "--case":
            argv.append(rng.choice(("A2", "B1", "C9", "")))
        elif o == "--init":
            argv.append(rng.choice(("case", "rehbock", "x")))
        elif o == "--resume":
            argv.append(rng.choice(_PATHS))
        elif o == "--np":
            argv.append(rng.choice(("1", "2", "0", "-1", "100000", "x", "2147483648")))
        else:
            argv.append(rng.choice(_NUMS))
    return Case("foam", argv, None, "foam cli: " + " ".join(argv)[:120])


_DAMAGE = ["none", "window_text", "window_short", "timestep_text", "h_over_dx_text", "wall_bad", "wall_text",
           "probes_cut_row", "probes_half", "summary_missing", "summary_nonutf8", "summary_deep", "dx_zero",
           "pvd_garbage", "q_text", "Q_text", "mean_text", "health_text", "particles_text", "failure_text"]


def compare_case(rng: random.Random) -> Case:
    """``python -m compare`` on a synthetic SPH run damaged one way, with hostile options."""
    damage = rng.choice(_DAMAGE)
    out = rng.choice(("{out}", "{out}", "{runs}/sph", "{runs}/sph/snapshots", "{runs}", "/", "{scene}"))
    argv = ["{runs}/sph", "-o", out, "--max-frames", rng.choice(("1", "1", "0", "-1", "x", "2147483648"))]
    if rng.random() < 0.3:
        argv += ["--window", rng.choice(_NUMS), rng.choice(_NUMS)]
    return Case("compare", argv, None, f"compare: {damage}: " + " ".join(argv), setup={"damage": damage})


# ---------------------------------------------------------------------------------------------- the mix
def cases(n: int, seed: int = 0, weir_share: float = 0.08) -> list[Case]:
    """n cases: about 55 % scene mutations (weir_share of them on the weir scene), 15 % byte-level, 15 %
    sph CLI, 8 % foam CLI, 7 % compare."""
    rng = random.Random(seed)
    scenes = real_scenes()
    out = []
    for _ in range(n):
        r = rng.random()
        if r < 0.55:
            out.append(scene_case(rng, scenes, weir=rng.random() < weir_share))
        elif r < 0.70:
            out.append(byte_case(rng, scenes))
        elif r < 0.85:
            out.append(sph_cli_case(rng))
        elif r < 0.93:
            out.append(foam_cli_case(rng))
        else:
            out.append(compare_case(rng))
    return out


def foam_parameter_cases(n: int, seed: int = 0) -> list[dict]:
    """Keyword sets for ``foam_cases.case.Parameters``: one to three fields set to hostile values."""
    import dataclasses  # noqa: PLC0415

    from foam_cases.case import Parameters  # noqa: PLC0415

    rng = random.Random(seed)
    names = [f.name for f in dataclasses.fields(Parameters)]
    out = []
    for _ in range(n):
        kw = {}
        for _ in range(rng.choice((1, 1, 2, 3))):
            v = rng.choice(hostile_values(rng))
            kw[rng.choice(names)] = v if not isinstance(v, (list, dict)) else copy.deepcopy(v)
        out.append(kw)
    return out
