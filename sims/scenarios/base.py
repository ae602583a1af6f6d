"""What a scenario is: one lecture figure (or figures drawn from one run)."""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..design.result import Design
from ..engine import ControllerModel, SimResult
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
UNIT_SCALE = {("mm", "m"): 1e-3, ("cm", "m"): 1e-2}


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

    def __post_init__(self) -> None:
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

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"id": self.id, "text": self.text.to_dict(),
                               "source": self.source}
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


@dataclass
class FrequencyData:
    """What a frequency-kind scenario's build returns instead of a :class:`Setup`."""

    omega: np.ndarray
    magnitude: dict[str, np.ndarray]  # |G(jω)| (ratio)
    design: Any
    phase_deg: dict[str, np.ndarray] = field(default_factory=dict)
    metrics: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Scenario:
    """One lecture figure as a runnable, tunable simulation.

    ``build(params, plant, dt, duration)`` returns a :class:`Setup`; ``params`` and
    ``plant`` are validated dicts of this scenario's :attr:`params` and
    :attr:`plant_params`.
    """

    id: str
    figures: tuple[str, ...]
    chapter: int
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
    kind: str = "time"  # "time" or "frequency"
    output_signal: str = "y"
    reference_signal: str = "r"
    input_signal: str = "u"
    max_duration: float = 600.0

    def summary(self) -> dict[str, Any]:
        """The list item of ``GET /api/scenarios`` (api.md)."""
        return {
            "id": self.id,
            "figures": list(self.figures),
            "chapter": self.chapter,
            "plant": self.plant,
            "method": self.method,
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
        out["facts"] = [f.to_dict() for f in self.facts]
        out["signal_info"] = [s.to_dict() for s in self.signals]
        out["plant_params"] = [p.to_dict() for p in self.plant_params]
        out["presets"] = {name: make() for name, make in self.presets.items()}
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


def saturates() -> Criterion:
    b = SATURATED_FRACTION
    return Criterion(">=", b, Text(f"基準: 入力が制限値にある時間の割合 ≥ {b:g} "
                                   f"({_pct(100 * b)})",
                                   f"criterion: fraction of the run with the input at its "
                                   f"limit ≥ {b:g} ({_pct(100 * b)})"))
