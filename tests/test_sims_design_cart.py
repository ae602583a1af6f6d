"""Cart designs of :mod:`sims.design.cart` (ch. 4, 5) against the lecture's closed forms,
evaluated through python-control rather than the design's own arithmetic."""

from __future__ import annotations

import control
import numpy as np
import pytest

from sims.design import cart

T_VALUES = [0.05, 0.3, 0.5, 1.0, 2.7]  # 0.5 s: figs. 5.4, 5.6, 5.8; the others are not
S_POINTS = np.array([0.0, 0.4j, 1.0 + 2.0j, -0.3 + 0.1j, 7.0j])


def _tf(d: dict) -> control.TransferFunction:
    return control.tf(d["num"], d["den"])


def _values(d: dict, s: np.ndarray) -> np.ndarray:
    sys = _tf(d)
    return np.array([complex(sys(x)) for x in s])


def _sorted(p) -> np.ndarray:
    return np.sort_complex(np.asarray(p, complex))


@pytest.mark.parametrize("T", T_VALUES)
def test_p_control_closed_loop_is_5_3(T: float) -> None:
    """(5.3), (5.4): ``y/r_f = 1/(Ts + 1)``, pole ``-1/T``, unit DC gain."""
    d = cart.p_control(T)
    tf = d.extra["transfer_function"]
    assert _values(tf, S_POINTS) == pytest.approx(1.0 / (T * S_POINTS + 1.0), rel=1e-12)
    assert control.poles(_tf(tf)) == pytest.approx([-1.0 / T])
    assert control.dcgain(_tf(tf)) == pytest.approx(1.0)
    assert d.closed_loop_poles == pytest.approx((complex(-1.0 / T),))
    assert d.gains["F_1"] * T == pytest.approx(1.0)


@pytest.mark.parametrize("T", T_VALUES)
def test_pi_control_closed_loop_is_5_12(T: float) -> None:
    """(5.9)–(5.12): ``y/r_f = (2Ts + 1)/(Ts + 1)²``, double pole ``-1/T``, zero ``-1/(2T)``."""
    d = cart.pi_control(T)
    tf = d.extra["transfer_function"]
    ref = (2 * T * S_POINTS + 1.0) / (T * S_POINTS + 1.0) ** 2
    assert _values(tf, S_POINTS) == pytest.approx(ref, rel=1e-12)
    # a double root: the solver's answer is exact only to about sqrt(eps)
    assert _sorted(d.closed_loop_poles) == pytest.approx([-1 / T, -1 / T], abs=1e-6 / T)
    assert np.array(d.extra["zeros"]) == pytest.approx(np.array([[-1 / (2 * T), 0.0]]))
    assert control.zeros(_tf(tf)) == pytest.approx([-1 / (2 * T)])


@pytest.mark.parametrize("T", T_VALUES)
def test_ip_control_closed_loop_is_5_16(T: float) -> None:
    """(5.14)–(5.16): ``y/r_f = 1/(Ts + 1)²``, no zero."""
    d = cart.ip_control(T)
    tf = d.extra["transfer_function"]
    assert _values(tf, S_POINTS) == pytest.approx(1.0 / (T * S_POINTS + 1.0) ** 2, rel=1e-12)
    assert _sorted(d.closed_loop_poles) == pytest.approx([-1 / T, -1 / T], abs=1e-6 / T)


@pytest.mark.parametrize("T,T_f", [(0.5, 0.1), (0.5, 0.5), (2.0, 0.05), (0.1, 3.0)])
def test_imc_p_loop_is_c0_times_the_closed_p_loop(T: float, T_f: float) -> None:
    """(5.22)–(5.24): near equilibrium ``C_0 P̄ = 1/((T_f s + 1)(T s + 1))``: poles
    ``-1/T_f`` and ``-1/T`` and ``C_0(0) P̄(0) = 1``."""
    d = cart.imc_p_loop(T, T_f)
    tf = d.extra["transfer_function"]
    ref = 1.0 / ((T_f * S_POINTS + 1.0) * (T * S_POINTS + 1.0))
    assert _values(tf, S_POINTS) == pytest.approx(ref, rel=1e-12)
    assert control.dcgain(_tf(tf)) == pytest.approx(1.0)
    assert _sorted(control.poles(_tf(tf))) == pytest.approx(_sorted([-1 / T_f, -1 / T]))
    assert _sorted(d.closed_loop_poles) == pytest.approx(_sorted([-1 / T_f, -1 / T]))


@pytest.mark.parametrize("omega_b,T_1,T_2,k", [(35 * 0.083, 3.0, 0.05, 0.083),
                                               (10.0, 1.0, 0.01, 0.2), (2.0, 5.0, 0.2, 1.3)])
def test_pi_lpf_open_loop_gain_is_the_python_control_magnitude(omega_b: float, T_1: float,
                                                               T_2: float, k: float) -> None:
    """fig. 4.16: ``|F_v(jω) k/(jω)|`` with (4.22), ``K_p k = ω_b`` (4.23)."""
    K_p = cart.pi_lpf_compensator(omega_b, T_1, T_2, k).gains["K_p"]
    assert K_p * k == pytest.approx(omega_b)
    s = control.tf("s")
    loop = K_p * (T_1 * s + 1) / (T_1 * s) / (T_2 * s + 1) * k / s
    omega = np.logspace(-2, 3, 60)
    ref = np.abs(np.array([complex(loop(1j * w)) for w in omega]))
    assert cart.pi_lpf_open_loop_gain(omega, K_p, T_1, T_2, k) == pytest.approx(ref, rel=1e-12)
    # between 1/T_1 and 1/T_2 the loop crosses 0 dB near ω_b (4.23)
    if 10 / T_1 < omega_b < 0.1 / T_2:
        g = cart.pi_lpf_open_loop_gain(np.array([omega_b]), K_p, T_1, T_2, k)[0]
        assert g == pytest.approx(1.0, rel=0.02)


def test_velocity_feedback_gain_compensation() -> None:  # (4.15), (4.16)
    d = cart.velocity_feedback(35.0, 0.083)
    assert d.gains["K_a"] == pytest.approx(35 * 0.083 / (1 + 35 * 0.083))
    assert d.gains["omega_b"] == pytest.approx(35 * 0.083)
