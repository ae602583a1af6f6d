"""Request and response schemas at the edge (pydantic v2).

Types are strict (a string is never silently read as a number); the per-scenario
ranges of every parameter are checked by ``sims`` against the scenario's declared specs.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, StrictBool, StrictStr

StrictNumber = Annotated[float, Field(strict=True)]
StrictInteger = Annotated[int, Field(strict=True)]


class RunRequest(BaseModel):
    """Body of ``POST /api/scenarios/{id}/run``; every field is optional."""

    model_config = ConfigDict(extra="forbid")

    params: dict[str, Any] | None = Field(None, description="tunable parameters by name")
    plant: dict[str, Any] | None = Field(None, description="plant realism settings, preset")
    duration: StrictNumber | None = Field(None, description="simulated time [s]")
    max_points: StrictInteger | None = Field(2000, description="decimate signals to this")
    with_reference: StrictBool = Field(False, description="attach the lecture's design run")


class TuneRequest(BaseModel):
    """A ``run`` message on ``WS /ws/tune``."""

    model_config = ConfigDict(extra="ignore")

    type: Literal["run"]
    seq: StrictInteger | None = None
    scenario: StrictStr
    params: dict[str, Any] | None = None
    plant: dict[str, Any] | None = None
    duration: StrictNumber | None = None
    max_points: StrictInteger | None = 2000
    with_reference: StrictBool = True


class SampleRange(BaseModel):
    """Uniform sampling range of one parameter."""

    model_config = ConfigDict(extra="forbid")

    min: StrictNumber
    max: StrictNumber


class BatchRequest(BaseModel):
    """Body of ``POST /api/batch``: a grid (cartesian product) or seeded random samples."""

    model_config = ConfigDict(extra="forbid")

    scenario: StrictStr
    grid: dict[str, list[Any]] | None = None
    samples: dict[str, SampleRange] | None = None
    n: StrictInteger | None = None
    seed: StrictInteger | None = None
    params: dict[str, Any] | None = Field(None, description="fixed parameter overrides")
    plant: dict[str, Any] | None = None
    duration: StrictNumber | None = None
    metrics: list[StrictStr] | None = Field(None, description="metrics to keep (default all)")


class BatchAccepted(BaseModel):
    """``202`` answer of ``POST /api/batch``."""

    job: str
    total: int
    status: str = "queued"


class BatchResultRow(BaseModel):
    """One run of a batch job."""

    params: dict[str, Any]
    metrics: dict[str, Any]
    error: str | None = None


class BatchStatus(BaseModel):
    """``GET /api/batch/{job}``."""

    job: str
    scenario: str
    status: Literal["queued", "running", "done", "failed", "cancelled"]
    done: int
    total: int
    error: str | None = None
    seed: int | None = None
    created_at: str
    updated_at: str
    results: list[BatchResultRow]


class Health(BaseModel):
    """``GET /api/health``."""

    status: Literal["ok"]
    version: str
    scenarios: int
    warm: bool = Field(description="every interactive worker finished compiling")
    tune_cache: dict[str, int] | None = Field(
        None, description="live-tuning results kept by this process: entries, bytes, "
                          "hits, joined (computing already), misses")
    websockets: dict[str, int] | None = Field(
        None, description="open websockets, client addresses, handshakes refused, caps")


class ErrorEntry(BaseModel):
    """One entry of a ``422`` detail: names the field, the value and the allowed range."""

    model_config = ConfigDict(extra="allow")

    loc: list[Any]
    field: str
    value: Any = None
    msg: str
    allowed: dict[str, Any] = {}


class ValidationErrorBody(BaseModel):
    """Body of every ``422``."""

    detail: list[ErrorEntry]


class RunResponse(BaseModel):
    """``POST /api/scenarios/{id}/run`` (api.md); documented, returned as produced by sims."""

    model_config = ConfigDict(extra="allow")

    scenario: str
    params: dict[str, Any]
    design: dict[str, Any]
    t: list[float | None]
    signals: dict[str, list[float | None]]
    metrics: dict[str, Any]
    diverged_at: float | None
    reference: dict[str, Any] | None = None
