"""compare.validation: the validation page scores each run against the weir-equation band at the run's own P
(0 inside the band, the relative distance to its nearer end outside), shows the measured head beside, and
never writes anywhere but its -o and the record beside it (-o with .json)."""
from __future__ import annotations

import json
import numpy as np

import pytest

from compare._synthetic import write_sph_run
from compare.validation import band, band_error, main_validation, read_row, render
from weirlab.reference import WEIR_EQUATIONS


def test_band_is_the_spread_of_the_weir_equations_at_the_given_height():
    lo, hi = band(0.089, 2.0)
    hs = [e.head(0.089, 2.0) for e in WEIR_EQUATIONS]
    assert (lo, hi) == (min(hs), max(hs))
    assert band(0.089, 2.8)[0] > lo  # a deeper approach flows slower: a higher head
    assert band_error(0.5 * (lo + hi), (lo, hi)) == 0.0
    assert band_error(0.99 * lo, (lo, hi)) == pytest.approx(-0.01)
    assert band_error(1.02 * hi, (lo, hi)) == pytest.approx(0.02)
    assert band_error(None, (lo, hi)) is None


def test_page_rows_score_against_the_runs_own_weir_height(tmp_path):
    run = write_sph_run(tmp_path / "runs" / "B1-dx0.04-trim", h=0.38, dx=0.04, Q=0.089, times=(9.0,), P=2.0)
    summ = json.loads((run / "summary.json").read_text())
    r = read_row(run)
    assert (r.case, r.domain, r.P) == ("B1", "trim", pytest.approx(2.0))
    assert r.band == pytest.approx(band(0.089, 2.0))
    assert r.measured == 0.406 and r.paper == 0.391
    out = tmp_path / "docs" / "validation.md"
    before = sorted(p.name for p in run.rglob("*"))
    assert main_validation([str(run), "-o", str(out)]) == 0
    assert sorted(p.name for p in run.rglob("*")) == before  # nothing written into the run
    text = out.read_text()
    row = next(line for line in text.splitlines() if line.startswith("| B1-dx0.04-trim "))
    lo, hi = band(0.089, 2.0)
    assert f"{lo:.4f}-{hi:.4f}" in row and "trim (2)" in row
    if summ.get("steady", {}).get("settled"):
        h = summ["steady"]["mean"]
        assert f"{100 * band_error(h, (lo, hi)):+.1f} %" in row
    assert main_validation([str(tmp_path / "nope"), "-o", str(tmp_path / "x.md")]) == 1
    assert not (tmp_path / "x.md").exists()


def test_nappe_table_scores_the_settled_window_against_eqs_1_and_2(tmp_path):
    """Yardstick: a synthetic settled run whose water body follows Eqs. 1-2 scores a small RMS (the lattice's
    half spacing, well under 0.03 h), and the same body shifted down by 0.05 h scores about 0.05 h on both
    nappes; --nappe-frames 0 leaves the table out."""
    rows = {}
    for name, shift in (("A2-dx0.02-trim", 0.0), ("Q0.156-z3-dx0.02-trim", -0.05)):
        run = write_sph_run(tmp_path / "runs" / name, h=0.5, dx=0.02, Q=0.156, P=2.0, shifts=[shift] * 3)
        out = tmp_path / f"{name}.md"
        assert main_validation([str(run), "-o", str(out)]) == 0
        text = out.read_text()
        assert "## Nappes" in text
        row = next(line for line in text.split("## Nappes")[1].splitlines() if line.startswith(f"| {name} "))
        cells = [c.strip() for c in row.strip("|").split("|")]
        rows[name] = (float(cells[5]), float(cells[6]))
        assert main_validation([str(run), "-o", str(out), "--nappe-frames", "0"]) == 0
        assert "## Nappes" not in out.read_text()
    assert max(rows["A2-dx0.02-trim"]) < 0.03, rows
    up, low = rows["Q0.156-z3-dx0.02-trim"]
    assert 0.04 < up < 0.06 and 0.04 < low < 0.06, rows


def _row(name: str, Q=0.156, dx=0.04, head=0.557, core_s=100.0, mtime=0.0, level=0.2, tail=None,
         **changes) -> "Row":
    from compare.validation import Row
    settings = {"preset": "improved", "cfl": 0.2, "mach": 0.1, "P": 2.0, "start": "table (at rest)", "inflow": "",
                "threads": 1, "reservoir_dx": 1.0, "refined_to": "floor"}
    settings.update(changes)
    family = tuple(sorted((k, repr(v)) for k, v in {**settings, "level": level}.items()))  # as read_row
    return Row(name, "SPH", "", Q, settings["P"], "trim", dx, "-", settings["start"], "steady", head, 10.0, 10.0,
               tail, band(Q, settings["P"]), None, None, core_s, "-", "-", "-", settings=settings, rho_err=0.01,
               mtime=mtime, family=family, level=level)


def test_convergence_sequences_take_one_run_per_resolution_and_give_the_observed_order():
    """Yardstick: heads on h(dx) = 0.565 - 2 dx^1.5 at dx 0.04 / 0.03 / 0.02 give p = 1.5, h0 = 0.565 and
    Celik et al.'s GCI of the finest, 1.25 |h2 - h1| / h1 / (r^p - 1); a run of another setting or start
    level is another sequence; of two runs at one spacing the newer counts."""
    from compare.validation import convergence_sequences, render
    law = lambda dx: 0.565 - 2.0 * dx ** 1.5  # noqa: E731
    rows = [_row("c04-old", dx=0.04, head=0.5, mtime=0.0), _row("c04", dx=0.04, head=law(0.04), mtime=5.0),
            _row("c03", dx=0.03, head=law(0.03)), _row("c02", dx=0.02, head=law(0.02)),
            _row("cfl03", dx=0.02, cfl=0.3, head=0.56),                      # alone in its family
            _row("z-other", dx=0.03, level=0.55, head=0.56),                 # another start level
            _row("z-other-02", dx=0.02, level=0.55, head=0.561),
            _row("B1-04", Q=0.089, dx=0.04, head=0.38), _row("B1-02", Q=0.089, dx=0.02, head=0.3844),
            _row("B1-03", Q=0.089, dx=0.03, head=0.3790)]                    # oscillatory: no order
    seqs = {tuple(r.run for r in q.rows): q for q in convergence_sequences(rows)}
    assert set(seqs) == {("c04", "c03", "c02"), ("z-other", "z-other-02"), ("B1-04", "B1-03", "B1-02")}
    f = seqs[("c04", "c03", "c02")].fit
    assert f["kind"] == "monotone" and f["p"] == pytest.approx(1.5, abs=0.01)
    assert f["h0"] == pytest.approx(0.565, abs=2e-5)
    gci = 1.25 * abs(law(0.03) - law(0.02)) / law(0.02) / (1.5 ** 1.5 - 1.0)
    assert f["gci_fine"] == pytest.approx(gci, rel=0.02)
    assert seqs[("z-other", "z-other-02")].fit is None  # two spacings: no order
    osc = seqs[("B1-04", "B1-03", "B1-02")].fit
    assert osc["kind"] == "oscillatory" and osc["p"] is None and osc["h0"] is None
    page = render(rows).split("## Convergence in the resolution")[1]
    assert "p = 1.50" in page and "oscillatory: no order" in page and "two resolutions: no order" in page


def test_two_resolutions_borrow_the_order_of_the_same_settings_at_another_discharge():
    """Yardstick: Richardson with an assumed order, h0 = h1 + (h1 - h2) / (r^p - 1) and Roache's two-grid
    GCI 3 |h2 - h1| / h1 / (r^p - 1), the order p = 1.5 observed on the 156 l/s sequence of the same
    settings; a two-resolution sequence of other settings borrows nothing."""
    from compare.convergence import extrapolate_two
    from compare.validation import borrowed_order, convergence_sequences, render
    law = lambda dx: 0.565 - 2.0 * dx ** 1.5  # noqa: E731
    rows = [_row("A04", dx=0.04, head=law(0.04)), _row("A03", dx=0.03, head=law(0.03)),
            _row("A02", dx=0.02, head=law(0.02)),
            _row("B04", Q=0.089, dx=0.04, head=0.380), _row("B02", Q=0.089, dx=0.02, head=0.386),
            _row("C04", Q=0.089, dx=0.04, cfl=0.3, head=0.380), _row("C02", Q=0.089, dx=0.02, cfl=0.3, head=0.386)]
    seqs = convergence_sequences(rows)
    by = {q.rows[0].run: q for q in seqs}
    assert borrowed_order(by["B04"], seqs) is by["A04"] and borrowed_order(by["C04"], seqs) is None
    k = 2.0 ** 1.5 - 1.0
    two = extrapolate_two([0.04, 0.02], [0.380, 0.386], by["A04"].fit["p"])
    assert two["h0"] == pytest.approx(0.386 + 0.006 / k, rel=1e-3)
    assert two["gci_fine"] == pytest.approx(3.0 * 0.006 / 0.386 / k, rel=1e-3)
    assert extrapolate_two([0.02, 0.02], [0.38, 0.39], 1.0) is None and extrapolate_two([0.04, 0.02], [0.38, 0.39], 0.0) is None
    page = render(rows).split("## Convergence in the resolution")[1].split("##")[0]
    line_b = next(ln for ln in page.splitlines() if "| B04, B02 |" in ln)
    line_c = next(ln for ln in page.splitlines() if "| C04, C02 |" in ln)
    assert "p = 1.50 of 156 l/s (assumed)" in line_b and f"| {0.386 + 0.006 / k:.4f} |" in line_b
    assert "two resolutions: no order" in line_c


def test_the_paper_preset_is_one_lever():
    """A run of preset paper beside one of preset improved differs in every scheme key the presets set
    (kernel, viscosity, boundary, density, integrator): one lever, the preset; with the CFL changed as well it
    is not (two things differ), nor is a run that never gave a head."""
    from compare.validation import compare_levers, render
    imp = {"kernel": "wendland_c2", "viscosity": "laminar", "boundary": "dynamic", "density": "delta",
           "integrator": "symplectic"}
    pap = {"kernel": "cubic_spline", "viscosity": "artificial", "boundary": "repulsive", "density": "continuity",
           "integrator": "rk2"}
    rows = [_row("base", **imp), _row("paper", preset="paper", head=0.5046, core_s=250.0, **pap),
            _row("paper-cfl", preset="paper", Q=0.089, cfl=0.3, **pap), _row("B1-base", Q=0.089, **imp),
            _row("paper-unsettled", preset="paper", dx=0.02, head=None, **pap), _row("base-02", dx=0.02, **imp)]
    levers = {lv.run.run: lv for lv in compare_levers(rows)}
    assert set(levers) == {"paper"}  # a run without a head (never settled, no tail) is no lever and levers["paper"].key == "preset" and levers["paper"].base.run == "base"
    line = next(ln for ln in render(rows).split("## Levers of the cost")[1].splitlines() if ln.startswith("| paper |"))
    assert "| preset: improved -> paper | base |" in line and "| 0.40x |" in line, line


def test_start_memory_groups_the_runs_that_differ_in_their_start_only():
    from compare.validation import render, start_memory
    rows = [_row("A2-z3.0", dx=0.02, head=0.5612), _row("A2-z3.35", dx=0.02, head=0.5590, level=0.55),
            _row("A2-warm", dx=0.02, head=0.5552, level=None, start="warm (weir equations)", tail=0.5607),
            _row("A2-warm-cfl", dx=0.02, head=0.55, level=None, start="warm (weir equations)", cfl=0.3),
            _row("A2-z3.0-04", dx=0.04, head=0.557)]                        # alone at its spacing
    groups = [[r.run for r in g] for g in start_memory(rows)]
    assert groups == [["A2-z3.0", "A2-z3.35", "A2-warm"]]
    line = next(ln for ln in render(rows).split("## Memory of the start")[1].splitlines() if "A2-z3.0," in ln)
    spread = 100 * (0.5612 - 0.5552) / ((0.5612 + 0.5590 + 0.5552) / 3)
    assert f"| {spread:.1f} % |" in line and "table at 0.2 m; table at 0.55 m; warm" in line


def test_a_lever_is_one_setting_off_the_usual_and_pairs_with_the_base_nearest_in_time():
    from compare.validation import compare_levers, render
    rows = [_row("base-old", mtime=0.0, core_s=150.0), _row("base-new", mtime=1000.0, core_s=140.0),
            _row("B1-base", Q=0.089, mtime=990.0),
            _row("cfl", cfl=0.3, mtime=1100.0, core_s=100.0, head=0.5533),
            _row("two-at-once", cfl=0.4, P=1.5, mtime=1100.0),       # two settings off every run: no lever
            _row("cfl-on-P1", cfl=0.3, P=1.0, mtime=20.0),            # a CFL lever on the P lever's run
            _row("finer", dx=0.02, cfl=0.3, mtime=1100.0),           # no base at its spacing
            _row("P1", P=1.0, mtime=10.0, core_s=90.0),
            _row("A1-base", level=0.5, mtime=1100.0),                 # another table level: not a base above
            _row("A1-cfl", level=0.5, cfl=0.3, mtime=1101.0)]
    levers = {lv.run.run: lv for lv in compare_levers(rows)}
    assert set(levers) == {"cfl", "P1", "cfl-on-P1", "A1-cfl"}
    assert levers["A1-cfl"].base.run == "A1-base"  # the base of its own start level, not base-new
    assert (levers["cfl-on-P1"].key, levers["cfl-on-P1"].base.run) == ("cfl", "P1")
    assert (levers["cfl"].key, levers["cfl"].base.run) == ("cfl", "base-new")  # the same batch
    assert (levers["P1"].key, levers["P1"].base.run) == ("P", "base-old")
    row = next(line for line in render(rows).split("## Levers of the cost")[1].splitlines()
               if line.startswith("| cfl "))
    assert "cfl: 0.2 -> 0.3" in row and "1.40x" in row and "-0.7 %" in row

def test_a_refined_zone_of_limited_depth_is_the_refinement_lever_and_the_depth_lever():
    """A refined run whose crest zone ends above the floor differs from the one-level run in two settings of
    one refinement (reservoir_dx and refined_to): one lever, the refinement, labelled with its depth; it is
    also the depth lever against the refinement to the floor. Another setting beside them is no lever."""
    from compare.validation import compare_levers, render
    rows = [_row("one-level", dx=0.02, head=0.5606, core_s=700.0, mtime=0.0),
            _row("one-level-04", dx=0.04), _row("one-level-03", dx=0.03),  # one level is the usual
            _row("refined", dx=0.02, reservoir_dx=2.0, head=0.5583, core_s=593.0, mtime=5.0),
            _row("refined-depth1", dx=0.02, reservoir_dx=2.0, refined_to="0.56 m below the crest", head=0.5586,
                 core_s=391.0, mtime=6.0),
            _row("refined-depth1-cfl", dx=0.02, reservoir_dx=2.0, refined_to="0.56 m below the crest", cfl=0.3,
                 head=0.55, core_s=300.0, mtime=7.0)]
    levers = {(lv.run.run, lv.key): lv for lv in compare_levers(rows)}
    assert set(levers) == {("refined", "reservoir_dx"), ("refined-depth1", "reservoir_dx"),
                           ("refined-depth1", "refined_to"), ("refined-depth1-cfl", "cfl")}
    assert levers[("refined-depth1", "reservoir_dx")].base.run == "one-level"
    assert levers[("refined-depth1", "refined_to")].base.run == "refined"
    lines = render(rows).split("## Levers of the cost")[1].splitlines()
    row = next(ln for ln in lines if ln.startswith("| refined-depth1 ") and "| one-level |" in ln)
    assert "reservoir_dx: 1 -> 2, refined to 0.56 m below the crest" in row and "1.79x" in row
    row = next(ln for ln in lines if ln.startswith("| refined ") and "| one-level |" in ln)
    assert "reservoir_dx: 1 -> 2 |" in row  # to the floor: no depth in the label



def test_the_depth_of_a_refined_zone_is_the_scenes_not_the_cores_moved_box():
    """The core moves the boxes' edges onto its lattice (by up to dx / 2, summary.json); how deep the crest zone
    reaches is the scene's setting (scene.json), so that runs of one refinement at two spacings are one family."""
    from compare.validation import _settings
    given = [{"name": "crest", "box": [-0.5821, -0.3881, 0.104, 1.004]}]
    for dx, moved in ((0.04, -0.4), (0.02, -0.38)):
        num = {"dx": dx, "dx_fine": dx / 2, "refine": [{"name": "crest", "box": [-0.6, moved, 0.1, 1.0]}]}
        assert _settings(num, 2.0, "table (at rest), inflow", {}, given)["refined_to"] == "0.388 m below the crest"
        assert _settings(num, 2.0, "table (at rest), inflow", {})["refined_to"] == f"{-moved:.3g} m below the crest"


def test_the_record_carries_the_rows_of_runs_that_are_not_here(tmp_path):
    """The page's record (OUT.json) keeps every row: a later page made from other run directories carries the
    rows of the runs it did not read (marked), a run directory that is here replaces its recorded row, --fresh
    drops the carried ones, and a record it cannot read stops it before it writes anything."""
    a = write_sph_run(tmp_path / "runs" / "B1-dx0.04-trim", h=0.38, dx=0.04, Q=0.089, times=(9.0,), P=2.0)
    b = write_sph_run(tmp_path / "runs" / "A2-dx0.04-trim", h=0.55, dx=0.04, Q=0.156, times=(9.0,), P=2.0)
    out = tmp_path / "docs" / "validation.md"
    assert main_validation([str(a), "-o", str(out), "--nappe-frames", "0"]) == 0
    record = json.loads(out.with_suffix(".json").read_text())
    assert [r["run"] for r in record["rows"]] == ["B1-dx0.04-trim"]
    assert main_validation([str(b), "-o", str(out), "--nappe-frames", "0"]) == 0
    page = out.read_text()
    rows = {ln.split(" | ")[0].lstrip("| "): ln for ln in page.splitlines() if ln.startswith("| ") and "dx0.04" in ln}
    assert set(rows) >= {"B1-dx0.04-trim", "A2-dx0.04-trim"}
    assert "1 of the 2 rows" in page and rows["B1-dx0.04-trim"].rstrip(" |").endswith("*")  # carried: italic date
    assert not rows["A2-dx0.04-trim"].rstrip(" |").endswith("*")
    from compare.validation import read_record
    carried = {r.run: r for r in read_record(out.with_suffix(".json"))}
    assert carried["B1-dx0.04-trim"].head == pytest.approx(read_row(a, nappe_frames=0).head)
    assert carried["B1-dx0.04-trim"].family == read_row(a, nappe_frames=0).family  # sequences still form
    assert main_validation([str(a), str(b), "-o", str(out), "--nappe-frames", "0"]) == 0
    assert "rows (dated in" not in out.read_text()  # both here: nothing carried
    assert main_validation([str(b), "-o", str(out), "--nappe-frames", "0", "--fresh"]) == 0
    assert "B1-dx0.04-trim" not in out.read_text()
    out.with_suffix(".json").write_text('{"version": 99, "rows": []}')
    before = out.read_text()
    assert main_validation([str(a), "-o", str(out), "--nappe-frames", "0"]) == 2
    assert out.read_text() == before


def test_the_speed_of_sound_is_a_lever_and_old_records_read_as_the_rule():
    """mach = v_max / c0 of the fastest expected particle: 0.1 for every c0 of the automatic rules (10 v_max or
    more), the ratio where a run set a slower sound (physics.c0). A lowered c0 pairs with its base as one lever,
    and a recorded row made before the key reads as the rule's 0.1, in the family of a run read today."""
    from compare.validation import Row, compare_levers, mach_of, render, row_from_json, row_to_json, sph_family
    assert mach_of({"c0": 57.75, "c0_vmax": 5.775}) == 0.1       # the trimmed weir's fall rule
    assert mach_of({"c0": 85.0, "c0_vmax": 7.0}) == 0.1          # the full domain's, c0 > 10 v_fall
    assert mach_of({"c0": 28.875, "c0_vmax": 5.775}) == 0.2
    assert mach_of({"c0": 30.0}) == 0.1                          # no v_max recorded: the rule
    rows = [_row("base", mach=0.1, mtime=1000.0, core_s=140.0, head=0.5571),
            _row("slow-sound", mach=0.2, mtime=1001.0, core_s=70.0, head=0.5560)]
    (lv,) = compare_levers(rows)
    assert (lv.run.run, lv.key, lv.base.run) == ("slow-sound", "mach", "base")
    row = next(ln for ln in render(rows).splitlines() if ln.startswith("| slow-sound ") and "mach:" in ln)
    assert "mach: 0.1 -> 0.2" in row and "2.00x" in row
    old = row_to_json(_row("old", dx=0.02))
    del old["settings"]["mach"]
    assert isinstance(row_from_json(old), Row)
    new = _row("new", dx=0.02)
    assert row_from_json(old).family == sph_family(new.settings, new.level)


def test_the_cheapest_run_on_the_weir_equations_counts_the_chain_of_a_mapped_start():
    """Per discharge and solver the run of the fewest core-seconds within 1 % of the band at its own P; a mapped
    start pays for the run it was mapped from (named -from-<run>, the -after / -mach suffixes stripped)."""
    from compare.validation import _render_cheapest, cheapest_within, source_of
    lo, hi = band(0.156, 2.0)
    mid = 0.5 * (lo + hi)
    rows = [_row("A2-dx0.04-trim", head=0.97 * lo, core_s=100.0),                    # outside: -3 %
            _row("A2-dx0.02-trim", dx=0.02, head=mid, core_s=900.0),
            _row("A2-dx0.01-trim-from-A2-dx0.04-trim-after0-mach0.2", dx=0.01, head=mid, core_s=700.0,
                 start="mapped (another run's state)", mach=0.2),                   # 700 + 100 = 800 < 900
            _row("B1-dx0.02-trim", Q=0.089, dx=0.02, head=1.02 * band(0.089, 2.0)[1], core_s=50.0)]  # outside
    assert source_of(rows[2]) == "A2-dx0.04-trim" and source_of(rows[1]) is None
    (found,) = cheapest_within(rows)
    r, cost, chain, n_in, n = found
    assert r.run == rows[2].run and cost == 800.0 and chain == [rows[2].run, "A2-dx0.04-trim"] and (n_in, n) == (1, 1)
    orphan = _row("A2-dx0.01-trim-from-gone", dx=0.01, head=mid, core_s=10.0, start="mapped (another run's state)")
    assert cheapest_within(rows[1:2] + [orphan])[0][0].run == "A2-dx0.02-trim"  # a chain of unknown cost: left out
    text = "\n".join(_render_cheapest([found]))
    assert "800 (A2-dx0.01-trim-from-A2-dx0.04-trim-after0-mach0.2 + A2-dx0.04-trim)" in text
    ran_on = _row("A2-dx0.02-trim-after0", dx=0.02)
    assert source_of(_row("A2-dx0.01-trim-from-A2-dx0.02-trim-after0", dx=0.01), {ran_on.run}) == ran_on.run


def test_the_surface_at_minus_h_is_read_off_the_settled_window(tmp_path):
    """The start-memory table's surface at x = -h: the time-mean upper profile there, Eq. 1's upstream end for a
    body that follows Eq. 1 (within a spacing), and a body shifted by s reads s higher."""
    from weirlab.reference import upper_nappe
    h, dx = 0.5, 0.02
    for name, s in (("A2-dx0.02-trim", 0.0), ("A2-dx0.02-trim-up", 0.04)):
        run = write_sph_run(tmp_path / name, h=h, dx=dx, Q=0.156, P=2.0, shifts=[s] * 3)
        r = read_row(run, nappe_frames=3)
        assert r.nappe["level_minus_h"] == pytest.approx((upper_nappe(-1.0) + s) * h, abs=dx)


def test_the_nappe_bias_by_reach_reads_a_shift_on_every_reach(tmp_path):
    """The nappes table's bias by reach: a body that follows Eqs. 1-2 reads about none on every reach of both
    ranges (within a spacing), a body shifted up by s (in units of h) reads s more on each, and the page prints
    them signed in the order of the reaches."""
    from compare.scores import LOWER_REACHES, UPPER_REACHES
    h, dx, s = 0.5, 0.02, 0.04
    rows = [read_row(write_sph_run(tmp_path / name, h=h, dx=dx, Q=0.156, P=2.0, shifts=[shift] * 3), nappe_frames=3)
            for name, shift in (("A2-dx0.02-trim", 0.0), ("A2-dx0.02-trim-up", s))]
    for which, edges in (("upper_reach", UPPER_REACHES), ("lower_reach", LOWER_REACHES)):
        b0, b1 = (np.array(r.nappe[which], dtype=float) for r in rows)
        assert b0.shape == (len(edges) - 1,)
        assert np.all(np.abs(b0) < dx / h)
        assert np.allclose(b1 - b0, s, atol=0.25 * dx / h)
    text = render(rows)
    line = next(ln for ln in text.split("## Nappes")[1].splitlines() if ln.startswith("| A2-dx0.02-trim-up "))
    assert " / ".join(f"{b:+.3f}" for b in rows[1].nappe["upper_reach"]) in line


def test_a_vof_run_of_another_plate_cell_outlet_or_interface_compression_is_its_own_family(tmp_path):
    """VOF rows: the usual mesh (cells beside the plate cell / 2 wide, outlet at the floor's level, cAlpha 1)
    forms one convergence family whatever the cell; narrower plate cells, a higher outlet or another cAlpha each
    make another family (so a lever run never enters the cell sequence), and the scheme column says which."""
    from compare._synthetic import write_foam_run
    base = {"P": 2.8, "y_down": -2.8, "lc_jet": 0.04, "t_plate": 0.002, "lc_plate": 0.01, "cAlpha": 1.0}
    variants = {"B1-cell0.02": {}, "B1-cell0.02-lcplate0.005": {"lc_plate": 0.005},
                "B1-cell0.02-ydown1": {"y_down": -1.0}, "B1-cell0.02-calpha0": {"cAlpha": 0.0}}
    rows = {}
    for name, change in variants.items():
        run = write_foam_run(tmp_path / name, h=0.38, cell=0.02, Q=0.089)
        summ = json.loads((run / "summary.json").read_text())
        summ["parameters"] = {**base, **change}
        (run / "summary.json").write_text(json.dumps(summ))
        rows[name] = read_row(run, nappe_frames=0)
    fam = {k: r.family for k, r in rows.items()}
    assert len(set(fam.values())) == 4
    coarse = write_foam_run(tmp_path / "B1-cell0.04", h=0.38, cell=0.04, Q=0.089)
    summ = json.loads((coarse / "summary.json").read_text())
    summ["parameters"] = {**base, "lc_jet": 0.08, "lc_plate": 0.02}
    (coarse / "summary.json").write_text(json.dumps(summ))
    assert read_row(coarse, nappe_frames=0).family == fam["B1-cell0.02"]  # the usual mesh at another cell
    assert "cells beside the plate 5 mm wide" in rows["B1-cell0.02-lcplate0.005"].scheme
    assert "outlet at y = -1 m" in rows["B1-cell0.02-ydown1"].scheme
    assert "interface compression cAlpha 0" in rows["B1-cell0.02-calpha0"].scheme
    assert "plate cells" not in rows["B1-cell0.02"].scheme and "cAlpha" not in rows["B1-cell0.02"].scheme


def test_a_run_of_a_modified_tree_is_marked_dirty(tmp_path):
    """The commit column names the commit a run ran, marked -dirty where summary.json says its tracked files
    differed from it (git_dirty), and plain where they did not or it was not recorded."""
    run = write_sph_run(tmp_path / "A2-dx0.04-trim", h=0.55, dx=0.04, Q=0.156, times=(9.0,), P=2.0)
    summ = json.loads((run / "summary.json").read_text())
    for dirty, want in ((None, "0123456789"), (False, "0123456789"), (True, "0123456789-dirty")):
        summ["git_commit"] = "0123456789abcdef"
        summ.pop("git_dirty", None)
        if dirty is not None:
            summ["git_dirty"] = dirty
        (run / "summary.json").write_text(json.dumps(summ))
        assert read_row(run, nappe_frames=0).commit == want
