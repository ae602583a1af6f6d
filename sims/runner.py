"""Run a scenario by id: validate, build, simulate, measure, package.

>>> from sims import run
>>> r = run("fig5.14", T_f=0.3)
>>> r.metrics["stable"]
True
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any

import numpy as np
import orjson

from . import encoding
from . import metrics as metrics_mod
from .engine import ControllerModel, SimResult, sample_jacobian, simulate
from .labels import PRESETS
from .messages import Message, notes_i18n
from .params import Param, ParamError, Text, validate
from .plants.base import PlantModel
from .scenarios import get_scenario
from .scenarios.base import FrequencyData, Scenario, Setup, StaticData, experiment_scenario

DEFAULT_MAX_POINTS = 2000
PRESET = "preset"


@dataclass
class RunResult:
    """One run: effective inputs, design, decimated signals, metrics."""

    scenario: str
    params: dict[str, Any]
    plant: dict[str, Any]
    duration: float
    design: dict[str, Any]
    t: np.ndarray
    signals: dict[str, np.ndarray]
    metrics: dict[str, Any]
    metric_notes: dict[str, str]
    steps: list[dict[str, Any]]
    diverged_at: float | None
    frequency: dict[str, Any] | None = None
    reference: RunResult | None = None
    # the notes of ``metric_notes`` as messages (id + parameters → ja/en texts)
    metric_messages: dict[str, Message] = field(default_factory=dict)
    # the scenario's declared signals: what goes on the wire (``signals`` may also hold
    # internal signals such as observer states for Python users and tests)
    declared: tuple[str, ...] | None = None
    _reference_json: bytes | None = field(default=None, repr=False, compare=False)

    def _wire(self, signal: Callable[[np.ndarray], Any]) -> dict[str, Any]:
        out: dict[str, Any] = {
            "scenario": self.scenario,
            "params": self.params,
            "plant": self.plant,
            "duration": self.duration,
            "design": self.design,
            "t": signal(self.t),
            "signals": {k: signal(v) for k, v in self.signals.items()
                        if self.declared is None or k in self.declared},
            "metrics": self.metrics,
            "metric_notes": self.metric_notes,
            "metric_notes_i18n": notes_i18n(self.metric_messages),
            "steps": self.steps,
            "diverged_at": self.diverged_at,
        }
        if self.frequency is not None:
            out["frequency"] = self.frequency
        return out

    def to_dict(self) -> dict[str, Any]:
        """The response body of ``POST /api/scenarios/{id}/run`` (api.md), as Python objects.

        Every digit of float64; NaN and inf are None (:func:`sims.encoding.clean`).
        """
        out = encoding.clean(self._wire(lambda a: a))
        if self.reference is not None:
            ref = self.reference.to_dict()
            out["reference"] = {k: ref[k] for k in REFERENCE_KEYS if k in ref}
        return out

    def to_json(self) -> bytes:
        """The same body as JSON bytes, signals as float32 (:mod:`sims.encoding`).

        The lecture reference of a run is encoded once and reused by every run that
        carries it (it is the same cached object).
        """
        out = self._wire(encoding.plot_array)
        if self.reference is not None:
            ref = self.reference
            if ref._reference_json is None:
                wire = ref._wire(encoding.plot_array)
                ref._reference_json = encoding.dumps(
                    {k: wire[k] for k in REFERENCE_KEYS if k in wire})
            out["reference"] = orjson.Fragment(ref._reference_json)
        return encoding.dumps(out)


#: what a run's ``reference`` (the lecture's own parameters) carries on the wire
REFERENCE_KEYS = ("params", "plant", "design", "t", "signals", "metrics", "frequency")


def preset_param(scenario: Scenario) -> Param:
    """The ``plant.preset`` choice: ``"ideal"`` (lecture model) or a realism preset."""
    return Param(PRESET, "ideal", kind="choice",
                 choices=("ideal", *scenario.presets),
                 label=Text("実機条件のプリセット", "apparatus preset"),
                 choice_labels={k: v for k, v in PRESETS.items()
                                if k in ("ideal", *scenario.presets)})


def resolve_plant(scenario: Scenario, plant: dict[str, Any] | None) -> dict[str, Any]:
    """Validated plant settings: defaults, then the preset, then explicit fields."""
    plant = dict(plant or {})
    preset_name = plant.pop(PRESET, "ideal")
    preset_spec = preset_param(scenario)
    preset_name = preset_spec.coerce(preset_name, f"plant.{PRESET}")
    values = validate(scenario.plant_params, plant, "plant")
    if preset_name != "ideal":
        base = scenario.presets[preset_name]()
        values.update({k: v for k, v in base.items() if k not in plant})
    values[PRESET] = preset_name
    return values


def sampled_loop_stable(plant: PlantModel, controller: ControllerModel, dt: float,
                        nr: int) -> tuple[bool, np.ndarray]:
    """Eigenvalues of the sampled closed loop linearized at the origin (``r = 0``).

    The loop map (plant state, controller state) → next sample is linear near the
    origin for the ideal plant (saturations inactive), so central differences of one
    engine step give its matrix exactly up to rounding.
    """
    key = (id(plant.rhs), id(plant.output), np.asarray(plant.p, float).tobytes(), plant.linear,
           plant.nx, id(controller.step), np.asarray(controller.params, float).tobytes(),
           controller.state0.shape[0], float(dt), nr)
    if key in _STABILITY:
        return _STABILITY[key]
    n = plant.nx + controller.state0.shape[0]
    J = sample_jacobian(plant, controller, dt, nr, h=1e-7)
    eig = np.linalg.eigvals(J) if n else np.zeros(0)
    if len(_STABILITY) > 512:
        _STABILITY.clear()
    _STABILITY[key] = (bool(np.all(np.abs(eig) < 1.0 + 1e-9)), eig)
    return _STABILITY[key]


_STABILITY: dict[tuple, tuple[bool, np.ndarray]] = {}


@lru_cache(maxsize=64)
def _decimate(n: int, max_points: int) -> np.ndarray:
    """The sample indices kept of ``n`` (at most ``max_points``, evenly spread); shared,
    so read-only."""
    if n <= max_points:
        idx = np.arange(n)
    else:
        idx = np.unique(np.linspace(0, n - 1, max_points).round().astype(int))
    idx.flags.writeable = False
    return idx


MAX_POINTS = Param("max_points", DEFAULT_MAX_POINTS, 10, 200_000, kind="int")


def duration_param(scenario: Scenario) -> Param:
    """The allowed simulated time of ``scenario``: 10 samples up to ``max_duration``."""
    return Param("duration", scenario.duration, scenario.dt * 10, scenario.max_duration, "s")


def validate_request(
    scenario: Scenario,
    params: dict[str, Any] | None,
    plant: dict[str, Any] | None = None,
    duration: float | None = None,
    max_points: int | None = DEFAULT_MAX_POINTS,
) -> tuple[dict[str, Any], dict[str, Any], float, int | None]:
    """Validate every field of a run request at once.

    Returns
    -------
    tuple
        Effective ``params``, ``plant`` settings, ``duration`` and ``max_points``.

    Raises
    ------
    ParamError
        Listing every bad field with its value and allowed range.
    """
    errors: list[dict[str, Any]] = []
    values: dict[str, Any] = {}
    plant_values: dict[str, Any] = {}
    try:
        values = validate(scenario.params, params, "params")
    except ParamError as exc:
        errors.extend(exc.errors)
    try:
        plant_values = resolve_plant(scenario, plant)
    except ParamError as exc:
        errors.extend(exc.errors)
    if duration is not None:
        try:
            duration = float(duration_param(scenario).coerce(duration, "duration"))
        except ParamError as exc:
            errors.extend(exc.errors)
    if max_points is not None:
        try:
            max_points = int(MAX_POINTS.coerce(max_points, "max_points"))
        except ParamError as exc:
            errors.extend(exc.errors)
    if errors:
        raise ParamError(errors)
    return values, plant_values, scenario.duration if duration is None else duration, \
        max_points


def run(
    scenario_id: str,
    params: dict[str, Any] | None = None,
    plant: dict[str, Any] | None = None,
    duration: float | None = None,
    max_points: int | None = DEFAULT_MAX_POINTS,
    with_reference: bool = False,
    experiment: bool = False,
    **kw_params: Any,
) -> RunResult:
    """Run scenario ``scenario_id`` (a figure id such as ``"fig5.14"``).

    Parameters
    ----------
    scenario_id : str
        Scenario or figure id; ``KeyError`` if unknown.
    params : dict, optional
        Tunable parameters (validated against the scenario's ranges).
    plant : dict, optional
        Realism settings of the plant, and ``preset`` (``"ideal"`` or e.g.
        ``"apparatus"``).
    duration : float, optional
        Simulated time [s]; the scenario's default otherwise.
    max_points : int or None
        Decimate the returned signals to at most this many samples (metrics always use
        every sample). None returns every sample.
    with_reference : bool
        Also run the lecture's parameters and attach them as ``reference``.
    experiment : bool
        Run the scenario's :class:`~sims.scenarios.base.Experiment` (the time-domain
        record an apparatus makes for a frequency-kind figure, e.g. fig. 4.16's sweep)
        instead of the figure; ``ValueError`` if it has none.
    **kw_params
        Shorthand for ``params`` (``run("fig5.14", T_f=0.3)``).

    Returns
    -------
    RunResult

    Raises
    ------
    KeyError
        Unknown scenario id.
    ParamError
        Any invalid field, listing field, value and allowed range.
    """
    scenario = get_scenario(scenario_id)
    if experiment:
        scenario = experiment_scenario(scenario)
    values, plant_values, duration, max_points = validate_request(
        scenario, {**(params or {}), **kw_params}, plant, duration, max_points)
    result = _run_validated(scenario, values, plant_values, duration, max_points)
    if with_reference:
        result.reference = _reference(scenario.id, _freeze(plant_values), duration,
                                      max_points, experiment)
    return result


def identify_record(scenario_id: str, params: dict[str, Any] | None,
                    plant: dict[str, Any] | None, duration: float | None, t: np.ndarray,
                    y: np.ndarray, u: np.ndarray) -> dict[str, Any]:
    """The lecture's identification of a scenario run on a *recorded* experiment.

    The scenario's own procedure (``Setup.derived``: least squares, the 63 % rule, the
    cubic fit …) applied to a record instead of its simulation: a device's samples, or
    any measured data. Only the keys of :attr:`Scenario.identifies` (and their notes).

    Parameters
    ----------
    scenario_id, params, plant, duration
        The run the record is of (as :func:`run` takes them).
    t : ndarray, shape (n,)
        Sample times [s].
    y : ndarray, shape (n, n_y)
        Measured outputs, in the order of the scenario's plant outputs.
    u : ndarray, shape (n,) or (n, n_u)
        The applied input.

    Raises
    ------
    ValueError
        The scenario identifies nothing, or the record is shorter than two samples.

    Examples
    --------
    >>> r = run("fig6.4", max_points=None)
    >>> rec = identify_record("fig6.4", None, None, None, r.t, r.signals["y"][:, None],
    ...                       r.signals["u"])
    >>> round(rec["k_identified"], 4)
    0.1295
    """
    scenario = get_scenario(scenario_id)
    if not scenario.identifies:
        raise ValueError(f"{scenario_id} identifies nothing from a record")
    values, plant_values, duration, _ = validate_request(scenario, params or {}, plant,
                                                         duration, None)
    setup = scenario.build(values, plant_values, scenario.dt, duration)
    if not isinstance(setup, Setup) or setup.derived is None:
        raise ValueError(f"{scenario_id} identifies nothing from a record")
    t = np.asarray(t, float)
    if len(t) < 2:
        raise ValueError(f"a record of {len(t)} sample(s) holds nothing to identify")
    y = np.asarray(y, float).reshape(len(t), -1)
    u = np.asarray(u, float).reshape(len(t), -1)
    empty = np.zeros((len(t), 0))
    record = SimResult(t=t, x=empty, y=y, y_meas=y, u=u, u_applied=u, ref=empty, log=empty,
                       log_names=(), diverged_at=None, final_plant_state=np.zeros(0),
                       final_controller_state=np.zeros(0))
    try:
        found = setup.derived(record)
    except IndexError:  # a record of fewer signals than the procedure reads (fig. 12.5's x)
        raise ValueError(f"the record has {y.shape[1]} measured signal(s) and "
                         f"{u.shape[1]} input(s): {scenario_id}'s identification reads "
                         "more (record every sensor the scenario draws)") from None
    keep = set(scenario.identifies) | {k for k in found if k.startswith("identification_notes")}
    return encoding.clean({k: v for k, v in found.items() if k in keep})


def _freeze(d: dict[str, Any]) -> tuple[tuple[str, Any], ...]:
    return tuple(sorted(d.items()))


@lru_cache(maxsize=64)
def _reference(scenario_id: str, plant_items: tuple[tuple[str, Any], ...], duration: float,
               max_points: int | None, experiment: bool = False) -> RunResult:
    scenario = get_scenario(scenario_id)
    if experiment:
        scenario = experiment_scenario(scenario)
    defaults = {p.name: p.value for p in scenario.params}
    return _run_validated(scenario, defaults, dict(plant_items), duration, max_points)


def _run_validated(scenario: Scenario, values: dict[str, Any], plant_values: dict[str, Any],
                   duration: float, max_points: int | None) -> RunResult:
    built = scenario.build(values, plant_values, scenario.dt, duration)
    if isinstance(built, FrequencyData):
        return _frequency_result(scenario, values, plant_values, duration, built)
    if isinstance(built, StaticData):
        return RunResult(
            scenario=scenario.id, params=values, plant=plant_values, duration=duration,
            design=built.design.to_dict(), t=np.zeros(0), signals={},
            metrics={"stable": True, **built.metrics},  # the wire's one always-present metric
            metric_notes={}, steps=[], diverged_at=None)
    setup: Setup = built
    sim = setup.sim if setup.sim is not None else simulate(
        setup.plant, setup.controller, setup.ref, scenario.dt, sensor=setup.sensor,
        d_in=setup.d_in, d_out=setup.d_out, in_delay=setup.in_delay,
        out_delay=setup.out_delay, reuse_buffers=True)
    named = setup.signals(sim)
    design_stable = None
    design = setup.design.to_dict()
    if setup.derived is not None:
        design.update(encoding.clean(setup.derived(sim)))
    if setup.stability_pair is not None:
        p_ideal, c_ideal = setup.stability_pair
        design_stable, eig = sampled_loop_stable(p_ideal, c_ideal, scenario.dt,
                                                 sim.ref.shape[1])
        design["sampled_closed_loop_poles"] = [[float(z.real), float(z.imag)] for z in eig]
    met = metrics_mod.compute(
        sim.t, named[scenario.reference_signal], named[scenario.output_signal],
        named.get(scenario.input_signal), setup.saturation_limit, sim.diverged_at,
        design_stable, setup.disturbance_at,
    )
    values_m, notes, messages, steps = met.values, met.notes, met.messages, met.steps
    if scenario.metric_keys is not None:  # a record that is no step response (sec. 4)
        keep = set(scenario.metric_keys) | {"stable"}
        values_m = {k: v for k, v in values_m.items() if k in keep}
        notes = {k: v for k, v in notes.items() if k in keep}
        messages = {k: v for k, v in messages.items() if k in keep}
        steps = steps if "rise_time" in keep else []
    idx = _decimate(len(sim.t), max_points) if max_points else np.arange(len(sim.t))
    return RunResult(
        scenario=scenario.id, params=values, plant=plant_values, duration=duration,
        design=design, t=sim.t[idx], signals={k: np.asarray(v)[idx] for k, v in named.items()},
        metrics=values_m, metric_notes=notes, metric_messages=messages,
        steps=steps, diverged_at=sim.diverged_at, frequency=setup.frequency,
        declared=tuple(sig.name for sig in scenario.signals),
    )


def _frequency_result(scenario: Scenario, values: dict[str, Any], plant_values: dict[str, Any],
                      duration: float, data: FrequencyData) -> RunResult:
    freq = {
        "omega": data.omega,
        "magnitude_db": {k: 20 * np.log10(v) for k, v in data.magnitude.items()},
        "phase_deg": dict(data.phase_deg),
    }
    met = {"stable": True, **data.metrics}
    return RunResult(
        scenario=scenario.id, params=values, plant=plant_values, duration=duration,
        design=data.design.to_dict(), t=np.zeros(0), signals={}, metrics=met,
        metric_notes={}, steps=[], diverged_at=None, frequency=freq,
    )
