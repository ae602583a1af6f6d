"""Settings shared by the app tests' own app instances."""

from __future__ import annotations

from typing import Any

#: batch settings of apps whose tests are one anonymous client: batch without a login (as a
#: single-user install allows) and a generous per-owner job quota, every test being the
#: same owner. Logins, quotas and ownership are tested in tests/test_batch_access.py.
ANONYMOUS_BATCH: dict[str, Any] = {"anonymous_batch": True, "batch_user_jobs": 50}
