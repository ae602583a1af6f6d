"""The ball & beam of lecture ch. 9–11 behind its compensated beam drive.

The ball (mass ``M``, radius ``R``, ``J_b = (2/5)MR²``) rolls without slipping on the beam;
(9.1) with ``M_0 = M/(J_b/R² + M) = 5/7`` is ``r̈ = M_0 (g sin θ + r θ̇²)``. The beam's
own equation (9.2) is not simulated: the lecture compensates the drive by velocity
feedback so that ``θ/u_0 = 1/s`` (9.5), the reaction of the ball neglected (a large
enough torque): the plant input is the beam's angular velocity ``u_0``, held over each
sample (so ``θ̇ = u_0`` and ``θ̇²`` are piecewise constant, never impulses).

The nonlinear state is ``[r, ṙ, σ, κ, θ]`` with ``σ = sin θ``, ``κ = 1 − cos θ``
(``σ̇ = u_0 (1 − κ)``, ``κ̇ = u_0 σ``): no trigonometry in RK4's stages, as for the
pendulums (:mod:`.pendulum`). Linearized (9.3) at ``θ = θ̇ = 0`` it is ``[r, ṙ, θ]`` with
``r̈ = M_0 g θ``, integrated exactly.

Packed parameters ``[M_0 g, M_0, linear]``. Outputs ``[r, θ]`` (the laser distance sensor
and the beam's encoder, ch. 9.1).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..signatures import PLANT_FUNCTION
from .base import PlantModel

M0 = 5.0 / 7.0  # M/(J_b/R² + M) with J_b = (2/5)MR² (ch. 9.1)
G = 9.81  # m/s²
#: the ball leaves the beam beyond this distance from the pivot: ASSUMED (the beam of
#: fig. 9.2 is about a metre long; table 9.1 measures −0.20 … 0.45 m from one end)
BALL_OFF_BEAM = 0.5
#: a run stops when the beam is beyond this angle: ASSUMED, the mechanism's limit
#: "約 |θ| ≤ 0.1 [rad]" (ch. 9.2) with room for a law that overshoots it briefly
BEAM_STOP = 0.2


@njit(PLANT_FUNCTION, cache=True)
def ball_beam_rhs(x, u, p, dx):
    w = u[0]  # θ̇ = u_0 (9.5)
    if p[2] > 0.5:  # (9.3): x = [r, ṙ, θ]
        dx[0] = x[1]
        dx[1] = p[0] * x[2]
        dx[2] = w
    else:  # (9.1): x = [r, ṙ, sin θ, 1 − cos θ, θ]
        dx[0] = x[1]
        dx[1] = p[0] * x[2] + p[1] * x[0] * w * w  # M_0 (g sin θ + r θ̇²)
        dx[2] = w * (1.0 - x[3])
        dx[3] = w * x[2]
        dx[4] = w


@njit(PLANT_FUNCTION, cache=True)
def ball_beam_output(x, u, p, y):
    y[0] = x[0]
    y[1] = x[2] if p[2] > 0.5 else x[4]


def ball_beam(linear: bool = False, M_0: float = M0, g: float = G, r0: float = 0.0,
              theta0: float = 0.0) -> PlantModel:
    """The ball on the beam whose drive is ``θ/u_0 = 1/s`` (9.5): ``u_0 → [r, θ]``.

    Parameters
    ----------
    linear : bool
        Simulate the linearization (9.3) instead of (9.1).
    M_0, g : float
        ``M_0 = 5/7`` (ch. 9.1) and gravity.
    r0, theta0 : float
        Initial ball position [m] and beam angle [rad] (at rest).

    Examples
    --------
    >>> plant = ball_beam(linear=True)
    >>> plant.linear, plant.output_names
    (True, ('r', 'theta'))
    """
    p = np.array([M_0 * g, M_0, 1.0 if linear else 0.0])
    if linear:
        A = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, M_0 * g], [0.0, 0.0, 0.0]])
        B = np.array([[0.0], [0.0], [1.0]])
        return PlantModel("ball_beam", ball_beam_rhs, ball_beam_output, p,
                          np.array([r0, 0.0, theta0]), True, A, B, 1,
                          np.array([BALL_OFF_BEAM, 1e3, BEAM_STOP]), ("r", "rdot", "theta"),
                          ("u0",), ("r", "theta"))
    x0 = np.array([r0, 0.0, math.sin(theta0), 1.0 - math.cos(theta0), theta0])
    return PlantModel("ball_beam", ball_beam_rhs, ball_beam_output, p, x0, False, None, None,
                      1, np.array([BALL_OFF_BEAM, 1e3, 1.0, 1.0, BEAM_STOP]),
                      ("r", "rdot", "sin_theta", "one_minus_cos_theta", "theta"), ("u0",),
                      ("r", "theta"))
