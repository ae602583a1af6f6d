"""Quick in-process validation of user input, before anything reaches a worker pool.

It applies the very rules and error entries of :func:`sims.run` (the scenario's
declared parameter specs, ``sims.params.validate`` and ``sims.runner.resolve_plant``) so
a 422 never waits for a busy or still-warming pool. The workers validate again; their
ParamError is mapped to the same 422.
"""

from __future__ import annotations

from typing import Any

from sims import ParamError, get_scenario
from sims.params import Param, validate
from sims.runner import resolve_plant
from sims.scenarios.base import Scenario

from .errors import ScenarioNotFoundError

MAX_POINTS_SPEC = Param("max_points", 0, 10, 200_000, kind="int")


def scenario_or_404(scenario_id: str) -> Scenario:
    """The scenario (figure aliases resolve), or :class:`ScenarioNotFoundError`."""
    try:
        return get_scenario(scenario_id)
    except KeyError:
        raise ScenarioNotFoundError(scenario_id) from None


def duration_spec(scenario: Scenario) -> Param:
    """The allowed simulated duration of ``scenario`` (as in :func:`sims.run`)."""
    return Param("duration", scenario.duration, scenario.dt * 10, scenario.max_duration, "s")


def check_run(
    scenario: Scenario,
    params: dict[str, Any] | None,
    plant: dict[str, Any] | None,
    duration: float | None = None,
    max_points: int | None = None,
) -> dict[str, Any]:
    """Validate the inputs of one run.

    Returns
    -------
    dict
        The effective parameters (defaults merged with ``params``).

    Raises
    ------
    ParamError
        Listing every bad field with its value and allowed range.
    """
    errors: list[dict[str, Any]] = []
    values: dict[str, Any] = {}
    try:
        values = validate(scenario.params, params, "params")
    except ParamError as exc:
        errors.extend(exc.errors)
    try:
        resolve_plant(scenario, plant)
    except ParamError as exc:
        errors.extend(exc.errors)
    if duration is not None:
        try:
            duration_spec(scenario).coerce(duration, "duration")
        except ParamError as exc:
            errors.extend(exc.errors)
    if max_points is not None:
        try:
            MAX_POINTS_SPEC.coerce(max_points, "max_points")
        except ParamError as exc:
            errors.extend(exc.errors)
    if errors:
        raise ParamError(errors)
    return values


def error_entry(loc: list[Any], value: Any, msg: str, allowed: dict[str, Any] | None = None,
                type_: str = "value_error") -> dict[str, Any]:
    """An error entry in the shape sims uses (``loc, field, value, msg, allowed``)."""
    dotted = ".".join(str(p) for p in loc)
    field_name = next((str(p) for p in reversed(loc) if isinstance(p, str)), dotted)
    return {"loc": list(loc), "field": field_name, "value": value,
            "msg": f"{dotted}: {msg}" if dotted else msg, "allowed": allowed or {},
            "type": type_}


def pydantic_errors(errors: list[dict[str, Any]], strip_body: bool = True) -> list[dict[str, Any]]:
    """Turn pydantic's error list into entries naming field, value and message."""
    out = []
    for err in errors:
        loc = list(err.get("loc", ()))
        if strip_body and loc and loc[0] == "body":
            loc = loc[1:]
        value = err.get("input")
        if not isinstance(value, (int, float, str, bool, type(None), list, dict)):
            value = repr(value)
        out.append(error_entry(loc or ["body"], value, str(err.get("msg", "invalid")),
                               type_=str(err.get("type", "value_error"))))
    return out
