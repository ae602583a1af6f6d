"""Designs of lecture ch. 9: the ball & beam by pole placement.

The beam drive, compensated to ``θ/u_0 = 1/s`` (9.5), is made ``G_2 = θ/v = 1/(Ts + 1)²``
(9.6) by an IP loop (fig. 9.5: ``u_0 = u_1 − (2/T)θ``, ``u̇_1 = (v − θ)/T²``); the ball is
``G_1 = r/θ = M_0 g/s²`` (9.4). Method (1) feeds back ``x = [r, ṙ, θ, u_1]`` (9.8) with
``A, B, C`` of (9.9), (9.10), ``v = −F(x − x_e)`` (9.11), (9.13), placing ``{−1/T, −1/T,
−μ, −μ}`` (9.12): the drive's own poles kept, the ball's double integrator moved to
``−μ``. ``ṙ`` comes from the observer (9.23) of the ball subsystem (9.22); ``θ`` and ``u_1``
are measured or the controller's own. Under ``|v| ≤ θ_max`` the compensated drive keeps
``|θ| ≤ θ_max`` from rest (9.7).
"""

from __future__ import annotations

import numpy as np

from ..plants.ball_beam import M0, G
from .result import Design
from .state_feedback import ackermann, observer_gain

T_DRIVE = 0.2  # s, the compensated drive's time constant (ch. 9.3)
MU = 2.5  # the ball's placed double pole −μ (ch. 9.3)
OBSERVER_POLE = -8.0  # eig(A_b − K C_b) = {−8, −8} (ch. 9.3)
V_MAX = 0.05  # |v| ≤ 0.05 ⇒ |θ| ≤ 0.05 rad (ch. 9.3, (9.7))


def method1_model(T: float, M_0: float = M0, g: float = G
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``A, B, C`` of (9.9), (9.10) for the state ``x = [r, ṙ, θ, u_1]`` (9.8)."""
    A = np.array([[0.0, 1.0, 0.0, 0.0],
                  [0.0, 0.0, M_0 * g, 0.0],  # r̈ = M_0 g θ (9.3)
                  [0.0, 0.0, -2.0 / T, 1.0],  # θ̇ = u_1 − (2/T)θ (fig. 9.5)
                  [0.0, 0.0, -1.0 / T**2, 0.0]])  # u̇_1 = (v − θ)/T²
    B = np.array([[0.0], [0.0], [0.0], [1.0 / T**2]])
    C = np.array([[1.0, 0.0, 0.0, 0.0]])
    return A, B, C


def ball_subsystem(M_0: float = M0, g: float = G
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``A_b, B_b, C_b`` of (9.22): input ``θ``, state ``x_b = [r, ṙ]``, output ``r``."""
    return (np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [M_0 * g]]),
            np.array([[1.0, 0.0]]))


def method1_poles(T: float, mu: float) -> tuple[complex, ...]:
    """``{−1/T, −1/T, −μ, −μ}`` (9.12); ``{−5, −5, −2.5, −2.5}`` at ``T = 0.2``, ``μ = 2.5``."""
    return (complex(-1.0 / T), complex(-1.0 / T), complex(-mu), complex(-mu))


def observer_gain_double_pole(mu_1: float, M_0: float = M0, g: float = G) -> np.ndarray:
    """``K`` of (9.23) placing ``eig(A_b − K C_b) = {−μ_1, −μ_1}``: ``[2μ_1, μ_1²]``
    (exercise 9.3), by the general observer design (``K`` does not depend on ``B_b``)."""
    A_b, _B_b, C_b = ball_subsystem(M_0, g)
    return observer_gain(A_b, C_b, (complex(-mu_1), complex(-mu_1)))[:, 0]


def method1_state_feedback(T: float, poles, observer_poles, M_0: float = M0,
                           g: float = G) -> Design:
    """``F`` of (9.11) placing ``poles`` for (9.9), ``K`` of (9.23) placing
    ``observer_poles``.

    Gains: ``F`` (4 entries, ``v = −F(x − x_e)``), ``K`` (2 entries).

    Raises
    ------
    DesignError
        Wrong number of poles or poles not closed under conjugation.
    """
    A, B, _C = method1_model(T, M_0, g)
    A_b, _B_b, C_b = ball_subsystem(M_0, g)
    F = ackermann(A, B, poles)  # (9.11), (9.12)
    K = observer_gain(A_b, C_b, observer_poles)  # (9.23)
    return Design(
        gains={"F": F[0], "K": K[:, 0]},
        closed_loop_poles=tuple(complex(p) for p in poles),
        extra={"T": T, "M0": M_0, "observer_poles": [complex(p) for p in observer_poles],
               "A": A, "B": B[:, 0]},
    )
