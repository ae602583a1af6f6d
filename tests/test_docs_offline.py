"""``/docs`` and ``/redoc`` load nothing from another site: Swagger UI, ReDoc and the favicon
come from the install (``app/api_docs.py``), and ``/docs`` allows only its own inline script.

The browser side (the pages render with the network blocked) is
``tests/test_browser_docs_offline.py``.
"""

from __future__ import annotations

import base64
import hashlib
import re

import pytest
from fastapi.testclient import TestClient

from app.api_docs import ASSETS
from app.security_headers import CONTENT_SECURITY_POLICY

# src=/href= of <script> and <link> tags
_REFERENCE = re.compile(r"<(?:script|link)\b[^>]*?\b(?:src|href)=\"([^\"]*)\"")
_INLINE_SCRIPT = re.compile(r"<script>(.*?)</script>", re.DOTALL)
_MEDIA_TYPES = {".js": "application/javascript", ".css": "text/css", ".png": "image/png"}


def _references(html: str) -> list[str]:
    return _REFERENCE.findall(html)


@pytest.mark.parametrize("path", ["/docs", "/redoc"])
def test_docs_pages_reference_only_this_origin(client: TestClient, path: str) -> None:
    r = client.get(path)
    assert r.status_code == 200
    assert r.headers["content-type"].startswith("text/html")
    html = r.text
    assert "http://" not in html and "https://" not in html, html
    refs = _references(html)
    assert refs, html
    for ref in refs:
        assert ref.startswith("/vendor/") and not ref.startswith("//"), ref
    # the spec it renders is this app's
    assert "/openapi.json" in html


def test_docs_page_loads_swagger_ui_and_favicon_from_vendor(client: TestClient) -> None:
    refs = _references(client.get("/docs").text)
    assert "/vendor/swagger-ui/swagger-ui-bundle.js" in refs
    assert "/vendor/swagger-ui/swagger-ui.css" in refs
    assert "/vendor/swagger-ui/favicon.png" in refs
    assert "/vendor/redoc/redoc.standalone.js" in _references(client.get("/redoc").text)


@pytest.mark.parametrize("url", sorted(ASSETS))
def test_vendor_assets_are_served(client: TestClient, url: str) -> None:
    r = client.get(url)
    assert r.status_code == 200, r.text[:200]
    expected = _MEDIA_TYPES[url[url.rindex("."):]]
    assert r.headers["content-type"].split(";")[0] == expected
    assert len(r.content) > 1000
    # the assets themselves carry the app's policy, like every other answer
    assert r.headers["content-security-policy"] == CONTENT_SECURITY_POLICY


def test_swagger_ui_is_current_and_validator_off(client: TestClient) -> None:
    bundle = client.get("/vendor/swagger-ui/swagger-ui-bundle.js").text
    version = re.search(r'PACKAGE_VERSION:"(\d+)\.(\d+)\.(\d+)"', bundle)
    assert version and int(version.group(1)) >= 5, version
    # Swagger UI's online validator would send the spec to another site
    assert '"validatorUrl": null' in client.get("/docs").text


def test_docs_policy_allows_only_its_own_inline_script(client: TestClient) -> None:
    r = client.get("/docs")
    scripts = _INLINE_SCRIPT.findall(r.text)
    assert len(scripts) == 1 and "SwaggerUIBundle(" in scripts[0]
    digest = base64.b64encode(hashlib.sha256(scripts[0].encode()).digest()).decode()
    policy = r.headers["content-security-policy"]
    assert policy == CONTENT_SECURITY_POLICY.replace(
        "script-src 'self'", f"script-src 'self' 'sha256-{digest}'")
    assert "unsafe-inline" not in policy.split("script-src", 1)[1].split(";", 1)[0]
    assert r.headers["x-frame-options"] == "DENY"
    assert r.headers["x-content-type-options"] == "nosniff"


def test_redoc_policy_adds_only_its_search_worker(client: TestClient) -> None:
    r = client.get("/redoc")
    assert not _INLINE_SCRIPT.findall(r.text)
    assert r.headers["content-security-policy"] == CONTENT_SECURITY_POLICY.replace(
        "script-src 'self'", "script-src 'self'; worker-src 'self' blob:")


def test_docs_routes_stay_out_of_the_openapi(client: TestClient) -> None:
    paths = client.get("/openapi.json").json()["paths"]
    assert not [p for p in paths if p.startswith(("/docs", "/redoc", "/vendor"))]
