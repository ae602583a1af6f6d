"""Seed 000, sec. 4: least squares on filtered derivatives recovers the twin's values."""

from __future__ import annotations

import numpy as np
import pytest

import sims
from sims.design import filtered_least_squares as fls
from sims.plants import parallel_rotary as pp
from sims.scenarios import parallel_ident as pi

PENDULUMS = ("parallel-fig7", "parallel-fig8", "parallel-fig9")


def _design(sid: str, **params) -> dict:
    return sims.run(sid, params).to_dict()["design"]


def test_the_filter_is_the_binomial_lowpass() -> None:
    """Tustin's (ω_f/(s + ω_f))³: unit DC gain, −9 dB (three times −3 dB) at ω_f."""
    dt, w = 1e-3, 20.0
    step = fls.lowpass(np.ones(20000), w, dt)
    assert step[-1] == pytest.approx(1.0, abs=1e-12)
    t = np.arange(200000) * dt
    out = fls.lowpass(np.sin(w * t), w, dt)
    assert np.abs(out[-20000:]).max() == pytest.approx(2 ** -1.5, rel=2e-3)


def test_without_noise_the_arm_is_recovered_exactly() -> None:
    d = _design("parallel-fig6", noise_std=0.0)
    for name in ("J_a", "b_a"):
        assert d[f"{name}_error_pct"] < 100 * pi.METHOD_FLOOR
        assert d[f"{name}_run"] == pytest.approx(d[f"{name}_true"], rel=pi.METHOD_FLOOR)


def test_the_held_input_makes_J_a_high_by_half_a_sample() -> None:
    d = _design("parallel-fig6", noise_std=0.0, align_input=False)
    p = pp.TABLE5
    predicted = pi.DT * (p.b_a + p.t_a) / (2 * p.J_a)  # (16) with u half a sample early
    assert d["J_a_run"] / d["J_a_true"] - 1 == pytest.approx(predicted, rel=0.02)


@pytest.mark.parametrize("sid", PENDULUMS)
def test_without_noise_the_pendulums_are_recovered_exactly(sid: str) -> None:
    d = _design(sid, noise_std=0.0)
    for name in ("r9", "b_p1"):
        assert d[f"{name}_error_pct"] < 100 * pi.METHOD_FLOOR, name


@pytest.mark.parametrize("sid", ("parallel-fig6", *PENDULUMS))
def test_with_noise_the_error_stays_within_the_runs_spread(sid: str) -> None:
    names = ("J_a", "b_a") if sid == "parallel-fig6" else ("r9", "b_p1")
    for seed in (0, 7):
        d = _design(sid, noise_seed=seed)
        for name in names:
            assert d[f"{name}_std"] > 0
            assert d[f"{name}_error_ratio"] <= 1.0, (seed, name, d[f"{name}_error_pct"])
            # and the interval is narrow enough to mean something (nine runs, not three)
            assert d[f"{name}_bound_pct"] < (10.0 if name.startswith("b") else 5.0), name


def test_more_noise_biases_the_inertia_low() -> None:
    """Errors in variables: the regressor h̃_3 is noisy too, so least squares attenuates
    J_a (the description says so)."""
    quiet = _design("parallel-fig6", noise_std=0.0)["J_a_identified"]
    noisy = _design("parallel-fig6", noise_std=0.01)["J_a_identified"]
    assert noisy < 0.97 * quiet


def test_the_tables_as_the_paper_prints_them() -> None:
    d = _design("parallel-fig6")
    assert d["J_a_table3"] == pytest.approx(7.03e-3, abs=5e-6)
    assert d["b_a_table3"] == pytest.approx(5.32e-2, abs=5e-5)
    assert d["J_a_cad_error_pct"] == pytest.approx(25.8, abs=0.05)
    assert _design("parallel-fig7")["r9_table4_error_pct"] == pytest.approx(12.6, abs=0.05)
    # the rods' masses: table 5's 20 cm and 35 cm rods
    assert pi.rod(20)[0] == pytest.approx(pp.TABLE5.m_p1)
    assert pi.rod(35)[0] == pytest.approx(pp.TABLE5.m_p2, rel=0.01)


def test_the_comparison_signal_is_the_identified_model() -> None:
    r = sims.run("parallel-fig8")
    s = r.signals
    # the identified model follows the measurement (Fig. 8) within the noise
    assert np.sqrt(np.mean((s["theta"] - s["theta_sim"]) ** 2)) < 5 * pi.NOISE_STD
