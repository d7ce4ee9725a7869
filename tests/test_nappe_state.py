"""compare.nappe_state against synthetic nappes: a free jet at zero pressure whose body follows Eqs. 1-2 reads no
suction and Eqs. 1-2's thickness; the same jet under a uniform suction reads it in every particle of the jet zone
and in the page's table; a flow of one Bernoulli head reads it in the approach, the crest zone and the jet, and a
jet that lost head reads the loss (to the float32 of the snapshots)."""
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


def _set_velocity(run, head_of) -> None:
    """give every fluid particle of the synthetic run's snapshots the speed at which its Bernoulli head
    y + |u|^2 / 2g + p / (rho0 g) equals head_of(x) [m], along x"""
    for f in sorted((run / "snapshots").glob("*.vtp")):
        m = pv.read(f)
        x, y = np.asarray(m.points)[:, 0], np.asarray(m.points)[:, 1]
        p = np.asarray(m.point_data["pressure"], float)
        fluid = np.asarray(m.point_data["kind"]) == 0
        u2 = 2.0 * G * (head_of(x) - y - p / (1000.0 * G))
        assert np.all(u2[fluid] >= 0.0)
        u = np.zeros((len(x), 3))
        u[fluid, 0] = np.sqrt(u2[fluid])
        m.point_data["velocity"] = u
        m.save(f, binary=True)


def test_the_bernoulli_head_is_carried_from_the_approach_into_the_jet_and_a_loss_reads(tmp_path):
    h = 0.5
    run = write_sph_run(tmp_path / "A2-dx0.02-trim", h=h, dx=0.02, Q=0.156, P=2.0)
    _set_velocity(run, lambda x: np.full_like(x, 1.01 * h))  # no loss: one head everywhere
    s = nappe_state(analyse(read_run(run)))
    assert s.approach.n > 0
    for z in (s.approach, s.crest, s.jet):
        assert z.energy == pytest.approx(1.01, abs=1e-4)
    _set_velocity(run, lambda x: np.where(x > 0.25 * h, 0.9 * h, 1.01 * h))  # the jet lost 0.11 h
    s = nappe_state(analyse(read_run(run)))
    assert s.approach.energy == pytest.approx(1.01, abs=1e-4) and s.jet.energy == pytest.approx(0.9, abs=1e-4)
    out = tmp_path / "validation.md"
    assert main_validation([str(run), "-o", str(out)]) == 0
    row = next(ln for ln in out.read_text().split("## The nappe's state")[1].splitlines()
               if ln.startswith("| A2-dx0.02-trim "))
    assert "| 1.010 / 1.010 / 0.900 |" in row


def test_the_repulsive_walls_push_is_their_lennard_jones_force_per_length():
    """repulsive_push against the force law by hand: one fluid particle at r < r0 from one of two wall particles
    feels D [(r0/r)^12 - (r0/r)^4] / r per unit mass, spread over the two particles' length 2 r0; beyond r0
    nothing."""
    from compare.nappe_state import repulsive_push
    D, r0, mass, r = 20.0, 0.01, 0.4, 0.008
    wall = np.array([[0.0, 0.0], [0.0, r0]])
    f = D * ((r0 / r) ** 12 - (r0 / r) ** 4) / r
    assert repulsive_push(np.array([[r, 0.0]]), wall, D, r0, mass) == pytest.approx(mass * f / (2 * r0), rel=1e-12)
    assert repulsive_push(np.array([[1.5 * r0, -r0]]), wall, D, r0, mass) == 0.0
    assert math.isnan(repulsive_push(np.array([[r, 0.0]]), np.empty((0, 2)), D, r0, mass))


def test_a_repulsive_run_reads_the_walls_push_at_the_crest(tmp_path):
    """A run whose summary names repulsive walls (D, r0, mass as the core writes them) reads the push of its
    wall particles near the crest on a fluid particle placed within r0 of one; the page prints it."""
    import json
    from compare.nappe_state import repulsive_push
    h, dx = 0.5, 0.02
    run = write_sph_run(tmp_path / "A2-dx0.02-trim-paper", h=h, dx=dx, Q=0.156, P=2.0)
    D, r0, mass = 19.6, dx / 2, 1000.0 * dx * dx
    summary = json.loads((run / "summary.json").read_text())
    summary["numerics"] = {"boundary": "repulsive", "repulsive_D": D, "repulsive_r0": r0, "mass": mass}
    (run / "summary.json").write_text(json.dumps(summary))
    pushes = []
    for f in sorted((run / "snapshots").glob("*.vtp")):
        m = pv.read(f)
        kind = np.asarray(m.point_data["kind"])
        pts = np.asarray(m.points)
        wall = pts[kind == 1, :2]
        b = wall[np.argmin(np.abs(wall[:, 1] + 0.02))]  # the plate particle nearest the crest
        xy = np.vstack([pts, [b[0] - 0.8 * r0, b[1], 0.0]])  # one more fluid particle, at 0.8 r0 from b
        out = pv.PolyData(xy)
        for k in m.point_data:
            a = np.asarray(m.point_data[k])
            out.point_data[k] = np.concatenate([a, np.full((1,) + a.shape[1:], 1000.0 if k == "density" else 0,
                                                           a.dtype)])
        out.save(f, binary=True)
        support = 2.0 * 1.3 * dx
        near = wall[np.hypot(wall[:, 0], wall[:, 1]) < support]
        pushes.append(repulsive_push(np.array([[b[0] - 0.8 * r0, b[1]]]), near, D, r0, mass))
    s = nappe_state(analyse(read_run(run)))
    assert pushes[0] > 0 and s.wall_p_crest == pytest.approx(np.mean(pushes), rel=1e-5)
    out = tmp_path / "validation.md"
    assert main_validation([str(run), "-o", str(out)]) == 0
    row = next(ln for ln in out.read_text().split("## The nappe's state")[1].splitlines()
               if ln.startswith("| A2-dx0.02-trim-paper "))
    assert f"| {s.wall_p_crest / 1000:.2f} |" in row


def test_the_waters_distance_from_the_upstream_face_reads_the_lattice_and_a_gap(tmp_path):
    """face_gap: the synthetic body's lattice has its first column dx/2 from the plate's face (0.5 dx, no gap);
    with that column taken away the water keeps 1.5 dx off; the page's nappe-state table and its shift table
    print them (the lattice follows Eqs. 1-2, so its best shift is within a spacing of none)."""
    from compare.nappe_state import FACE_ROWS, face_gap
    h, dx = 0.5, 0.02
    run = write_sph_run(tmp_path / "A2-dx0.02-trim", h=h, dx=dx, Q=0.156, P=2.0)
    assert nappe_state(analyse(read_run(run))).face_gap == pytest.approx(0.5)
    gapped = write_sph_run(tmp_path / "A2-dx0.02-trim-gap", h=h, dx=dx, Q=0.156, P=2.0)
    for f in sorted((gapped / "snapshots").glob("*.vtp")):
        m = pv.read(f)
        x = np.asarray(m.points)[:, 0]
        keep = ~((np.asarray(m.point_data["kind"]) == 0) & (x > -dx) & (x < 0.0))
        m.extract_points(keep, adjacent_cells=False).cast_to_poly_points().save(f, binary=True)
    assert nappe_state(analyse(read_run(gapped))).face_gap == pytest.approx(1.5)
    assert math.isnan(face_gap(np.array([-0.01]), np.array([FACE_ROWS[1] * h + 0.01]), h, dx))  # no row: NaN
    out = tmp_path / "validation.md"
    assert main_validation([str(run), str(gapped), "-o", str(out)]) == 0
    text = out.read_text()
    state = text.split("## The nappe's state")[1]
    assert next(ln for ln in state.splitlines() if ln.startswith("| A2-dx0.02-trim-gap ")).endswith("| 1.50 |")
    shift = text.split("## Where the nappes miss")[1].split("##")[0]
    row = next(ln for ln in shift.splitlines() if ln.startswith("| A2-dx0.02-trim "))
    cells = [c.strip() for c in row.strip("|").split("|")]
    for c in cells[4:6]:
        assert abs(float(c.split(" (")[0])) < dx / h


def test_the_push_and_the_face_distance_take_each_particles_own_mass_and_spacing():
    """repulsive_push with one mass per fluid particle sums m_i |f_i| (one mass for all: the scalar's); face_gap
    with per-particle spacings reads each row's nearest particle in its own spacing: a column at d/4 of particles
    of spacing d/2 (a refinement box at the face) reads 0.5, as the coarse lattice at d/2."""
    from compare.nappe_state import FACE_ROWS, face_gap, repulsive_push
    D, r0, r = 20.0, 0.01, 0.008
    wall = np.array([[0.0, 0.0], [0.0, r0]])
    fluid = np.array([[r, 0.0], [0.0, r0 + r]])
    f = D * ((r0 / r) ** 12 - (r0 / r) ** 4) / r  # each fluid particle feels one wall particle
    assert repulsive_push(fluid, wall, D, r0, np.array([0.4, 0.1])) == pytest.approx(0.5 * f / (2 * r0), rel=1e-12)
    assert repulsive_push(fluid, wall, D, r0, np.array([0.4, 0.4])) == pytest.approx(
        repulsive_push(fluid, wall, D, r0, 0.4), rel=1e-14)
    h, d = 0.5, 0.02
    y = np.arange(FACE_ROWS[0] * h, FACE_ROWS[1] * h, d / 2) + d / 4
    x = np.concatenate([np.full(len(y), -d / 4), np.full(len(y), -3 * d / 4)])
    y = np.concatenate([y, y])
    assert face_gap(x, y, h, d, np.full(len(x), d / 2)) == pytest.approx(0.5)
    assert face_gap(x, y, h, d) == pytest.approx(0.25)  # in units of dx, as a snapshot without 'h' reads it


def test_a_refined_snapshot_reads_the_face_distance_in_its_own_spacing(tmp_path):
    """The synthetic run with the core's per-particle 'h' and 'mass' (Float32): one level reads as without them;
    the water at the face split into a lattice of spacing dx/2 (a refinement box, four particles of a quarter
    of the mass per coarse one) reads 0.5 of its own spacing, the surfaces unmoved (to dx/20: the grid is then
    half the fine spacing, dx/4)."""
    h, dx = 0.5, 0.02
    base = nappe_state(analyse(read_run(write_sph_run(tmp_path / "A2-dx0.02-trim", h=h, dx=dx, Q=0.156, P=2.0)),
                               max_frames=1))
    run = write_sph_run(tmp_path / "A2-dx0.02-trim-refined", h=h, dx=dx, Q=0.156, P=2.0)
    for f in sorted((run / "snapshots").glob("*.vtp")):
        m = pv.read(f)
        pts, kind = np.asarray(m.points), np.asarray(m.point_data["kind"])
        box = (kind == 0) & (pts[:, 0] > -0.1) & (pts[:, 0] < 0.0) & (pts[:, 1] > -0.3) & (pts[:, 1] < 0.0)
        four = np.array([[-1, -1], [-1, 1], [1, -1], [1, 1]]) * dx / 4
        fine = (pts[box, None, :2] + four[None]).reshape(-1, 2)
        xy = np.concatenate([pts[~box, :2], fine])
        out = pv.PolyData(np.column_stack([xy, np.zeros(len(xy))]))
        for k in m.point_data:
            a = np.asarray(m.point_data[k])
            out.point_data[k] = np.concatenate([a[~box], np.repeat(a[box], 4, axis=0)])
        s = np.concatenate([np.full(int((~box).sum()), dx), np.full(len(fine), dx / 2)])
        out.point_data["h"] = (1.3 * s).astype(np.float32)
        out.point_data["mass"] = (1000.0 * s * s).astype(np.float32)
        out.save(f, binary=True)
    s = nappe_state(analyse(read_run(run), max_frames=1))
    assert base.face_gap == pytest.approx(0.5) and s.face_gap == pytest.approx(0.5, abs=1e-6)
    for k in s.thickness:
        assert s.thickness[k] == pytest.approx(base.thickness[k], abs=0.05 * dx / h)  # the grid now dx/4
