"""The interFoam weir model (foam_cases): the template, the driver's checks, a very coarse regression run.

All tests need OpenFOAM v1912 (foamDictionary, gmsh, gmshToFoam, interFoam); they carry the `foam` marker.
"""
from __future__ import annotations

import json
import math
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from foam_cases import Parameters, ParameterError, parameters_text, prepare, run
from foam_cases.case import TEMPLATE, _env

pytestmark = [
    pytest.mark.foam,
    pytest.mark.skipif(shutil.which("interFoam") is None or shutil.which("foamDictionary") is None,
                       reason="OpenFOAM (interFoam, foamDictionary) not installed"),
]
REPO = Path(__file__).resolve().parent.parent


def _expand(case: Path, rel: str) -> str:
    """The dictionary as OpenFOAM reads it: includes, $var and #eval expanded."""
    r = subprocess.run(["foamDictionary", "-expand", rel], cwd=case, env=_env(case), capture_output=True,
                       text=True, timeout=60)
    assert r.returncode == 0, r.stdout + r.stderr
    return r.stdout


def _entry(text: str, key: str) -> str:
    for line in text.splitlines():
        parts = line.strip().rstrip(";").split(None, 1)
        if len(parts) == 2 and parts[0] == key:
            return parts[1].strip()
    raise KeyError(key)


def test_template_parameters_file_is_the_writer_output():
    """The template ships exactly what the driver writes for the defaults (one source of the layout)."""
    assert (TEMPLATE / "system" / "parameters").read_text() == parameters_text(Parameters())


def test_every_parameter_reaches_the_dictionaries(tmp_path):
    p = Parameters(Q=0.111, z=3.1, U0=0.21, P=2.7, L_res=4.0, x_down=1.5, y_down=-1.7, y_top=0.85, x_gauge=-1.4,
                   width=0.2, y_vent_top=-0.12, y_vent_bottom=-0.45, lc=0.05, lc_far=0.15, lc_plate=0.02, lc_jet=0.1,
                   rho_water=998.0, nu_water=1.1e-6,
                   rho_air=1.1, nu_air=1.6e-5, sigma=0.072, g=9.80, endTime=12.5, writeInterval=2.5,
                   probeInterval=0.04, maxCo=0.8, maxAlphaCo=0.7, maxDeltaT=0.005, nProcs=3, cAlpha=1.5)
    case = prepare(tmp_path / "case", p)

    def value(rel: str, entry: str) -> str:
        r = subprocess.run(["foamDictionary", "-entry", entry, "-value", rel], cwd=case, env=_env(case),
                           capture_output=True, text=True, timeout=60)
        assert r.returncode == 0, r.stdout + r.stderr
        return r.stdout.strip()

    assert value("0.orig/U", "boundaryField/inlet/type") == "variableHeightFlowRateInletVelocity"
    assert float(value("0.orig/U", "boundaryField/inlet/flowRate").split()[-1]) == pytest.approx(0.111)
    for entry, v in (("water/rho", 998.0), ("water/nu", 1.1e-6), ("air/rho", 1.1), ("air/nu", 1.6e-5),
                     ("sigma", 0.072)):
        assert float(value("constant/transportProperties", entry)) == pytest.approx(v), entry
    assert value("constant/g", "value").replace(" ", "") == "(0-9.80)"
    for entry, v in (("endTime", 12.5), ("writeInterval", 2.5), ("maxCo", 0.8), ("maxAlphaCo", 0.7),
                     ("maxDeltaT", 0.005), ("functions/gauge/writeInterval", 0.04)):
        assert float(value("system/controlDict", entry)) == pytest.approx(v), entry
    assert re.search(r"cAlpha\s+([0-9.eE+-]+);", _expand(case, "system/fvSolution")).group(1) == "1.5"
    cd = _expand(case, "system/controlDict")
    # the gauge column at x_gauge, mid-slab, from -P/2 to y_top
    start = re.findall(r"start\s*\(([^)]*)\)", cd)
    end = re.findall(r"end\s*\(([^)]*)\)", cd)
    assert len(start) == len(end) == 2
    for a, b in zip(start, end):
        assert [float(v) for v in a.split()] == pytest.approx([-1.4, -1.35, 0.1])
        assert [float(v) for v in b.split()] == pytest.approx([-1.4, 0.85, 0.1], abs=1e-5)
    sf = _expand(case, "system/setFieldsDict")
    box = re.search(r"box\s*\(([^)]*)\)\s*\(([^)]*)\)", sf)
    assert [float(b) for b in (box.group(1) + " " + box.group(2)).split()] == pytest.approx(
        [-5.0, -3.7, -1, 0, 3.1 - 2.7, 1])
    u0 = re.findall(r"volVectorFieldValue\s+U\s*\(([^)]*)\)", sf)
    assert [float(v) for v in u0[-1].split()] == pytest.approx([0.21, 0, 0])
    ts = _expand(case, "system/topoSetDict")
    vbox = re.search(r"box\s*\(([^)]*)\)\s*\(([^)]*)\)", ts)
    assert [float(b) for b in (vbox.group(1) + " " + vbox.group(2)).split()] == pytest.approx(
        [0.002, -0.45, -1, 0.002 + 0.02, -0.12, 1])  # the first cell column downstream: t_plate to t_plate + lc_plate
    assert int(value("system/decomposeParDict", "numberOfSubdomains")) == 3
    assert value("system/decomposeParDict", "coeffs/n").replace(" ", "") == "(311)"
    # the geometry and mesh values reach gmsh through Allrun's foamDictionary calls
    for key in ("P", "L_res", "t_plate", "x_down", "y_down", "y_top", "x_gauge", "width", "lc", "lc_far",
                "lc_plate", "lc_jet", "grow"):
        assert float(value("system/parameters", key)) == pytest.approx(getattr(p, key)), key
    allrun_keys = (case / "Allrun").read_text().split("for key in", 1)[1].split("\n", 1)[0].split()
    assert set(allrun_keys) == {"P", "L_res", "t_plate", "x_down", "y_down", "y_top", "x_gauge", "width",
                                "lc", "lc_far", "lc_plate", "lc_jet", "grow"}


@pytest.mark.parametrize("argv, key", [
    (["--Q", "-0.1"], "--Q"),
    (["--cell", "0"], "--cell"),
    (["--cell", "-0.02"], "--cell"),
    (["--case", "C9"], "--case"),
    (["--z", "0.5"], "z"),
    (["--np", "0"], "nProcs"),
    (["--c-alpha", "-1"], "cAlpha"),
    (["--c-alpha", "5"], "cAlpha"),
])
def test_bad_value_stops_before_meshing(tmp_path, argv, key):
    out = tmp_path / "run"
    r = subprocess.run([sys.executable, "-m", "foam_cases", *argv, "-o", str(out), "--quiet"], cwd=REPO,
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2
    assert key in r.stderr and "got" in r.stderr, r.stderr
    assert not out.exists()


def test_bad_parameters_raise_naming_key_and_value():
    with pytest.raises(ParameterError, match=r"Q: .*got -0.156"):
        Parameters(Q=-0.156).validate()
    with pytest.raises(ParameterError, match=r"lc: .*got 0"):
        Parameters(lc=0.0).validate()


def test_help():
    r = subprocess.run([sys.executable, "-m", "foam_cases", "--help"], cwd=REPO, capture_output=True,
                       text=True, timeout=60)
    assert r.returncode == 0 and "--cell" in r.stdout and "--np" in r.stdout


def _mesh(case: Path, p: Parameters) -> tuple[str, str]:
    """gmsh (dim3 = 1) -> gmshToFoam -> changeDictionary -> topoSet -> createPatch in CASE; checkMesh's
    output and the expanded constant/polyMesh/boundary"""
    env = _env(case)
    keys = []
    for key in ("P", "L_res", "t_plate", "x_down", "y_down", "y_top", "x_gauge", "width", "lc", "lc_far",
                "lc_plate", "lc_jet", "grow"):
        keys += ["-setnumber", key, repr(getattr(p, key))]
    gmsh = shutil.which("gmsh", path=env["PATH"])
    r = subprocess.run([gmsh, "-3", "-setnumber", "dim3", "1", *keys, "-format", "msh2", "-o",
                        "constant/weir.msh", "constant/weir.geo"], cwd=case, env=env, check=True,
                       capture_output=True, text=True, timeout=120)
    errors = [ln for ln in (r.stdout + r.stderr).splitlines() if ln.startswith("Error")]
    if errors:  # gmsh 4.15 exits 0 after a .geo's Error()
        raise RuntimeError("\n".join(errors))
    for cmd in (["gmshToFoam", "constant/weir.msh"], ["changeDictionary"], ["topoSet"],
                ["createPatch", "-overwrite"]):
        subprocess.run(cmd, cwd=case, env=env, check=True, capture_output=True, timeout=120)
    r = subprocess.run(["checkMesh"], cwd=case, env=env, capture_output=True, text=True, timeout=120)
    return r.stdout, _expand(case, "constant/polyMesh/boundary")


def _n_faces(bnd: str, patch: str) -> int:
    return int(_entry(bnd.split("\n    " + patch + "\n", 1)[1].split("}", 1)[0], "nFaces"))


def test_mesh_patches_and_hexahedra(tmp_path):
    """gmsh (dim3 = 1) -> gmshToFoam -> changeDictionary: hexahedra only, one cell thick, patch types,
    and the patch areas of the geometry."""
    p = Parameters.for_cell(0.08)
    case = prepare(tmp_path / "case", p)
    out, bnd = _mesh(case, p)
    assert "Mesh OK" in out, out[-3000:]
    n_cells = int(out.split("cells:")[1].split()[0])
    n_hex = int(out.split("hexahedra:")[1].split()[0])
    assert n_hex == n_cells
    types = {}
    for name in ("inlet", "outlet", "atmosphere", "walls", "weir", "frontAndBack", "vent"):
        block = bnd.split("\n    " + name + "\n", 1)[1].split("}", 1)[0]
        types[name] = _entry(block, "type")
    assert types == {"inlet": "patch", "outlet": "patch", "atmosphere": "patch", "walls": "wall",
                     "weir": "wall", "frontAndBack": "empty", "vent": "patch"}
    # the vent: the plate's downstream face between y_vent_bottom and y_vent_top (0.4 m of it)
    assert _n_faces(bnd, "vent") >= 2
    # one cell thick: frontAndBack carries two faces per cell
    assert _n_faces(bnd, "frontAndBack") == 2 * n_cells
    # the mesh fills the outline of meshes/weir.geo: its volume is the outline's area times the width
    area = (p.L_res * (p.P + p.y_top) + p.t_plate * p.y_top + (p.x_down - p.t_plate) * (p.y_top - p.y_down))
    vol = float(out.split("Total volume =")[1].split()[0].rstrip("."))
    assert vol == pytest.approx(area * p.width, rel=1e-9)


def test_a_zero_thickness_plate_is_a_baffle_with_the_vent_on_its_downstream_side(tmp_path):
    """t_plate = 0: no crest column, the plate's two faces coincide (two walls at x = 0, one cell each side),
    the mesh is whole above the crest, and the vent takes the downstream side only (as many faces as the
    2 mm plate's vent)."""
    thick = Parameters(**{**Parameters.for_cell(0.08).as_dict(), "lc_jet": 0.08})
    thin = Parameters(**{**thick.as_dict(), "t_plate": 0.0})
    (out0, bnd0), (out1, bnd1) = (_mesh(prepare(tmp_path / n, p), p) for n, p in (("thick", thick), ("thin", thin)))
    assert "Mesh OK" in out1, out1[-3000:]
    cells = [int(o.split("cells:")[1].split()[0]) for o in (out0, out1)]
    rows = math.ceil(thick.y_top / thick.lc)
    assert cells[1] == cells[0] - rows  # the crest column is gone, nothing else
    assert _n_faces(bnd1, "weir") == _n_faces(bnd0, "weir") - 1  # less the crest face; both faces kept
    assert _n_faces(bnd1, "vent") == _n_faces(bnd0, "vent") >= 2
    area = thin.L_res * (thin.P + thin.y_top) + thin.x_down * (thin.y_top - thin.y_down)
    vol = float(out1.split("Total volume =")[1].split()[0].rstrip("."))
    assert vol == pytest.approx(area * thin.width, rel=1e-9)
    # graded alike on both sides, the two faces would merge into one line: refused, naming the keys
    same = Parameters(**{**thin.as_dict(), "lc_jet": thin.lc_far})
    with pytest.raises(ParameterError, match="lc_jet"):
        same.validate("test")
    with pytest.raises(RuntimeError, match="lc_jet < lc_far"):
        _mesh(prepare(tmp_path / "same", thin), same)  # the .geo's own check, past the Python one


def test_coarse_run_settles_near_measured_head_and_conserves_mass(tmp_path):
    """A very coarse 156 l/s run (8 cm surface cells, a 3 m reservoir, a 1.2 m fall, A2's start z = 3 m):
    the head settles within 5 % of the measured 0.565 m and water in = water out within 2 % over the
    settled window."""
    p = Parameters.for_cell(0.08, Q=0.156, z=3.0, L_res=3.0, y_down=-1.2, endTime=25.0)
    s = run(tmp_path / "run", p, case="A2-ci", progress=False)
    assert s["status"] == "ok", (tmp_path / "run" / "log.Allrun").read_text()[-2000:]
    assert s["steady"]["settled"], s
    assert s["head"] == pytest.approx(0.565, rel=0.05)
    mb = s["mass_balance"]
    assert abs(mb["error"]) < 0.02, mb
    # the water that enters is the prescribed discharge, up to the smearing of the interface at the inlet
    # (measured: 0.5 % short at 8 cm cells, 0.05 % at 1 cm)
    assert mb["inflow"] == pytest.approx(0.156, rel=0.01)
    # the outputs the compare package reads
    assert (tmp_path / "run" / "case.foam").exists()
    head = np.loadtxt(tmp_path / "run" / "head.csv", delimiter=",", skiprows=1)
    assert head.shape[1] == 2 and head[-1, 0] > s["steady"]["t_settled"]
    # time 0 and the last time read by pyvista's OpenFOAM reader (no #eval left in the fields)
    pv = pytest.importorskip("pyvista")
    reader = pv.get_reader(str(tmp_path / "run" / "case.foam"))
    for tv in (reader.time_values[0], reader.time_values[-1]):
        reader.set_active_time_value(tv)
        mesh = reader.read()["internalMesh"]
        assert mesh.n_cells == s["cells"] and "alpha.water" in mesh.cell_data
    js = json.loads((tmp_path / "run" / "summary.json").read_text())
    for key in ("solver", "case", "Q", "q", "z", "cell", "cells", "np", "t_end", "wall_time_s", "steady",
                "head_measured", "mass_balance", "status"):
        assert key in js, key
    assert js["solver"] == "openfoam" and js["cells"] > 0
    from foam_cases.post import git_source
    commit, dirty = git_source()  # the source that ran (read at its start; this test changes no file)
    assert js["git_commit"] == commit and js.get("git_dirty") == dirty
    assert 0 < js["cpu_time_s"] <= js["wall_time_s"] * js["np"] + 1.0  # interFoam's own CPU seconds


def test_the_cpu_seconds_of_a_resumed_run_add_every_segment(tmp_path: Path):
    """A resumed run's earlier solver logs are kept as log.interFoam.N, each counting its ExecutionTime from 0:
    the run's CPU seconds are the sum of each log's last ExecutionTime, times the ranks."""
    from foam_cases.post import _solver_cpu

    def log(name: str, *exec_s: float) -> None:
        (tmp_path / name).write_text("".join(f"Time = {0.1 * (k + 1):g}\n\nExecutionTime = {e:g} s  ClockTime = "
                                             f"{int(2 * e)} s\n\n" for k, e in enumerate(exec_s)))
    assert _solver_cpu(tmp_path, 1) is None
    log("log.interFoam", 10.0, 25.5)
    assert _solver_cpu(tmp_path, 1) == pytest.approx(25.5)
    log("log.interFoam.1", 100.0, 271.9)
    log("log.interFoam.2", 2004.0)
    (tmp_path / "log.interFoam.orig").write_text("ExecutionTime = 9999 s  ClockTime = 1 s\n")  # not a segment
    assert _solver_cpu(tmp_path, 2) == pytest.approx(2 * (25.5 + 271.9 + 2004.0))
