"""The account service's rules, on both database backends: courses, instructors and their
sessions and enrolments, session tokens, the login rate limiter and its Retry-After.

``test_auth.py`` drives the same code through HTTP; these tests pin what the HTTP tests
cannot see (which rows a re-run of ``create-instructor`` touches, a token's strength, the
limiter's clock) — found by the mutation survey (bench/mutation.py, target ``accounts``).
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from datetime import UTC, datetime
from pathlib import Path

import pytest
from sqlalchemy import select

from app.db import Course, Database, Enrolment, User, UserSession
from app.services import accounts, identity
from app.services.accounts import AccountError, RateLimiter, retry_after

PASSWORD = "a good long password"


@pytest.fixture()
def db(tmp_path: Path, database_url: str | None) -> Iterator[Database]:
    """A migrated database of its own per test (SQLite file, or the module's PostgreSQL
    database emptied first)."""
    database = Database(database_url or f"sqlite:///{tmp_path / 'accounts.sqlite'}")
    database.migrate()
    if database_url:
        with database.session() as s:
            for table in (UserSession, Enrolment, User, Course):
                s.query(table).delete()
    yield database
    database.engine.dispose()


def _rows(db: Database, model, **where) -> list:
    with db.session() as s:
        q = select(model)
        for k, v in where.items():
            q = q.where(getattr(model, k) == v)
        return list(s.scalars(q))


def test_a_course_is_titled_by_its_code_unless_given_a_title(db: Database) -> None:
    cid = accounts.ensure_course(db, " lab1 ")
    (course,) = _rows(db, Course, id=cid)
    assert course.code == "LAB1" and course.title == "LAB1"
    cid2 = accounts.ensure_course(db, "lab2", "制御工学実験")
    assert _rows(db, Course, id=cid2)[0].title == "制御工学実験"
    assert accounts.ensure_course(db, "LAB1", "ignored") == cid  # existing: unchanged
    assert _rows(db, Course, id=cid)[0].title == "LAB1"


def test_an_instructor_is_named_by_the_display_name_or_the_username(db: Database) -> None:
    uid = accounts.create_instructor(db, "sensei1", PASSWORD)
    assert _rows(db, User, id=uid)[0].display_name == "sensei1"
    uid2 = accounts.create_instructor(db, "sensei2", PASSWORD, display_name="山田 先生")
    assert _rows(db, User, id=uid2)[0].display_name == "山田 先生"


def test_creating_an_instructor_again_resets_only_their_own_sessions(db: Database) -> None:
    a = accounts.create_instructor(db, "sensei1", PASSWORD)
    b = accounts.create_instructor(db, "sensei2", PASSWORD)
    token_a, _ = accounts.create_session(db, a)
    token_b, _ = accounts.create_session(db, b)
    again = accounts.create_instructor(db, "sensei1", "another long password")
    assert again == a
    assert accounts.session_user(db, token_a) is None  # the new password logs them out
    assert accounts.session_user(db, token_b) is not None  # nobody else
    assert accounts.authenticate(db, "sensei1", "another long password") == a
    assert accounts.authenticate(db, "sensei1", PASSWORD) is None


def test_an_instructor_is_enrolled_once_in_each_course(db: Database) -> None:
    a = accounts.create_instructor(db, "sensei1", PASSWORD, course_code="LAB1")
    b = accounts.create_instructor(db, "sensei2", PASSWORD, course_code="LAB1")
    accounts.create_instructor(db, "sensei1", PASSWORD, course_code="LAB1")  # again: no dup
    lab1 = accounts.ensure_course(db, "LAB1")
    assert [(e.user_id, e.role) for e in _rows(db, Enrolment, user_id=a)] == [(a, "instructor")]
    # the second instructor of the course has their own enrolment
    assert [e.course_id for e in _rows(db, Enrolment, user_id=b)] == [lab1]
    # another course: a second enrolment of the same instructor
    accounts.create_instructor(db, "sensei1", PASSWORD, course_code="LAB2")
    lab2 = accounts.ensure_course(db, "LAB2")
    assert sorted(e.course_id for e in _rows(db, Enrolment, user_id=a)) == sorted([lab1, lab2])


def test_a_student_is_not_turned_into_an_instructor(db: Database) -> None:
    accounts.ensure_demo_course(db)
    accounts.register_student(db, accounts.DEMO_CODE, "24p0001", PASSWORD)
    with pytest.raises(AccountError) as err:
        accounts.create_instructor(db, "24p0001", PASSWORD)
    assert err.value.status == 409
    assert _rows(db, User, username="24p0001")[0].role == "student"


def test_session_tokens_carry_256_bits() -> None:
    # token_urlsafe(32): 32 random bytes, 43 URL-safe characters; the CSRF token too
    db = Database("sqlite://")
    db.migrate()
    uid = accounts.create_instructor(db, "sensei1", PASSWORD)
    for _ in range(3):
        token, csrf = accounts.create_session(db, uid)
        assert len(token) == 43 and len(csrf) == 43
        assert token != csrf


def test_rate_limiter_bucket_and_refill_clock() -> None:
    lim = RateLimiter(per_minute=6)  # one token per 10 s
    assert lim.capacity == 6.0 and lim.rate == pytest.approx(0.1)
    assert lim.max_keys == 50_000
    for _ in range(6):
        assert lim.hit("ip", now=0.0) == 0.0
    # empty: the next token is a whole refill period away
    assert lim.hit("ip", now=0.0) == pytest.approx(10.0)
    # 4 s later, 0.4 of a token is back: 6 s to go
    assert lim.hit("ip", now=4.0) == pytest.approx(6.0)
    assert lim.hit("ip", now=10.0) == 0.0
    # a limit below one per minute still allows one
    lone = RateLimiter(per_minute=0)
    assert lone.capacity == 1.0
    assert lone.hit("k", now=0.0) == 0.0 and lone.hit("k", now=0.0) == pytest.approx(60.0)


def test_rate_limiter_keeps_at_most_max_keys_buckets() -> None:
    lim = RateLimiter(per_minute=1, max_keys=3)
    for k in "abc":
        lim.hit(k, now=0.0)
    assert len(lim._buckets) == 3  # exactly max_keys: none dropped
    lim.hit("d", now=0.0)
    assert list(lim._buckets) == ["b", "c", "d"]  # the oldest went
    assert lim.hit("a", now=0.0) == 0.0  # a dropped key starts with a full bucket


def test_retry_after_rounds_up_to_whole_seconds_at_least_one() -> None:
    assert retry_after(0.0) == "1"
    assert retry_after(0.2) == "1"
    assert retry_after(1.0) == "1"
    assert retry_after(1.01) == "2"
    assert retry_after(9.5) == "10"
    assert retry_after(59.99) == str(math.ceil(59.99))


def test_created_iso_is_timezone_aware_or_none() -> None:
    assert accounts.created_iso(None) is None
    naive = datetime(2026, 12, 15, 9, 30)  # SQLite hands back naive UTC
    assert accounts.created_iso(naive) == "2026-12-15T09:30:00+00:00"
    assert accounts.created_iso(datetime(2026, 1, 2, 3, 4, tzinfo=UTC)).endswith("+00:00")


def test_a_password_may_have_exactly_the_shortest_and_the_longest_length() -> None:
    # no pattern: every length cut from the same unpredictable text
    text = "Kx7 rmq Tz2 vbw Lp9 " * 13
    accounts.check_password(text[:accounts.MIN_PASSWORD])
    accounts.check_password(text[:accounts.MAX_PASSWORD])
    for n in (accounts.MIN_PASSWORD - 1, accounts.MAX_PASSWORD + 1):
        with pytest.raises(AccountError) as err:
            accounts.check_password(text[:n])
        assert err.value.status == 422 and "12–256" in str(err.value)
        assert err.value.extra == {"rule": "length"}


def test_a_student_is_named_by_the_display_name_cut_to_128_or_by_the_student_id(
        db: Database) -> None:
    accounts.ensure_course(db, "LAB1")
    identity.set_registration(db, None, "LAB1", "open")  # new courses: roster only
    uid = accounts.register_student(db, "lab1", "s001", PASSWORD, "  ")
    assert _rows(db, User, id=uid)[0].display_name == "s001"
    uid2 = accounts.register_student(db, "lab1", "s002", PASSWORD, " " + "名" * 200)
    assert _rows(db, User, id=uid2)[0].display_name == "名" * 128
