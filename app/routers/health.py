"""``GET /api/health``."""

from __future__ import annotations

from fastapi import APIRouter, Request

from sims import list_scenarios

from .. import __version__
from ..schemas import Health
from ..services.runner import SimulationPool

router = APIRouter(prefix="/api", tags=["health"])


@router.get("/health", response_model=Health)
async def health(request: Request) -> Health:
    """Liveness: version, number of scenarios, whether the workers are warm, how often
    live tuning reused a result, and the open websockets."""
    # no dependency: a plain-function dependency runs in the thread pool, which a burst of
    # sync routes (logins) can fill; liveness must not wait for it
    pool: SimulationPool = request.app.state.pool
    cache = getattr(request.app.state, "tune_cache", None)
    sockets = getattr(request.app.state, "sockets", None)
    return Health(status="ok", version=__version__, scenarios=len(list_scenarios()),
                  warm=pool.warm, tune_cache=cache.stats() if cache is not None else None,
                  websockets=sockets.counters() if sockets is not None else None)
