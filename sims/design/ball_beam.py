"""Designs of lecture ch. 9: the ball & beam by pole placement, methods (1) and (2).

The beam drive, compensated to ``θ/u_0 = 1/s`` (9.5), is made ``G_2 = θ/v = 1/(Ts + 1)²``
(9.6) by an IP loop (fig. 9.5: ``u_0 = u_1 − (2/T)θ``, ``u̇_1 = (v − θ)/T²``); the ball is
``G_1 = r/θ = M_0 g/s²`` (9.4). Method (1) feeds back ``x = [r, ṙ, θ, u_1]`` (9.8) with
``A, B, C`` of (9.9), (9.10), ``v = −F(x − x_e)`` (9.11), (9.13), placing ``{−1/T, −1/T,
−μ, −μ}`` (9.12): the drive's own poles kept, the ball's double integrator moved to
``−μ``. ``ṙ`` comes from the observer (9.23) of the ball subsystem (9.22); ``θ`` and ``u_1``
are measured or the controller's own. Under ``|v| ≤ θ_max`` the compensated drive keeps
``|θ| ≤ θ_max`` from rest (9.7).

Method (2) (ch. 9.2 (2), fig. 9.7) makes the drive ``θ/v = 1/s²`` (``u_0 = θ̇ = ∫v``) and
tracks a ``C⁴`` reference ``r_f``: ``x = [r, ṙ, M_0gθ, M_0gθ̇]`` (9.14), ``A, B, C`` of
(9.15), (9.16), ``v = (r_f⁽⁴⁾ − F(x − x_d))/(M_0 g)`` (9.17) with ``x_d = [r_f, ṙ_f, r̈_f,
r_f⁽³⁾]`` (9.18), so that ``ė = (A − BF)e`` (9.21). The same poles for both (ch. 9.3).
The lecture's own ``r_f`` (fig. 9.10) is not ``C⁴`` (its slope jumps where the rate limit
starts and ends); :func:`reference_smoother` makes it so.
"""

from __future__ import annotations

import numpy as np

from ..plants.ball_beam import M0, G
from .calibration import fit_polynomial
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


def placed_poles(T: float, mu: float) -> tuple[complex, ...]:
    """``{−1/T, −1/T, −μ, −μ}`` (9.12), both methods (ch. 9.3); ``{−5, −5, −2.5, −2.5}`` at
    ``T = 0.2``, ``μ = 2.5``."""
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


#: ASSUMED: the time constant of the filter that makes fig. 9.10's r_f four times
#: differentiable for method (2) (the lecture does not say how its r_f was made C⁴)
T_SMOOTH = 0.2


def method2_model(M_0: float = M0, g: float = G
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``A, B, C`` of (9.15), (9.16) for ``x = [r, ṙ, M_0gθ, M_0gθ̇]`` (9.14), the drive
    compensated to ``θ̈ = v`` (fig. 9.7): a chain of four integrators."""
    A = np.diag([1.0, 1.0, 1.0], k=1)  # r̈ = M_0gθ (9.3), d/dt M_0gθ̇ = M_0g v
    B = np.array([[0.0], [0.0], [0.0], [M_0 * g]])
    C = np.array([[1.0, 0.0, 0.0, 0.0]])
    return A, B, C


def method2_state_feedback(poles, observer_poles, M_0: float = M0, g: float = G) -> Design:
    """``F`` of (9.17) placing ``poles`` as the eigenvalues of the error dynamics, ``K`` of
    (9.23) placing ``observer_poles``.

    The lecture's (9.21) ``ė = (A − BF)e`` drops a factor: (9.19) minus (9.20) with its own
    ``B = [0, 0, 0, M_0g]'`` (9.15) (which (9.20) needs, ``ẋ_{d4} = r_f⁽⁴⁾``) is
    ``ė = (A − B F/(M_0g))e``. So ``F`` places the poles of ``A − B_1 F``, ``B_1 = B/(M_0g)
    = [0, 0, 0, 1]'``; placed for ``(A, B)`` the loop would be unstable at the lecture's
    poles.

    Gains: ``F`` (4 entries, on ``x − x_d`` of (9.14), (9.18)), ``K`` (2 entries).

    Raises
    ------
    DesignError
        Wrong number of poles or poles not closed under conjugation.
    """
    A, B, _C = method2_model(M_0, g)
    A_b, _B_b, C_b = ball_subsystem(M_0, g)
    F = ackermann(A, B / (M_0 * g), poles)  # (9.21) as (9.19) − (9.20) gives it
    K = observer_gain(A_b, C_b, observer_poles)  # (9.23)
    return Design(
        gains={"F": F[0], "K": K[:, 0]},
        closed_loop_poles=tuple(complex(p) for p in poles),
        extra={"M0": M_0, "observer_poles": [complex(p) for p in observer_poles],
               "A": A, "B": B[:, 0]},
    )


def reference_smoother(T_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """``r_f = w/(T_s s + 1)⁴`` with its derivatives as the state: ``ż = A z + B w``,
    ``z = [r_f, ṙ_f, r̈_f, r_f⁽³⁾]`` = ``x_d`` (9.18), ``r_f⁽⁴⁾ = c z + d w`` (9.17).

    ``w`` (fig. 9.10's rate-limited lag) is continuous, so ``r_f⁽⁴⁾`` is too: ``r_f`` is
    ``C⁴`` as method (2) needs (ch. 9.2 (2)); ``r_f(0) = 0``, DC gain 1.

    Returns
    -------
    A, B, c : ndarray
        Controllable form of ``1/(T_s s + 1)⁴`` and the row of ``r_f⁽⁴⁾``.
    d : float
        ``1/T_s⁴``.
    """
    # (T_s s + 1)⁴ = T_s⁴ s⁴ + 4T_s³ s³ + 6T_s² s² + 4T_s s + 1
    coeffs = np.array([1.0, 4.0 * T_s, 6.0 * T_s**2, 4.0 * T_s**3]) / T_s**4
    c = -coeffs.reshape(1, 4)
    A = np.vstack([np.diag([1.0, 1.0, 1.0], k=1)[:3], c])
    B = np.array([[0.0], [0.0], [0.0], [1.0 / T_s**4]])
    return A, B, c, 1.0 / T_s**4


#: Table 9.1: ball position [mm] (from one end of the board that carries the beam) and the
#: laser sensor's voltage data (× 3.3/1024 → V), Hokuyo LX2-257AG (example 9.2)
TABLE_9_1_POSITION_MM = (447.5, 348.0, 247.5, 147.0, 47.5, -53.5, -152.0, -203.0)
TABLE_9_1_DATA = (1012.3, 880.6, 729.0, 571.0, 429.1, 292.3, 144.0, 68.0)
CALIBRATION_ORDER = 4  # (9.29)
CALIBRATION_MAX_ORDER = 7  # m − 1 for the 8 points of table 9.1


def laser_calibration(order: int = CALIBRATION_ORDER, curve_points: int = 81) -> Design:
    """The calibration curve of example 9.2: the least-squares polynomial (9.30)–(9.38) of
    ``order`` through table 9.1 with ``x`` = data/1000 and ``y`` = position in m; order 4
    is (9.29).

    Gains: ``a0`` … ``a<order>`` (ascending powers). Extra: ``calibration_coefficients``,
    ``max_fit_error`` [m], ``calibration_curve`` (``x``, ``y`` of the table, ``x_fit``,
    ``y_fit`` of the polynomial over the table's range).

    Raises
    ------
    ValueError
        ``order`` not below the 8 points of the table.
    """
    x = np.asarray(TABLE_9_1_DATA) / 1000.0
    y = np.asarray(TABLE_9_1_POSITION_MM) / 1000.0
    fit = fit_polynomial(x, y, order)
    x_fit = np.linspace(float(x.min()), float(x.max()), curve_points)
    return Design(
        gains={f"a{k}": c for k, c in enumerate(fit.coefficients)},
        extra={"calibration_coefficients": list(fit.coefficients),
               "max_fit_error": fit.max_error,
               "calibration_curve": {"x": x.tolist(), "y": y.tolist(),
                                     "x_fit": x_fit.tolist(),
                                     "y_fit": np.asarray(fit(x_fit)).tolist()}},
    )
