"""One steady rule in two implementations: the SPH core's sph/steady.c and weirlab/settle.py (which the
OpenFOAM driver, compare and the weir CLI apply) give the same t_settled and the same settled mean on the
same series.

Yardstick: identity. t_settled is a sample time of the series, so it must be the same sample; the mean is
a sum over the same samples, so it agrees to round-off (1e-12 m). The series: a recorded SPH head series
(tests/data/sph_head_A2_dx0.04.csv: the head probe's column of the probes.csv of `python -m sph weir
--case A2 --dx 0.04 --fixed`, to 13 s) and a synthetic one (filling with a 2.4 s time constant, a 2 s seiche,
correlated noise, dry samples), each under the weir runs' rule (weirlab.settle.RULE) and under others.
"""
from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from weirlab.settle import RULE, settle

ROOT = Path(__file__).resolve().parent.parent
RECORDED = ROOT / "tests" / "data" / "sph_head_A2_dx0.04.csv"


@pytest.fixture(scope="module")
def driver(tmp_path_factory) -> Path:
    cc = shutil.which("gcc") or shutil.which("cc")
    assert cc, "a C compiler is part of the set-up (scripts/setup.sh installs gcc)"
    exe = tmp_path_factory.mktemp("c") / "steady_series"
    subprocess.run([cc, "-std=c99", "-O2", "-Wall", "-Wextra", "-pedantic", "-I", str(ROOT / "sph"), "-o", str(exe),
                    str(ROOT / "tests" / "c" / "steady_series.c"), str(ROOT / "sph" / "steady.c"), "-lm"], check=True)
    return exe


def _recorded() -> tuple[np.ndarray, np.ndarray]:
    rows = [ln.split(",") for ln in RECORDED.read_text().splitlines() if ln and not ln.startswith(("#", "t,"))]
    d = np.array(rows, dtype=float)
    return d[:, 0], d[:, 1]


def _synthetic() -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(7)
    t = np.round(np.arange(0.0, 30.0, 0.02), 10)
    noise = np.zeros(t.size)
    for k in range(1, t.size):  # AR(1), correlated over ~0.2 s, 4 mm std: the SPH probe's (sph/WEIR.md)
        noise[k] = 0.9 * noise[k - 1] + 0.004 * np.sqrt(1 - 0.81) * rng.standard_normal()
    y = 0.55 - 0.15 * np.exp(-t / 2.4) + 0.01 * np.exp(-t / 6.0) * np.sin(2 * np.pi * t / 2.0) + noise
    y[rng.choice(t.size, 40, replace=False)] = np.nan  # dry samples
    return t, y


def _c(driver: Path, tmp: Path, t, y, window, tol, t_min) -> tuple[bool, float, float]:
    f = tmp / "series.txt"
    f.write_text("".join(f"{a!r} {b!r}\n" for a, b in zip(t.tolist(), y.tolist())))
    out = subprocess.run([str(driver), str(f), repr(window), repr(tol), repr(t_min)], capture_output=True,
                         text=True, check=True).stdout.split()
    return out[0] == "1", float(out[1]), float(out[2])


RULES = [RULE, {"window": 1.0, "tol": 0.001, "t_min": 2.0}, {"window": 3.0, "tol": 0.0005, "t_min": 0.0}]


@pytest.mark.parametrize("rule", RULES, ids=lambda r: "W{window:g}-tol{tol:g}-tmin{t_min:g}".format(**r))
@pytest.mark.parametrize("series", ["recorded SPH", "synthetic"])
def test_c_and_python_settle_the_same_series_alike(driver, tmp_path, series, rule):
    t, y = _recorded() if series == "recorded SPH" else _synthetic()
    py = settle(t, y, **rule)
    settled, t_s, mean = _c(driver, tmp_path, t, y, rule["window"], rule["tol"], rule["t_min"])
    assert settled == py.settled
    if settled:
        assert t_s == py.t_settled and mean == pytest.approx(py.mean, abs=1e-12)
        assert t_s >= rule["t_min"] + 2 * rule["window"]


def test_the_shared_series_settle_under_the_weir_rule(driver, tmp_path):
    """Not vacuous: under the weir runs' rule both series do settle (and a drifting one does not, in C as
    in Python)."""
    for t, y in (_recorded(), _synthetic()):
        assert settle(t, y, **RULE).settled
    t = np.arange(0.0, 30.0, 0.02)
    y = 0.5 + 0.01 * t  # 1 cm/s: two window means always 2 cm apart
    assert not settle(t, y, **RULE).settled
    assert not _c(driver, tmp_path, t, y, RULE["window"], RULE["tol"], RULE["t_min"])[0]
