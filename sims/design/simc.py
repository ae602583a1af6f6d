"""Skogestad's half rule and SIMC PI tuning (lecture ch. 2, 3, 6, 13, 14)."""

from __future__ import annotations

from ..plants.delay import pade_tf
from .frequency import margins, series
from .result import Design, tf_dict


def half_rule(T1: float, T2: float, L0: float) -> tuple[float, float]:
    """First-order-plus-dead-time approximation of ``k e^{-L_0 s}/((T_1 s+1)(T_2 s+1))``.

    Half of the smaller time constant goes to ``T`` and half to ``L`` (2.22):
    ``T = T_1 + T_2/2``, ``L = L_0 + T_2/2``.

    Examples
    --------
    >>> half_rule(2.21, 2.13, 1.0)
    (3.275, 2.065)
    """
    T1, T2 = max(T1, T2), min(T1, T2)
    return round(T1 + T2 / 2, 12), round(L0 + T2 / 2, 12)


def simc_pi(k: float, T: float | None, L: float, T_c: float, rule: str = "simc") -> Design:
    """SIMC PI gains for ``k e^{-Ls}/(Ts+1)`` (``T=None``: integrating ``k e^{-Ls}/s``).

    Parameters
    ----------
    rule : {"simc", "imc"}
        ``"simc"``: ``T_I = min(T, 4(T_c + L))`` (3.12); ``"imc"``: ``T_I = T`` (3.11).
        For an integrating plant both give (6.27): ``K_P = 1/(k(T_c + L))``,
        ``T_I = 4(T_c + L)``.
    """
    if T is None:
        K_P = 1.0 / (k * (T_c + L))  # (6.27), (13.31)
        T_I = 4.0 * (T_c + L)
    else:
        K_P = T / (k * (T_c + L))  # (3.11), (3.12)
        T_I = T if rule == "imc" else min(T, 4.0 * (T_c + L))
    return Design(gains={"K_P": K_P, "T_I": T_I, "T_c": T_c},
                  extra={"controller": tf_dict([K_P * T_I, K_P], [T_I, 0.0])})


def pi_fopdt_open_loop(K_P: float, T_I: float, k: float, T: float, L: float
                       ) -> tuple[list[float], list[float]]:
    """``L(s) = C(s) G(s)`` of exercise 3.3: the PI (3.10) times ``k/(Ts+1)`` times the
    1st-order Padé ``(1 − Ls/2)/(1 + Ls/2)`` (1.11) of the dead time."""
    return series(([K_P * T_I, K_P], [T_I, 0.0]), ([k], [T, 1.0]), pade_tf(L, 1))


def pi_fopdt_margins(K_P: float, T_I: float, k: float, T: float, L: float
                     ) -> dict[str, float]:
    """``ω_P``, ``φ_M``, ``ω_Q``, ``G_M`` of (3.18) for :func:`pi_fopdt_open_loop`.

    The one implementation used by the fig. 3.4 scenario and the key of exercise 3.3.
    Keys as :func:`~sims.design.frequency.margins`: ``w_gain_crossover`` (ω_P),
    ``phase_margin_deg`` (φ_M), ``w_phase_crossover`` (ω_Q), ``gain_margin`` (G_M, a ratio).
    """
    return margins(*pi_fopdt_open_loop(K_P, T_I, k, T, L))
