"""Shared pieces of the browser tests: a real server and Debian's Chromium.

``server`` starts ``python -m app`` on a free port with a temporary data dir and waits until
its workers are warm; ``browser`` launches ``/usr/bin/chromium`` through Playwright (its own
browser download is not reachable here); ``page`` records console and page errors in
``page.js_errors``. Test modules import the fixtures they use from here.
"""

from __future__ import annotations

import contextlib
import json
import os
import socket
import subprocess
import sys
import time
import urllib.request
from collections.abc import Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
ARTIFACTS = ROOT / "tests" / "artifacts"
CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--no-first-run",
                 "--disable-quic"]
VIEWPORT = {"width": 1366, "height": 768}
STARTUP_TIMEOUT = 240.0  # s: a cold numba cache compiles every scenario's kernels first
RESULT_TIMEOUT = 60_000  # ms

# In CI (CI=true) a missing Chromium is a failure, not a skip: .ci/run installs it.
_NO_CHROMIUM = not os.path.exists(CHROMIUM) and os.environ.get("CI") != "true"
BROWSER_MARKS = [
    pytest.mark.browser,
    pytest.mark.skipif(_NO_CHROMIUM, reason=f"{CHROMIUM} not found (apt-get install chromium)"),
]


def _sync_api():
    # playwright is a declared test dependency (pyproject.toml): a missing one is an error
    import playwright.sync_api

    return playwright.sync_api


# ---------------------------------------------------------------- fixtures


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@contextlib.contextmanager
def running_server(data: Path) -> Iterator[str]:
    """Run ``python -m app`` on a free port with ``data`` as its data dir; yield its URL.

    Waits until ``/api/health`` says the workers are warm; the process is killed on exit.
    """
    port = _free_port()
    log_path = data / "server.log"
    log = open(log_path, "wb")
    proc = subprocess.Popen(
        [sys.executable, "-m", "app", "--host", "127.0.0.1", "--port", str(port),
         "--data-dir", str(data)],
        cwd=ROOT, stdout=log, stderr=subprocess.STDOUT,
    )
    base = f"http://127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + STARTUP_TIMEOUT
        while True:
            if proc.poll() is not None:
                pytest.fail(f"server exited with {proc.returncode}:\n{log_path.read_text()}")
            try:
                with urllib.request.urlopen(f"{base}/api/health", timeout=2) as r:
                    health = json.loads(r.read())
                    if r.status == 200 and health.get("warm", True):
                        break
            except (OSError, ValueError):
                pass
            if time.monotonic() > deadline:
                pytest.fail(f"server not healthy after {STARTUP_TIMEOUT} s:\n"
                            f"{log_path.read_text()}")
            time.sleep(0.2)
        yield base
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=10)
        log.close()


@pytest.fixture(scope="session")
def server(tmp_path_factory):
    """Base URL of a running ``python -m app`` on a fresh temporary data dir."""
    with running_server(tmp_path_factory.mktemp("data")) as base:
        yield base


@pytest.fixture(scope="session")
def browser():
    with _sync_api().sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        try:
            yield b
        finally:
            b.close()


@pytest.fixture
def page(browser):
    """A fresh page (Japanese default) recording console errors and page errors."""
    context = browser.new_context(viewport=VIEWPORT, locale="ja-JP")
    pg = context.new_page()
    pg.js_errors = []
    pg.on("console", lambda m: pg.js_errors.append(f"console.{m.type}: {m.text}")
          if m.type == "error" else None)
    pg.on("pageerror", lambda e: pg.js_errors.append(f"pageerror: {e}"))
    try:
        yield pg
    finally:
        context.close()
