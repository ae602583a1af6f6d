"""Shared fixtures of the app tests: one app instance per session on a temporary data dir."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest

# browser tests: real server + Debian Chromium (fixtures live in browser_support.py)
from browser_support import browser, page, server  # noqa: E402, F401
from fastapi.testclient import TestClient

from app.config import Settings
from app.main import create_app

# the scenarios the app tests run; workers compile only these at startup
TEST_SCENARIOS = ("fig5.14", "fig5.3")


@pytest.fixture(scope="session")
def app_settings(tmp_path_factory: pytest.TempPathFactory) -> Settings:
    """Settings of the session's app: temporary data dir, small pools."""
    data: Path = tmp_path_factory.mktemp("control_lab_data")
    return Settings(data_dir=data, workers=2, batch_workers=1, run_timeout=60.0,
                    warm_scenarios=TEST_SCENARIOS)


@pytest.fixture(scope="session")
def client(app_settings: Settings) -> Iterator[TestClient]:
    """A TestClient whose lifespan (pools, store) spans the whole session."""
    with TestClient(create_app(app_settings)) as c:
        yield c
