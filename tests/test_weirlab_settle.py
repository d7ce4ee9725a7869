"""weirlab.settle: the steady rule shared by both solvers."""
import json
import math

import numpy as np
import pytest

from weirlab.settle import Steady, settle


def test_constant_settles_at_the_first_allowed_time():
    t = np.round(np.arange(0, 20.001, 0.01), 10)
    s = settle(t, np.full(t.size, 0.5), window=2.0, tol=0.003, t_min=4.0)
    assert s.settled and s.t_settled == pytest.approx(8.0)  # t_min + 2 W
    assert s.window == pytest.approx((6.0, 20.0))
    assert s.mean == pytest.approx(0.5) and s.std == pytest.approx(0.0, abs=1e-12)


def test_exponential_approach_settles_where_the_window_means_differ_by_tol():
    tau, W, tol, a = 1.0, 1.0, 1e-3, 0.3
    t = np.round(np.arange(0, 30.0001, 0.001), 10)
    y = 0.5 - a * np.exp(-t / tau)
    s = settle(t, y, W, tol)
    # difference of the window means of a exp(-t/tau): a tau (1 - e^{-W/tau})^2 e^{-(t-2W)/tau} / W = tol
    t_exact = 2 * W + tau * math.log(a * tau * (1 - math.exp(-W / tau)) ** 2 / (W * tol))
    assert s.settled and s.t_settled == pytest.approx(t_exact, abs=0.005)
    sel = t >= s.t_settled - W
    assert s.mean == pytest.approx(np.mean(y[sel]))


def test_a_ramp_never_settles_and_nan_are_ignored():
    t = np.arange(0, 20, 0.01)
    assert settle(t, 0.01 * t, 1.0, 0.003) == Steady(False, None, None, None, None)  # means differ by 0.01
    y = np.full(t.size, 0.4)
    y[::7] = np.nan
    s = settle(t, y, 1.0, 0.003)
    assert s.settled and s.mean == pytest.approx(0.4)
    assert not settle(t, np.full(t.size, np.nan), 1.0, 0.003).settled


def test_t_min_is_respected():
    t = np.arange(0, 20, 0.01)
    s = settle(t, np.ones(t.size), 1.0, 0.003, t_min=10.0)
    assert s.t_settled >= 12.0 - 1e-9


def test_bad_arguments_fail_loudly():
    t = np.arange(0, 10, 0.1)
    with pytest.raises(ValueError, match="window and tol"):
        settle(t, t, 0.0, 0.1)
    with pytest.raises(ValueError, match="shape"):
        settle(t, t[:-1], 1.0, 0.1)


def test_as_dict_is_the_json_of_the_result():
    """summary.json's steady table: the window is [t_settled - W, t_end], the mean and std those of the
    samples in it, and it survives JSON."""
    t = np.arange(0, 20, 0.01)
    y = 0.5 + 0.01 * np.sin(2 * np.pi * t / 0.5)
    s = settle(t, y, 2.0, 1e-3, t_min=1.0)
    d = json.loads(json.dumps(s.as_dict()))
    assert d["settled"] and d["window"] == [pytest.approx(d["t_settled"] - 2.0), t[-1]]
    sel = t >= d["t_settled"] - 2.0
    assert d["mean"] == pytest.approx(y[sel].mean(), abs=1e-12) and d["std"] == pytest.approx(y[sel].std(), abs=1e-12)
    assert Steady(**{**d, "window": tuple(d["window"])}) == s


def test_samples_out_of_order_are_taken_in_time_order():
    t = np.round(np.arange(0, 20, 0.01), 10)
    y = 0.5 - 0.3 * np.exp(-t)
    perm = np.random.default_rng(0).permutation(t.size)
    assert settle(t[perm], y[perm], 1.0, 1e-3) == settle(t, y, 1.0, 1e-3)
