"""Every response carries the content security policy and its companions (issue 14)."""

from __future__ import annotations

import pytest
from fastapi.testclient import TestClient

from app.security_headers import CONTENT_SECURITY_POLICY


@pytest.mark.parametrize("path", ["/", "/scenario.html", "/api/health", "/api/scenarios",
                                  "/vendor/plotly/plotly-cartesian.min.js", "/nonexistent"])
def test_headers_on_pages_api_and_errors(client: TestClient, path: str) -> None:
    r = client.get(path)
    assert r.headers["content-security-policy"] == CONTENT_SECURITY_POLICY
    assert "frame-ancestors 'none'" in CONTENT_SECURITY_POLICY
    assert "script-src 'self'" in CONTENT_SECURITY_POLICY
    assert r.headers["x-content-type-options"] == "nosniff"
    assert r.headers["referrer-policy"] == "same-origin"
    assert r.headers["x-frame-options"] == "DENY"
