"""Identification formulas of :mod:`sims.design.calibration` against independent references.

(12.2) least-squares cubic, the 63 % rule of (1.2)/(14.28) on exact exponentials, the
"no level change" test behind the NaN of :func:`step_fit`, the least-squares drive gain of
ch. 4 (4.7) and the dead zone of fig. 4.7 ("|u| < 0.1 V でモータが止まる").
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from sims.design import calibration as cal

E63 = 1.0 - math.exp(-1.0)  # the 63.2 % of the lecture's time-constant reading


# ------------------------------------------------------------------------------ (12.2)


def test_cubic_fit_max_error_is_the_largest_residual_magnitude() -> None:  # (12.2)
    """``max_error`` is ``max |y − fit(x)|``: a downward outlier is the largest error."""
    x = np.linspace(0.66, 1.02, 41)
    y = 0.160 + 0.369 * x - 0.664 * x**2 + 0.190 * x**3
    y[20] -= 0.01  # one reading 1 cm low
    fit = cal.fit_cubic(x, y)
    # reference: the same least-squares problem solved by lstsq on the Vandermonde matrix
    V = np.vander(x, 4, increasing=True)
    coef, *_ = np.linalg.lstsq(V, y, rcond=None)
    ref_res = y - V @ coef
    assert fit.residuals == pytest.approx(ref_res, abs=1e-12)
    assert fit.max_error == pytest.approx(float(np.max(np.abs(ref_res))), abs=1e-12)
    assert fit.max_error == pytest.approx(-float(ref_res[20]), abs=1e-12)  # the outlier
    assert ref_res[20] < -0.008


def test_cubic_fit_recovers_a_cubic_from_noiseless_data() -> None:  # (12.2)
    x = np.linspace(-2.0, 3.0, 17)
    c = (1.5, -0.25, 0.75, -0.125)
    fit = cal.fit_cubic(x, c[0] + c[1] * x + c[2] * x**2 + c[3] * x**3)
    assert fit.coefficients == pytest.approx(c, abs=1e-12)
    assert fit.max_error < 1e-12
    assert fit(np.array([0.5])) == pytest.approx([c[0] + c[1] / 2 + c[2] / 4 + c[3] / 8])


# --------------------------------------------------------------- no_change (NaN of T)

# pairs found by search: |y_after − y_before| lies between 1e-9·min(|y|) and 1e-9·max(|y|)
BETWEEN = (1.2897816145904857, 1.2897816158802673)
# |y_after − y_before| equals 1e-9·max(|y|) exactly (in floating point)
AT_THRESHOLD = (1.0000011919633944, 1.0000011929633956)


@pytest.mark.parametrize("a,b", [(1.0, 1.0), (0.0, 0.0), (0.07, 0.07), (-3.0, -3.0),
                                 (1.0, 1.0 + 1e-12), (1.0, 1.0 - 1e-12), (250.0, 250.0 + 1e-8),
                                 (-0.5, -0.5 + 1e-13)])
def test_rounding_is_no_change(a: float, b: float) -> None:
    """A level that moved by less than 1e-9 of itself did not move (NaN T in step_fit)."""
    assert cal.no_change(a, b)
    assert cal.no_change(b, a)


@pytest.mark.parametrize("a,b", [(0.0, 1.0), (1.0, 0.0), (1.0, 0.5), (0.5, 1.0), (0.07, 0.104),
                                 (1.0, 1.0 + 1e-8), (-1.0, 1.0), (0.0, 1e-300), (2.0, 3.0)])
def test_a_real_level_change_is_a_change(a: float, b: float) -> None:
    """Rising or falling, any change above 1e-9 of the level counts (no abs dropped)."""
    assert not cal.no_change(a, b)
    assert not cal.no_change(b, a)


@pytest.mark.parametrize("a,b", [(0.0, math.nan), (math.nan, 0.0), (1.0, math.inf),
                                 (-math.inf, 1.0), (math.inf, math.inf), (math.nan, math.nan)])
def test_a_non_finite_level_is_no_change(a: float, b: float) -> None:
    """A record that ends (or starts) at NaN/inf has no 63 % point to read."""
    assert cal.no_change(a, b)


@pytest.mark.parametrize("scale", [2.0**-30, 2.0**-10, 2.0**10, 2.0**30])
@pytest.mark.parametrize("a,b", [(1.0, 1.0 + 5e-10), (1.0, 1.0 + 2e-9), (3.0, 3.0 - 1e-9),
                                 (0.25, 0.25 + 1e-10)])
def test_no_change_is_relative_to_the_level(scale: float, a: float, b: float) -> None:
    """Scaling both levels by a power of two (exact) never changes the verdict."""
    assert cal.no_change(a * scale, b * scale) == cal.no_change(a, b)
    assert cal.no_change(1.0, 1.0 + 5e-10) and not cal.no_change(1.0, 1.0 + 2e-9)


def test_no_change_threshold_is_relative_to_the_larger_level_and_inclusive() -> None:
    """``|Δy| <= 1e-9 · max(|y_before|, |y_after|)``: symmetric in the two levels and in
    their sign, the boundary itself counts as rounding."""
    s, big = BETWEEN
    assert 1e-9 * s < big - s <= 1e-9 * big  # the pair is in the window
    for a, b in [(s, big), (big, s), (-s, -big), (-big, -s)]:
        assert cal.no_change(a, b), (a, b)
    s, big = AT_THRESHOLD
    assert big - s == 1e-9 * big
    for a, b in [(s, big), (big, s), (-s, -big), (-big, -s)]:
        assert cal.no_change(a, b), (a, b)


# ----------------------------------------------------------------- the 63 % rule (1.2)


@pytest.mark.parametrize("T", [0.37, 2.2, 230.0])
@pytest.mark.parametrize("y0,y1", [(0.0, 1.0), (0.07, 0.104), (5.0, 2.0), (-1.0, -3.5)])
def test_time_constant_63_of_an_exact_exponential(T: float, y0: float, y1: float) -> None:
    """``y = y0 + (y1 − y0)(1 − e^{−t/T})`` crosses 63.2 % at ``t = T``; rising and falling."""
    t = np.linspace(0.0, 8 * T, 401)
    y = y0 + (y1 - y0) * (1.0 - np.exp(-t / T))
    # linear interpolation between samples 0.02 T apart: error (Δt/T)²/8 relative at most
    assert cal.time_constant_63(t, y, y0, y1) == pytest.approx(T, rel=1e-4)


def test_time_constant_63_with_the_step_late_in_the_record() -> None:  # (14.28)
    """A dead time before the response: the 63 % point is L + T after the record starts."""
    t = np.arange(0.0, 1500.0, 1.0)
    L, T = 37.0, 230.0
    y = 0.07 + 0.034 * np.where(t > L, 1.0 - np.exp(-(t - L) / T), 0.0)
    assert cal.time_constant_63(t, y, 0.07, 0.104) == pytest.approx(L + T, abs=0.01)


def test_time_constant_63_at_a_sample_exactly_on_the_63_percent_level() -> None:
    """The first sample that *reaches* 63.2 % is the crossing, also when it only touches it."""
    t = np.array([0.0, 1.0, 2.0, 3.0, 4.0])
    assert cal.time_constant_63(t, np.array([0.0, 0.3, E63, E63, 1.0]), 0.0, 1.0) == 2.0
    # reached only at the last sample of the record
    assert cal.time_constant_63(t, np.array([0.0, 0.1, 0.2, 0.3, E63]), 0.0, 1.0) == 4.0
    # never reached
    assert math.isnan(cal.time_constant_63(t, np.array([0.0, 0.1, 0.2, 0.3, 0.6]), 0.0, 1.0))


def test_time_constant_63_when_the_first_sample_is_already_past_63_percent() -> None:
    """Level before the step given, the record starts above 63 %: the first sample's time."""
    t = np.array([0.5, 1.0, 2.0])
    assert cal.time_constant_63(t, np.array([0.9, 1.0, 1.0]), 0.0, 1.0) == 0.5
    assert cal.time_constant_63(t, np.array([E63, 1.0, 1.0]), 0.0, 1.0) == 0.5


def test_time_constant_63_interpolates_linearly_between_two_samples() -> None:
    """One straight segment from 0 to 1 over [2, 4] s reaches 1 − 1/e at 2 + 2(1 − 1/e)."""
    t = np.array([0.0, 2.0, 4.0, 6.0])
    y = np.array([0.0, 0.0, 1.0, 1.0])
    assert cal.time_constant_63(t, y, 0.0, 1.0) == pytest.approx(2.0 + 2.0 * E63, abs=1e-12)


def test_time_constant_63_is_nan_without_a_level_change() -> None:
    t = np.linspace(0.0, 1.0, 5)
    assert math.isnan(cal.time_constant_63(t, np.ones(5), 1.0, 1.0))
    assert math.isnan(cal.time_constant_63(t, np.ones(5), 1.0, math.nan))


# -------------------------------------------------------------------- step_fit (14.28)


def test_step_fit_of_the_lecture_step_test() -> None:  # (14.28): k = 0.2267 m/V, T = 230 s
    t = np.arange(0.0, 3000.0, 1.0)
    y = 0.07 + 0.034 * (1.0 - np.exp(-t / 230.0))
    fit = cal.step_fit(t, y, 0.15)
    assert fit.k == pytest.approx(0.2267, abs=5e-5)
    assert fit.T == pytest.approx(230.0, rel=1e-3)
    assert fit.y_before == 0.07 and fit.notes == {}


def test_step_fit_with_two_samples_is_a_fit() -> None:
    """Two samples are enough: the final value is the last one, T the linear 63 % point."""
    fit = cal.step_fit(np.array([0.0, 3.0]), np.array([1.0, 3.0]), 0.5)
    assert fit.k == 4.0  # (3 − 1)/0.5
    assert fit.T == pytest.approx(3.0 * E63, abs=1e-12)
    assert fit.y_before == 1.0 and fit.y_final == 3.0 and fit.notes == {}


@pytest.mark.parametrize("n", [0, 1])
def test_step_fit_with_fewer_than_two_samples_is_nan_with_a_reason(n: int) -> None:
    fit = cal.step_fit(np.arange(n, dtype=float), np.ones(n), 1.0)
    assert all(math.isnan(v) for v in (fit.k, fit.T, fit.y_before, fit.y_final))
    assert set(fit.notes) == {"k", "T"}


def test_step_fit_final_value_with_no_tail_is_the_last_sample() -> None:
    """``tail = 0`` (ch. 14 reads the last value): not a mean over the last two samples."""
    t = np.arange(6.0)
    y = np.array([0.0, 0.5, 0.8, 0.95, 0.97, 1.0])
    fit = cal.step_fit(t, y, 2.0, tail=0.0)
    assert fit.y_final == 1.0 and fit.k == 0.5
    # the default 2 % of six samples is less than one sample: the last one as well
    assert cal.step_fit(t, y, 2.0).y_final == 1.0
    # 2 % of 100 samples: the mean of the last two
    y100 = np.concatenate([np.zeros(98), [1.0, 2.0]])
    assert cal.step_fit(np.arange(100.0), y100, 1.0).y_final == 1.5


def test_step_fit_with_a_given_level_before_the_step() -> None:
    t = np.array([0.0, 1.0, 2.0])
    fit = cal.step_fit(t, np.array([0.8, 1.0, 1.0]), 1.0, y_before=0.0)
    assert fit.y_before == 0.0 and fit.k == 1.0 and fit.T == 0.0  # past 63 % at t[0]


# ------------------------------------------------------------------ ADC midpoint, (4.7)


def test_floor_adc_midpoint_is_unbiased() -> None:
    """A floor quantizer reads low by q/2 on average; the midpoint removes the bias."""
    rng = np.random.default_rng(3)
    v = rng.uniform(0.0, 3.3, 200_000)
    q = 3.3 / 4096
    est = cal.floor_adc_midpoint(np.floor(v / q) * q, q)
    assert abs(float(np.mean(est - v))) < 1e-3 * q
    assert np.max(np.abs(est - v)) <= q / 2 + 1e-12
    assert cal.floor_adc_midpoint(v[:5], 0.0) == pytest.approx(v[:5], abs=0.0)


def test_least_squares_gain_matches_lstsq() -> None:  # (4.7): k with k u on ẏ
    rng = np.random.default_rng(7)
    x = rng.normal(size=50)
    y = 0.083 * x + 0.01 * rng.normal(size=50)
    ref, *_ = np.linalg.lstsq(x[:, None], y, rcond=None)
    assert cal.least_squares_gain(x, y) == pytest.approx(float(ref[0]), rel=1e-12)


def test_least_squares_gain_with_unit_input_energy() -> None:
    """``Σ x² = 1`` exactly is an ordinary fit, not a special case."""
    x = np.array([0.5, 0.5, -0.5, 0.5])
    y = np.array([1.0, 2.0, -1.5, 0.5])
    ref, *_ = np.linalg.lstsq(x[:, None], y, rcond=None)
    assert cal.least_squares_gain(x, y) == pytest.approx(float(ref[0]), abs=1e-15)
    assert cal.least_squares_gain(np.array([1.0, 0.0]), np.array([3.0, 5.0])) == 3.0


@pytest.mark.parametrize("x", [np.zeros(5), np.array([0.0]), np.array([np.inf, 1.0]),
                               np.array([np.nan, 1.0])])
def test_least_squares_gain_without_input_is_nan(x: np.ndarray) -> None:
    assert math.isnan(cal.least_squares_gain(x, np.ones(len(x))))


# ------------------------------------------------------------------- dead zone, fig. 4.7


def test_dead_zone_of_a_simulated_dead_zone_motor() -> None:  # fig. 4.7: |u| < 0.1 V
    """Position of a motor that moves only for ``|u| > 0.1``: the estimate is 0.1 up to one
    sample of ``u`` (the sample ending a stop already moves the motor)."""
    dt = 0.001
    t = np.arange(0.0, 4.0, dt)
    u = 0.3 * np.sin(2 * np.pi * t / 2.0)
    v = np.where(np.abs(u) > 0.1, 0.083 * (u - 0.1 * np.sign(u)), 0.0)
    y = np.concatenate([[0.0], np.cumsum(v * dt)[:-1]])
    du = float(np.max(np.abs(np.diff(u))))
    est = cal.dead_zone_from_stops(u, y, 5)
    assert 0.1 - du <= est <= 0.1 + du


def test_dead_zone_counts_the_samples_of_one_still_window() -> None:
    """window = 1: samples 1..3 stand still (y[1] = y[3]); the largest |u| among them,
    negative here, is the dead zone; the moving samples around it do not count."""
    y = np.array([0.0, 1.0, 1.0, 1.0, 2.0, 3.0])
    u = np.array([0.5, 0.06, -0.09, 0.07, 0.4, 0.6])
    assert cal.dead_zone_from_stops(u, y, 1) == 0.09


def test_dead_zone_of_the_shortest_record() -> None:
    """``2 window + 1`` samples are one window: enough to see a stop."""
    assert cal.dead_zone_from_stops(np.array([0.02, -0.04, 0.03]), np.full(3, 5.0), 1) == 0.04
    u = np.array([0.01, -0.02, 0.05, 0.03, 0.02])
    assert cal.dead_zone_from_stops(u, np.full(5, 7.0), 2) == 0.05


@pytest.mark.parametrize("n,window", [(0, 1), (2, 1), (1, 1), (4, 2), (3, 2), (6, 3)])
def test_dead_zone_of_a_record_shorter_than_a_window_is_nan(n: int, window: int) -> None:
    assert math.isnan(cal.dead_zone_from_stops(np.full(n, 0.05), np.zeros(n), window))


def test_dead_zone_is_zero_when_the_motor_never_stops() -> None:
    u = np.full(20, 0.5)
    assert cal.dead_zone_from_stops(u, np.arange(20.0), 2) == 0.0


def test_the_stop_voltage_is_where_a_running_motor_comes_to_rest() -> None:
    """Fig. 4.7's "|u| < 0.1 V でモータが止まる": a motor that starts at 0.12 V (static
    friction) and runs down to 0.1 V reads 0.1, not the 0.12 it stood still at."""
    dt = 0.001
    t = np.arange(0.0, 4.0, dt)
    u = 0.3 * np.sin(2 * np.pi * t / 2.0)
    running = np.zeros(len(t), bool)
    for i in range(1, len(t)):  # starts above 0.12, keeps running down to 0.1
        running[i] = abs(u[i]) > (0.1 if running[i - 1] else 0.12)
    y = np.concatenate([[0.0], np.cumsum(np.where(running, 0.083 * u, 0.0) * dt)[:-1]])
    du = float(np.max(np.abs(np.diff(u))))
    assert 0.1 - du <= cal.stop_voltage_from_stops(u, y, 5) <= 0.1 + du
    assert cal.dead_zone_from_stops(u, y, 5) >= 0.12 - du  # the old reading: the breakaway
    assert cal.stop_voltage_from_stops(np.full(20, 0.5), np.arange(20.0), 2) == 0.0
    assert math.isnan(cal.stop_voltage_from_stops(np.zeros(3), np.zeros(3), 2))
