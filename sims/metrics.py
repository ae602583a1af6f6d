"""Response metrics, measured per reference step.

A piecewise-constant reference (a square wave, a step) is cut where it jumps; each
segment is one step response, measured against its own start and target, so negative
steps and square waves are handled like a single positive step. Aggregates are the worst
case over steps. Anything that cannot be measured is NaN with a reason in ``notes`` —
never an exception; each reason is a message of :mod:`sims.messages` (id, ja, en).

A run has 50 000 samples and a slider re-measures it on every move, so each measurement
is one compiled pass over the samples (:mod:`sims._metric_passes`) instead of a dozen
numpy temporaries; :func:`compute` and :func:`step_metrics` turn what the passes find
into metrics.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import _metric_passes as _passes
from .messages import Message, message

SETTLING_BAND = 0.02  # ±2 % of the step size


@dataclass
class Metrics:
    """Metrics of one run; ``values`` go on the wire, ``notes`` explain NaNs.

    ``notes`` holds the English text of each note (``metric_notes`` on the wire),
    ``messages`` the same notes as :class:`~sims.messages.Message` (id and parameters,
    ``metric_notes_i18n``); :meth:`note` keeps the two in step.
    """

    values: dict[str, Any] = field(default_factory=dict)
    notes: dict[str, str] = field(default_factory=dict)
    steps: list[dict[str, Any]] = field(default_factory=list)
    messages: dict[str, Message] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        out = {k: _finite_or_none(v) for k, v in self.values.items()}
        return out

    def note(self, key: str, msg: Message, keep_first: bool = False) -> None:
        """Record ``msg`` as the note of ``key`` (``keep_first``: unless it has one)."""
        if keep_first and key in self.notes:
            return
        self.notes[key] = msg.en
        self.messages[key] = msg


def _finite_or_none(v: Any) -> Any:
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def step_segments(r: np.ndarray, tol: float | None = None) -> list[tuple[int, int]] | None:
    """Index ranges ``[start, end)`` where ``r`` is constant; None if it is not stepwise.

    A reference counts as stepwise when it changes on fewer than 1 % of the samples.
    """
    r = np.ascontiguousarray(r, float)
    if r.size < 2:
        return None
    scale = _passes.max_abs(r) or 1.0
    tol = 1e-9 * scale if tol is None else tol
    jumps = _passes.jumps(r, tol, math.floor(0.01 * r.size))
    if len(jumps) and jumps[0] < 0:
        return None
    edges = [0, *jumps.tolist(), r.size]
    return [(a, b) for a, b in zip(edges[:-1], edges[1:], strict=True) if b > a]


#: message of a step's note, by the reason :func:`step_metrics` gives
_STEP_NOTES = {"zero step size": "metrics.step_zero_size",
               "did not reach 90 % of the step within the segment": "metrics.step_not_risen",
               "did not settle within ±2 % before the next step": "metrics.step_not_settled"}


def step_metrics(t: np.ndarray, y: np.ndarray, start: float, target: float
                 ) -> tuple[dict[str, float], dict[str, str]]:
    """Metrics of one step from ``start`` to ``target`` over the samples ``t, y``.

    Returns the step's metrics and ``{metric: reason}`` for those that are NaN (each
    reason a key of ``_STEP_NOTES``; :func:`compute` turns it into a message with the
    step's time).
    """
    notes: dict[str, str] = {}
    size = target - start
    out = {"step_size": size, "t_step": float(t[0])}
    if abs(size) < 1e-15:
        nan = math.nan
        out.update(overshoot_pct=nan, undershoot_pct=nan, rise_time=nan,
                   settling_time=nan, steady_state_error=float(target - y[-1]))
        notes["overshoot_pct"] = "zero step size"
        return out, notes
    z_max, z_min, i10, i90, last_out, tail_mean = _passes.step_pass(
        np.ascontiguousarray(y, float), start, size, SETTLING_BAND)
    out["overshoot_pct"] = max(0.0, z_max - 1.0) * 100.0
    out["undershoot_pct"] = max(0.0, -z_min) * 100.0
    t_rel = t - t[0]
    if i90 >= 0:
        out["rise_time"] = float(t_rel[i90] - t_rel[i10])
    else:
        out["rise_time"] = math.nan
        notes["rise_time"] = "did not reach 90 % of the step within the segment"
    if last_out < 0:
        out["settling_time"] = 0.0
    elif last_out >= len(y) - 1 or (t_rel[-1] - t_rel[last_out]) < 0.05 * t_rel[-1]:
        out["settling_time"] = math.nan
        notes["settling_time"] = "did not settle within ±2 % before the next step"
    else:
        out["settling_time"] = float(t_rel[last_out + 1])
    out["steady_state_error"] = float(target - tail_mean)
    return out, notes


def _disturbance_metrics(m: Metrics, t: np.ndarray, r: np.ndarray, y: np.ndarray,
                         t_d: float) -> None:
    """Peak, recovery and final error of ``e = r − y`` over the samples after ``t_d``."""
    if len(r) < 2:
        for key in ("disturbance_peak", "recovery_time", "final_error"):
            m.values[key] = math.nan
            m.note(key, message("metrics.run_ends_before_disturbance"))
        return
    r, y = np.ascontiguousarray(r), np.ascontiguousarray(y)
    i, last_outside = _passes.disturbance_pass(r, y, 0.1)  # |e| beyond 10 % of its peak
    e_peak = float(r[i] - y[i])
    peak = abs(e_peak)
    m.values["disturbance_peak"] = peak
    m.values["disturbance_peak_signed"] = -e_peak  # y − r at the peak
    tail = max(1, len(r) // 50)
    m.values["final_error"] = float(np.mean(r[-tail:] - y[-tail:]))  # r − y at the end
    if not math.isfinite(peak):  # a run that diverged after the disturbance never recovered
        m.values["recovery_time"] = math.nan
        m.note("recovery_time", message("metrics.not_recovered"))
    elif peak == 0.0 or last_outside < 0:
        m.values["recovery_time"] = 0.0
    elif last_outside >= len(r) - 1:
        m.values["recovery_time"] = math.nan
        m.note("recovery_time", message("metrics.not_recovered"))
    else:
        m.values["recovery_time"] = float(t[last_outside + 1] - t_d)


def compute(
    t: np.ndarray,
    r: np.ndarray,
    y: np.ndarray,
    u: np.ndarray | None = None,
    saturation_limit: float | None = None,
    diverged_at: float | None = None,
    design_stable: bool | None = None,
    disturbance_at: float | None = None,
) -> Metrics:
    """All metrics of a run.

    Parameters
    ----------
    t, r, y : ndarray
        Time, reference and output.
    u : ndarray, optional
        Plant input (for ``max_abs_u`` and ``saturated_fraction``).
    saturation_limit : float, optional
        The input limit; samples with ``|u| >= limit`` count as saturated.
    diverged_at : float, optional
        When the simulation stopped on divergence.
    design_stable : bool, optional
        Stability of the discrete linear closed loop the design gives.
    disturbance_at : float, optional
        When a disturbance enters: step metrics stop there (a disturbance bump is not an
        overshoot) and ``disturbance_peak`` (largest ``|r − y|`` after it, with its sign in
        ``disturbance_peak_signed``), ``recovery_time`` (until ``|r − y|`` stays within
        10 % of the peak) and ``final_error`` (``r − y`` over the last 2 % of the run)
        describe the disturbance response.
    """
    m = Metrics()
    v = m.values
    t = np.asarray(t, float)
    r = np.asarray(r, float)
    y = np.asarray(y, float)
    n = min(len(t), len(r), len(y))
    t, r, y = t[:n], r[:n], y[:n]
    if n >= 2:
        v["iae"], v["ise"], v["max_abs_error"], y_finite = _passes.error_pass(
            np.ascontiguousarray(t), np.ascontiguousarray(r), np.ascontiguousarray(y))
    else:  # no interval to integrate over (a run that diverged at its first step)
        v["iae"] = v["ise"] = v["max_abs_error"] = math.nan
        for key in ("iae", "ise", "max_abs_error"):
            m.note(key, message("metrics.too_few_samples"))
        y_finite = bool(np.all(np.isfinite(y)))
    if u is not None and len(u):
        limited = saturation_limit is not None and math.isfinite(saturation_limit)
        ua = np.ascontiguousarray(np.asarray(u, float)[:n])
        # a diverged run ends in inf/NaN: max |u| is measured up to there
        peak, n_finite, n_saturated = _passes.input_pass(
            ua, saturation_limit * (1 - 1e-9) if limited else math.inf)
        v["max_abs_u"] = peak if n_finite else math.nan
        if not n_finite:
            m.note("max_abs_u", message("metrics.input_not_finite"))
        v["saturated_fraction"] = n_saturated / len(ua) if limited else 0.0
    n_steps = n
    if disturbance_at is not None and n >= 2:
        n_steps = int(np.searchsorted(t, disturbance_at - 1e-12))
        _disturbance_metrics(m, t[n_steps:], r[n_steps:], y[n_steps:], disturbance_at)
    segs = step_segments(r[:n_steps]) if n_steps >= 2 else None
    keys = ("overshoot_pct", "undershoot_pct", "rise_time", "settling_time",
            "steady_state_error")
    if segs is None:
        why = message("metrics.disturbance_before_step" if n_steps < 2 and n >= 2
                      else "metrics.reference_not_stepwise")
        for k in keys:
            v[k] = math.nan
            m.note(k, why)
    else:
        prev = float(y[0])
        lengths = [b - a for a, b in segs]
        typical = float(np.median(lengths[:-1])) if len(segs) > 1 else 0.0
        for a, b in segs:
            if b == n_steps and len(segs) > 1 and (b - a) < 0.5 * typical:
                # the run ended shortly after this step: not a step response to judge
                m.note("steps", message("metrics.last_step_cut_short", t=float(t[a])),
                       keep_first=True)
                continue
            target = float(r[a])
            if b - a < 3 or abs(target - prev) < 1e-15 * max(1.0, abs(target)):
                prev = target
                continue
            one, notes = step_metrics(t[a:b], y[a:b], prev, target)
            m.steps.append(one)
            for k, note in notes.items():
                m.note(k, message(_STEP_NOTES[note], t=float(t[a])), keep_first=True)
            prev = target
        if not m.steps:
            for k in keys:
                v[k] = math.nan
                m.note(k, message("metrics.no_reference_step"))
        else:
            for k in ("overshoot_pct", "undershoot_pct", "rise_time", "settling_time"):
                vals = [s[k] for s in m.steps]
                v[k] = math.nan if any(math.isnan(x) for x in vals) else float(max(vals))
            sse = [s["steady_state_error"] for s in m.steps]
            v["steady_state_error"] = float(max(sse, key=abs))
    stable = diverged_at is None and y_finite
    if design_stable is not None:
        stable = stable and design_stable
    v["stable"] = stable
    if diverged_at is not None:
        m.note("stable", message("metrics.diverged", t=float(diverged_at)))
    elif design_stable is False:
        m.note("stable", message("metrics.sampled_loop_unstable"))
    return m
