"""Headers that tell the browser what these pages may do (issue 14, item 9).

Every page and script comes from this server (plotly, KaTeX and the fonts are served
locally), so the content security policy allows only this origin: no inline or foreign
script, no framing by another site (clickjacking of the e-stop or the grade buttons), no
plugins, forms posting only here. Styles may be inline: plotly and the pages set element
styles and plotly adds its own ``<style>``. The websockets are same-origin (``'self'``
covers ``ws:``/``wss:`` of this host). The API docs' pages widen it for themselves only
(:mod:`app.api_docs`): ``/docs`` by the hash of its one inline script, ``/redoc`` by a
``blob:`` worker.
"""

from __future__ import annotations

from starlette.types import ASGIApp, Message, Receive, Scope, Send

CONTENT_SECURITY_POLICY = "; ".join((
    "default-src 'self'",
    "script-src 'self'",
    "style-src 'self' 'unsafe-inline'",
    "img-src 'self' data: blob:",
    "font-src 'self' data:",
    "connect-src 'self'",
    "object-src 'none'",
    "base-uri 'none'",
    "form-action 'self'",
    "frame-ancestors 'none'",
))

HEADERS: tuple[tuple[bytes, bytes], ...] = (
    (b"content-security-policy", CONTENT_SECURITY_POLICY.encode()),
    (b"x-content-type-options", b"nosniff"),
    (b"referrer-policy", b"same-origin"),
    (b"x-frame-options", b"DENY"),
)


class SecurityHeaders:
    """ASGI middleware: :data:`HEADERS` on every HTTP response (unless already set)."""

    def __init__(self, app: ASGIApp):
        self.app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return

        async def with_headers(message: Message) -> None:
            if message["type"] == "http.response.start":
                present = {name.lower() for name, _ in message.get("headers", [])}
                message["headers"] = [*message.get("headers", []),
                                      *(h for h in HEADERS if h[0] not in present)]
            await send(message)

        await self.app(scope, receive, with_headers)
