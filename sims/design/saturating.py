"""Saturating control laws of lecture ch. 10: the ball & beam under ``|θ| ≤ a`` (10.1).

The drive compensated to ``1/(Ts + 1)²`` as in ch. 9 method (1) keeps ``|θ| ≤ a`` when
``|v| ≤ a`` (10.4). The transform ``z = Sx`` (10.5), (10.6) block-diagonalizes (10.2) into the
unstable ``z_u`` subsystem (10.10), (10.17) ``ż_u = [[0, 1], [0, 0]] z_u + [1, 1]' v`` and the
stable drive ``z_s`` (10.11); a law ``|v| ≤ a`` continuous in ``z_u`` that stabilizes ``z_u``
stabilizes the whole loop. Three laws, nested saturations (5.18):

- Teel (10.18): ``v = −sat(z_{u,2} + sat(z_{u,1}, a_1), a)``, ``0 < a_1 < a/2``;
- Sussmann et al. (10.19): the same form, ``0 < a_2 ≤ (2 − √3) a``;
- the maximum-speed law (10.22): ``v = −sat(f_0 z_{u,2} + sat(f_0 f_1 (z_{u,1} − z_{u,2})
  + f_1 z_{u,2}, a), a)``, ``f_0 = M_0 g a / v_max`` (10.21), ``f_1 > 0``.

Near the origin they are the linear laws (10.20) (``z_u`` poles ``{−1, −1}``) and (10.23)
(``{−f_0, −f_1}``).
"""

from __future__ import annotations

import math

import numpy as np

from ..plants.ball_beam import M0, G
from .ball_beam import ball_subsystem, method1_model
from .result import Design
from .state_feedback import DesignError, ackermann, observer_gain

A_LIMIT = 0.05  # rad, |θ| ≤ a (ch. 10.3)
OBSERVER_POLE = -5.0  # eig(A_o − K C_o) = {−5, −5} (ch. 10.3)
TEEL_MARGIN = 1e-6  # a_1 = a/2 − 10⁻⁶ (ch. 10.3)
V_MAX = 0.1  # m/s, the ball's largest speed (ch. 10.3)
F_1 = 2.0  # ch. 10.3
LAWS = ("teel", "sussmann", "max_speed")


def mode_transform(T: float, M_0: float = M0, g: float = G) -> np.ndarray:
    """``S`` of (10.6): ``z = Sx`` (10.5) with ``x = [r, ṙ, θ, u_1]``, ``z = [z_u; z_s]``."""
    M0g = M_0 * g
    return np.array([[1.0 / M0g, (1.0 + 2.0 * T) / M0g, T**2, T**2],
                     [0.0, 1.0 / M0g, 0.0, T**2],
                     [0.0, 0.0, 1.0, 0.0],
                     [0.0, 0.0, 0.0, 1.0]])


def zu_subsystem() -> tuple[np.ndarray, np.ndarray]:
    """``A_11``, ``B̄_1`` of (10.17): a double integrator driven by ``v`` in both states."""
    return np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[1.0], [1.0]])


def inner_limit_bound(law: str, a: float) -> float:
    """The largest inner saturation level the law allows: ``a/2`` (10.18, exclusive) or
    ``(2 − √3) a`` (10.19, inclusive)."""
    return 0.5 * a if law == "teel" else (2.0 - math.sqrt(3.0)) * a


def max_speed_f0(a: float, v_max: float, M_0: float = M0, g: float = G) -> float:
    """``f_0 = M_0 g a / v_max`` (10.21); 3.50 at ``a = 0.05``, ``v_max = 0.1`` (ch. 10.3)."""
    return M_0 * g * a / v_max


def near_origin_gain(law: str, f_0: float = 1.0, f_1: float = 1.0) -> np.ndarray:
    """The linear law the saturating one is near the origin: ``[1, 1]`` (10.20), or
    ``[f_0 f_1, f_0 + f_1 − f_0 f_1]`` (10.23), ``v = −F_u z_u``."""
    if law == "max_speed":
        return np.array([f_0 * f_1, f_0 + f_1 - f_0 * f_1])  # (10.23)
    return np.array([1.0, 1.0])  # (10.20)


def saturating_design(law: str, T: float, a: float, observer_poles, inner: float | None = None,
                      f_0: float | None = None, f_1: float | None = None,
                      M_0: float = M0, g: float = G) -> Design:
    """``S_u`` (rows 1–2 of (10.6)), the law's levels and gains, and the observer ``K``.

    Gains: ``S_u`` (2 × 4), ``K``; the inner level ``a1`` (Teel) or ``a2`` (Sussmann), or ``f0``,
    ``f1`` (the maximum-speed law); ``F_u`` the near-origin gain (10.20)/(10.23).
    ``closed_loop_poles``: the near-origin eigenvalues of the ``z_u`` subsystem with the
    drive's ``{−1/T, −1/T}`` (the ``z_s`` subsystem, which no law moves).

    Raises
    ------
    DesignError
        An inner level outside ``(0, a/2)`` (Teel) or ``(0, (2 − √3)a]`` (Sussmann), or
        ``f_0``, ``f_1`` not positive.
    """
    if law not in LAWS:
        raise DesignError(f"law must be one of {LAWS}, not {law!r}")
    A_u, B_u = zu_subsystem()
    gains: dict = {}
    if law == "max_speed":
        if not (f_0 is not None and f_0 > 0 and f_1 is not None and f_1 > 0):
            raise DesignError(f"f_0 and f_1 must be positive (10.21), not {f_0}, {f_1}")
        F_u = near_origin_gain(law, f_0, f_1)
        gains.update(f0=float(f_0), f1=float(f_1))
    else:
        bound = inner_limit_bound(law, a)
        ok = inner is not None and 0.0 < inner and (inner < bound if law == "teel"
                                                    else inner <= bound * (1 + 1e-12))
        if not ok:
            which = ("0 < a_1 < a/2 (10.18)" if law == "teel"
                     else "0 < a_2 ≤ (2 − √3)a (10.19)")
            raise DesignError(f"the inner level must satisfy {which}: at most {bound:.6g} "
                              f"for a = {a:g}, not {inner}")
        F_u = near_origin_gain(law)
        gains["a1" if law == "teel" else "a2"] = float(inner)
    S = mode_transform(T, M_0, g)
    A_b, _B_b, C_b = ball_subsystem(M_0, g)
    K = observer_gain(A_b, C_b, observer_poles)  # (9.23), ch. 10.3
    zu_poles = np.linalg.eigvals(A_u - B_u @ F_u.reshape(1, 2))
    A, B, _C = method1_model(T, M_0, g)
    return Design(
        gains={"S_u": S[:2], "K": K[:, 0], "F_u": F_u, **gains},
        closed_loop_poles=tuple(sorted((complex(p) for p in zu_poles),
                                       key=lambda p: (p.real, p.imag)))
        + (complex(-1.0 / T), complex(-1.0 / T)),
        extra={"T": T, "a": a, "M0": M_0, "S": S, "A": A, "B": B[:, 0],
               "observer_poles": [complex(p) for p in observer_poles]},
    )


# ------------------------------------------------------------------ ch. 11: integral action

IP_SLOW_POLES = (-4.0, -4.0, -1.0)  # with {−1/T, −1/T}: {−5, −5, −4, −4, −1} (ch. 11.3)
IMC_T_F = 0.5  # s, C_0's time constant = ch. 11 (1)'s T_0 (ch. 11.3)
IMC_RATE = 0.05  # m/s, C_0's rate limit (fig. 11.13)
IMC_FEEDBACK_LIMIT = 0.02  # m, the saturation in the IMC feedback path (fig. 11.20)


def ip_poles(T: float) -> tuple[complex, ...]:
    """``{−1/T, −1/T, −4, −4, −1}`` (ch. 11.3)."""
    return (complex(-1.0 / T), complex(-1.0 / T), *(complex(p) for p in IP_SLOW_POLES))


def ip_model(T: float, M_0: float = M0, g: float = G
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``A_a, B_a, B_r, C_a`` of (11.6), (11.7): (10.2) with ``ẋ_i = r_f − r`` (11.4)."""
    A, B, C = method1_model(T, M_0, g)
    A_a = np.block([[A, np.zeros((4, 1))], [-C, np.zeros((1, 1))]])
    B_a = np.vstack([B, [[0.0]]])
    B_r = np.array([[0.0], [0.0], [0.0], [0.0], [1.0]])
    C_a = np.hstack([C, [[0.0]]])
    return A_a, B_a, B_r, C_a


def ip_state_feedback(T: float, a: float, poles, observer_poles, M_0: float = M0,
                      g: float = G) -> Design:
    """``F_a = [F, F_i]`` (11.9) placing ``poles`` for ``A_a − B_a F_a`` (11.6), and ``K``.

    The law is ``v = sat(−Fx − F_i x_i, a)`` (11.8): the linear one saturated, whose
    stability the lecture says is not guaranteed once it saturates.

    Raises
    ------
    DesignError
        Wrong number of poles or not closed under conjugation.
    """
    A_a, B_a, _B_r, _C_a = ip_model(T, M_0, g)
    F_a = ackermann(A_a, B_a, poles)  # (11.9)
    A_b, _B_b, C_b = ball_subsystem(M_0, g)
    K = observer_gain(A_b, C_b, observer_poles)
    return Design(
        gains={"F_a": F_a[0], "F": F_a[0, :4], "F_i": float(F_a[0, 4]), "K": K[:, 0]},
        closed_loop_poles=tuple(complex(p) for p in poles),
        extra={"T": T, "a": a, "M0": M_0, "A": A_a, "B": B_a[:, 0],
               "observer_poles": [complex(p) for p in observer_poles]},
    )
