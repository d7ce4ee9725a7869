"""weirlab.reference: the weir equations reproduce the reference table; Eqs. 1-2 as printed; the paper's data
agree with what the paper says of them; one matching rule; the geometry is meshes/weir.geo's."""
import numpy as np
import pytest

from weirlab import reference as R
from weirlab.geometry import GeoError, read_geo
from weirlab.reference import (CASES, MEASURED_HEAD, PAPER_SPH, Q_MATCH, WEIR_EQUATIONS, case_of, lower_nappe,
                               lower_nappe_apex, measured_head, paper_sph, upper_nappe, weir_band)

# validation-data.md, "Heads these give for P = 2.8 m, b = 0.2 m, g = 9.81 m/s^2"
TABLE = {
    "Rehbock 1929": {0.056: 0.2862, 0.089: 0.3886, 0.111: 0.4494, 0.156: 0.5619},
    "Kindsvater-Carter": {0.056: 0.2882, 0.089: 0.3916, 0.111: 0.4531, 0.156: 0.5669},
    "SIA": {0.056: 0.2860, 0.089: 0.3890, 0.111: 0.4502, 0.156: 0.5633},
}


@pytest.mark.parametrize("eq", WEIR_EQUATIONS, ids=lambda e: e.name)
def test_weir_heads_reproduce_the_reference_table(eq):
    for Q, h in TABLE[eq.name].items():
        assert eq.head(Q) == pytest.approx(h, abs=1e-3)
        assert eq.head(Q) == pytest.approx(h, abs=1e-4)  # the table's 4 digits, in fact


@pytest.mark.parametrize("eq", WEIR_EQUATIONS, ids=lambda e: e.name)
def test_weir_head_inverts_the_discharge(eq):
    for Q in (0.01, 0.089, 0.156, 0.5):
        assert eq.discharge(eq.head(Q)) == pytest.approx(Q, rel=1e-9)
    with pytest.raises(ValueError, match="discharge must be > 0"):
        eq.head(0.0)


def test_weir_equations_sit_below_the_low_discharge_measurements():
    """The classical equations agree with 156 l/s within ~1.5 % but sit 4-6 % below 89 and 111 l/s."""
    for eq in WEIR_EQUATIONS:
        assert abs(eq.head(0.156) / MEASURED_HEAD[0.156] - 1) < 0.015
        for Q in (0.089, 0.111):
            assert 0.035 < 1 - eq.head(Q) / MEASURED_HEAD[Q] < 0.065


def test_eq1_is_the_upper_and_eq2_the_lower_nappe():
    x = np.linspace(0.0, 1.5, 301)
    assert np.all(upper_nappe(x) > lower_nappe(x))
    assert upper_nappe(0.0) == pytest.approx(0.8729)
    assert lower_nappe(0.0) == pytest.approx(0.0217)


def test_eq2_apex():
    xa, ya = lower_nappe_apex()
    assert xa == pytest.approx(0.30, abs=0.005)
    assert ya == pytest.approx(0.141, abs=0.001)
    x = np.linspace(0, 1.5, 15001)
    assert lower_nappe(x).max() == pytest.approx(ya, abs=1e-8)


def test_the_paper_data_agree_with_what_the_paper_says_of_them():
    """Yardsticks, the paper's own statements (Sect. 4) and validation-data.md: the measured head grows with
    the discharge; at 156 l/s the weir equations (P = 2.8 m) lie within 1 % of the measurement, at 89 and
    111 l/s all of them below it, the lowest 4-6 % below; every SPH head of Table 2 lies within 5 % of the measured head at its discharge,
    below it, and at 156 l/s it rises with the initial depth z (A3 < A2 < A1)."""
    qs = sorted(MEASURED_HEAD)
    assert all(MEASURED_HEAD[a] < MEASURED_HEAD[b] for a, b in zip(qs, qs[1:]))
    for Q, h in MEASURED_HEAD.items():
        lo, hi = weir_band(Q)
        assert (abs((h - lo) / h) < 0.01) if Q == 0.156 else (hi < h and 0.04 < (h - lo) / h < 0.06), (Q, lo, hi, h)
    for r in PAPER_SPH:
        hm = measured_head(r.Q)
        assert hm is not None and -0.05 < (r.head - hm) / hm < 0, r
    a = sorted(paper_sph(0.156), key=lambda r: r.z)
    assert [r.name for r in a] == ["A3", "A2", "A1"] and a[0].head < a[1].head < a[2].head


def test_one_matching_rule_from_a_discharge_to_the_paper():
    """Q_MATCH (half of the 1 l/s the paper gives discharges to) decides for the measured head, the paper's
    SPH runs and the Table 1 case alike."""
    for r in PAPER_SPH:
        for dq in (0.0, 0.99 * Q_MATCH, -0.99 * Q_MATCH):
            assert measured_head(r.Q + dq) == MEASURED_HEAD[r.Q] and r in paper_sph(r.Q + dq)
            assert case_of(r.Q + dq, r.z) == r.name
        for dq in (1.01 * Q_MATCH, -1.01 * Q_MATCH):
            assert measured_head(r.Q + dq) is None and paper_sph(r.Q + dq) == () and case_of(r.Q + dq, r.z) == ""
    assert case_of(0.156, 3.0) == "A2" and case_of(0.156, 3.1) == "" and measured_head(None) is None
    assert set(CASES) == {r.name for r in PAPER_SPH} and all(CASES[r.name] is r for r in PAPER_SPH)


def test_the_geometry_is_read_from_weir_geo(tmp_path):
    """WEIR_HEIGHT, GAUGE_X, FLUME_WIDTH, RESERVOIR_LENGTH are meshes/weir.geo's; expressions of earlier
    parameters are evaluated; anything else is refused naming the file and the parameter."""
    g = read_geo()
    assert (R.WEIR_HEIGHT, R.GAUGE_X, R.FLUME_WIDTH, R.RESERVOIR_LENGTH) == (g["P"], g["x_gauge"], g["width"], g["L_res"])
    assert g["y_down"] == -g["P"] and g["lc_far"] == 4 * g["lc"] and g["lc_plate"] == g["lc"] / 2
    f = tmp_path / "w.geo"
    f.write_text('DefineConstant[\n  P = {2.0, Name "a"},\n  // x = {9, Name "c"},\n  y = {-P/4 + 1, Name "b"}\n];\n')
    assert read_geo(f) == {"P": 2.0, "y": 0.5}
    f.write_text('DefineConstant[ P = {Sqrt(2), Name "a"} ];\n')
    with pytest.raises(GeoError, match=r"w.geo: P: not a number"):
        read_geo(f)
