"""compare.nappe_state against synthetic nappes: a free jet at zero pressure whose body follows Eqs. 1-2 reads no
suction and Eqs. 1-2's thickness; the same jet under a uniform suction reads it in every particle of the jet zone
and in the page's table."""
from __future__ import annotations

import math

import numpy as np
import pytest
import pyvista as pv

from compare._synthetic import write_sph_run
from compare.analysis import analyse
from compare.nappe_state import SUCTION, nappe_state
from compare.readers import read_run
from compare.validation import main_validation
from weirlab.reference import G


def test_a_free_jet_reads_no_suction_and_the_equations_thickness(tmp_path):
    h, dx = 0.5, 0.02
    run = write_sph_run(tmp_path / "A2-dx0.02-trim", h=h, dx=dx, Q=0.156, P=2.0)
    s = nappe_state(analyse(read_run(run)))
    assert s.frames == 3 and s.crest.n > 0 and s.jet.n > 0
    assert s.jet.p_mean == 0.0 and s.jet.suction == 0.0 and s.crest.suction == 0.0
    assert abs(s.jet.rho_err) < 1e-12
    for k in s.thickness:  # the lattice's surfaces: within a spacing of the equations' thickness
        assert s.thickness[k] == pytest.approx(s.thickness_eq[k], abs=dx / h)
    assert math.isnan(s.wall_p_crest)  # the synthetic walls carry no pressure
    assert s.to_json()["wall_p_crest"] is None  # strict JSON for the record

    p_suck = -2.0 * SUCTION * 1000.0 * G * h  # [Pa] twice the threshold
    for f in sorted((run / "snapshots").glob("*.vtp")):
        m = pv.read(f)
        x = np.asarray(m.points)[:, 0]
        p = np.asarray(m.point_data["pressure"]).copy()
        p[(np.asarray(m.point_data["kind"]) == 0) & (x > 0.25 * h)] = p_suck
        m.point_data["pressure"] = p
        m.save(f, binary=True)
    s2 = nappe_state(analyse(read_run(run)))
    assert s2.jet.suction == 1.0 and s2.jet.p_mean == pytest.approx(p_suck) and s2.jet.p_q05 == pytest.approx(p_suck)
    assert s2.crest.suction == 0.0
    out = tmp_path / "validation.md"
    assert main_validation([str(run), "-o", str(out)]) == 0
    text = out.read_text()
    assert "## The nappe's state (SPH)" in text
    row = next(ln for ln in text.split("## The nappe's state")[1].splitlines() if ln.startswith("| A2-dx0.02-trim "))
    assert f"{p_suck / 1000:.2f} / {p_suck / 1000:.2f}" in row and "100.0 %" in row
