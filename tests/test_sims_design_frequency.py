"""Bode/Nyquist data of :mod:`sims.design.frequency` (figs. 3.5, 6.9, (3.18)) against phases
derived by hand: ``arg L(jω)`` as a sum of arctangents, continuous in ω.

The branch of the unwrapped phase: with ``n_0`` integrators the phase at the first
frequency lies in ``[-90 n_0 - 180, -90 n_0 + 180)`` (an integrator chain starts at
``-90 n_0``); without one it is ``arg L(jω_0)`` in ``(-180, 180]``. From there it is
continuous.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from sims.design.frequency import bode_nyquist, margins, polyval_tf
from sims.design.simc import pi_fopdt_open_loop

W = np.logspace(-3, 2, 500)


def _deg(x: np.ndarray) -> np.ndarray:
    return np.degrees(x)


def _check(num: list[float], den: list[float], omega: np.ndarray, ref: np.ndarray) -> None:
    out = bode_nyquist(num, den, omega)
    assert out["phase_deg"] == pytest.approx(ref, abs=1e-9)
    g = np.polyval(num, 1j * omega) / np.polyval(den, 1j * omega)
    assert out["magnitude_db"] == pytest.approx(20 * np.log10(np.abs(g)), abs=1e-9)
    assert out["re"] == pytest.approx(g.real, rel=1e-12, abs=1e-300)
    assert out["im"] == pytest.approx(g.imag, rel=1e-12, abs=1e-300)


def test_default_grid() -> None:
    """Without ``omega``: 500 log-spaced points from 10⁻³ to 10² rad/s (fig. 6.9)."""
    out = bode_nyquist([1.0], [1.0, 0.0])
    w = np.array(out["omega"])
    assert len(w) == 500
    assert w[0] == pytest.approx(1e-3, rel=1e-12)
    assert w[-1] == pytest.approx(1e2, rel=1e-12)
    ratios = w[1:] / w[:-1]
    assert ratios == pytest.approx(np.full(499, 10 ** (5 / 499)), rel=1e-12)


# ------------------------------------------------------------------ no integrator


@pytest.mark.parametrize("T", [0.3, 2.2, 50.0])
def test_first_order_lag(T: float) -> None:
    """``1/(Ts + 1)``: phase ``-atan(ωT)``, from the first frequency on (here ω ≥ 1)."""
    w = np.logspace(0, 3, 50)
    _check([1.0], [T, 1.0], w, -_deg(np.arctan(w * T)))


@pytest.mark.parametrize("L", [0.5, 2.065])
def test_second_order_pade_goes_past_minus_180(L: float) -> None:  # (1.12)
    """All-pass ``N(−s)/N(s)``, ``N = 1 + Ls/2 + L²s²/12``: ``-2 arg N(jω)`` reaches −360."""
    w = np.logspace(-2, 3, 300)
    num = [L**2 / 12, -L / 2, 1.0]
    den = [L**2 / 12, L / 2, 1.0]
    _check(num, den, w, -2 * _deg(np.arctan2(w * L / 2, 1 - (w * L) ** 2 / 12)))


def test_lead_lag_without_integrator_keeps_the_first_phase() -> None:
    """``-(s + 1)²/(10⁴ s + 1)``: 174° at the first frequency, then continuous past 180°."""
    w = np.array([1e-5, 10.0, 100.0])
    ref = 180.0 + 2 * _deg(np.arctan(w)) - _deg(np.arctan(1e4 * w))
    _check([-1.0, -2.0, -1.0], [1e4, 1.0], w, ref)
    assert 170 < ref[0] < 180 and ref[1] > 180


@pytest.mark.parametrize("k", [1.0, 3.0, -2.0])
def test_static_gain(k: float) -> None:
    _check([k], [1.0], W, np.full(len(W), 0.0 if k > 0 else 180.0))


# ------------------------------------------------------------- integrators


@pytest.mark.parametrize("n0", [1, 2, 3, 4, 5])
def test_integrator_chain_starts_at_minus_90_per_integrator(n0: int) -> None:
    """``1/sⁿ``: flat at ``-90 n_0`` (np.angle alone gives +180 for 1/s², +90 for 1/s³)."""
    _check([1.0], [1.0] + [0.0] * n0, W, np.full(len(W), -90.0 * n0))


@pytest.mark.parametrize("T", [0.1, 3.275, 10.0])
def test_integrator_with_lag(T: float) -> None:
    """``k/(s(Ts + 1))`` and ``k/(s²(Ts + 1))``: ``-90 n_0 − atan(ωT)``."""
    _check([0.7], [T, 1.0, 0.0], W, -90.0 - _deg(np.arctan(W * T)))
    _check([0.7], [T, 1.0, 0.0, 0.0], W, -180.0 - _deg(np.arctan(W * T)))


@pytest.mark.parametrize("n0,ref", [(1, -270.0), (2, -360.0), (3, -450.0)])
def test_negative_gain_integrators_take_the_lower_branch(n0: int, ref: float) -> None:
    """``-1/sⁿ`` lies exactly 180° from ``-90 n_0``: the half-open branch gives
    ``-90 n_0 - 180``."""
    _check([-1.0], [1.0] + [0.0] * n0, W, np.full(len(W), ref))


@pytest.mark.parametrize("T", [2.0, 10.0])
def test_negative_integrator_with_lag_just_inside_the_branch(T: float) -> None:
    """``-1/(s(Ts + 1))`` starts at 90° − atan(10⁻³ T), less than 1° inside the branch
    ``[-270, 90)``: it stays at ``90 − atan(ωT)``."""
    ref = 90.0 - _deg(np.arctan(W * T))
    assert 89.0 < ref[0] < 90.0
    _check([-1.0], [T, 1.0, 0.0], W, ref)


def test_branch_is_chosen_at_the_first_frequency() -> None:
    """``-(s + 1)²/(s(10⁴ s + 1))`` on a coarse grid: 84° at ω₀ (in the branch), 169° at ω₁
    (which would be outside it): the phase keeps the branch of ω₀."""
    w = np.array([1e-5, 10.0, 100.0])
    ref = 90.0 + 2 * _deg(np.arctan(w)) - _deg(np.arctan(1e4 * w))
    assert ref[0] + 90 < 180 < ref[1] + 90
    _check([-1.0, -2.0, -1.0], [1e4, 1.0, 0.0], w, ref)


@pytest.mark.parametrize("K_P,T_I,k,T,L", [(1.5, 3.275, 0.983, 3.275, 2.065),
                                           (0.8, 2.0, 2.0, 5.0, 0.4)])
def test_pi_fopdt_open_loop_phase(K_P: float, T_I: float, k: float, T: float,
                                  L: float) -> None:  # (3.10), (1.11), fig. 3.5
    """PI × ``k/(Ts + 1)`` × 1st-order Padé: ``-90 + atan(ωT_I) − atan(ωT) − 2 atan(ωL/2)``."""
    num, den = pi_fopdt_open_loop(K_P, T_I, k, T, L)
    ref = (-90.0 + _deg(np.arctan(W * T_I)) - _deg(np.arctan(W * T))
           - 2 * _deg(np.arctan(W * L / 2)))
    _check(num, den, W, ref)


def test_margins_of_a_known_loop() -> None:  # (3.18)
    """``4/(s(s + 1)²)``: phase −90° − 2·45° = −180° at ω = 1, where |L| = 4/2 → G_M = 1/2."""
    m = margins([4.0], [1.0, 2.0, 1.0, 0.0])
    assert m["w_phase_crossover"] == pytest.approx(1.0, rel=1e-6)
    assert m["gain_margin"] == pytest.approx(0.5, rel=1e-6)  # |L(j1)| = 4/2 = 2
    assert abs(polyval_tf([4.0], [1.0, 2.0, 1.0, 0.0], np.array([1j]))[0]) == \
        pytest.approx(2.0)
    assert math.isfinite(m["phase_margin_deg"])


def _control_margins(num: list[float], den: list[float]) -> dict[str, float]:
    import control

    gm, pm, _sm, w_pc, w_gc, _ = control.stability_margins(control.tf(num, den))
    return {"gain_margin": float(gm), "phase_margin_deg": float(pm),
            "w_gain_crossover": float(w_gc), "w_phase_crossover": float(w_pc)}


def _same_margins(got: dict[str, float], want: dict[str, float]) -> None:
    assert got.keys() == want.keys()
    for key, value in want.items():
        if math.isnan(value) or math.isinf(value):
            assert got[key] == value or (math.isnan(got[key]) and math.isnan(value)), key
        else:
            assert got[key] == pytest.approx(value, rel=1e-9, abs=1e-12), key


def _random_loop(rng: np.random.Generator) -> tuple[list[float], list[float]]:
    from sims.design.frequency import series
    from sims.plants.delay import pade_tf

    k, T, L = rng.uniform(0.1, 10), rng.uniform(0.1, 100), rng.uniform(0.01, 20)
    parts = [([k], [T, 1.0]) if rng.random() < 0.7 else ([k], [1.0, 0.0])]
    if rng.random() < 0.8:
        K_P, T_I = rng.uniform(0.05, 20), rng.uniform(0.1, 100)
        parts.append(([K_P * T_I, K_P], [T_I, 0.0]))  # PI (3.10)
    if rng.random() < 0.8:
        parts.append(pade_tf(L, int(rng.integers(1, 3))))
    if rng.random() < 0.3:
        parts.append(([1.0], [rng.uniform(0.01, 5), 1.0]))
    return series(*parts)


@pytest.mark.parametrize("seed", range(60))
def test_margins_are_python_controls(seed: int) -> None:
    """The polynomial method without python-control's objects gives its margins exactly."""
    num, den = _random_loop(np.random.default_rng(seed))
    _same_margins(margins(num, den), _control_margins(num, den))


@pytest.mark.parametrize("loop", [([4.0], [1.0, 2.0, 1.0, 0.0]),  # G_M = 1/2 at ω = 1
                                  ([0.5], [1.0, 1.0]),  # |L| < 1: no gain crossover
                                  ([2.0], [1.0, 1.0]),  # phase never reaches −180°
                                  ([1.0], [1.0, 0.0, 0.0]),  # double integrator: PM = 0
                                  ([0.0, 0.0, 3.0], [0.0, 1.0, 2.0, 0.0]),  # leading zeros
                                  # two phase crossovers, G_M 0.0004 (at ω = 0) and 0.906:
                                  # the one closest to 1 in log
                                  ([48.6, 190.5, -53.8], [1.0, 3.66, 2.2, 0.386, 0.0204]),
                                  # two gain crossovers, P_M −97.7° and 90.3°: the smaller
                                  ([10.0, 30.1, -6.09], [1.0, 8.4, 27.3, 42.8, 32.2, 9.3]),
                                  # a zero on the axis (L(j2) = 0: G_M ∞) and a crossover
                                  ([3.0, 0.0, 12.0], [1.0, 3.0, 3.0, 1.0, 0.0]),
                                  # the only phase crossover is L(j0) = 0: no gain margin
                                  ([1.0, 0.0], [1.0, 1.0]),
                                  ([-2.0], [1.0, 1.0]),  # L(0) = −2: crossover at ω = 0
                                  ([1.0], [1.0, 1.0])])  # |L(0)| = 1 is no gain crossover
def test_margins_of_edge_loops_are_python_controls(loop) -> None:
    num, den = loop
    _same_margins(margins(num, den), _control_margins(num, den))
