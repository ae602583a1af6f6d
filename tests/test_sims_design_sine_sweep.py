"""Frequency response read off a sine-sweep record (:mod:`sims.design.sine_sweep`), and the
fig. 4.16 experiment built on it."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import signal

from sims import ParamError, run
from sims.design.sine_sweep import sweep_frequencies, sweep_response
from sims.references import ReferenceSpec, sine_sweep, sine_sweep_phase, sweep_rate, times
from sims.scenarios import get_scenario
from sims.scenarios.base import experiment_scenario

DT = 1e-3


def _sweep(duration: float, w0: float, w1: float, a: float = 1.0):
    t = times(duration, DT)
    d = sweep_rate(w0, w1, duration)
    return t, d, sine_sweep(t, a, w0, d)


def test_the_sweep_is_the_firmwares_formula() -> None:
    """φ = (ω_0/d)(e^{dt} − 1) (PROTOCOL.md SET_REFERENCE kind 4), its frequency
    dφ/dt = ω_0 e^{dt}, and d = 0 the plain sine."""
    t = times(10.0, 0.01)
    np.testing.assert_array_equal(sine_sweep_phase(t, 0.5, 0.2),
                                  (0.5 / 0.2) * (np.exp(0.2 * t) - 1.0))
    np.testing.assert_allclose(np.gradient(sine_sweep_phase(t, 0.5, 0.2), t)[1:-1],
                               0.5 * np.exp(0.2 * t[1:-1]), rtol=1e-3)
    np.testing.assert_array_equal(ReferenceSpec("sweep", 2.0, 0.7, 0.0).samples(t),
                                  ReferenceSpec("sine", 2.0, 0.7).samples(t))
    assert sweep_rate(0.5, 30.0, 100.0) == pytest.approx(math.log(60.0) / 100.0)


@pytest.mark.parametrize(("tau", "db", "deg"), [(0.05, 0.1, 2.0), (0.3, 0.1, 2.0),
                                                (2.0, 0.35, 3.0)])
def test_a_first_order_lag_is_recovered(tau: float, db: float, deg: float) -> None:
    """The response of 1/(τs + 1) to the sweep (scipy's lsim, an independent solver) gives
    back |H| and ∠H at every estimated frequency. The estimate assumes the sweep slow
    against the system (d·τ ≪ 1): at d·τ = 0.12 (τ = 2 s) the first windows, still in
    the start's transient, are 0.3 dB off."""
    t, d, r = _sweep(80.0, 0.5, 50.0)
    _, y, _ = signal.lsim(([1.0], [tau, 1.0]), r, t)
    h = sweep_response(t, r, y, 0.5, d)
    want = 1.0 / (1.0 + 1j * h.omega * tau)
    np.testing.assert_allclose(h.magnitude_db, 20 * np.log10(np.abs(want)), atol=db)
    np.testing.assert_allclose(h.phase_deg, np.degrees(np.angle(want)), atol=deg)



def test_an_integrator_with_its_offset_is_one_over_s() -> None:
    """A position that integrates the sweep carries the start's offset a/ω_0; the fit
    absorbs it: |y/v_0| = 1/ω, ∠ = −90° (4.17)."""
    t, d, r = _sweep(100.0, 0.5, 30.0, a=0.03)
    y = np.concatenate([[0.0], np.cumsum((r[1:] + r[:-1]) / 2.0) * DT])
    assert y.mean() > 0.03  # the offset is there
    h = sweep_response(t, r, y, 0.5, d)
    np.testing.assert_allclose(h.magnitude_db, -20 * np.log10(h.omega), atol=0.15)
    np.testing.assert_allclose(h.phase_deg, -90.0, atol=4.0)


def test_frequencies_stay_inside_the_record() -> None:
    t, d, r = _sweep(30.0, 1.0, 20.0)
    w = sweep_frequencies(1.0, d, 30.0, DT)
    assert w[0] == pytest.approx(1.0 + d * 2 * math.pi)  # the first window starts at φ = 0
    assert w[-1] == pytest.approx(20.0 - d * 2 * math.pi)  # the last ends at the record's end
    assert np.all(np.isfinite(sweep_response(t, r, r, 1.0, d).response))
    # a frequency whose window leaves the record is not estimated (NaN), nor is a sine
    h = sweep_response(t, r, r, 1.0, d, np.array([1.01, 10.0, 30.0]))
    assert np.isnan(h.response[0]) and np.isnan(h.response[2])
    assert h.response[1] == pytest.approx(1.0)
    with pytest.raises(ValueError, match="d > 0"):
        sweep_response(t, r, r, 1.0, 0.0)


def test_fig4_16_experiment_checks_4_17_below_the_bandwidth() -> None:
    """The simulated sweep into fig. 4.11's compensated cart: y/v_0 = 1/s (4.17) within
    0.15 dB over 0.75–30 rad/s; a plain 0.1 V dead zone (an equivalent K_a d/F_v = 2.1 mm/s
    on v_0) costs 0.7–0.9 dB at a_0 = 0.03 m/s, a larger a_0 less; the 'apparatus' cart,
    whose friction falls once it moves (ch. 5's fit), stays within 0.2 dB."""
    fr = run("fig4.16", experiment=True).design["frequency_response"]
    mag = np.asarray(fr["magnitude_db"]["y_v0"])
    np.testing.assert_allclose(mag, fr["magnitude_db"]["ideal"], atol=0.15)
    np.testing.assert_allclose(fr["phase_deg"]["y_v0"], -90.0, atol=4.0)
    assert fr["omega"][0] < 1.0 and fr["omega"][-1] > 25.0

    def loss(a0: float, plant: dict) -> np.ndarray:
        f = run("fig4.16", experiment=True, plant=plant, a0=a0).design["frequency_response"]
        return np.asarray(f["magnitude_db"]["y_v0"]) - np.asarray(f["magnitude_db"]["ideal"])

    dead_zone = {"dead_zone": 0.1, "quantization": 1.7121679962064374e-06}
    assert np.all((loss(0.03, dead_zone) < -0.6) & (loss(0.03, dead_zone) > -0.95))
    assert np.all(loss(0.1, dead_zone) > -0.3)
    assert np.all(np.abs(loss(0.03, {"preset": "apparatus"})) < 0.2)


def test_fig4_16_experiment_is_a_time_scenario_of_its_own_params() -> None:
    sc = get_scenario("fig4.16")
    ex = experiment_scenario(sc)
    assert (ex.id, ex.kind, ex.duration) == ("fig4.16", "time", 100.0)
    assert [p.name for p in ex.params] == ["F_v", "k", "a0", "omega_start", "omega_end"]
    assert ex.facts == () and ex.experiment is None
    d = sc.detail()["experiment"]
    assert d["signals"] == ["y", "v0", "u"] and d["model_curves"] == ["ideal"]
    assert set(d["curves"]) == {"y_v0", "ideal"}
    assert "frequency_response" in d["design_info"]
    # the figure itself is unchanged: its run is still the Bode plot of (4.22)
    assert run("fig4.16").frequency is not None
    with pytest.raises(ParamError, match="omega_end"):
        run("fig4.16", experiment=True, omega_start=3.0, omega_end=3.0)
    with pytest.raises(ValueError, match="has no experiment"):
        experiment_scenario(get_scenario("fig5.14"))
