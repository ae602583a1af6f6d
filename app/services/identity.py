"""Who may register, and passwords after registration (issue 14, item 6).

- **Registration modes** per course (``courses.registration``): ``roster`` — only the
  student ids an instructor uploaded (CSV: id, optional name; the default of new
  courses); ``approval`` — anyone, but the account stays ``pending`` (it cannot log in)
  until an instructor of the course approves it; ``open`` — anyone (the demo course
  ``DEMO`` of a fresh install only, by default). A refused registration answers the same
  for "not on the roster" and "already registered" (:data:`accounts.REGISTRATION_REFUSED`).
- **Password change**: with the current password; every session of the account ends and
  the browser that changed it gets a new one.
- **Instructor reset**: an instructor of the student's course sets a random temporary
  password (shown to the instructor once, valid :data:`TEMP_PASSWORD_LIFETIME`) and ends
  the student's sessions. Logging in with it gives no session: the login answers
  ``password_change_required`` and the student chooses a new password with the
  temporary one as the current password (:func:`change_password_with_login`).

Instructors act on their own courses only: another course answers 404 like a missing
one. ``instructor_id=None`` is the command line (an administrator): any course.
"""

from __future__ import annotations

import csv
import io
import re
import secrets
import unicodedata
from datetime import datetime, timedelta
from typing import Any

from sqlalchemy import delete, func, select, update
from sqlalchemy.orm import Session

from ..db import (
    REGISTRATION_MODES,
    Course,
    Database,
    Enrolment,
    RosterEntry,
    User,
    UserSession,
    utcnow,
)
from .accounts import (
    USERNAME_RE,
    AccountError,
    check_login,
    check_password,
    check_username,
    created_iso,
    display_name_problem,
    hash_password,
    normalize_username,
    verify_password,
)

TEMP_PASSWORD_LIFETIME = timedelta(days=3)
MAX_ROSTER_ROWS = 5000
# no 0/o, 1/l/i: read aloud or copied from a screen without mistakes; 16 of 31 letters
# are 79 bits
_TEMP_ALPHABET = "abcdefghjkmnpqrstuvwxyz23456789"
_HEADER_CELLS = frozenset({"student_id", "student id", "studentid", "id", "username",
                           "user", "login", "学籍番号", "学生番号", "番号"})


def _taught_course(s: Session, instructor_id: int | None, code: str) -> Course:
    """The course with join ``code`` if ``instructor_id`` teaches it, else 404."""
    course = s.scalar(select(Course).where(Course.code == code.strip().upper()))
    if course is not None and instructor_id is not None:
        teaches = s.scalar(select(Enrolment.id).where(
            Enrolment.user_id == instructor_id, Enrolment.course_id == course.id,
            Enrolment.role == "instructor"))
        if teaches is None:
            course = None
    if course is None:
        raise AccountError(404, "no such course" if instructor_id is None
                           else "no such course among yours", code="unknown_course")
    return course


def _student(s: Session, course: Course, student_id: str) -> User:
    """The student ``student_id`` enrolled in ``course``, else 404."""
    user = s.scalar(select(User).join(Enrolment, Enrolment.user_id == User.id).where(
        User.username == normalize_username(student_id), User.role == "student",
        Enrolment.course_id == course.id))
    if user is None:
        raise AccountError(404, "no such student in this course", code="unknown_student")
    return user


def taught_courses(db: Database, instructor_id: int) -> list[dict[str, Any]]:
    """The courses an instructor teaches: code, title, registration mode, pending count."""
    with db.session() as s:
        rows = s.execute(select(Course).join(Enrolment, Enrolment.course_id == Course.id)
                         .where(Enrolment.user_id == instructor_id,
                                Enrolment.role == "instructor").order_by(Course.code))
        out = []
        for (course,) in rows:
            pending = s.scalar(select(func.count()).select_from(User).join(
                Enrolment, Enrolment.user_id == User.id).where(
                    Enrolment.course_id == course.id, User.status == "pending"))
            out.append({"code": course.code, "title": course.title,
                        "registration": course.registration, "pending": pending})
        return out


def course_overview(db: Database, instructor_id: int | None, code: str) -> dict[str, Any]:
    """A course's registration mode, roster (with who registered) and students."""
    with db.session() as s:
        course = _taught_course(s, instructor_id, code)
        students = list(s.execute(
            select(User.username, User.display_name, User.status, User.password_expires_at,
                   User.created_at)
            .join(Enrolment, Enrolment.user_id == User.id)
            .where(Enrolment.course_id == course.id, Enrolment.role == "student")
            .order_by(User.username)))
        roster = list(s.execute(select(RosterEntry.student_id, RosterEntry.name)
                                .where(RosterEntry.course_id == course.id)
                                .order_by(RosterEntry.student_id)))
        # registered anywhere: an id on this roster taken by an account of another course
        # is just as unavailable
        taken = set(s.scalars(select(User.username).where(
            User.username.in_([r[0] for r in roster])))) if roster else set()
        listed = {r[0] for r in roster}
        return {
            "code": course.code, "title": course.title, "registration": course.registration,
            "modes": list(REGISTRATION_MODES),
            "roster": [{"student_id": sid, "name": name, "registered": sid in taken}
                       for sid, name in roster],
            "students": [{"student_id": u, "display_name": d, "status": st,
                          "temporary_password": exp is not None, "on_roster": u in listed,
                          "created_at": created_iso(c)}
                         for u, d, st, exp, c in students],
        }


def set_registration(db: Database, instructor_id: int | None, code: str, mode: str) -> str:
    """Set the course's registration mode; returns it. ``422`` for an unknown mode."""
    if mode not in REGISTRATION_MODES:
        raise AccountError(422, "registration mode must be one of "
                                + ", ".join(REGISTRATION_MODES), code="mode")
    with db.session() as s:
        course = _taught_course(s, instructor_id, code)
        course.registration = mode
        return mode


def _delimiter(text: str) -> str:
    first = next((line for line in text.splitlines() if line.strip()), "")
    for d in ("\t", ",", ";"):
        if d in first:
            return d
    return ","


def parse_roster(text: str) -> tuple[list[tuple[str, str]], list[dict[str, Any]]]:
    """The ``(student id, name)`` rows of a roster CSV and the refused rows.

    One student per line: the id, then optionally the name (comma, tab or semicolon
    separated; quoted cells as in CSV; a UTF-8 byte order mark and a header line such as
    ``student_id,name`` or ``学籍番号,氏名`` are skipped). Ids are normalised like logins
    (NFKC, lower case). Refused rows: ``{"line", "value", "reason"}`` with reason
    ``student_id`` (not a valid id), ``name`` (control/direction characters) or
    ``duplicate``.
    """
    text = text.lstrip("\ufeff")
    rows: list[tuple[str, str]] = []
    refused: list[dict[str, Any]] = []
    seen: set[str] = set()
    first = True
    reader = csv.reader(io.StringIO(text), delimiter=_delimiter(text))
    try:  # (line where the row ends, its cells): a quoted name may span lines
        lines = [(reader.line_num, cells) for cells in reader]
    except csv.Error as exc:
        raise AccountError(422, f"not a readable CSV: {exc}", code="roster_csv") from None
    for line, cells in lines:
        cells = [c.strip() for c in cells]
        if not any(cells):
            continue
        raw = cells[0]
        sid = normalize_username(raw)
        if first:
            first = False
            if raw.casefold() in _HEADER_CELLS or not USERNAME_RE.match(sid):
                continue  # a header line
        if not USERNAME_RE.match(sid):
            refused.append({"line": line, "value": raw[:64], "reason": "student_id"})
            continue
        name = re.sub(r" {2,}", " ", unicodedata.normalize("NFKC", " ".join(cells[1:2])))
        name = name.strip()[:128]
        # the instructor's own list: role words are theirs to use, hidden characters not
        if display_name_problem(name) == "control":
            refused.append({"line": line, "value": raw[:64], "reason": "name"})
            continue
        if sid in seen:
            refused.append({"line": line, "value": raw[:64], "reason": "duplicate"})
            continue
        seen.add(sid)
        rows.append((sid, name))
    if len(rows) > MAX_ROSTER_ROWS:
        raise AccountError(422, f"a roster has at most {MAX_ROSTER_ROWS} students",
                           code="roster_too_long")
    return rows, refused


def import_roster(db: Database, instructor_id: int | None, code: str, text: str,
                  replace: bool = False) -> dict[str, Any]:
    """Add the students of a roster CSV (:func:`parse_roster`) to the course's roster.

    A listed id gets the new name when one is given. ``replace``: ids not in the file are
    taken off the roster (their accounts, if any, stay). Returns the counts ``added``,
    ``updated``, ``removed``, ``total`` and the ``refused`` rows.
    """
    rows, refused = parse_roster(text)
    added = updated = removed = 0
    with db.session() as s:
        course = _taught_course(s, instructor_id, code)
        existing = {e.student_id: e for e in s.scalars(
            select(RosterEntry).where(RosterEntry.course_id == course.id))}
        for sid, name in rows:
            entry = existing.get(sid)
            if entry is None:
                s.add(RosterEntry(course_id=course.id, student_id=sid, name=name))
                added += 1
            elif name and entry.name != name:
                entry.name = name
                updated += 1
        if replace:
            keep = {sid for sid, _ in rows}
            gone = [sid for sid in existing if sid not in keep]
            if gone:
                s.execute(delete(RosterEntry).where(RosterEntry.course_id == course.id,
                                                    RosterEntry.student_id.in_(gone)))
            removed = len(gone)
        s.flush()
        total = s.scalar(select(func.count()).select_from(RosterEntry).where(
            RosterEntry.course_id == course.id))
    return {"added": added, "updated": updated, "removed": removed, "total": total,
            "refused": refused}


def remove_from_roster(db: Database, instructor_id: int | None, code: str,
                       student_id: str) -> None:
    """Take one id off the roster (404 if it is not on it); an account of it stays."""
    with db.session() as s:
        course = _taught_course(s, instructor_id, code)
        n = s.execute(delete(RosterEntry).where(
            RosterEntry.course_id == course.id,
            RosterEntry.student_id == normalize_username(student_id))).rowcount
        if not n:
            raise AccountError(404, "not on the roster", code="unknown_student")


def approve(db: Database, instructor_id: int | None, code: str, student_id: str) -> None:
    """Approve a pending registration (an active account: nothing changes)."""
    with db.session() as s:
        user = _student(s, _taught_course(s, instructor_id, code), student_id)
        user.status = "active"


def reject(db: Database, instructor_id: int | None, code: str, student_id: str) -> None:
    """Delete a pending registration (the id may register again); ``409`` if approved."""
    with db.session() as s:
        user = _student(s, _taught_course(s, instructor_id, code), student_id)
        if user.status != "pending":
            raise AccountError(409, "only a pending registration can be rejected",
                               code="not_pending")
        s.delete(user)


def temporary_password() -> str:
    """16 random letters/digits of an unambiguous alphabet, in groups of 4."""
    return "-".join("".join(secrets.choice(_TEMP_ALPHABET) for _ in range(4))
                    for _ in range(4))


def reset_password(db: Database, instructor_id: int | None, code: str,
                   student_id: str) -> tuple[str, datetime]:
    """Give a student of the course a temporary password; returns it and its expiry.

    The student's sessions end; the old password stops working at once.
    """
    with db.session() as s:  # 404 before any hashing
        _student(s, _taught_course(s, instructor_id, code), student_id)
    temp = temporary_password()
    pw_hash = hash_password(temp)
    expires = utcnow() + TEMP_PASSWORD_LIFETIME
    with db.session() as s:
        user = _student(s, _taught_course(s, instructor_id, code), student_id)
        user.password_hash = pw_hash
        user.password_expires_at = expires
        s.execute(delete(UserSession).where(UserSession.user_id == user.id))
    return temp, expires


def _store_new_password(db: Database, user_id: int, old_hash: str, new_hash: str) -> None:
    with db.session() as s:
        changed = s.execute(update(User).where(User.id == user_id,
                                               User.password_hash == old_hash)
                            .values(password_hash=new_hash, password_expires_at=None)).rowcount
        if not changed:  # changed or reset by another request meanwhile
            raise AccountError(409, "the password was changed meanwhile; log in again",
                               code="conflict")
        s.execute(delete(UserSession).where(UserSession.user_id == user_id))


def _refuse_reuse(current: str, new: str) -> None:
    if new == current:
        raise AccountError(422, "the new password must differ from the current one",
                           code="password_rule", extra={"rule": "reuse"})


def change_password(db: Database, user_id: int, current: str, new: str) -> None:
    """Change a logged-in user's password; every session of the user ends.

    The new password's rules come first (no hash for a weak one), then the current
    password is checked (``403`` code ``wrong_password``).
    """
    with db.session() as s:
        user = s.get(User, user_id)
        if user is None:
            raise AccountError(401, "not logged in")
        username, old_hash = user.username, user.password_hash
    check_password(new, username)
    _refuse_reuse(current, new)
    if not verify_password(old_hash, current):
        raise AccountError(403, "the current password is wrong", code="wrong_password")
    _store_new_password(db, user_id, old_hash, hash_password(new))


def change_password_with_login(db: Database, name: str, current: str, new: str) -> int:
    """Change a password by student id / user name and current password, without a
    session (a temporary password must be changed this way); returns the user id.

    ``401`` wrong name or password (like a login), ``403`` ``approval_pending``.
    """
    username = check_username(name)
    check_password(new, username)
    _refuse_reuse(current, new)
    login = check_login(db, username, current)
    if login is None:
        raise AccountError(401, "wrong student id / username or password",
                           code="wrong_credentials")
    if login.state == "pending":
        raise AccountError(403, "this registration is waiting for an instructor's approval",
                           code="approval_pending")
    with db.session() as s:  # after check_login: it may have rehashed the password
        old_hash = s.scalar(select(User.password_hash).where(User.id == login.user_id))
    _store_new_password(db, login.user_id, old_hash or "", hash_password(new))
    return login.user_id
