"""Designs of lecture ch. 4–5: velocity feedback, P/PI/IP pole placement, IMC."""

from __future__ import annotations

import numpy as np

from ..plants.cart import velocity_loop_gain
from .result import Design, tf_dict


def velocity_feedback(F_v: float, k: float) -> Design:
    """Velocity feedback + gain compensation of fig. 4.11.

    ``K_a = F_v k/(1 + F_v k)`` (4.15), ``v_1 = v_0/K_a`` (4.16), bandwidth
    ``ω_b = F_v k`` (text under (4.14)).

    Examples
    --------
    >>> round(velocity_feedback(35, 0.083).gains["K_a"], 3)
    0.744
    """
    K_a = velocity_loop_gain(F_v, k)
    return Design(gains={"K_a": K_a, "F_v": F_v, "k": k, "omega_b": F_v * k})


def p_control(T: float) -> Design:
    """P control (5.2): ``F_1 = 1/T`` (5.4) puts the pole of (5.3) at ``-1/T``."""
    F_1 = 1.0 / T
    return Design(gains={"F_1": F_1, "T": T}, closed_loop_poles=(complex(-F_1),),
                  extra={"transfer_function": tf_dict([F_1], [1.0, F_1])})


def pi_control(T: float) -> Design:
    """PI control (5.8) with poles ``{-1/T, -1/T}``: ``F_0 = 1/T²``, ``F_1 = 2/T`` (5.11).

    The closed loop (5.9)/(5.12) has the zero ``-1/(2T)`` that causes overshoot.
    """
    F_0, F_1 = 1.0 / T**2, 2.0 / T
    den = [1.0, F_1, F_0]  # (5.9)
    return Design(
        gains={"F_1": F_1, "F_0": F_0, "T": T},
        closed_loop_poles=tuple(complex(p) for p in np.roots(den)),
        extra={"zeros": [[-F_0 / F_1, 0.0]], "transfer_function": tf_dict([F_1, F_0], den)},
    )


def ip_control(T: float) -> Design:
    """IP control (5.13) with poles ``{-1/T, -1/T}`` (5.15): no zero, (5.16)."""
    F_0, F_1 = 1.0 / T**2, 2.0 / T
    den = [1.0, F_1, F_0]  # (5.14)
    return Design(
        gains={"F_1": F_1, "F_0": F_0, "T": T},
        closed_loop_poles=tuple(complex(p) for p in np.roots(den)),
        extra={"transfer_function": tf_dict([F_0], den)},
    )


def imc_p_loop(T: float, T_f: float) -> Design:
    """IMC of fig. 5.13 around the saturated P loop, ``C_0 = 1/(T_f s + 1)`` (5.24).

    Near equilibrium (no saturation) and with ``P = P_M`` the loop is
    ``C_0(s) P̄(s) = 1/((T_f s + 1)(T s + 1))``: poles ``-1/T_f`` and ``-1/T``;
    ``C(s)`` of (5.23) has a pole at 0 because ``C_0(0) P̄_M(0) = 1`` (5.22).
    """
    F_1 = 1.0 / T
    den = np.polymul([T_f, 1.0], [T, 1.0])
    return Design(
        gains={"F_1": F_1, "T": T, "T_f": T_f},
        closed_loop_poles=(complex(-1.0 / T_f), complex(-F_1)),
        extra={"transfer_function": tf_dict([1.0], list(den))},
    )


def pi_lpf_compensator(omega_b: float, T_1: float, T_2: float, k: float) -> Design:
    """PI + low-pass velocity compensator (4.22) with ``K_p k = ω_b`` (4.23)."""
    K_p = omega_b / k
    return Design(gains={"K_p": K_p, "T_1": T_1, "T_2": T_2, "omega_b": omega_b,
                         "k": k})


def pi_lpf_open_loop_gain(omega: np.ndarray, K_p: float, T_1: float, T_2: float,
                          k: float) -> np.ndarray:
    """``|F_v(jω) k/(jω)|`` for (4.22): fig. 4.16."""
    s = 1j * np.asarray(omega, float)
    F_v = K_p * (T_1 * s + 1.0) / (T_1 * s) / (T_2 * s + 1.0)
    return np.abs(F_v * k / s)
