"""What a controller is on the wire: one card per controller step.

A :class:`ControllerCard` is the single table of a controller the firmware also runs: its
name and wire id (SET_CONTROLLER ``id``, PROTOCOL.md §5), the layout of its packed
parameters (names, the domain each must lie in, which one is Δt), its state size, the
names of its logged signals and the njit step that is the specification of its arithmetic.
Each controller module of :mod:`sims.controllers` declares its cards (``CARDS``);
:mod:`sims.controllers.cards` collects them. The firmware's ids and layouts
(``hardware/firmware/core/controller_cards.hpp``), the host codec's ``Controller`` enum and
the table of PROTOCOL.md §5 are generated from, or checked against, these cards.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

#: domain of a packed parameter -> what the firmware accepts (SET_CONTROLLER validation)
DOMAINS: dict[str, str] = {
    "real": "finite",
    "positive": "finite and > 0",
    "positive_inf": "> 0, +inf allowed (no limit / no integral action)",
    "nonneg": "finite and ≥ 0",
    "nonneg_inf": "≥ 0, +inf allowed (no limit)",
    "fraction": "0 ≤ x < 1 (a filter pole e^{−Δt/T})",
    "nonzero": "finite and ≠ 0",
    "flag": "0 or 1",
    "dt": "the sample period Δt of SET_CONTROLLER (within 1e-9 relative)",
    "layout": "a size of the layout (integer, see the layout rule)",
}


def in_domain(value: float, domain: str, dt: float | None = None) -> bool:
    """Whether ``value`` lies in ``domain`` (:data:`DOMAINS`); ``dt`` for ``"dt"``."""
    if math.isnan(value):
        return False
    if domain == "real":
        return math.isfinite(value)
    if domain == "positive":
        return math.isfinite(value) and value > 0.0
    if domain == "positive_inf":
        return value > 0.0
    if domain == "nonneg":
        return math.isfinite(value) and value >= 0.0
    if domain == "nonneg_inf":
        return value >= 0.0
    if domain == "fraction":
        return 0.0 <= value < 1.0
    if domain == "nonzero":
        return math.isfinite(value) and value != 0.0
    if domain == "flag":
        return value in (0.0, 1.0)
    if domain == "dt":
        return dt is None or abs(value - dt) <= 1e-9 * dt
    if domain == "layout":
        return math.isfinite(value) and value == math.floor(value) and value >= 0.0
    raise KeyError(f"unknown parameter domain {domain!r}")


@dataclass(frozen=True)
class ControllerCard:
    """One controller as sims and the firmware both know it.

    Parameters
    ----------
    name : str
        Firmware name (HELLO_REPLY), lower case, e.g. ``"pi_aw"``.
    wire_id : int
        SET_CONTROLLER ``id`` (PROTOCOL.md §5), 0…254.
    step : callable
        The njit step ``step(state, params, y_meas, ref, t, u_out, log_out)`` of
        :data:`sims.signatures.CONTROLLER_STEP`: the specification the firmware repeats.
    params : tuple of str
        Names of the packed parameters, in order. For a layout whose length depends on
        the parameters (``mode_imc``) the fixed head only; ``layout`` describes the rest.
    domains : tuple of str
        The :data:`DOMAINS` key of each entry of ``params``.
    n_params : (int, int)
        Fewest and most packed parameters.
    log_names : tuple of str or None
        The signals the step writes into ``log_out``, in order; None when the scenario
        names them (the state-feedback step: its ``ControllerModel.log_names``) and
        ``log_count`` counts them from the parameters.
    state : int or callable
        Number of state entries (sims' ``state0`` size), or ``state(params) -> int``.
    state_names : str
        The state layout in words (PROTOCOL.md), e.g. ``"[x_c]"``.
    equations : str
        The lecture equations/figures the step implements, e.g. ``"(5.8)(5.17)"``.
    layout : str
        What PROTOCOL.md says about the parameters beyond their names (may be empty).
    tail_domain : str
        Domain of the entries after ``params`` (variable layouts).
    signals : int or callable
        Measured signals the step reads (``y_meas`` entries, SET_CONTROLLER ``n_y``), or
        ``signals(params) -> int``.
    log_count : callable, optional
        ``log_count(params) -> int`` when ``log_names`` is None.
    max_log : int
        Most logged signals (the firmware's log buffer); ``len(log_names)`` by default.
    """

    name: str
    wire_id: int
    step: Callable
    params: tuple[str, ...]
    domains: tuple[str, ...]
    n_params: tuple[int, int]
    log_names: tuple[str, ...] | None
    state: int | Callable[[Sequence[float]], int]
    state_names: str
    equations: str
    layout: str = ""
    tail_domain: str = "real"
    signals: int | Callable[[Sequence[float]], int] = 1
    log_count: Callable[[Sequence[float]], int] | None = None
    max_log: int = 0

    def __post_init__(self) -> None:
        if (self.log_names is None) != (self.log_count is not None):
            raise ValueError(f"card {self.name}: log names, or a log count from the params")
        if self.log_names is not None:
            object.__setattr__(self, "max_log", max(self.max_log, len(self.log_names)))
        if not self.name.isidentifier() or self.name != self.name.lower():
            raise ValueError(f"card {self.name!r}: the name is a lower-case identifier")
        if not 0 <= self.wire_id < 255:
            raise ValueError(f"card {self.name}: wire id {self.wire_id} outside 0…254")
        if len(self.domains) != len(self.params):
            raise ValueError(f"card {self.name}: one domain per parameter")
        for d in (*self.domains, self.tail_domain):
            if d not in DOMAINS:
                raise ValueError(f"card {self.name}: unknown domain {d!r}")
        lo, hi = self.n_params
        if not 0 <= lo <= hi <= 255 or (lo == hi and lo != len(self.params)):
            raise ValueError(f"card {self.name}: bad parameter count {self.n_params}")
        if self.domains.count("dt") > 1:
            raise ValueError(f"card {self.name}: at most one Δt")

    @property
    def dt_index(self) -> int | None:
        """Index of Δt in the packed parameters; None when Δt is implicit (``mode_imc``:
        in the ZOH matrices)."""
        return self.domains.index("dt") if "dt" in self.domains else None

    @property
    def fixed_state(self) -> int | None:
        """The state size when it does not depend on the parameters, else None."""
        return self.state if isinstance(self.state, int) else None

    def state_size(self, params: Sequence[float]) -> int:
        """Number of state entries the step uses with these packed parameters."""
        return self.state if isinstance(self.state, int) else int(self.state(params))

    def n_log(self, params: Sequence[float]) -> int:
        """Number of signals the step logs with these packed parameters."""
        if self.log_names is not None:
            return len(self.log_names)
        assert self.log_count is not None
        return int(self.log_count(params))

    def n_signals(self, params: Sequence[float]) -> int:
        """Measured signals the step reads with these packed parameters."""
        return self.signals if isinstance(self.signals, int) else int(self.signals(params))

    @property
    def fixed_signals(self) -> int | None:
        """The measured-signal count when it does not depend on the parameters."""
        return self.signals if isinstance(self.signals, int) else None

    def domain(self, i: int) -> str:
        """Domain of packed parameter ``i``."""
        return self.domains[i] if i < len(self.domains) else self.tail_domain

    @property
    def symbol(self) -> str:
        """The C++ enumerator: ``kCtrl`` + the name in CamelCase (``pi_aw`` → ``kCtrlPiAw``)."""
        return "kCtrl" + "".join(part.capitalize() for part in self.name.split("_"))

    @property
    def step_name(self) -> str:
        """``module.function`` of the step (``sims.controllers.pid.pi_step``)."""
        py = getattr(self.step, "py_func", self.step)
        return f"{py.__module__}.{py.__name__}"
