"""``/api/auth``: register, login, logout, me — and the auth dependencies of other routers.

Sessions are cookies (``cl_session``: HttpOnly, SameSite=Lax, Secure over https or when
configured). Cookie-authenticated writes (POST/PUT/PATCH/DELETE) need the CSRF double
submit: the JS-readable ``csrf_token`` cookie echoed in ``X-CSRF-Token``, equal to the
session's token. Register and login carry no session yet: they are protected by
SameSite=Lax plus an origin check (a cross-site ``Origin``/``Sec-Fetch-Site`` → 403).
"""

from __future__ import annotations

from typing import Annotated, Any
from urllib.parse import urlsplit

from fastapi import APIRouter, Depends, HTTPException, Request, Response
from pydantic import BaseModel, Field, model_validator
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from ..db import Database
from ..deps import get_db, get_settings
from ..services import accounts
from ..services.accounts import AccountError, CurrentUser, RateLimiter

router = APIRouter(prefix="/api/auth", tags=["auth"])

SESSION_COOKIE = "cl_session"
CSRF_COOKIE = "csrf_token"
CSRF_HEADER = "X-CSRF-Token"
SAFE_METHODS = frozenset({"GET", "HEAD", "OPTIONS"})
MAX_BODY = 64 * 1024


# --------------------------------------------------------------------------------------------
# dependencies
# --------------------------------------------------------------------------------------------


def client_ip(request: Request) -> str:
    return request.client.host if request.client else "unknown"


def limiter(request: Request, name: str) -> RateLimiter:
    return getattr(request.app.state, f"{name}_limiter")


def rate_limit(request: Request, name: str, key: str) -> None:
    """429 with ``Retry-After`` when the bucket ``name``/``key`` is empty."""
    wait = limiter(request, name).hit(key)
    if wait > 0:
        raise HTTPException(429, "too many requests; try again later",
                            headers={"Retry-After": accounts.retry_after(wait)})


def current_user(request: Request, db: Annotated[Database, Depends(get_db)]) -> CurrentUser:
    """The session's user: 401 without a live session, 403 on a write without CSRF token."""
    token = request.cookies.get(SESSION_COOKIE)
    user = accounts.session_user(db, token) if token else None
    if user is None:
        raise HTTPException(401, "not logged in")
    if request.method not in SAFE_METHODS and not accounts.csrf_ok(
            user.csrf_token, request.cookies.get(CSRF_COOKIE), request.headers.get(CSRF_HEADER)):
        raise HTTPException(403, "missing or wrong CSRF token (send the csrf_token cookie "
                                 "in the X-CSRF-Token header)")
    return user


def instructor(user: Annotated[CurrentUser, Depends(current_user)]) -> CurrentUser:
    """The session's user if an instructor, else 403."""
    if not user.is_instructor:
        raise HTTPException(403, "instructors only")
    return user


UserDep = Annotated[CurrentUser, Depends(current_user)]
InstructorDep = Annotated[CurrentUser, Depends(instructor)]


def check_origin(request: Request) -> None:
    """Refuse cross-site logins/registrations (login CSRF)."""
    if request.headers.get("sec-fetch-site", "") == "cross-site":
        raise HTTPException(403, "cross-site request refused")
    origin = request.headers.get("origin")
    if origin is None:
        return
    host = request.headers.get("host", "")
    if origin == "null" or urlsplit(origin).netloc.lower() != host.lower():
        raise HTTPException(403, "cross-origin request refused")


def _secure(request: Request) -> bool:
    configured = get_settings(request).cookie_secure
    if configured is not None:
        return configured
    return request.url.scheme == "https" or \
        request.headers.get("x-forwarded-proto", "").lower() == "https"


def _set_session(request: Request, response: Response, token: str, csrf: str) -> None:
    secure = _secure(request)
    age = int(accounts.SESSION_LIFETIME.total_seconds())
    response.set_cookie(SESSION_COOKIE, token, max_age=age, path="/", httponly=True,
                        samesite="lax", secure=secure)
    response.set_cookie(CSRF_COOKIE, csrf, max_age=age, path="/", httponly=False,
                        samesite="lax", secure=secure)


def _clear_session(request: Request, response: Response) -> None:
    secure = _secure(request)
    response.delete_cookie(SESSION_COOKIE, path="/", httponly=True, samesite="lax",
                           secure=secure)
    response.delete_cookie(CSRF_COOKIE, path="/", samesite="lax", secure=secure)


def _account_error(exc: AccountError) -> HTTPException:
    return HTTPException(exc.status, exc.message)


# --------------------------------------------------------------------------------------------
# schemas and routes
# --------------------------------------------------------------------------------------------


class RegisterRequest(BaseModel):
    course_code: str = Field(min_length=1, max_length=32)
    student_id: str = Field(min_length=1, max_length=64)
    password: str = Field(min_length=accounts.MIN_PASSWORD, max_length=accounts.MAX_PASSWORD)
    display_name: str = Field("", max_length=128)


class LoginRequest(BaseModel):
    student_id: str | None = Field(None, min_length=1, max_length=64)
    username: str | None = Field(None, min_length=1, max_length=64)
    password: str = Field(min_length=1, max_length=accounts.MAX_PASSWORD)

    @model_validator(mode="after")
    def _one_name(self) -> LoginRequest:
        if not (self.student_id or self.username):
            raise ValueError("give student_id or username")
        return self

    @property
    def name(self) -> str:
        return self.student_id or self.username or ""


def _me(user: CurrentUser) -> dict[str, Any]:
    return {"user": user.public(), "csrf_token": user.csrf_token}


def _login_session(request: Request, response: Response, db: Database,
                   user_id: int) -> dict[str, Any]:
    token, csrf = accounts.create_session(db, user_id)
    _set_session(request, response, token, csrf)
    user = accounts.session_user(db, token)
    assert user is not None
    return _me(user)


@router.post("/register", status_code=201,
             responses={400: {"description": "unknown course code"},
                        409: {"description": "student id already registered"},
                        429: {"description": "rate limited"}})
def register(body: RegisterRequest, request: Request, response: Response,
             db: Annotated[Database, Depends(get_db)]) -> dict[str, Any]:
    """Create a student in the course with join code ``course_code`` and log them in."""
    check_origin(request)
    rate_limit(request, "login_ip", client_ip(request))
    try:
        user_id = accounts.register_student(db, body.course_code, body.student_id,
                                            body.password, body.display_name)
    except AccountError as exc:
        raise _account_error(exc) from None
    return _login_session(request, response, db, user_id)


@router.post("/login", responses={401: {"description": "wrong id or password"},
                                  429: {"description": "rate limited"}})
def login(body: LoginRequest, request: Request, response: Response,
          db: Annotated[Database, Depends(get_db)]) -> dict[str, Any]:
    """Log in with ``student_id`` (students) or ``username`` (instructors) and password."""
    check_origin(request)
    ip = client_ip(request)
    rate_limit(request, "login_ip", ip)
    rate_limit(request, "login", f"{accounts.normalize_username(body.name)}|{ip}")
    user_id = accounts.authenticate(db, body.name, body.password)
    if user_id is None:
        raise HTTPException(401, "wrong student id / username or password")
    old = request.cookies.get(SESSION_COOKIE)
    if old:
        accounts.delete_session(db, old)
    return _login_session(request, response, db, user_id)


@router.post("/logout")
def logout(request: Request, response: Response, user: UserDep,
           db: Annotated[Database, Depends(get_db)]) -> dict[str, Any]:
    """End the session (CSRF token required)."""
    accounts.delete_session(db, request.cookies.get(SESSION_COOKIE, ""))
    _clear_session(request, response)
    return {"ok": True}


@router.get("/me", responses={401: {"description": "not logged in"}})
def me(request: Request, response: Response, user: UserDep) -> dict[str, Any]:
    """The logged-in user and the session's CSRF token (the cookie is set again)."""
    response.set_cookie(CSRF_COOKIE, user.csrf_token,
                        max_age=int(accounts.SESSION_LIFETIME.total_seconds()), path="/",
                        httponly=False, samesite="lax", secure=_secure(request))
    return _me(user)


# --------------------------------------------------------------------------------------------
# body size limit
# --------------------------------------------------------------------------------------------


class BodySizeLimit:
    """ASGI middleware: request bodies above ``max_bytes`` on ``prefixes`` get 413.

    Checks ``Content-Length`` up front and counts streamed bytes otherwise, so an
    oversized body is refused before it is parsed.
    """

    def __init__(self, app: ASGIApp, max_bytes: int = MAX_BODY,
                 prefixes: tuple[str, ...] = ("/api/auth", "/api/exercises", "/api/attempts")):
        self.app = app
        self.max_bytes = max_bytes
        self.prefixes = prefixes

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http" or not scope["path"].startswith(self.prefixes):
            await self.app(scope, receive, send)
            return
        for name, value in scope.get("headers", []):
            if name == b"content-length":
                try:
                    too_big = int(value) > self.max_bytes
                except ValueError:
                    too_big = True
                if too_big:
                    await self._refuse(send)
                    return
        chunks: list[bytes] = []
        size = 0
        more = True
        while more:
            msg = await receive()
            if msg["type"] != "http.request":
                break
            chunk = msg.get("body", b"")
            size += len(chunk)
            if size > self.max_bytes:
                await self._refuse(send)
                return
            chunks.append(chunk)
            more = msg.get("more_body", False)
        body = b"".join(chunks)
        sent = False

        async def replay() -> Message:
            nonlocal sent
            if not sent:
                sent = True
                return {"type": "http.request", "body": body, "more_body": False}
            return await receive()

        await self.app(scope, replay, send)

    async def _refuse(self, send: Send) -> None:
        payload = (b'{"detail":"request body too large (at most %d bytes)"}'
                   % self.max_bytes)
        await send({"type": "http.response.start", "status": 413, "headers": [
            (b"content-type", b"application/json"),
            (b"content-length", str(len(payload)).encode())]})
        await send({"type": "http.response.body", "body": payload})
