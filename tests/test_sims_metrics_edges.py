"""The edges of every rule in ``sims/metrics.py``, each pinned by a hand-computed case.

The lecture states its figures' overshoot, rise and settling in words and numbers the
facts check (``test_sims_facts.py``); these tests pin the measuring rules themselves at
their thresholds — the ±2 % band, 10 %/90 % rise, the last 2 % of a segment, the 1 %
"stepwise" rule, the 5 % "too late to judge" rule, the 10 % recovery band — so that a
changed constant or comparison is caught (the mutation survey, bench/mutation.py).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from sims import metrics


def _t(n: int, dt: float = 0.01) -> np.ndarray:
    return np.arange(n) * dt


# ---------------------------------------------------------------- step_segments


def test_segments_of_short_and_constant_references() -> None:
    assert metrics.step_segments(np.array([1.0])) is None
    assert metrics.step_segments(np.array([])) is None
    assert metrics.step_segments(np.array([2.0, 2.0])) == [(0, 2)]
    assert metrics.step_segments(np.zeros(5)) == [(0, 5)]


def test_segments_cut_at_each_jump() -> None:
    r = np.repeat([0.0, 1.0, -1.0], [200, 300, 100])  # 2 jumps in 600 samples (< 1 %)
    assert metrics.step_segments(r) == [(0, 200), (200, 500), (500, 600)]


def test_segment_tolerance_scales_with_the_reference() -> None:
    def two(a: float, b: float) -> np.ndarray:
        return np.repeat([a, b], 200)

    # a 1e-6 change on a reference of size 1 is a jump (tolerance 1e-9 · max|r|) ...
    assert metrics.step_segments(two(1.0, 1.0 + 1e-6)) == [(0, 200), (200, 400)]
    # ... a 1e-12 change is not; nor 1e-6 on a reference of size 1e4 (tolerance 1e-5)
    assert metrics.step_segments(two(1.0, 1.0 + 1e-12)) == [(0, 400)]
    assert metrics.step_segments(two(1e4, 1e4 + 1e-6)) == [(0, 400)]
    # the scale is max |r|: a negative reference too
    assert metrics.step_segments(two(-1e4, -1e4 - 1e-6)) == [(0, 400)]
    # a small reference has a small tolerance (1e-15 here): its 1e-6 step is a jump
    assert metrics.step_segments(two(0.0, 1e-6)) == [(0, 200), (200, 400)]
    # an explicit tolerance wins
    assert metrics.step_segments(two(0.0, 0.5), tol=1.0) == [(0, 400)]


def test_stepwise_means_changes_on_at_most_one_percent_of_the_samples() -> None:
    n = 1000
    ten = np.repeat(np.arange(11, dtype=float), [90] * 10 + [100])  # 10 jumps in 1000
    assert len(ten) == n
    segs = metrics.step_segments(ten)
    assert segs is not None and len(segs) == 11
    eleven = np.repeat(np.arange(12, dtype=float), [80] * 11 + [120])  # 11 jumps
    assert metrics.step_segments(eleven) is None


# ---------------------------------------------------------------- step_metrics


def test_zero_step_has_only_a_steady_state_error() -> None:
    t = _t(10)
    out, notes = metrics.step_metrics(t, np.full(10, 0.3), 0.5, 0.5)
    assert out["step_size"] == 0.0 and out["t_step"] == 0.0
    for k in ("overshoot_pct", "undershoot_pct", "rise_time", "settling_time"):
        assert math.isnan(out[k])
    assert out["steady_state_error"] == pytest.approx(0.2)  # target − y[-1]
    assert notes == {"overshoot_pct": "zero step size"}
    # a tiny but real step is measured
    out, notes = metrics.step_metrics(t, np.full(10, 1e-12), 0.0, 1e-12)
    assert not math.isnan(out["overshoot_pct"]) and "overshoot_pct" not in notes


def test_overshoot_and_undershoot_in_percent_of_the_step() -> None:
    t = _t(200)
    y = np.ones(200) * 2.0
    y[5] = -0.1 * 2.0  # 10 % undershoot of a step 0 → 2
    y[10] = 2.0 + 0.25 * 2.0  # 25 % overshoot
    out, _ = metrics.step_metrics(t, y, 0.0, 2.0)
    assert out["overshoot_pct"] == pytest.approx(25.0)
    assert out["undershoot_pct"] == pytest.approx(10.0)
    # none of either: both exactly 0
    out, _ = metrics.step_metrics(t, np.linspace(0.0, 2.0, 200), 0.0, 2.0)
    assert out["overshoot_pct"] == 0.0 and out["undershoot_pct"] == 0.0
    # a downward step from 2 to 0 that dips to −0.5 overshoots by 25 %
    y = np.zeros(200)
    y[20] = -0.5
    out, _ = metrics.step_metrics(t, y, 2.0, 0.0)
    assert out["overshoot_pct"] == pytest.approx(25.0) and out["undershoot_pct"] == 0.0


def test_rise_time_runs_from_10_to_90_percent_on_the_sample_grid() -> None:
    t = 5.0 + _t(101, 0.1)  # a segment starting at t = 5 s: times are relative
    y = np.linspace(0.0, 1.0, 101)  # z = 0.01 k at sample k
    out, notes = metrics.step_metrics(t, y, 0.0, 1.0)
    assert out["t_step"] == pytest.approx(5.0)
    # first z ≥ 0.1 at k = 10, first z ≥ 0.9 at k = 90 → 8.0 s
    assert out["rise_time"] == pytest.approx(8.0)
    assert "rise_time" not in notes
    # z exactly 0.1 and 0.9 at the sample count (≥, not >)
    y = np.array([0.0, 0.1, 0.5, 0.9, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0])
    out, _ = metrics.step_metrics(_t(10, 1.0), y, 0.0, 1.0)
    assert out["rise_time"] == pytest.approx(2.0)


def test_rise_time_is_nan_without_reaching_90_percent() -> None:
    y = np.full(50, 0.85)
    out, notes = metrics.step_metrics(_t(50), y, 0.0, 1.0)
    assert math.isnan(out["rise_time"])
    assert notes["rise_time"] == "did not reach 90 % of the step within the segment"
    # reaching 90 % but never 10 % cannot happen; reaching 10 % only is the case above


def test_settling_time_is_the_first_sample_after_the_last_one_outside_2_percent() -> None:
    t = _t(100, 1.0)
    y = np.ones(100)
    y[:30] = 0.5
    y[30] = 1.021  # just outside +2 %
    y[31] = 1.019  # inside
    out, notes = metrics.step_metrics(t, y, 0.0, 1.0)
    assert out["settling_time"] == pytest.approx(31.0)
    assert "settling_time" not in notes
    # below the band too
    y[30] = 0.979
    out, _ = metrics.step_metrics(t, y, 0.0, 1.0)
    assert out["settling_time"] == pytest.approx(31.0)
    y[30] = 0.981
    out, _ = metrics.step_metrics(t, y, 0.0, 1.0)
    assert out["settling_time"] == pytest.approx(30.0)
    # never outside: 0
    out, _ = metrics.step_metrics(t, np.ones(100), 0.0, 1.0)
    assert out["settling_time"] == 0.0


def test_settling_too_late_in_the_segment_is_not_judged() -> None:
    t = _t(101, 1.0)  # 100 s segment: the last 5 % is after t = 95 s
    y = np.ones(101)
    y[94] = 0.5  # leaves the band at 94 s: 6 s (6 %) remain → measured
    out, notes = metrics.step_metrics(t, y, 0.0, 1.0)
    assert out["settling_time"] == pytest.approx(95.0) and "settling_time" not in notes
    y[94] = 1.0
    y[96] = 0.5  # 4 s (4 %) remain → not judged
    out, notes = metrics.step_metrics(t, y, 0.0, 1.0)
    assert math.isnan(out["settling_time"])
    assert notes["settling_time"] == "did not settle within ±2 % before the next step"
    y[96] = 1.0
    y[100] = 0.5  # outside at the very last sample
    out, notes = metrics.step_metrics(t, y, 0.0, 1.0)
    assert math.isnan(out["settling_time"])


def test_steady_state_error_is_the_mean_of_the_last_2_percent() -> None:
    n = 500  # last 10 samples
    y = np.ones(n)
    y[-10:] = np.linspace(0.9, 0.99, 10)
    y[-11] = -50.0  # just before the tail: not averaged
    out, _ = metrics.step_metrics(_t(n), y, 0.0, 1.0)
    assert out["steady_state_error"] == pytest.approx(1.0 - float(np.mean(y[-10:])))
    # fewer than 50 samples: the last sample alone
    y = np.array([0.0, 0.5, 0.8, 0.9])
    out, _ = metrics.step_metrics(_t(4), y, 0.0, 1.0)
    assert out["steady_state_error"] == pytest.approx(0.1)


# ---------------------------------------------------------------- compute


def test_integral_errors_weight_each_sample_by_its_interval() -> None:
    t = np.array([0.0, 1.0, 3.0])  # intervals 1, 2 and (appended) 2
    r = np.zeros(3)
    y = np.array([1.0, -2.0, 0.5])
    v = metrics.compute(t, r, y).values
    assert v["iae"] == pytest.approx(1 * 1 + 2 * 2 + 0.5 * 2)
    assert v["ise"] == pytest.approx(1 * 1 + 4 * 2 + 0.25 * 2)
    assert v["max_abs_error"] == pytest.approx(2.0)


def test_too_few_samples_give_nan_errors_with_a_note() -> None:
    m = metrics.compute(np.array([0.0]), np.array([1.0]), np.array([0.0]))
    for k in ("iae", "ise", "max_abs_error"):
        assert math.isnan(m.values[k])
        assert m.messages[k].id == "metrics.too_few_samples"  # every nan says why
    # the shortest of t, r, y decides
    m = metrics.compute(_t(5), np.ones(5), np.ones(1))
    assert math.isnan(m.values["iae"])


def test_input_metrics() -> None:
    t = _t(4)
    u = np.array([0.5, -2.0, 1.0, 2.0])
    v = metrics.compute(t, np.zeros(4), np.zeros(4), u=u, saturation_limit=2.0).values
    assert v["max_abs_u"] == 2.0
    assert v["saturated_fraction"] == pytest.approx(0.5)  # |u| ≥ limit: −2 and 2
    # a hair below the limit still counts (float round-off at the clamp) ...
    v = metrics.compute(t, np.zeros(4), np.zeros(4), u=u * (1 - 1e-12),
                        saturation_limit=2.0).values
    assert v["saturated_fraction"] == pytest.approx(0.5)
    # ... a visible margin does not
    v = metrics.compute(t, np.zeros(4), np.zeros(4), u=u * 0.999, saturation_limit=2.0).values
    assert v["saturated_fraction"] == 0.0
    # no limit (or an infinite one): nothing is saturated
    for lim in (None, math.inf):
        v = metrics.compute(t, np.zeros(4), np.zeros(4), u=u, saturation_limit=lim).values
        assert v["saturated_fraction"] == 0.0
    # no input: neither metric
    v = metrics.compute(t, np.zeros(4), np.zeros(4)).values
    assert "max_abs_u" not in v and "saturated_fraction" not in v


def test_an_input_that_is_never_finite_has_no_maximum() -> None:
    m = metrics.compute(_t(3), np.zeros(3), np.zeros(3), u=np.array([np.nan, np.inf, -np.inf]))
    assert math.isnan(m.values["max_abs_u"])
    assert m.messages["max_abs_u"].id == "metrics.input_not_finite"
    m = metrics.compute(_t(3), np.zeros(3), np.zeros(3), u=np.array([1.0, np.inf, -3.0]))
    assert m.values["max_abs_u"] == 3.0 and "max_abs_u" not in m.notes


def _square(n_per: int, periods: int, a: float = 1.0) -> np.ndarray:
    return np.tile(np.r_[np.full(n_per, a), np.full(n_per, -a)], periods)


def test_every_step_of_a_square_wave_and_the_worst_case() -> None:
    n_per = 200
    r = np.r_[np.zeros(n_per), _square(n_per, 2)]
    t = _t(len(r))
    y = np.r_[np.zeros(n_per), np.zeros(4 * n_per)]
    # y follows r one segment later: each step is a step of the first-order lag below
    tau = 0.2
    for a in range(n_per, len(r), n_per):
        start = y[a - 1]
        target = r[a]
        k = np.arange(n_per)
        y[a:a + n_per] = target + (start - target) * np.exp(-k * 0.01 / tau)
    m = metrics.compute(t, r, y)
    assert len(m.steps) == 4  # 0→1, 1→−1, −1→1, 1→−1: the constant start is not a step
    sizes = [s["step_size"] for s in m.steps]
    assert sizes[0] == pytest.approx(1.0) and sizes[1] == pytest.approx(-2.0, abs=1e-3)
    # the first step (0 → 1) starts from y = 0 exactly: its rise time is the lag's 2.2 τ
    assert m.steps[0]["rise_time"] == pytest.approx(2.2 * tau, abs=0.011)
    # aggregates are the worst step
    for k in ("rise_time", "settling_time"):
        assert m.values[k] == pytest.approx(max(s[k] for s in m.steps))
    assert m.values["overshoot_pct"] == 0.0


def test_steady_state_error_aggregate_keeps_the_sign_of_the_largest() -> None:
    n = 300
    r = np.r_[np.zeros(n), np.ones(n), np.full(n, 3.0)]
    y = r.copy()
    y[n:2 * n] = 1.0 - 0.01  # step 1: error +0.01
    y[2 * n:] = 3.0 + 0.05  # step 2: error −0.05 (larger in magnitude)
    y[n] = 0.0
    y[2 * n] = 1.0
    m = metrics.compute(_t(3 * n), r, y)
    assert len(m.steps) == 2
    assert m.values["steady_state_error"] == pytest.approx(-0.05)


def test_a_step_that_is_any_metric_nan_makes_the_aggregate_nan() -> None:
    n = 300
    r = np.r_[np.zeros(n), np.ones(n), np.zeros(n)]
    y = np.r_[np.zeros(n), np.ones(n), np.full(n, 0.5)]  # the second step never settles
    m = metrics.compute(_t(3 * n), r, y)
    assert len(m.steps) == 2
    assert math.isnan(m.values["settling_time"]) and math.isnan(m.values["rise_time"])
    assert m.messages["settling_time"].id == "metrics.step_not_settled"
    assert m.messages["rise_time"].id == "metrics.step_not_risen"
    # the note names the first failing step's time
    assert m.messages["rise_time"].params["t"] == pytest.approx(2 * n * 0.01)
    assert m.values["overshoot_pct"] == 0.0  # measured on both


def test_segments_shorter_than_three_samples_are_skipped() -> None:
    r = np.r_[np.zeros(100), np.ones(2), np.full(200, 2.0)]
    y = r.copy()
    m = metrics.compute(_t(len(r)), r, y)
    # the two-sample blip is not a step; the next one is measured from its level (1 → 2)
    assert len(m.steps) == 1
    assert m.steps[0]["step_size"] == pytest.approx(1.0)
    # exactly three samples are a step
    r = np.r_[np.zeros(100), np.ones(3), np.full(200, 2.0)]
    m = metrics.compute(_t(len(r)), r, r.copy())
    assert len(m.steps) == 2


def test_a_last_step_cut_short_is_noted_not_measured() -> None:
    n = 200
    r = np.r_[np.zeros(n), np.ones(n), np.zeros(n), np.ones(n // 2 - 1)]  # last < 0.5 typical
    m = metrics.compute(_t(len(r)), r, r.copy())
    assert len(m.steps) == 2
    assert m.messages["steps"].id == "metrics.last_step_cut_short"
    assert m.messages["steps"].params["t"] == pytest.approx(3 * n * 0.01)
    # at half the typical length it is measured
    r = np.r_[np.zeros(n), np.ones(n), np.zeros(n), np.ones(n // 2)]
    m = metrics.compute(_t(len(r)), r, r.copy())
    assert len(m.steps) == 3 and "steps" not in m.notes


def test_a_reference_without_steps() -> None:
    m = metrics.compute(_t(50), np.ones(50), np.ones(50))
    for k in ("overshoot_pct", "undershoot_pct", "rise_time", "settling_time",
              "steady_state_error"):
        assert math.isnan(m.values[k])
        assert m.messages[k].id == "metrics.no_reference_step"


def test_disturbance_metrics_after_the_disturbance() -> None:
    t = _t(1001)  # 10 s, disturbance at 5 s
    r = np.ones(1001)
    r[0] = 0.0
    y = np.ones(1001)
    y[0] = 0.0
    k = np.arange(501)
    e_after = -0.4 * np.exp(-k * 0.01 / 0.5)  # y − r = +0.4 e^{−(t−5)/0.5}: y pushed up
    y[500:] = 1.0 - e_after
    m = metrics.compute(t, r, y, disturbance_at=5.0)
    v = m.values
    assert v["disturbance_peak"] == pytest.approx(0.4)
    assert v["disturbance_peak_signed"] == pytest.approx(0.4)  # y − r: positive
    # |e| stays within 10 % of the peak from t − 5 = 0.5 ln 10 = 1.151 s on
    assert v["recovery_time"] == pytest.approx(0.5 * math.log(10.0), abs=0.011)
    tail = 501 // 50
    assert v["final_error"] == pytest.approx(float(np.mean(e_after[-tail:])))
    # the step before the disturbance is measured, the bump is not an overshoot
    assert len(m.steps) == 1 and v["overshoot_pct"] == 0.0


def test_disturbance_with_a_negative_bump_and_no_recovery() -> None:
    t = _t(1001)
    r = np.ones(1001)
    y = np.ones(1001)
    y[500:] = 0.7  # y − r = −0.3 for ever
    m = metrics.compute(t, r, y, disturbance_at=5.0)
    assert m.values["disturbance_peak"] == pytest.approx(0.3)
    assert m.values["disturbance_peak_signed"] == pytest.approx(-0.3)
    assert math.isnan(m.values["recovery_time"])
    assert m.messages["recovery_time"].id == "metrics.not_recovered"
    assert m.values["final_error"] == pytest.approx(0.3)


def test_disturbance_that_does_nothing_recovers_at_once() -> None:
    m = metrics.compute(_t(101), np.ones(101), np.ones(101), disturbance_at=0.5)
    assert m.values["disturbance_peak"] == 0.0 and m.values["recovery_time"] == 0.0


def test_disturbance_at_the_sample_instant_belongs_to_the_disturbance() -> None:
    t = _t(101)
    r = np.ones(101)
    y = np.ones(101)
    y[50] = 0.0  # exactly at t_d = 0.5 s
    m = metrics.compute(t, r, y, disturbance_at=0.5)
    assert m.values["disturbance_peak"] == pytest.approx(1.0)


def test_disturbance_after_the_run_ends() -> None:
    m = metrics.compute(_t(100), np.ones(100), np.ones(100), disturbance_at=50.0)
    for k in ("disturbance_peak", "recovery_time", "final_error"):
        assert math.isnan(m.values[k])
        assert m.messages[k].id == "metrics.run_ends_before_disturbance"


def test_disturbance_before_any_step() -> None:
    m = metrics.compute(_t(100), np.ones(100), np.ones(100), disturbance_at=0.0)
    assert m.messages["overshoot_pct"].id == "metrics.disturbance_before_step"
    assert m.values["disturbance_peak"] == 0.0


def test_stability() -> None:
    t = _t(10)
    assert metrics.compute(t, np.ones(10), np.ones(10)).values["stable"] is True
    y = np.ones(10)
    y[-1] = np.inf
    m = metrics.compute(t, np.ones(10), y)
    assert m.values["stable"] is False and "stable" not in m.notes
    m = metrics.compute(t, np.ones(10), np.ones(10), diverged_at=0.05)
    assert m.values["stable"] is False
    assert m.messages["stable"].id == "metrics.diverged"
    assert m.messages["stable"].params["t"] == pytest.approx(0.05)
    m = metrics.compute(t, np.ones(10), np.ones(10), design_stable=False)
    assert m.values["stable"] is False
    assert m.messages["stable"].id == "metrics.sampled_loop_unstable"
    m = metrics.compute(t, np.ones(10), np.ones(10), design_stable=True)
    assert m.values["stable"] is True and "stable" not in m.notes


def test_to_dict_sends_none_for_nan_and_inf_only() -> None:
    m = metrics.Metrics(values={"a": math.nan, "b": math.inf, "c": 1.5, "d": True, "e": 0.0})
    assert m.to_dict() == {"a": None, "b": None, "c": 1.5, "d": True, "e": 0.0}


def test_note_keeps_the_first_when_asked() -> None:
    m = metrics.Metrics()
    first = metrics.message("metrics.not_recovered")
    second = metrics.message("metrics.too_few_samples")
    m.note("k", first)
    m.note("k", second, keep_first=True)
    assert m.messages["k"] is first and m.notes["k"] == first.en
    m.note("k", second)
    assert m.messages["k"] is second and m.notes["k"] == second.en


# ---------------------------------------------------------------- exact thresholds


def test_segment_tolerance_is_strict_and_the_scale_is_the_largest_value() -> None:
    # a change of exactly ``tol`` is not a jump ("more than tol")
    assert metrics.step_segments(np.repeat([0.0, 0.5], 200), tol=0.5) == [(0, 400)]
    assert metrics.step_segments(np.repeat([0.0, 0.5], 200), tol=0.4999) == [(0, 200), (200, 400)]
    # the scale is max |r|, not min |r|: a 1e-6 wobble at 1e4 after a start at 0 is no jump
    r = np.repeat([0.0, 1e4, 1e4 + 1e-6], 200)
    assert metrics.step_segments(r) == [(0, 200), (200, 600)]


def test_zero_step_rule_is_below_1e_15() -> None:
    t = _t(10)
    out, notes = metrics.step_metrics(t, np.linspace(0.0, 1e-15, 10), 0.0, 1e-15)
    assert "overshoot_pct" not in notes and out["overshoot_pct"] == 0.0
    out, notes = metrics.step_metrics(t, np.linspace(0.0, 1e-15, 10), 0.0, 0.9e-15)
    assert notes == {"overshoot_pct": "zero step size"}
    # its steady-state error is target − the last sample (not the first or second)
    y = np.array([0.1, 0.2, 0.3, 0.4])
    out, _ = metrics.step_metrics(_t(4), y, 1.0, 1.0)
    assert out["steady_state_error"] == pytest.approx(0.6)


def test_settling_time_of_a_segment_that_starts_late() -> None:
    t = 7.0 + _t(100, 1.0)  # times are measured from the segment's start
    y = np.ones(100)
    y[:30] = 0.5
    out, _ = metrics.step_metrics(t, y, 0.0, 1.0)
    assert out["settling_time"] == pytest.approx(30.0)
    # the 5 % rule uses the segment's own length too: leaving at 94 of 99 s is 5.05 %
    y = np.ones(100)
    y[94] = 0.5
    out, notes = metrics.step_metrics(t, y, 0.0, 1.0)
    assert out["settling_time"] == pytest.approx(95.0) and "settling_time" not in notes


def test_settling_exactly_5_percent_before_the_end_is_judged() -> None:
    t = _t(101, 1.0)
    y = np.ones(101)
    y[95] = 0.5  # 5.0 s of 100 s remain: not "less than 5 %"
    out, notes = metrics.step_metrics(t, y, 0.0, 1.0)
    assert out["settling_time"] == pytest.approx(96.0) and "settling_time" not in notes


def test_settling_under_5_percent_before_the_end_of_a_uniform_grid() -> None:
    # 22 samples: leaving the band at 20 of 21 s leaves 1 s, under 5 % (1.05 s)
    t = _t(22, 1.0)
    y = np.ones(22)
    y[20] = 0.5
    out, notes = metrics.step_metrics(t, y, 0.0, 1.0)
    assert math.isnan(out["settling_time"])
    assert notes["settling_time"] == "did not settle within ±2 % before the next step"


def test_settling_in_a_short_segment() -> None:
    # 10 samples: the second-to-last outside, 1 s of 9 s remain (11 %): settled at 9 s
    t = _t(10, 1.0)
    y = np.ones(10)
    y[8] = 0.5
    out, notes = metrics.step_metrics(t, y, 0.0, 1.0)
    assert out["settling_time"] == pytest.approx(9.0) and "settling_time" not in notes
    # several samples outside, the last of them the final sample: not settled
    y = np.ones(10)
    y[2] = y[5] = y[9] = 0.5
    out, notes = metrics.step_metrics(t, y, 0.0, 1.0)
    assert math.isnan(out["settling_time"])
    # a single sample outside the band: nothing to settle in, not an index error
    out, notes = metrics.step_metrics(np.array([0.0]), np.array([0.0]), 0.0, 1.0)
    assert math.isnan(out["settling_time"])
    assert notes["settling_time"] == "did not settle within ±2 % before the next step"


def test_max_abs_error_of_a_negative_error() -> None:
    v = metrics.compute(_t(3), np.zeros(3), np.array([3.0, -1.0, 0.0])).values
    assert v["max_abs_error"] == pytest.approx(3.0)  # r − y = −3 is the largest |e|


def test_saturation_threshold_is_inclusive() -> None:
    limit = 2.0
    u = np.array([limit * (1 - 1e-9), 0.0])
    v = metrics.compute(_t(2), np.zeros(2), np.zeros(2), u=u, saturation_limit=limit).values
    assert v["saturated_fraction"] == pytest.approx(0.5)


def test_two_samples_are_enough_to_measure() -> None:
    m = metrics.compute(_t(2), np.ones(2), np.ones(2))
    assert m.values["iae"] == 0.0
    assert m.messages["overshoot_pct"].id == "metrics.no_reference_step"
    m = metrics.compute(_t(2), np.array([0.0, 1.0]), np.array([0.0, 1.0]))
    assert m.messages["overshoot_pct"].id == "metrics.reference_not_stepwise"
    # a disturbance in a two-sample run: at the second sample one is left (nothing to
    # measure), at the first both are
    m = metrics.compute(_t(2), np.ones(2), np.array([1.0, 0.5]), disturbance_at=0.005)
    assert math.isnan(m.values["disturbance_peak"])
    assert m.messages["disturbance_peak"].id == "metrics.run_ends_before_disturbance"
    assert m.messages["overshoot_pct"].id == "metrics.disturbance_before_step"
    m = metrics.compute(_t(2), np.ones(2), np.array([1.0, 0.5]), disturbance_at=0.0)
    assert m.messages["overshoot_pct"].id == "metrics.disturbance_before_step"
    assert m.values["disturbance_peak"] == pytest.approx(0.5)


def test_disturbance_with_two_samples_after_it() -> None:
    t = _t(10)
    y = np.ones(10)
    y[8:] = [0.5, 0.75]
    m = metrics.compute(t, np.ones(10), y, disturbance_at=0.08)
    assert m.values["disturbance_peak"] == pytest.approx(0.5)
    assert m.values["final_error"] == pytest.approx(0.25)  # fewer than 50 samples: the last
    assert math.isnan(m.values["recovery_time"])  # still outside at the last sample


def test_recovery_band_is_inclusive_and_measured_from_the_last_sample_outside() -> None:
    t = _t(101)
    r = np.zeros(101)
    y = np.zeros(101)
    y[50] = -1.0  # e = r − y = 1 at t_d = 0.5 s
    y[51:] = -0.1  # then e = 0.1, exactly 10 % of the peak: within the band
    m = metrics.compute(t, r, y, disturbance_at=0.5)
    assert m.values["disturbance_peak"] == 1.0
    assert m.values["recovery_time"] == pytest.approx(0.01)
    # one sample outside (the peak, exactly 1.0): recovered one sample later, not at once
    r = np.ones(101)
    y = np.ones(101)
    y[50] = 0.0
    m = metrics.compute(t, r, y, disturbance_at=0.5)
    assert m.values["recovery_time"] == pytest.approx(0.01)
    # outside again at the second-to-last sample only: recovered at the last
    y[99] = 0.5
    m = metrics.compute(t, r, y, disturbance_at=0.5)
    assert m.values["recovery_time"] == pytest.approx(1.0 - 0.5)


def test_a_two_segment_run_with_a_short_last_step() -> None:
    r = np.r_[np.zeros(200), np.ones(50)]
    m = metrics.compute(_t(250), r, r.copy())
    assert m.steps == [] and m.messages["steps"].id == "metrics.last_step_cut_short"


def test_typical_segment_is_the_median_of_all_but_the_last() -> None:
    r = np.r_[np.zeros(300), np.ones(100), np.zeros(110)]  # median(300, 100) = 200
    m = metrics.compute(_t(len(r)), r, r.copy())
    assert len(m.steps) == 2 and "steps" not in m.notes  # 110 ≥ 0.5 · 200


def test_a_start_already_at_the_reference_is_no_step() -> None:
    for level in (1.0, 1000.0, -1000.0):
        y = np.full(300, level)
        y[0] = level + 4e-16 * max(1.0, abs(level))  # within 1e-15 of the level, relative
        m = metrics.compute(_t(300), np.full(300, level), y)
        assert m.steps == [], level
    # a hundred times that is a (tiny) step
    y = np.full(300, 1000.0)
    y[0] = 1000.0 + 1e-10
    assert len(metrics.compute(_t(300), np.full(300, 1000.0), y).steps) == 1
    # exactly 1e-15 (at a level below 1) is a step; 1.5e-15 near 0 is one too
    r = np.r_[np.zeros(300), np.full(300, 1e-15)]
    assert len(metrics.compute(_t(600), r, np.zeros(600)).steps) == 1
    y = np.zeros(300)
    y[0] = 1.5e-15
    assert len(metrics.compute(_t(300), np.zeros(300), y).steps) == 1


def test_the_note_of_a_metric_names_the_first_step_that_failed() -> None:
    n = 300
    r = np.r_[np.zeros(n), np.ones(n), np.zeros(n), np.ones(n)]
    y = np.r_[np.zeros(n), np.full(n, 0.5), np.zeros(n), np.full(n, 0.5)]
    m = metrics.compute(_t(4 * n), r, y)
    assert m.messages["rise_time"].params["t"] == pytest.approx(n * 0.01)


def test_a_response_that_blows_up_after_the_disturbance_has_not_recovered() -> None:
    y = np.ones(100)
    y[60:] = [2.0] * 39 + [np.inf]
    m = metrics.compute(_t(100), np.ones(100), y, disturbance_at=0.5)
    assert m.values["disturbance_peak"] == math.inf
    assert math.isnan(m.values["recovery_time"])
    assert m.messages["recovery_time"].id == "metrics.not_recovered"


def test_an_empty_record_is_not_unstable() -> None:
    """No sample diverged: an empty or one-sample record is stable (nothing to judge)."""
    empty = np.zeros(0)
    assert metrics.compute(empty, empty, empty).values["stable"] is True
    one = np.array([0.0])
    assert metrics.compute(one, one, one).values["stable"] is True
    assert metrics.compute(one, one, np.array([math.nan])).values["stable"] is False


def test_a_single_step_is_measured_without_a_warning() -> None:
    """One segment: no 'typical' segment length is taken (the median of nothing warns)."""
    import warnings

    t = _t(200)
    y = 1.0 - np.exp(-t / 0.2)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        m = metrics.compute(t, np.ones(200), y)
    assert len(m.steps) == 1
