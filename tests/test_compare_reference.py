"""compare.reference: the weir equations reproduce the reference table; Eqs. 1-2 as printed."""
import numpy as np
import pytest

from weirlab.reference import (MEASURED_HEAD, PAPER_SPH, WEIR_EQUATIONS, lower_nappe, lower_nappe_apex,
                               measured_head, paper_sph, upper_nappe)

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


def test_measured_and_paper_heads():
    assert measured_head(0.156) == 0.565 and measured_head(0.111) == 0.474 and measured_head(0.089) == 0.406
    assert measured_head(0.1560004) == 0.565
    assert measured_head(0.056) is None and measured_head(None) is None
    assert [r.head for r in paper_sph(0.156)] == [0.562, 0.559, 0.554]
    assert [(r.name, r.head) for r in paper_sph(0.089)] == [("B1", 0.391)]
    assert {r.name for r in PAPER_SPH} == {"A1", "A2", "A3", "B1", "B2"}
