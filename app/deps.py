"""FastAPI dependencies: the services of the running app instance."""

from __future__ import annotations

from starlette.requests import HTTPConnection

from .config import Settings
from .db import Database
from .services.batch import BatchService
from .services.exercises import ExerciseService
from .services.runner import SimulationPool


def get_settings(conn: HTTPConnection) -> Settings:
    """The app instance's settings."""
    return conn.app.state.settings


def get_pool(conn: HTTPConnection) -> SimulationPool:
    """The interactive simulation pool (REST runs and live tuning)."""
    return conn.app.state.pool


def get_batch(conn: HTTPConnection) -> BatchService:
    """The batch job service."""
    return conn.app.state.batch


def get_db(conn: HTTPConnection) -> Database:
    """The accounts/exercise database."""
    return conn.app.state.db


def get_exercises(conn: HTTPConnection) -> ExerciseService:
    """The exercise service (attempts, grading, gradebook)."""
    return conn.app.state.exercises
