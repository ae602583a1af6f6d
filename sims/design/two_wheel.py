"""Designs of lecture ch. 16: the two-wheeled inverted pendulum.

The wheel loop of fig. 16.3 makes the wheels ``G_2 = 1/(Ts + 1)`` (16.18); with
``q = r + L_1θ`` (16.14) the pendulum is ``G_1 = −ω_n²/(s² − ω_n²)`` (16.17), ``ω_n² =
g/L_0`` (16.16): the cart–pendulum's form, so ch. 7–8's designs apply. State ``x = [q, q̇,
r]`` (16.19), ``A, B, C`` (16.20), (16.21). Two controllers: the IMC structure around the
state feedback placing ``{−1/T, −ω_n, −ε}`` (16.22)–(16.26), and the IP type placing
``{−1/T, −ω_n, −ε, p_1}`` (16.27)–(16.29) with ``C_0`` (16.26) as a prefilter.

The apparatus' data (ch. 16.3) give ``L_0 = 0.3041`` m by (16.12); the lecture prints
0.305 and ``ω_n = 5.67`` rad/s from the rounded value (the data give 5.680). The product
computes from the data.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .result import Design
from .state_feedback import ackermann, closed_loop_dc_gain, observer_gain

G = 9.81  # m/s², ch. 16.3


@dataclass(frozen=True)
class TwoWheelParams:
    """The apparatus of fig. 16.2 (ch. 16.3): masses, lengths, inertias."""

    m: float = 0.770  # kg, pendulum body
    M: float = 0.181  # kg, wheels
    L: float = 0.099  # m, axle to the body's centre of mass
    R: float = 0.028  # m, wheel radius
    I: float = 0.0135  # kg m², body about the axle  # noqa: E741 - the lecture's symbol
    J: float = 1.77e-5  # kg m², wheels
    g: float = G


#: the lecture's apparatus
APPARATUS = TwoWheelParams()


def length_L0(p: TwoWheelParams) -> float:
    """``L_0 = L + I/(mL) + R`` (16.12)."""
    return p.L + p.I / (p.m * p.L) + p.R


def length_L1(p: TwoWheelParams) -> float:
    """``L_1 = (1 + I/(mL²) + R/L)(1/L + ((M + m)R² + J)/(mL²R))⁻¹`` (16.13)."""
    return ((1.0 + p.I / (p.m * p.L**2) + p.R / p.L)
            / (1.0 / p.L + ((p.M + p.m) * p.R**2 + p.J) / (p.m * p.L**2 * p.R)))


def natural_frequency(p: TwoWheelParams) -> float:
    """``ω_n = √(g/L_0)`` (16.16)."""
    return math.sqrt(p.g / length_L0(p))


def model(omega_n: float, T: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``A, B, C`` of (16.20), (16.21) for ``x = [q, q̇, r]`` (16.19)."""
    A = np.array([[0.0, 1.0, 0.0],
                  [omega_n**2, 0.0, -omega_n**2],  # q̈ = ω_n²(q − r) (16.15)
                  [0.0, 0.0, -1.0 / T]])  # ṙ = (v − r)/T (16.18)
    B = np.array([[0.0], [0.0], [1.0 / T]])
    C = np.array([[1.0, 0.0, 0.0]])
    return A, B, C


def augmented_model(omega_n: float, T: float) -> tuple[np.ndarray, np.ndarray]:
    """``A_a, B_a`` of the IP type: ``[x; x_i]`` with ``ẋ_i = r_f − q`` (16.27)."""
    A, B, C = model(omega_n, T)
    return (np.block([[A, np.zeros((3, 1))], [-C, np.zeros((1, 1))]]),
            np.vstack([B, [[0.0]]]))


def imc_poles(omega_n: float, T: float, epsilon: float) -> tuple[complex, ...]:
    """``{−1/T, −ω_n, −ε}`` (16.22)."""
    return (complex(-1.0 / T), complex(-omega_n), complex(-epsilon))


def ip_poles(omega_n: float, T: float, epsilon: float, p_1: float) -> tuple[complex, ...]:
    """``{−1/T, −ω_n, −ε, p_1}`` (16.29)."""
    return imc_poles(omega_n, T, epsilon) + (complex(p_1),)


def imc_filter(epsilon: float, T_f: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``C_0 = ((1/ε)s + 1)/(T_f s + 1)²`` (16.26) as ``A, B, C`` (controllable form):
    its zero at ``−ε`` cancels the slow pole ``−ε`` of ``P`` (16.25); ``C_0(0) = 1``."""
    A = np.array([[0.0, 1.0], [-1.0 / T_f**2, -2.0 / T_f]])
    B = np.array([[0.0], [1.0 / T_f**2]])
    C = np.array([[1.0, 1.0 / epsilon]])
    return A, B, C


#: k_0 the lecture's experiment identified (ch. 16.3: "k_0 = −3.5 と同定した")
K0_IDENTIFIED = -3.5


def wheel_gain_for_k0(k0: float, omega_n: float, T: float, poles) -> float:
    """The wheel loop gain ``κ`` (``r/v = κ/(Ts + 1)``) under which (16.24) on the real
    plant gives ``k0`` for the ``F`` designed on the model: a model error that explains an
    identified ``k_0`` (the lecture: "k_0 は ... モデル誤差の影響を受けやすい")."""
    from scipy.optimize import brentq

    A, B, C = model(omega_n, T)
    F = ackermann(A, B, poles)

    def miss(kappa: float) -> float:
        return closed_loop_dc_gain(A, kappa * B, C, F) - k0

    return float(brentq(miss, 1.0, 1.5) if k0 > closed_loop_dc_gain(A, B, C, F)
                 else brentq(miss, 0.85, 1.0))


def _observer(omega_n: float, observer_poles) -> np.ndarray:
    """``K`` of the ``G_1`` subsystem's observer (ch. 16.2, as (7.30))."""
    A_u = np.array([[0.0, 1.0], [omega_n**2, 0.0]])
    C_u = np.array([[1.0, 0.0]])
    return observer_gain(A_u, C_u, observer_poles)


def imc_state_feedback(omega_n: float, T: float, poles, observer_poles, epsilon: float,
                       T_f: float, params: TwoWheelParams = APPARATUS) -> Design:
    """``F`` placing ``poles`` (16.22), ``k_0`` (16.24), ``K``, the model ``P_M`` (16.25).

    Gains: ``F`` (1 × 3), ``k0 = −C(A − BF)⁻¹B`` (16.24) (``v = −Fx + r_f/k_0`` (16.23)),
    ``K`` (2 × 1); extra: ``P_M_dc`` = ``P_M(0)`` (1 by construction), ``C0_dc`` (16.26).

    Raises
    ------
    DesignError
        Wrong number of poles, not conjugate-closed, or a pole at 0 (no ``k_0``).
    """
    A, B, C = model(omega_n, T)
    F = ackermann(A, B, poles)  # (16.22)
    k0 = closed_loop_dc_gain(A, B, C, F)  # (16.24): −C(A − BF)⁻¹B
    A_M, B_M = A - B @ F, B / k0
    P_M_dc = float((C @ np.linalg.solve(-A_M, B_M))[0, 0])
    A0, B0, C0 = imc_filter(epsilon, T_f)
    C0_dc = float((C0 @ np.linalg.solve(-A0, B0))[0, 0])
    return Design(
        gains={"F": F[0], "k0": k0, "K": _observer(omega_n, observer_poles)[:, 0]},
        closed_loop_poles=tuple(complex(p) for p in poles),
        extra=_extra(omega_n, T, params, observer_poles, A, B,
                     {"P_M_dc": P_M_dc, "C0_dc": C0_dc}),
    )


def ip_state_feedback(omega_n: float, T: float, poles, observer_poles, epsilon: float,
                      params: TwoWheelParams = APPARATUS) -> Design:
    """``F``, ``F_i`` of (16.28) placing the four ``poles`` (16.29) of ``A_a − B_a F_a``.

    Raises
    ------
    DesignError
        Wrong number of poles or not conjugate-closed.
    """
    A, B, _C = model(omega_n, T)
    A_a, B_a = augmented_model(omega_n, T)
    F_a = ackermann(A_a, B_a, poles)  # (16.28), (16.29)
    return Design(
        gains={"F_a": F_a[0], "F": F_a[0, :3], "F_i": float(F_a[0, 3]),
               "K": _observer(omega_n, observer_poles)[:, 0]},
        closed_loop_poles=tuple(complex(p) for p in poles),
        extra=_extra(omega_n, T, params, observer_poles, A, B, {}),
    )


def _extra(omega_n: float, T: float, params: TwoWheelParams, observer_poles, A, B,
           more: dict) -> dict:
    return {"omega_n": omega_n, "T": T, "L0": length_L0(params), "L1": length_L1(params),
            "observer_poles": [complex(p) for p in observer_poles],
            "A": A, "B": B[:, 0], **more}
