"""compare.validation: the validation page scores each run against the weir-equation band at the run's own P
(0 inside the band, the relative distance to its nearer end outside), shows the measured head beside, and
never writes anywhere but its -o."""
from __future__ import annotations

import json

import pytest

from compare._synthetic import write_sph_run
from compare.validation import band, band_error, main_validation, read_row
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
