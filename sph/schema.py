"""The one schema of the scene and the core's facts it builds on, read from the files that hold them.

Bottom layer of the front end (standard library only, no import from the package): ``sph/scene.py`` and
``sph/weir.py`` read their key tables through it, and ``make build`` runs it as the generator of the C
core's table (``python3 sph/schema.py c-header sph/scene_keys.toml -o build/scene_keys.h``).

- :func:`read_keys` -- a key table (``sph/scene_keys.toml``, ``sph/weir_keys.toml``): one :class:`Key` a row.
- :func:`schemes` -- the scheme names of ``sph/schemes.def`` by group (``KERNEL``: ``("cubic_spline", ...)``).
- :func:`core_limits` -- the ``SPH_MAX_*`` constants of ``sph/sph.h``, ``sph/run.h`` (``SPH_MAX_PROBES``: 16, ...).
- :func:`c_header` -- the X-macro list ``SCENE_KEY(...)`` of the rows of scene.json, for ``sph/scene.c``.

The format of a key table is documented in ``sph/scene_keys.toml`` itself and in sph/SCENE.md.
"""
from __future__ import annotations

import ast
import math
import os
import re
import sys
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
SCENE_KEYS = HERE / "scene_keys.toml"
SCHEMES_DEF = HERE / "schemes.def"
SPH_H = HERE / "sph.h"
CORE_HEADERS = (SPH_H, HERE / "run.h")  # where the core's SPH_MAX_* limits are defined

TYPES = ("str", "float", "bool", "vec2", "box", "polygon", "polyline", "table", "tables", "pairs")
NEEDS = ("default", "required", "auto", "preset", "optional")
SIDES = ("both", "toml", "json")
# the C reader's kind of each type (sph/scene.c); pairs never reach scene.json
C_KIND = {"str": "STR", "float": "NUMBER", "bool": "BOOL", "vec2": "VEC2", "box": "BOX", "polygon": "POINTS",
          "polyline": "POINTS", "table": "OBJECT", "tables": "ARRAY"}
MIN_POINTS = {"polygon": 3, "polyline": 2}


class SchemaError(Exception):
    """A key table, schemes.def or sph.h that cannot be read: ``FILE: what is wrong``."""


@dataclass(frozen=True)
class Key:
    """One row of a key table. ``key`` is a dotted path; ``[]`` marks the members of an array of tables
    and ``*`` any name (``weir.cases.*.Q``). ``need`` says where the value comes from when the scene does
    not give it: ``default`` (``default``), ``required``, ``auto`` (computed during resolution), ``preset``
    (``numerics.preset``), ``optional`` (no value). ``side``: ``both`` (the scene file and scene.json),
    ``toml`` (only the scene file), ``json`` (only scene.json, written by the front end). Every key of
    scene.json is required there. ``lo``/``hi`` bound a number (each component of a vector or point),
    ``lo`` exclusive when ``lo_open``; ``lo_text``/``hi_text`` name an sph.h constant when the bound is one."""

    key: str
    type: str
    unit: str
    need: str
    default: Any
    doc: str
    side: str = "both"
    allowed: tuple[str, ...] | None = None
    schemes: str = ""  # schemes.def group whose names are allowed
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    lo_text: str = ""
    hi_text: str = ""

    def default_text(self) -> str:
        if self.need == "default":
            return _toml(self.default)
        return {"required": "required", "auto": "auto", "preset": "preset", "optional": "-"}[self.need]

    def range_text(self) -> str:
        if self.allowed:
            return " | ".join(self.allowed)
        if self.lo is None and self.hi is None:
            return ""
        lo = "" if self.lo is None else (f"> {self.lo:g}" if self.lo_open else f">= {self.lo:g}")
        hi = "" if self.hi is None else f"<= {self.hi:g}"
        return ", ".join(s for s in (lo, hi) if s)


def _toml(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return repr(v)
    if isinstance(v, list):
        return "[" + ", ".join(_toml(e) for e in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k} = {_toml(e)}" for k, e in v.items()) + "}"
    return repr(v)


# ---------------------------------------------------------------------------------------- schemes.def
_SCHEME_LINE = re.compile(r'^\s*SCHEME\(\s*([A-Z_][A-Z0-9_]*)\s*,\s*([A-Za-z_]\w*)\s*,\s*"([^"\\]*)"\s*,\s*(\w+)\s*\)')


def schemes(path: str | os.PathLike = SCHEMES_DEF) -> dict[str, tuple[str, ...]]:
    """The scene names of the core's interchangeable parts, by group, in the order of ``schemes.def``
    (every line ``SCHEME(GROUP, ENUM_NAME, "scene_name", prefix)``)."""
    path = Path(path)
    out: dict[str, list[str]] = {}
    try:
        text = path.read_text()
    except OSError as e:
        raise SchemaError(f"{path}: cannot read the scheme list ({e.strerror or e})") from None
    for n, line in enumerate(text.splitlines(), 1):
        m = _SCHEME_LINE.match(line)
        if m:
            out.setdefault(m.group(1), []).append(m.group(3))
        elif line.lstrip().startswith("SCHEME("):
            raise SchemaError(f"{path}: line {n}: not SCHEME(GROUP, ENUM_NAME, \"scene_name\", prefix): {line.strip()}")
    if not out:
        raise SchemaError(f"{path}: no SCHEME(...) entry")
    return {g: tuple(v) for g, v in out.items()}


# ---------------------------------------------------------------------------------------------- sph.h
_DEFINE = re.compile(r"^#define\s+(SPH_MAX_\w+)\s+(.+?)\s*(/\*.*)?$")


def _eval(node: ast.AST) -> float:
    """A constant expression of numbers, + - * / << and parentheses (the values of sph.h)."""
    if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)) and not isinstance(node.value, bool):
        return node.value
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
        v = _eval(node.operand)
        return -v if isinstance(node.op, ast.USub) else v
    if isinstance(node, ast.BinOp):
        a, b = _eval(node.left), _eval(node.right)
        ops = {ast.Add: lambda: a + b, ast.Sub: lambda: a - b, ast.Mult: lambda: a * b, ast.Div: lambda: a / b,
               ast.LShift: lambda: int(a) << int(b)}
        if type(node.op) in ops:
            return ops[type(node.op)]()
    raise ValueError("not a constant expression")


def core_limits(paths: tuple[str | os.PathLike, ...] = CORE_HEADERS) -> dict[str, float]:
    """The core's limits: every ``#define SPH_MAX_NAME VALUE`` of the headers whose value is a number."""
    text = ""
    for path in map(Path, paths):
        try:
            text += path.read_text() + "\n"
        except OSError as e:
            raise SchemaError(f"{path}: cannot read the core's limits ({e.strerror or e})") from None
    out: dict[str, float] = {}
    for line in text.splitlines():
        m = _DEFINE.match(line.strip())
        if not m:
            continue
        try:
            out[m.group(1)] = _eval(ast.parse(m.group(2), mode="eval").body)
        except (SyntaxError, ValueError, TypeError, ZeroDivisionError):
            continue
    return out


# ------------------------------------------------------------------------------------------ key tables
def _bound(path: Path, key: str, which: str, v: Any, limits: dict[str, float]) -> tuple[float | None, str]:
    """A bound as (value, sph.h name or ''): a number, or the name of an sph.h constant, maybe negated."""
    if v is None:
        return None, ""
    if isinstance(v, (int, float)) and not isinstance(v, bool):
        return float(v), ""
    if isinstance(v, str):
        name = v.lstrip("-")
        if name in limits:
            return (-1.0 if v.startswith("-") else 1.0) * float(limits[name]), v
    raise SchemaError(f"{path}: {key}: {which} must be a number or the name of an SPH_MAX_* constant of "
                      f"sph/sph.h (got {v!r})")


def read_keys(path: str | os.PathLike, scheme_path: str | os.PathLike = SCHEMES_DEF,
              limits_paths: tuple[str | os.PathLike, ...] = CORE_HEADERS) -> tuple[tuple[Key, ...], dict[str, Any]]:
    """The rows of a key table and its other top-level tables (``preset``, ``format``), checked: a row
    that does not follow the format raises SchemaError naming the file and key."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text())
    except (OSError, tomllib.TOMLDecodeError) as e:
        raise SchemaError(f"{path}: cannot read the key table ({e})") from None
    groups = schemes(scheme_path)
    limits = core_limits(limits_paths)
    rows = []
    seen = set()
    for i, r in enumerate(data.pop("key", [])):
        key = r.get("key")
        if not isinstance(key, str) or not key:
            raise SchemaError(f"{path}: key[{i}]: no key name")
        unknown = set(r) - {"key", "type", "unit", "need", "default", "doc", "side", "allowed", "schemes", "min",
                            "max", "min_open"}
        if unknown:
            raise SchemaError(f"{path}: {key}: unknown field {sorted(unknown)[0]!r}")
        if key in seen:
            raise SchemaError(f"{path}: {key}: listed twice")
        seen.add(key)
        t, side = r.get("type"), r.get("side", "both")
        need = r.get("need", "default" if "default" in r else None)
        if t not in TYPES or side not in SIDES or need not in NEEDS or ("default" in r) != (need == "default"):
            raise SchemaError(f"{path}: {key}: needs a type ({', '.join(TYPES)}), a default or need "
                              f"({', '.join(NEEDS[1:])}), side {', '.join(SIDES)}")
        if not isinstance(r.get("doc"), str) or not r["doc"]:
            raise SchemaError(f"{path}: {key}: no doc")
        allowed = r.get("allowed")
        group = r.get("schemes", "")
        if group:
            if group not in groups:
                raise SchemaError(f"{path}: {key}: no group {group!r} in {Path(scheme_path).name} "
                                  f"(groups: {', '.join(groups)})")
            allowed = groups[group]
        if isinstance(allowed, str):  # the names of a top-level table of the file (the presets)
            if not isinstance(data.get(allowed), dict):
                raise SchemaError(f"{path}: {key}: allowed names the table {allowed!r}, which the file lacks")
            allowed = tuple(data[allowed])
        if allowed is not None:
            allowed = tuple(allowed)
        lo, lo_text = _bound(path, key, "min", r.get("min"), limits)
        hi, hi_text = _bound(path, key, "max", r.get("max"), limits)
        rows.append(Key(key, t, r.get("unit", ""), need, r.get("default"), r["doc"], side, allowed, group,
                        lo, hi, bool(r.get("min_open", False)), lo_text, hi_text))
    return tuple(rows), data


# --------------------------------------------------------------------------------------- the C header
def _c_num(v: float | None, text: str, inf: str) -> str:
    if v is None:
        return inf
    if text:
        return f"(-{text[1:]})" if text.startswith("-") else text
    return repr(float(v)) if math.isfinite(v) else inf


def c_header(rows: tuple[Key, ...], fmt: str, source: str) -> str:
    """The rows of scene.json as an X-macro list for sph/scene.c:
    ``SCENE_KEY("physics.rho0", NUMBER, 0.001, 1000000.0, 0, 0)`` = key, kind, lo, hi, lo exclusive, the
    fewest points of a point list."""
    out = [f"/* scene_keys.h: the keys of scene.json. Generated by sph/schema.py from {source}; not to be",
           " * edited or committed (make build writes it). Each row:",
           " *   SCENE_KEY(key, kind, lo, hi, lo_open, min_points)",
           " * kind STR NUMBER BOOL VEC2 BOX POINTS OBJECT ARRAY; lo/hi bound every number of the value",
           " * (lo exclusive when lo_open); min_points: the fewest [x, y] points of a POINTS value. */",
           f'#define SCENE_FORMAT "{fmt}"']
    for k in rows:
        if k.side == "toml":
            continue
        kind = C_KIND.get(k.type)
        if kind is None:
            raise SchemaError(f"{source}: {k.key}: type {k.type} cannot be in scene.json (side = \"toml\")")
        lo = _c_num(k.lo, k.lo_text, "(-HUGE_VAL)")
        hi = _c_num(k.hi, k.hi_text, "HUGE_VAL")
        out.append(f'SCENE_KEY("{k.key}", {kind}, {lo}, {hi}, {int(k.lo_open)}, {MIN_POINTS.get(k.type, 0)})')
    return "\n".join(out) + "\n"


def write_atomic(path: Path, text: str) -> None:
    """Write text to path through a temporary file renamed into place."""
    tmp = path.with_name(path.name + ".tmp")
    try:
        tmp.write_text(text)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def main(argv: list[str] | None = None) -> int:
    """``python3 sph/schema.py c-header TABLE.toml -o OUT.h``: the generator of the core's key table."""
    import argparse  # noqa: PLC0415

    ap = argparse.ArgumentParser(prog="sph/schema.py", description=main.__doc__)
    ap.add_argument("what", choices=["c-header"])
    ap.add_argument("table", type=Path)
    ap.add_argument("-o", "--out", type=Path, required=True)
    a = ap.parse_args(argv)
    try:
        rows, rest = read_keys(a.table)
        text = c_header(rows, str(rest.get("format", "")), a.table.as_posix())
    except SchemaError as e:
        print(f"sph/schema.py: {e}", file=sys.stderr)
        return 2
    a.out.parent.mkdir(parents=True, exist_ok=True)
    write_atomic(a.out, text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
