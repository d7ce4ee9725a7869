"""The layers import downwards only: weirlab < sph, foam_cases < compare < studies.

Every module's imports are read from its source (ast, every import statement, also those inside functions),
so a lazy import cannot hide an arrow that runs back up. Yardstick: the layer order of the developers'
guide; sph and foam_cases stand side by side and import neither each other nor compare.
"""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
# package -> the project packages it may import besides itself
ALLOWED = {
    "weirlab": set(),
    "sph": {"weirlab"},
    "foam_cases": {"weirlab"},
    "compare": {"weirlab"},
    "studies": {"weirlab", "sph", "foam_cases", "compare"},
}


def _module(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imports(path: Path, mod: str | None = None) -> list[tuple[int, str]]:
    """(line, absolute module name) of every import in a file (module ``mod``, default from its path under
    the repository), relative ones resolved."""
    mod = mod or _module(path)
    pkg = mod if path.name == "__init__.py" else mod.rpartition(".")[0]
    out = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg.split(".")
                base = base[: len(base) - (node.level - 1)]
                name = ".".join(base + ([node.module] if node.module else []))
            else:
                name = node.module or ""
            out.append((node.lineno, name))
    return out


def _files() -> list[Path]:
    return sorted(p for pkg in ALLOWED for p in (ROOT / pkg).rglob("*.py"))


def test_every_layer_exists_and_is_read():
    for pkg in ALLOWED:
        assert (ROOT / pkg / "__init__.py").is_file(), pkg
    assert len(_files()) >= 20


@pytest.mark.parametrize("path", _files(), ids=lambda p: str(p.relative_to(ROOT)))
def test_no_import_runs_back_up(path):
    own = path.relative_to(ROOT).parts[0]
    bad = []
    for line, name in imports(path):
        top = name.split(".")[0]
        if top in ALLOWED and top != own and top not in ALLOWED[own]:
            bad.append(f"{path.relative_to(ROOT)}:{line}: {own} imports {name}")
    assert not bad, "imports that run back up the layers:\n" + "\n".join(bad)


def test_the_checker_sees_lazy_and_relative_imports(tmp_path):
    """The parser is not blind: an import inside a function and a relative one are found and resolved."""
    src = tmp_path / "x.py"
    src.write_text("import numpy\n\ndef f():\n    from sph.scene import load\n    from ..weirlab import settle\n"
                   "    from . import readers\n")
    assert [n for _, n in imports(src, "compare.sub.x")] == ["numpy", "sph.scene", "compare.weirlab", "compare.sub"]
