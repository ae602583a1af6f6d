"""Functions executed inside the worker processes of the simulation pools.

Everything here must be importable by a freshly spawned interpreter and return plain,
picklable, JSON-ready data. :class:`sims.ParamError` does not survive pickling (its
constructor takes the error list, its ``args`` hold the message), so it is caught here
and returned as a structured error instead.
"""

from __future__ import annotations

import math
import os
from typing import Any

import numpy as np

from sims import ParamError, list_scenarios, run

WARM_MAX_POINTS = 10


def init_worker(warm: tuple[str, ...] | None) -> None:
    """Pool initializer: compile (numba JIT) the given scenarios once in this process.

    Parameters
    ----------
    warm : tuple of str or None
        Scenario ids to run once with a short duration; None runs every scenario.
        Failures are ignored: warming is an optimisation, never a requirement.
    """
    ids = [sc.id for sc in list_scenarios()] if warm is None else list(warm)
    for sid in ids:
        try:
            run(sid, max_points=WARM_MAX_POINTS, duration=_short_duration(sid))
        except Exception:  # noqa: BLE001 - warming must never break the pool
            pass


def _short_duration(scenario_id: str) -> float | None:
    from sims import get_scenario

    sc = get_scenario(scenario_id)
    return None if sc.kind != "time" else max(sc.dt * 10, min(sc.duration, 0.5))


def ping() -> int:
    """Return the worker's pid (used to start and await the workers)."""
    return os.getpid()


def sanitize(value: Any) -> Any:
    """Recursively turn numpy scalars/arrays into Python values and NaN/inf into None."""
    if isinstance(value, bool) or value is None or isinstance(value, (int, str)):
        return value
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, np.ndarray):
        return sanitize(value.tolist())
    if isinstance(value, (np.floating, np.integer, np.bool_)):
        return sanitize(value.item())
    if isinstance(value, complex):
        return [sanitize(value.real), sanitize(value.imag)]
    if isinstance(value, dict):
        return {str(k): sanitize(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [sanitize(v) for v in value]
    return value


def run_scenario(
    scenario_id: str,
    params: dict[str, Any] | None,
    plant: dict[str, Any] | None,
    duration: float | None,
    max_points: int | None,
    with_reference: bool,
) -> dict[str, Any]:
    """Run one scenario and package the outcome.

    Returns
    -------
    dict
        ``{"ok": True, "result": <run response>}``, or ``{"ok": False, "errors": [...]}``
        for invalid input, or ``{"ok": False, "not_found": id}`` for an unknown scenario.
    """
    try:
        result = run(scenario_id, params=params, plant=plant, duration=duration,
                     max_points=max_points, with_reference=with_reference)
    except ParamError as exc:
        return {"ok": False, "errors": sanitize(exc.errors)}
    except KeyError:
        return {"ok": False, "not_found": scenario_id}
    return {"ok": True, "result": sanitize(result.to_dict())}


def run_batch_chunk(
    scenario_id: str,
    points: list[dict[str, Any]],
    fixed: dict[str, Any] | None,
    plant: dict[str, Any] | None,
    duration: float | None,
    metrics: list[str] | None,
) -> list[dict[str, Any]]:
    """Run several parameter points of one scenario and keep only their metrics.

    Parameters
    ----------
    points : list of dict
        The swept parameters of each run; merged over ``fixed``.
    metrics : list of str, optional
        Metrics to keep (``stable`` is always kept); None keeps all.

    Returns
    -------
    list of dict
        One ``{"metrics": {...}}`` (or ``{"metrics": {...}, "error": msg}``) per point.
    """
    out: list[dict[str, Any]] = []
    for point in points:
        try:
            r = run(scenario_id, params={**(fixed or {}), **point}, plant=plant,
                    duration=duration, max_points=WARM_MAX_POINTS)
        except ParamError as exc:
            out.append({"metrics": {"stable": None}, "error": str(exc)})
            continue
        except Exception as exc:  # noqa: BLE001 - one bad point must not fail the job
            out.append({"metrics": {"stable": None}, "error": f"{type(exc).__name__}: {exc}"})
            continue
        values = sanitize(r.metrics)
        if metrics is not None:
            values = {m: values.get(m) for m in metrics if m != "stable"}
            values["stable"] = sanitize(r.metrics.get("stable"))
        out.append({"metrics": values})
    return out


def metric_names(scenario_id: str) -> list[str]:
    """Names of the metrics a run of this scenario reports (from a very short run)."""
    from sims import get_scenario

    sc = get_scenario(scenario_id)
    r = run(scenario_id, max_points=WARM_MAX_POINTS, duration=_short_duration(sc.id))
    return list(r.metrics)
