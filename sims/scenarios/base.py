"""What a scenario is: one lecture figure (or figures drawn from one run)."""

from __future__ import annotations

import dataclasses
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .. import labels
from ..design.result import Design
from ..engine import ControllerModel, SimResult
from ..labels import DesignLabel
from ..params import Param, Text
from ..plants.base import PlantModel, Sensor
from ..references import ReferenceSpec


@dataclass(frozen=True)
class Signal:
    """A plotted signal: name on the wire, label, unit and which plot it goes on."""

    name: str
    label: Text
    unit: str
    panel: str = "main"  # signals sharing a panel share a plot
    style: str = "solid"  # "solid" | "dashed" | "dotted": how the lecture draws it

    def to_dict(self) -> dict[str, Any]:
        return {"name": self.name, "label": self.label.to_dict(), "unit": self.unit,
                "panel": self.panel, "style": self.style}


#: how a fact's computed value is compared with its number
RELATIONS = ("≈", "<=", ">=", "<", ">", "∋")
#: relations that are bounds (no tolerance: the bound is the number itself)
BOUNDS = ("<=", ">=", "<", ">")
#: a number printed in ``printed_unit`` times this is in the fact's ``unit``
UNIT_SCALE = {("mm", "m"): 1e-3, ("cm", "m"): 1e-2, ("×10⁻³ kg·m²", "kg·m²"): 1e-3,
              ("×10⁻² N·m·s/rad", "N·m·s/rad"): 1e-2}


def printed_number(printed: str) -> float:
    """The value of a printed number (``"0.986"``, ``"−0.4"`` with a Unicode minus)."""
    return float(printed.strip().replace("\u2212", "-"))


def half_last_digit(printed: str) -> float:
    """Half a unit of the last printed digit: ``"0.986"`` → 5e-4, ``"41.67"`` → 5e-3,
    ``"2"`` → 0.5 (the rounding the printed text allows)."""
    text = printed.strip().replace("\u2212", "-").lstrip("+-")
    if not re.fullmatch(r"\d+(\.\d+)?", text):
        raise ValueError(f"not a plain printed number: {printed!r}")
    decimals = len(text.partition(".")[2])
    return 0.5 * 10.0 ** -decimals


@dataclass(frozen=True)
class ParsedKey:
    """A fact key taken apart (see :mod:`sims.facts`)."""

    paths: tuple[str, ...]  # one path, or numerator and denominator
    preset: str = ""
    absolute: bool = False


def parse_key(key: str) -> ParsedKey:
    """Split ``abs(metrics.steady_state_error/params.a0@apparatus)`` into its parts."""
    inner, absolute = key.strip(), False
    if inner.startswith("abs(") and inner.endswith(")"):
        inner, absolute = inner[4:-1], True
    inner, _, preset = inner.partition("@")
    paths = tuple(p.strip() for p in inner.split("/"))
    if not 1 <= len(paths) <= 2 or not all("." in p for p in paths):
        raise KeyError(key)
    return ParsedKey(paths, preset.strip(), absolute)


@dataclass(frozen=True)
class Criterion:
    """A product-chosen test for a claim the lecture makes in words only.

    ``"オーバーシュートが小さい"`` prints no number: the product decides what "small"
    means (``relation`` ``"<="``, ``bound`` 10 %) and says so to the student in ``text``
    (``"基準: オーバーシュート ≤ 10 %"``). ``bound`` is in the fact's ``unit``.
    """

    relation: str
    bound: float
    text: Text

    def __post_init__(self) -> None:
        if self.relation not in BOUNDS:
            raise ValueError(f"criterion relation must be one of {BOUNDS}: {self.relation!r}")


@dataclass(frozen=True)
class Fact:
    """A number or claim the lecture states about a figure.

    ``printed`` is the lecture's number exactly as printed (``"0.986"``, ``"−0.4"``,
    ``"1.3"`` with ``printed_unit="mm"``): the specification, quoted, never used by the
    simulation. ``key`` says where the product's computed counterpart is found
    (``design.K_a``, ``metrics.overshoot_pct``, ``abs(metrics.steady_state_error@apparatus)``,
    ``design.a/design.b``; see :mod:`sims.facts`), in ``unit``.

    ``relation`` compares the computed value with the printed one: ``"≈"`` (within
    ``tolerance``, by default half a unit of the last printed digit; an explicit tolerance
    may only be tighter), a bound the lecture states (``"<="`` for "1 mm 以下"), or ``"∋"``
    (a computed list such as closed-loop poles contains the number). A claim in words
    carries a :class:`Criterion` instead of a printed number. ``known_gap`` explains why
    the simulated twin does not reproduce an experimental number (the facts test then
    requires the comparison to fail, so the note goes when the twin gets it right).

    ``truth`` is for a number the lecture *identifies* from an experiment: a key (same
    syntax, no ``@preset``: read on the fact's own run) to the simulated apparatus's true
    value of that quantity, shown beside the lecture's printed value and the identified
    one (``design.k_true``: the gain the twin's drive really has).

    A fact describes one run: the lecture's parameters under :attr:`preset` (``"ideal"``
    unless its key names one). ``requires_stable`` says it describes a response (a metric,
    an identified or measured value) and so does not apply to an unstable run; None
    decides it from the key (:meth:`describes_response`).
    """

    id: str
    text: Text
    source: str
    key: str = ""
    printed: str | None = None
    unit: str = ""
    tolerance: float | None = None
    relation: str = "≈"
    printed_unit: str = ""
    criterion: Criterion | None = None
    known_gap: Text | None = None
    requires_stable: bool | None = None
    truth: str = ""

    def __post_init__(self) -> None:
        if self.key:
            parse_key(self.key)  # raises on a malformed key
        if self.truth:
            parsed = parse_key(self.truth)
            if parsed.preset or len(parsed.paths) != 1 or parsed.absolute:
                raise ValueError(f"fact {self.id}: truth is one plain path read on the "
                                 f"fact's run, got {self.truth!r}")
            if self.value is None:
                raise ValueError(f"fact {self.id}: a true value needs a number identified")
        if self.printed is not None and self.criterion is not None:
            raise ValueError(f"fact {self.id}: a printed number or a criterion, not both")
        if self.relation not in RELATIONS:
            raise ValueError(f"fact {self.id}: relation {self.relation!r} not in {RELATIONS}")
        if self.printed is not None:
            if not isinstance(self.printed, str):
                raise TypeError(f"fact {self.id}: printed is the lecture's text, a str")
            half_last_digit(self.printed)  # raises on anything but a plain number
            self.scale  # noqa: B018 - raises on an unknown unit conversion
        if self.tolerance is not None and (self.relation in BOUNDS
                                           or self.criterion is not None):
            raise ValueError(f"fact {self.id}: a bound has no tolerance")
        if (self.printed is not None or self.criterion is not None) and not self.key:
            raise ValueError(f"fact {self.id}: a number to compare needs a key")
        if self.known_gap is not None and self.value is None:
            raise ValueError(f"fact {self.id}: a known gap needs a number to miss")

    @property
    def scale(self) -> float:
        """Factor from ``printed_unit`` to ``unit`` (1 when they are the same)."""
        if not self.printed_unit or self.printed_unit == self.unit:
            return 1.0
        return UNIT_SCALE[(self.printed_unit, self.unit)]

    @property
    def value(self) -> float | None:
        """The number the computed value is compared with, in ``unit``."""
        if self.printed is not None:
            return printed_number(self.printed) * self.scale
        if self.criterion is not None:
            return self.criterion.bound
        return None

    @property
    def printed_tolerance(self) -> float | None:
        """Half a unit of the last printed digit, in ``unit`` (None without a printed
        number or for a bound)."""
        if self.printed is None or self.relation in BOUNDS:
            return None
        return half_last_digit(self.printed) * self.scale

    @property
    def effective_tolerance(self) -> float | None:
        """The tolerance the comparison uses (explicit, else :attr:`printed_tolerance`)."""
        return self.tolerance if self.tolerance is not None else self.printed_tolerance

    @property
    def comparison(self) -> str:
        """The relation actually used: the criterion's for a claim in words."""
        return self.criterion.relation if self.criterion is not None else self.relation

    @property
    def preset(self) -> str:
        """The plant preset of the run the fact is about (``@preset`` of its key)."""
        return (parse_key(self.key).preset if self.key else "") or "ideal"

    def describes_response(self, simulated: frozenset[str] = frozenset()) -> bool:
        """Whether the fact is about a simulated response: :attr:`requires_stable`, else
        whether its key reads a metric or a design key in ``simulated`` (values measured on
        the run, :attr:`~sims.labels.DesignLabel.simulated`)."""
        if self.requires_stable is not None:
            return self.requires_stable
        if not self.key:
            return False
        for path in parse_key(self.key).paths:
            section, _, name = path.partition(".")
            if section == "metrics" or (section == "design" and name in simulated):
                return True
        return False

    def to_dict(self, simulated: frozenset[str] = frozenset()) -> dict[str, Any]:
        """The ``facts[]`` entry of the detail (docs/api.md); ``simulated``: the design
        keys of the scenario measured on the run (for ``requires_stable``)."""
        out: dict[str, Any] = {"id": self.id, "text": self.text.to_dict(),
                               "source": self.source, "preset": self.preset,
                               "requires_stable": self.describes_response(simulated)}
        if self.key:
            out["key"] = self.key
        if self.value is not None:
            out["value"] = self.value
            out["unit"] = self.unit
            out["relation"] = self.comparison
            tol = self.effective_tolerance
            if tol is not None:
                out["tolerance"] = tol
        if self.printed is not None:
            out["printed"] = self.printed
            if self.scale != 1.0:
                out["printed_unit"] = self.printed_unit
                out["printed_scale"] = self.scale
        if self.criterion is not None:
            out["criterion"] = self.criterion.text.to_dict()
        if self.known_gap is not None:
            out["known_gap"] = self.known_gap.to_dict()
        if self.truth:
            out["truth"] = self.truth
        return out


@dataclass
class Setup:
    """Everything the engine needs for one run, plus how to name what comes out."""

    plant: PlantModel
    controller: ControllerModel
    ref: np.ndarray
    design: Design
    signals: Callable[[SimResult], dict[str, np.ndarray]]
    sensor: Sensor | None = None
    d_in: np.ndarray | None = None
    d_out: np.ndarray | None = None
    in_delay: int = 0
    out_delay: int = 0
    saturation_limit: float | None = None
    # the ideal plant/controller pair whose sampled loop decides design stability
    stability_pair: tuple[PlantModel, ControllerModel] | None = None
    # open-loop frequency data drawn beside the time response (PI designs, ch. 3):
    # {"omega", "magnitude_db", "phase_deg", "re", "im"} plus "margins"
    frequency: dict[str, Any] | None = None
    # when a disturbance enters (step metrics stop there; disturbance metrics start)
    disturbance_at: float | None = None
    # design keys computed from the simulated data (identification from a step test)
    derived: Callable[[SimResult], dict[str, Any]] | None = None
    # the generator ``ref`` was sampled from, when it is one waveform of
    # sims.references (a device generates the reference itself from this: SET_REFERENCE)
    reference_spec: ReferenceSpec | None = None
    # the run itself, when the build had to simulate it to design (calibration and
    # identification scenarios read their design from the record): simulated from exactly
    # the fields above, so the runner returns it instead of simulating the loop again
    sim: SimResult | None = None


@dataclass
class FrequencyData:
    """What a frequency-kind scenario's build returns instead of a :class:`Setup`."""

    omega: np.ndarray
    magnitude: dict[str, np.ndarray]  # |G(jω)| (ratio)
    design: Any
    phase_deg: dict[str, np.ndarray] = field(default_factory=dict)
    metrics: dict[str, Any] = field(default_factory=dict)


@dataclass
class StaticData:
    """What a static-kind scenario's build returns: a design with its curves (a fit to
    the lecture's data, fig. 9.9), no time signals and no frequency response."""

    design: Any
    metrics: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class PresetNote:
    """Why a realism preset makes some of the lecture's claims fail.

    ``facts`` are the ids of the facts (about the ideal model) that fail under the preset;
    ``text`` says which claim and why, and which of the two to believe.
    """

    text: Text
    facts: tuple[str, ...]

    def to_dict(self) -> dict[str, Any]:
        return {**self.text.to_dict(), "facts": list(self.facts)}


@dataclass(frozen=True)
class Experiment:
    """The run an apparatus makes for a frequency- or static-kind scenario: how the lab
    measures the figure's curve (fig. 4.16: a sine sweep into the compensated cart).

    ``build(params, plant, dt, duration)`` returns a time-domain :class:`Setup` of
    :attr:`params`, the experiment's own (the loop it runs, the sweep's amplitude and band:
    not the figure's design parameters, which the apparatus may not run).
    ``analyse(reference, t, r, y)`` turns a record, simulated or recorded, of the declared
    reference (:class:`~sims.references.ReferenceSpec`) into what the figure draws: a
    frequency object ``{"omega", "magnitude_db": {curve: ...}, "phase_deg": {curve: ...}}``
    whose curves :attr:`curves` names. :func:`experiment_scenario` makes the time-kind
    scenario of it, so the simulation, the device upload and the run overlay treat it like
    any other run.
    """

    build: Callable[..., Setup]
    description: Text
    params: tuple[Param, ...]
    signals: tuple[Signal, ...]
    duration: float
    analyse: Callable[[ReferenceSpec, np.ndarray, np.ndarray, np.ndarray], dict[str, Any]]
    curves: Mapping[str, Text]
    plant_params: tuple[Param, ...] = ()
    presets: dict[str, Callable[[], dict[str, Any]]] = field(default_factory=dict)
    output_signal: str = "y"
    reference_signal: str = "r"
    input_signal: str = "u"
    max_duration: float = 600.0
    panel_labels: Mapping[str, Text] = field(default_factory=dict)
    design_keys: tuple[str, ...] = ()
    design_labels: Mapping[str, DesignLabel] = field(default_factory=dict)
    #: the record's frequency estimate: the design key of a simulated run
    response_key: str = "frequency_response"
    #: ``analyse``'s curves that come from the design, not the record (drawn once)
    model_curves: tuple[str, ...] = ()

    def detail(self, scenario: Scenario) -> dict[str, Any]:
        """``detail["experiment"]``: what a page needs to run and draw it."""
        sc = experiment_scenario(scenario)
        d = sc.detail()
        keep = ("description", "params", "signals", "signal_info", "plant_params", "presets",
                "preset_labels", "panel_info", "design_info", "duration", "max_duration",
                "output_signal", "reference_signal", "input_signal", "dt")
        return {**{k: d[k] for k in keep},
                "curves": {k: {"label": v.to_dict()} for k, v in self.curves.items()},
                "model_curves": list(self.model_curves), "response_key": self.response_key}


def experiment_scenario(scenario: Scenario) -> Scenario:
    """The time-kind scenario that runs ``scenario``'s :class:`Experiment` (same id: a run
    of it is a run of that figure's experiment). Its facts are the figure's, not the
    record's, so it states none; its design adds the record's frequency estimate.

    Raises
    ------
    ValueError
        If the scenario has no experiment.
    """
    ex = scenario.experiment
    if ex is None:
        raise ValueError(f"{scenario.id} has no experiment")

    def build(values: dict[str, Any], plant: dict[str, Any], dt: float, duration: float
              ) -> Setup:
        setup = ex.build(values, plant, dt, duration)
        if setup.reference_spec is None:
            raise ValueError(f"{scenario.id}: an experiment declares its reference")
        spec, named_of, own = setup.reference_spec, setup.signals, setup.derived

        def derived(sim: SimResult) -> dict[str, Any]:
            named = named_of(sim)
            return {**(own(sim) if own else {}), ex.response_key: ex.analyse(
                spec, sim.t, named[ex.reference_signal], named[ex.output_signal])}

        setup.derived = derived
        return setup

    return dataclasses.replace(
        scenario, kind="time", description=ex.description, params=ex.params,
        plant_params=ex.plant_params, presets=dict(ex.presets), signals=ex.signals,
        duration=ex.duration, max_duration=ex.max_duration, build=build, facts=(),
        output_signal=ex.output_signal, reference_signal=ex.reference_signal,
        input_signal=ex.input_signal, panel_labels=dict(ex.panel_labels),
        design_keys=(*ex.design_keys, ex.response_key), design_labels={
            **ex.design_labels, ex.response_key: labels.design(
                "記録から推定した周波数応答 (正弦掃引)",
                "frequency response estimated from the record (sine sweep)", "",
                kind="curve", simulated=True)},
        metric_keys=(), preset_notes={}, frequency_labels={}, experiment=None)


@dataclass(frozen=True)
class Scenario:
    """One lecture figure as a runnable, tunable simulation.

    ``build(params, plant, dt, duration)`` returns a :class:`Setup`; ``params`` and
    ``plant`` are validated dicts of this scenario's :attr:`params` and
    :attr:`plant_params`.

    What a page shows for its keys (:mod:`sims.labels`): ``design_keys`` are every key
    the design of a run can contain, labelled by ``design_labels`` or else the shared
    :data:`sims.labels.DESIGN`; ``panel_labels`` name the plot panels where the shared
    :data:`sims.labels.PANELS` is too vague; ``metric_keys`` lists the metrics of a
    frequency-kind scenario (a time run's are fixed by :mod:`sims.metrics`);
    ``preset_notes`` explain the presets that make a lecture claim fail;
    ``frequency_labels`` name the curves of a frequency-kind run (``magnitude_db`` keys).
    """

    id: str
    figures: tuple[str, ...]
    chapter: int | None  # None: a figure of one of the two papers (``smc-``, ``parallel-``)
    plant: str
    method: str
    title: Text
    description: Text
    params: tuple[Param, ...]
    plant_params: tuple[Param, ...]
    signals: tuple[Signal, ...]
    dt: float
    duration: float
    build: Callable[..., Any]
    facts: tuple[Fact, ...] = ()
    presets: dict[str, Callable[[], dict[str, Any]]] = field(default_factory=dict)
    kind: str = "time"  # "time", "frequency" or "static"
    output_signal: str = "y"
    reference_signal: str = "r"
    input_signal: str = "u"
    max_duration: float = 600.0
    design_keys: tuple[str, ...] = ()
    design_labels: Mapping[str, DesignLabel] = field(default_factory=dict)
    panel_labels: Mapping[str, Text] = field(default_factory=dict)
    metric_keys: tuple[str, ...] | None = None
    preset_notes: Mapping[str, PresetNote] = field(default_factory=dict)
    frequency_labels: Mapping[str, Text] = field(default_factory=dict)
    #: whether a run reports the disturbance metrics; None: when a parameter is ``t_d`` or
    #: ``disturbance`` (ch. 5, 13, 16)
    disturbance_metrics: bool | None = None
    #: how an apparatus measures a frequency- or static-kind figure (None: it does not)
    experiment: Experiment | None = None
    #: the design keys a run identifies from its record the lecture's way (``Setup.derived``
    #: reads only the time, the measured outputs and the applied input): what a device's
    #: record is identified into too (:func:`sims.runner.identify_record`)
    identifies: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if not set(self.identifies) <= set(self.design_keys):
            raise ValueError(f"{self.id}: identifies keys that are no design keys "
                             f"{sorted(set(self.identifies) - set(self.design_keys))}")
        unknown = set(self.preset_notes) - set(self.presets)
        if unknown:
            raise ValueError(f"{self.id}: notes of unknown presets {sorted(unknown)}")
        ids = {f.id for f in self.facts}
        for name, note in self.preset_notes.items():
            if not set(note.facts) <= ids:
                raise ValueError(f"{self.id}: preset note {name} names unknown facts "
                                 f"{sorted(set(note.facts) - ids)}")
        if len(set(self.design_keys)) != len(self.design_keys):
            raise ValueError(f"{self.id}: a design key is listed twice")

    def _unit_of(self, signal: str) -> str:
        return next((s.unit for s in self.signals if s.name == signal), "")

    def metric_info(self) -> dict[str, dict[str, Any]]:
        """``{metric: {"label", "unit"}}`` for every metric a run can report."""
        if self.metric_keys is not None:
            keys: tuple[str, ...] = self.metric_keys
        else:
            keys = labels.TIME_METRICS
            # a disturbance time (ch. 5, 13) or switch (ch. 16): disturbance metrics too
            with_disturbance = self.disturbance_metrics
            if with_disturbance is None:
                with_disturbance = any(p.name in ("t_d", "disturbance") for p in self.params)
            if with_disturbance:
                keys += labels.DISTURBANCE_METRICS
        y, u = self._unit_of(self.output_signal), self._unit_of(self.input_signal)
        u_label = next((s.label for s in self.signals if s.name == self.input_signal), None)
        return {k: labels.METRICS[k].resolve(y, u, u_label) for k in keys}

    def step_info(self) -> dict[str, dict[str, Any]]:
        """``{field: {"label", "unit"}}`` of the entries of a run's ``steps``."""
        y, u = self._unit_of(self.output_signal), self._unit_of(self.input_signal)
        return {k: m.resolve(y, u) for k, m in labels.STEP_FIELDS.items()}

    def panel_info(self) -> dict[str, dict[str, Any]]:
        """``{panel: {"label", "unit"}}``: the axis title of each plot, its unit the one
        its signals share (empty when they differ)."""
        out: dict[str, dict[str, Any]] = {}
        for panel in dict.fromkeys(s.panel for s in self.signals):
            label = self.panel_labels.get(panel) or labels.PANELS[panel]
            units = {s.unit for s in self.signals if s.panel == panel}
            out[panel] = {"label": label.to_dict(),
                          "unit": units.pop() if len(units) == 1 else ""}
        return out

    def design_info(self) -> dict[str, dict[str, Any]]:
        """``{design_key: {"label", "unit", "tex", "kind", ...}}`` (:mod:`sims.labels`)."""
        units = {p.name: p.unit for p in self.params}
        return labels.design_info(self.design_keys, self.design_labels, units)

    def simulated_design_keys(self) -> frozenset[str]:
        """The design keys measured on the run rather than designed."""
        info = self.design_info()
        return frozenset(k for k, v in info.items() if v.get("simulated"))

    def summary(self) -> dict[str, Any]:
        """The list item of ``GET /api/scenarios`` (api.md)."""
        return {
            "id": self.id,
            "figures": list(self.figures),
            "chapter": self.chapter,
            "plant": self.plant,
            "method": self.method,
            "method_label": labels.METHODS[self.method].to_dict(),
            "plant_label": labels.PLANTS[self.plant].to_dict(),
            "kind": self.kind,
            "title": self.title.to_dict(),
            "params": [p.to_dict() for p in self.params],
            "signals": [s.name for s in self.signals],
            "dt": self.dt,
            "duration": self.duration,
        }

    def detail(self) -> dict[str, Any]:
        """``GET /api/scenarios/{id}``: the summary plus description, facts, plant settings."""
        out = self.summary()
        out["description"] = self.description.to_dict()
        simulated = self.simulated_design_keys()
        out["facts"] = [f.to_dict(simulated) for f in self.facts]
        out["signal_info"] = [s.to_dict() for s in self.signals]
        out["plant_params"] = [p.to_dict() for p in self.plant_params]
        out["presets"] = {name: make() for name, make in self.presets.items()}
        out["preset_labels"] = {name: labels.PRESETS[name].to_dict()
                                for name in ("ideal", *self.presets)}
        out["preset_notes"] = {k: v.to_dict() for k, v in self.preset_notes.items()}
        out["metric_info"] = self.metric_info()
        out["design_info"] = self.design_info()
        out["panel_info"] = self.panel_info()
        if self.kind == "time":
            out["step_info"] = self.step_info()
        elif self.kind == "frequency":
            out["frequency_info"] = {k: {"label": v.to_dict()}
                                     for k, v in self.frequency_labels.items()}
        if self.experiment is not None:
            out["experiment"] = self.experiment.detail(self)
        out["max_duration"] = self.max_duration
        out["output_signal"] = self.output_signal
        out["reference_signal"] = self.reference_signal
        out["input_signal"] = self.input_signal
        return out


def float_param(name: str, value: float, lo: float, hi: float, unit: str, ja: str, en: str,
                source: str = "", log: bool = False, step: float | None = None) -> Param:
    """Shorthand for a float :class:`Param`."""
    return Param(name, value, lo, hi, unit, Text(ja, en), source=source, log=log, step=step)


# ------------------------------------------------------------ criteria for claims in words
# The lecture says "no overshoot", "converges", "saturates" without a number; these are the
# product's readings of those words, shown to the student with every fact that uses them.

#: "オーバーシュートがない/見られない": not visible at the figure's scale
NO_OVERSHOOT_PCT = 0.5
#: "オーバーシュートが(比較的)小さい": the classic 10 % overshoot specification
SMALL_OVERSHOOT_PCT = 10.0
#: "オーバーシュートが現れる": outside the ±2 % settling band of the metrics
VISIBLE_OVERSHOOT_PCT = 2.0
#: "大きなオーバーシュート": a fifth of the step or more
LARGE_OVERSHOOT_PCT = 20.0
#: "目標値に収束する": the remaining error is within 1 % of the reference
CONVERGED_FRACTION = 0.01
#: "v は飽和している": at its limit for at least 1 % of the run
SATURATED_FRACTION = 0.01


def _pct(x: float) -> str:
    return f"{x:g} %"


_SUPERSCRIPT = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")


def number_text(x: float) -> str:
    """``x`` for a criterion's text: ``0.8``, ``10⁻⁹``, ``2×10⁻³``."""
    if x == 0 or 1e-3 <= abs(x) < 1e5:
        return f"{x:g}"
    mantissa, _, exponent = f"{x:.0e}".partition("e")
    power = "10" + str(int(exponent)).translate(_SUPERSCRIPT)
    return power if mantissa == "1" else f"{mantissa}×{power}"


def no_overshoot() -> Criterion:
    b = NO_OVERSHOOT_PCT
    return Criterion("<=", b, Text(f"基準: オーバーシュート ≤ {_pct(b)} (図の縮尺では見えない)",
                                   f"criterion: overshoot ≤ {_pct(b)} (invisible at the "
                                   "figure's scale)"))


def small_overshoot() -> Criterion:
    b = SMALL_OVERSHOOT_PCT
    return Criterion("<=", b, Text(f"基準: オーバーシュート ≤ {_pct(b)}",
                                   f"criterion: overshoot ≤ {_pct(b)}"))


def visible_overshoot() -> Criterion:
    b = VISIBLE_OVERSHOOT_PCT
    return Criterion(">=", b, Text(f"基準: オーバーシュート ≥ {_pct(b)} (±2 % の整定幅の外)",
                                   f"criterion: overshoot ≥ {_pct(b)} (outside the ±2 % "
                                   "settling band)"))


def large_overshoot() -> Criterion:
    b = LARGE_OVERSHOOT_PCT
    return Criterion(">=", b, Text(f"基準: オーバーシュート ≥ {_pct(b)}",
                                   f"criterion: overshoot ≥ {_pct(b)}"))


def converges(of: str = "r_f") -> Criterion:
    """|final error| / |``of``| ≤ 1 % (the key divides by ``params.<of>``)."""
    b = CONVERGED_FRACTION
    return Criterion("<=", b, Text(f"基準: |偏差|/{of} ≤ {b:g} (最後に残る偏差が {of} の "
                                   f"{_pct(100 * b)} 以内)",
                                   f"criterion: |error|/{of} ≤ {b:g} (the remaining error "
                                   f"within {_pct(100 * b)} of {of})"))


def does_not_converge(of: str = "a_0") -> Criterion:
    """"収束しない" / "偏差が残る": more offset than :func:`converges` allows."""
    b = CONVERGED_FRACTION
    return Criterion(">", b, Text(f"基準: |偏差|/{of} > {b:g} (収束の基準の逆)",
                                  f"criterion: |error|/{of} > {b:g} (the converse of the "
                                  "convergence criterion)"))


def saturates() -> Criterion:
    b = SATURATED_FRACTION
    return Criterion(">=", b, Text(f"基準: 入力が制限値にある時間の割合 ≥ {b:g} "
                                   f"({_pct(100 * b)})",
                                   f"criterion: fraction of the run with the input at its "
                                   f"limit ≥ {b:g} ({_pct(100 * b)})"))
