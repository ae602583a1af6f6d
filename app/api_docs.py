"""The API's interactive docs, ``/docs`` (Swagger UI) and ``/redoc`` (ReDoc), from the install.

FastAPI's own pages load Swagger UI, ReDoc and a favicon from CDNs, so offline they are
blank. Here their scripts, styles and favicon come from the installed ``fastapi-offline``
package (its ``static/`` folder: Swagger UI's ``swagger-ui-bundle.js`` and
``swagger-ui.css``, ReDoc's ``redoc.standalone.js``, a favicon), served under ``/vendor/``
like plotly.js; nothing is copied into this repository. The pages themselves are FastAPI's
(:func:`~fastapi.openapi.docs.get_swagger_ui_html`, :func:`~fastapi.openapi.docs.get_redoc_html`).

Swagger UI is started by an inline ``<script>`` that the app's content security policy
(:mod:`app.security_headers`) would refuse: ``/docs`` answers with that policy plus the
SHA-256 of this one script (CSP level 2 hash source), so no other inline script runs there.
ReDoc runs its search index in a web worker made from a ``blob:`` URL of its own script:
``/redoc`` answers with the app's policy plus ``worker-src 'self' blob:``. The API has no
OAuth2 flows, so there is no ``/docs/oauth2-redirect`` page; Swagger UI's online validator
(a request to another site) is off.
"""

from __future__ import annotations

import base64
import hashlib
import re
from pathlib import Path

from fastapi import FastAPI, Request
from fastapi.openapi.docs import get_redoc_html, get_swagger_ui_html
from fastapi.responses import FileResponse, HTMLResponse, JSONResponse

from .security_headers import CONTENT_SECURITY_POLICY

DOCS_URL = "/docs"
REDOC_URL = "/redoc"

#: URL under ``/vendor/`` -> (file in fastapi-offline's ``static/``, media type)
ASSETS: dict[str, tuple[str, str]] = {
    "/vendor/swagger-ui/swagger-ui-bundle.js": ("swagger-ui-bundle.js",
                                                "application/javascript"),
    "/vendor/swagger-ui/swagger-ui.css": ("swagger-ui.css", "text/css"),
    "/vendor/swagger-ui/favicon.png": ("favicon.png", "image/png"),
    "/vendor/redoc/redoc.standalone.js": ("redoc.standalone.js", "application/javascript"),
}
SWAGGER_JS = "/vendor/swagger-ui/swagger-ui-bundle.js"
SWAGGER_CSS = "/vendor/swagger-ui/swagger-ui.css"
FAVICON = "/vendor/swagger-ui/favicon.png"
REDOC_JS = "/vendor/redoc/redoc.standalone.js"
#: ReDoc's search worker: a blob: URL its own script makes
REDOC_WORKER_SRC = "'self' blob:"

# a <script> without attributes: an inline one (those with src= load a file)
_INLINE_SCRIPT = re.compile(r"<script>(.*?)</script>", re.DOTALL)


def docs_assets_dir() -> Path | None:
    """The ``static/`` folder of the installed ``fastapi-offline`` package, if any."""
    try:
        import fastapi_offline
    except ImportError:
        return None
    path = Path(fastapi_offline.__file__).parent / "static"
    return path if path.is_dir() else None


def page_policy(html: str, worker_src: str | None = None) -> str:
    """The app's content security policy, with the inline scripts of ``html`` (by hash)
    added to ``script-src`` and, if given, a ``worker-src``; every other directive
    unchanged."""
    hashes = " ".join(
        "'sha256-" + base64.b64encode(hashlib.sha256(body.encode()).digest()).decode() + "'"
        for body in _INLINE_SCRIPT.findall(html))
    directives = CONTENT_SECURITY_POLICY.split("; ")
    index = directives.index("script-src 'self'")
    if hashes:
        directives[index] = f"script-src 'self' {hashes}"
    if worker_src:
        directives.insert(index + 1, f"worker-src {worker_src}")
    return "; ".join(directives)


def install_api_docs(app: FastAPI) -> None:
    """Add ``/docs``, ``/redoc`` and their assets to ``app`` (built with
    ``docs_url=None, redoc_url=None``); before anything is mounted at ``/``."""
    assert app.docs_url is None and app.redoc_url is None, "FastAPI's CDN pages are on"
    openapi_url = app.openapi_url
    if not openapi_url:
        return

    def add_asset(url: str, name: str, media_type: str) -> None:
        async def asset() -> FileResponse:
            folder = docs_assets_dir()
            if folder is None or not (folder / name).is_file():
                return JSONResponse(  # type: ignore[return-value]
                    {"detail": "fastapi-offline is not installed"}, 404)
            return FileResponse(folder / name, media_type=media_type)

        app.add_api_route(url, asset, methods=["GET"], include_in_schema=False,
                          name=f"docs asset {name}")

    for url, (name, media_type) in ASSETS.items():
        add_asset(url, name, media_type)

    @app.get(DOCS_URL, include_in_schema=False)
    async def swagger_ui(request: Request) -> HTMLResponse:
        root = request.scope.get("root_path", "").rstrip("/")
        page = get_swagger_ui_html(
            openapi_url=root + openapi_url, title=f"{app.title} - Swagger UI",
            swagger_js_url=root + SWAGGER_JS, swagger_css_url=root + SWAGGER_CSS,
            swagger_favicon_url=root + FAVICON,
            swagger_ui_parameters={**(app.swagger_ui_parameters or {}), "validatorUrl": None})
        page.headers["content-security-policy"] = page_policy(page.body.decode())
        return page

    @app.get(REDOC_URL, include_in_schema=False)
    async def redoc(request: Request) -> HTMLResponse:
        root = request.scope.get("root_path", "").rstrip("/")
        page = get_redoc_html(
            openapi_url=root + openapi_url, title=f"{app.title} - ReDoc",
            redoc_js_url=root + REDOC_JS, redoc_favicon_url=root + FAVICON,
            with_google_fonts=False)
        page.headers["content-security-policy"] = page_policy(page.body.decode(),
                                                              worker_src=REDOC_WORKER_SRC)
        return page
