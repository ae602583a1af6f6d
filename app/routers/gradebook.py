"""Instructor routes: gradebook (JSON/CSV), attempts, exercise stats, manual grades, policy.

Every route needs an instructor session: 401 without a session, 403 for students.
"""

from __future__ import annotations

import asyncio
from datetime import datetime
from typing import Annotated, Any

from fastapi import APIRouter, Depends, HTTPException, Path, Query
from fastapi.responses import PlainTextResponse
from pydantic import BaseModel, Field

from ..deps import get_exercises
from ..services.exercises import ExerciseError, ExerciseService
from .auth import InstructorDep

router = APIRouter(prefix="/api", tags=["gradebook"])

ServiceDep = Annotated[ExerciseService, Depends(get_exercises)]
CourseQ = Annotated[str | None, Query(max_length=32, description="course join code")]
# database ids are signed 64-bit: a larger one is no id at all (422, never an overflow)
AttemptId = Annotated[int, Path(ge=1, le=2**63 - 1, description="attempt id")]


def _http(exc: ExerciseError) -> HTTPException:
    return HTTPException(exc.status, exc.message)


def _csv(text: str, filename: str) -> PlainTextResponse:
    return PlainTextResponse(text, media_type="text/csv; charset=utf-8", headers={
        "Content-Disposition": f'attachment; filename="{filename}"',
        "Cache-Control": "no-store"})


@router.get("/gradebook")
async def gradebook(user: InstructorDep, service: ServiceDep,
                    course: CourseQ = None) -> dict[str, Any]:
    """Students × exercises: best score (sum of best part scores) and submissions."""
    return await asyncio.to_thread(service.gradebook, course)


@router.get("/gradebook.csv", response_class=PlainTextResponse)
async def gradebook_csv(user: InstructorDep, service: ServiceDep,
                        course: CourseQ = None) -> PlainTextResponse:
    """One row per student, a column per exercise (best score), then the total."""
    return _csv(await asyncio.to_thread(service.gradebook_csv, course), "gradebook.csv")


@router.get("/attempts.csv", response_class=PlainTextResponse)
async def attempts_csv(user: InstructorDep, service: ServiceDep, course: CourseQ = None,
                       exercise: Annotated[str | None, Query(max_length=32)] = None
                       ) -> PlainTextResponse:
    """Every attempt, oldest first (raw input, canonical form, verdict, score, variant)."""
    return _csv(await asyncio.to_thread(service.attempts_csv, exercise, course),
                "attempts.csv")


@router.get("/attempts")
async def attempts(user: InstructorDep, service: ServiceDep,
                   exercise: Annotated[str | None, Query(max_length=32)] = None,
                   student: Annotated[str | None, Query(max_length=64)] = None,
                   verdict: Annotated[str | None, Query(max_length=16)] = None,
                   limit: Annotated[int, Query(ge=1, le=5000)] = 500) -> list[dict[str, Any]]:
    """Attempts, newest first, filtered (e.g. ``verdict=pending`` for manual grading)."""
    return await asyncio.to_thread(service.attempts, exercise, student, verdict, limit)


@router.get("/exercises/{exercise_id}/stats", responses={404: {"description": "unknown"}})
async def stats(exercise_id: str, user: InstructorDep, service: ServiceDep) -> dict[str, Any]:
    """Attempt counts, mean score and the most common wrong canonical answers per part."""
    try:
        return await asyncio.to_thread(service.stats, exercise_id)
    except ExerciseError as exc:
        raise _http(exc) from None


class ManualGradeRequest(BaseModel):
    score: float = Field(ge=0)
    feedback_en: str = Field("", max_length=5000)
    feedback_ja: str = Field("", max_length=5000)


@router.post("/attempts/{attempt_id}/grade", responses={404: {"description": "unknown"}})
async def grade_attempt(attempt_id: AttemptId, body: ManualGradeRequest, user: InstructorDep,
                        service: ServiceDep) -> dict[str, Any]:
    """Grade one attempt by hand (free-text parts; overrides an automatic verdict too)."""
    try:
        return await asyncio.to_thread(service.manual_grade, attempt_id, user.id, body.score,
                                       body.feedback_en, body.feedback_ja)
    except ExerciseError as exc:
        raise _http(exc) from None


class PolicyRequest(BaseModel):
    """Model answers are shown after ``show_after_attempts`` submissions or after ``due_at``.

    Null for either disables that condition (both null: never shown to students).
    """

    show_after_attempts: int | None = Field(3, ge=0, le=1000)
    due_at: datetime | None = None


@router.put("/exercises/{exercise_id}/policy", responses={404: {"description": "unknown"}})
async def set_policy(exercise_id: str, body: PolicyRequest, user: InstructorDep,
                     service: ServiceDep) -> dict[str, Any]:
    """Set the model-answer rule and due date of an exercise."""
    due = body.due_at
    if due is not None and due.tzinfo is None:
        raise HTTPException(422, "due_at needs a timezone, e.g. 2024-07-01T23:59:00+09:00")
    try:
        policy = await asyncio.to_thread(service.set_policy, exercise_id,
                                         body.show_after_attempts, due, user.id)
    except ExerciseError as exc:
        raise _http(exc) from None
    return {"exercise": exercise_id, **policy.to_dict()}


@router.get("/exercises/{exercise_id}/policy", responses={404: {"description": "unknown"}})
async def get_policy(exercise_id: str, user: InstructorDep,
                     service: ServiceDep) -> dict[str, Any]:
    """The exercise's model-answer rule."""
    try:
        service.exercise(exercise_id)
    except ExerciseError as exc:
        raise _http(exc) from None
    policy = await asyncio.to_thread(service.policy, exercise_id)
    return {"exercise": exercise_id, **policy.to_dict()}
