"""Property-based fuzz over the OpenAPI (issue 14, item 12): schemathesis generates
requests for every documented operation, valid and invalid, anonymously and as a logged-in
student; no answer may be a 5xx, and every status code must be one the operation
documents. The budget is bounded (``MAX_EXAMPLES`` per operation, derandomized), so the
run takes the same time every time and a failure reproduces."""

from __future__ import annotations

import functools
from collections.abc import Iterator
from pathlib import Path

import pytest
import schemathesis
from fastapi import FastAPI
from fastapi.testclient import TestClient
from hypothesis import HealthCheck, given, settings
from schemathesis.checks import not_a_server_error
from schemathesis.specs.openapi.checks import status_code_conformance

from app.config import Settings
from app.main import create_app

MAX_EXAMPLES = 10
PASSWORD = "fuzzing student pass 5"


@pytest.fixture(scope="module")
def fuzz_app(tmp_path_factory: pytest.TempPathFactory) -> Iterator[FastAPI]:
    data: Path = tmp_path_factory.mktemp("fuzz")
    # generous rate limits: the fuzz is one client, and 429 is not what it looks for
    app_settings = Settings(data_dir=data, workers=1, batch_workers=1,
                            warm_scenarios=("fig5.14",), run_rate=100_000,
                            login_rate=100_000, submit_rate=100_000)
    application = create_app(app_settings)
    with TestClient(application):
        yield application


@pytest.fixture(scope="module")
def student_headers(fuzz_app: FastAPI) -> dict[str, str]:
    c = TestClient(fuzz_app)
    r = c.post("/api/auth/register", json={"course_code": "DEMO", "student_id": "fz24001",
                                           "password": PASSWORD})
    assert r.status_code == 201, r.text
    cookie = "; ".join(f"{k}={v}" for k, v in c.cookies.items())
    return {"Cookie": cookie, "X-CSRF-Token": c.cookies.get("csrf_token") or ""}


@functools.cache
def _operations() -> list[str]:
    """Every documented operation's label, read from a schema of an app not started."""
    return [op.ok().label for op in _schema_of(create_app(Settings(
        data_dir=Path("/nonexistent"), warm_scenarios=()))).get_all_operations()]


def _schema_of(app: FastAPI) -> schemathesis.BaseSchema:
    return schemathesis.openapi.from_asgi("/openapi.json", app)


@pytest.fixture(scope="module")
def operations(fuzz_app: FastAPI) -> dict[str, schemathesis.APIOperation]:
    return {op.ok().label: op.ok() for op in _schema_of(fuzz_app).get_all_operations()}


FUZZ = settings(max_examples=MAX_EXAMPLES, deadline=None, derandomize=True,
                suppress_health_check=list(HealthCheck), database=None)
CHECKS = [not_a_server_error, status_code_conformance]


def fuzz(operation: schemathesis.APIOperation, headers: dict[str, str] | None) -> None:
    """Run :data:`MAX_EXAMPLES` generated cases of ``operation`` through the checks."""

    @FUZZ
    @given(case=operation.as_strategy())
    def one(case: schemathesis.Case) -> None:
        case.call_and_validate(headers=headers, checks=CHECKS)

    one()


@pytest.mark.parametrize("label", _operations())
def test_anonymous_requests(label: str, operations: dict[str, schemathesis.APIOperation]
                            ) -> None:
    fuzz(operations[label], None)


@pytest.mark.parametrize("label", [op for op in _operations()
                                   if op != "POST /api/auth/logout"])  # keeps the session
def test_student_requests(label: str, operations: dict[str, schemathesis.APIOperation],
                          student_headers: dict[str, str]) -> None:
    fuzz(operations[label], student_headers)
