"""``/api/batch``: submit parameter sweeps, poll them, cancel them, download their CSV.

Batch needs a login (session cookie; writes with the CSRF header) unless the install
allows anonymous batch (``CONTROL_LAB_ANONYMOUS_BATCH=1``, a single-user install). A job
belongs to its owner: only they (and instructors) read or cancel it; quotas and turns are
per owner (:class:`~app.services.batch.BatchService`).
"""

from __future__ import annotations

import asyncio
from dataclasses import dataclass
from typing import Annotated, Any

from fastapi import APIRouter, Depends, HTTPException, Query, Request
from fastapi.responses import PlainTextResponse

from ..db import Database
from ..deps import get_batch, get_db, get_settings
from ..edge import client_address
from ..schemas import (
    BatchAccepted,
    BatchJobItem,
    BatchRequest,
    BatchStatus,
    ValidationErrorBody,
)
from ..services.batch import BatchService, QuotaError
from .auth import SESSION_COOKIE, current_user

router = APIRouter(prefix="/api/batch", tags=["batch"])

_AUTH = {401: {"description": "not logged in (and anonymous batch is off)"},
         403: {"description": "missing CSRF token, or another user's job"}}


@dataclass(frozen=True)
class Owner:
    """Who asks: ``key`` (``user:<id>`` or ``anon:<address>``), and whether they may read
    every job (instructors)."""

    key: str
    sees_all: bool = False


def batch_owner(request: Request, db: Annotated[Database, Depends(get_db)]) -> Owner:
    """The logged-in user, or (anonymous batch allowed) the client address; else 401."""
    if request.cookies.get(SESSION_COOKIE) or not get_settings(request).anonymous_batch:
        try:
            user = current_user(request, db)
        except HTTPException as exc:
            if exc.status_code == 401:
                raise HTTPException(401, "log in to run batch jobs (POST /api/auth/login; "
                                         "a single-user install may allow anonymous batch "
                                         "with CONTROL_LAB_ANONYMOUS_BATCH=1)") from None
            raise
        return Owner(f"user:{user.id}", user.is_instructor)
    return Owner(f"anon:{client_address(request.scope)}")


OwnerDep = Annotated[Owner, Depends(batch_owner)]
BatchDep = Annotated[BatchService, Depends(get_batch)]


def _unknown(job: str) -> HTTPException:
    return HTTPException(404, f"unknown batch job {job!r}")


async def _check_access(batch: BatchService, job: str, owner: Owner) -> None:
    """404 for an unknown job, 403 for another user's (a job of nobody, stored before
    jobs had owners, or an anonymous one, is readable by whoever has its id)."""
    row = await asyncio.to_thread(batch.store.get_job, job)
    if row is None:
        raise _unknown(job)
    holder = row.get("owner") or ""
    if owner.sees_all or holder in ("", owner.key) or holder.startswith("anon:"):
        return
    raise HTTPException(403, f"batch job {job!r} belongs to another user")


@router.post("", status_code=202, response_model=BatchAccepted,
             responses={**_AUTH, 404: {"description": "unknown scenario"},
                        422: {"model": ValidationErrorBody},
                        429: {"description": "quota: too many unfinished jobs or runs"}})
async def submit(req: BatchRequest, batch: BatchDep, owner: OwnerDep) -> dict[str, Any]:
    """Validate every grid value / sampling range up front and start the job."""
    try:
        return await batch.submit(req, owner.key)
    except QuotaError as exc:
        raise HTTPException(429, exc.message, headers={"Retry-After": "30"}) from None


@router.get("", response_model=list[BatchJobItem],
            responses={**_AUTH, 422: {"model": ValidationErrorBody}})
async def list_jobs(batch: BatchDep, owner: OwnerDep,
                    limit: Annotated[int, Query(ge=1, le=100)] = 100
                    ) -> list[dict[str, Any]]:
    """The caller's jobs, newest first (instructors: everybody's), at most ``limit``:
    ``{"job", "scenario", "status", "done", "total", "created_at", "updated_at"}``."""
    return await batch.jobs(None if owner.sees_all else owner.key, limit)


@router.get("/{job}", response_model=BatchStatus,
            responses={**_AUTH, 404: {"description": "unknown"}})
async def status(job: str, batch: BatchDep, owner: OwnerDep,
                 offset: Annotated[int, Query(ge=0, le=2**31)] = 0,
                 limit: Annotated[int | None, Query(ge=0, le=100_000)] = None
                 ) -> dict[str, Any]:
    """Status (``queued|running|done|failed|cancelled``), progress and the results so far."""
    await _check_access(batch, job, owner)
    out = await batch.status(job, offset, limit)
    if out is None:
        raise _unknown(job)
    return out


@router.delete("/{job}", response_model=BatchStatus,
               responses={**_AUTH, 404: {"description": "unknown"}})
async def cancel(job: str, batch: BatchDep, owner: OwnerDep) -> dict[str, Any]:
    """Cancel a job: no further runs start, the results stored so far stay (status
    ``cancelled``, never resumed). A job that has finished is left as it is."""
    await _check_access(batch, job, owner)
    if await batch.cancel(job) is None:
        raise _unknown(job)
    out = await batch.status(job)
    assert out is not None
    return out


@router.get("/{job}/results.csv", response_class=PlainTextResponse,
            responses={**_AUTH, 404: {"description": "unknown"}})
async def results_csv(job: str, batch: BatchDep, owner: OwnerDep) -> PlainTextResponse:
    """The results as CSV, one header line of plain names: the swept parameters, the
    metrics, ``design.<key>`` per design value, ``notes``, then ``error`` if a run failed
    (units: ``units``/``design_units`` of ``GET /api/batch/{job}``)."""
    await _check_access(batch, job, owner)
    text = await batch.csv(job)
    if text is None:
        raise _unknown(job)
    return PlainTextResponse(text, media_type="text/csv", headers={
        "Content-Disposition": f'attachment; filename="batch-{job}.csv"'})
