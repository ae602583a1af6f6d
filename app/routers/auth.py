"""``/api/auth``: register, login, logout, me, password — the instructors' course identity
routes (roster, approvals, password resets: ``/api/auth/courses``) — and the auth
dependencies of other routers.

Sessions are cookies (``cl_session``: HttpOnly, SameSite=Lax, Secure over https or when
configured). Cookie-authenticated writes (POST/PUT/PATCH/DELETE) need the CSRF double
submit: the JS-readable ``csrf_token`` cookie echoed in ``X-CSRF-Token``, equal to the
session's token. Register and login carry no session yet: they are protected by
SameSite=Lax plus an origin check (a cross-site ``Origin``/``Sec-Fetch-Site`` → 403).

Refusals of the account service answer ``{"detail": <English text>, "code": <reason>, ...}``
(:class:`AccountError`): the code tells clients what happened without parsing the text.
Rate limits key on the client address as the server sees it: uvicorn replaces it by the
``X-Forwarded-For`` address only for connections from the proxies listed in
``CONTROL_LAB_FORWARDED_ALLOW_IPS`` (default: none — the header is ignored).
"""

from __future__ import annotations

from typing import Annotated, Any
from urllib.parse import urlsplit

from fastapi import APIRouter, Depends, HTTPException, Path, Request, Response
from fastapi.responses import JSONResponse
from pydantic import BaseModel, Field, model_validator

from ..db import REGISTRATION_MODES, Database
from ..deps import get_db, get_settings
from ..edge import client_address
from ..services import accounts, identity
from ..services.accounts import AccountError, CurrentUser, RateLimiter
from ..services.validation import error_entry

router = APIRouter(prefix="/api/auth", tags=["auth"])

SESSION_COOKIE = "cl_session"
CSRF_COOKIE = "csrf_token"
CSRF_HEADER = "X-CSRF-Token"
SAFE_METHODS = frozenset({"GET", "HEAD", "OPTIONS"})
# what the request models accept; the password rules (12–256 …) are the service's, so that
# a short or long password gets the message naming its rule
MAX_PASSWORD_FIELD = 1024


# --------------------------------------------------------------------------------------------
# dependencies
# --------------------------------------------------------------------------------------------


def client_ip(request: Request) -> str:
    """The client's address for rate limits: the connection's peer, or the address a
    trusted proxy gave (uvicorn's ``forwarded_allow_ips``, see :mod:`app.__main__`); an
    IPv6 client counts by its /64."""
    return client_address(request.scope)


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


#: the request field a 422 of the account API is about, by its reason code
_FIELD_OF_CODE = {"password_rule": "password", "display_name": "display_name",
                  "student_id": "student_id", "mode": "registration"}


def _refusal(exc: AccountError) -> JSONResponse:
    """The answer to a refused account operation: detail, reason code, extras.

    A ``422`` has the contract's shape (``docs/api.md``, Errors): ``detail`` is a list of
    one entry naming the field; the reason code and its extras are on the body too."""
    body: dict[str, Any] = {"detail": exc.message}
    if exc.status == 422:
        field_name = _FIELD_OF_CODE.get(exc.code or "", "body")
        body["detail"] = [error_entry([field_name], None, exc.message,
                                      type_=exc.code or "value_error")]
    if exc.code:
        body["code"] = exc.code
    body.update(exc.extra)
    return JSONResponse(body, exc.status, headers=exc.headers)


def _wrong_login() -> AccountError:
    return AccountError(401, "wrong student id / username or password", code="wrong_credentials")


PENDING_MESSAGE = ("this registration is waiting for an instructor's approval; you can log "
                   "in once an instructor of the course has approved it")


# --------------------------------------------------------------------------------------------
# schemas and routes
# --------------------------------------------------------------------------------------------


class RegisterRequest(BaseModel):
    course_code: str = Field(min_length=1, max_length=32)
    student_id: str = Field(min_length=1, max_length=64)
    password: str = Field(min_length=1, max_length=MAX_PASSWORD_FIELD)
    display_name: str = Field("", max_length=128)


class LoginRequest(BaseModel):
    student_id: str | None = Field(None, min_length=1, max_length=64)
    username: str | None = Field(None, min_length=1, max_length=64)
    password: str = Field(min_length=1, max_length=MAX_PASSWORD_FIELD)

    @model_validator(mode="after")
    def _one_name(self) -> LoginRequest:
        if not (self.student_id or self.username):
            raise ValueError("give student_id or username")
        return self

    @property
    def name(self) -> str:
        return self.student_id or self.username or ""


class PasswordChangeRequest(BaseModel):
    """With a session: the current and the new password. Without one (a temporary password
    cannot log in): also ``student_id`` (or ``username``)."""

    current_password: str = Field(min_length=1, max_length=MAX_PASSWORD_FIELD)
    new_password: str = Field(min_length=1, max_length=MAX_PASSWORD_FIELD)
    student_id: str | None = Field(None, min_length=1, max_length=64)
    username: str | None = Field(None, min_length=1, max_length=64)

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


@router.post("/register", status_code=201, response_model=None,
             responses={202: {"description": "registered, waiting for approval (no session)"},
                        400: {"description": "unknown course code"},
                        403: {"description": "this id may not register here (not on the "
                                             "roster, or taken: the same answer)"},
                        422: {"description": "bad id, display name or password (rule)"},
                        429: {"description": "rate limited"},
                        503: {"description": "too many password hashes at once"}})
def register(body: RegisterRequest, request: Request, response: Response,
             db: Annotated[Database, Depends(get_db)]) -> dict[str, Any] | JSONResponse:
    """Create a student in the course with join code ``course_code`` and log them in
    (``approval`` courses: pending, no session, ``202``)."""
    check_origin(request)
    rate_limit(request, "login_ip", client_ip(request))
    try:
        reg = accounts.enrol_student(db, body.course_code, body.student_id, body.password,
                                     body.display_name)
    except AccountError as exc:
        return _refusal(exc)
    if reg.pending:
        return JSONResponse({"pending": True, "user": None, "code": "approval_pending",
                             "detail": PENDING_MESSAGE}, 202)
    return _login_session(request, response, db, reg.user_id)


@router.post("/login", response_model=None,
             responses={401: {"description": "wrong id or password"},
                        403: {"description": "approval pending, or a temporary password "
                                             "to change first (code)"},
                        429: {"description": "rate limited"},
                        503: {"description": "too many password hashes at once"}})
def login(body: LoginRequest, request: Request, response: Response,
          db: Annotated[Database, Depends(get_db)]) -> dict[str, Any] | JSONResponse:
    """Log in with ``student_id`` (students) or ``username`` (instructors) and password."""
    check_origin(request)
    ip = client_ip(request)
    rate_limit(request, "login_ip", ip)
    rate_limit(request, "login", f"{accounts.normalize_username(body.name)}|{ip}")
    try:
        result = accounts.check_login(db, body.name, body.password)
    except AccountError as exc:
        return _refusal(exc)
    if result is None:
        return _refusal(_wrong_login())
    if result.state == "pending":
        return _refusal(AccountError(403, PENDING_MESSAGE, code="approval_pending"))
    if result.state == "change_password":
        return _refusal(AccountError(
            403, "this is a temporary password: choose a new one (POST /api/auth/password "
                 "with it as current_password)", code="password_change_required"))
    old = request.cookies.get(SESSION_COOKIE)
    if old:
        accounts.delete_session(db, old)
    return _login_session(request, response, db, result.user_id)


@router.post("/password", response_model=None,
             responses={401: {"description": "not logged in / wrong id or password"},
                        403: {"description": "wrong current password, approval pending, "
                                             "or CSRF"},
                        422: {"description": "the new password breaks a rule (rule)"},
                        429: {"description": "rate limited"},
                        503: {"description": "too many password hashes at once"}})
def change_password(body: PasswordChangeRequest, request: Request, response: Response,
                    db: Annotated[Database, Depends(get_db)]) -> dict[str, Any] | JSONResponse:
    """Change the password; every session of the account ends, this browser gets a new one.

    With a session (CSRF header): ``current_password`` and ``new_password``. Without one,
    also ``student_id``/``username``: how a temporary password from an instructor's reset
    is replaced (it cannot log in by itself).
    """
    ip = client_ip(request)
    if body.name:
        check_origin(request)
        rate_limit(request, "login_ip", ip)
        rate_limit(request, "login", f"{accounts.normalize_username(body.name)}|{ip}")
        try:
            user_id = identity.change_password_with_login(db, body.name, body.current_password,
                                                          body.new_password)
        except AccountError as exc:
            return _refusal(exc)
    else:
        user = current_user(request, db)
        rate_limit(request, "login", f"{user.username}|{ip}")
        try:
            identity.change_password(db, user.id, body.current_password, body.new_password)
        except AccountError as exc:
            return _refusal(exc)
        user_id = user.id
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
# instructors: registration mode, roster, approvals, password resets of their courses
# --------------------------------------------------------------------------------------------

CodePath = Annotated[str, Path(min_length=1, max_length=32, description="course join code")]
StudentPath = Annotated[str, Path(min_length=1, max_length=64, description="student id")]


class RegistrationRequest(BaseModel):
    mode: str = Field(description=" | ".join(REGISTRATION_MODES))


class RosterRequest(BaseModel):
    csv: str = Field(max_length=60_000, description="one student per line: id[,name]")
    replace: bool = Field(False, description="take ids not in the file off the roster")


def _admin(fn: Any, *args: Any) -> Any:
    """``fn(*args)``, its :class:`AccountError` as the refusal answer."""
    try:
        return fn(*args)
    except AccountError as exc:
        return _refusal(exc)


@router.get("/courses", response_model=None)
def my_courses(user: InstructorDep,
               db: Annotated[Database, Depends(get_db)]) -> list[dict[str, Any]]:
    """The courses the instructor teaches (code, title, registration mode, pending)."""
    return identity.taught_courses(db, user.id)


@router.get("/courses/{code}", response_model=None,
            responses={404: {"description": "not one of the instructor's courses"}})
def course(code: CodePath, user: InstructorDep,
           db: Annotated[Database, Depends(get_db)]) -> dict[str, Any] | JSONResponse:
    """Registration mode, roster (who registered) and students of one course."""
    return _admin(identity.course_overview, db, user.id, code)


@router.put("/courses/{code}/registration", response_model=None)
def set_registration(code: CodePath, body: RegistrationRequest, user: InstructorDep,
                     db: Annotated[Database, Depends(get_db)]) -> dict[str, Any] | JSONResponse:
    """Set who may register: ``roster``, ``approval`` or ``open``."""
    out = _admin(identity.set_registration, db, user.id, code, body.mode)
    return out if isinstance(out, JSONResponse) else {"registration": out}


@router.post("/courses/{code}/roster", response_model=None)
def upload_roster(code: CodePath, body: RosterRequest, user: InstructorDep,
                  db: Annotated[Database, Depends(get_db)]) -> dict[str, Any] | JSONResponse:
    """Add a roster CSV's students (``replace``: and drop the others); counts and the
    refused rows."""
    return _admin(identity.import_roster, db, user.id, code, body.csv, body.replace)


@router.delete("/courses/{code}/roster/{student_id}", response_model=None)
def unlist(code: CodePath, student_id: StudentPath, user: InstructorDep,
           db: Annotated[Database, Depends(get_db)]) -> dict[str, Any] | JSONResponse:
    """Take one id off the roster (an account of it stays)."""
    out = _admin(identity.remove_from_roster, db, user.id, code, student_id)
    return out if isinstance(out, JSONResponse) else {"ok": True}


@router.post("/courses/{code}/students/{student_id}/approve", response_model=None)
def approve(code: CodePath, student_id: StudentPath, user: InstructorDep,
            db: Annotated[Database, Depends(get_db)]) -> dict[str, Any] | JSONResponse:
    """Approve a pending registration."""
    out = _admin(identity.approve, db, user.id, code, student_id)
    return out if isinstance(out, JSONResponse) else {"ok": True}


@router.post("/courses/{code}/students/{student_id}/reject", response_model=None)
def reject(code: CodePath, student_id: StudentPath, user: InstructorDep,
           db: Annotated[Database, Depends(get_db)]) -> dict[str, Any] | JSONResponse:
    """Delete a pending registration (the id may register again)."""
    out = _admin(identity.reject, db, user.id, code, student_id)
    return out if isinstance(out, JSONResponse) else {"ok": True}


@router.post("/courses/{code}/students/{student_id}/reset-password", response_model=None)
def reset_password(code: CodePath, student_id: StudentPath, user: InstructorDep,
                   db: Annotated[Database, Depends(get_db)]) -> dict[str, Any] | JSONResponse:
    """A temporary password for the student (shown once; it must be changed at the next
    login and expires); the student's sessions end."""
    out = _admin(identity.reset_password, db, user.id, code, student_id)
    if isinstance(out, JSONResponse):
        return out
    temp, expires = out
    return JSONResponse({"student_id": accounts.normalize_username(student_id),
                         "temporary_password": temp, "expires_at": expires.isoformat()},
                        headers={"Cache-Control": "no-store"})
