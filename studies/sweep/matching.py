"""Run matching: which existing run directory holds a rung of the sweep (the same resolved SPH scene, or
the same OpenFOAM parameters, but for the run length), so that it is reused instead of run again."""
from __future__ import annotations

import json
import math
import sys
from pathlib import Path

from foam_cases.parameters import CASES as FOAM_CASES
from foam_cases.parameters import Parameters
from sph import scene as _scene
from weirlab.readers import read_summary

from ..engine import FINISHED
from .model import Rung

WEIR_SCENE = Path(_scene.__file__).resolve().parent / "scenes" / "weir.toml"  # what `python -m sph weir` runs


def sph_wanted(case: str, rung: Rung) -> dict | None:
    """The resolved scene.json `python -m sph weir` would write for this rung (None if it cannot say)."""
    try:
        ov = [f'weir.case="{case}"', f"numerics.dx={rung.resolution!r}", f'weir.domain="{rung.scene}"']
        return _scene.resolve(_scene.load(WEIR_SCENE, ov), WEIR_SCENE)
    except Exception as exc:  # the front end is someone else's: never let it stop the sweep
        print(f"studies sweep: cannot resolve the SPH scene of {rung.label} ({exc}); no reuse", file=sys.stderr)
        return None


def _strip_sph(sc: dict) -> dict:
    d = json.loads(json.dumps(sc))
    for k in ("name", "source", "description"):
        d.pop(k, None)
    for k in ("until_steady", "t_end"):
        d.get("run", {}).pop(k, None)
    return d


def _close(a, b) -> bool:
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_close(a[k], b[k]) for k in a)
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(_close(x, y) for x, y in zip(a, b))
    if isinstance(a, (int, float)) and isinstance(b, (int, float)) and not isinstance(a, bool):
        return math.isclose(float(a), float(b), rel_tol=1e-9, abs_tol=1e-12)
    return a == b


def sph_matches(candidate: Path, wanted: dict) -> bool:
    """A run directory holds this rung: same resolved scene but for name, source, t_end, until_steady."""
    try:
        got = json.loads((Path(candidate) / "scene.json").read_text())
    except (OSError, ValueError):
        return False
    return isinstance(got, dict) and _close(_strip_sph(got), _strip_sph(wanted))


_FOAM_IGNORE = ("endTime", "writeInterval", "nProcs")


def foam_wanted(case: str, rung: Rung) -> dict | None:
    try:
        Q, z = FOAM_CASES[case]
        return Parameters.for_cell(rung.resolution, Q=Q, z=z).as_dict()
    except Exception as exc:
        print(f"studies sweep: cannot build the OpenFOAM parameters of {rung.label} ({exc}); no reuse",
              file=sys.stderr)
        return None


def foam_matches(candidate: Path, wanted: dict) -> bool:
    try:
        got = json.loads((Path(candidate) / "summary.json").read_text()).get("parameters")
    except (OSError, ValueError, AttributeError):
        return False
    if not isinstance(got, dict):
        return False
    a = {k: v for k, v in got.items() if k not in _FOAM_IGNORE}
    b = {k: v for k, v in wanted.items() if k not in _FOAM_IGNORE}
    return _close(a, b)


def candidates(dirs: list[Path]) -> list[Path]:
    out = []
    for d in dirs:
        if not d.is_dir():
            continue
        for sub in sorted(d.iterdir()):
            if sub.is_dir():
                out.append(sub)
                if sub.name in ("sph", "foam"):
                    out += [s for s in sorted(sub.iterdir()) if s.is_dir()]
    return out


def settled_run(run: Path) -> bool:
    s = read_summary(run)
    st = s.get("steady") or {}
    return bool(st.get("settled")) and s.get("status") in FINISHED
