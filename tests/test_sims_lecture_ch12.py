"""Lecture ch. 12 facts: level-sensor calibration (12.1)/(12.2), tank model (12.3)/(12.4),
exercise 12.1 (orifice time constant (12.5)/(12.6))."""

import numpy as np
import pytest

from sims import run
from sims.design import calibration as cal
from sims.plants import tank

FAST = {"max_points": None}
LECTURE_CUBIC = [0.160, 0.369, -0.664, 0.190]  # (12.2)


def test_draining_level_is_the_linear_interpolation_of_12_1():
    t = cal.sample_times()
    assert len(t) == 41 and np.allclose(np.diff(t), 3.0)
    y = cal.draining_level(t)
    assert y[0] == pytest.approx(0.169) and y[-1] == pytest.approx(0.048)
    assert np.allclose(np.diff(y), (0.048 - 0.169) / 40)


def test_sensor_model_inverts_the_calibration_cubic():
    h = np.linspace(0.03, 0.2, 30)
    x = tank.sensor_voltage(h)
    assert np.allclose(np.polyval(tank.calibration_poly(), x), h, atol=1e-12)
    assert np.all(np.diff(x) < 0)  # the branch of (12.2) the sensor uses decreases
    lo, hi = tank.sensor_branch()
    assert lo < x.min() and x.max() < hi


def test_fig12_5_fit_returns_the_lecture_cubic_from_generated_data():
    r = run("fig12.5", **FAST)
    assert r.design["calibration_coefficients"] == pytest.approx(LECTURE_CUBIC, abs=1e-9)
    assert r.design["max_fit_error"] < 1e-12
    samples = r.design["samples"]
    assert len(samples["x"]) == 41
    # the simulated draining experiment is (12.1) itself and the calibrated level matches
    y_true = cal.draining_level(np.asarray(r.t))
    assert np.max(np.abs(np.asarray(r.signals["y"]) - y_true)) < 1e-9
    assert r.metrics["max_abs_error"] < 1e-9


def test_fig12_5_noise_and_adc_steps_spoil_the_fit_by_millimetres():
    r = run("fig12.5", plant={"preset": "apparatus"}, **FAST)
    assert r.design["calibration_coefficients"] != pytest.approx(LECTURE_CUBIC, abs=1e-3)
    assert 0.0005 < r.design["max_fit_error"] < 0.008
    assert 0.002 < r.metrics["max_abs_error"] < 0.0075  # "max error about 5 mm"
    # quantization alone: the fit error is about one ADC step of level (≈0.6 mm)
    q = run("fig12.5", plant={"quantization": 0.002}, **FAST)
    assert 0.0001 < q.design["max_fit_error"] < 0.0012


def test_fit_uses_the_requested_number_of_samples():
    r = run("fig12.5", n_samples=11, **FAST)
    assert len(r.design["samples"]["t"]) == 11
    assert r.design["samples"]["t"][1] == pytest.approx(12.0)


@pytest.mark.parametrize("k,u0", [(0.0012, 0.8), (0.0008, 0.5), (0.002, 0.3)])
def test_fig12_6_identifies_k_by_12_4(k, u0):
    r = run("fig12.6", k=k, u0=u0, **FAST)
    assert r.design["k"] == pytest.approx(k, rel=1e-9)
    assert r.design["y_120"] == pytest.approx(0.045 + k * u0 * 120, rel=1e-9)
    assert np.allclose(r.signals["y"], r.signals["y_model"], atol=1e-9)


def test_fig12_6_lecture_numbers():
    r = run("fig12.6")
    assert r.design["y_0"] == pytest.approx(0.045)
    assert r.design["y_120"] == pytest.approx(0.160, abs=0.001)
    assert r.design["k"] == pytest.approx(0.0012, rel=1e-6)


def test_pump_dead_zone_lowers_the_slope_and_the_compensation_restores_it():
    d = 0.1
    raw = run("fig12.6", plant={"dead_zone": d}, **FAST)
    assert raw.design["k"] == pytest.approx(0.0012 * (0.8 - d) / 0.8, rel=1e-6)
    comp = run("fig12.6", plant={"dead_zone": d, "dz_compensation": d}, **FAST)
    assert comp.design["k"] == pytest.approx(0.0012, rel=1e-6)


def test_level_limits_stop_at_the_tank_height_and_at_empty():
    full = run("fig12.6", u0=3.0, plant={"level_limits": True}, **FAST)
    y = np.asarray(full.signals["y_true"])
    assert y.max() == pytest.approx(tank.P.height, abs=1e-4)
    assert y[-1] == pytest.approx(tank.P.height, abs=1e-4)
    free = run("fig12.6", u0=3.0, **FAST)
    assert max(free.signals["y_true"]) > 0.3
    empty = run("fig12.5", h1=0.0, duration=200.0, plant={"level_limits": True}, **FAST)
    assert min(empty.signals["y"]) == pytest.approx(0.0, abs=1e-4)


def test_exercise_12_1_time_constant():
    assert tank.orifice_time_constant(0.12, f=0.9) == pytest.approx(216.2, abs=0.05)
    # T = C R grows like √h0 and like 1/f (12.5), (12.6)
    assert tank.orifice_time_constant(0.48) == pytest.approx(2 * 216.2, abs=0.1)
    assert tank.orifice_time_constant(0.12, f=0.45) == pytest.approx(2 * 216.2, abs=0.1)


def test_identification_formulas():
    assert cal.integrator_gain(0.045, 0.160, 120, 0.8) == pytest.approx(0.0012, abs=1e-5)
    assert cal.static_gain(0.07, 0.104, 0.15) == pytest.approx(0.2267, abs=1e-4)


KNOWN_SENSOR = (0.12, 0.45, -0.70, 0.21)  # a monotone cubic unlike (12.2), ascending powers


def test_least_squares_recovers_a_known_sensor_from_41_samples():  # (12.1), (12.2)
    x = np.linspace(0.66, 1.02, cal.N_SAMPLES)
    xx = np.linspace(0.66, 1.02, 400)

    def g(v):
        return np.polyval(np.asarray(KNOWN_SENSOR)[::-1], v)

    # without noise the procedure returns the sensor's coefficients
    exact = cal.fit_cubic(x, g(x))
    assert exact.coefficients == pytest.approx(KNOWN_SENSOR, abs=1e-9)
    # with 1 mm of level noise the coefficients wander (the cubic is ill-conditioned on a
    # 0.36 V range: why the lecture's 3-digit coefficients are quoted, not verified) but the
    # fitted curve stays within the noise of the true sensor
    sigma = 0.001
    curve_errors, coefficient_errors = [], []
    for seed in range(20):
        y = g(x) + np.random.default_rng(seed).normal(0.0, sigma, len(x))
        fit = cal.fit_cubic(x, y)
        curve_errors.append(np.max(np.abs(fit(xx) - g(xx))))
        coefficient_errors.append(np.max(np.abs(np.subtract(fit.coefficients,
                                                            KNOWN_SENSOR))))
        assert 0.6 * sigma < np.sqrt(np.mean(fit.residuals**2)) < 1.4 * sigma
    # 41 samples for 4 coefficients: the curve's error is below the noise of one sample
    assert np.median(curve_errors) < sigma
    assert max(curve_errors) < 2.0 * sigma
    assert max(coefficient_errors) > 0.05  # far beyond the printed third digit


def test_fig12_5_lecture_cubic_is_checked_as_a_curve():
    """The coefficients of a cubic over 0.66–1.02 V are ill-conditioned: the fact compares
    the curve identified from the 'apparatus' record with (12.2), not c0 … c3."""
    from sims import get_scenario

    facts = {f.id: f for f in get_scenario("fig12.5").facts}
    assert not {"c0", "c1", "c2", "c3"} & set(facts)
    assert facts["cubic"].key == "design.lecture_curve_deviation@apparatus"
    assert facts["cubic"].value == 0.002 and facts["cubic"].comparison == "<="
    # the ideal sensor still is (12.2) itself: what ch. 13's and 14's levels are read by
    assert list(tank.P.calibration) == LECTURE_CUBIC
