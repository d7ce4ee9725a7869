"""The weir's geometry as `meshes/weir.geo` writes it: the one place its numbers are typed.

The parameters of the file's ``DefineConstant[...]`` blocks are read as text (no gmsh needed): each
``NAME = {VALUE, ...}`` whose VALUE is a number or an arithmetic expression of the names before it
(``y_down = {-P, ...}``, ``lc_far = {4*lc, ...}``). Coordinates [m]: origin at the crest, x downstream, y up.

    geo = read_geo()            # -> {"P": 2.8, "L_res": 5.0, "x_gauge": -1.5, "width": 0.2, ...}
"""
from __future__ import annotations

import ast
import operator
import re
from functools import lru_cache
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
GEO = REPO / "meshes" / "weir.geo"

_BLOCK = re.compile(r"DefineConstant\s*\[(.*?)\]\s*;", re.S)
_ENTRY = re.compile(r"([A-Za-z_]\w*)\s*=\s*\{\s*([^,{}]+?)\s*,")
_OPS = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul, ast.Div: operator.truediv,
        ast.USub: operator.neg, ast.UAdd: operator.pos}


class GeoError(ValueError):
    """A .geo file whose parameters cannot be read; the message names the file and the parameter."""


def _eval(expr: str, known: dict[str, float], path: Path, name: str) -> float:
    """A number or + - * / of numbers and earlier parameters (nothing else is evaluated)."""
    def go(n: ast.AST) -> float:
        if isinstance(n, ast.Constant) and isinstance(n.value, (int, float)) and not isinstance(n.value, bool):
            return float(n.value)
        if isinstance(n, ast.Name) and n.id in known:
            return known[n.id]
        if isinstance(n, ast.BinOp) and type(n.op) in _OPS:
            return _OPS[type(n.op)](go(n.left), go(n.right))
        if isinstance(n, ast.UnaryOp) and type(n.op) in _OPS:
            return _OPS[type(n.op)](go(n.operand))
        raise GeoError(f"{path}: {name}: not a number or an expression of earlier parameters (got {expr!r})")
    try:
        return go(ast.parse(expr, mode="eval").body)
    except SyntaxError:
        raise GeoError(f"{path}: {name}: not a number or an expression of earlier parameters (got {expr!r})") from None


@lru_cache(maxsize=8)
def _read(path: str, mtime_ns: int) -> tuple[tuple[str, float], ...]:
    p = Path(path)
    text = re.sub(r"//[^\n]*", "", p.read_text())
    out: dict[str, float] = {}
    for block in _BLOCK.findall(text):
        for name, expr in _ENTRY.findall(block):
            out[name] = _eval(expr, out, p, name)
    if not out:
        raise GeoError(f"{p}: no DefineConstant parameters")
    return tuple(out.items())


def read_geo(path: str | Path = GEO) -> dict[str, float]:
    """The default parameters [m, -] of a .geo file (``gmsh -setnumber`` overrides are not applied)."""
    p = Path(path)
    try:
        return dict(_read(str(p.resolve()), p.stat().st_mtime_ns))
    except OSError as e:
        raise GeoError(f"{p}: cannot read the geometry ({e.strerror or e})") from None
