"""What a run sends to the firmware, built from a scenario exactly as sims builds it.

``get_scenario(id).build(values, plant, dt, duration)`` gives the Setup; its
``controller.params`` are the packed parameters of SET_CONTROLLER (PROTOCOL.md §5), its
``in_delay`` is SET_CONTROLLER's ``output_delay_samples`` N (the plant's dead time
``L = NΔt`` is made by the firmware, as the lecture's Arduino program makes it), its
step function names the firmware controller, its reference samples become one
SET_REFERENCE generator, and the plant kind gives the default SET_LIMITS. The app never
clamps or changes an output itself: it asks the firmware for limits and reports what the
firmware does.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hardware import protocol as pr
from hardware.plants import KINDS
from sims.controllers import imc, mode_imc, pi_aw, pid
from sims.runner import FrequencyData, validate_request
from sims.scenarios import get_scenario

#: sims controller step -> firmware controller name (HELLO_REPLY)
STEP_NAMES = {
    pid.p_step: "p", pid.pi_step: "pi", pid.ip_step: "ip", imc.imc_p_step: "imc_p",
    mode_imc.mode_imc_step: "mode_imc", pi_aw.pi_aw_step: "pi_aw",
}

#: sims scenario plant -> virtual plant kind (default limits)
PLANT_KINDS = {"cart": "cart", "cart_delay": "cart_delay", "rc2_delay": "rc", "tank": "tank"}

LIMIT_KEYS = ("u_max", "u_fault", "y_min", "y_max", "watchdog_ms")


class UploadError(ValueError):
    """The run cannot go to this device; ``str`` is the reason (422)."""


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
    n_samples: int
    signal_map: dict[str, str] = field(default_factory=dict)
    output_delay: int = 0  # N: controller output -> actuator delay of the firmware

    def meta(self) -> dict[str, Any]:
        kind, a, b = self.reference
        return {
            "params": self.values, "plant": self.plant, "duration": self.duration,
            "dt_us": self.dt_us, "controller": self.controller,
            "controller_params": [p if math.isfinite(p) else str(p) for p in self.params],
            "cascade": list(self.cascade) if self.cascade else None,
            "output_delay_samples": self.output_delay,
            "reference": {"kind": pr.Ref(kind).name.lower(), "a": a, "b": b},
            "limits": {k: (v if math.isfinite(v) else str(v)) for k, v in self.limits.items()},
            "n_target": self.n_samples, "signal_map": self.signal_map,
        }


def _reference(ref: np.ndarray, dt: float, values: dict[str, Any]) -> tuple[int, float, float]:
    ref = np.asarray(ref, float)
    if ref.ndim == 2:
        if ref.shape[1] != 1:
            raise UploadError(f"the scenario has {ref.shape[1]} references; the firmware "
                              "generates one")
        ref = ref[:, 0]
    t = np.arange(len(ref)) * dt
    cands: list[tuple[int, float, float]] = []
    if "a0" in values and "omega" in values:  # the scenario's own generator first
        cands += [(pr.Ref.SQUARE, float(values["a0"]), float(values["omega"])),
                  (pr.Ref.SINE, float(values["a0"]), float(values["omega"]))]
    cands.append((pr.Ref.CONSTANT, float(ref[0]), 0.0))
    change = np.nonzero(ref != ref[0])[0]
    if len(change) and ref[0] == 0.0:
        cands.append((pr.Ref.STEP, float(ref[change[0]]), float(change[0] * dt)))
    for kind, a, b in cands:
        if kind == pr.Ref.CONSTANT:
            r = np.full_like(t, a)
        elif kind == pr.Ref.STEP:
            r = np.where(t >= b - 1e-12, a, 0.0)
        elif kind == pr.Ref.SQUARE:
            r = a * np.sign(np.sin(b * t))
        else:
            r = a * np.sin(b * t)
        if np.allclose(r, ref, rtol=0.0, atol=1e-12 * max(1.0, float(np.max(np.abs(ref))))):
            return int(kind), a, b
    raise UploadError("the scenario's reference is not a constant, step, square or sine "
                      "wave the firmware can generate (SET_REFERENCE)")


def build_upload(scenario_id: str, params: dict[str, Any] | None, plant: dict[str, Any] | None,
                 duration: float | None, hello: pr.HelloReply, *, virtual_kind: str | None,
                 virtual_realism: dict[str, Any] | None = None, cascade: bool | None = None,
                 limits: dict[str, float] | None = None) -> Upload:
    """Validate a run request against the scenario and the firmware.

    Raises
    ------
    KeyError
        Unknown scenario.
    sims.ParamError
        Invalid parameters (the app answers 422 with the fields).
    UploadError
        The firmware cannot run it (controller not offered, Δt out of range, ...).
    """
    sc = get_scenario(scenario_id)
    if virtual_kind is not None:
        vk = KINDS[virtual_kind]
        vsc = get_scenario(vk.scenario)
        if (sc.plant, sc.input_signal) != (vsc.plant, vsc.input_signal):
            raise UploadError(f"this virtual device simulates {vk.description['en']}; "
                              f"scenario {sc.id} is for the plant {sc.plant!r}")
        plant = {**vk.realism, **(virtual_realism or {}), **(plant or {})}
    elif plant is None:
        plant = {"preset": "apparatus"} if "apparatus" in sc.presets else {}
    values, plant_values, duration, _ = validate_request(sc, params, plant, duration, None)
    setup = sc.build(values, plant_values, sc.dt, duration)
    if isinstance(setup, FrequencyData):
        raise UploadError(f"{sc.id} is a frequency-response scenario: nothing to run live")
    ctrl = setup.controller
    name = STEP_NAMES.get(ctrl.step)
    offered = sorted(hello.controllers)
    if name is None:
        raise UploadError(f"the controller of {sc.id} ({getattr(ctrl.step, '__name__', '?')})"
                          f" is not offered by firmware {hello.firmware!r} "
                          f"(offers: {', '.join(offered)})")
    if name not in hello.controllers:
        raise UploadError(f"firmware {hello.firmware!r} does not offer controller {name!r} "
                          f"(offers: {', '.join(offered)})")
    cid, lo, hi, _ = hello.controllers[name]
    packed = [float(p) for p in np.asarray(ctrl.params, float)]
    if not lo <= len(packed) <= hi:
        raise UploadError(f"controller {name!r} takes {lo}…{hi} parameters; the scenario "
                          f"builds {len(packed)}")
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
    kind, a, b = _reference(setup.ref, dt, values)
    use_cascade = cascade
    if use_cascade is None:
        use_cascade = virtual_kind is None and sc.plant == "cart" and sc.input_signal == "v"
    casc = None
    if use_cascade:
        if "F_v" not in values or "K_a" not in setup.design.gains:
            raise UploadError(f"{sc.id} has no fig. 4.11 velocity loop (F_v, K_a) to cascade")
        casc = (float(values["F_v"]), float(setup.design.gains["K_a"]))
    pk = KINDS.get(PLANT_KINDS.get(sc.plant, ""))
    lim = {"u_max": 10.0, "u_fault": 0.0, "y_min": -math.inf, "y_max": math.inf,
           "watchdog_ms": 200.0}
    if pk is not None:
        lim.update(y_min=pk.y_window[0], y_max=pk.y_window[1],
                   u_max=10.0 if casc else pk.u_max)
    for key, value in (limits or {}).items():
        if key not in LIMIT_KEYS:
            raise UploadError(f"unknown limit {key!r} (allowed: {', '.join(LIMIT_KEYS)})")
        lim[key] = float(value)
    n = int(round(duration / dt)) + 1
    u_signal = "u" if casc else sc.input_signal
    # the firmware records the actuator, i.e. the controller output after the dead time:
    # compare it with the simulation's delayed input where the scenario draws one
    if n_delay > 0 and f"{u_signal}_delayed" in {sig.name for sig in sc.signals}:
        u_signal = f"{u_signal}_delayed"
    return Upload(sc.id, values, plant_values, duration, dt, dt_us, name, cid, packed, casc,
                  (kind, a, b), lim, n, {"y": sc.output_signal, "u": u_signal,
                                         "r": sc.reference_signal}, n_delay)
