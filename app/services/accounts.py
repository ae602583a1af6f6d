"""Accounts: users, courses, enrolments, sessions, password hashing and rate limits.

Passwords are hashed with argon2id (``argon2-cffi``; parameters of its current default
profile, rehashed on login when they change). Session cookies carry a random token; the
database stores only its SHA-256, with a per-session CSRF token (double submit: the
``csrf_token`` cookie must come back in the ``X-CSRF-Token`` header and match the session).
"""

from __future__ import annotations

import hashlib
import hmac
import math
import re
import secrets
import threading
import time
import unicodedata
from dataclasses import dataclass
from datetime import datetime, timedelta

from argon2 import PasswordHasher
from argon2.exceptions import InvalidHashError, VerificationError, VerifyMismatchError
from sqlalchemy import delete, select

from ..db import Course, Database, Enrolment, User, UserSession, aware, utcnow

DEMO_CODE = "DEMO"
SESSION_LIFETIME = timedelta(days=7)
USERNAME_RE = re.compile(r"^[a-z0-9][a-z0-9._@-]{0,63}$")
MIN_PASSWORD = 8
MAX_PASSWORD = 256

_hasher = PasswordHasher()
_DUMMY_HASH = _hasher.hash("timing equaliser for unknown users")


class AccountError(Exception):
    """A refused account operation; ``status`` is the HTTP status to answer."""

    def __init__(self, status: int, message: str):
        super().__init__(message)
        self.status = status
        self.message = message


@dataclass(frozen=True)
class CurrentUser:
    """The authenticated user of a request (what routes see)."""

    id: int
    username: str
    display_name: str
    role: str
    course_id: int | None
    course_code: str | None
    csrf_token: str

    @property
    def is_instructor(self) -> bool:
        return self.role == "instructor"

    def public(self) -> dict[str, object]:
        return {"id": self.id, "username": self.username, "student_id": self.username
                if self.role == "student" else None, "display_name": self.display_name,
                "role": self.role, "course": self.course_code}


def normalize_username(name: str) -> str:
    """NFKC, trimmed, lower case (student ids are case-insensitive)."""
    return unicodedata.normalize("NFKC", name).strip().lower()


def check_username(name: str) -> str:
    """The normalized name, or :class:`AccountError` 422 if it is not a valid login."""
    n = normalize_username(name)
    if not USERNAME_RE.match(n):
        raise AccountError(422, "student id / username: 1–64 letters, digits or . _ @ -")
    return n


def check_password(password: str) -> None:
    if not MIN_PASSWORD <= len(password) <= MAX_PASSWORD:
        raise AccountError(422, f"password must have {MIN_PASSWORD}–{MAX_PASSWORD} characters")


def hash_password(password: str) -> str:
    return _hasher.hash(password)


def _token_id(token: str) -> str:
    return hashlib.sha256(token.encode()).hexdigest()


def ensure_course(db: Database, code: str, title: str = "") -> int:
    """The course with join ``code`` (created if missing); returns its id."""
    code = code.strip().upper()
    with db.session() as s:
        course = s.scalar(select(Course).where(Course.code == code))
        if course is None:
            course = Course(code=code, title=title or code)
            s.add(course)
            s.flush()
        return course.id


def ensure_demo_course(db: Database) -> int:
    """The demo course ``DEMO`` of a fresh install."""
    return ensure_course(db, DEMO_CODE, "Control Lab demo course / デモコース")


def register_student(db: Database, course_code: str, student_id: str, password: str,
                     display_name: str = "") -> int:
    """Create a student enrolled in the course; returns the user id."""
    username = check_username(student_id)
    check_password(password)
    pw_hash = hash_password(password)
    with db.session() as s:
        course = s.scalar(select(Course).where(Course.code == course_code.strip().upper()))
        if course is None:
            raise AccountError(400, "unknown course code")
        if s.scalar(select(User.id).where(User.username == username)) is not None:
            raise AccountError(409, "this student id is already registered")
        user = User(username=username, display_name=display_name.strip()[:128] or student_id,
                    role="student", password_hash=pw_hash)
        s.add(user)
        s.flush()
        s.add(Enrolment(user_id=user.id, course_id=course.id, role="student"))
        return user.id


def create_instructor(db: Database, username: str, password: str, course_code: str = DEMO_CODE,
                      display_name: str = "") -> int:
    """Create an instructor (or reset an existing instructor's password) in a course.

    Returns the user id. Refuses to turn an existing student into an instructor.
    """
    name = check_username(username)
    check_password(password)
    course_id = ensure_course(db, course_code)
    pw_hash = hash_password(password)
    with db.session() as s:
        user = s.scalar(select(User).where(User.username == name))
        if user is None:
            user = User(username=name, display_name=display_name or username,
                        role="instructor", password_hash=pw_hash)
            s.add(user)
            s.flush()
        elif user.role != "instructor":
            raise AccountError(409, f"{name!r} exists and is not an instructor")
        else:
            user.password_hash = pw_hash
            s.execute(delete(UserSession).where(UserSession.user_id == user.id))
        exists = s.scalar(select(Enrolment.id).where(Enrolment.user_id == user.id,
                                                     Enrolment.course_id == course_id))
        if exists is None:
            s.add(Enrolment(user_id=user.id, course_id=course_id, role="instructor"))
        return user.id


def authenticate(db: Database, username: str, password: str) -> int | None:
    """The user id if the password is right, else None (same work for unknown users)."""
    name = normalize_username(username)
    with db.session() as s:
        user = s.scalar(select(User).where(User.username == name))
        if user is None:
            try:
                _hasher.verify(_DUMMY_HASH, password)
            except VerificationError:
                pass
            return None
        try:
            _hasher.verify(user.password_hash, password)
        except (VerifyMismatchError, VerificationError, InvalidHashError):
            return None
        if _hasher.check_needs_rehash(user.password_hash):
            user.password_hash = hash_password(password)
        return user.id


def create_session(db: Database, user_id: int) -> tuple[str, str]:
    """A new session: ``(cookie token, csrf token)``. Expired sessions are purged."""
    token = secrets.token_urlsafe(32)
    csrf = secrets.token_urlsafe(32)
    now = utcnow()
    with db.session() as s:
        s.execute(delete(UserSession).where(UserSession.expires_at < now))
        s.add(UserSession(id=_token_id(token), user_id=user_id, csrf_token=csrf,
                          created_at=now, expires_at=now + SESSION_LIFETIME))
    return token, csrf


def delete_session(db: Database, token: str) -> None:
    with db.session() as s:
        s.execute(delete(UserSession).where(UserSession.id == _token_id(token)))


def session_user(db: Database, token: str) -> CurrentUser | None:
    """The user of a live session token, or None."""
    if not token or len(token) > 128:
        return None
    with db.session() as s:
        sess = s.get(UserSession, _token_id(token))
        if sess is None:
            return None
        if aware(sess.expires_at) <= utcnow():  # type: ignore[operator]
            s.delete(sess)
            return None
        user = s.get(User, sess.user_id)
        if user is None:
            return None
        row = s.execute(select(Course.id, Course.code).join(Enrolment,
                        Enrolment.course_id == Course.id)
                        .where(Enrolment.user_id == user.id).order_by(Enrolment.id)).first()
        return CurrentUser(id=user.id, username=user.username, display_name=user.display_name,
                           role=user.role, course_id=row[0] if row else None,
                           course_code=row[1] if row else None, csrf_token=sess.csrf_token)


def csrf_ok(expected: str, cookie: str | None, header: str | None) -> bool:
    """Double submit: header == cookie == the session's token (constant-time compares)."""
    if not cookie or not header:
        return False
    return hmac.compare_digest(header, cookie) and hmac.compare_digest(header, expected)


class RateLimiter:
    """In-memory token buckets: ``per_minute`` tokens, refilled continuously.

    Parameters
    ----------
    per_minute : int
        Bucket size and refill per minute.
    max_keys : int
        Buckets kept; the oldest are dropped beyond this (bounded memory).
    """

    def __init__(self, per_minute: int, max_keys: int = 50_000):
        self.capacity = float(max(1, per_minute))
        self.rate = self.capacity / 60.0
        self.max_keys = max_keys
        self._buckets: dict[str, tuple[float, float]] = {}
        self._lock = threading.Lock()

    def hit(self, key: str, now: float | None = None) -> float:
        """Take one token for ``key``: 0.0 if allowed, else seconds until one is free."""
        now = time.monotonic() if now is None else now
        with self._lock:
            tokens, last = self._buckets.pop(key, (self.capacity, now))
            tokens = min(self.capacity, tokens + (now - last) * self.rate)
            if tokens >= 1.0:
                self._buckets[key] = (tokens - 1.0, now)
                wait = 0.0
            else:
                self._buckets[key] = (tokens, now)
                wait = (1.0 - tokens) / self.rate
            while len(self._buckets) > self.max_keys:
                self._buckets.pop(next(iter(self._buckets)))
            return wait

    def reset(self) -> None:
        with self._lock:
            self._buckets.clear()


def retry_after(wait: float) -> str:
    return str(max(1, math.ceil(wait)))


def created_iso(dt: datetime | None) -> str | None:
    dt = aware(dt)
    return dt.isoformat() if dt is not None else None
