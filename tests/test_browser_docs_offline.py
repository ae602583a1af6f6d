"""``/docs`` (Swagger UI) and ``/redoc`` (ReDoc) render in Chromium with the network blocked.

Real server (``python -m app``), Debian Chromium through Playwright, every request that is
not to the local server aborted (and recorded: there must be none). The pages must show the
API's title and every operation of ``/openapi.json``, with no page error and no console
error (a content security policy violation is one; on ``/redoc`` only the refusal of
ReDoc's hard-coded CDN logo is expected). Screenshots:
``tests/artifacts/docs_offline_<page>.png``.

Needs ``/usr/bin/chromium``; skipped without it. The HTTP side is
``tests/test_docs_offline.py``.
"""

from __future__ import annotations

import json
import urllib.request
from collections.abc import Iterator

import pytest
from browser_support import ARTIFACTS, BROWSER_MARKS, RESULT_TIMEOUT, VIEWPORT

pytestmark = BROWSER_MARKS

REDOCLY_LOGO = "https://cdn.redoc.ly/redoc/logo-mini.svg"
HTTP_METHODS = {"get", "put", "post", "delete", "patch", "options", "head", "trace"}


def _openapi(server: str) -> dict:
    with urllib.request.urlopen(f"{server}/openapi.json", timeout=10) as r:
        return json.loads(r.read())


def _operation_count(spec: dict) -> int:
    return sum(1 for item in spec["paths"].values() for method in item
               if method in HTTP_METHODS)


@pytest.fixture
def offline_page(server, browser) -> Iterator:
    """A page whose requests reach only ``server``; ``.blocked`` lists the others,
    ``.js_errors`` the console and page errors."""
    context = browser.new_context(viewport=VIEWPORT)
    blocked: list[str] = []

    def only_local(route) -> None:
        url = route.request.url
        if url == server or url.startswith(server + "/"):
            route.continue_()
        else:
            blocked.append(url)
            route.abort()

    context.route("**/*", only_local)
    pg = context.new_page()
    pg.blocked, pg.js_errors = blocked, []
    pg.on("console", lambda m: pg.js_errors.append(f"console.{m.type}: {m.text}")
          if m.type == "error" else None)
    pg.on("pageerror", lambda e: pg.js_errors.append(f"pageerror: {e}"))
    try:
        yield pg
    finally:
        context.close()


def test_swagger_ui_renders_offline(server, offline_page) -> None:
    spec = _openapi(server)
    operations = _operation_count(spec)
    assert operations > 10
    pg = offline_page
    response = pg.goto(f"{server}/docs")
    assert response is not None and response.status == 200
    pg.wait_for_function("(n) => document.querySelectorAll('.opblock').length >= n",
                         arg=operations, timeout=RESULT_TIMEOUT)
    assert pg.locator(".opblock").count() == operations
    title = pg.locator(".information-container .title").first
    title.wait_for(timeout=RESULT_TIMEOUT)
    assert spec["info"]["title"] in title.inner_text()
    # the stylesheet applied (not a bare list of elements) and the favicon is the local one
    assert pg.evaluate("getComputedStyle(document.querySelector('.opblock')).borderStyle"
                       ) == "solid"
    assert pg.locator("link[rel='shortcut icon']").get_attribute("href").startswith("/vendor/")
    pg.wait_for_load_state("networkidle")
    ARTIFACTS.mkdir(exist_ok=True)
    pg.screenshot(path=str(ARTIFACTS / "docs_offline_swagger.png"))
    assert pg.blocked == []
    assert pg.js_errors == []


def test_redoc_renders_offline(server, offline_page) -> None:
    spec = _openapi(server)
    operations = _operation_count(spec)
    pg = offline_page
    response = pg.goto(f"{server}/redoc")
    assert response is not None and response.status == 200
    pg.wait_for_function(
        "(n) => document.querySelectorAll('[data-section-id^=\"operation/\"]').length >= n",
        arg=operations, timeout=RESULT_TIMEOUT)
    heading = pg.locator(".api-info h1").first
    heading.wait_for(timeout=RESULT_TIMEOUT)
    assert spec["info"]["title"] in heading.inner_text()
    pg.wait_for_load_state("networkidle")
    ARTIFACTS.mkdir(exist_ok=True)
    pg.screenshot(path=str(ARTIFACTS / "docs_offline_redoc.png"))
    assert pg.blocked == []
    # ReDoc's "API docs by Redocly" link has a logo <img> from its CDN (hard-coded): the
    # page's policy refuses it before any request leaves (Chromium logs the refusal) and
    # ReDoc drops the image when it fails; anything else is an error
    assert [e for e in pg.js_errors if REDOCLY_LOGO not in e] == []
    assert pg.locator("img[alt='redocly logo']").count() == 0
