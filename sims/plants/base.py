"""What every plant gives the engine, and the realism settings shared by plants."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from ..params import Param, Text
from ..signatures import PLANT_RK4_STEP


@dataclass(frozen=True)
class PlantModel:
    """A continuous-time plant ready for the engine.

    Parameters
    ----------
    name : str
        Registry name (``"cart"``).
    rhs : compiled function ``rhs(x, u, p, dx) -> None``
        ``dx/dt = f(x, u, p)`` written into ``dx``.
    output : compiled function ``output(x, u, p, y) -> None``
        Outputs (measurements before sensor effects) written into ``y``.
    p : ndarray
        Packed parameters passed to ``rhs``/``output``.
    x0 : ndarray
        Initial state.
    linear : bool
        True when ``rhs`` is ``A x + B u``; the engine then integrates exactly (ZOH).
    A, B : ndarray or None
        The linear model (required when ``linear``).
    substeps : int
        RK4 substeps per Δt when not linear.
    divergence_limit : ndarray
        Per-state magnitude beyond which the run is declared diverged.
    state_names, input_names, output_names : tuple of str
    rk4_step : compiled function ``rk4_step(x, u, p, h) -> None``, optional
        The classical RK4 step of ``rhs`` over ``h`` with ``u`` held, in place, written
        out for this plant: the same four stages, the same result up to rounding, with
        the algebra arranged so that each stage waits on fewer operations of the one
        before (a run is a chain of dependent samples: its time is the chain's latency,
        not its operation count). The engine then uses it instead of its generic RK4.
    """

    name: str
    rhs: Callable
    output: Callable
    p: np.ndarray
    x0: np.ndarray
    linear: bool
    A: np.ndarray | None
    B: np.ndarray | None
    substeps: int
    divergence_limit: np.ndarray
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    output_names: tuple[str, ...]
    rk4_step: Callable | None = None

    @property
    def nx(self) -> int:
        return int(self.x0.shape[0])

    @property
    def nu(self) -> int:
        return len(self.input_names)

    @property
    def ny(self) -> int:
        return len(self.output_names)


@njit(PLANT_RK4_STEP, cache=True)
def no_rk4_step(x, u, p, h):
    """What the engine binds when a plant has no ``rk4_step`` of its own (never called)."""


@dataclass(frozen=True)
class Sensor:
    """Sensor realism for each output: zero offset, quantization step, white noise."""

    offset: np.ndarray
    quantization: np.ndarray
    noise_std: np.ndarray
    noise_seed: int = 0

    @staticmethod
    def ideal(ny: int) -> Sensor:
        z = np.zeros(ny)
        return Sensor(z, z.copy(), z.copy(), 0)


def realism_param(name: str, unit: str, hi: float, ja: str, en: str, source: str = "",
                  lo: float = 0.0) -> Param:
    """A realism setting: off (0) by default."""
    return Param(name, 0.0, lo, hi, unit, Text(ja, en), source=source)


NOISE_SEED = Param("noise_seed", 0, 0, 2**31 - 1, "", Text("ノイズの乱数シード", "noise seed"),
                   kind="int")


@dataclass(frozen=True)
class PlantSpec:
    """Declared realism settings of a plant, validated like scenario parameters."""

    realism: tuple[Param, ...] = field(default_factory=tuple)
