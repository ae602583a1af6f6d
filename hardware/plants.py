"""Simulated plants of the virtual device, stepped one sample at a time.

Each plant is the plant of a lecture scenario, built by that scenario exactly as sims
builds it (``get_scenario(id).build``), so the virtual device closes the loop around the
same model the simulation uses. The per-sample integration follows ``sims.engine``: the
plant is integrated over ``[t, t+Δt]`` with the actuator value held, exactly (ZOH,
``sims.blocks.zoh``) when linear, by RK4 substeps otherwise; the output goes through the
output delay line and the sensor (offset, noise, quantization).

The scenario's *input* dead time ``L = NΔt`` is not here: as in the lecture ("むだ時間は …
入力 v(t) を Arduino プログラムで遅延させることで作った") the program makes it, i.e. the
firmware's output delay line (SET_CONTROLLER ``output_delay_samples``, sent by the app from
``Setup.in_delay``). The virtual plant is the physical plant; ``dead_time_samples`` only
records the N the scenario's default parameters would ask the firmware for.

==============  ==========================  ==========================================
kind            scenario the plant is from  what
==============  ==========================  ==========================================
``cart``        ``fig5.14`` (ch. 5)         fig. 4.11 compensated cart ``v_0 → y``
                                            (5.1); optional drive dead zone [V] and
                                            encoder quantization; end stops at
                                            ±``TRACK_END``
``cart_delay``  ``fig6.5`` (ch. 6)          cart ``k/s`` driven by ``v`` [V] (6.24);
                                            end stops; the dead time L is the
                                            firmware's delay line
``rc``          ``fig2.4`` (ch. 1–3)        RC circuit ``k/((T_1 s+1)(T_2 s+1))``; the
                                            dead time ``L_0 = NΔt`` is the firmware's
``rc1``         ``fig1.2`` (ch. 1)          first-order RC circuit ``1/(Ts+1)`` on the
                                            RC board (apparatus ``rc``), open loop
``rc2``         ``fig1.4`` (ch. 1)          second-order RC circuit (1.3) on the RC
                                            board (apparatus ``rc``), open loop
``cart_drive``  ``fig4.7`` (ch. 4, 6)       drive ``ẏ = k u`` (4.1) with its dead zone,
                                            the voltage ``u`` straight to the driver
                                            (apparatus ``cart``), open loop
``tank``        ``fig13.5`` (ch. 12/13)     closed (integrating) tank with the physical
                                            level limits ``[0, H]``; the dead time is
                                            the firmware's
``tank_leaky``  ``fig14.6`` (ch. 14)        leaky tank ``k/(Ts+1)`` (14.28) in deviation
                                            variables around ``u = 0.8`` V,
                                            ``y(∞) = 0.07`` m, Δt = 1 s; level limits;
                                            its sensor reads the absolute level and
                                            its pump takes the absolute voltage (the
                                            firmware's operating point)
``pendulum``    ``fig7.6`` (ch. 7, 8)       inverted pendulum (7.1)–(7.3) on the
                                            velocity-loop cart ``v_0 → [r, θ]``, two
                                            encoders; it falls beyond ±π/2
``two_wheel``   ``fig16.5`` (ch. 16)        two-wheeled inverted pendulum (16.7)(16.8)
                                            with its wheel loop, ``v → [r, θ]``
``ball_beam``   ``fig9.11`` (ch. 9)         ball (9.1) on the beam whose drive is
                                            ``θ/u_0 = 1/s`` (9.5), ``u_0 → [r, θ]``
``crane``       ``fig15.10`` (ch. 15)       hoisting crane (15.4), (15.5) on the
                                            compensated cart, its rope under its own
                                            loop and schedule, ``u_r → [r, θ, L]``
``rotary``      ``smc-fig2`` (paper 001)    rotary inverted pendulum (1) with its motor
                                            (4), ``V → [φ, θ]``, two encoders; the
                                            disturbance torque is the plant's
``parallel``    ``parallel-fig13``          parallel rotary pendulum (11), two
                (paper 000)                 pendulums, ``u → [φ, θ_1, θ_2]``
==============  ==========================  ==========================================

A kind measures ``len(signals)`` outputs of the plant (``y[0 .. n-1]``, the SET_CONTROLLER
``n_y`` of its scenarios), each with the state window the app asks the firmware for.

Each kind is also an apparatus with its own **ceilings** (protocol v4, :attr:`PlantKind.ceilings`):
the virtual device gives them to its core (``cl_device_set_ceilings``) and reports them in
HELLO_REPLY, and a run can only narrow them. They are the kind's defaults: the clamp
``u_max``, the state windows; the hard limit ``u_fault`` is ten times the clamp (above every
controller output of the kind's scenarios at their defaults: at most 1.6 × ``u_max``, the
rotary pendulum's smc-fig5, clamped); ``max_run_s`` one hour (ch. 14's runs: three);
every kind is bipolar: the tanks' pump input goes negative in the lecture (fig. 13.7,
13.12: ``v ≥ −0.8`` V, the closed tank's pump runs backwards; ch. 14's ``v`` is a deviation
from 0.8 V). :data:`BOARDS` holds what differs on a real board wired to the apparatus.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from sims.blocks import quantize
from sims.engine import plant_integrator
from sims.plants import crane as crane_plant
from sims.plants import parallel_rotary as parallel_plant
from sims.plants import rotary_pendulum as rotary_plant
from sims.plants.ball_beam import BALL_OFF_BEAM, BEAM_STOP
from sims.plants.pendulum import FALLEN_ANGLE, RAIL_HALF_LENGTH
from sims.plants.tank import TankParams
from sims.plants.tank import sensor_voltage as level_sensor_voltage
from sims.plants.two_wheel import TRAVEL_LIMIT
from sims.runner import resolve_plant
from sims.scenarios import get_scenario
from sims.scenarios.ch13 import H_INIT as CLOSED_TANK_H_INIT

TANK = TankParams()  # ch. 14's operating point u = 0.8 V, h = 0.07 m (fig. 14.5)
TANK_H_INIT = CLOSED_TANK_H_INIT  # ch. 13: the absolute level y is measured from
TRACK_END = 0.3  # m: the cart track ends (the device's state window is set inside them)
BIPOLAR, UNIPOLAR = 0, 1  # apparatus polarity (protocol v4 HELLO_REPLY)
U_FAULT_FACTOR = 10.0  # the ceiling of the hard limit u_fault: this times the clamp's
MAX_RUN_S = 3600.0  # the longest run of an apparatus [s]
_STOP_MARGIN = 0.01  # m: the mechanical stops sit just beyond the track ends


@dataclass(frozen=True)
class PlantKind:
    """One simulated apparatus."""

    name: str
    scenario: str  # the scenario whose plant this is
    realism: dict[str, Any]  # plant settings (sims realism) by default
    # state window the app asks the firmware for (y_min, y_max) and the output clamp
    y_window: tuple[float, float]
    u_max: float
    unit_y: str
    unit_u: str
    description: dict[str, str] = field(default_factory=dict)
    # the measured signals as the scenario names them (None: its output signal), and the
    # state windows of those after the first
    signals: tuple[str, ...] | None = None
    more_windows: tuple[tuple[float, float], ...] = ()
    apparatus: str = ""  # the apparatus a real board for it reports ("" = the kind's name)
    polarity: int = BIPOLAR  # UNIPOLAR: the actuator takes u >= 0 only (a pump)
    max_run_s: float = MAX_RUN_S
    #: the operating point of a plant in deviation variables: the actuator value and the
    #: sensor reading that u = 0, y = 0 stand for. The firmware (0.4.1, SET_CONTROLLER's
    #: operating point) adds u_op to the output and subtracts y_op from the first sensor;
    #: the state windows (``y_window``) are on the sensor, i.e. absolute
    u_operating_point: float = 0.0
    y_operating_point: float = 0.0
    #: the plant setting y_op follows when the scenario lets it move (ch. 13's tank: the
    #: level y is measured from the initial level ``h_init``); "" for a fixed y_op
    y_operating_param: str = ""
    #: the first state is the measured level above y_op: the twin starts a run at the
    #: level the run's scenario starts from (the operator fills or drains the tank first)
    homes_to_level: bool = False
    #: scenarios of this apparatus the twin cannot stand in for, and why (the record
    #: would not be the scenario's)
    not_twinned: Mapping[str, str] = field(default_factory=dict)
    #: scenarios that name the measured signals otherwise (``signals`` by default)
    scenario_signals: Mapping[str, tuple[str, ...]] = field(default_factory=dict)

    def signals_for(self, scenario_id: str) -> tuple[str, ...] | None:
        """The measured signals as scenario ``scenario_id`` names them."""
        return self.scenario_signals.get(scenario_id, self.signals)

    def operating_point_for(self, plant: Mapping[str, Any]) -> tuple[float, float] | None:
        """``(u_op, y_op)`` of SET_CONTROLLER for a run with these plant settings, None for
        a plant in absolute variables."""
        y_op = self.y_operating_point
        if self.y_operating_param and self.y_operating_param in plant:
            y_op = float(plant[self.y_operating_param])
        if self.u_operating_point or y_op:
            return self.u_operating_point, y_op
        return None

    @property
    def operating_point(self) -> tuple[float, float] | None:
        """``(u_op, y_op)`` at the default plant settings (:meth:`operating_point_for`)."""
        return self.operating_point_for({})

    @property
    def n_signals(self) -> int:
        """Measured signals (sensors) of the apparatus."""
        return 1 if self.signals is None else len(self.signals)

    @property
    def windows(self) -> tuple[tuple[float, float], ...]:
        """One state window per measured signal."""
        return (self.y_window, *self.more_windows)

    @property
    def apparatus_name(self) -> str:
        return self.apparatus or self.name

    @property
    def ceilings(self) -> Ceilings:
        """The apparatus's own limits (protocol v4): a run can only narrow them. Around an
        operating point the actuator reaches ``|u_op| + u_max`` (ch. 14's pump: 1.6 V)."""
        return Ceilings(abs(self.u_operating_point) + self.u_max, U_FAULT_FACTOR * self.u_max,
                        self.max_run_s, self.polarity, self.windows)


@dataclass(frozen=True)
class Ceilings:
    """What an apparatus allows at most (``cl_device_set_ceilings``, HELLO_REPLY v4)."""

    u_max: float
    u_fault: float
    max_run_s: float
    polarity: int
    windows: tuple[tuple[float, float], ...]


KINDS: dict[str, PlantKind] = {
    "cart": PlantKind("cart", "fig5.14", {}, (-TRACK_END, TRACK_END), 0.1, "m", "m/s", {
        "ja": "図 4.11 の速度フィードバック補償された台車 (第 4・5 章、v_0 → y)",
        "en": "cart compensated by the velocity loop of fig. 4.11 (ch. 4, 5; v_0 → y)"},
        signals=("y",)),
    "cart_delay": PlantKind(
        "cart_delay", "fig6.5", {}, (-TRACK_END, TRACK_END), 3.3, "m", "V", {
            "ja": "駆動電圧 v で動く台車 k/s (第 6 章、むだ時間はファームウェアが作る)",
            "en": "cart k/s driven by the voltage v (ch. 6; the firmware makes the dead "
                  "time)"}, apparatus="cart"),
    "rc": PlantKind("rc", "fig2.4", {}, (-1.0, 6.0), 10.0, "V", "V", {
        "ja": "むだ時間のある RC 回路 2 次遅れ系 (第 1〜3 章)",
        "en": "second-order RC circuit with dead time (ch. 1–3)"}),
    # ch. 1's identification circuits on the same RC board (open loop: e_i -> e_o)
    "rc1": PlantKind("rc1", "fig1.2", {}, (-1.0, 6.0), 10.0, "V", "V", {
        "ja": "RC 回路 1 次遅れ系 (第 1 章、開ループの同定)",
        "en": "first-order RC circuit (ch. 1, open-loop identification)"}, apparatus="rc"),
    "rc2": PlantKind("rc2", "fig1.4", {}, (-1.0, 6.0), 10.0, "V", "V", {
        "ja": "RC 回路 2 次遅れ系 (第 1 章、開ループの同定)",
        "en": "second-order RC circuit (ch. 1, open-loop identification)"}, apparatus="rc"),
    # ch. 4/6's drive identification: the driver voltage u straight to the cart, y measured
    "cart_drive": PlantKind(
        "cart_drive", "fig4.7", {}, (-TRACK_END, TRACK_END), 3.3, "m", "V", {
            "ja": "駆動電圧 u で動く台車 ẏ = k u (第 4/6 章、開ループの同定)",
            "en": "cart ẏ = k u driven by the voltage u (ch. 4/6, open-loop "
                  "identification)"}, signals=("y",), apparatus="cart"),
    # ch. 13's loops measure y from the initial level h_init (0.05 m, a plant setting):
    # the firmware subtracts it from the sensor's absolute level (SET_CONTROLLER's
    # operating point); ch. 12's experiments are in absolute levels (no operating point)
    "tank": PlantKind("tank", "fig13.5", {"level_limits": True}, (-0.01, 0.2), 10.0, "m",
                      "V", {
                          "ja": "水位制限のある積分型タンク (第 12/13 章)",
                          "en": "integrating water tank with level limits (ch. 12/13)"},
                      signals=("y", "x"), y_operating_point=TANK_H_INIT,
                      y_operating_param="h_init", homes_to_level=True,
                      # fig. 12.5 draws the true level (12.1) as y; what the sensor gives is
                      # the level through (12.2)
                      scenario_signals={"fig12.5": ("y_lecture", "x")}),
    # ch. 14: the same tank with its orifice open, the scenarios in deviation variables
    # around the operating point u = 0.8 V, y(∞) = 0.07 m; the sensor reads the level
    # h = 0.07 + y, whose window is the tank's [−0.01, 0.2] m (H = 0.2); |v| ≤ 0.8 keeps
    # the pump voltage 0.8 + v in [0, 1.6] V; Δt = 1 s, runs of up to 10 000 s (the
    # scenarios' longest)
    "tank_leaky": PlantKind(
        "tank_leaky", "fig14.6", {"level_limits": True}, (-0.01, 0.2), 0.8, "m", "V", {
            "ja": "流出孔のあるタンク (第 14 章、u = 0.8 V, y = 0.07 m からの偏差)",
            "en": "leaky water tank (ch. 14; deviations from u = 0.8 V, y = 0.07 m)"},
        apparatus="tank", max_run_s=3 * MAX_RUN_S, u_operating_point=TANK.u_op,
        y_operating_point=TANK.h_op, homes_to_level=True, not_twinned={
            "fig14.5": "its twin is the linear leaky tank (14.1) of ch. 14's loops; fig. "
                       "14.5 simulates the Torricelli tank (12.5) its record is compared "
                       "with: run it on the real tank"}),
    # the run stops where the lecture's does: θ beyond ±π/2 (fallen) or the cart at its rail
    "pendulum": PlantKind(
        "pendulum", "fig7.6", {}, (-RAIL_HALF_LENGTH, RAIL_HALF_LENGTH), 1.0, "m", "m/s", {
            "ja": "速度フィードバックの台車に載った倒立振子 (第 7・8 章、v_0 → [r, θ])",
            "en": "inverted pendulum on the velocity-loop cart (ch. 7, 8; v_0 → [r, θ])"},
        ("r_cart", "theta"), ((-FALLEN_ANGLE, FALLEN_ANGLE),)),
    "two_wheel": PlantKind(
        "two_wheel", "fig16.5", {}, (-TRAVEL_LIMIT, TRAVEL_LIMIT), 10.0, "m", "m/s", {
            "ja": "二輪倒立振子 (第 16 章、v → [r, θ])",
            "en": "two-wheeled inverted pendulum (ch. 16; v → [r, θ])"},
        ("r_wheel", "theta"), ((-FALLEN_ANGLE, FALLEN_ANGLE),)),
    # the ball leaves the beam beyond ±0.5 m, the beam stops at ±0.2 rad; the drive's
    # angular velocity command is clamped at 1 rad/s (ASSUMED: |θ| ≤ 0.05 under |v| ≤ 0.05
    # needs a few tenths of rad/s)
    "ball_beam": PlantKind(
        "ball_beam", "fig9.11", {}, (-BALL_OFF_BEAM, BALL_OFF_BEAM), 1.0, "m", "rad/s", {
            "ja": "ビームの駆動系を補償したボールビーム系 (第 9 章、u_0 → [r, θ])",
            "en": "ball and beam behind its compensated beam drive (ch. 9; u_0 → [r, θ])"},
        ("r", "theta"), ((-BEAM_STOP, BEAM_STOP),)),
    # the cart at its rail ends, the load swung beyond ±π/2 or the rope outside what the
    # hoist can do; the cart's velocity command is clamped at 1 m/s (ASSUMED: the moves of
    # ch. 15.3 need 0.2 m/s). The rope's own loop and its schedule are part of the plant
    # (ch. 15.3: "ロープ長は台車の制御に無関係に制御される"): the firmware runs the cart's law.
    "crane": PlantKind(
        "crane", "fig15.10", {}, (-crane_plant.RAIL_HALF_LENGTH, crane_plant.RAIL_HALF_LENGTH),
        1.0, "m", "m/s", {
            "ja": "ロープ長が変わる巻上げ式クレーン (第 15 章、u_r → [r, θ, L])",
            "en": "hoisting crane whose rope length changes (ch. 15; u_r → [r, θ, L])"},
        ("r", "theta", "L"), ((-FALLEN_ANGLE, FALLEN_ANGLE), (0.05, crane_plant.ROPE_STOP))),
    # seed 001's rotary pendulum: two encoders (the velocities are the law's own, sec. 7.2);
    # the run stops when the pendulum has fallen or the arm has turned a full turn either
    # way (ASSUMED: the cable of the pendulum's encoder); the motor voltage clamped at 12 V
    # (ASSUMED: the paper's laws ask for less than 6 V)
    "rotary": PlantKind(
        "rotary", "smc-fig2", {}, (-2 * math.pi, 2 * math.pi), 12.0, "rad", "V", {
            "ja": "モータで駆動する回転型倒立振子 (論文 001、V → [φ, θ])",
            "en": "motor-driven rotary inverted pendulum (paper 001; V → [φ, θ])"},
        ("phi", "theta"), ((-rotary_plant.FALLEN_ANGLE, rotary_plant.FALLEN_ANGLE),)),
    # seed 000's parallel pendulum: three encoders (36), the 15 V saturation of sec. 5.4;
    # the arm a turn either way, as the rotary pendulum's (ASSUMED)
    "parallel": PlantKind(
        "parallel", "parallel-fig13", {}, (-2 * math.pi, 2 * math.pi), 15.0, "rad", "V", {
            "ja": "アームに二本の振子を持つ並列回転型倒立振子 (論文 000、u → [φ, θ_1, θ_2])",
            "en": "parallel rotary pendulum, two pendulums on one arm (paper 000; "
                  "u → [φ, θ_1, θ_2])"},
        ("phi", "theta_1", "theta_2"),
        ((-parallel_plant.FALLEN_ANGLE, parallel_plant.FALLEN_ANGLE),) * 2),
}


#: the real boards the sketch builds (``make_apparatus()`` of
#: ``firmware/control_lab/control_lab.ino``, hardware/WIRING.md §5), whose ceilings differ
#: from their virtual twins': the cart board drives the cart's motor driver (u in V: the
#: fig. 4.11 cascade and the ch. 6 voltage v; its virtual twin ``cart`` is the compensated
#: cart, u = v_0 in m/s); the RC board takes u ≥ 0 only (unipolar: the stage drives the
#: circuit directly); the tank's gear pump fills and drains (bipolar, §12.2).
#: ``tests/test_hardware_upload.py`` checks this table against the sketch's.
BOARDS: dict[str, Ceilings] = {
    "cart": Ceilings(10.0, 10.0, 600.0, BIPOLAR, ((-TRACK_END, TRACK_END),)),
    "pendulum": Ceilings(10.0, 10.0, 600.0, BIPOLAR,
                         ((-RAIL_HALF_LENGTH, RAIL_HALF_LENGTH), (-math.pi / 2, math.pi / 2))),
    "tank": Ceilings(10.0, 10.0, 10800.0, BIPOLAR, ((-0.05, 0.2),)),
    "rc": Ceilings(3.3, 3.3, 600.0, UNIPOLAR, ((-1.0, 6.0),)),
}


def board_ceilings(apparatus: str) -> Ceilings | None:
    """The ceilings of a real board wired to ``apparatus`` (None: not described)."""
    if apparatus in BOARDS:
        return BOARDS[apparatus]
    kind = next((k for k in KINDS.values() if k.apparatus_name == apparatus), None)
    return None if kind is None else kind.ceilings


class VirtualPlant:
    """A scenario's plant integrated sample by sample at the device's Δt.

    Parameters
    ----------
    kind : str
        ``cart``, ``rc`` or ``tank``.
    realism : dict, optional
        sims plant settings (e.g. ``{"dead_zone": 0.12}`` for the cart); merged over the
        kind's defaults.
    """

    def __init__(self, kind: str, realism: dict[str, Any] | None = None):
        if kind not in KINDS:
            raise KeyError(f"unknown virtual plant {kind!r}; choose from {sorted(KINDS)}")
        self.kind = KINDS[kind]
        self.scenario = get_scenario(self.kind.scenario)
        self.realism = {**self.kind.realism, **(realism or {})}
        self.plant_values = resolve_plant(self.scenario, dict(self.realism))
        self.values = {p.name: p.value for p in self.scenario.params}
        # what u = 0, y = 0 of the model stand for at the sensor and the actuator
        self.u_op, self.y_op = self.kind.operating_point_for(self.plant_values) or (0.0, 0.0)
        #: the absolute level a tank starts the next run at (None: the model's own x0)
        self.home_level: float | None = None
        self.dt = 0.0
        self.x = np.zeros(0)
        self.configure(self.scenario.dt)

    # ------------------------------------------------------------------ setup

    def configure(self, dt: float) -> None:
        """(Re)build the plant for sample period ``dt``; the plant state is kept."""
        if dt == self.dt:
            return
        setup = self.scenario.build(self.values, self.plant_values, dt, dt * 10)
        p = setup.plant
        self.model = p
        self.pp = np.ascontiguousarray(np.asarray(p.p, float))
        self.linear = bool(p.linear)
        self.integrate = plant_integrator(p, dt)
        # compile the integrator and the output now (numba compiles at the first call):
        # the constructor runs before the port is opened; in the device thread the
        # compilation would hold the GIL while the host waits for HELLO_REPLY
        x_scratch, u_scratch = np.array(p.x0, float, copy=True), np.zeros(p.nu)
        self.integrate(x_scratch, u_scratch)
        p.output(x_scratch, u_scratch, self.pp, np.zeros(p.ny))
        # the input dead time is the firmware's (output delay line), not the plant's
        self.dead_time_samples = int(setup.in_delay)
        self.out_delay = int(setup.out_delay)
        s = setup.sensor
        ny = p.ny
        self.offset = np.broadcast_to(np.asarray(s.offset, float), (ny,)).copy() \
            if s is not None else np.zeros(ny)
        self.quant = np.broadcast_to(np.asarray(s.quantization, float), (ny,)).copy() \
            if s is not None else np.zeros(ny)
        self.noise_std = np.asarray(s.noise_std, float) if s is not None else np.zeros(ny)
        self.noise_seed = int(s.noise_seed) if s is not None else 0
        self.ny = ny
        keep = self.x if self.x.shape[0] == p.nx else None
        self.dt = dt
        self.reset()
        if keep is not None:
            self.x = keep

    def reset(self) -> None:
        """Back to the initial state (the operator homes the cart / refills the tank)."""
        p = self.model
        self.x = np.ascontiguousarray(np.array(p.x0, float, copy=True))
        if self.kind.homes_to_level and self.home_level is not None:
            self.x[0] = self.home_level - self.y_op  # the level above the operating point
        self.ua = np.zeros(p.nu)
        self.y = np.zeros(self.ny)
        self.ybuf = np.zeros(max(self.out_delay, 1))
        self.yi = 0
        self.rng = np.random.default_rng(self.noise_seed) if np.any(self.noise_std > 0) \
            else None
        self.k = 0

    # ------------------------------------------------------------------ sample

    def measure(self) -> float:
        """The first sensor reading at the current sample (engine order: output, delay,
        sensor)."""
        return self.measure_all()[0]

    def measure_all(self) -> list[float]:
        """Every sensor reading of the kind's measured signals at the current sample."""
        self.model.output(self.x, self.ua, self.pp, self.y)
        n = min(self.kind.n_signals, self.ny)
        ys = [float(v) for v in self.y[:n]]
        if self.out_delay > 0:  # single-output kinds only (a measured dead time)
            old = float(self.ybuf[self.yi])
            self.ybuf[self.yi] = ys[0]
            self.yi = (self.yi + 1) % self.out_delay
            ys[0] = old
        noise = np.zeros(self.ny)
        if self.rng is not None:
            noise = self.rng.standard_normal(self.ny) * self.noise_std
        # the sensor reads the absolute value: y_op + the model's deviation (ch. 13, 14)
        if self.y_op:
            ys[0] += self.y_op
        out = [float(quantize(ys[i] + self.offset[i] + noise[i], self.quant[i]))
               for i in range(n)]
        if self.kind.signals == ("y", "x"):  # the tank's raw reading x = A0/500 (fig. 12.4)
            out.append(float(level_sensor_voltage(out[0])[0]))  # the inverse of (12.2)
        return out

    def advance(self, u: float) -> None:
        """Integrate over one Δt with the actuator value ``u`` held (the firmware's output,
        already delayed by its output delay line): the absolute actuator value, whose
        deviation from the operating point drives a model in deviation variables."""
        self.ua[0] = u - self.u_op if self.u_op else u
        self.integrate(self.x, self.ua)
        stop = TRACK_END + _STOP_MARGIN
        if self.kind.name == "cart":  # mechanical end stops (x[0] is the position)
            self.x[0] = min(max(self.x[0], -stop), stop)
        elif self.kind.name == "cart_delay":  # k/s: the position is y = k x[0]
            y = self.position()
            if abs(y) > stop:
                self.x[0] *= stop / abs(y)
        self.k += 1

    def position(self) -> float:
        """The true (unmeasured) plant output now."""
        self.model.output(self.x, self.ua, self.pp, self.y)
        return float(self.y[0])
