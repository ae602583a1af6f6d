"""What a scenario is: one lecture figure (or figures drawn from one run)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..design.result import Design
from ..engine import ControllerModel, SimResult
from ..params import Param, Text
from ..plants.base import PlantModel, Sensor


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


@dataclass(frozen=True)
class Fact:
    """A number or claim the lecture states about a figure.

    ``value`` is the lecture's printed number (the specification, quoted, never used by
    the simulation); ``key`` says where the product's computed counterpart is found
    (``design.K_a``, ``metrics.overshoot_pct``) so tests and the UI can compare.
    """

    id: str
    text: Text
    source: str
    key: str = ""
    value: float | None = None
    unit: str = ""
    tolerance: float | None = None

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"id": self.id, "text": self.text.to_dict(),
                               "source": self.source}
        if self.key:
            out["key"] = self.key
        if self.value is not None:
            out["value"] = self.value
            out["unit"] = self.unit
            if self.tolerance is not None:
                out["tolerance"] = self.tolerance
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
