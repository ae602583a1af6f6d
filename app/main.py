"""The ASGI application: ``app`` (settings from the environment) and :func:`create_app`.

``uvicorn app.main:app`` or ``python -m app`` serve it. The API routes come first; the
repository's ``frontend/`` is mounted at ``/`` last, with plotly.js (its cartesian bundle)
and KaTeX in ``frontend/vendor/`` (nothing from a CDN); so are the API docs' Swagger UI and
ReDoc (``/docs``, ``/redoc``: :mod:`app.api_docs`).
"""

from __future__ import annotations

import asyncio
import logging
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from pathlib import Path

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from fastapi.staticfiles import StaticFiles

from sims import ParamError, list_scenarios

from . import __version__
from .api_docs import install_api_docs
from .config import Settings
from .db import Database
from .edge import BodySizeLimit, ClientShare, HostCheck, OpenSockets, WebSocketLimit
from .openapi_docs import AUTH_DEPENDENCIES, document_common_responses
from .responses import LabJSONResponse
from .routers import auth, batch, exercises, gradebook, hardware, health, scenarios, tune
from .security_headers import SecurityHeaders
from .services import passwords
from .services.accounts import RateLimiter, ensure_demo_course
from .services.batch import BatchService
from .services.batch_engines import BatchEngine, DaskEngine, LocalEngine
from .services.errors import ScenarioNotFoundError, SimulationTimeoutError, WorkerUnavailableError
from .services.exercises import ExerciseService
from .services.hardware import HardwareService
from .services.hardware.support import all_scenarios_hardware
from .services.runner import SimulationPool
from .services.store import Store
from .services.tune_cache import ResultCache
from .services.validation import MAX_ERRORS, capped_errors, pydantic_errors

log = logging.getLogger(__name__)


def create_app(settings: Settings | None = None) -> FastAPI:
    """Build an app instance.

    Parameters
    ----------
    settings : Settings, optional
        Default: :meth:`Settings.from_env`.

    Returns
    -------
    FastAPI
        Its pools, store and batch service start with the app's lifespan and live in
        ``app.state``.
    """
    settings = settings or Settings.from_env()

    @asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        Path(settings.data_dir).mkdir(parents=True, exist_ok=True)
        db = Database(settings.db_url)
        await asyncio.to_thread(db.migrate)  # alembic upgrade head
        await asyncio.to_thread(ensure_demo_course, db)
        await asyncio.to_thread(passwords.preload)
        # its grading processes start on the first answer, not here
        app.state.db, app.state.exercises = db, ExerciseService(
            db, settings.grade_workers, settings.grade_timeout)
        store = Store(settings.db_url)
        pool = SimulationPool(settings.interactive_workers, settings.run_timeout,
                              settings.warm_scenarios, name="interactive")
        batch_pool = SimulationPool(settings.batch_pool_workers, settings.run_timeout,
                                    settings.warm_scenarios, name="batch",
                                    nice=settings.batch_nice)
        pool.start()  # workers warm up in the background; nothing here waits for them
        engine: BatchEngine
        if settings.dask_scheduler:  # sweeps on a cluster: no local batch pool at all
            engine = DaskEngine(settings.dask_scheduler)
            try:
                await engine.start()
            except Exception:
                pool.shutdown()
                raise
        else:
            engine = LocalEngine(batch_pool)

        async def start_batch_pool() -> None:
            # the interactive pool compiles first: on a small machine the batch workers'
            # compilation would otherwise delay the first live-tuning answer
            await pool.wait_warm(settings.run_timeout * 4)
            if engine.name == "local":
                batch_pool.start()

        starter = asyncio.create_task(start_batch_pool())
        service = BatchService(engine, store, settings.batch_max_runs,
                               settings.batch_chunk_timeout,
                               probe=batch_pool if engine.name == "local" else pool,
                               owner_jobs=settings.batch_user_jobs,
                               owner_runs=settings.batch_user_runs)
        app.state.store, app.state.pool = store, pool
        app.state.tune_cache = ResultCache(settings.tune_cache_mb << 20)
        app.state.batch_pool, app.state.batch = batch_pool, service
        app.state.hardware = HardwareService(store.engine)
        await app.state.hardware.start()
        # which scenarios a device can run (the scenario list's "hardware" field): built
        # once per process, now, in a thread, instead of in the first request
        support = asyncio.create_task(asyncio.to_thread(
            all_scenarios_hardware, [sc.id for sc in list_scenarios()]))
        resumed = await service.resume_unfinished()
        if resumed:
            log.info("resumed %d unfinished batch job(s)", resumed)
        try:
            yield
        finally:
            starter.cancel()
            support.cancel()
            await app.state.hardware.close()
            await service.stop()
            pool.shutdown()
            batch_pool.shutdown()
            store.close()
            app.state.exercises.shutdown()
            db.close()

    # FastAPI's /docs and /redoc load from CDNs: install_api_docs serves them locally
    app = FastAPI(title="Control Lab", version=__version__, lifespan=lifespan,
                  default_response_class=LabJSONResponse, docs_url=None, redoc_url=None)
    app.state.settings = settings
    app.state.login_limiter = RateLimiter(settings.login_rate)
    app.state.login_ip_limiter = RateLimiter(settings.login_rate * 30)
    app.state.submit_limiter = RateLimiter(settings.submit_rate)
    app.state.preview_limiter = RateLimiter(settings.submit_rate * 10)
    app.state.run_limiter = RateLimiter(settings.run_rate)
    app.state.sockets = OpenSockets(settings.ws_per_client, settings.ws_total)
    app.state.tune_share = ClientShare(settings.tune_per_client)
    # the last added runs first: headers on every answer, then the host is checked,
    # sockets counted, bodies bounded
    app.add_middleware(BodySizeLimit)
    app.add_middleware(WebSocketLimit, sockets=app.state.sockets)
    app.add_middleware(HostCheck, allowed=settings.served_hosts)
    app.add_middleware(SecurityHeaders)
    _install_error_handlers(app)
    AUTH_DEPENDENCIES.update({auth.current_user, auth.instructor, batch.batch_owner})
    for module in (health, scenarios, batch, tune, auth, exercises, gradebook, hardware):
        app.include_router(document_common_responses(module.router))

    install_api_docs(app)
    frontend = Path(settings.frontend_dir)
    if frontend.is_dir():
        app.mount("/", StaticFiles(directory=frontend, html=True), name="frontend")
    return app


def _install_error_handlers(app: FastAPI) -> None:
    @app.exception_handler(ParamError)
    async def param_error(_: Request, exc: ParamError) -> JSONResponse:
        return JSONResponse({"detail": capped_errors(exc.errors)}, 422)

    @app.exception_handler(RequestValidationError)
    async def request_error(_: Request, exc: RequestValidationError) -> JSONResponse:
        errors = list(exc.errors())
        return JSONResponse({"detail": capped_errors(pydantic_errors(errors[:MAX_ERRORS]),
                                                     len(errors))}, 422)

    @app.exception_handler(ScenarioNotFoundError)
    async def not_found(_: Request, exc: ScenarioNotFoundError) -> JSONResponse:
        return JSONResponse({"detail": f"unknown scenario {exc.scenario_id!r}"}, 404)

    @app.exception_handler(SimulationTimeoutError)
    async def timeout(_: Request, exc: SimulationTimeoutError) -> JSONResponse:
        return JSONResponse({"detail": str(exc)}, 504)

    @app.exception_handler(WorkerUnavailableError)
    async def unavailable(_: Request, exc: WorkerUnavailableError) -> JSONResponse:
        return JSONResponse({"detail": str(exc)}, 503)


app = create_app()
