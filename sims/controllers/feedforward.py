"""Open loop: the plant input is the reference signal itself (identification runs)."""

from __future__ import annotations

import numpy as np
from numba import njit

from ..engine import ControllerModel
from ..signatures import CONTROLLER_STEP


@njit(CONTROLLER_STEP, cache=True)
def pass_step(s, p, y, r, t, u, log):
    for j in range(u.shape[0]):
        u[j] = r[j]


def controller() -> ControllerModel:
    """``u[n] = r[n]``, e.g. ``u = 0.4 sin 0.3t`` of (4.5)."""
    return ControllerModel(pass_step, np.zeros(1), np.zeros(1), ())
