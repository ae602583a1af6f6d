"""Designs of lecture ch. 7: the inverted pendulum on the compensated cart.

The cart is made ``G_2 = 1/(Ts + 1)²`` (7.8) by the IP loop of fig. 7.3, the pendulum is
``G_1 = −ω_n²/(s² − ω_n²)`` (7.7) from the cart position ``r`` to ``q = r + Lθ`` (7.4);
the state ``x = [q, q̇, r, u_1]`` (7.10) with ``A, B, C`` of (7.11), (7.12). The two-stage
method keeps the cart's poles ``{−1/T, −1/T}`` and moves the pendulum's ``{−ω_n, ω_n}``:
by the LQR of the pendulum subsystem (method (1), (7.14)–(7.22)) or by moving only the
unstable mode (method (2), (7.23)–(7.29)). ``q̇`` comes from the observer (7.30).

Ch. 8 adds integral action to the same loop: the IP type augments the state with
``x_i = ∫ (r_f − q) dt`` (8.2)–(8.7) and places five poles or solves the LQR (8.13); the
IMC structure (8.8)–(8.11) wraps the loop of method (1) with its own model ``P_M``.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from .result import Design
from .state_feedback import ackermann, closed_loop_dc_gain, lqr, observer_gain

G = 9.81  # m/s², ch. 7.3
OMEGA_N = 6.22  # rad/s, measured from the free oscillation (ch. 7.3)
T_CART = 0.2  # s, the compensated cart's time constant (ch. 7.3)


def pendulum_length(omega_n: float, g: float = G) -> float:
    """Equivalent length ``L = g/ω_n²`` (7.5); 0.254 m for ω_n = 6.22 rad/s (ch. 7.3)."""
    return g / omega_n**2


def cart_pendulum_model(omega_n: float, T: float
                        ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``A, B, C`` of (7.11), (7.12) for the state ``[q, q̇, r, u_1]`` (7.10)."""
    A = np.array([[0.0, 1.0, 0.0, 0.0],
                  [omega_n**2, 0.0, -omega_n**2, 0.0],  # q̈ = ω_n²(q − r) (7.6)
                  [0.0, 0.0, -2.0 / T, 1.0],  # ṙ = u_1 − (2/T) r (fig. 7.3, ex. 7.2)
                  [0.0, 0.0, -1.0 / T**2, 0.0]])  # u̇_1 = (v − r)/T²
    B = np.array([[0.0], [0.0], [0.0], [1.0 / T**2]])
    C = np.array([[1.0, 0.0, 0.0, 0.0]])
    return A, B, C


def pendulum_subsystem(omega_n: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``A_u, B_u, C_u`` of (7.16), (7.17): input ``r``, state ``x_u = [q, q̇]`` (7.15)."""
    A_u = np.array([[0.0, 1.0], [omega_n**2, 0.0]])
    B_u = np.array([[0.0], [-omega_n**2]])
    C_u = np.array([[1.0, 0.0]])
    return A_u, B_u, C_u


def subsystem_lqr_gain(omega_n: float, rho: float) -> np.ndarray:
    """``F_ρ`` of (7.18): the LQR of ``J = ∫ (ρq² + r²) dt`` (7.14) on (7.16).

    ``ρ → 0`` gives ``F_0 = −[2, 2/ω_n]`` (7.20), poles ``{−ω_n, −ω_n}`` (7.21).
    """
    s = math.sqrt(1.0 + rho)
    return -np.array([[1.0 + s, math.sqrt(2.0 + 2.0 * s) / omega_n]])  # (7.18)


def mode_transform(omega_n: float) -> np.ndarray:
    """``S_u`` of (7.23): ``z_u = S_u x_u`` diagonalizes (7.16) into (7.24)."""
    return np.array([[omega_n, 1.0], [omega_n, -1.0]]) / (2.0 * omega_n)


def method1_poles(omega_n: float, T: float) -> tuple[complex, ...]:
    """``{−1/T, −1/T, −ω_n, −ω_n}`` (7.22): the cart's poles kept, the LQR's (7.21)."""
    return (complex(-1.0 / T), complex(-1.0 / T), complex(-omega_n), complex(-omega_n))


def method2_poles(omega_n: float, T: float, epsilon: float) -> tuple[complex, ...]:
    """``{−1/T, −1/T, −ω_n, −ε}`` (7.29): only the unstable mode moved, to ``−ε``."""
    return (complex(-1.0 / T), complex(-1.0 / T), complex(-omega_n), complex(-epsilon))


def pendulum_state_feedback(omega_n: float, T: float, poles, observer_poles) -> Design:
    """``F`` of (7.13) placing ``poles``, ``K`` of (7.30) placing ``observer_poles``.

    Gains: ``F`` (1 × 4) with ``eig(A − BF) = poles``, ``K`` (2 × 1) with
    ``eig(A_u − K C_u) = observer_poles``, ``T_qv0`` = ``T_{q,v0}(0)`` (7.33) and
    ``v0_gain = 1/T_{q,v0}(0)`` so that ``v_0 = v0_gain · r_f`` (7.32).

    Raises
    ------
    DesignError
        Wrong number of poles, poles not closed under conjugation, or a pole at 0 (no
        ``v_0`` makes ``q`` reach ``r_f``).
    """
    A, B, C = cart_pendulum_model(omega_n, T)
    A_u, _B_u, C_u = pendulum_subsystem(omega_n)
    F = ackermann(A, B, poles)  # (7.13)
    K = observer_gain(A_u, C_u, observer_poles)  # (7.30)
    T_qv0 = closed_loop_dc_gain(A, B, C, F)  # (7.33)
    return Design(
        gains={"F": F[0], "K": K[:, 0], "v0_gain": 1.0 / T_qv0},  # (7.32)
        closed_loop_poles=tuple(complex(p) for p in poles),
        extra={"T_qv0": T_qv0, "omega_n": omega_n, "T": T, "L": pendulum_length(omega_n),
               "observer_poles": [complex(p) for p in observer_poles],
               "A": A, "B": B[:, 0]},
    )


def augmented_model(omega_n: float, T: float
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``A_a, B_a, B_r, C_a`` of (8.4), (8.5): the state ``x_a = [q, q̇, r, u_1, x_i]`` (8.3)
    with ``ẋ_i = r_f − q`` (8.2)."""
    A, B, C = cart_pendulum_model(omega_n, T)
    A_a = np.block([[A, np.zeros((4, 1))], [-C, np.zeros((1, 1))]])
    B_a = np.vstack([B, [[0.0]]])
    B_r = np.vstack([np.zeros((4, 1)), [[1.0]]])
    C_a = np.hstack([C, [[0.0]]])
    return A_a, B_a, B_r, C_a


def ip_type_poles(omega_n: float, T: float, epsilon: float) -> tuple[complex, ...]:
    """``{−1/T, −1/T, −ω_n, −ω_n, −ε}`` of ch. 8.3 (ε = 0.2 ω_n: −1.244)."""
    return method1_poles(omega_n, T) + (complex(-epsilon),)


def _ip_type_design(omega_n: float, T: float, F_a: np.ndarray, poles, observer_poles,
                    extra: dict) -> Design:
    A_a, B_a, _B_r, _C_a = augmented_model(omega_n, T)
    A_u, _B_u, C_u = pendulum_subsystem(omega_n)
    K = observer_gain(A_u, C_u, observer_poles)  # (7.30)
    F_a = np.asarray(F_a, float).reshape(1, 5)
    return Design(
        gains={"F_a": F_a[0], "F": F_a[0, :4], "F_i": float(F_a[0, 4]), "K": K[:, 0]},  # (8.7)
        closed_loop_poles=tuple(complex(p) for p in poles),
        extra={"omega_n": omega_n, "T": T, "L": pendulum_length(omega_n),
               "observer_poles": [complex(p) for p in observer_poles],
               "A_a": A_a, "B_a": B_a[:, 0], **extra},
    )


def ip_type_state_feedback(omega_n: float, T: float, poles, observer_poles) -> Design:
    """``F_a`` of (8.6), (8.7) placing the five ``poles`` of ``A_a − B_a F_a`` (8.4).

    Raises
    ------
    DesignError
        Wrong number of poles or poles not closed under conjugation.
    """
    A_a, B_a, _B_r, _C_a = augmented_model(omega_n, T)
    F_a = ackermann(A_a, B_a, poles)  # (8.6)
    return _ip_type_design(omega_n, T, F_a, poles, observer_poles, {})


def ip_type_lqr(omega_n: float, T: float, Q, R: float, observer_poles) -> Design:
    """``F_a`` minimizing ``J = ∫ (x_aᵀ Q x_a + R v²) dt`` on (8.4); (8.13) is
    ``Q = diag(0, 0, 0, 0, 1)``, ``R = 1``. The closed-loop poles come from the Riccati
    solution (the lecture's {−5.822 ± j0.927, −6.755, −3.808, −1.082}).

    Raises
    ------
    DesignError
        ``R ≤ 0``, ``Q`` not positive semidefinite, or no stabilizing solution (a ``Q``
        that does not see the pendulum's unstable mode: all weight on ``r`` or ``u_1``).
    """
    A_a, B_a, _B_r, _C_a = augmented_model(omega_n, T)
    F_a, _P, poles = lqr(A_a, B_a, np.diag(np.asarray(Q, float)), np.array([[float(R)]]))
    poles = sorted((complex(p) for p in poles), key=lambda p: (p.real, p.imag))
    return _ip_type_design(omega_n, T, F_a, poles, observer_poles, {
        "pole_real_parts": [p.real for p in poles],
        "pole_imag_parts_abs": [abs(p.imag) for p in poles]})


def imc_model(design: Design) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``P_M`` of (8.8), (8.9): the loop of ch. 7 from ``x_f`` to ``q`` as ``A − BF``,
    ``B · v0_gain``, ``C``; ``P_M(0) = 1`` by (7.32), so ``C̄_0(0) = 1`` (8.10) makes the
    IMC controller (8.11) integrate."""
    A, B = np.asarray(design.extra["A"]), np.asarray(design.extra["B"]).reshape(-1, 1)
    C = np.array([[1.0, 0.0, 0.0, 0.0]])
    F = np.asarray(design.gains["F"]).reshape(1, -1)
    return A - B @ F, B * design.gains["v0_gain"], C


def imc_state_feedback(omega_n: float, T: float, poles, observer_poles) -> Design:
    """The loop of ch. 7 (``poles``, ``observer_poles``) with the IMC structure of fig. 8.5
    around it: :func:`pendulum_state_feedback` plus ``P_M(0)`` (``P_M_dc``, 1 by (7.32)).

    Raises
    ------
    DesignError
        As :func:`pendulum_state_feedback`.
    """
    d = pendulum_state_feedback(omega_n, T, poles, observer_poles)
    A_M, B_M, C_M = imc_model(d)
    dc = float((C_M @ np.linalg.solve(-A_M, B_M))[0, 0])  # P_M(0), (8.10)
    return replace(d, extra={**d.extra, "P_M_dc": dc})
