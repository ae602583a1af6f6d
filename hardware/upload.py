"""What a run sends to the firmware, built from a scenario exactly as sims builds it.

``get_scenario(id).build(values, plant, dt, duration)`` gives the Setup; its
``controller.params`` are the packed parameters of SET_CONTROLLER (PROTOCOL.md §5) and its
step names the firmware controller through the step's controller card
(:func:`sims.controllers.cards.for_step`); its ``in_delay`` is SET_CONTROLLER's
``output_delay_samples`` N (the plant's dead time ``L = NΔt`` is made by the firmware, as
the lecture's Arduino program makes it); its declared reference
(``Setup.reference_spec``) becomes one SET_REFERENCE generator; the plant kind gives the
default SET_LIMITS (within the ceilings the device reports in HELLO_REPLY: a run's limits
can only narrow the apparatus's own, :func:`check_limits`). Nothing here talks to a
device: :func:`build_upload` is a pure function of the run request and the device's
HELLO_REPLY, and the app's serial bridge sends what it returns. The app never clamps or
changes an output itself: it asks the firmware for limits and reports what the firmware
does.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hardware import protocol as pr
from hardware.plants import KINDS, board_ceilings
from sims import encoding
from sims.controllers.cards import CARDS, for_step
from sims.references import ReferenceSpec
from sims.runner import identify_record, validate_request
from sims.scenarios import get_scenario
from sims.scenarios.base import FrequencyData, Scenario, Setup, experiment_scenario

#: sims scenario plant -> virtual plant kind (its default limits and its virtual port)
PLANT_KINDS = {"cart": "cart", "cart_delay": "cart_delay", "rc2_delay": "rc", "tank": "tank",
               "rc1": "rc1", "rc2": "rc2", "cart_drive": "cart_drive",
               "cart_velocity_loop": "cart",
               "tank_leaky": "tank_leaky",
               "cart_pendulum": "pendulum", "two_wheel": "two_wheel", "ball_beam": "ball_beam",
               "crane": "crane", "rotary_pendulum": "rotary",
               "parallel_rotary": "parallel"}
#: plants that are another scenario's plant with a different figure drawn around it, and
#: the scenario signal that is then the actuator: the compensated cart of fig. 4.11,
#: v_0 → y, of figs. 4.12–4.14 is ch. 5's "cart" (both sims.plants.cart.velocity_loop),
#: its actuator the velocity command v_0 (on a real cart the firmware's velocity loop
#: drives the motor and records the driver voltage u)
SAME_PLANT = {"cart_velocity_loop": ("cart", "v0")}
#: apparatus names of a board that does not say what it is wired to (refused for a run:
#: the app cannot tell whether the scenario is for its apparatus)
ANY_APPARATUS = ("", "generic")

LIMIT_KEYS = ("u_max", "u_fault", "y_min", "y_max", "watchdog_ms")
#: SET_LIMITS of a plant without a kind: the firmware's own defaults (u_fault 0: the
#: apparatus's ceiling)
DEFAULT_LIMITS = {"u_max": 10.0, "u_fault": 0.0, "y_min": -math.inf, "y_max": math.inf,
                  "watchdog_ms": float(pr.WATCHDOG_DEFAULT_MS)}
#: ``u_max`` with the cascade: the outer output goes through the velocity loop to the
#: driver, whose voltage the clamp then bounds [V]
CASCADE_U_MAX = 10.0

_REF_KINDS = {"constant": pr.Ref.CONSTANT, "step": pr.Ref.STEP, "square": pr.Ref.SQUARE,
              "sine": pr.Ref.SINE, "sweep": pr.Ref.SWEEP}


class UploadError(ValueError):
    """The run cannot go to this device; ``str`` is the reason (422)."""


class LimitError(UploadError):
    """Limits of a run request outside what the device allows; ``errors`` are entries in
    the app's 422 shape (``loc, field, value, msg, allowed, type``), one per bad field."""

    def __init__(self, errors: list[dict[str, Any]]):
        super().__init__("; ".join(e["msg"] for e in errors))
        self.errors = errors


def _limit_entry(key: str, value: Any, msg: str, allowed: dict[str, Any],
                 type_: str = "limit_range") -> dict[str, Any]:
    # the shape of app.services.validation.error_entry (hardware/ does not import the app);
    # JSON has no inf: an unbounded side of a range is null, a non-finite value its repr
    if isinstance(value, float) and not math.isfinite(value):
        value = repr(value)
    clean = {k: (v if not isinstance(v, float) or math.isfinite(v) else None)
             for k, v in allowed.items()}
    return {"loc": ["limits", key], "field": key, "value": value,
            "msg": f"limits.{key}: {msg}", "allowed": clean, "type": type_}


def _number(value: Any) -> float | None:
    """``value`` as a float if it is a real number (not a bool, not a string)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return None
    return float(value)


def check_limits(limits: dict[str, Any] | None, hello: pr.HelloReply,
                 defaults: dict[str, float], u_op: float = 0.0) -> dict[str, float]:
    """The run's SET_LIMITS fields: ``defaults`` overridden by the request's ``limits``.

    Every requested field must be a finite number within the protocol v4 range and the
    ceilings of ``hello`` (a run can only narrow the apparatus's limits): ``0 < u_max ≤``
    the ceiling, ``0 ≤ u_fault ≤`` the ceiling (0: the ceiling), ``watchdog_ms`` an integer
    in the device's range (100…1000 ms), ``y_min < y_max`` inside the ceiling window of the
    first signal. Around an operating point ``u_op`` the clamp acts on the deviation and
    the actuator reaches ``|u_op| + u_max``: ``u_max ≤`` the ceiling ``− |u_op|``.
    :class:`LimitError` lists every violation (field and allowed range).
    """
    errors: list[dict[str, Any]] = []
    lim = dict(defaults)
    given = dict(limits or {})
    for key in given:
        if key not in LIMIT_KEYS:
            errors.append(_limit_entry(key, given[key], f"unknown limit {key!r} (allowed: "
                                       f"{', '.join(LIMIT_KEYS)})", {}, "unknown_limit"))
    lo_c, hi_c = hello.ceiling_window(0)
    u_room = hello.u_max_ceiling - abs(u_op)
    ranges: dict[str, tuple[float, float, str]] = {
        "u_max": (0.0, u_room, f"> 0 and ≤ the apparatus's ceiling "
                  f"{hello.u_max_ceiling:g}" + (f" less the operating point {abs(u_op):g}"
                                                if u_op else "")),
        "u_fault": (0.0, hello.u_fault_ceiling, f"between 0 (the apparatus's ceiling) and "
                    f"{hello.u_fault_ceiling:g}"),
        "watchdog_ms": (float(hello.watchdog_min_ms), float(hello.watchdog_max_ms),
                        f"an integer between {hello.watchdog_min_ms} and "
                        f"{hello.watchdog_max_ms} ms"),
        "y_min": (lo_c, hi_c, f"finite, within the apparatus's window [{lo_c:g}, {hi_c:g}]"),
        "y_max": (lo_c, hi_c, f"finite, within the apparatus's window [{lo_c:g}, {hi_c:g}]"),
    }
    for key in LIMIT_KEYS:
        if key not in given:
            continue
        raw = given[key]
        lo, hi, rule = ranges[key]
        allowed: dict[str, Any] = {"min": lo, "max": hi}
        if key == "watchdog_ms":
            allowed["unit"] = "ms"
        if key == "u_max":
            allowed["exclusive_min"] = True
        x = _number(raw)
        ok = x is not None and math.isfinite(x) and lo <= x <= hi
        if ok and key == "u_max":
            ok = x > 0.0
        if ok and key == "watchdog_ms":
            ok = x == int(x)
        if not ok:
            errors.append(_limit_entry(key, raw, f"{raw!r} must be {rule}", allowed))
            continue
        lim[key] = float(x)
    bad = {e["field"] for e in errors}
    if not {"y_min", "y_max"} & bad and not lim["y_min"] < lim["y_max"]:
        key = "y_min" if "y_min" in given else "y_max"
        errors.append(_limit_entry(key, given.get(key), f"y_min ({lim['y_min']:g}) must be "
                                   f"below y_max ({lim['y_max']:g})",
                                   {"min": lo_c, "max": hi_c}))
    if errors:
        raise LimitError(errors)
    return lim


def _firmware_release(firmware: str) -> tuple[int, ...]:
    """``(0, 4, 1)`` of ``"control-lab-fw 0.4.1"``; ``()`` for a name this app cannot read
    (older than any release)."""
    try:
        return tuple(int(x) for x in firmware.rsplit(" ", 1)[-1].split("."))
    except ValueError:
        return ()


def _narrow(window: tuple[float, float], ceiling: tuple[float, float]) -> tuple[float, float]:
    return max(window[0], ceiling[0]), min(window[1], ceiling[1])


@dataclass
class Upload:
    """Everything one run sends, plus what the overlay simulation needs."""

    scenario: str
    values: dict[str, Any]
    plant: dict[str, Any]
    duration: float
    dt: float
    dt_us: int
    controller: str
    controller_id: int
    params: list[float]
    cascade: tuple[float, float] | None
    reference: tuple[int, float, float]
    limits: dict[str, float]
    n_samples: int  # also SET_LIMITS max_samples: the firmware ends the run by itself
    signal_map: dict[str, str] = field(default_factory=dict)
    output_delay: int = 0  # N: controller output -> actuator delay of the firmware
    n_y: int = 1  # measured signals (SET_CONTROLLER n_y, values per TELEMETRY sample)
    #: SET_LIMITS state window of each measured signal (``limits`` y_min/y_max: the first)
    windows: list[tuple[float, float]] = field(default_factory=list)
    #: SET_REFERENCE v4's offset c and sweep rate d (r = c + shape; 0, 0: v3's samples)
    reference_cd: tuple[float, float] = (0.0, 0.0)
    #: SET_CONTROLLER's operating point (u_op, y_op) (0.4.1): the actuator gets u_op + u,
    #: the controller and the telemetry see y − y_op; None: absolute variables
    operating_point: tuple[float, float] | None = None
    #: the absolute level a tank must start the run at (the scenario's initial state: the
    #: operator fills or drains it first; a virtual tank starts there); None: not a tank
    initial_level: float | None = None

    @property
    def max_samples(self) -> int:
        """SET_LIMITS ``max_samples``: the run's samples (the firmware stops after them)."""
        return self.n_samples

    def meta(self) -> dict[str, Any]:
        kind, a, b = self.reference
        ref: dict[str, Any] = {"kind": pr.Ref(kind).name.lower(), "a": a, "b": b}
        if any(self.reference_cd):
            ref.update(c=self.reference_cd[0], d=self.reference_cd[1])
        return {
            "params": self.values, "plant": self.plant, "duration": self.duration,
            "dt_us": self.dt_us, "controller": self.controller,
            "controller_params": encoding.clean(list(self.params)),  # inf (no limit): null
            "cascade": list(self.cascade) if self.cascade else None,
            "operating_point": (None if self.operating_point is None else
                                {"u": self.operating_point[0], "y": self.operating_point[1]}),
            "initial_level": self.initial_level,
            "output_delay_samples": self.output_delay,
            "reference": ref,
            "limits": encoding.clean(self.limits),
            "windows": encoding.clean([list(w) for w in self.windows]),
            "n_y": self.n_y,
            "n_target": self.n_samples, "signal_map": self.signal_map,
        }


#: the ceilings of the core's "generic" apparatus (device.hpp's Apparatus defaults: u_max
#: 10, u_fault 10, 3600 s, no windows, bipolar; test_firmware_hello_is_the_cores compares
#: them with the core's own HELLO_REPLY)
GENERIC_CEILINGS = {"polarity": pr.BIPOLAR, "u_max_ceiling": 10.0, "u_fault_ceiling": 10.0,
                    "max_run_s": 3600.0, "windows": ()}


def firmware_hello() -> pr.HelloReply:
    """The HELLO_REPLY of the firmware this app ships (0.4), from the controller cards.

    What the core answers before it is told what it is wired to (the apparatus
    "generic": every sensor, the generic ceilings); a real board names its apparatus
    (:func:`board_hello`), and a run refuses one that does not
    (``tests/test_hardware_upload.py`` compares this with the core's own reply).
    """
    controllers = {c.name: (c.wire_id, c.n_params[0], c.n_params[1],
                            0xFF if c.dt_index is None else c.dt_index) for c in CARDS}
    return pr.HelloReply(pr.PROTOCOL_VERSION, pr.FIRMWARE_VERSION, pr.DT_MIN_US, pr.DT_MAX_US,
                         pr.MAX_PAYLOAD, pr.State.DISARMED, controllers, pr.MAX_OUTPUT_DELAY,
                         pr.MAX_SIGNALS, pr.MAX_SIGNALS, "generic",
                         watchdog_min_ms=pr.WATCHDOG_MIN_MS,
                         watchdog_max_ms=pr.WATCHDOG_MAX_MS, **GENERIC_CEILINGS)


def board_hello(apparatus: str) -> pr.HelloReply | None:
    """The HELLO_REPLY of the shipped firmware built for a board wired to ``apparatus``
    (its sensors and ceilings: :func:`hardware.plants.board_ceilings`); None if no such
    apparatus is described. The scenario list's "runnable on a real device" is decided
    with it."""
    ceil = board_ceilings(apparatus)
    kind = next((k for k in KINDS.values() if k.apparatus_name == apparatus), None)
    if ceil is None or kind is None:
        return None
    sensors = max(k.n_signals for k in KINDS.values() if k.apparatus_name == apparatus)
    return dataclasses.replace(firmware_hello(), apparatus=apparatus, sensors=sensors,
                               polarity=ceil.polarity, u_max_ceiling=ceil.u_max,
                               u_fault_ceiling=ceil.u_fault, max_run_s=ceil.max_run_s,
                               windows=tuple(ceil.windows))


def virtual_hello(kind: str) -> pr.HelloReply:
    """The HELLO_REPLY of ``virtual:<kind>`` (the virtual device's apparatus and
    ceilings), without starting one."""
    k = KINDS[kind]
    c = k.ceilings
    return dataclasses.replace(firmware_hello(), apparatus=k.apparatus_name,
                               sensors=k.n_signals, polarity=c.polarity,
                               u_max_ceiling=c.u_max, u_fault_ceiling=c.u_fault,
                               max_run_s=c.max_run_s, windows=tuple(c.windows))


def reference_generator(spec: ReferenceSpec | None, ref: np.ndarray, dt: float
                        ) -> tuple[int, float, float]:
    """SET_REFERENCE ``(kind, a, b)`` of the scenario's declared reference (a sweep's rate
    ``d`` is :attr:`Upload.reference_cd`'s second value).

    A step at ``b ≤ 0`` is sent as the constant ``a``: from START (``t = 0``) on the
    samples are the same. ``ref`` (the Setup's samples) must be the declaration's samples
    at ``t = kΔt``, or the scenario declared something else than it simulates.
    """
    ref = np.asarray(ref, float)
    if ref.ndim == 2:
        # a further column that stays 0 (a tank's inflow q_d) asks the device for nothing
        if ref.shape[1] != 1 and np.any(ref[:, 1:] != 0.0):
            raise UploadError(f"the scenario has {ref.shape[1]} references; the firmware "
                              "generates one")
        ref = ref[:, 0]
    if spec is None:
        raise UploadError("the scenario's reference is not a constant, step, square wave, "
                          "sine or sine sweep the firmware can generate (SET_REFERENCE)")
    if not np.array_equal(spec.samples(np.arange(len(ref)) * dt), ref):
        raise UploadError(f"the scenario's reference differs from the {spec.kind} it "
                          "declares (Setup.reference_spec)")
    if spec.kind == "step" and spec.b <= 0.0:
        return int(pr.Ref.CONSTANT), spec.a, 0.0
    return int(_REF_KINDS[spec.kind]), spec.a, spec.b


def plant_and_actuator(scenario: Scenario) -> tuple[str, str]:
    """The scenario's plant as a virtual device simulates it, and the scenario signal the
    device's actuator value is (:data:`SAME_PLANT`; else the scenario's own)."""
    return SAME_PLANT.get(scenario.plant, (scenario.plant, scenario.input_signal))


def cascade_default(scenario: Scenario, virtual_kind: str | None) -> bool:
    """The fig. 4.11 velocity loop on the device by default: a real device running a
    compensated-cart scenario (ch. 5's loops, figs. 4.12–4.14: the output ``v_0`` is the
    compensated cart's input); never ``virtual:cart``, whose plant is already the
    compensated cart."""
    if virtual_kind is not None:
        return False
    return plant_and_actuator(scenario) in (("cart", "v"), ("cart", "v0"))


def default_limits(scenario: Scenario, cascade: bool,
                   hello: pr.HelloReply | None = None, absolute: bool = False
                   ) -> dict[str, float]:
    """SET_LIMITS of the scenario's plant kind (:data:`hardware.plants.KINDS`), narrowed
    to the ceilings of ``hello`` (the defaults never exceed what the device allows).
    ``absolute``: a run without the kind's operating point (fig. 14.5's absolute pump
    voltage), whose output may reach the whole ceiling ``|u_op| + u_max``."""
    lim = dict(DEFAULT_LIMITS)
    pk = KINDS.get(PLANT_KINDS.get(scenario.plant, ""))
    if pk is not None:
        u_max = pk.ceilings.u_max if absolute else pk.u_max
        lim.update(y_min=pk.y_window[0], y_max=pk.y_window[1],
                   u_max=CASCADE_U_MAX if cascade else u_max)
    if hello is not None:
        lim["u_max"] = min(lim["u_max"], hello.u_max_ceiling)
        lim["y_min"], lim["y_max"] = _narrow((lim["y_min"], lim["y_max"]),
                                             hello.ceiling_window(0))
        lim["watchdog_ms"] = float(min(max(lim["watchdog_ms"], hello.watchdog_min_ms),
                                       hello.watchdog_max_ms))
    return lim


def _input_goes_negative(setup: Setup, dt: float, u_op: float = 0.0) -> float | None:
    """The lowest simulated actuator value of the run (``u_op`` + the simulated input
    around an operating point) if it is negative, else None."""
    from sims.engine import simulate

    sim = simulate(setup.plant, setup.controller, setup.ref, dt, sensor=setup.sensor,
                   in_delay=setup.in_delay, out_delay=setup.out_delay)
    u = np.asarray(sim.u_applied, float)
    low = u_op + (float(np.nanmin(u[:, 0] if u.ndim == 2 else u)) if u.size else 0.0)
    return low if low < 0.0 else None


def _initial_level(setup: Setup, operating_point: tuple[float, float] | None) -> float:
    """The absolute level the run's scenario starts from: its plant's first output at
    ``x0`` (a deviation from ``y_op`` when the run has an operating point)."""
    p = setup.plant
    y = np.zeros(p.ny)
    p.output(np.asarray(p.x0, float), np.zeros(p.nu), np.asarray(p.p, float), y)
    return float(y[0]) + (operating_point[1] if operating_point else 0.0)


def plan_upload(sc: Scenario, values: dict[str, Any], plant_values: dict[str, Any],
                duration: float, setup: Setup, hello: pr.HelloReply, *,
                virtual_kind: str | None, cascade: bool | None = None,
                limits: dict[str, float] | None = None) -> Upload:
    """The upload of a built Setup for the device that sent ``hello`` (UploadError if the
    firmware cannot run it)."""
    ctrl = setup.controller
    card = for_step(ctrl.step)
    offered = sorted(hello.controllers)
    if card is None:
        raise UploadError(f"the controller of {sc.id} ({getattr(ctrl.step, '__name__', '?')})"
                          f" is not offered by firmware {hello.firmware!r} "
                          f"(offers: {', '.join(offered)})")
    name = card.name
    if name not in hello.controllers:
        raise UploadError(f"firmware {hello.firmware!r} does not offer controller {name!r} "
                          f"(offers: {', '.join(offered)})")
    cid, lo, hi, _ = hello.controllers[name]
    packed = [float(p) for p in np.asarray(ctrl.params, float)]
    if not lo <= len(packed) <= hi:
        raise UploadError(f"controller {name!r} takes {lo}…{hi} parameters; the scenario "
                          f"builds {len(packed)}")
    kind = KINDS.get(PLANT_KINDS.get(sc.plant, ""))
    wired = hello.apparatus
    if kind is None:  # no sensors, state windows or limits to give the firmware
        raise UploadError(f"no apparatus is described for the {sc.plant!r} plant of {sc.id} "
                          "(its sensors, limits and virtual twin): it runs in simulation only")
    if virtual_kind is None and wired in ANY_APPARATUS:
        raise UploadError(f"this board does not say what it is wired to (apparatus "
                          f"{wired or '(none)'!r}): flash the sketch built for its apparatus "
                          f"(hardware/README.md); {sc.id} runs on the "
                          f"{kind.apparatus_name!r} ({kind.description['en']})")
    # a scenario in the kind's deviation variables (ch. 13's loops from h_init, ch. 14's
    # around u = 0.8 V, y = 0.07 m): the firmware subtracts y_op from the sensor and adds
    # u_op to the output (SET_CONTROLLER, 0.4.1). Figs. 12.6 and 14.5 draw the same tank
    # in absolute variables (their input is u, not the deviation v): sent as they are
    operating_point = None
    if plant_and_actuator(sc) == plant_and_actuator(get_scenario(kind.scenario)):
        operating_point = kind.operating_point_for(plant_values)
    if operating_point is not None and _firmware_release(hello.firmware) < (0, 4, 1):
        raise UploadError(f"{sc.id} works in deviations from the operating point "
                          f"u = {operating_point[0]:g} {kind.unit_u}, y = "
                          f"{operating_point[1]:g} {kind.unit_y}; firmware "
                          f"{hello.firmware!r} cannot add it (0.4.1 can)")
    if wired not in ANY_APPARATUS and wired != kind.apparatus_name:
        raise UploadError(f"this device is wired to the {wired!r} apparatus; {sc.id} runs on "
                          f"the {kind.apparatus_name!r} ({kind.description['en']})")
    n_y = card.n_signals(packed)
    if n_y > kind.n_signals:  # e.g. a simulation feeding back velocities no encoder gives
        raise UploadError(f"{sc.id} feeds back {n_y} signals at these parameters; "
                          f"the {kind.apparatus_name!r} apparatus measures {kind.n_signals} "
                          f"({', '.join(kind.signals or (sc.output_signal,))})")
    # further measured signals the scenario draws are recorded too (fig. 12.5: the tank's
    # raw reading x beside the level), though the controller does not use them
    drawn = {sig.name for sig in sc.signals}
    read = n_y
    names = kind.signals_for(sc.id) or ()
    n_y = max([n_y, *(i + 1 for i, name in enumerate(names) if name in drawn)])
    if n_y > read and _firmware_release(hello.firmware) < (0, 4, 2):
        raise UploadError(f"{sc.id} records {n_y} signals ({', '.join(names)}); "
                          f"firmware {hello.firmware!r} records only those its controller "
                          "reads (0.4.2 records more)")
    if n_y > hello.sensors or n_y > hello.max_signals:
        raise UploadError(f"{sc.id} measures {n_y} signals; the device's apparatus "
                          f"{wired or '?'!r} has {hello.sensors} sensor(s)")
    dt = float(sc.dt)
    dt_us = int(round(dt * 1e6))
    if not hello.dt_min_us <= dt_us <= hello.dt_max_us:
        raise UploadError(f"Δt = {dt_us} µs is outside the firmware's "
                          f"{hello.dt_min_us}…{hello.dt_max_us} µs")
    n_delay = int(setup.in_delay)
    if setup.out_delay:
        raise UploadError(f"{sc.id} delays the measurement ({setup.out_delay} samples); the "
                          "firmware only delays its output (SET_CONTROLLER)")
    max_delay = hello.max_output_delay
    if n_delay > max_delay:
        raise UploadError(f"the dead time of {sc.id} is N = {n_delay} samples; firmware "
                          f"{hello.firmware!r} delays its output by at most {max_delay} "
                          f"(L ≤ {max_delay * dt:g} s at Δt = {dt:g} s)")
    n = int(round(duration / dt)) + 1
    if n * dt_us > hello.max_run_s * 1e6:
        raise UploadError(f"a run of {duration:g} s ({n} samples at Δt = {dt:g} s) is longer "
                          f"than the apparatus {wired!r} allows ({hello.max_run_s:g} s)")
    reference = reference_generator(setup.reference_spec, setup.ref, dt)
    use_cascade = cascade_default(sc, virtual_kind) if cascade is None else cascade
    casc = None
    if use_cascade:
        if "F_v" not in values or "K_a" not in setup.design.gains:
            raise UploadError(f"{sc.id} has no fig. 4.11 velocity loop (F_v, K_a) to cascade")
        casc = (float(values["F_v"]), float(setup.design.gains["K_a"]))
    absolute = operating_point is None and kind.operating_point is not None
    lim = check_limits(limits, hello, default_limits(sc, casc is not None, hello, absolute),
                       operating_point[0] if operating_point else 0.0)
    # the first window is y_min/y_max (overridable); the kind's others follow, one per
    # signal, within the device's ceiling windows
    more = [_narrow(w, hello.ceiling_window(i + 1))
            for i, w in enumerate(kind.more_windows[:n_y - 1])]
    windows = [(lim["y_min"], lim["y_max"]), *more]
    if hello.polarity == pr.UNIPOLAR:
        if casc is not None:
            raise UploadError(f"the {wired!r} apparatus takes u ≥ 0 only (unipolar); the "
                              "fig. 4.11 velocity loop drives both ways")
        low = _input_goes_negative(setup, dt, operating_point[0] if operating_point else 0.0)
        if low is not None:
            raise UploadError(f"the {wired!r} apparatus takes u ≥ 0 only (unipolar: a pump); "
                              f"the simulated input of {sc.id} goes down to {low:.4g} at these "
                              "parameters")
    command = plant_and_actuator(sc)[1]
    u_signal = "u" if casc else command
    # the open-loop card forwards the reference (u = r): r is the input the scenario
    # draws (fig. 4.7's u in V, not its k·u in m/s)
    r_signal = command if name == "open_loop" else sc.reference_signal
    # the firmware records the actuator, i.e. the controller output after the dead time:
    # compare it with the simulation's delayed input where the scenario draws one
    if n_delay > 0 and f"{u_signal}_delayed" in {sig.name for sig in sc.signals}:
        u_signal = f"{u_signal}_delayed"
    measured = kind.signals_for(sc.id) or (sc.output_signal,)
    signal_map = {("y" if i == 0 else f"y{i}"): measured[i] for i in range(n_y)}
    return Upload(sc.id, values, plant_values, duration, dt, dt_us, name, cid, packed, casc,
                  reference, lim, n, {**signal_map, "u": u_signal, "r": r_signal},
                  n_delay, n_y, windows, operating_point=operating_point,
                  reference_cd=(0.0, setup.reference_spec.d),
                  initial_level=_initial_level(setup, operating_point) if kind.homes_to_level
                  else None)


def runs_experiment(scenario_id: str) -> bool:
    """Whether a device run of ``scenario_id`` is its figure's experiment (a
    frequency-kind figure measured in the time domain: :func:`device_scenario`)."""
    sc = get_scenario(scenario_id)
    return sc.kind != "time" and sc.experiment is not None


def device_scenario(scenario_id: str) -> Scenario:
    """The scenario a device runs for ``scenario_id``: the figure's own, or for a
    frequency-kind figure with an :class:`~sims.scenarios.base.Experiment` (fig. 4.16's
    sine sweep) the time-domain run of that experiment (KeyError: unknown id)."""
    sc = get_scenario(scenario_id)
    return experiment_scenario(sc) if runs_experiment(scenario_id) else sc


def recorded_response(scenario_id: str, meta: dict[str, Any], t: np.ndarray,
                      signals: dict[str, np.ndarray]) -> dict[str, Any] | None:
    """What a run of a frequency-kind figure's experiment measured: its
    :class:`~sims.scenarios.base.Experiment`'s ``analyse`` of the record (``signals`` by
    device name: ``y`` the output, ``r`` the reference the firmware generated), with the
    reference the run declared (``meta["reference"]``). None for a scenario without one.
    """
    if not runs_experiment(scenario_id):
        return None
    ex = get_scenario(scenario_id).experiment
    assert ex is not None
    ref = meta.get("reference") or {}
    spec = ReferenceSpec(str(ref.get("kind", "")), float(ref.get("a", 0.0)),
                         float(ref.get("b", 0.0)), float(ref.get("d", 0.0)))
    t = np.asarray(t, float)
    out = ex.analyse(spec, t, np.asarray(signals["r"], float), np.asarray(signals["y"], float))
    if not any(np.isfinite(v).any() for v in out["magnitude_db"].values() if len(v)) or \
            not len(out["omega"]):
        raise ValueError(f"a record of {t[-1] if len(t) else 0.0:g} s holds no complete "
                         "window of the sweep")
    return out


def recorded_identification(scenario_id: str, meta: dict[str, Any], t: np.ndarray,
                            y: np.ndarray, u: np.ndarray) -> dict[str, Any] | None:
    """What a run of an experiment figure identifies from its record: the scenario's own
    procedure (:func:`sims.runner.identify_record`) on the device's samples (``y`` the
    recorded outputs, one column per device sensor; ``u`` the recorded actuator). None for
    a scenario that identifies nothing."""
    if not get_scenario(scenario_id).identifies:
        return None
    return identify_record(scenario_id, meta.get("params"), meta.get("plant"),
                           meta.get("duration"), np.asarray(t, float), np.asarray(y, float),
                           np.asarray(u, float))


def build_upload(scenario_id: str, params: dict[str, Any] | None, plant: dict[str, Any] | None,
                 duration: float | None, hello: pr.HelloReply, *, virtual_kind: str | None,
                 virtual_realism: dict[str, Any] | None = None, cascade: bool | None = None,
                 limits: dict[str, float] | None = None) -> Upload:
    """Validate a run request against the scenario and the firmware; build the upload.

    Parameters
    ----------
    scenario_id, params, plant, duration
        The run request (as ``POST /api/scenarios/{id}/run`` takes it).
    hello : HelloReply
        What the device answered to HELLO (controllers, Δt range, longest output delay).
    virtual_kind : str or None
        The plant kind of a virtual device (:data:`hardware.plants.KINDS`), None for a
        real one.
    virtual_realism : dict, optional
        The virtual device's plant settings (its connect ``options``).
    cascade : bool, optional
        Route the output through the fig. 4.11 velocity loop; None for
        :func:`cascade_default`.
    limits : dict, optional
        SET_LIMITS fields overriding :func:`default_limits`.

    Raises
    ------
    KeyError
        Unknown scenario.
    sims.ParamError
        Invalid parameters (the app answers 422 with the fields).
    UploadError
        The firmware cannot run it (controller not offered, Δt out of range, ...).
    """
    sc = device_scenario(scenario_id)
    if virtual_kind is not None:
        vk = KINDS[virtual_kind]
        vsc = get_scenario(vk.scenario)
        # the twin's plant: the same apparatus, in deviation variables (its scenario's
        # input) or, for a twin that homes to a level, in absolute ones (figs. 12.6, 14.5)
        same = (SAME_PLANT[sc.plant][0] == vsc.plant if sc.plant in SAME_PLANT
                else sc.plant == vsc.plant and (vk.homes_to_level
                                                or sc.input_signal == vsc.input_signal))
        if not same:
            raise UploadError(f"this virtual device simulates {vk.description['en']}; "
                              f"scenario {sc.id} is for the plant {sc.plant!r}")
        if sc.id in vk.not_twinned:
            raise UploadError(f"virtual:{virtual_kind} cannot run {sc.id}: "
                              f"{vk.not_twinned[sc.id]}")
        plant = {**vk.realism, **(virtual_realism or {}), **(plant or {})}
    elif plant is None:
        plant = {"preset": "apparatus"} if "apparatus" in sc.presets else {}
    values, plant_values, duration, _ = validate_request(sc, params, plant, duration, None)
    setup = sc.build(values, plant_values, sc.dt, duration)
    if isinstance(setup, FrequencyData):
        raise UploadError(f"{sc.id} is a frequency-response scenario: nothing to run live")
    if not isinstance(setup, Setup):
        raise UploadError(f"{sc.id} is a fit to the lecture's data: nothing to run live")
    return plan_upload(sc, values, plant_values, duration, setup, hello,
                       virtual_kind=virtual_kind, cascade=cascade, limits=limits)


def runnable(scenario_id: str, hello: pr.HelloReply | None = None,
             virtual_kind: str | None = None) -> str | None:
    """Why the scenario cannot run at its default parameters (None: it can) on the device
    that sent ``hello``, virtual of ``virtual_kind`` or real. ``hello`` defaults to the
    shipped firmware built for the scenario's apparatus (:func:`board_hello`; a virtual
    device's own: :func:`virtual_hello`). Other parameters may still be refused (a longer
    dead time, say)."""
    if hello is None:
        if virtual_kind is not None:
            hello = virtual_hello(virtual_kind)
        else:
            kind = KINDS.get(PLANT_KINDS.get(get_scenario(scenario_id).plant, ""))
            hello = (board_hello(kind.apparatus_name) if kind else None) or firmware_hello()
    try:
        build_upload(scenario_id, None, None, None, hello, virtual_kind=virtual_kind)
    except UploadError as exc:
        return str(exc)
    return None


def support(scenario_id: str) -> tuple[bool, list[str]]:
    """Whether a real device with the shipped firmware runs the scenario at its default
    parameters, and the virtual plant kinds (:data:`hardware.plants.KINDS`) that do."""
    return (runnable(scenario_id) is None,
            [kind for kind in KINDS if runnable(scenario_id, virtual_kind=kind) is None])
