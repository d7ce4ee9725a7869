"""SPH scene front end: TOML scene -> validated, resolved ``scene.json`` (the contract is sph/SCENE.md).

One schema table, ``sph/scene_keys.toml`` (read through :mod:`sph.schema`; the C core checks scene.json
against the same table), drives validation, defaults and the ``--help-keys`` documentation. A scene kind
that builds its own geometry (the weir, sph/weir.py) adds its section's rows and its resolution with
:func:`register`; this module knows none of them. A bad scene raises :class:`SceneError`, whose text is the
one line ``FILE: KEY: what is wrong (got VALUE)``; the CLI prints it and exits with status 2 before anything
is created.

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
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

from weirlab.rundir import write_atomic

from . import schema as _schema
from .schema import Key

_ROWS, _TABLES = _schema.read_keys(_schema.SCENE_KEYS)
FORMAT: str = _TABLES["format"]
CORE_LIMITS = _schema.core_limits()  # the SPH_MAX_* constants of sph/sph.h and sph/run.h
MAX_PROBES = int(CORE_LIMITS["SPH_MAX_PROBES"])  # probes.csv columns of probes
MAX_NAME = int(CORE_LIMITS["SPH_MAX_NAME"]) - 1  # longest name the core keeps
COORD_MAX = CORE_LIMITS["SPH_MAX_COORD"]  # [m] |coordinate| limit of every point, level and station
MAX_PROBE_ROWS = CORE_LIMITS["SPH_MAX_PROBE_ROWS"]  # t_end / probe_interval: rows of probes.csv
MAX_SNAPSHOTS = CORE_LIMITS["SPH_MAX_SNAPSHOTS"]  # t_end / snapshot_interval: files in snapshots/
LIMIT_PARTICLES = CORE_LIMITS["SPH_MAX_PARTICLES"]
LIMIT_CELLS = CORE_LIMITS["SPH_MAX_CELLS"]
LIMIT_VERTICES = CORE_LIMITS["SPH_MAX_VERTICES"]  # fluid polygon and wall polyline vertices in all
LIMIT_SETUP_WORK = CORE_LIMITS["SPH_MAX_SETUP_WORK"]  # point-in-polygon tests of the set-up
LIMIT_STEPS = CORE_LIMITS["SPH_MAX_STEPS"]
MAX_INLETS = int(CORE_LIMITS["SPH_MAX_INLETS"])
MAX_OUTLETS = int(CORE_LIMITS["SPH_MAX_OUTLETS"])
MAX_REFINE = int(CORE_LIMITS["SPH_MAX_REFINE"])
MAX_SCENE_BYTES = 16 * 2**20  # a scene file is text of a few kB: refuse anything larger than 16 MiB
MAX_VERTICES = 100_000  # per wall polyline or fluid polygon (the front end's crossing check: about a second)
NAME_RE = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.+=-]*")  # run, region, wall, inlet, outlet and probe names
REPO = Path(__file__).resolve().parent.parent  # repository root: relative geometry paths start here

SCHEMA: tuple[Key, ...] = tuple(k for k in _ROWS if k.side != "json")  # the keys of a generic scene file
JSON_KEYS: tuple[Key, ...] = tuple(k for k in _ROWS if k.side != "toml")  # the keys of scene.json, in order
# Presets: named sets of the rows whose need is "preset"; a key given in the scene overrides its preset value.
PRESETS: dict[str, dict[str, Any]] = {n: {k: v for k, v in p.items() if k != "doc"}
                                      for n, p in _TABLES["preset"].items()}
PRESET_DOCS: dict[str, str] = {n: p.get("doc", "") for n, p in _TABLES["preset"].items()}
_SCHEME_KEYS = tuple(k.key.split(".", 1)[1] for k in SCHEMA if k.need == "preset")
for _n, _p in PRESETS.items():  # a preset sets exactly the preset rows, to allowed values
    if set(_p) != set(_SCHEME_KEYS):
        raise _schema.SchemaError(f"{_schema.SCENE_KEYS}: preset.{_n}: must set exactly " + ", ".join(_SCHEME_KEYS))
    for _k, _v in _p.items():
        _row = next(k for k in SCHEMA if k.key == f"numerics.{_k}")
        if _row.allowed and _v not in _row.allowed:
            raise _schema.SchemaError(f"{_schema.SCENE_KEYS}: preset.{_n}.{_k}: {_v!r} is not one of "
                                      + ", ".join(_row.allowed))

_NOTHING = object()  # SceneError: no value to show


class SceneError(Exception):
    """A bad scene: one message ``FILE: KEY: what is wrong (got VALUE)``."""

    def __init__(self, file: str | os.PathLike, key: str, what: str, got: Any = _NOTHING):
        self.file, self.key, self.what, self.got = str(file), key, what, got
        text = f"{self.file}: {key}: {what}"
        if got is not _NOTHING:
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
class Section:
    """A scene kind that builds its own geometry (sph/weir.py): its top-level table ``name`` and that table's
    rows (``rows``, keys under ``name``), the cross-key checks of a validated scene that has the table
    (``check(path, scene)``), and its resolution (``build(scene, path)`` -> an object with ``fluid``,
    ``walls``, ``inlets``, ``outlets``, ``probes``, ``domain`` in scene.json's form and ``c0``, ``c0_vmax``
    [m/s], 0 for the generic rule). ``user_keys`` maps a generic key of scene.json (``fluid[].polygon``,
    ``inlets[].free_surface``, ``domain``) to the section key a message about it names."""

    name: str
    rows: tuple[Key, ...]
    check: Callable[[Path, dict], None]
    build: Callable[[dict, Path], Any]
    user_keys: dict[str, str]
    defaults: dict[str, Any] = field(default_factory=dict)  # generic keys (dotted) whose default the kind sets


SECTIONS: dict[str, Section] = {}


def register(section: Section) -> None:
    """Add a scene kind (its table's rows join the schema; a scene with that table is resolved by it)."""
    bad = [k.key for k in section.rows if k.key.split(".")[0] != section.name or k.side != "toml"]
    if bad or section.name in {k.key.split(".")[0].split("[")[0] for k in _ROWS}:
        raise _schema.SchemaError(f"section {section.name}: its rows must be its own, side toml ({bad or section.name})")
    SECTIONS[section.name] = section
    _BY_KEY.update({k.key: k for k in section.rows})


def schema() -> tuple[Key, ...]:
    """Every key a scene file may hold: the generic rows, then each registered section's."""
    return SCHEMA + tuple(k for s in SECTIONS.values() for k in s.rows)


def _section(s: dict) -> Section | None:
    return next((sec for name, sec in SECTIONS.items() if name in s), None)


_BY_KEY = {k.key: k for k in SCHEMA}


def help_keys() -> str:
    """The schema as a text table (``python -m sph scene --help-keys``)."""
    rows = [("key", "type", "unit", "default", "allowed", "doc")]
    for k in schema():
        rows.append((k.key, k.type, k.unit, k.default_text(), k.range_text(), k.doc))
    w = [max(len(r[i]) for r in rows) for i in range(5)]
    out = []
    for r in rows:
        out.append("  ".join(r[i].ljust(w[i]) for i in range(5)) + "  " + r[5])
    out.append("")
    out.append("presets (numerics.preset):")
    for n, p in PRESETS.items():
        out.append(f"  {n}: " + ", ".join(f"{k}={_show(v)}" for k, v in p.items()) + f" ({PRESET_DOCS[n]})")
    out.append("auto: computed during resolution; preset: from numerics.preset; required: must be given")
    return "\n".join(out)


# ----------------------------------------------------------------------------------------------- loading
def load(path: str | os.PathLike, overrides: list[str] | None = None) -> dict:
    """Read, override (``KEY=VALUE``, VALUE in TOML syntax or a bare string) and validate a scene file.

    Returns the validated scene with defaults filled in; raises :class:`SceneError`."""
    path = Path(path)
    data = _parse(path, read_text(path))
    for ov in overrides or []:
        _apply_override(path, data, ov)
    for sec in SECTIONS.values():  # a scene kind's own defaults of generic keys, where the scene gives none
        if isinstance(data.get(sec.name), dict):
            for key, value in sec.defaults.items():
                *parents, leaf = key.split(".")
                node = data
                for p in parents:
                    node = node.setdefault(p, {}) if isinstance(node, dict) else None
                if isinstance(node, dict):
                    node.setdefault(leaf, json.loads(json.dumps(value)))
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
    """Check every key of ``data`` against the schema (:func:`schema`), fill defaults, check the geometry."""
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
    for k in schema():
        parent, _, leaf = k.key.rpartition(".")
        if parent != generic or leaf == "*" or leaf in out:
            continue
        ckey = f"{concrete}.{leaf}" if concrete else leaf
        if k.need == "required":
            if k.type == "table":
                raise SceneError(path, ckey, "missing table [" + ckey + "]")
            raise SceneError(path, ckey, "missing value")
        if k.need != "default":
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


def _point_list(path: Path, key: str, v: Any, n_min: int, what: str, bound: float = COORD_MAX) -> list[list[float]]:
    if not isinstance(v, list) or len(v) < n_min:
        raise SceneError(path, key, f"expected {what}: a list of at least {n_min} [x, y] points", v)
    if len(v) > MAX_VERTICES:
        raise SceneError(path, key, f"at most {MAX_VERTICES} points", f"{len(v)} points")
    pts = []
    for p in v:
        if not (isinstance(p, list) and len(p) == 2 and all(_num(c) for c in p)):
            raise SceneError(path, key, f"expected {what}: every point a pair [x, y] of numbers", v)
        pts.append([_finite(path, key, p[0], bound), _finite(path, key, p[1], bound)])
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
        out = [_finite(path, key, c) for c in v]
        if not all(_in_range(k, c) for c in out):
            raise SceneError(path, key, f"each component must be {k.range_text()} [{k.unit}]", v)
        return out
    elif t == "box":
        if not (isinstance(v, list) and len(v) == 4 and all(_num(c) for c in v)):
            raise SceneError(path, key, "expected [xmin, ymin, xmax, ymax] [m]", v)
        b = [_finite(path, key, c, _bound(k)) for c in v]
        if not (b[0] < b[2] and b[1] < b[3]):
            raise SceneError(path, key, "empty box: need xmin < xmax and ymin < ymax", v)
        return b
    elif t == "polygon":
        pts = _point_list(path, key, v, 3, "a polygon", _bound(k))
        if pts[0] == pts[-1]:
            pts = pts[:-1]
        if len(pts) < 3 or abs(_area(pts)) <= 0.0:
            raise SceneError(path, key, "polygon has no area", v)
        bad = _self_crossing(pts, closed=True)
        if bad:
            raise SceneError(path, key, f"polygon crosses itself ({bad})", v)
        return pts
    elif t == "polyline":
        pts = _point_list(path, key, v, 2, "a polyline", _bound(k))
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
    if not _in_range(k, v):
        raise SceneError(path, key, f"must be {k.range_text()} [{k.unit}]", v)
    return v


def _in_range(k: Key, v: float) -> bool:
    """v within the row's bounds (the same test as sph/scene.c's)."""
    if k.lo is not None and ((v <= k.lo) if k.lo_open else (v < k.lo)):
        return False
    return k.hi is None or v <= k.hi


def _bound(k: Key) -> float:
    """The |coordinate| bound of a box or point row (its symmetric range, else the core's)."""
    if k.lo is not None and k.hi is not None and k.lo == -k.hi:
        return k.hi
    return COORD_MAX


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
    sec = _section(s)
    if sec is not None:
        sec.check(path, s)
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
        if sec is None and pr not in names:
            raise SceneError(path, "run.steady.probe", "no probe of that name; probes: " + ", ".join(names), pr)
    if s["run"]["until_steady"] and not names and sec is None:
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
    """The resolved scene (``scene.json``): every default filled in, geometry expanded to coordinates, every
    key of :data:`JSON_KEYS` given, in the table's order."""
    src = Path(source)
    s = json.loads(json.dumps(scene))
    num = s["numerics"]
    preset = PRESETS[num["preset"]]
    for k in _SCHEME_KEYS:
        num.setdefault(k, preset[k])
    name = s.get("name") or src.stem
    sec = _section(s)
    if sec is not None:
        geo = sec.build(s, src)
        fluid, walls, inlets, outlets, probes = geo.fluid, geo.walls, geo.inlets, geo.outlets, geo.probes
        probes = probes + [p for p in s.get("probes", []) if p["name"] not in {q["name"] for q in probes}]
        if geo.c0 and not s["physics"].get("c0"):
            s["physics"]["c0"] = geo.c0
        if geo.c0_vmax and not s["physics"].get("c0_vmax"):
            s["physics"]["c0_vmax"] = geo.c0_vmax
        if geo.t_min is not None:  # the scene's start (or its user) sets when the steady rule may hold
            s.setdefault("run", {}).setdefault("steady", {})["t_min"] = geo.t_min
        domain = s.get("domain") or geo.domain
        refine = list(getattr(geo, "refine", [])) or s.get("refine", [])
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
        refine = s.get("refine", [])
    refine = [{"name": r.get("name") or f"refine{i}", "box": [float(c) for c in r["box"]]}
              for i, r in enumerate(refine)]
    steady = s["run"]["steady"]
    if "probe" not in steady:
        steady["probe"] = probes[0]["name"] if probes else ""
    if s["run"]["until_steady"] and steady["probe"] not in {p["name"] for p in probes}:
        raise SceneError(src, "run.steady.probe", "no probe of that name", steady["probe"])
    full = dict(s, format=FORMAT, name=name, source=_rel(src), domain=[float(c) for c in domain], fluid=fluid,
                walls=walls, inlets=inlets, outlets=outlets, probes=probes, refine=refine)
    out = _project(full, "")
    _check_name(src, "name", name)
    check_resolved(out, src, sec.name if sec is not None else None)
    return out


def _project(table: dict, generic: str) -> dict:
    """The scene.json rows of one table (``generic``: its schema path), in the order of :data:`JSON_KEYS`."""
    out: dict[str, Any] = {}
    for k in JSON_KEYS:
        parent, _, leaf = k.key.rpartition(".")
        if parent != generic:
            continue
        if leaf not in table:  # pragma: no cover - a resolution bug, not a user's error
            raise AssertionError(f"resolution left scene.json key {k.key} unset")
        v = table[leaf]
        if k.type == "table":
            v = _project(v, k.key)
        elif k.type == "tables":
            v = [_project(e, k.key + "[]") for e in v]
        out[leaf] = v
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


def bytes_per_particle() -> float:
    """The core's memory per particle (sph/limits.c): two particle sets of 21 doubles + kind, inlet, id,
    cell, capacity doubling, the snapshot buffers, the pair loop's chunk bounds; not per thread."""
    return 2.0 * (2.0 * (21 * 8 + 1 + 1 + 8 + 4)) + 48.0 + 4.0 / 32.0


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


FIXED_COLUMNS = ("t", "step", "dt", "n_fluid", "n_injected", "n_removed", "n_lost", "ekin", "vmax", "rho_err",
                 "energy")


def check_limits(res: dict, src: str | os.PathLike = "<scene>") -> dict[str, float]:
    """Refuse (SceneError naming the scene file) a job that cannot fit in memory or would not end: the
    core's limits (sph/limits.c) with the estimate in the message. Returns the estimate."""
    src = Path(src)
    e = estimate(res)
    avail = 0.8 * memory_budget()
    bpp = bytes_per_particle()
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
                         f"{e['inflow']:.3g}) and about {_gib(mem)} of memory; this machine "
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


def check_resolved(res: dict, src: str | os.PathLike = "<scene>", section: str | None = None) -> None:
    """What the core would refuse or could not hold, refused here naming the scene file and key: the
    particle and cell counts against the memory, the automatic c0, fluid regions that hold no particle,
    lie outside the domain, overlap another or lie across a wall."""
    src = Path(src)
    num, phys = res["numerics"], res["physics"]
    dx = num["dx"]
    g_max = _BY_KEY["physics.gravity"].hi
    if math.hypot(*phys["gravity"]) > g_max:
        raise SceneError(src, "physics.gravity", f"|g| must be at most {g_max:g} m/s^2", phys["gravity"])
    user = SECTIONS[section].user_keys if section else {}

    def ukey(generic: str, concrete: str) -> str:  # the key a message names: the section's, if it maps it
        return user.get(generic, concrete)
    if res.get("refine") and num["boundary"] != "dynamic":
        raise SceneError(src, "refine", "needs numerics.boundary = \"dynamic\" (the refined walls are dynamic "
                         "boundary particles; sph/SCENE.md, Refinement)", num["boundary"])
    for i, r in enumerate(res.get("refine", [])):
        b = r["box"]
        if not (b[2] > b[0] and b[3] > b[1]):
            raise SceneError(src, f"refine[{i}].box", "must be [xmin, ymin, xmax, ymax] with max > min", b)
    for key, n_max in (("inlets", MAX_INLETS), ("outlets", MAX_OUTLETS), ("refine", MAX_REFINE)):
        if len(res[key]) > n_max:
            raise SceneError(src, key, f"at most {n_max}", f"{len(res[key])} {key}")
    for i, p in enumerate(res["probes"]):
        if p["name"] in FIXED_COLUMNS:
            raise SceneError(src, f"probes[{i}].name", "is the name of a fixed probes.csv column ("
                             + ", ".join(FIXED_COLUMNS) + ")", p["name"])
    check_limits(res, src)
    def fkey(i: int, k: str) -> str:
        return ukey(f"fluid[].{k}", f"fluid[{i}].{k}")

    for i, f in enumerate(res["fluid"]):
        lo = min(p[1] for p in f["polygon"])
        if f["free_surface"] < lo:
            raise SceneError(src, fkey(i, "free_surface"), f"below the bottom of the region ({lo:g} m)",
                             f["free_surface"])
    for i, inl in enumerate(res["inlets"]):
        if inl.get("follow_level") and abs(inl["normal"][1]) > 1e-12:
            raise SceneError(src, ukey("inlets[].follow_level", f"inlets[{i}].follow_level"),
                             "needs a vertical inlet segment (a horizontal normal)", True)
        lo = min(inl["p0"][1], inl["p1"][1])
        if inl["free_surface"] < lo:
            raise SceneError(src, ukey("inlets[].free_surface", f"inlets[{i}].free_surface"),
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
            raise SceneError(src, ukey("domain", "domain"),
                             f"fluid region {f['name']!r} lies wholly outside the domain {_show(d)}: every "
                             "particle would be lost at the first step", f["polygon"])
    import numpy as np  # noqa: PLC0415

    # a particle deep inside two regions has the disk of radius ~dx/2 about it in both: their boxes overlap by
    # ~dx in x and in y, so pairs overlapping by less than dx/4 need no test (many small regions stay cheap)
    boxes = np.array([[min(p[0] for p in f["polygon"]), min(p[1] for p in f["polygon"]),
                       max(p[0] for p in f["polygon"]), max(p[1] for p in f["polygon"])] for f in res["fluid"]])
    tol = 0.25 * dx
    for i, fi in enumerate(res["fluid"]):
        b, rest = boxes[i], boxes[i + 1:]
        near = (rest[:, 0] < b[2] - tol) & (rest[:, 2] > b[0] + tol) & (rest[:, 1] < b[3] - tol) & (rest[:, 3] > b[1] + tol)
        for j in (np.flatnonzero(near) + i + 1).tolist():
            fj = res["fluid"][j]
            pts = lat[i] if lat[i] is not None and (lat[j] is None or len(lat[i]) <= len(lat[j])) else lat[j]
            other = fj if pts is lat[i] else fi
            if pts is None:
                continue
            hit = _deep_inside(other["polygon"], pts, 0.5 * dx - 1e-9)
            if hit is not None:
                raise SceneError(src, fkey(j, "polygon"), f"overlaps fluid region {fi['name']!r} (fluid[{i}]): "
                                 f"both would put particles near ({hit[0]:.4g}, {hit[1]:.4g}) m; give each part of "
                                 "the water to one region only", fj["polygon"])
    wall_samples = [_wall_samples(w["polyline"], 0.25 * dx) for w in res["walls"]]
    for i, f in enumerate(res["fluid"]):
        b = boxes[i]  # only the samples in the region's box can be inside it
        for w_i, w in enumerate(res["walls"]):
            samples = wall_samples[w_i]
            if samples is None:
                continue
            samples = samples[(samples[:, 0] >= b[0]) & (samples[:, 0] <= b[2]) & (samples[:, 1] >= b[1])
                              & (samples[:, 1] <= b[3])]
            hit = _deep_inside(f["polygon"], samples, 0.5 * dx + 1e-9, strict=True)
            if hit is not None:
                raise SceneError(src, fkey(i, "polygon"), f"lies across wall \"{w['name']}\" (walls[{w_i}]), which "
                                 f"passes ({hit[0]:.4g}, {hit[1]:.4g}) m inside the region; give the water on each "
                                 "side of the wall its own region", f["polygon"])


_WORK = 5e7  # largest point x edge count of the vectorised geometry checks (a few tenths of a second)
_POINTS = 2e6  # largest lattice built here (a few arrays of 16 MB)


def _is_box(poly) -> bool:
    return len(poly) == 4 and len({p[0] for p in poly}) == 2 and len({p[1] for p in poly}) == 2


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


CORE_SCENE_BYTES = int(CORE_LIMITS["SPH_MAX_SCENE_BYTES"])  # the largest scene.json the core reads


def scene_text(resolved: dict) -> str:
    """scene.json's text: indented; compact where the indented text is larger than the core reads (a start
    mapped from another run holds one region per particle). SceneError if even the compact text is."""
    text = json.dumps(resolved, indent=2, allow_nan=False) + "\n"
    if len(text.encode()) > CORE_SCENE_BYTES:
        text = json.dumps(resolved, separators=(",", ":"), allow_nan=False) + "\n"
    if len(text.encode()) > CORE_SCENE_BYTES:
        raise SceneError(Path(resolved.get("source") or "scene.json"), "fluid",
                         f"the resolved scene.json ({len(resolved.get('fluid', []))} fluid regions) is "
                         f"{len(text.encode()) / 2**20:.1f} MiB, more than the core reads "
                         f"({CORE_SCENE_BYTES // 2**20} MiB): fewer regions (a coarser dx for a start mapped "
                         "from another run)", len(text.encode()))
    return text


def write_json(resolved: dict, path: str | os.PathLike) -> None:
    """Write ``scene.json`` (scene_text) atomically (weirlab.rundir.write_atomic: a temporary file, flushed to
    disk, renamed into place); strict JSON (a non-finite number is a bug: ValueError). On a write error
    (OSError) or a scene too large for the core (SceneError) nothing is left behind."""
    write_atomic(Path(path), scene_text(resolved))
