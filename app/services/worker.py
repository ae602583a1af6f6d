"""Functions executed inside the worker processes of the simulation pools.

Everything here must be importable by a freshly spawned interpreter and return plain,
picklable, JSON-ready data. :class:`sims.ParamError` does not survive pickling (its
constructor takes the error list, its ``args`` hold the message), so it is caught here
and returned as a structured error instead.
"""

from __future__ import annotations

import contextlib
import os
import zlib
from typing import Any

import numpy as np

from sims import ParamError, RunResult, get_scenario, list_scenarios, run
from sims.encoding import clean
from sims.labels import batch_metric_name, run_metric_key
from sims.messages import notes_i18n

from .lifeline import exit_with_parent

WARM_MAX_POINTS = 10
DEFLATE_MIN_BYTES = 2048  # below this a deflated message saves less than it costs to make
DEFLATE_LEVEL = 1  # 3x smaller than the JSON of a run, at 40 % of the CPU of level 6


def init_worker(warm: tuple[str, ...] | None, nice: int = 0) -> None:
    """Pool initializer: lower this process's priority by ``nice``, then compile (numba
    JIT) the given scenarios once in it.

    Parameters
    ----------
    warm : tuple of str or None
        Scenario ids to run once with a short duration; None runs every scenario.
        Failures are ignored: warming is an optimisation, never a requirement.
    nice : int
        ``os.nice`` increment (the batch pool's: the scheduler then runs live tuning
        first whenever both want a core).
    """
    exit_with_parent()
    if nice:
        with contextlib.suppress(OSError):
            os.nice(nice)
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


def run_scenario(
    scenario_id: str,
    params: dict[str, Any] | None,
    plant: dict[str, Any] | None,
    duration: float | None,
    max_points: int | None,
    with_reference: bool,
    deflate: bool = False,
    experiment: bool = False,
) -> dict[str, Any]:
    """Run one scenario and encode the outcome here, in the worker.

    Parameters
    ----------
    deflate : bool
        Compress a response of at least :data:`DEFLATE_MIN_BYTES` to a zlib stream
        (RFC 1950), which ``WS /ws/tune?compress=deflate`` forwards in a binary frame.
    experiment : bool
        Run the scenario's experiment (:func:`sims.run`'s ``experiment``).

    Returns
    -------
    dict
        ``{"ok": True, "json": <run response as JSON bytes>, "deflated": False}``
        (:mod:`sims.encoding`: the event loop only forwards the bytes), or with
        ``"deflated": True`` the zlib stream of those bytes; or
        ``{"ok": False, "errors": [...]}`` for invalid input, or
        ``{"ok": False, "not_found": id}`` for an unknown scenario id.
        Any other exception — a ``KeyError`` inside a scenario included — propagates:
        it is a failure of the run, not an unknown scenario.
    """
    try:
        get_scenario(scenario_id)
    except KeyError:
        return {"ok": False, "not_found": scenario_id}
    try:
        result = run(scenario_id, params=params, plant=plant, duration=duration,
                     max_points=max_points, with_reference=with_reference,
                     experiment=experiment)
    except ParamError as exc:
        return {"ok": False, "errors": clean(exc.errors)}
    return {"ok": True, **deflated(result.to_json(), deflate)}


def deflated(body: bytes, deflate: bool) -> dict[str, Any]:
    """``{"json": body, "deflated": False}``, or (``deflate`` and ``body`` at least
    :data:`DEFLATE_MIN_BYTES` long: where it pays) its zlib stream with ``True``."""
    if deflate and len(body) >= DEFLATE_MIN_BYTES:
        return {"json": zlib.compress(body, DEFLATE_LEVEL), "deflated": True}
    return {"json": body, "deflated": False}


def run_batch_chunk(
    scenario_id: str,
    points: list[dict[str, Any]],
    fixed: dict[str, Any] | None,
    plant: dict[str, Any] | None,
    duration: float | None,
    metrics: list[str] | None,
) -> list[dict[str, Any]]:
    """Run several parameter points of one scenario and keep their metrics, the notes of
    those metrics and the scalar design values.

    Parameters
    ----------
    points : list of dict
        The swept parameters of each run; merged over ``fixed``.
    metrics : list of str, optional
        Metrics to keep, by batch name (``max_abs_input``) or deprecated alias (the run
        key ``max_abs_u``; kept under the name asked for); ``stable`` is always kept. None
        keeps all, by their batch names (:data:`sims.labels.METRIC_RENAMES`).

    Returns
    -------
    list of dict
        One row per point: ``{"metrics": {...}, "metric_notes": {name: English note},
        "metric_notes_i18n": {name: {"id", "ja", "en", "params"?}}, "design": {...}}``,
        plus ``"error": msg`` for a run that failed (its ``metrics`` then
        ``{"stable": None}``).
    """
    out: list[dict[str, Any]] = []
    for point in points:
        try:
            r = run(scenario_id, params={**(fixed or {}), **point}, plant=plant,
                    duration=duration, max_points=WARM_MAX_POINTS)
        except ParamError as exc:
            out.append(_failed_row(str(exc)))
            continue
        except Exception as exc:  # noqa: BLE001 - one bad point must not fail the job
            out.append(_failed_row(f"{type(exc).__name__}: {exc}"))
            continue
        out.append(batch_row(r, metrics))
    return out


def _failed_row(error: str) -> dict[str, Any]:
    return {"metrics": {"stable": None}, "metric_notes": {}, "metric_notes_i18n": {},
            "design": {}, "error": error}


def batch_row(r: RunResult, metrics: list[str] | None) -> dict[str, Any]:
    """The batch row of one run: its metrics by batch name (or the names asked for),
    their notes, and its scalar design values (:func:`scalar_design`)."""
    if metrics is None:
        names = {batch_metric_name(k): k for k in r.metrics}
    else:
        names = {m: run_metric_key(m) for m in metrics if m != "stable"}
        names["stable"] = "stable"
    values = clean({name: r.metrics.get(key) for name, key in names.items()})
    i18n = notes_i18n(r.metric_messages)
    noted = dict(names)
    if "steps" in r.metric_notes and any(k in STEP_METRICS for k in names.values()):
        noted["steps"] = "steps"  # "last step ... cut short, not measured"
    notes = {name: r.metric_notes[key] for name, key in noted.items() if key in r.metric_notes}
    notes_i18n_kept = {name: i18n[key] for name, key in noted.items() if key in i18n}
    return {"metrics": values, "metric_notes": notes,
            "metric_notes_i18n": clean(notes_i18n_kept),
            "design": scalar_design(r.design)}


#: the step metrics whose notes come with the ``steps`` note
STEP_METRICS = ("overshoot_pct", "undershoot_pct", "rise_time", "settling_time",
                "steady_state_error")


def scalar_design(design: dict[str, Any]) -> dict[str, Any]:
    """The design entries that are one number or one boolean (NaN/inf as None): gains
    and times such as ``K_P``, ``T_I``, ``F_1``, ``K_a``, the parameters a design echoes
    (``T_f``), measured scalars (``k_identified``, ``overshoot_main``). Left out: vectors,
    matrices, poles, transfer functions, groups (``margins``), curves and notes."""
    return clean({k: v for k, v in design.items()
                  if isinstance(v, (bool, int, float, np.integer, np.floating, np.bool_))})


def metric_names(scenario_id: str) -> list[str]:
    """Names of the metrics a run of this scenario reports (from a very short run)."""
    from sims import get_scenario

    sc = get_scenario(scenario_id)
    r = run(scenario_id, max_points=WARM_MAX_POINTS, duration=_short_duration(sc.id))
    return list(r.metrics)
