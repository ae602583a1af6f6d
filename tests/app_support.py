"""Settings shared by the app tests' own app instances."""

from __future__ import annotations

from typing import Any

#: batch settings of apps whose tests are one anonymous client: batch without a login (as a
#: single-user install allows) and a generous per-owner job quota, every test being the
#: same owner. Logins, quotas and ownership are tested in tests/test_batch_access.py.
ANONYMOUS_BATCH: dict[str, Any] = {"anonymous_batch": True, "batch_user_jobs": 50}


def wait_done(client: Any, job: str, timeout: float = 60.0) -> dict[str, Any]:
    """Poll ``GET /api/batch/{job}`` (a TestClient) until it is done or failed."""
    import time

    deadline = time.monotonic() + timeout
    body: dict[str, Any] = {}
    while time.monotonic() < deadline:
        body = client.get(f"/api/batch/{job}").json()
        if body["status"] in ("done", "failed"):
            return body
        time.sleep(0.1)
    raise AssertionError(f"job {job} did not finish: {body}")
