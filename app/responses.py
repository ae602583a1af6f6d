"""The app's JSON response: every route answers in :mod:`sims.encoding`'s convention."""

from __future__ import annotations

from typing import Any

from fastapi.responses import JSONResponse

from sims import encoding


class LabJSONResponse(JSONResponse):
    """orjson bytes; NaN and ±inf are ``null`` (the stdlib would refuse them)."""

    def render(self, content: Any) -> bytes:
        return encoding.dumps(content)
