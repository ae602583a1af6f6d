"""RC circuits of lecture ch. 1–3: first-order (fig. 1.1) and second-order (fig. 1.3) lags.

* :func:`first_order_time_constant` — ``E_o/E_i = 1/(Ts+1)``, ``T = RC`` (1.1);
* :func:`second_order_time_constants` — ``T_1 = T_11 α``, ``T_2 = T_22/α`` (1.5) with
  ``α`` a root of (1.6), given by (1.7)/(1.8);
* :func:`circuit_state_space` — the node equations of either circuit with the component
  values (tolerances and the load of the Arduino input included), for the ch. 1 step
  responses;
* :func:`lag2_state_space` / :func:`plant` — the fitted model
  ``k e^{-L_0 s}/((T_1 s+1)(T_2 s+1))`` (1.9), (1.10), (2.20), (3.14) with the dead time
  either true (an ``N``-sample input delay, ``L_0 = NΔt``, what the Arduino program does)
  or a Padé model (1.11), (1.12) in the state;
* :func:`design_model` — the half-rule first-order-plus-dead-time model (2.21), (2.22)
  with its 1st-order Padé, the state form (2.5), (2.6) the controllers are designed on.

Units: resistances in kΩ, capacitances in µF (so ``R C`` in kΩ·µF is ``1e-3`` s), voltages
in V, times in s.

Realism settings (:data:`CIRCUIT_REALISM`, :data:`LOOP_REALISM`) are all off by default:
component deviations within the printed tolerances (carbon film ±5 %, electrolytic ±20 %),
the Arduino's input resistance loading the output capacitor (footnote 1 of ch. 1), the
12-bit ADC of the Arduino Due over 3.3 V, a sensor offset, measurement noise and the
output range of the board (0 V to ``u_max``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..params import Param, Text
from ..signatures import PLANT_FUNCTION
from .base import NOISE_SEED, PlantModel, Sensor, realism_param
from .delay import delay_samples, with_input_pade
from .lti import lti

DT = 0.1  # s, sample period of the Arduino program (ch. 1.3: Δt = 0.1 s, N = 10)
V_REF = 3.3  # V, Arduino Due analog reference
ADC_BITS = 12  # Arduino Due ADC resolution
ADC_LSB = V_REF / 2**ADC_BITS  # V per count: 3.3/4096 ≈ 0.806 mV

# nominal components (ch. 1.1, 1.2): kΩ and µF
R_NOMINAL = 2.0
C_NOMINAL = 1000.0
R1_NOMINAL, R2_NOMINAL = 2.0, 200.0
C1_NOMINAL, C2_NOMINAL = 1000.0, 10.0
R_TOLERANCE_PCT = 5.0  # carbon film
C_TOLERANCE_PCT = 20.0  # electrolytic

# fitted models (1.2), (1.9) and the dead time of fig. 1.5 / (2.20)
K_FIT1, T_FIT1 = 0.986, 2.2
K_FIT2, T1_FIT2, T2_FIT2 = 0.983, 2.21, 2.13
L0 = 1.0

_KOHM_UF = 1e-3  # s per kΩ·µF


def first_order_time_constant(R: float, C: float) -> float:
    """``T = RC`` of (1.1) with ``R`` in kΩ and ``C`` in µF.

    Examples
    --------
    >>> first_order_time_constant(2.0, 1000.0)
    2.0
    """
    return R * C * _KOHM_UF


def alpha_roots(T11: float, T22: float, T12: float) -> tuple[float, float]:
    """Both roots ``α_±`` of (1.6), ``T_11 α² − (T_11+T_22+T_12) α + T_22 = 0``, by (1.7).

    ``D`` is (1.8); it is never negative, so both roots are real and positive.
    """
    s = T11 + T22 + T12
    D = (T11 - T22) ** 2 + T12 * (T12 + 2 * (T11 + T22))  # (1.8)
    r = math.sqrt(D)
    return (s + r) / (2 * T11), (s - r) / (2 * T11)  # (1.7)


def second_order_time_constants(R1: float, R2: float, C1: float, C2: float,
                                root: str = "+") -> tuple[float, float, float]:
    """``T_1, T_2`` of (1.4) from the components of fig. 1.3, by (1.5)–(1.8).

    Parameters
    ----------
    R1, R2 : float
        Resistances [kΩ].
    C1, C2 : float
        Capacitances [µF].
    root : {"+", "-"}
        Sign in (1.7). The ``+`` root gives ``T_1 ≥ T_2`` — the lecture's nominal
        ``T_1 = 2.21 s, T_2 = 1.81 s``; the ``−`` root only swaps them
        (``α_+ α_- = T_22/T_11`` so ``T_11 α_- = T_22/α_+``).

    Returns
    -------
    T1, T2, alpha : float

    Examples
    --------
    >>> [round(v, 2) for v in second_order_time_constants(2.0, 200.0, 1000.0, 10.0)]
    [2.21, 1.81, 1.11]
    >>> [round(v, 3) for v in second_order_time_constants(2.0, 2.0, 1000.0, 1000.0)[:2]]
    [5.236, 0.764]
    """
    T11, T22, T12 = R1 * C1 * _KOHM_UF, R2 * C2 * _KOHM_UF, R1 * C2 * _KOHM_UF
    a_plus, a_minus = alpha_roots(T11, T22, T12)
    alpha = a_plus if root == "+" else a_minus
    return T11 * alpha, T22 / alpha, alpha  # (1.5)


def circuit_state_space(R: tuple[float, ...], C: tuple[float, ...], R_in: float = math.inf
                        ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Node equations of the RC ladder of fig. 1.1 (one stage) or fig. 1.3 (two stages).

    States are the capacitor voltages, the last one is ``e_o`` (and the output):

        C_1 v̇_1 = (e_i − v_1)/R_1 − (v_1 − v_2)/R_2,
        C_2 v̇_2 = (v_1 − v_2)/R_2 − v_2/R_in,

    ``R_in`` being the input resistance of the Arduino that loads the output capacitor
    (ch. 1 footnote 1; ``inf`` = no load). Without load one stage is (1.1), two stages
    (1.3): ``1/(T_11 T_22 s² + (T_11+T_22+T_12) s + 1)``.
    """
    n = len(R)
    if n not in (1, 2) or len(C) != n:
        raise ValueError("one or two RC stages")
    g = [1.0 / r for r in R]  # mS
    g_in = 0.0 if math.isinf(R_in) else 1.0 / R_in
    c = [ci * _KOHM_UF for ci in C]  # µF → s·mS
    A = np.zeros((n, n))
    B = np.zeros((n, 1))
    B[0, 0] = g[0] / c[0]
    if n == 1:
        A[0, 0] = -(g[0] + g_in) / c[0]
    else:
        A[0, 0] = -(g[0] + g[1]) / c[0]
        A[0, 1] = g[1] / c[0]
        A[1, 0] = g[1] / c[1]
        A[1, 1] = -(g[1] + g_in) / c[1]
    Cm = np.zeros((1, n))
    Cm[0, -1] = 1.0
    return A, B, Cm


def lag2_state_space(k: float, T1: float, T2: float
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``k/((T_1 s+1)(T_2 s+1))`` as two lags in series, state ``[y, x_a]``, output ``y``.

    ``ẋ_a = (−x_a + u)/T_2``, ``ẏ = (−y + k x_a)/T_1``: the first state is the output.
    """
    A = np.array([[-1.0 / T1, k / T1], [0.0, -1.0 / T2]])
    B = np.array([[0.0], [1.0 / T2]])
    return A, B, np.array([[1.0, 0.0]])


def with_dead_time(A: np.ndarray, B: np.ndarray, C: np.ndarray, L: float, model: str
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The plant preceded by the Padé model of ``e^{-Ls}`` named ``model`` (``"pade1"``
    (1.11) or ``"pade2"`` (1.12)); ``"true"`` returns the plant unchanged (the delay is then
    the engine's ``N``-sample input delay line)."""
    if model == "true":
        return A, B, C
    return with_input_pade(A, B, C, L, {"pade1": 1, "pade2": 2}[model])


# ------------------------------------------------------------- input-limited plant


@njit(PLANT_FUNCTION, cache=True)
def limited_rhs(x, u, p, dx):
    # p = [nx, u_lo, u_hi, A (nx·nx), B (nx), C (nx)]; ẋ = A x + B sat(u)
    nx = int(p[0])
    v = min(max(u[0], p[1]), p[2])
    for r in range(nx):
        acc = p[3 + nx * nx + r] * v
        for c in range(nx):
            acc += p[3 + r * nx + c] * x[c]
        dx[r] = acc


@njit(PLANT_FUNCTION, cache=True)
def limited_output(x, u, p, y):
    nx = int(p[0])
    c0 = 3 + nx * nx + nx
    acc = 0.0
    for c in range(nx):
        acc += p[c0 + c] * x[c]
    y[0] = acc
    y[1] = min(max(u[0], p[1]), p[2])


_LIMIT = 1e3  # V: far beyond anything the board can do, only to stop a blown-up run


def state_space_plant(A, B, C, name: str = "rc", u_max: float = 0.0) -> PlantModel:
    """LTI plant (outputs ``y`` and the applied voltage ``u``) or, with ``u_max > 0``, the
    same dynamics behind the board's output range ``[0, u_max]``."""
    nx = A.shape[0]
    C2 = np.vstack([C, np.zeros((1, nx))])
    D2 = np.array([[0.0], [1.0]])
    if u_max <= 0.0:
        return lti(A, B, C2, D2, name=name, output_names=("y", "u"),
                   divergence_limit=_LIMIT)
    p = np.concatenate([[nx, 0.0, u_max], A.ravel(), B.ravel(), C.ravel()])
    return PlantModel(name, limited_rhs, limited_output, p, np.zeros(nx), False, A, B, 10,
                      np.full(nx, _LIMIT), tuple(f"x{i + 1}" for i in range(nx)), ("u",),
                      ("y", "u"))


def circuit(R: tuple[float, ...], C: tuple[float, ...], R_in: float = math.inf,
            u_max: float = 0.0) -> PlantModel:
    """The RC ladder of fig. 1.1/1.3 as a plant, outputs ``(e_o, e_i)``."""
    A, B, Cm = circuit_state_space(R, C, R_in)
    return state_space_plant(A, B, Cm, f"rc{len(R)}", u_max)


def plant(k: float, T1: float, T2: float, L0: float, dead_time: str, dt: float,
          u_max: float = 0.0) -> tuple[PlantModel, int, PlantModel]:
    """``k e^{-L_0 s}/((T_1 s+1)(T_2 s+1))`` (1.10), (2.20), (3.14) for the engine.

    Parameters
    ----------
    dead_time : {"true", "pade1", "pade2"}
        ``"true"``: an ``N = L_0/Δt`` sample input delay (returned as ``in_delay``), what
        the Arduino program does (ch. 1.3); ``"pade1"``/``"pade2"``: (1.11)/(1.12) in
        the state, what the lecture's simulations use.
    u_max : float
        Output range of the board ``[0, u_max]`` V; 0 = unlimited.

    Returns
    -------
    model : PlantModel
        Outputs ``y`` and the applied input ``u``.
    in_delay : int
        Samples of input delay the engine must add (0 for Padé models).
    ideal : PlantModel
        The same plant without input limit and with the delay as a Padé model (1st order
        for ``"true"``): what the sampled-loop stability probe may linearize.
    """
    A, B, C = lag2_state_space(k, T1, T2)
    Am, Bm, Cm = with_dead_time(A, B, C, L0, dead_time)
    model = state_space_plant(Am, Bm, Cm, "rc2_delay", u_max)
    n = delay_samples(L0, dt) if dead_time == "true" else 0
    Ai, Bi, Ci = with_dead_time(A, B, C, L0, "pade1" if dead_time == "true" else dead_time)
    return model, n, state_space_plant(Ai, Bi, Ci, "rc2_pade", 0.0)


def design_model(k: float, T: float, L: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``G_1 G_2`` of (2.1): ``k/(Ts+1)`` after the 1st-order Padé of ``e^{-Ls}``.

    State ``x = [x_1; x_2]`` as (2.5), (2.6): ``A = [[−1/T, 4/L], [0, −2/L]]``,
    ``B = [−1; 1]``, ``C = [k/T, 0]``.
    """
    return with_input_pade(np.array([[-1.0 / T]]), np.array([[1.0]]),
                           np.array([[k / T]]), L, 1)


def design_plant(k: float, T: float, L: float, u_max: float = 0.0) -> PlantModel:
    """:func:`design_model` as a plant (outputs ``y``, ``u``): the half-rule model."""
    A, B, C = design_model(k, T, L)
    return state_space_plant(A, B, C, "fopdt_pade1", u_max)


# ------------------------------------------------------------- realism settings

ADC_QUANTIZATION = realism_param(
    "quantization", "V", 0.1, "AD 変換の分解能 (0 で理想)", "ADC resolution (0 = ideal)",
    "Arduino Due 12 bit / 3.3 V: 3.3/4096 V")
SENSOR_OFFSET = realism_param("sensor_offset", "V", 0.2, "電圧計測の零点ずれ",
                              "voltage measurement offset", lo=-0.2)
NOISE_STD = realism_param("noise_std", "V", 0.1, "電圧計測ノイズの標準偏差",
                          "voltage noise standard deviation")
U_MAX = realism_param("u_max", "V", 5.0, "入力電圧の上限 (範囲 0〜u_max、0 で制限なし)",
                      "input voltage limit (range 0 to u_max, 0 = unlimited)",
                      "Arduino Due: 3.3 V")

CIRCUIT_REALISM: tuple[Param, ...] = (
    realism_param("R_dev_pct", "%", R_TOLERANCE_PCT, "抵抗値の誤差 (全抵抗共通)",
                  "resistor deviation (all resistors)", "±5 % (carbon film)",
                  lo=-R_TOLERANCE_PCT),
    realism_param("C1_dev_pct", "%", C_TOLERANCE_PCT, "C (C_1) の誤差", "C (C_1) deviation",
                  "±20 % (electrolytic)", lo=-C_TOLERANCE_PCT),
    realism_param("C2_dev_pct", "%", C_TOLERANCE_PCT, "C_2 の誤差 (2 次遅れ系のみ)",
                  "C_2 deviation (second order only)", "±20 % (electrolytic)",
                  lo=-C_TOLERANCE_PCT),
    Param("R_in", 0.0, 0.0, 1e5, "kΩ",
          Text("Arduino の入力抵抗 (出力コンデンサに並列、0 で無限大)",
               "Arduino input resistance (parallel to the output capacitor, 0 = infinite)"),
          source="ch. 1 footnote 1", log=False),
    ADC_QUANTIZATION, SENSOR_OFFSET, NOISE_STD, NOISE_SEED,
)

LOOP_REALISM: tuple[Param, ...] = (ADC_QUANTIZATION, SENSOR_OFFSET, NOISE_STD, NOISE_SEED,
                                   U_MAX)


def sensor(plant_values: dict, ny: int = 2) -> Sensor:
    """The voltage measurement of output 0 (ADC, offset, noise); other outputs ideal."""
    z = np.zeros(ny)
    offset, quant, noise = z.copy(), z.copy(), z.copy()
    offset[0] = plant_values.get("sensor_offset", 0.0)
    quant[0] = plant_values.get("quantization", 0.0)
    noise[0] = plant_values.get("noise_std", 0.0)
    return Sensor(offset, quant, noise, int(plant_values.get("noise_seed", 0)))


def deviated(nominal: float, pct: float) -> float:
    """A component value off its nominal value by ``pct`` percent."""
    return nominal * (1.0 + pct / 100.0)


def load_resistance(R_in: float) -> float:
    """The ``R_in`` realism setting (0 = none) as a resistance (``inf`` = none)."""
    return math.inf if R_in <= 0.0 else R_in


def apparatus_preset_loop() -> dict[str, float]:
    """What the Arduino Due adds in the closed-loop experiments: 12-bit ADC, 0–3.3 V out."""
    return {"quantization": ADC_LSB, "u_max": V_REF}


def fit_first_order_load(k_fit: float = K_FIT1, T_fit: float = T_FIT1, R: float = R_NOMINAL,
                         C: float = C_NOMINAL) -> tuple[float, float]:
    """Load ``R_in`` [kΩ] and capacitor deviation [%] that turn the nominal circuit of
    fig. 1.1 into the fitted (1.2).

    With the load, ``E_o/E_i = k/(T s+1)``, ``k = R_in/(R+R_in)``, ``T = C (R ∥ R_in)``:
    ``k = 0.986`` needs ``R_in ≈ 141 kΩ``, and ``T = 2.2 s`` then a capacitor about 11.6 %
    above nominal (within its ±20 %). One explanation among many: the lecture only says
    the difference comes from component errors.
    """
    R_in = k_fit * R / (1.0 - k_fit)
    R_par = R * R_in / (R + R_in)
    C_true = T_fit / (R_par * _KOHM_UF)
    return R_in, (C_true / C - 1.0) * 100.0


def apparatus_preset_first_order() -> dict[str, float]:
    """Component errors and the ADC that reproduce the fitted (1.2) with the circuit."""
    R_in, c_dev = fit_first_order_load()
    return {"R_in": R_in, "C1_dev_pct": c_dev, "quantization": ADC_LSB}
