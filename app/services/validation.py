"""Quick in-process validation of user input, before anything reaches a worker pool.

It calls the validation :func:`sims.run` itself uses
(:func:`sims.runner.validate_request`), so a 422 never waits for a busy or still-warming
pool. The workers validate again; their
ParamError is mapped to the same 422.
"""

from __future__ import annotations

from typing import Any

from sims import ParamError, get_scenario
from sims.runner import validate_request
from sims.scenarios.base import Scenario

from .errors import ScenarioNotFoundError


def scenario_or_404(scenario_id: str) -> Scenario:
    """The scenario (figure aliases resolve), or :class:`ScenarioNotFoundError`."""
    try:
        return get_scenario(scenario_id)
    except KeyError:
        raise ScenarioNotFoundError(scenario_id) from None


#: most numbers one run reply may carry (times and signals, the reference run's too):
#: about 10 MB of JSON. A reply is built in one piece, so its size is the memory it takes.
MAX_REPLY_VALUES = 500_000


def reply_points_limit(scenario: Scenario, with_reference: bool = False) -> int:
    """Most time points a reply of ``scenario`` may have within :data:`MAX_REPLY_VALUES`."""
    per_point = (1 + len(scenario.signals)) * (2 if with_reference else 1)
    return MAX_REPLY_VALUES // per_point


def check_run(
    scenario: Scenario,
    params: dict[str, Any] | None,
    plant: dict[str, Any] | None,
    duration: float | None = None,
    max_points: int | None = None,
    with_reference: bool = False,
) -> dict[str, Any]:
    """Validate the inputs of one run with :func:`sims.runner.validate_request`, and that
    its reply stays within :data:`MAX_REPLY_VALUES` numbers.

    Returns
    -------
    dict
        The effective parameters (defaults merged with ``params``).

    Raises
    ------
    ParamError
        Listing every bad field with its value and allowed range.
    """
    values, _, duration_s, points = validate_request(scenario, params, plant, duration,
                                                     max_points)
    samples = int(round(duration_s / scenario.dt)) + 1
    shown = samples if points is None else min(samples, points)
    limit = reply_points_limit(scenario, with_reference)
    if shown > limit:
        signals = 1 + len(scenario.signals)
        raise ParamError([error_entry(
            ["max_points"], points,
            f"a reply of {shown} points × {signals} signals"
            f"{' × 2 (with the reference run)' if with_reference else ''} exceeds "
            f"{MAX_REPLY_VALUES} numbers; ask for at most {limit} points (or a shorter "
            "duration)", {"min": 10, "max": limit}, type_="reply_too_large")])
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
