"""Water tanks of lecture ch. 12–14: the closed tank (integrator) and the leaky tank.

One compiled kernel covers every view of the apparatus the chapters use:

* ``mode 0`` — the tank without outflow hole, ``ẏ = k u`` (12.3) with
  ``k = 0.0012`` m/(V·s) (12.4), ``k = q/(A·V)`` for the cross-section ``A = 0.0025`` m²;
* ``mode 1`` — the leaky tank as the identified linear model ``k/(Ts+1)`` (14.1), (14.28),
  in deviation variables around ``u = 0.8`` V, ``y(∞) = 0.07`` m;
* ``mode 2`` — the leaky tank as the Torricelli orifice model behind (12.5):
  ``A ḣ = k_p dz(u, u_d) − f a √(2 g h)``, whose linearization at ``h_0`` is (12.5)/(12.6).

Optionally the plant carries its own Padé dead-time states on the pump command (the
lecture's design models (13.9)/(14.9)); the true ``N``-sample dead time is the engine's
input delay line instead. The second input ``q_d`` [m/s] is water poured in by hand: a
level rate added after the dead time and outside the pump, so an injection that raises
the level by ``Δh`` within one sample is ``q_d = Δh/Δt`` for that sample.

Physical limits (optional): the level stays in ``[0, H]`` — the pump cannot suck when the
tank is empty and the tank overflows at its height ``H`` — so with limits on (or a pump
dead zone, or the orifice) the plant is nonlinear and integrated by RK4.

The level sensor (ch. 12) reads ``x = A_0/500`` either as the inverse of the calibration
cubic (12.2) (``y = g(x)`` on the branch where ``g`` decreases: the lecture's curve taken
as the truth) or as the apparatus's own resistive sensor (:class:`ResistiveLevelSensor`),
which the lecture's cubic only approximates.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from ..blocks import dead_zone, sgn
from ..params import Param, Text
from ..signatures import PLANT_FUNCTION
from .base import NOISE_SEED, PlantModel, realism_param
from .delay import pade_state_space


@dataclass(frozen=True)
class TankParams:
    """Constants of the water-tank apparatus (ch. 12–14)."""

    area: float = 0.0025  # m², acrylic tank cross-section (ch. 12.1)
    k: float = 0.0012  # m/(V·s), closed tank (12.4)
    # tank height: not printed (figs. 12.2/12.3 are drawings); ASSUMED 0.20 m, above the
    # highest level the text uses (0.169 m in (12.1))
    height: float = 0.20
    orifice_diameter: float = 0.0016  # m, hole of the orifice set screw (ch. 12.1, ch. 14)
    f: float = 0.9  # flow coefficient of exercise 12.1
    g: float = 9.8  # m/s²; 9.8 reproduces T = 216.2 s of exercise 12.1 (9.81 gives 216.1)
    k_leaky: float = 0.2267  # m/V (14.28)
    T_leaky: float = 230.0  # s (14.28)
    u_op: float = 0.8  # V, operating input of ch. 14
    h_op: float = 0.07  # m, level at u = 0.8 V (fig. 14.5)
    u_step: float = 0.95  # V (0.8 + 0.15, fig. 14.5)
    h_step: float = 0.104  # m, level at 0.95 V (fig. 14.5)
    # calibration cubic (12.2), ascending powers: y = c0 + c1 x + c2 x² + c3 x³
    calibration: tuple[float, float, float, float] = (0.160, 0.369, -0.664, 0.190)
    adc_step: float = 1.0 / 500.0  # V-equivalent step of x = A_0/500 (A_0 an integer count)


P = TankParams()

MODE_INTEGRATOR, MODE_LAG, MODE_TORRICELLI = 0, 1, 2
_HEAD = 21  # see _pack


# ------------------------------------------------------------------ orifice physics


def orifice_area(diameter: float = P.orifice_diameter) -> float:
    """Cross-section ``a = π d²/4`` of the outflow hole [m²]."""
    return math.pi * diameter**2 / 4.0


def orifice_coefficient(f: float = P.f, a: float | None = None, g: float = P.g) -> float:
    """``c = f a √(2g)``: Torricelli outflow ``q = c √h`` [m³/s]."""
    a = orifice_area() if a is None else a
    return f * a * math.sqrt(2.0 * g)


def orifice_time_constant(h0: float, area: float = P.area, f: float = P.f,
                          a: float | None = None, g: float = P.g) -> float:
    """Time constant ``T = C R`` (12.6) with ``R = √(2h_0/g)/(f a)`` (12.5).

    This is the linearization of ``C ḣ = q − f a √(2 g h)`` at ``h_0``:
    ``d(f a √(2gh))/dh = f a √(g/(2h_0)) = 1/R``, so ``T = 2 C h_0/q_0`` with the outflow
    ``q_0 = f a √(2 g h_0)`` (exercise 12.1).

    Examples
    --------
    >>> round(orifice_time_constant(0.12), 1)  # exercise 12.1: h0 = 0.12 m, f = 0.9
    216.2
    """
    a = orifice_area() if a is None else a
    R = math.sqrt(2.0 * h0 / g) / (f * a)  # (12.5)
    return area * R  # (12.6)


def torricelli_pump_fit(f: float = P.f, h_lo: float = P.h_op, u_lo: float = P.u_op,
                        h_hi: float = P.h_step, u_hi: float = P.u_step, a: float | None = None,
                        g: float = P.g) -> tuple[float, float]:
    """Pump gain ``k_p`` [m³/(s·V)] and offset ``u_d`` [V] matching two equilibria.

    At equilibrium ``k_p (u − u_d) = c √h``; the two levels of fig. 14.5 (0.07 m at 0.8 V,
    0.104 m at 0.95 V) fix ``u_d`` (√h is affine in u) and, for a given orifice ``c``,
    ``k_p``. With ``f = 0.9`` this gives ``k_p/A ≈ 0.00124`` m/(V·s), close to the closed
    tank's ``k = 0.0012`` (12.4), and ``u_d ≈ 0.115`` V, the size of the pump dead zone the
    lecture compensates (0.1–0.15 V).
    """
    s_lo, s_hi = math.sqrt(h_lo), math.sqrt(h_hi)
    u_d = (u_lo * s_hi - u_hi * s_lo) / (s_hi - s_lo)
    k_p = orifice_coefficient(f, a, g) * s_lo / (u_lo - u_d)
    return k_p, u_d


# ------------------------------------------------------------------ level sensor


def calibration_poly(coeffs=P.calibration) -> np.ndarray:
    """(12.2) as ``numpy.polyval`` coefficients (descending powers)."""
    return np.asarray(coeffs, float)[::-1].copy()


def sensor_branch(coeffs=P.calibration) -> tuple[float, float]:
    """The interval of ``x`` between the stationary points of ``g`` (``g`` decreasing)."""
    roots = np.sort(np.roots(np.polyder(calibration_poly(coeffs))).real)
    return float(roots[0]), float(roots[-1])


@njit(cache=True, inline="always")
def _cubic(x, c0, c1, c2, c3):
    return c0 + x * (c1 + x * (c2 + x * c3))


@njit(cache=True, inline="always")
def _sensor_voltage(h, c0, c1, c2, c3, xa, xb):
    # bisection for g(x) = h on [xa, xb] where g decreases; clamped outside its range
    if h >= _cubic(xa, c0, c1, c2, c3):
        return xa
    if h <= _cubic(xb, c0, c1, c2, c3):
        return xb
    lo, hi = xa, xb
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        if _cubic(mid, c0, c1, c2, c3) > h:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def sensor_voltage(h, coeffs=P.calibration) -> np.ndarray:
    """Sensor voltage ``x`` that (12.2) maps to level ``h`` (inverse on the sensor branch)."""
    xa, xb = sensor_branch(coeffs)
    c = [float(v) for v in coeffs]
    return np.array([_sensor_voltage(float(v), *c, xa, xb) for v in np.atleast_1d(h)])


#: ``x = A_0/500`` per volt at the Due's analog input (``A_0 · 3.3/1024`` is the voltage, ch. 12.1)
X_PER_VOLT = 1024.0 / (3.3 * 500.0)


@njit(cache=True, inline="always")
def _resistive_voltage(h, supply, r0, gradient):
    # x = (1024/3.3)/500 · V_s R/(R + R_ref), R/R_ref = r_0 − G h (never below 0)
    r = max(r0 - gradient * max(h, 0.0), 0.0)
    return X_PER_VOLT * supply * r / (r + 1.0)


@dataclass(frozen=True)
class ResistiveLevelSensor:
    """The apparatus's level sensor: a resistive tape in a voltage divider, read by the ADC.

    The sensor of ch. 12.1 (Milone Technologies, SFE SEN-10221) is a tape whose resistance
    falls as the water rises; in a divider with a reference resistor ``R_ref`` fed from
    ``V_s`` the analog input reads ``V = V_s R/(R + R_ref)``, so
    ``x = A_0/500 = (1024/3.3)/500 · V`` falls with the level, non-linearly: the cubic (12.2)
    is the lecture's least-squares fit to it. The tape's resistance is linear in the level,
    ``R(h)/R_ref = r_0 − G h`` (its datasheet's constant resistance gradient; ASSUMED, as is
    the divider: the text names only the sensor).

    Attributes
    ----------
    supply : float
        ``V_s`` [V], the divider's supply.
    r0 : float
        ``R(0)/R_ref``, the tape's resistance at level 0 over the reference resistor's.
    gradient : float
        ``G/R_ref`` [1/m], the resistance gradient over ``R_ref``.
    """

    supply: float
    r0: float
    gradient: float

    def voltage(self, h: np.ndarray) -> np.ndarray:
        """The reading ``x = A_0/500`` at level ``h`` [m] (before quantization and noise)."""
        h = np.maximum(np.asarray(h, float), 0.0)
        r = np.maximum(self.r0 - self.gradient * h, 0.0)
        return X_PER_VOLT * self.supply * r / (r + 1.0)

    def level(self, x: np.ndarray) -> np.ndarray:
        """The level the reading ``x`` means (the exact inverse of :meth:`voltage`)."""
        v = np.asarray(x, float) / (X_PER_VOLT * self.supply)
        r = v / (1.0 - v)  # V/V_s = R/(R + R_ref)
        return (self.r0 - r) / self.gradient

    def check(self, height: float) -> str | None:
        """Why the sensor cannot read levels ``0 … height`` (None when it can): its
        resistance must stay positive and the reading inside the ADC's 0–3.3 V."""
        if self.r0 - self.gradient * height <= 0.0:
            return (f"r0 − gradient × H = {self.r0 - self.gradient * height:.4g} ≤ 0: the "
                    f"tape's resistance would vanish below the tank height H = {height} m")
        if self.supply * self.r0 / (self.r0 + 1.0) > 3.3:
            return (f"the empty tank reads {self.supply * self.r0 / (self.r0 + 1.0):.3g} V, "
                    "above the ADC's 3.3 V")
        return None


# ------------------------------------------------------------------ kernels


@njit(PLANT_FUNCTION, cache=True)
def tank_rhs(x, u, p, dx):
    n2 = int(p[13])
    a0 = _HEAD
    b0 = a0 + n2 * n2
    c0 = b0 + n2
    v = u[0]
    u_cmd = p[c0 + n2] * v  # D_2 v (1 without Padé states)
    for i in range(n2):
        u_cmd += p[c0 + i] * x[1 + i]
        acc = p[b0 + i] * v
        for j in range(n2):
            acc += p[a0 + i * n2 + j] * x[1 + j]
        dx[1 + i] = acc
    mode = int(p[0])
    h = p[3] + x[0]
    if mode == 0:  # (12.3) with the pump dead zone and its compensation
        rate = p[1] * dead_zone(u_cmd + p[7] * sgn(u_cmd), p[6])
    elif mode == 1:  # (14.1): T ẏ = k u − y
        rate = (p[1] * u_cmd - x[0]) / p[2]
    else:  # Torricelli: A ḣ = k_p dz(u_op + u, u_d) − c √h
        rate = (p[10] * dead_zone(p[8] + u_cmd, p[12]) - p[11] * math.sqrt(max(h, 0.0))) / p[9]
    rate += u[1]
    if p[5] > 0.5:
        if h <= 0.0 and rate < 0.0:
            rate = 0.0  # empty: the pump cannot suck air, the hole lets nothing out
        elif h >= p[4] and rate > 0.0:
            rate = 0.0  # full: the water overflows
    dx[0] = rate


@njit(PLANT_FUNCTION, cache=True)
def tank_output(x, u, p, y):
    y[0] = x[0]
    if p[14] > 1.5:  # the apparatus's resistive sensor (ResistiveLevelSensor)
        y[1] = _resistive_voltage(p[3] + x[0], p[15], p[16], p[17])
    elif p[14] > 0.5:  # sensor voltage x of (12.2)
        y[1] = _sensor_voltage(p[3] + x[0], p[15], p[16], p[17], p[18], p[19], p[20])


def _pack(mode: int, k: float, T: float, h_op: float, height: float, limits: bool,
          dz: float, comp: float, u_op: float, area: float, k_p: float, c_o: float,
          u_d: float, pade: tuple | None, sensor: bool,
          resistive: ResistiveLevelSensor | None) -> np.ndarray:
    if resistive is not None:
        sensor_head = [2.0, resistive.supply, resistive.r0, resistive.gradient, 0.0, 0.0, 0.0]
    else:
        sensor_head = [1.0 if sensor else 0.0, *P.calibration, *sensor_branch()]
    head = [mode, k, T, h_op, height, 1.0 if limits else 0.0, dz, comp, u_op, area, k_p,
            c_o, u_d, 0, *sensor_head]
    if pade is None:
        tail = [1.0]  # D_2 = 1: the pump sees v itself
    else:
        A22, B2, C2, D2 = pade
        head[13] = A22.shape[0]
        tail = [*A22.ravel(), *B2.ravel(), *C2.ravel(), float(D2[0, 0])]
    return np.array(head + tail, float)


# ------------------------------------------------------------------ constructors

_LEVEL_LIMIT = np.array([10.0])  # m; far beyond any tank, only to stop a blown-up run
_INPUTS = ("u", "q_d")


def tank(mode: int, k: float, *, T: float = 1.0, h_op: float = 0.0, x0: float = 0.0,
         height: float = P.height, limits: bool = False, dead_zone_V: float = 0.0,
         compensation_V: float = 0.0, u_op: float = 0.0, area: float = P.area,
         f: float = P.f, dead_time: tuple[float, int] | None = None,
         sensor_voltage_output: bool = False,
         level_sensor: ResistiveLevelSensor | None = None, substeps: int = 4) -> PlantModel:
    """Build a tank plant; inputs ``(u, q_d)``, output the level ``y = h − h_op``.

    Parameters
    ----------
    mode : {0, 1, 2}
        Closed tank (12.3), linear leaky tank (14.1), Torricelli leaky tank (12.5).
    k : float
        ``k`` of (12.3) [m/(V·s)] or of (14.1) [m/V] (unused in mode 2).
    T : float
        Time constant of (14.1) (mode 1).
    h_op : float
        Absolute level at ``y = 0`` [m] (initial level, or the operating point 0.07 m).
    x0 : float
        Initial ``y`` [m].
    height : float
        Tank height ``H`` [m] (assumed 0.20 m).
    limits : bool
        Keep the level in ``[0, H]`` (empty / overflow).
    dead_zone_V, compensation_V : float
        Pump dead zone ``d`` and the lecture's compensation ``c`` added to the command,
        ``dz(u + c·sgn u, d)`` (mode 0 only; the text adds 0.1 V, later 0.15 V).
    u_op : float
        Operating input [V] (mode 2: the pump sees ``u_op + u``).
    f : float
        Flow coefficient (mode 2); the pump gain and offset are fitted to the two
        equilibria of fig. 14.5 for it (:func:`torricelli_pump_fit`).
    dead_time : (L, order) or None
        Padé dead time on the pump command inside the plant (None: none, the engine's
        delay line may be used instead).
    sensor_voltage_output : bool
        Add the level-sensor voltage ``x`` (inverse of (12.2)) as a second output.
    level_sensor : ResistiveLevelSensor, optional
        The apparatus's own sensor for that output instead of the inverse of (12.2).
    """
    pade = None if dead_time is None else pade_state_space(*dead_time)
    k_p, u_d = torricelli_pump_fit(f) if mode == MODE_TORRICELLI else (0.0, 0.0)
    p = _pack(mode, k, T, h_op, height, limits, dead_zone_V, compensation_V, u_op, area, k_p,
              orifice_coefficient(f) if mode == MODE_TORRICELLI else 0.0, u_d, pade,
              sensor_voltage_output, level_sensor if sensor_voltage_output else None)
    n2 = 0 if pade is None else pade[0].shape[0]
    nx = 1 + n2
    linear = (mode != MODE_TORRICELLI and not limits
              and (mode != MODE_INTEGRATOR or (dead_zone_V == 0.0 and compensation_V == 0.0)))
    A = np.zeros((nx, nx))
    B = np.zeros((nx, 2))
    if pade is None:
        C2, D2 = np.zeros((1, 0)), np.ones((1, 1))
    else:
        A22, B2, C2, D2 = pade
        A[1:, 1:] = A22
        B[1:, 0] = B2[:, 0]
    gain = k if mode == MODE_INTEGRATOR else k / T
    if mode == MODE_LAG:
        A[0, 0] = -1.0 / T
    A[0, 1:] = gain * C2[0]
    B[0, 0] = gain * D2[0, 0]
    B[0, 1] = 1.0
    x_init = np.zeros(nx)
    x_init[0] = x0
    names = ("y", *(f"x2_{i + 1}" for i in range(n2)))
    outputs = ("y", "x_sensor") if sensor_voltage_output else ("y",)
    return PlantModel(f"tank{mode}", tank_rhs, tank_output, p, x_init, linear, A, B,
                      substeps, np.concatenate([_LEVEL_LIMIT, np.full(n2, 1e6)]), names,
                      _INPUTS, outputs)


def injection(n: int, dt: float, size: float, at: float) -> np.ndarray:
    """``d_in`` (n, 2) pouring in water that raises the level by ``size`` [m] at ``at`` [s].

    The pulse ``q_d = size/Δt`` lasts one sample, outside the pump and after the dead time.
    """
    d = np.zeros((n, 2))
    i = int(round(at / dt))
    if size != 0.0 and 0 <= i < n:
        d[i, 1] = size / dt
    return d


# ------------------------------------------------------------------ realism settings

LEVEL_LIMITS = Param("level_limits", False, kind="bool",
                     label=Text("水位の物理的制限 0 ≤ h ≤ H (空・あふれ)",
                                "physical level limits 0 ≤ h ≤ H (empty / overflow)"))
HEIGHT = Param("height", P.height, 0.05, 1.0, "m",
               Text("水槽の高さ H (仮定値)", "tank height H (assumed)"),
               source="assumed: figs. 12.2/12.3 not in the text")
NOISE_M = realism_param("noise_std", "m", 0.01, "水位計測ノイズの標準偏差",
                        "level noise standard deviation", "ch. 12: max error ≈ 5 mm")
QUANT_M = realism_param("quantization", "m", 0.005, "水位計測の量子化幅",
                        "level quantization step", "A_0/500 step ≈ 0.6 mm of level")
DEAD_ZONE = realism_param("dead_zone", "V", 0.5, "ギヤポンプの不感帯 d", "gear-pump dead zone d",
                          "ch. 12: compensated by +0.1 V; ch. 13 note 1: +0.15 V")
COMPENSATION = realism_param("dz_compensation", "V", 0.5, "不感帯補償の加算電圧 c",
                             "dead-zone compensation voltage c",
                             "ch. 12: 0.1 V; (13.28) note 1: 0.15 V")

#: the level quantization the ADC gives near 0.1 m: |dg/dx| · (1/500)
ADC_LEVEL_STEP = 0.0006
#: noise std whose ±3σ band is the ≈5 mm max error of ch. 12 (an assumption)
NOISE_LEVEL_STD = 0.0015


def closed_tank_realism(h_init: float) -> tuple[Param, ...]:
    """Realism settings of the closed tank in a control loop (ch. 13)."""
    return (
        Param("k_true", 0.0, 0.0, 0.01, "m/(V·s)",
              Text("実際の水槽ゲイン k (0 で設計値)", "actual tank gain k (0 = design value)"),
              source="(13.28) note 1: k may have changed"),
        LEVEL_LIMITS, HEIGHT,
        Param("h_init", h_init, 0.0, 1.0, "m", Text("初期水位の絶対値 (仮定値)",
                                                    "absolute initial level (assumed)")),
        DEAD_ZONE, COMPENSATION, NOISE_M, QUANT_M, NOISE_SEED,
    )


def apparatus_preset_loop() -> dict[str, float]:
    """Sensor realism of the lecture's level measurements: noise and ADC steps (ch. 12)."""
    return {"noise_std": NOISE_LEVEL_STD, "quantization": ADC_LEVEL_STEP}
