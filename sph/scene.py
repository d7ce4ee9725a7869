"""SPH scene front end: TOML scene -> validated, resolved ``scene.json`` (the contract is sph/SCENE.md).

One schema table (:data:`SCHEMA`) drives validation, defaults and the ``--help-keys`` documentation.
A bad scene raises :class:`SceneError`, whose text is the one line ``FILE: KEY: what is wrong (got VALUE)``;
the CLI prints it and exits with status 2 before anything is created.

Public API::

    scene = load("sph/scenes/dambreak.toml", overrides=["numerics.dx=0.01"])   # -> dict, validated
    resolved = resolve(scene)                                                   # -> dict, scene.json content
    write_json(resolved, "runs/sph/dambreak/scene.json")
"""
from __future__ import annotations

import json
import math
import os
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

FORMAT = "weirlab-sph-scene/1"
MAX_PROBES = 16  # the core's limit (SPH_MAX_PROBES)
REPO = Path(__file__).resolve().parent.parent  # repository root: relative geometry paths start here

# Scheme names the C core implements (sph/SCENE.md); the scene may use only these.
KERNELS = ("cubic_spline", "wendland_c2")
VISCOSITIES = ("artificial", "laminar")
BOUNDARIES = ("repulsive", "dynamic")
DENSITIES = ("continuity", "delta")
INTEGRATORS = ("rk2", "symplectic")
SMOOTHING_LENGTHS = ("constant",)

# Presets: named sets of scheme choices; a key given in the scene overrides its preset value.
PRESETS: dict[str, dict[str, Any]] = {
    # the paper (Sect. 3.2): cubic B-spline (Eq. 12), artificial viscosity (Eqs. 13-14), repulsive fixed
    # particles (Monaghan 1994), continuity density (Eq. 9), explicit Runge-Kutta.
    "paper": {"kernel": "cubic_spline", "viscosity": "artificial", "alpha": 0.1, "beta": 0.0,
              "boundary": "repulsive", "density": "continuity", "integrator": "rk2", "wall_contact": 0.0, "volume_relax": 0.0},
    # what the paper's conclusion asks for: Wendland C2 kernel, laminar viscosity, dynamic boundary
    # particles (Crespo et al. 2007) held at short range by the wall-contact force, delta-SPH density
    # diffusion (Molteni & Colagrossi 2009), and the symplectic integrator (one force evaluation per step:
    # half the cost of RK2; the weir's head is the same within its noise, docs/validation.md).
    "improved": {"kernel": "wendland_c2", "viscosity": "laminar", "alpha": 0.0, "beta": 0.0,
                 "boundary": "dynamic", "density": "delta", "integrator": "symplectic", "wall_contact": 0.25,
                 "volume_relax": 0.0},
}

_REQUIRED = object()  # schema default: the key must be given
_AUTO = object()      # schema default: computed during resolution


class SceneError(Exception):
    """A bad scene: one message ``FILE: KEY: what is wrong (got VALUE)``."""

    def __init__(self, file: str | os.PathLike, key: str, what: str, got: Any = _REQUIRED):
        self.file, self.key, self.what, self.got = str(file), key, what, got
        text = f"{self.file}: {key}: {what}"
        if got is not _REQUIRED:
            text += f" (got {_show(got)})"
        super().__init__(text)


def _show(v: Any) -> str:
    if isinstance(v, str):
        return repr(v)
    if isinstance(v, bool):
        return "true" if v else "false"
    s = json.dumps(v) if isinstance(v, (list, dict, int, float)) else repr(v)
    return s if len(s) <= 120 else s[:117] + "..."


@dataclass(frozen=True)
class Key:
    """One schema row. ``key`` is a dotted path; ``[]`` marks the members of an array of tables and ``*``
    any name (``weir.cases.*.Q``)."""

    key: str
    type: str  # float int bool str vec2 box polygon polyline table tables pairs
    unit: str
    default: Any
    doc: str
    allowed: tuple[str, ...] | None = None
    lo: float | None = None  # inclusive lower bound unless lo_open
    hi: float | None = None
    lo_open: bool = False

    def default_text(self) -> str:
        if self.default is _REQUIRED:
            return "required"
        if self.default is _AUTO:
            return "auto"
        if self.default is _P:
            return "preset"
        if self.default is None:
            return "-"
        return _show(self.default)

    def range_text(self) -> str:
        if self.allowed:
            return " | ".join(self.allowed)
        if self.lo is None and self.hi is None:
            return ""
        lo = "" if self.lo is None else (f"> {self.lo:g}" if self.lo_open else f">= {self.lo:g}")
        hi = "" if self.hi is None else f"<= {self.hi:g}"
        return ", ".join(s for s in (lo, hi) if s)


_P = "from the preset"
SCHEMA: tuple[Key, ...] = (
    Key("name", "str", "", _AUTO, "run name (default: the scene file's stem)"),
    Key("description", "str", "", None, "free text, copied nowhere"),
    Key("domain", "box", "m", _AUTO,
        "[xmin, ymin, xmax, ymax]: fluid particles leaving it are removed and counted as lost "
        "(default: the bounding box of the geometry plus 4 smoothing lengths)"),
    Key("physics", "table", "", {}, "physical constants"),
    Key("physics.rho0", "float", "kg/m^3", 1000.0, "reference density (Eq. 7)", lo=0, lo_open=True),
    Key("physics.gravity", "vec2", "m/s^2", [0.0, -9.81], "body force per unit mass"),
    Key("physics.gamma", "float", "-", 7.0, "Tait exponent (Eq. 7)", lo=1.0, hi=20.0),
    Key("physics.c0", "float", "m/s", 0.0,
        "speed of sound (Eq. 8); 0 = automatic: 10 max(c0_vmax, sqrt(2 g H)), H the deepest fluid column",
        lo=0.0, hi=1.0e5),
    Key("physics.c0_vmax", "float", "m/s", 0.0, "expected max |v| for the automatic c0; 0 = sqrt(2 g H)",
        lo=0.0),
    Key("physics.nu", "float", "m^2/s", 1.0e-6, "kinematic viscosity (laminar viscosity only)", lo=0.0),
    Key("numerics", "table", "", _REQUIRED, "discretisation and scheme choices"),
    Key("numerics.preset", "str", "", "paper", "named set of the scheme choices below",
        allowed=tuple(PRESETS)),
    Key("numerics.dx", "float", "m", _REQUIRED, "initial particle spacing", lo=0, lo_open=True),
    Key("numerics.h_over_dx", "float", "-", 1.3, "smoothing length / dx", lo=0.8, hi=3.0),
    Key("numerics.cfl", "float", "-", 0.2, "Courant number of the time step (Monaghan 1992)", lo=0,
        lo_open=True, hi=1.0),
    Key("numerics.kernel", "str", "", _P, "smoothing kernel (cubic_spline: Eq. 12 with the 1/6 factor)",
        allowed=KERNELS),
    Key("numerics.viscosity", "str", "", _P, "artificial (Eqs. 13-14) or laminar (Morris et al. 1997)",
        allowed=VISCOSITIES),
    Key("numerics.alpha", "float", "-", _P, "artificial-viscosity alpha (Eq. 13)", lo=0.0, hi=10.0),
    Key("numerics.beta", "float", "-", _P, "artificial-viscosity beta (Eq. 13)", lo=0.0, hi=10.0),
    Key("numerics.boundary", "str", "", _P,
        "fixed boundary particles: repulsive (Monaghan 1994 Lennard-Jones) or dynamic (Crespo et al. 2007)",
        allowed=BOUNDARIES),
    Key("numerics.density", "str", "", _P, "continuity (Eq. 9) or delta (delta-SPH diffusion)",
        allowed=DENSITIES),
    Key("numerics.delta", "float", "-", 0.1, "delta-SPH coefficient", lo=0.0),
    Key("numerics.wall_contact", "float", "-", _P,
        "range of the short-range contact force of the wall polylines, in dx (0: off; sph/README.md)",
        lo=0.0, hi=0.5),
    Key("numerics.volume_relax", "float", "s", _P,
        "relaxation time of the volume correction of the continuity density towards the particle number "
        "density (0: off; sph/README.md)", lo=0.0, hi=1e6),
    Key("numerics.integrator", "str", "", _P, "time integrator", allowed=INTEGRATORS),
    Key("numerics.smoothing_length", "str", "", "constant", "smoothing length in space and time",
        allowed=SMOOTHING_LENGTHS),
    Key("checks", "table", "", {}, "health checks of the running core (sph/SCENE.md \"Health checks\")"),
    Key("checks.energy_gain", "float", "-", 0.01,
        "stop a closed scene (no inlet, no outlet) whose total energy rises above its running minimum by this "
        "fraction of its initial energy (an unstable time step)", lo=1e-6, hi=1e3),
    Key("checks.mach", "float", "-", 1.0, "stop when a fluid particle moves faster than this times c0",
        lo=1e-3, hi=1e3),
    Key("checks.density_error", "float", "-", 0.2, "warn (once) when max |rho/rho0 - 1| exceeds this",
        lo=1e-6, hi=1e3),
    Key("run", "table", "", _REQUIRED, "run length and outputs"),
    Key("run.t_end", "float", "s", _REQUIRED, "simulated time", lo=0, lo_open=True),
    Key("run.snapshot_interval", "float", "s", 0.1, "VTP snapshot interval", lo=0, lo_open=True),
    Key("run.probe_interval", "float", "s", 0.01, "probes.csv row interval", lo=0, lo_open=True),
    Key("run.until_steady", "bool", "", False, "stop when the steady rule (compare.settle) is met"),
    Key("run.steady", "table", "", {}, "steady rule: means over [t-2W, t-W] and [t-W, t] differ < tol"),
    Key("run.steady.probe", "str", "", _AUTO, "probe the rule watches (default: the first probe)"),
    Key("run.steady.window", "float", "s", 2.0, "window W", lo=0, lo_open=True),
    Key("run.steady.tol", "float", "m", 0.003, "tolerance", lo=0, lo_open=True),
    Key("run.steady.t_min", "float", "s", 0.0, "earliest settling time", lo=0.0),
    Key("fluid", "tables", "", [], "fluid regions (filled with a square lattice of spacing dx)"),
    Key("fluid[].name", "str", "", _AUTO, "region name"),
    Key("fluid[].box", "box", "m", None, "[xmin, ymin, xmax, ymax] (give box or polygon)"),
    Key("fluid[].polygon", "polygon", "m", None, "[[x, y], ...] simple polygon (give box or polygon)"),
    Key("fluid[].velocity", "vec2", "m/s", [0.0, 0.0], "initial velocity"),
    Key("fluid[].free_surface", "float", "m", _AUTO,
        "level of the hydrostatic initial density (default: top of the region)"),
    Key("walls", "tables", "", [], "fixed boundaries; the fluid lies to the LEFT of the polyline direction"),
    Key("walls[].name", "str", "", _AUTO, "wall name"),
    Key("walls[].polyline", "polyline", "m", _REQUIRED, "[[x, y], ...] that does not cross itself"),
    Key("inlets", "tables", "", [], "inflow segments with a prescribed velocity q / |p1 - p0|"),
    Key("inlets[].name", "str", "", _AUTO, "inlet name"),
    Key("inlets[].p0", "vec2", "m", _REQUIRED, "segment start"),
    Key("inlets[].p1", "vec2", "m", _REQUIRED, "segment end"),
    Key("inlets[].normal", "vec2", "-", _AUTO, "unit normal into the domain (default: left of p0 -> p1)"),
    Key("inlets[].q", "float", "m^2/s", _REQUIRED, "flux per unit width", lo=0, lo_open=True),
    Key("inlets[].follow_level", "bool", "", False,
        "a vertical inlet feeds only the water column below the level tracked beside it, at one uniform "
        "speed q / (feeding height) (sph/SCENE.md)"),
    Key("inlets[].free_surface", "float", "m", _AUTO,
        "level of the hydrostatic density of injected particles (default: the higher end)"),
    Key("outlets", "tables", "", [], "fluid particles entering the box are removed"),
    Key("outlets[].name", "str", "", _AUTO, "outlet name"),
    Key("outlets[].box", "box", "m", _REQUIRED, "[xmin, ymin, xmax, ymax]"),
    Key("probes", "tables", "", [], "free-surface elevation stations, one probes.csv column each"),
    Key("probes[].name", "str", "", _REQUIRED, "column name (unique)"),
    Key("probes[].x", "float", "m", _REQUIRED, "station"),
    # weir scenes (sph/weir.py): the geometry comes from meshes/weir.geo through gmsh
    Key("weir", "table", "", None, "sharp-crested weir scene built from a gmsh .geo (sph/WEIR.md)"),
    Key("weir.geometry", "str", "", _REQUIRED, "the .geo file (relative to the repository root)"),
    Key("weir.case", "str", "", "", "Table 1 case name from weir.cases (sets Q and z)"),
    Key("weir.Q", "float", "m^3/s", _AUTO, "discharge over the flume width (2D: q = Q / width)",
        lo=0, lo_open=True),
    Key("weir.z", "float", "m", _AUTO,
        "initial water depth above the floor of the full (paper) reservoir; the initial level above the "
        "crest is z - P (P of the full domain) and stays the same in the trimmed domain", lo=0,
        lo_open=True),
    Key("weir.start", "str", "", "table",
        "initial state: table = the reservoir at rest at depth z (Table 1); weir_equations = the level of the "
        "weir equations' head for Q with the nappe of Eqs. 1-2 already flowing (a warm start, sph/WEIR.md)",
        allowed=("table", "weir_equations")),
    Key("weir.domain", "str", "", "trim", "full: the paper's domain; trim: the trimmed one (sph/WEIR.md)",
        allowed=("full", "trim")),
    Key("weir.inflow_follows_level", "bool", "", False,
        "the inflow feeds the whole water column beside the inlet (inlets[].follow_level): one uniform approach "
        "velocity over the depth from any start (sph/WEIR.md)"),
    Key("weir.inflow_top", "float", "m", 0.0,
        "top of the inflow segment (elevation above the crest); a wall closes the upstream end above it"),
    Key("weir.inflow_level", "float", "m", _AUTO,
        "level above the crest for the hydrostatic density of the injected particles (default: the initial "
        "level z - P; the core keeps it fixed, sph/WEIR.md)"),
    Key("weir.full", "table", "", {}, "the full domain"),
    Key("weir.full.geo", "table", "", {}, "gmsh -setnumber overrides of the .geo parameters"),
    Key("weir.full.geo.*", "float", "m", None, "a .geo parameter (P, L_res, t_plate, x_down, y_down, ...)"),
    Key("weir.full.c0_rule", "str", "", "paper", "speed of sound: paper = the automatic rule; fall = "
        "10 max(sqrt(2 g (y_top - y_down)), sqrt(g H)) (sph/WEIR.md)", allowed=("paper", "fall")),
    Key("weir.trim", "table", "", {}, "the trimmed domain"),
    Key("weir.trim.geo", "table", "", {}, "gmsh -setnumber overrides of the .geo parameters"),
    Key("weir.trim.geo.*", "float", "m", None, "a .geo parameter"),
    Key("weir.trim.c0_rule", "str", "", "fall", "as weir.full.c0_rule", allowed=("paper", "fall")),
    Key("weir.cases", "table", "", {}, "named cases (the paper's Table 1)"),
    Key("weir.cases.*", "table", "", None, "one case"),
    Key("weir.cases.*.Q", "float", "m^3/s", _REQUIRED, "discharge", lo=0, lo_open=True),
    Key("weir.cases.*.z", "float", "m", _REQUIRED, "initial depth above the reservoir floor", lo=0,
        lo_open=True),
    Key("weir.cases.*.h_sph_paper", "float", "m", None, "the paper's SPH head (Sect. 4, Table 2)"),
    Key("weir.measured", "pairs", "[m^3/s, m]", [], "measured heads [[Q, h], ...] (Sect. 4, Table 2)"),
)
_BY_KEY = {k.key: k for k in SCHEMA}
_SCHEME_KEYS = ("kernel", "viscosity", "alpha", "beta", "boundary", "density", "integrator", "wall_contact", "volume_relax")


def help_keys() -> str:
    """The schema as a text table (``python -m sph scene --help-keys``)."""
    rows = [("key", "type", "unit", "default", "allowed", "doc")]
    for k in SCHEMA:
        rows.append((k.key, k.type, k.unit, k.default_text(), k.range_text(), k.doc))
    w = [max(len(r[i]) for r in rows) for i in range(5)]
    out = []
    for r in rows:
        out.append("  ".join(r[i].ljust(w[i]) for i in range(5)) + "  " + r[5])
    out.append("")
    out.append("presets (numerics.preset): " + "; ".join(
        f"{n}: " + ", ".join(f"{k}={_show(v)}" for k, v in p.items()) for n, p in PRESETS.items()))
    return "\n".join(out)


# ----------------------------------------------------------------------------------------------- loading
def load(path: str | os.PathLike, overrides: list[str] | None = None) -> dict:
    """Read, override (``KEY=VALUE``, VALUE in TOML syntax or a bare string) and validate a scene file.

    Returns the validated scene with defaults filled in; raises :class:`SceneError`."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as e:
        raise SceneError(path, "-", f"cannot read the scene file: {e.strerror}") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise SceneError(path, "-", f"not valid TOML: {e}") from None
    for ov in overrides or []:
        _apply_override(path, data, ov)
    scene = validate(data, path)
    return scene


def _apply_override(path: Path, data: dict, ov: str) -> None:
    if "=" not in ov:
        raise SceneError(path, "--set", "expected KEY=VALUE", ov)
    key, raw = ov.split("=", 1)
    key = key.strip()
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw
    parts = key.split(".")
    node: Any = data
    for i, p in enumerate(parts):
        last = i == len(parts) - 1
        if isinstance(node, list):
            if not p.isdigit() or int(p) >= len(node):
                raise SceneError(path, key, f"no element {p} in this array of {len(node)}", ov)
            if last:
                node[int(p)] = value
            else:
                node = node[int(p)]
        elif isinstance(node, dict):
            if last:
                node[p] = value
            else:
                node = node.setdefault(p, {})
        else:
            raise SceneError(path, key, "not a table", ov)


def validate(data: dict, path: str | os.PathLike = "<scene>") -> dict:
    """Check every key of ``data`` against :data:`SCHEMA`, fill defaults, check the geometry."""
    path = Path(path)
    out = _walk(path, data, "", "")
    _check_whole(path, out)
    return out


def _schema_key(prefix_generic: str, name: str) -> Key | None:
    g = f"{prefix_generic}.{name}" if prefix_generic else name
    if g in _BY_KEY:
        return _BY_KEY[g]
    star = f"{prefix_generic}.*" if prefix_generic else "*"
    return _BY_KEY.get(star)


def _walk(path: Path, table: dict, generic: str, concrete: str) -> dict:
    """Validate one table: ``generic`` is its schema path (``fluid[]``), ``concrete`` its real path."""
    out: dict[str, Any] = {}
    for name, value in table.items():
        ckey = f"{concrete}.{name}" if concrete else name
        k = _schema_key(generic, name)
        if k is None:
            raise SceneError(path, ckey, "unknown key; python -m sph scene --help-keys lists the keys", value)
        out[name] = _check_value(path, k, ckey, value)
    # required keys and defaults of this table
    for k in SCHEMA:
        parent, _, leaf = k.key.rpartition(".")
        if parent != generic or leaf == "*" or leaf in out:
            continue
        ckey = f"{concrete}.{leaf}" if concrete else leaf
        if k.default is _REQUIRED:
            if generic == "" and k.key in ("numerics", "run"):
                raise SceneError(path, ckey, "missing table [" + k.key + "]")
            raise SceneError(path, ckey, "missing value")
        if k.default is None or k.default is _AUTO or k.default is _P:
            continue
        if k.type == "table":
            out[leaf] = _walk(path, {}, k.key, ckey)
        else:
            out[leaf] = json.loads(json.dumps(k.default))
    return out


def _num(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _finite(path: Path, key: str, v: Any) -> None:
    if not math.isfinite(v):
        raise SceneError(path, key, "must be a finite number", v)


def _point_list(path: Path, key: str, v: Any, n_min: int, what: str) -> list[list[float]]:
    if not isinstance(v, list) or len(v) < n_min:
        raise SceneError(path, key, f"expected {what}: a list of at least {n_min} [x, y] points", v)
    pts = []
    for p in v:
        if not (isinstance(p, list) and len(p) == 2 and all(_num(c) for c in p)):
            raise SceneError(path, key, f"expected {what}: every point a pair [x, y] of numbers", v)
        for c in p:
            _finite(path, key, c)
        pts.append([float(p[0]), float(p[1])])
    return pts


def _check_value(path: Path, k: Key, key: str, v: Any) -> Any:
    t = k.type
    if t in ("table",):
        if not isinstance(v, dict):
            raise SceneError(path, key, "expected a table", v)
        generic = k.key
        return _walk(path, v, generic, key)
    if t == "tables":
        if isinstance(v, dict):
            v = [v]
        if not isinstance(v, list) or not all(isinstance(e, dict) for e in v):
            raise SceneError(path, key, f"expected an array of tables [[{k.key}]]", v)
        return [_walk(path, e, k.key + "[]", f"{key}[{i}]") for i, e in enumerate(v)]
    if t == "float":
        if not _num(v):
            raise SceneError(path, key, f"expected a number [{k.unit}]", v)
        _finite(path, key, v)
        v = float(v)
    elif t == "int":
        if not isinstance(v, int) or isinstance(v, bool):
            raise SceneError(path, key, "expected an integer", v)
    elif t == "bool":
        if not isinstance(v, bool):
            raise SceneError(path, key, "expected true or false", v)
    elif t == "str":
        if not isinstance(v, str):
            raise SceneError(path, key, "expected a string", v)
        if k.allowed and v not in k.allowed:
            raise SceneError(path, key, "unknown name; allowed: " + ", ".join(k.allowed), v)
        return v
    elif t == "vec2":
        if not (isinstance(v, list) and len(v) == 2 and all(_num(c) for c in v)):
            raise SceneError(path, key, f"expected a pair [x, y] of numbers [{k.unit}]", v)
        for c in v:
            _finite(path, key, c)
        return [float(c) for c in v]
    elif t == "box":
        if not (isinstance(v, list) and len(v) == 4 and all(_num(c) for c in v)):
            raise SceneError(path, key, "expected [xmin, ymin, xmax, ymax] [m]", v)
        for c in v:
            _finite(path, key, c)
        if not (v[0] < v[2] and v[1] < v[3]):
            raise SceneError(path, key, "empty box: need xmin < xmax and ymin < ymax", v)
        return [float(c) for c in v]
    elif t == "polygon":
        pts = _point_list(path, key, v, 3, "a polygon")
        if pts[0] == pts[-1]:
            pts = pts[:-1]
        if len(pts) < 3 or abs(_area(pts)) <= 0.0:
            raise SceneError(path, key, "polygon has no area", v)
        bad = _self_crossing(pts, closed=True)
        if bad:
            raise SceneError(path, key, f"polygon crosses itself ({bad})", v)
        return pts
    elif t == "polyline":
        pts = _point_list(path, key, v, 2, "a polyline")
        for a, b in zip(pts, pts[1:]):
            if a == b:
                raise SceneError(path, key, f"zero-length segment at {a}", v)
        bad = _self_crossing(pts, closed=False)
        if bad:
            raise SceneError(path, key, f"wall crosses itself ({bad})", v)
        return pts
    elif t == "pairs":
        pts = _point_list(path, key, v, 0, "pairs")
        return pts
    else:  # pragma: no cover - schema bug
        raise AssertionError(f"schema type {t}")
    if k.lo is not None:
        if (v <= k.lo) if k.lo_open else (v < k.lo):
            raise SceneError(path, key, f"must be {k.range_text()} [{k.unit}]", v)
    if k.hi is not None and v > k.hi:
        raise SceneError(path, key, f"must be {k.range_text()} [{k.unit}]", v)
    return v


# -------------------------------------------------------------------------------------------- geometry
def _area(p: list[list[float]]) -> float:
    return 0.5 * sum(p[i][0] * p[(i + 1) % len(p)][1] - p[(i + 1) % len(p)][0] * p[i][1] for i in range(len(p)))


def _cross(o, a, b) -> float:
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def _seg_hit(a, b, c, d, adjacent: bool) -> bool:
    """Do segments ab and cd intersect? For adjacent segments (sharing b == c) only a fold back counts."""
    d1, d2 = _cross(c, d, a), _cross(c, d, b)
    d3, d4 = _cross(a, b, c), _cross(a, b, d)
    if adjacent:
        # share one end point: they cross only if collinear and overlapping (the line folds back)
        if abs(_cross(a, b, d)) > 1e-12 * max(1.0, _len2(a, b), _len2(c, d)):
            return False
        u = (b[0] - a[0], b[1] - a[1])
        w = (d[0] - c[0], d[1] - c[1])
        return u[0] * w[0] + u[1] * w[1] < 0
    if ((d1 > 0) != (d2 > 0)) and ((d3 > 0) != (d4 > 0)) and d1 * d2 < 0 and d3 * d4 < 0:
        return True

    def on(p, q, r):  # r on segment pq (collinear assumed)
        return min(p[0], q[0]) <= r[0] <= max(p[0], q[0]) and min(p[1], q[1]) <= r[1] <= max(p[1], q[1])

    return ((d1 == 0 and on(c, d, a)) or (d2 == 0 and on(c, d, b)) or (d3 == 0 and on(a, b, c))
            or (d4 == 0 and on(a, b, d)))


def _len2(a, b) -> float:
    return (a[0] - b[0]) ** 2 + (a[1] - b[1]) ** 2


def _self_crossing(p: list[list[float]], closed: bool) -> str:
    """'' if the polyline/polygon is simple, else which segments meet."""
    segs = list(zip(p, p[1:])) + ([(p[-1], p[0])] if closed else [])
    n = len(segs)
    for i in range(n):
        for j in range(i + 1, n):
            adjacent = j == i + 1 or (closed and i == 0 and j == n - 1)
            a, b = segs[i]
            c, d = segs[j]
            if closed and i == 0 and j == n - 1:
                a, b, c, d = c, d, a, b  # segs[n-1] ends where segs[0] starts
            if _seg_hit(a, b, c, d, adjacent):
                return f"segment {i} and segment {j}"
    return ""


def _check_whole(path: Path, s: dict) -> None:
    """Cross-key checks: something to simulate, exactly one shape per region, unique probe names..."""
    weir = "weir" in s
    if weir:
        for key in ("fluid", "walls", "inlets", "outlets"):
            if s.get(key):
                raise SceneError(path, key, "a weir scene takes its geometry from weir.geometry; remove it",
                                 s[key])
        w = s["weir"]
        if w["case"] and w["case"] not in w.get("cases", {}):
            raise SceneError(path, "weir.case", "no such case in weir.cases; known: "
                             + ", ".join(w.get("cases", {})), w["case"])
        for k in ("Q", "z"):
            if k not in w and not w["case"]:
                raise SceneError(path, f"weir.{k}", "missing value (give it or weir.case)")
    elif not s.get("fluid"):
        raise SceneError(path, "fluid", "no fluid: declare at least one [[fluid]] region", s.get("fluid", []))
    for i, f in enumerate(s.get("fluid", [])):
        has = [k for k in ("box", "polygon") if k in f]
        if len(has) != 1:
            raise SceneError(path, f"fluid[{i}]", "give exactly one of box or polygon", sorted(f))
    names = [p["name"] for p in s.get("probes", [])]
    if len(names) > MAX_PROBES:
        raise SceneError(path, "probes", f"at most {MAX_PROBES} probes", len(names))
    for n in names:
        if names.count(n) > 1:
            raise SceneError(path, "probes", "probe names must be unique", n)
    for i, inl in enumerate(s.get("inlets", [])):
        if inl["p0"] == inl["p1"]:
            raise SceneError(path, f"inlets[{i}].p1", "inlet segment has no length", inl["p1"])
        if "normal" in inl and math.hypot(*inl["normal"]) == 0:
            raise SceneError(path, f"inlets[{i}].normal", "normal has no length", inl["normal"])
    if "probe" in s["run"]["steady"]:
        pr = s["run"]["steady"]["probe"]
        if not weir and pr not in names:
            raise SceneError(path, "run.steady.probe", "no probe of that name; probes: " + ", ".join(names), pr)
    if s["run"]["until_steady"] and not names and not weir:
        raise SceneError(path, "run.until_steady", "needs a probe to watch: declare [[probes]]", True)


# ------------------------------------------------------------------------------------------- resolving
def resolve(scene: dict, source: str | os.PathLike = "<scene>") -> dict:
    """The resolved scene (``scene.json``): every default filled in, geometry expanded to coordinates."""
    src = Path(source)
    s = json.loads(json.dumps(scene))
    num = s["numerics"]
    preset = PRESETS[num["preset"]]
    for k in _SCHEME_KEYS:
        num.setdefault(k, preset[k])
    if num["kernel"] not in KERNELS:  # pragma: no cover - guarded by the schema
        raise SceneError(src, "numerics.kernel", "unknown kernel", num["kernel"])
    name = s.get("name") or src.stem
    out: dict[str, Any] = {"format": FORMAT, "name": name, "source": _rel(src)}
    if "weir" in s:
        from . import weir as _weir  # noqa: PLC0415 - gmsh is imported only for weir scenes

        geo = _weir.build(s, src)
        fluid, walls, inlets, outlets, probes = geo.fluid, geo.walls, geo.inlets, geo.outlets, geo.probes
        probes = probes + [p for p in s.get("probes", []) if p["name"] not in {q["name"] for q in probes}]
        if geo.c0 and not s["physics"].get("c0"):
            s["physics"]["c0"] = geo.c0
        if geo.c0_vmax and not s["physics"].get("c0_vmax"):
            s["physics"]["c0_vmax"] = geo.c0_vmax
        domain = s.get("domain") or geo.domain
        s["run"]["steady"].setdefault("probe", "head")
    else:
        fluid = []
        for i, f in enumerate(s.get("fluid", [])):
            poly = f.get("polygon") or _box_poly(f["box"])
            if _area(poly) < 0:
                poly = poly[::-1]
            fluid.append({"name": f.get("name") or f"fluid{i}", "polygon": poly,
                          "velocity": f["velocity"],
                          "free_surface": f.get("free_surface", max(p[1] for p in poly))})
            if _lattice_count(poly, num["dx"]) == 0:
                raise SceneError(src, f"fluid[{i}]", f"region holds no particle at dx = {num['dx']:g} m", poly)
        walls = [{"name": w.get("name") or f"wall{i}", "polyline": w["polyline"]}
                 for i, w in enumerate(s.get("walls", []))]
        inlets = []
        for i, inl in enumerate(s.get("inlets", [])):
            p0, p1 = inl["p0"], inl["p1"]
            if "normal" in inl:
                n = inl["normal"]
            else:
                n = [-(p1[1] - p0[1]), p1[0] - p0[0]]
            ln = math.hypot(*n)
            inlets.append({"name": inl.get("name") or f"inlet{i}", "p0": p0, "p1": p1,
                           "normal": [n[0] / ln, n[1] / ln], "q": inl["q"],
                           "free_surface": inl.get("free_surface", max(p0[1], p1[1])),
                           "follow_level": bool(inl.get("follow_level", False))})
        outlets = [{"name": o.get("name") or f"outlet{i}", "box": o["box"]}
                   for i, o in enumerate(s.get("outlets", []))]
        probes = [{"name": p["name"], "x": p["x"]} for p in s.get("probes", [])]
        domain = s.get("domain") or _auto_domain(fluid, walls, inlets, outlets, num)
    steady = s["run"]["steady"]
    if "probe" not in steady:
        steady["probe"] = probes[0]["name"] if probes else ""
    if s["run"]["until_steady"] and steady["probe"] not in {p["name"] for p in probes}:
        raise SceneError(src, "run.steady.probe", "no probe of that name", steady["probe"])
    phys = s["physics"]
    out["physics"] = {k: phys[k] for k in ("rho0", "gravity", "gamma", "c0", "c0_vmax", "nu")}
    out["numerics"] = {k: num[k] for k in ("preset", "dx", "h_over_dx", "cfl", "kernel", "viscosity", "alpha",
                                           "beta", "boundary", "density", "delta", "wall_contact",
                                           "volume_relax", "integrator", "smoothing_length")}
    out["checks"] = {k: s["checks"][k] for k in ("energy_gain", "mach", "density_error")}
    r = s["run"]
    out["run"] = {"t_end": r["t_end"], "snapshot_interval": r["snapshot_interval"],
                  "probe_interval": r["probe_interval"], "until_steady": r["until_steady"],
                  "steady": {k: steady[k] for k in ("probe", "window", "tol", "t_min")}}
    out["domain"] = [float(c) for c in domain]
    out["fluid"], out["walls"], out["inlets"] = fluid, walls, inlets
    out["outlets"], out["probes"] = outlets, probes
    return out


def _rel(p: Path) -> str:
    try:
        return str(p.resolve().relative_to(REPO))
    except ValueError:
        return str(p)


def _box_poly(b: list[float]) -> list[list[float]]:
    return [[b[0], b[1]], [b[2], b[1]], [b[2], b[3]], [b[0], b[3]]]


def _lattice_count(poly: list[list[float]], dx: float) -> int:
    """Lattice points (spacing dx, offset dx/2 from the bounding box) inside the polygon (a lower bound
    check only: the core fills the region)."""
    xs = [p[0] for p in poly]
    ys = [p[1] for p in poly]
    nx = int((max(xs) - min(xs)) / dx + 1e-9)
    ny = int((max(ys) - min(ys)) / dx + 1e-9)
    if nx == 0 or ny == 0:
        return 0
    if nx * ny > 4000:  # large enough: do not count point by point
        return nx * ny
    n = 0
    for i in range(nx):
        for j in range(ny):
            if _inside(poly, min(xs) + (i + 0.5) * dx, min(ys) + (j + 0.5) * dx):
                n += 1
    return n


def _inside(poly, x: float, y: float) -> bool:
    c = False
    for i in range(len(poly)):
        (x1, y1), (x2, y2) = poly[i], poly[(i + 1) % len(poly)]
        if (y1 > y) != (y2 > y) and x < x1 + (y - y1) * (x2 - x1) / (y2 - y1):
            c = not c
    return c


def _auto_domain(fluid, walls, inlets, outlets, num) -> list[float]:
    pts = [p for f in fluid for p in f["polygon"]] + [p for w in walls for p in w["polyline"]]
    pts += [p for i in inlets for p in (i["p0"], i["p1"])]
    pts += [[o["box"][0], o["box"][1]] for o in outlets] + [[o["box"][2], o["box"][3]] for o in outlets]
    m = 4.0 * num["h_over_dx"] * num["dx"]  # [m] room for boundary layers and inlet buffers
    return [min(p[0] for p in pts) - m, min(p[1] for p in pts) - m,
            max(p[0] for p in pts) + m, max(p[1] for p in pts) + m]


def write_json(resolved: dict, path: str | os.PathLike) -> None:
    """Write ``scene.json`` atomically (a temporary file renamed into place)."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(resolved, indent=2) + "\n")
    os.replace(tmp, path)
