"""``GET /api/health``."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Depends, Request

from sims import list_scenarios

from .. import __version__
from ..deps import get_pool
from ..schemas import Health
from ..services.runner import SimulationPool

router = APIRouter(prefix="/api", tags=["health"])


@router.get("/health", response_model=Health)
async def health(request: Request,
                 pool: Annotated[SimulationPool, Depends(get_pool)]) -> Health:
    """Liveness: version, number of scenarios, whether the workers are warm, and how often
    live tuning reused a result."""
    cache = getattr(request.app.state, "tune_cache", None)
    return Health(status="ok", version=__version__, scenarios=len(list_scenarios()),
                  warm=pool.warm, tune_cache=cache.stats() if cache is not None else None)
