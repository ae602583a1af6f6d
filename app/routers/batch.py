"""``/api/batch``: submit parameter sweeps, poll them, cancel them, download their CSV."""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, Depends, HTTPException, Query
from fastapi.responses import PlainTextResponse

from ..deps import get_batch
from ..schemas import BatchAccepted, BatchRequest, BatchStatus, ValidationErrorBody
from ..services.batch import BatchService

router = APIRouter(prefix="/api/batch", tags=["batch"])


def _unknown(job: str) -> HTTPException:
    return HTTPException(404, f"unknown batch job {job!r}")


@router.post("", status_code=202, response_model=BatchAccepted,
             responses={404: {"description": "unknown scenario"},
                        422: {"model": ValidationErrorBody}})
async def submit(req: BatchRequest,
                 batch: Annotated[BatchService, Depends(get_batch)]) -> dict[str, Any]:
    """Validate every grid value / sampling range up front and start the job."""
    return await batch.submit(req)


@router.get("/{job}", response_model=BatchStatus, responses={404: {"description": "unknown"}})
async def status(job: str, batch: Annotated[BatchService, Depends(get_batch)],
                 offset: Annotated[int, Query(ge=0)] = 0,
                 limit: Annotated[int | None, Query(ge=1)] = None) -> dict[str, Any]:
    """Status (``queued|running|done|failed``), progress and the results so far."""
    out = await batch.status(job, offset, limit)
    if out is None:
        raise _unknown(job)
    return out


@router.delete("/{job}", response_model=BatchStatus,
               responses={404: {"description": "unknown"}})
async def cancel(job: str, batch: Annotated[BatchService, Depends(get_batch)]
                 ) -> dict[str, Any]:
    """Cancel a job: no further runs start, the results stored so far stay (status
    ``cancelled``, never resumed). A job that has finished is left as it is."""
    if await batch.cancel(job) is None:
        raise _unknown(job)
    out = await batch.status(job)
    assert out is not None
    return out


@router.get("/{job}/results.csv", response_class=PlainTextResponse,
            responses={404: {"description": "unknown"}})
async def results_csv(job: str,
                      batch: Annotated[BatchService, Depends(get_batch)]) -> PlainTextResponse:
    """The results as CSV: a column per swept parameter and per metric."""
    text = await batch.csv(job)
    if text is None:
        raise _unknown(job)
    return PlainTextResponse(text, media_type="text/csv", headers={
        "Content-Disposition": f'attachment; filename="batch-{job}.csv"'})
