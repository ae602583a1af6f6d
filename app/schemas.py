"""Request and response schemas at the edge (pydantic v2).

Types are strict (a string is never silently read as a number); the per-scenario
ranges of every parameter are checked by ``sims`` against the scenario's declared specs.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Discriminator, Field, StrictBool, StrictStr, Tag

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
    """Sampling range of one parameter: uniform, or log-uniform with ``log``."""

    model_config = ConfigDict(extra="forbid")

    min: StrictNumber
    max: StrictNumber
    log: StrictBool = Field(False, description="log-uniform: exp(uniform(log min, log max)); "
                                               "needs min > 0")


class GridSpace(BaseModel):
    """A grid shorthand: exactly one of ``linspace``/``logspace`` = ``[a, b, n]``, ``n``
    values from ``a`` to ``b`` (the values themselves, also for ``logspace``: not
    exponents; a, b > 0 there). Its fields are checked with the rest of the request
    (:func:`sims.sampling.grid_values`), every mistake named at once."""

    model_config = ConfigDict(extra="forbid")

    linspace: list[Any] | None = Field(None, description="[a, b, n]: n evenly spaced values")
    logspace: list[Any] | None = Field(None, description="[a, b, n]: n values evenly spaced "
                                                         "in log, a, b > 0")


def _grid_kind(value: Any) -> str | None:
    if isinstance(value, list):
        return "list"
    if isinstance(value, (dict, GridSpace)):
        return "space"
    return None  # neither: one error at grid.<param> (its field the parameter's name)


GridValues = Annotated[Annotated[list[Any], Tag("list")] | Annotated[GridSpace, Tag("space")],
                       Discriminator(_grid_kind, custom_error_type="grid_values",
                                     custom_error_message="must be a list of values or "
                                     '{"linspace": [a, b, n]} / {"logspace": [a, b, n]}')]


class BatchRequest(BaseModel):
    """Body of ``POST /api/batch``: a grid (cartesian product) or seeded random samples."""

    model_config = ConfigDict(extra="forbid")

    scenario: StrictStr
    grid: dict[str, GridValues] | None = Field(
        None, description='per parameter a list of values, or {"linspace": [a, b, n]} / '
                          '{"logspace": [a, b, n]}')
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

    index: int | None = Field(None, description="the run's place in the job's run order "
                                                "(0-based; runs finish out of order)")
    params: dict[str, Any]
    metrics: dict[str, Any]
    metric_notes: dict[str, str] = Field(
        {}, description="why a metric is null (or stable false): {metric: English note}, "
                        "as a run's metric_notes, for the metrics kept")
    metric_notes_i18n: dict[str, dict[str, Any]] = Field(
        {}, description='the same notes as {metric: {"id", "ja", "en", "params"?}}')
    design: dict[str, Any] = Field(
        {}, description="the run's design values that are single numbers or booleans "
                        "(K_P, T_I, F_1, K_a, ...); no arrays, poles, transfer functions or "
                        "groups")
    error: str | None = None


JobStatus = Literal["queued", "running", "done", "failed", "cancelled"]


class BatchStatus(BaseModel):
    """``GET /api/batch/{job}``."""

    job: str
    scenario: str
    status: JobStatus
    done: int
    total: int
    error: str | None = None
    seed: int | None = None
    created_at: str
    updated_at: str
    units: dict[str, str] = Field(
        {}, description="{metric: unit} of every metric a row of this job may carry "
                        "(the scenario's: m/s for max_abs_input on fig5.14); '' for none")
    design_units: dict[str, str] = Field({}, description="{design key: unit}")
    plan: dict[str, Any] | None = Field(
        None, description="the normalized request: mode, grid (expanded) or samples "
                          "(min, max, kind, log), n, seed, param_names; "
                          "sims.sampling.points(plan) draws the job's points in process")
    results: list[BatchResultRow]


class BatchJobItem(BaseModel):
    """One entry of ``GET /api/batch``."""

    job: str
    scenario: str
    status: JobStatus
    done: int
    total: int
    created_at: str
    updated_at: str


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
