"""Accounts: users, courses, enrolments, sessions, password hashing and rate limits.

Passwords are hashed with argon2id (``argon2-cffi``; parameters of its current default
profile, rehashed on login when they change), at most two at once
(:data:`app.services.passwords.GATE`), and only after the cheap checks; the password rules
are :mod:`app.services.passwords`. Who may register depends on the course's registration
mode (roster, approval, open; :mod:`app.services.identity` administers rosters, approvals
and password resets). Session cookies carry a random token; the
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
from sqlalchemy import delete, select, update
from sqlalchemy.exc import IntegrityError
from sqlalchemy.orm import Session

from ..db import Course, Database, Enrolment, RosterEntry, User, UserSession, aware, utcnow
from . import passwords
from .passwords import HashBusyError, PasswordRuleError

DEMO_CODE = "DEMO"
SESSION_LIFETIME = timedelta(days=7)
USERNAME_RE = re.compile(r"^[a-z0-9][a-z0-9._@-]{0,63}$")
MIN_PASSWORD = passwords.MIN_PASSWORD
MAX_PASSWORD = passwords.MAX_PASSWORD

_hasher = PasswordHasher()
_DUMMY_HASH = _hasher.hash("timing equaliser for unknown users")

# One answer for "not on the roster" and "already registered" (and, in an open course, a
# taken id): a different one would tell anyone which student ids exist. The real student
# learns what to do from it.
REGISTRATION_REFUSED = ("this student id cannot be registered in this course. If it is "
                        "yours, ask your instructor: it may be missing from the course "
                        "roster, or it is registered already (then log in, or ask for a "
                        "password reset)")


class AccountError(Exception):
    """A refused account operation; ``status`` is the HTTP status to answer.

    ``code`` names the reason for clients (``"registration_refused"``, ``"password_rule"``
    …); ``extra`` are more fields of the error body (``{"rule": "length"}``), ``headers``
    headers of the answer (``Retry-After``).
    """

    def __init__(self, status: int, message: str, code: str = "",
                 extra: dict[str, object] | None = None,
                 headers: dict[str, str] | None = None):
        super().__init__(message)
        self.status = status
        self.message = message
        self.code = code
        self.extra = extra or {}
        self.headers = headers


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
    # the courses this user teaches (instructor enrolments): the only ones whose students,
    # attempts and policies an instructor may see or change (issue 14, item 7)
    instructor_course_ids: tuple[int, ...] = ()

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
        raise AccountError(422, "student id / username: 1–64 letters, digits or . _ @ -",
                           code="student_id")
    return n


# words that make a display name look like a role; the UI shows the role separately, and a
# student called "sensei (instructor)" must not be mistaken for one. Latin words as whole
# words (and, when long, inside a word: "MrTeacher"), Japanese ones anywhere.
_ROLE_WORDS = frozenset({"instructor", "instructors", "teacher", "teachers", "admin",
                         "administrator", "sysadmin", "superuser", "root", "sensei",
                         "professor", "prof", "lecturer", "staff", "moderator", "tutor",
                         "faculty", "official", "assistant", "ta", "tas"})
_ROLE_WORDS_INSIDE = ("instructor", "teacher", "administrator", "sensei", "professor",
                      "lecturer", "moderator", "superuser", "sysadmin")
_ROLE_WORDS_JA = ("先生", "せんせい", "センセイ", "教員", "講師", "教授", "助教", "教師",
                  "教官", "管理者", "管理人", "運営", "事務局", "職員", "スタッフ", "担任",
                  "ティーチングアシスタント", "ティーエー", "アドミン")
# control, format (bidi overrides, zero-width), private-use, unassigned, line separators
_BAD_CATEGORIES = frozenset({"Cc", "Cf", "Co", "Cs", "Cn", "Zl", "Zp"})


def display_name_problem(name: str) -> str | None:
    """Why ``name`` (NFKC-normalised) may not be a student's display name, or None."""
    if any(unicodedata.category(ch) in _BAD_CATEGORIES for ch in name):
        return "control"
    if re.search(r"[\u0300-\u036f\u0483-\u0489\u20d0-\u20ff]{3,}", name):
        return "control"  # stacked combining marks ("zalgo") drawn over other text
    folded = name.casefold()
    words = re.findall(r"[^\W\d_]+", folded)
    # "TA" in capitals only: "Ta" is also a family name
    if any(w in _ROLE_WORDS for w in words if w not in ("ta", "tas")) or \
            re.search(r"(?<![A-Za-z])TAs?(?![A-Za-z])", name):
        return "role"
    letters = "".join(words)
    if any(w in letters for w in _ROLE_WORDS_INSIDE) or \
            any(w.startswith("admin") or w.endswith("admin") for w in words):
        return "role"
    if any(w in name for w in _ROLE_WORDS_JA):
        return "role"
    return None


def check_display_name(name: str) -> str:
    """The NFKC-normalised display name (spaces collapsed, at most 128 characters), or
    :class:`AccountError` 422 (code ``display_name``) if it could imitate a role or hides
    control/bidi characters; ``""`` for an empty one."""
    n = re.sub(r" {2,}", " ", unicodedata.normalize("NFKC", name).strip())[:128]
    why = display_name_problem(n)
    if why == "role":
        raise AccountError(422, "display name (or, without one, the student id) must not "
                                "look like a role (instructor, teacher, admin, TA, 先生 …): "
                                "the page shows roles by itself", code="display_name",
                           extra={"reason": why})
    if why:
        raise AccountError(422, "display name must not contain control or direction "
                                "characters", code="display_name", extra={"reason": why})
    return n


def check_password(password: str, user_id: str = "") -> None:
    """:class:`AccountError` 422 (code ``password_rule``, ``rule``: which one) unless
    ``password`` meets the rules of :mod:`app.services.passwords`."""
    try:
        passwords.check_password(password, user_id)
    except PasswordRuleError as exc:
        raise AccountError(422, str(exc), code="password_rule",
                           extra={"rule": exc.rule}) from None


def _busy() -> AccountError:
    return AccountError(503, "the server is busy checking passwords; try again in a moment",
                        code="busy", headers={"Retry-After": "2"})


def hash_password(password: str) -> str:
    """The argon2id hash, computed in the bounded pool (:class:`AccountError` 503 if full)."""
    try:
        return passwords.GATE.run(_hasher.hash, password)
    except HashBusyError:
        raise _busy() from None


def verify_password(pw_hash: str, password: str) -> bool:
    """Whether ``password`` matches ``pw_hash``, in the bounded pool (503 if full)."""
    def verify() -> bool:
        try:
            return _hasher.verify(pw_hash, password)
        except (VerifyMismatchError, VerificationError, InvalidHashError):
            return False

    try:
        return passwords.GATE.run(verify)
    except HashBusyError:
        raise _busy() from None


def _token_id(token: str) -> str:
    return hashlib.sha256(token.encode()).hexdigest()


def ensure_course(db: Database, code: str, title: str = "") -> int:
    """The course with join ``code`` (created if missing); returns its id."""
    code = code.strip().upper()
    with db.session() as s:
        course = s.scalar(select(Course).where(Course.code == code))
        if course is None:
            # new courses admit their roster only; the demo course anyone (it is a demo)
            course = Course(code=code, title=title or code,
                            registration="open" if code == DEMO_CODE else "roster")
            s.add(course)
            s.flush()
        return course.id


def ensure_demo_course(db: Database) -> int:
    """The demo course ``DEMO`` of a fresh install."""
    return ensure_course(db, DEMO_CODE, "Control Lab demo course / デモコース")


@dataclass(frozen=True)
class Registration:
    """A new student: ``pending`` until an instructor approves (mode ``"approval"``)."""

    user_id: int
    pending: bool


def _registrable(s: Session, course: Course, username: str) -> str | None:
    """The roster's name of ``username`` ("" without one) if it may register in
    ``course`` now, else :class:`AccountError` 403 (the same for every reason)."""
    name = ""
    if course.registration == "roster":
        entry = s.scalar(select(RosterEntry).where(RosterEntry.course_id == course.id,
                                                   RosterEntry.student_id == username))
        if entry is None:
            raise AccountError(403, REGISTRATION_REFUSED, code="registration_refused")
        name = entry.name
    if s.scalar(select(User.id).where(User.username == username)) is not None:
        raise AccountError(403, REGISTRATION_REFUSED, code="registration_refused")
    return name


def enrol_student(db: Database, course_code: str, student_id: str, password: str,
                  display_name: str = "") -> Registration:
    """Create a student enrolled in the course with join code ``course_code``.

    Everything cheap comes first — the id's form, the course, the display name, the
    password rules, then whether the id may register (roster, taken) — and only then the
    password is hashed (in the bounded pool). A name on the roster wins over the one given.

    Raises
    ------
    AccountError
        ``422`` bad id / display name / password (code ``student_id``, ``display_name``,
        ``password_rule``); ``400`` unknown course code; ``403`` the id may not register
        here (``registration_refused``: not on the roster and taken answer alike);
        ``503`` too many hashes at once.
    """
    username = check_username(student_id)
    name = check_display_name(display_name)
    check_password(password, username)
    code = course_code.strip().upper()
    with db.session() as s:
        course = s.scalar(select(Course).where(Course.code == code))
        if course is None:
            raise AccountError(400, "unknown course code", code="unknown_course")
        roster_name = _registrable(s, course, username)
    if not (roster_name or name):  # the id itself is the name shown: no role in it either
        check_display_name(username)
    name = roster_name or name or username
    pw_hash = hash_password(password)
    try:
        with db.session() as s:
            course = s.scalar(select(Course).where(Course.code == code))
            if course is None:
                raise AccountError(400, "unknown course code", code="unknown_course")
            _registrable(s, course, username)  # again: a roster edit or a twin meanwhile
            pending = course.registration == "approval"
            user = User(username=username, display_name=name, role="student",
                        password_hash=pw_hash, status="pending" if pending else "active")
            s.add(user)
            s.flush()
            s.add(Enrolment(user_id=user.id, course_id=course.id, role="student"))
            return Registration(user.id, pending)
    except IntegrityError:  # the same id registered by a parallel request
        raise AccountError(403, REGISTRATION_REFUSED, code="registration_refused") from None


def register_student(db: Database, course_code: str, student_id: str, password: str,
                     display_name: str = "") -> int:
    """:func:`enrol_student`, returning the user id."""
    return enrol_student(db, course_code, student_id, password, display_name).user_id


def create_instructor(db: Database, username: str, password: str, course_code: str = DEMO_CODE,
                      display_name: str = "") -> int:
    """Create an instructor (or reset an existing instructor's password) in a course.

    Returns the user id. Refuses to turn an existing student into an instructor.
    """
    name = check_username(username)
    check_password(password, name)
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
            user.password_expires_at = None  # an instructor's own password, not a temporary
            s.execute(delete(UserSession).where(UserSession.user_id == user.id))
        exists = s.scalar(select(Enrolment.id).where(Enrolment.user_id == user.id,
                                                     Enrolment.course_id == course_id))
        if exists is None:
            s.add(Enrolment(user_id=user.id, course_id=course_id, role="instructor"))
        return user.id


@dataclass(frozen=True)
class Login:
    """A right password: ``state`` ``"active"`` (may log in), ``"pending"`` (waiting for
    approval) or ``"change_password"`` (a temporary password: must be changed first)."""

    user_id: int
    state: str


def check_login(db: Database, username: str, password: str) -> Login | None:
    """The account if ``password`` is right, else None (the same work for unknown users,
    and for an expired temporary password). No transaction is open while hashing.

    Raises
    ------
    AccountError
        ``503`` when too many hashes are running and waiting.
    """
    name = normalize_username(username)
    with db.session() as s:
        row = s.execute(select(User.id, User.password_hash, User.status,
                               User.password_expires_at).where(User.username == name)).first()
    if row is None:
        verify_password(_DUMMY_HASH, password)
        return None
    uid, pw_hash, status, expires = row
    if not verify_password(pw_hash, password):
        return None
    if expires is not None and aware(expires) <= utcnow():  # type: ignore[operator]
        return None
    if _hasher.check_needs_rehash(pw_hash):
        new_hash = hash_password(password)
        with db.session() as s:
            s.execute(update(User).where(User.id == uid, User.password_hash == pw_hash)
                      .values(password_hash=new_hash))
    if status == "pending":
        return Login(uid, "pending")
    return Login(uid, "change_password" if expires is not None else "active")


def authenticate(db: Database, username: str, password: str) -> int | None:
    """The user id if the password is right and the account may log in now, else None."""
    login = check_login(db, username, password)
    return login.user_id if login is not None and login.state == "active" else None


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
        teaches = tuple(s.scalars(select(Enrolment.course_id).where(
            Enrolment.user_id == user.id, Enrolment.role == "instructor")
            .order_by(Enrolment.course_id))) if user.role == "instructor" else ()
        return CurrentUser(id=user.id, username=user.username, display_name=user.display_name,
                           role=user.role, course_id=row[0] if row else None,
                           course_code=row[1] if row else None, csrf_token=sess.csrf_token,
                           instructor_course_ids=teaches)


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
