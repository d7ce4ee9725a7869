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
import re
import resource
import stat
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

FORMAT = "weirlab-sph-scene/1"
MAX_PROBES = 16  # the core's limit (SPH_MAX_PROBES)
MAX_NAME = 63  # longest name the core keeps (SPH_MAX_NAME - 1)
MAX_SCENE_BYTES = 16 * 2**20  # a scene file is text of a few kB: refuse anything larger than 16 MiB
MAX_VERTICES = 100_000  # per wall polyline or fluid polygon (the crossing check: about a second)
COORD_MAX = 1.0e5  # [m] |coordinate| limit of every point, level and station
MAX_PROBE_ROWS = 100_000_000  # t_end / probe_interval: rows of probes.csv (the core's limit)
MAX_SNAPSHOTS = 1_000_000  # t_end / snapshot_interval: files in snapshots/ (the core's limit)
NAME_RE = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.+=-]*")  # run, region, wall, inlet, outlet and probe names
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
              "boundary": "repulsive", "density": "continuity", "integrator": "rk2", "wall_contact": 0.0},
    # what the paper's conclusion asks for: Wendland C2 kernel, laminar viscosity, dynamic boundary
    # particles (Crespo et al. 2007) held at short range by the wall-contact force, delta-SPH density
    # diffusion (Molteni & Colagrossi 2009), and the symplectic integrator (one force evaluation per step:
    # half the cost of RK2; the weir's head is the same within its noise, docs/validation.md).
    "improved": {"kernel": "wendland_c2", "viscosity": "laminar", "alpha": 0.0, "beta": 0.0,
                 "boundary": "dynamic", "density": "delta", "integrator": "symplectic", "wall_contact": 0.25},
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


def _show(v: Any, limit: int = 120) -> str:
    """A value as the message shows it: TOML-like, cut to ``limit`` characters (any depth, any size)."""
    parts: list[str] = []
    n = 0

    def put(t: str) -> bool:
        nonlocal n
        parts.append(t)
        n += len(t)
        return n <= limit

    def go(x: Any, depth: int) -> bool:
        if depth > 40:
            return put("...")
        if isinstance(x, bool):
            return put("true" if x else "false")
        if isinstance(x, int):
            t = str(x) if x.bit_length() < 400 else f"<an integer of about {int(x.bit_length() * 0.30103) + 1} digits>"
            return put(t)
        if isinstance(x, float):
            return put(json.dumps(x) if math.isfinite(x) else ("nan" if x != x else ("inf" if x > 0 else "-inf")))
        if isinstance(x, str):
            return put(repr(x[:limit + 1]))
        if isinstance(x, list):
            if not put("["):
                return False
            for i, e in enumerate(x):
                if (i and not put(", ")) or not go(e, depth + 1):
                    return False
            return put("]")
        if isinstance(x, dict):
            if not put("{"):
                return False
            for i, (k, e) in enumerate(x.items()):
                if (i and not put(", ")) or not put(f"{k} = ") or not go(e, depth + 1):
                    return False
            return put("}")
        return put(repr(x)[:limit + 1])

    go(v, 0)
    s = "".join(parts)
    return s if len(s) <= limit else s[:limit - 3] + "..."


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
    Key("physics.rho0", "float", "kg/m^3", 1000.0, "reference density (Eq. 7)", lo=1e-3, hi=1e6),
    Key("physics.gravity", "vec2", "m/s^2", [0.0, -9.81], "body force per unit mass", lo=-1e4, hi=1e4),
    Key("physics.gamma", "float", "-", 7.0, "Tait exponent (Eq. 7)", lo=1.0, hi=20.0),
    Key("physics.c0", "float", "m/s", 0.0,
        "speed of sound (Eq. 8); 0 = automatic: 10 max(c0_vmax, sqrt(2 g H)), H the deepest fluid column",
        lo=0.0, hi=1.0e5),
    Key("physics.c0_vmax", "float", "m/s", 0.0, "expected max |v| for the automatic c0; 0 = sqrt(2 g H)",
        lo=0.0, hi=1e4),
    Key("physics.nu", "float", "m^2/s", 1.0e-6, "kinematic viscosity (laminar viscosity only)", lo=0.0, hi=1e3),
    Key("numerics", "table", "", _REQUIRED, "discretisation and scheme choices"),
    Key("numerics.preset", "str", "", "paper", "named set of the scheme choices below",
        allowed=tuple(PRESETS)),
    Key("numerics.dx", "float", "m", _REQUIRED, "initial particle spacing", lo=1e-5, hi=10.0),
    Key("numerics.h_over_dx", "float", "-", 1.3, "smoothing length / dx", lo=0.8, hi=3.0),
    Key("numerics.cfl", "float", "-", 0.2, "Courant number of the time step (Monaghan 1992)", lo=1e-3,
        hi=1.0),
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
    Key("numerics.delta", "float", "-", 0.1, "delta-SPH coefficient", lo=0.0, hi=1.0),
    Key("numerics.wall_contact", "float", "-", _P,
        "range of the short-range contact force of the wall polylines, in dx (0: off; sph/README.md)",
        lo=0.0, hi=0.5),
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
    Key("run.t_end", "float", "s", _REQUIRED, "simulated time", lo=0, lo_open=True, hi=1e6),
    Key("run.snapshot_interval", "float", "s", 0.1, "VTP snapshot interval", lo=1e-6, hi=1e6),
    Key("run.probe_interval", "float", "s", 0.01, "probes.csv row interval", lo=1e-7, hi=1e6),
    Key("run.until_steady", "bool", "", False, "stop when the steady rule (compare.settle) is met"),
    Key("run.steady", "table", "", {}, "steady rule: means over [t-2W, t-W] and [t-W, t] differ < tol"),
    Key("run.steady.probe", "str", "", _AUTO, "probe the rule watches (default: the first probe)"),
    Key("run.steady.window", "float", "s", 2.0, "window W", lo=1e-6, hi=1e6),
    Key("run.steady.tol", "float", "m", 0.003, "tolerance", lo=1e-12, hi=1e3),
    Key("run.steady.t_min", "float", "s", 0.0, "earliest settling time", lo=0.0, hi=1e6),
    Key("fluid", "tables", "", [], "fluid regions (filled with a square lattice of spacing dx)"),
    Key("fluid[].name", "str", "", _AUTO, "region name"),
    Key("fluid[].box", "box", "m", None, "[xmin, ymin, xmax, ymax] (give box or polygon)"),
    Key("fluid[].polygon", "polygon", "m", None, "[[x, y], ...] simple polygon (give box or polygon)"),
    Key("fluid[].velocity", "vec2", "m/s", [0.0, 0.0], "initial velocity"),
    Key("fluid[].free_surface", "float", "m", _AUTO,
        "level of the hydrostatic initial density (default: top of the region)", lo=-COORD_MAX, hi=COORD_MAX),
    Key("walls", "tables", "", [], "fixed boundaries; the fluid lies to the LEFT of the polyline direction"),
    Key("walls[].name", "str", "", _AUTO, "wall name"),
    Key("walls[].polyline", "polyline", "m", _REQUIRED, "[[x, y], ...] that does not cross itself"),
    Key("inlets", "tables", "", [], "inflow segments with a prescribed velocity q / |p1 - p0|"),
    Key("inlets[].name", "str", "", _AUTO, "inlet name"),
    Key("inlets[].p0", "vec2", "m", _REQUIRED, "segment start"),
    Key("inlets[].p1", "vec2", "m", _REQUIRED, "segment end"),
    Key("inlets[].normal", "vec2", "-", _AUTO, "unit normal into the domain (default: left of p0 -> p1)"),
    Key("inlets[].q", "float", "m^2/s", _REQUIRED, "flux per unit width", lo=0, lo_open=True, hi=1e4),
    Key("inlets[].follow_level", "bool", "", False,
        "a vertical inlet feeds only the water column below the level tracked beside it, at one uniform "
        "speed q / (feeding height) (sph/SCENE.md)"),
    Key("inlets[].free_surface", "float", "m", _AUTO,
        "level of the hydrostatic density of injected particles (default: the higher end)", lo=-COORD_MAX,
        hi=COORD_MAX),
    Key("outlets", "tables", "", [], "fluid particles entering the box are removed"),
    Key("outlets[].name", "str", "", _AUTO, "outlet name"),
    Key("outlets[].box", "box", "m", _REQUIRED, "[xmin, ymin, xmax, ymax]"),
    Key("probes", "tables", "", [], "free-surface elevation stations, one probes.csv column each"),
    Key("probes[].name", "str", "", _REQUIRED, "column name (unique)"),
    Key("probes[].x", "float", "m", _REQUIRED, "station", lo=-COORD_MAX, hi=COORD_MAX),
    # weir scenes (sph/weir.py): the geometry comes from meshes/weir.geo through gmsh
    Key("weir", "table", "", None, "sharp-crested weir scene built from a gmsh .geo (sph/WEIR.md)"),
    Key("weir.geometry", "str", "", _REQUIRED, "the .geo file (relative to the repository root)"),
    Key("weir.case", "str", "", "", "Table 1 case name from weir.cases (sets Q and z)"),
    Key("weir.Q", "float", "m^3/s", _AUTO, "discharge over the flume width (2D: q = Q / width)",
        lo=0, lo_open=True, hi=1e3),
    Key("weir.z", "float", "m", _AUTO,
        "initial water depth above the floor of the full (paper) reservoir; the initial level above the "
        "crest is z - P (P of the full domain) and stays the same in the trimmed domain", lo=0,
        lo_open=True, hi=1e3),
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
        "top of the inflow segment (elevation above the crest); a wall closes the upstream end above it",
        lo=-1e3, hi=1e3),
    Key("weir.inflow_level", "float", "m", _AUTO,
        "level above the crest for the hydrostatic density of the injected particles (default: the initial "
        "level z - P; the core keeps it fixed, sph/WEIR.md)", lo=-1e3, hi=1e3),
    Key("weir.full", "table", "", {}, "the full domain"),
    Key("weir.full.geo", "table", "", {}, "gmsh -setnumber overrides of the .geo parameters"),
    Key("weir.full.geo.*", "float", "m", None, "a .geo parameter (P, L_res, t_plate, x_down, y_down, ...)",
        lo=-1e3, hi=1e3),
    Key("weir.full.c0_rule", "str", "", "paper", "speed of sound: paper = the automatic rule; fall = "
        "10 max(sqrt(2 g (y_top - y_down)), sqrt(g H)) (sph/WEIR.md)", allowed=("paper", "fall")),
    Key("weir.trim", "table", "", {}, "the trimmed domain"),
    Key("weir.trim.geo", "table", "", {}, "gmsh -setnumber overrides of the .geo parameters"),
    Key("weir.trim.geo.*", "float", "m", None, "a .geo parameter", lo=-1e3, hi=1e3),
    Key("weir.trim.c0_rule", "str", "", "fall", "as weir.full.c0_rule", allowed=("paper", "fall")),
    Key("weir.cases", "table", "", {}, "named cases (the paper's Table 1)"),
    Key("weir.cases.*", "table", "", None, "one case"),
    Key("weir.cases.*.Q", "float", "m^3/s", _REQUIRED, "discharge", lo=0, lo_open=True, hi=1e3),
    Key("weir.cases.*.z", "float", "m", _REQUIRED, "initial depth above the reservoir floor", lo=0,
        lo_open=True, hi=1e3),
    Key("weir.cases.*.h_sph_paper", "float", "m", None, "the paper's SPH head (Sect. 4, Table 2)"),
    Key("weir.measured", "pairs", "[m^3/s, m]", [], "measured heads [[Q, h], ...] (Sect. 4, Table 2)"),
)
_BY_KEY = {k.key: k for k in SCHEMA}
_SCHEME_KEYS = ("kernel", "viscosity", "alpha", "beta", "boundary", "density", "integrator", "wall_contact")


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
    data = _parse(path, read_text(path))
    for ov in overrides or []:
        _apply_override(path, data, ov)
    scene = validate(data, path)
    return scene


def read_text(path: Path) -> str:
    """The scene file's text: a regular file of UTF-8 text of at most MAX_SCENE_BYTES, else SceneError."""
    try:
        with open(path, "rb") as f:
            st = os.fstat(f.fileno())
            if not stat.S_ISREG(st.st_mode):
                raise SceneError(path, "-", "not a regular file (a scene is a TOML text file)")
            raw = f.read(MAX_SCENE_BYTES + 1)
    except OSError as e:
        raise SceneError(path, "-", f"cannot read the scene file: {e.strerror or e}") from None
    if len(raw) > MAX_SCENE_BYTES:
        raise SceneError(path, "-", f"larger than {MAX_SCENE_BYTES // 2**20} MiB: not a scene file")
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as e:
        line = raw[:e.start].count(b"\n") + 1
        raise SceneError(path, "-", f"not UTF-8 text: byte 0x{raw[e.start]:02x} at line {line}") from None


def _parse(path: Path, text: str, what: str = "not valid TOML") -> dict:
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise SceneError(path, "-", f"{what}: {e}") from None
    except RecursionError:
        raise SceneError(path, "-", f"{what}: arrays or tables nested too deeply") from None
    except ValueError as e:  # e.g. an integer of thousands of digits
        raise SceneError(path, "-", f"{what}: {e}") from None


def _apply_override(path: Path, data: dict, ov: str) -> None:
    if "=" not in ov:
        raise SceneError(path, "--set", "expected KEY=VALUE", ov)
    key, raw = ov.split("=", 1)
    key = key.strip()
    if not key or any(not p for p in key.split(".")):
        raise SceneError(path, "--set", "expected KEY=VALUE with a dotted KEY", ov)
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except (tomllib.TOMLDecodeError, RecursionError, ValueError):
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


def _finite(path: Path, key: str, v: Any, bound: float | None = None) -> float:
    """v as a finite float (|v| <= bound if given), else SceneError."""
    try:
        f = float(v)
    except OverflowError:
        raise SceneError(path, key, "must be a finite number (too large)", v) from None
    if not math.isfinite(f):
        raise SceneError(path, key, "must be a finite number", v)
    if bound is not None and abs(f) > bound:
        raise SceneError(path, key, f"must lie within +-{bound:g}", v)
    return f


def _point_list(path: Path, key: str, v: Any, n_min: int, what: str) -> list[list[float]]:
    if not isinstance(v, list) or len(v) < n_min:
        raise SceneError(path, key, f"expected {what}: a list of at least {n_min} [x, y] points", v)
    if len(v) > MAX_VERTICES:
        raise SceneError(path, key, f"at most {MAX_VERTICES} points", f"{len(v)} points")
    pts = []
    for p in v:
        if not (isinstance(p, list) and len(p) == 2 and all(_num(c) for c in p)):
            raise SceneError(path, key, f"expected {what}: every point a pair [x, y] of numbers", v)
        pts.append([_finite(path, key, p[0], COORD_MAX), _finite(path, key, p[1], COORD_MAX)])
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
        v = _finite(path, key, v)
    elif t == "int":
        if not isinstance(v, int) or isinstance(v, bool):
            raise SceneError(path, key, "expected an integer", v)
        _finite(path, key, v)
    elif t == "bool":
        if not isinstance(v, bool):
            raise SceneError(path, key, "expected true or false", v)
    elif t == "str":
        if not isinstance(v, str):
            raise SceneError(path, key, "expected a string", v)
        if k.allowed and v not in k.allowed:
            raise SceneError(path, key, "unknown name; allowed: " + ", ".join(k.allowed), v)
        if k.key == "name" or k.key.endswith("[].name") or k.key == "run.steady.probe":
            _check_name(path, key, v, allow_empty=k.key == "run.steady.probe")
        return v
    elif t == "vec2":
        if not (isinstance(v, list) and len(v) == 2 and all(_num(c) for c in v)):
            raise SceneError(path, key, f"expected a pair [x, y] of numbers [{k.unit}]", v)
        out = [_finite(path, key, c, COORD_MAX) for c in v]
        if k.lo is not None and not all(k.lo <= c <= k.hi for c in out):
            raise SceneError(path, key, f"each component must be {k.range_text()} [{k.unit}]", v)
        return out
    elif t == "box":
        if not (isinstance(v, list) and len(v) == 4 and all(_num(c) for c in v)):
            raise SceneError(path, key, "expected [xmin, ymin, xmax, ymax] [m]", v)
        b = [_finite(path, key, c, COORD_MAX) for c in v]
        if not (b[0] < b[2] and b[1] < b[3]):
            raise SceneError(path, key, "empty box: need xmin < xmax and ymin < ymax", v)
        return b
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
    """'' if the polyline/polygon is simple, else which segments meet (the first pair i < j).

    Adjacent segments are tested one by one (a fold back); the other pairs whose x-ranges overlap (a sweep
    over the segments sorted by their left end) with numpy: about a second for 100,000 vertices."""
    import numpy as np  # noqa: PLC0415

    segs = list(zip(p, p[1:])) + ([(p[-1], p[0])] if closed else [])
    n = len(segs)
    first: tuple[int, int] | None = None
    for i in range(n - 1):  # adjacent pairs: (i, i+1), and (0, n-1) of a closed polygon
        if _seg_hit(segs[i][0], segs[i][1], segs[i + 1][0], segs[i + 1][1], True):
            first = (i, i + 1)
            break
    if closed and n > 2 and _seg_hit(segs[n - 1][0], segs[n - 1][1], segs[0][0], segs[0][1], True):
        first = min(first, (0, n - 1)) if first else (0, n - 1)
    a = np.array([s_[0] for s_ in segs], dtype=float)
    b = np.array([s_[1] for s_ in segs], dtype=float)
    lo, hi = np.minimum(a, b), np.maximum(a, b)

    def cross(o, u, w):
        return (u[..., 0] - o[..., 0]) * (w[..., 1] - o[..., 1]) - (u[..., 1] - o[..., 1]) * (w[..., 0] - o[..., 0])

    def on(q0, q1, r):  # r on segment q0q1 (collinear assumed)
        return ((np.minimum(q0[..., 0], q1[..., 0]) <= r[..., 0]) & (r[..., 0] <= np.maximum(q0[..., 0], q1[..., 0]))
                & (np.minimum(q0[..., 1], q1[..., 1]) <= r[..., 1])
                & (r[..., 1] <= np.maximum(q0[..., 1], q1[..., 1])))

    # sweep in x: the candidates of segment i are the segments whose x-range starts inside its own
    order = np.argsort(lo[:, 0], kind="stable")
    xs = lo[order, 0]
    pos = np.arange(n)
    end = np.searchsorted(xs, hi[order, 0], side="right")
    count = end - (pos + 1)
    count[count < 0] = 0
    chunk = 2**21
    starts = np.concatenate([[0], np.cumsum(count)])
    total = int(starts[-1])
    k0 = 0
    while k0 < total:
        k1 = min(total, k0 + chunk)
        kk = np.arange(k0, k1)
        row = np.searchsorted(starts, kk, side="right") - 1  # which sorted segment each candidate belongs to
        col = row + 1 + (kk - starts[row])
        I, J = order[row], order[col]
        I, J = np.minimum(I, J), np.maximum(I, J)
        m = (J > I + 1) & ~((I == 0) & (J == n - 1)) if closed else (J > I + 1)
        m &= (lo[I, 1] <= hi[J, 1]) & (lo[J, 1] <= hi[I, 1])
        ii, jj = I[m], J[m]
        k0 = k1
        if ii.size == 0:
            continue
        A, B, C, D = a[ii], b[ii], a[jj], b[jj]
        d1, d2, d3, d4 = cross(C, D, A), cross(C, D, B), cross(A, B, C), cross(A, B, D)
        hit = (d1 * d2 < 0) & (d3 * d4 < 0)
        hit |= ((d1 == 0) & on(C, D, A)) | ((d2 == 0) & on(C, D, B)) | ((d3 == 0) & on(A, B, C)) | \
               ((d4 == 0) & on(A, B, D))
        if hit.any():
            hi_i, hj = ii[hit], jj[hit]
            best = np.lexsort((hj, hi_i))[0]
            cand = (int(hi_i[best]), int(hj[best]))
            first = min(first, cand) if first else cand
    return f"segment {first[0]} and segment {first[1]}" if first else ""


def _check_name(path: Path, key: str, v: str, allow_empty: bool = False) -> None:
    """Names become file names and CSV columns: letters, digits and _ . + = - only, at most MAX_NAME."""
    if v == "" and allow_empty:
        return
    if len(v) > MAX_NAME or not NAME_RE.fullmatch(v) or v in (".", ".."):
        raise SceneError(path, key, f"a name is 1 to {MAX_NAME} letters, digits or _ . + = - (no path "
                         "separator, no comma, not starting with . + = -)", v)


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
    r = s["run"]
    rows = r["t_end"] / r["probe_interval"]
    if rows > MAX_PROBE_ROWS:
        raise SceneError(path, "run.probe_interval", f"t_end / probe_interval = {rows:.3g} rows of probes.csv, "
                         f"more than {MAX_PROBE_ROWS:.0e}", r["probe_interval"])
    snaps = r["t_end"] / r["snapshot_interval"]
    if snaps > MAX_SNAPSHOTS:
        raise SceneError(path, "run.snapshot_interval", f"t_end / snapshot_interval = {snaps:.3g} snapshots, "
                         f"more than {MAX_SNAPSHOTS:,}", r["snapshot_interval"])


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
                                           "integrator", "smoothing_length")}
    out["checks"] = {k: s["checks"][k] for k in ("energy_gain", "mach", "density_error")}
    r = s["run"]
    out["run"] = {"t_end": r["t_end"], "snapshot_interval": r["snapshot_interval"],
                  "probe_interval": r["probe_interval"], "until_steady": r["until_steady"],
                  "steady": {k: steady[k] for k in ("probe", "window", "tol", "t_min")}}
    out["domain"] = [float(c) for c in domain]
    out["fluid"], out["walls"], out["inlets"] = fluid, walls, inlets
    out["outlets"], out["probes"] = outlets, probes
    _check_name(src, "name", name)
    check_resolved(out, src, weir="weir" in s)
    return out


def memory_budget() -> int:
    """Bytes the core may use: the smallest of the physical memory, RLIMIT_AS and RLIMIT_DATA (as the core
    reckons it, sph/limits.c)."""
    try:
        mem = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError):  # pragma: no cover - not Linux
        mem = 2**50
    for lim in (resource.RLIMIT_AS, resource.RLIMIT_DATA):
        soft, _ = resource.getrlimit(lim)
        if soft != resource.RLIM_INFINITY:
            mem = min(mem, soft)
    return mem


def bytes_per_particle(threads: int = 1) -> float:
    """The core's memory per particle (sph/limits.c): two particle sets of 21 doubles + kind, inlet, id,
    cell, capacity doubling, the per-thread pair accumulators, the snapshot buffers."""
    return 2.0 * (2.0 * (21 * 8 + 1 + 1 + 8 + 4) + 32.0 * max(threads, 1)) + 48.0


def estimate(res: dict) -> dict[str, float]:
    """What the core will allocate and do for a resolved scene, the upper bounds of the core's own check
    (sph/limits.c, same rules): particles (fluid lattice of each polygon's bounding box, wall samples per
    segment and layer, inlet buffers, the inflow over t_end as if nothing left), cells of the grid over
    the domain and the geometry, vertices, set-up work (point-in-polygon tests), time steps."""
    num, phys = res["numerics"], res["physics"]
    dx = num["dx"]
    h = num["h_over_dx"] * dx
    size = 2.0 * h * 1.05
    dyn = num["boundary"] == "dynamic"
    wl_layers = math.ceil(2.0 * h / dx) if dyn else 1.0
    wl_ds = dx if dyn else 0.5 * dx
    in_layers = math.ceil(2.0 * h / dx) + 1.0
    d = res["domain"]
    bx0, by0, bx1, by1 = d
    verts = fluid = work = walls = buffers = inflow = 0.0
    for f in res["fluid"]:
        xs, ys = [p[0] for p in f["polygon"]], [p[1] for p in f["polygon"]]
        cand = (math.floor((max(xs) - min(xs)) / dx + 1e-9) + 1.0) * (math.floor((max(ys) - min(ys)) / dx + 1e-9) + 1.0)
        fluid += cand
        work += cand * len(xs)
        verts += len(xs)
        bx0, by0, bx1, by1 = min(bx0, min(xs)), min(by0, min(ys)), max(bx1, max(xs)), max(by1, max(ys))
    wall_off = 2.0 * (0.5 * dx + wl_layers * dx) + size
    samples = 0.0
    for w in res["walls"]:
        line = w["polyline"]
        verts += len(line)
        for x, y in line:
            bx0, by0 = min(bx0, x - wall_off), min(by0, y - wall_off)
            bx1, by1 = max(bx1, x + wall_off), max(by1, y + wall_off)
        for a, b in zip(line, line[1:]):
            L = math.dist(a, b)
            walls += wl_layers * (math.floor((L + 4.0 * wall_off) / wl_ds + 0.5) + 2.0)
            samples += math.ceil(L / (0.25 * dx)) + 1.0
    work += samples * sum(len(f["polygon"]) for f in res["fluid"])
    for i in res["inlets"]:
        L = math.dist(i["p0"], i["p1"])
        buffers += in_layers * (math.floor(L / dx + 0.5) + 1.0)
        inflow += i["q"] * res["run"]["t_end"] / (dx * dx)
        back = (in_layers + 1.0) * dx + size
        xs, ys = (i["p0"][0], i["p1"][0]), (i["p0"][1], i["p1"][1])
        bx0, bx1 = min(bx0, min(xs) - back), max(bx1, max(xs) + back)
        by0, by1 = min(by0, min(ys) - back), max(by1, max(ys) + back)
    cells = (math.ceil((bx1 - bx0) / size) + 4.0) * (math.ceil((by1 - by0) / size) + 4.0)
    g = math.hypot(*phys["gravity"])
    H = max([0.0] + [f["free_surface"] - min(p[1] for p in f["polygon"]) for f in res["fluid"]]
            + [i["free_surface"] - min(i["p0"][1], i["p1"][1]) for i in res["inlets"]])
    c0 = phys["c0"] if phys["c0"] > 0 else 10.0 * max(phys["c0_vmax"], math.sqrt(2.0 * g * H))
    steps = res["run"]["t_end"] / (num["cfl"] * h / c0) if c0 > 0 else 0.0
    return {"particles": fluid + walls + buffers + inflow, "fixed": fluid + walls + buffers, "fluid": fluid,
            "walls": walls, "buffers": buffers, "inflow": inflow, "cells": cells, "vertices": verts,
            "work": work, "steps": steps, "c0": c0, "extent": (bx1 - bx0, by1 - by0), "cell_size": size}


# the core's limits (sph/sph.h)
LIMIT_PARTICLES = 1e9
LIMIT_CELLS = 1e9
LIMIT_VERTICES = 1e7
LIMIT_SETUP_WORK = 1e11
LIMIT_STEPS = 1e9
MAX_INLETS = 127
MAX_OUTLETS = 1000
GRAVITY_MAX = 1e4  # [m/s^2] |g|
FIXED_COLUMNS = ("t", "step", "dt", "n_fluid", "n_injected", "n_removed", "n_lost", "ekin", "vmax", "rho_err",
                 "energy")


def check_limits(res: dict, src: str | os.PathLike = "<scene>", threads: int = 1) -> dict[str, float]:
    """Refuse (SceneError naming the scene file) a job that cannot fit in memory or would not end: the
    core's limits (sph/limits.c) with the estimate in the message. Returns the estimate."""
    src = Path(src)
    e = estimate(res)
    avail = 0.8 * memory_budget()
    bpp = bytes_per_particle(threads)
    mem = e["particles"] * bpp
    dx, t_end = res["numerics"]["dx"], res["run"]["t_end"]
    if e["vertices"] > LIMIT_VERTICES:
        raise SceneError(src, "walls", f"the fluid polygons and wall polylines have {e['vertices']:.0f} vertices, "
                         f"more than {LIMIT_VERTICES:.0e}", e["vertices"])
    if e["particles"] > LIMIT_PARTICLES or mem > avail:
        by_time = e["fixed"] <= LIMIT_PARTICLES and e["fixed"] * bpp <= avail
        raise SceneError(src, "run.t_end" if by_time else "numerics.dx",
                         f"the scene needs up to {e['particles']:.3g} particles (fluid lattice {e['fluid']:.3g}, "
                         f"walls {e['walls']:.3g}, inlet buffers {e['buffers']:.3g}, inflow over run.t_end "
                         f"{e['inflow']:.3g}) and about {_gib(mem)} of memory on {threads} thread(s); this machine "
                         f"allows {_gib(avail)} (80 % of the memory or address-space limit) and at most "
                         f"{LIMIT_PARTICLES:.0e} particles", t_end if by_time else dx)
    cmem = e["cells"] * 21.0
    if e["cells"] > LIMIT_CELLS or mem + cmem > avail:
        raise SceneError(src, "domain", f"the cell grid over the domain and the geometry ({e['extent'][0]:.4g} x "
                         f"{e['extent'][1]:.4g} m, cells of {e['cell_size']:.3g} m) needs {e['cells']:.3g} cells "
                         f"({_gib(cmem)}); the limit is {LIMIT_CELLS:.0e} cells and {_gib(avail)} with the "
                         "particles: shrink the domain or raise numerics.dx", res["domain"])
    if e["work"] > LIMIT_SETUP_WORK:
        raise SceneError(src, "fluid", f"setting up the lattice takes about {e['work']:.3g} point-in-polygon tests, "
                         f"more than {LIMIT_SETUP_WORK:.0e}: simplify the polygons or raise numerics.dx", dx)
    if e["steps"] > LIMIT_STEPS:
        raise SceneError(src, "run.t_end", f"the run needs at least {e['steps']:.3g} time steps (dt <= cfl h / c0 "
                         f"with c0 = {e['c0']:.3g} m/s), more than {LIMIT_STEPS:.0e}", t_end)
    return e


def _gib(b: float) -> str:
    return f"{b / 2**30:.3g} GiB"


def check_resolved(res: dict, src: str | os.PathLike = "<scene>", weir: bool = False) -> None:
    """What the core would refuse or could not hold, refused here naming the scene file and key: the
    particle and cell counts against the memory, the automatic c0, fluid regions that hold no particle,
    lie outside the domain, overlap another or lie across a wall."""
    src = Path(src)
    num, phys = res["numerics"], res["physics"]
    dx = num["dx"]
    if math.hypot(*phys["gravity"]) > GRAVITY_MAX:
        raise SceneError(src, "physics.gravity", f"|g| must be at most {GRAVITY_MAX:g} m/s^2", phys["gravity"])
    for key, n_max in (("inlets", MAX_INLETS), ("outlets", MAX_OUTLETS)):
        if len(res[key]) > n_max:
            raise SceneError(src, key, f"at most {n_max}", f"{len(res[key])} {key}")
    for i, p in enumerate(res["probes"]):
        if p["name"] in FIXED_COLUMNS:
            raise SceneError(src, f"probes[{i}].name", "is the name of a fixed probes.csv column ("
                             + ", ".join(FIXED_COLUMNS) + ")", p["name"])
    check_limits(res, src)
    fkey = (lambda i, k: "weir.geometry") if weir else (lambda i, k: f"fluid[{i}].{k}")
    for i, f in enumerate(res["fluid"]):
        lo = min(p[1] for p in f["polygon"])
        if f["free_surface"] < lo:
            raise SceneError(src, fkey(i, "free_surface"), f"below the bottom of the region ({lo:g} m)",
                             f["free_surface"])
    for i, inl in enumerate(res["inlets"]):
        if inl.get("follow_level") and abs(inl["normal"][1]) > 1e-12:
            raise SceneError(src, "weir.inflow_follows_level" if weir else f"inlets[{i}].follow_level",
                             "needs a vertical inlet segment (a horizontal normal)", True)
        lo = min(inl["p0"][1], inl["p1"][1])
        if inl["free_surface"] < lo:
            raise SceneError(src, "weir.inflow_level" if weir else f"inlets[{i}].free_surface",
                             f"below the lower end of the inlet ({lo:g} m)", inl["free_surface"])
    if not phys["c0"] > 0 and not phys["c0_vmax"] > 0:
        g = math.hypot(*phys["gravity"])
        H = max([f["free_surface"] - min(p[1] for p in f["polygon"]) for f in res["fluid"]]
                + [i["free_surface"] - min(i["p0"][1], i["p1"][1]) for i in res["inlets"]])
        if not g * H > 0:
            raise SceneError(src, "physics.c0", "the automatic c0 = 10 max(c0_vmax, sqrt(2 g H)) is zero "
                             "(no gravity or no depth, c0_vmax = 0): give physics.c0", phys["c0"])
    lat = [_lattice(f["polygon"], dx) for f in res["fluid"]]
    d = res["domain"]
    for i, (f, pts) in enumerate(zip(res["fluid"], lat)):
        if pts is not None and len(pts) == 0:
            raise SceneError(src, fkey(i, "box" if _is_box(f["polygon"]) else "polygon"),
                             f"region holds no particle at dx = {dx:g} m", f["polygon"])
        xs, ys = [p[0] for p in f["polygon"]], [p[1] for p in f["polygon"]]
        outside = max(xs) <= d[0] or min(xs) >= d[2] or max(ys) <= d[1] or min(ys) >= d[3]
        if not outside and pts is not None and len(pts):
            inside = (pts[:, 0] > d[0]) & (pts[:, 0] < d[2]) & (pts[:, 1] > d[1]) & (pts[:, 1] < d[3])
            outside = not inside.any()
        if outside:
            raise SceneError(src, "domain" if not weir else "weir.geometry",
                             f"fluid region {f['name']!r} lies wholly outside the domain {_show(d)}: every "
                             "particle would be lost at the first step", f["polygon"])
    for i, fi in enumerate(res["fluid"]):
        for j in range(i + 1, len(res["fluid"])):
            fj = res["fluid"][j]
            pts = lat[i] if lat[i] is not None and (lat[j] is None or len(lat[i]) <= len(lat[j])) else lat[j]
            other = fj if pts is lat[i] else fi
            if pts is None or not _bbox_overlap(fi["polygon"], fj["polygon"]):
                continue
            hit = _deep_inside(other["polygon"], pts, 0.5 * dx - 1e-9)
            if hit is not None:
                raise SceneError(src, fkey(j, "polygon"), f"overlaps fluid region {fi['name']!r} (fluid[{i}]): "
                                 f"both would put particles near ({hit[0]:.4g}, {hit[1]:.4g}) m; give each part of "
                                 "the water to one region only", fj["polygon"])
    for i, f in enumerate(res["fluid"]):
        for w_i, w in enumerate(res["walls"]):
            samples = _wall_samples(w["polyline"], 0.25 * dx)
            if samples is None or not _bbox_overlap(f["polygon"], w["polyline"]):
                continue
            hit = _deep_inside(f["polygon"], samples, 0.5 * dx + 1e-9, strict=True)
            if hit is not None:
                raise SceneError(src, fkey(i, "polygon"), f"lies across wall \"{w['name']}\" (walls[{w_i}]), which "
                                 f"passes ({hit[0]:.4g}, {hit[1]:.4g}) m inside the region; give the water on each "
                                 "side of the wall its own region", f["polygon"])


_WORK = 5e7  # largest point x edge count of the vectorised geometry checks (a few tenths of a second)
_POINTS = 2e6  # largest lattice built here (a few arrays of 16 MB)


def _is_box(poly) -> bool:
    return len(poly) == 4 and len({p[0] for p in poly}) == 2 and len({p[1] for p in poly}) == 2


def _bbox_overlap(p, q) -> bool:
    return not (max(a[0] for a in p) < min(a[0] for a in q) or max(a[0] for a in q) < min(a[0] for a in p)
                or max(a[1] for a in p) < min(a[1] for a in q) or max(a[1] for a in q) < min(a[1] for a in p))


def _lattice(poly, dx: float):
    """The core's fluid lattice of a region (spacing dx, offset dx/2, points closer than dx/2 to an edge
    dropped) as an (n, 2) array; None when it is too large to build here (then it is not empty: the
    area holds many particles)."""
    import numpy as np  # noqa: PLC0415

    xs = [p[0] for p in poly]
    ys = [p[1] for p in poly]
    nx = int(math.floor((max(xs) - min(xs)) / dx + 1e-9))
    ny = int(math.floor((max(ys) - min(ys)) / dx + 1e-9))
    if nx <= 0 or ny <= 0:
        return np.zeros((0, 2))
    if float(nx) * ny > _POINTS or float(nx) * ny * len(poly) > _WORK:
        return None
    gx = min(xs) + (np.arange(nx) + 0.5) * dx
    gy = min(ys) + (np.arange(ny) + 0.5) * dx
    X, Y = np.meshgrid(gx, gy)
    pts = np.column_stack([X.ravel(), Y.ravel()])
    ins, dist = _inside_dist(poly, pts)
    return pts[ins & (dist >= 0.5 * dx - 1e-9)]


def _inside_dist(poly, pts):
    """(inside, distance to the nearest edge) of points (n, 2) for a closed polygon (even-odd rule)."""
    import numpy as np  # noqa: PLC0415

    x, y = pts[:, 0], pts[:, 1]
    inside = np.zeros(len(pts), dtype=bool)
    dist = np.full(len(pts), np.inf)
    n = len(poly)
    for i in range(n):
        (x1, y1), (x2, y2) = poly[i], poly[(i + 1) % n]
        if y1 != y2:
            c = ((y1 > y) != (y2 > y)) & (x < x1 + (y - y1) * (x2 - x1) / (y2 - y1))
            inside ^= c
        ex, ey = x2 - x1, y2 - y1
        L2 = ex * ex + ey * ey
        t = np.clip(((x - x1) * ex + (y - y1) * ey) / L2, 0.0, 1.0) if L2 > 0 else np.zeros(len(pts))
        dist = np.minimum(dist, np.hypot(x - (x1 + t * ex), y - (y1 + t * ey)))
    return inside, dist


def _deep_inside(poly, pts, margin: float, strict: bool = False):
    """The first point of pts inside poly and farther than margin from its edges (>= margin unless
    strict), or None."""
    import numpy as np  # noqa: PLC0415

    if pts is None or len(pts) == 0:
        return None
    step = max(1, int(len(pts) * len(poly) / _WORK) + 1) if len(pts) * len(poly) > _WORK else 1
    step = max(step, int(len(pts) / _POINTS) + 1)
    sub = pts[::step]
    ins, dist = _inside_dist(poly, sub)
    ok = ins & ((dist > margin) if strict else (dist >= margin))
    k = np.flatnonzero(ok)
    return None if k.size == 0 else (float(sub[k[0], 0]), float(sub[k[0], 1]))


def _wall_samples(line, step: float):
    """Points along a polyline every `step` (the core's wall-across-fluid test), or None if too many."""
    import numpy as np  # noqa: PLC0415

    out = []
    total = 0
    for a, b in zip(line, line[1:]):
        ns = int(math.ceil(math.dist(a, b) / step))
        total += ns + 1
        if total > _WORK / 100:
            return None
        t = np.arange(ns + 1) / (ns if ns else 1)
        out.append(np.column_stack([a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t]))
    return np.concatenate(out) if out else np.zeros((0, 2))


def _rel(p: Path) -> str:
    try:
        return str(p.resolve().relative_to(REPO))
    except ValueError:
        return str(p)


def _box_poly(b: list[float]) -> list[list[float]]:
    return [[b[0], b[1]], [b[2], b[1]], [b[2], b[3]], [b[0], b[3]]]


def _auto_domain(fluid, walls, inlets, outlets, num) -> list[float]:
    pts = [p for f in fluid for p in f["polygon"]] + [p for w in walls for p in w["polyline"]]
    pts += [p for i in inlets for p in (i["p0"], i["p1"])]
    pts += [[o["box"][0], o["box"][1]] for o in outlets] + [[o["box"][2], o["box"][3]] for o in outlets]
    m = 4.0 * num["h_over_dx"] * num["dx"]  # [m] room for boundary layers and inlet buffers
    return [min(p[0] for p in pts) - m, min(p[1] for p in pts) - m,
            max(p[0] for p in pts) + m, max(p[1] for p in pts) + m]


def write_json(resolved: dict, path: str | os.PathLike) -> None:
    """Write ``scene.json`` atomically (a temporary file, flushed to disk, renamed into place); strict JSON
    (a non-finite number is a bug: ValueError). On a write error (OSError) nothing is left behind."""
    path = Path(path)
    text = json.dumps(resolved, indent=2, allow_nan=False) + "\n"
    tmp = path.with_name(path.name + ".tmp")
    try:
        with open(tmp, "w") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
