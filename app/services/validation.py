"""Quick in-process validation of user input, before anything reaches a worker pool.

It calls the validation :func:`sims.run` itself uses
(:func:`sims.runner.validate_request`), so a 422 never waits for a busy or still-warming
pool. The workers validate again; their
ParamError is mapped to the same 422.
"""

from __future__ import annotations

from typing import Any

from sims import get_scenario
from sims.runner import validate_request
from sims.scenarios.base import Scenario

from .errors import ScenarioNotFoundError


def scenario_or_404(scenario_id: str) -> Scenario:
    """The scenario (figure aliases resolve), or :class:`ScenarioNotFoundError`."""
    try:
        return get_scenario(scenario_id)
    except KeyError:
        raise ScenarioNotFoundError(scenario_id) from None


def check_run(
    scenario: Scenario,
    params: dict[str, Any] | None,
    plant: dict[str, Any] | None,
    duration: float | None = None,
    max_points: int | None = None,
) -> dict[str, Any]:
    """Validate the inputs of one run with :func:`sims.runner.validate_request`.

    Returns
    -------
    dict
        The effective parameters (defaults merged with ``params``).

    Raises
    ------
    ParamError
        Listing every bad field with its value and allowed range.
    """
    values, _, _, _ = validate_request(scenario, params, plant, duration, max_points)
    return values


def error_entry(loc: list[Any], value: Any, msg: str, allowed: dict[str, Any] | None = None,
                type_: str = "value_error") -> dict[str, Any]:
    """An error entry in the shape sims uses (``loc, field, value, msg, allowed``)."""
    dotted = ".".join(str(p) for p in loc)
    field_name = next((str(p) for p in reversed(loc) if isinstance(p, str)), dotted)
    return {"loc": list(loc), "field": field_name, "value": value,
            "msg": f"{dotted}: {msg}" if dotted else msg, "allowed": allowed or {},
            "type": type_}


MAX_ERRORS = 50  # a reply lists at most this many errors (and says how many there were)


def capped_errors(errors: list[dict[str, Any]], total: int | None = None
                  ) -> list[dict[str, Any]]:
    """The first :data:`MAX_ERRORS` of ``errors``, then one entry counting the rest
    (``total``: how many there were, when ``errors`` is already a prefix)."""
    total = len(errors) if total is None else total
    if total <= MAX_ERRORS:
        return errors
    return [*errors[:MAX_ERRORS],
            error_entry([], None, f"… and {total - MAX_ERRORS} more errors ({total} in "
                        f"all; the first {MAX_ERRORS} are listed)", type_="too_many_errors")]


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
