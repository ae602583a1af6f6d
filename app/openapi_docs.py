"""Status codes every route can answer, written into the OpenAPI (issue 14, item 12).

Some answers come from the edge or from a dependency, not from the route's own code: the
host check (400), the body limit (413), a missing session or CSRF token (401/403). A
route documents what it answers itself; :func:`document_common_responses` adds these to
every route they apply to, so the OpenAPI lists every status a client can get (the fuzz
test of ``tests/test_fuzz_openapi.py`` holds the app to it).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from typing import Any

from fastapi import APIRouter
from fastapi.dependencies.models import Dependant
from fastapi.routing import APIRoute

#: dependencies that need a session: their routes answer 401 without one and 403 on a
#: write without the CSRF token (or for the wrong role)
AUTH_DEPENDENCIES: set[Callable[..., Any]] = set()

HOST_REFUSED = {"description": "the Host header names a server this is not "
                               "(CONTROL_LAB_ALLOWED_HOSTS)"}
BODY_TOO_LARGE = {"description": "request body above the route's limit"}
NOT_LOGGED_IN = {"description": "not logged in"}
FORBIDDEN = {"description": "missing or wrong CSRF token on a write, or not allowed for "
                            "this user"}
WRITE_METHODS = frozenset({"POST", "PUT", "PATCH", "DELETE"})


def needs_auth(dependant: Dependant) -> bool:
    """Whether ``dependant`` depends (at any depth) on one of :data:`AUTH_DEPENDENCIES`."""
    stack = list(dependant.dependencies)
    while stack:
        dep = stack.pop()
        if dep.call in AUTH_DEPENDENCIES:
            return True
        stack.extend(dep.dependencies)
    return False


def _add(route: APIRoute, codes: Iterable[tuple[int, dict[str, Any]]]) -> None:
    for code, doc in codes:
        if code not in route.responses and str(code) not in route.responses:
            route.responses[code] = doc


def document_common_responses(router: APIRouter) -> APIRouter:
    """Add 400, 413, 401 and 403 to the routes of ``router`` that can answer them; call it
    before the router is included (the app copies the routes' responses then). Adding a
    code twice changes nothing, so the module-level routers may pass through it again for
    every app."""
    for route in router.routes:
        if not isinstance(route, APIRoute):
            continue
        codes: list[tuple[int, dict[str, Any]]] = [(400, HOST_REFUSED)]
        if route.methods & WRITE_METHODS:
            codes.append((413, BODY_TOO_LARGE))
        if needs_auth(route.dependant):
            codes += [(401, NOT_LOGGED_IN), (403, FORBIDDEN)]
        _add(route, codes)
    return router
