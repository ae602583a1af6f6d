"""Metrics on synthetic responses: positive, negative, square-wave, non-settling."""

import math

import numpy as np
import pytest

from sims import metrics


def _first_order(t, T):
    return 1 - np.exp(-t / T)


def test_step_overshoot_and_settling_of_second_order():
    t = np.linspace(0, 20, 20001)
    zeta, wn = 0.5, 1.0
    wd = wn * math.sqrt(1 - zeta**2)
    y = 1 - np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta / math.sqrt(1 - zeta**2)
                                      * np.sin(wd * t))
    r = np.ones_like(t)
    m = metrics.compute(t, r, y)
    assert m.values["overshoot_pct"] == pytest.approx(100 * math.exp(-math.pi * zeta
                                                      / math.sqrt(1 - zeta**2)), rel=1e-3)
    assert 7.0 < m.values["settling_time"] < 9.0
    assert m.values["stable"] is True


def test_negative_step_is_measured_like_positive():
    t = np.linspace(0, 10, 10001)
    up = metrics.compute(t, np.ones_like(t), _first_order(t, 1.0))
    down = metrics.compute(t, -np.ones_like(t), -_first_order(t, 1.0))
    for key in ("overshoot_pct", "rise_time", "settling_time"):
        assert up.values[key] == pytest.approx(down.values[key])
    assert up.values["rise_time"] == pytest.approx(math.log(9), rel=1e-3)


def test_square_wave_measures_each_step():
    t = np.arange(0, 50.3, 0.001)
    r = 0.02 * np.sign(np.sin(0.5 * t))
    y = np.zeros_like(t)
    # ideal response: first-order towards each level
    for i in range(1, len(t)):
        y[i] = y[i - 1] + (r[i - 1] - y[i - 1]) * (1 - math.exp(-0.001 / 0.5))
    m = metrics.compute(t, r, y)
    assert len(m.steps) >= 7
    assert all(abs(s["step_size"]) == pytest.approx(0.04, rel=1e-6) for s in m.steps[1:])
    assert m.values["overshoot_pct"] == pytest.approx(0.0, abs=1e-9)
    assert abs(m.values["steady_state_error"]) < 1e-6


def test_non_settling_gives_nan_with_reason():
    t = np.linspace(0, 10, 1001)
    y = 0.5 + 0.5 * np.sin(5 * t)  # oscillates around half the target
    m = metrics.compute(t, np.ones_like(t), y)
    assert math.isnan(m.values["settling_time"])
    assert "settle" in m.notes["settling_time"]
    assert m.to_dict()["settling_time"] is None


def test_non_stepwise_reference_reports_reason():
    t = np.linspace(0, 10, 1001)
    m = metrics.compute(t, np.sin(t), np.sin(t - 0.1))
    assert math.isnan(m.values["overshoot_pct"])
    assert m.notes["overshoot_pct"] == "reference is not piecewise constant"
    assert m.values["max_abs_error"] > 0


def test_diverged_run_is_unstable_and_empty_input_is_fine():
    t = np.linspace(0, 1, 11)
    m = metrics.compute(t, np.ones_like(t), np.exp(t), diverged_at=1.0)
    assert m.values["stable"] is False
    assert "diverged" in m.notes["stable"]
    m = metrics.compute(t[:1], t[:1], t[:1])
    assert math.isnan(m.values["iae"])


def test_saturated_fraction():
    t = np.linspace(0, 1, 101)
    u = np.where(t < 0.5, 0.015, 0.001)
    m = metrics.compute(t, np.ones_like(t), np.ones_like(t), u, 0.015)
    assert m.values["saturated_fraction"] == pytest.approx(50 / 101)
    assert m.values["max_abs_u"] == 0.015


def test_disturbance_response_is_not_an_overshoot():
    t = np.linspace(0, 20, 20001)
    y = _first_order(t, 1.0)
    bump = np.where(t >= 10, 0.5 * np.exp(-(t - 10) / 0.5), 0.0)
    m = metrics.compute(t, np.ones_like(t), y + bump, disturbance_at=10.0)
    assert m.values["overshoot_pct"] < 0.1  # the step response alone
    assert m.values["disturbance_peak"] == pytest.approx(0.5, rel=1e-3)
    assert m.values["disturbance_peak_signed"] == pytest.approx(0.5, rel=1e-3)
    assert m.values["recovery_time"] == pytest.approx(0.5 * math.log(10), rel=1e-2)
    assert abs(m.values["final_error"]) < 1e-3
    plain = metrics.compute(t, np.ones_like(t), y + bump)
    assert plain.values["overshoot_pct"] > 40  # without the hint the bump reads as overshoot


def test_iae_ise_of_a_signed_error_match_closed_forms():
    """Kills «IAE without abs»: e = r − y changes sign, so ∫|e| ≠ |∫e|."""
    t = np.linspace(0, 2 * math.pi, 200001)
    r = np.zeros_like(t)
    y = np.sin(t)  # e = −sin t: ∫e = 0, ∫|e| = 4, ∫e² = π
    m = metrics.compute(t, r, y)
    assert m.values["iae"] == pytest.approx(4.0, rel=1e-4)
    assert m.values["ise"] == pytest.approx(math.pi, rel=1e-4)
    assert m.values["max_abs_error"] == pytest.approx(1.0, rel=1e-6)


def test_undershoot_of_an_inverse_response():
    """A response that first goes the wrong way: the undershoot is its dip, in % of the step."""
    t = np.linspace(0, 10, 10001)
    y = 1 - np.exp(-t) - 1.5 * np.sin(math.pi * t / 2) * (t < 2)
    m = metrics.compute(t, np.ones_like(t), y)
    dip = -float(np.min(y))
    assert dip > 0.1
    assert m.values["undershoot_pct"] == pytest.approx(100 * dip, rel=1e-9)
    down = metrics.compute(t, -np.ones_like(t), -y)  # the mirrored step: the same number
    assert down.values["undershoot_pct"] == pytest.approx(100 * dip, rel=1e-9)


def test_diverged_input_measured_up_to_the_divergence():
    t = np.linspace(0, 1, 11)
    u = np.array([0.1, -0.3, 0.2, 0.5, -0.4, 0.1, 0.2, 0.3, 0.1, 0.2, math.nan])
    m = metrics.compute(t, np.ones_like(t), np.ones_like(t), u, diverged_at=1.0)
    assert m.values["max_abs_u"] == 0.5
    m = metrics.compute(t, np.ones_like(t), np.ones_like(t), np.full(11, math.nan))
    assert math.isnan(m.values["max_abs_u"]) and m.notes["max_abs_u"]


def test_every_nan_metric_has_a_reason():
    t = np.linspace(0, 10, 1001)
    # a disturbance at t = 0 leaves no step to measure; one after the end leaves no
    # disturbance response: both say so
    for t_d in (0.0, 20.0):
        m = metrics.compute(t, np.ones_like(t), _first_order(t, 1.0), disturbance_at=t_d)
        nan = [k for k, v in m.values.items() if isinstance(v, float) and math.isnan(v)]
        assert nan and all(m.notes.get(k) for k in nan), (t_d, nan, m.notes)
    m = metrics.compute(t, np.ones_like(t), _first_order(t, 1.0), disturbance_at=0.0)
    assert "disturbance" in m.notes["overshoot_pct"]
