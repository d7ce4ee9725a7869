"""The solvers' command lines of a rung (the engine, studies/engine.py, runs them, under the rung's wall cap)."""
from __future__ import annotations

import sys
from pathlib import Path

from .model import Rung

REPO = Path(__file__).resolve().parent.parent.parent
PY = sys.executable


def sph_command(case: str, rung: Rung, threads: int, out: Path) -> list[str]:
    """The `python -m sph weir` command line of a rung."""
    return [PY, "-m", "sph", "weir", "--case", case, "--dx", f"{rung.resolution:g}", "--domain", rung.scene,
            "--threads", str(threads), "--quiet", "--force", "-o", str(out)]


def foam_command(case: str, rung: Rung, out: Path) -> list[str]:
    """The `python -m foam_cases` command line of a rung."""
    return [PY, "-m", "foam_cases", "--case", case, "--cell", f"{rung.resolution:g}", "--quiet", "--force",
            "-o", str(out)]
