"""``/api/scenarios``: list, detail and run."""

from __future__ import annotations

import asyncio
from typing import Annotated, Any

from fastapi import APIRouter, Body, Depends, Request
from fastapi.responses import Response

from sims import list_scenarios

from ..deps import get_pool
from ..edge import client_address
from ..schemas import RunRequest, RunResponse, ValidationErrorBody
from ..services.hardware.support import all_scenarios_hardware, scenario_hardware
from ..services.runner import SimulationPool
from ..services.validation import check_run, scenario_or_404
from .auth import rate_limit

router = APIRouter(prefix="/api/scenarios", tags=["scenarios"])

_ERRORS: dict[int | str, dict[str, Any]] = {
    404: {"description": "unknown scenario id"},
    422: {"model": ValidationErrorBody, "description": "invalid field (named, with range)"},
}


@router.get("")
async def scenarios() -> list[dict[str, Any]]:
    """Every scenario's summary (id, figures, params with ranges, signals, dt, duration,
    which devices run it)."""
    items = list_scenarios()
    hardware = await asyncio.to_thread(all_scenarios_hardware, [sc.id for sc in items])
    return [{**sc.summary(), "hardware": hardware[sc.id]} for sc in items]


@router.get("/{scenario_id}", responses=_ERRORS)
async def scenario(scenario_id: str) -> dict[str, Any]:
    """One scenario with description, facts, signal info, plant settings and presets."""
    sc = scenario_or_404(scenario_id)
    return {**sc.detail(), "hardware": await asyncio.to_thread(scenario_hardware, sc.id)}


@router.post("/{scenario_id}/run", response_model=RunResponse,
             responses={**_ERRORS, 429: {"description": "too many runs from this address"},
                        504: {"description": "simulation time limit exceeded"}})
async def run_scenario(
    scenario_id: str,
    request: Request,
    pool: Annotated[SimulationPool, Depends(get_pool)],
    body: Annotated[RunRequest | None, Body()] = None,
) -> Response:
    """Simulate the scenario with the given parameters (validated before it is queued;
    at most ``run_rate`` runs per minute per client address)."""
    rate_limit(request, "run", client_address(request.scope))
    req = body or RunRequest()
    sc = scenario_or_404(scenario_id)
    check_run(sc, req.params, req.plant, req.duration, req.max_points, req.with_reference)
    body = await pool.run_json(sc.id, req.params, req.plant, req.duration, req.max_points,
                               req.with_reference)
    return Response(body, media_type="application/json")
