"""``/api/exercises``: the exercise list, one exercise, answer preview and submission.

Every route needs a session (401 otherwise); the POSTs need the CSRF header too. A
student sees their own variant, their own attempts, and model answers only when the
exercise's policy allows.
"""

from __future__ import annotations

import asyncio
from typing import Annotated, Any

from fastapi import APIRouter, Depends, HTTPException, Request
from pydantic import BaseModel, Field, StringConstraints

from ..deps import get_exercises
from ..services.exercises import ANSWER_MAX_CHARS, ExerciseError, ExerciseService
from .auth import UserDep, rate_limit

router = APIRouter(prefix="/api/exercises", tags=["exercises"])

PartId = Annotated[str, StringConstraints(min_length=1, max_length=32)]
AnswerText = Annotated[str, StringConstraints(max_length=ANSWER_MAX_CHARS)]
ServiceDep = Annotated[ExerciseService, Depends(get_exercises)]


class AnswersRequest(BaseModel):
    """``{"answers": {"<part id>": "<text>"}}``; at most 5000 characters per part."""

    answers: dict[PartId, AnswerText] = Field(max_length=32)


def _http(exc: ExerciseError) -> HTTPException:
    return HTTPException(exc.status, exc.detail)


def _exercise(service: ExerciseService, exercise_id: str) -> Any:
    try:
        return service.exercise(exercise_id)
    except ExerciseError as exc:
        raise _http(exc) from None


@router.get("")
async def list_exercises(user: UserDep, service: ServiceDep) -> list[dict[str, Any]]:
    """Every exercise by chapter and number, with the user's best score."""
    return await asyncio.to_thread(service.list_for, user)


@router.get("/{exercise_id}", responses={404: {"description": "unknown exercise"}})
async def get_exercise(exercise_id: str, user: UserDep, service: ServiceDep) -> dict[str, Any]:
    """Statement and parts for the user's variant, their attempts, allowed model answers."""
    ex = _exercise(service, exercise_id)
    return await asyncio.to_thread(service.detail, ex, user)


@router.post("/{exercise_id}/preview", responses={404: {"description": "unknown exercise"}})
async def preview(exercise_id: str, body: AnswersRequest, request: Request, user: UserDep,
                  service: ServiceDep) -> dict[str, Any]:
    """Per part: TeX and canonical form of the answer, or the parse error with position."""
    ex = _exercise(service, exercise_id)
    rate_limit(request, "preview", str(user.id))
    try:
        return await service.preview(ex, body.answers, user.id)
    except ExerciseError as exc:
        raise _http(exc) from None


@router.post("/{exercise_id}/submit", responses={404: {"description": "unknown exercise"},
                                                 409: {"description": "exercise closed"},
                                                 429: {"description": "rate limited"}})
async def submit(exercise_id: str, body: AnswersRequest, request: Request, user: UserDep,
                 service: ServiceDep) -> dict[str, Any]:
    """Store then grade the answers; per part verdict, score, feedback (ja/en) and TeX."""
    ex = _exercise(service, exercise_id)
    try:
        service.check_parts(ex, body.answers)
    except ExerciseError as exc:
        raise _http(exc) from None
    rate_limit(request, "submit", str(user.id))
    try:
        return await service.submit(ex, user, body.answers)
    except ExerciseError as exc:  # 409: the exercise has closed for this student
        raise _http(exc) from None
