"""Browser test of the exercise pages: real server, Debian Chromium, Playwright (sync API).

A student registers in the course DEMO, opens ex7.4 (observer gain K = [2ω_n, 2ω_n²]),
sees the live preview of a wrong answer rendered by KaTeX, submits it (incorrect, with
feedback), then the right one (correct); the attempts list shows both. An instructor, made
with ``python -m app.cli create-instructor`` before the server starts, logs in in a new
context, sees the student's best score in the gradebook and downloads ``attempts.csv``.
Saves ``tests/artifacts/exercise_ex7_4.png`` and ``tests/artifacts/gradebook.png``.

The module starts its own server (the shared ``server`` fixture does not expose its data
dir, and the instructor must be created in that database).
"""

from __future__ import annotations

import csv
import io
import re
import subprocess
import sys
from itertools import count

import pytest
from browser_support import (
    ARTIFACTS,
    BROWSER_MARKS,
    RESULT_TIMEOUT,
    ROOT,
    VIEWPORT,
    running_server,
)

pytestmark = BROWSER_MARKS

INSTRUCTOR = "sensei"
INSTRUCTOR_PW = "instructor pass 1"
STUDENT_PW = "student pass 1"
WRONG = "[omega_n; omega_n^2]"
RIGHT = "[2wn, 2wn^2]"
_ids = count(1)


@pytest.fixture(scope="module")
def ex_server(tmp_path_factory):
    """Base URL of ``python -m app`` on a data dir that already holds an instructor."""
    data = tmp_path_factory.mktemp("exercise_data")
    pw = data / "instructor.txt"
    pw.write_text(INSTRUCTOR_PW + "\n", encoding="utf-8")
    subprocess.run([sys.executable, "-m", "app.cli", "--data-dir", str(data), "create-instructor",
                    "--username", INSTRUCTOR, "--password-file", str(pw)],
                   cwd=ROOT, check=True, capture_output=True, timeout=120)
    with running_server(data) as base:
        yield base


def _new_page(browser):
    context = browser.new_context(viewport=VIEWPORT, locale="ja-JP", accept_downloads=True)
    pg = context.new_page()
    pg.js_errors = []
    pg.on("console", lambda m: pg.js_errors.append(f"console.{m.type}: {m.text}")
          if m.type == "error" else None)
    pg.on("pageerror", lambda e: pg.js_errors.append(f"pageerror: {e}"))
    return pg


def _register(pg, base: str, student_id: str) -> None:
    pg.goto(f"{base}/login.html")
    form = pg.locator("[data-testid=register-form]")
    form.locator("[data-testid=register-course]").fill("DEMO")
    form.locator("[data-testid=register-id]").fill(student_id)
    form.locator("[data-testid=register-password]").fill(STUDENT_PW)
    form.locator("[data-testid=register-password2]").fill(STUDENT_PW)
    form.locator("[data-testid=register-submit]").click()
    pg.wait_for_url("**/exercises.html")


def _type_answer(pg, part: str, text: str) -> None:
    box = pg.locator(f"[data-testid=answer-{part}]")
    box.fill(text)
    pg.wait_for_selector(f"[data-testid=preview-{part}][data-state=ok] .katex",
                         timeout=RESULT_TIMEOUT)


def _submit(pg, part: str, previous: int) -> str:
    pg.click("[data-testid=submit]")
    pg.wait_for_function(
        "(n) => document.querySelectorAll('[data-testid=attempts] tbody tr').length > n",
        arg=previous, timeout=RESULT_TIMEOUT)
    return pg.get_attribute(f"[data-testid=verdict-{part}]", "data-verdict")


def test_login_errors(ex_server, page):
    sid = f"24e{next(_ids):04d}"
    _register(page, ex_server, sid)
    assert sid in page.inner_text("[data-testid=whoami]")
    assert "学生" in page.inner_text("[data-testid=role]")
    # the list: chapters with their names, ex7.4 with its part count and no score yet
    assert "第7章" in page.inner_text("[data-testid=chapter-7] h2")
    link = page.locator("[data-testid=exercise-link-ex7\\.4]")
    assert "7.4" in link.inner_text() and link.locator(".katex").count() >= 1
    assert page.inner_text("[data-testid=best-ex7\\.4]").startswith("—")
    page.click("[data-testid=logout]")
    page.wait_for_url("**/login.html")
    # the same id again: refused, as an id missing from a roster would be ("ask your
    # instructor"), and the text says what to do if it is already yours
    form = page.locator("[data-testid=register-form]")
    form.locator("[data-testid=register-id]").fill(sid)
    form.locator("[data-testid=register-password]").fill(STUDENT_PW)
    form.locator("[data-testid=register-password2]").fill(STUDENT_PW)
    form.locator("[data-testid=register-submit]").click()
    err = page.locator("[data-testid=register-error]")
    err.wait_for(state="visible")
    assert "登録されています" in err.inner_text()
    # wrong password: 401, said plainly
    login = page.locator("[data-testid=login-form]")
    login.locator("[data-testid=login-name]").fill(sid)
    login.locator("[data-testid=login-password]").fill("not the password")
    login.locator("[data-testid=login-submit]").click()
    lerr = page.locator("[data-testid=login-error]")
    lerr.wait_for(state="visible")
    assert "パスワードが違います" in lerr.inner_text()
    # a 429 shows the Retry-After wait
    page.route("**/api/auth/login", lambda route: route.fulfill(
        status=429, headers={"Retry-After": "42"}, content_type="application/json",
        body='{"detail": "too many requests; try again later"}'))
    login.locator("[data-testid=login-submit]").click()
    page.wait_for_function(
        "() => document.querySelector('[data-testid=login-error]').innerText.includes('42')")
    page.unroute("**/api/auth/login")
    login.locator("[data-testid=login-password]").fill(STUDENT_PW)
    login.locator("[data-testid=login-submit]").click()
    page.wait_for_url("**/exercises.html")
    # the refused requests (403, 401, 429) are logged by Chromium; nothing else may be
    assert [e for e in page.js_errors if "Failed to load resource" not in e] == []


def test_ex7_4_and_gradebook(ex_server, page, browser):
    sid = f"24t{next(_ids):04d}"
    _register(page, ex_server, sid)
    page.click("[data-testid=exercise-link-ex7\\.4]")
    page.wait_for_url("**/exercise.html?id=ex7.4")
    page.wait_for_selector("[data-testid=answer-1]")
    # the statement and the prompt are rendered by KaTeX (no raw $…$ left)
    statement = page.locator("[data-testid=statement]")
    assert statement.locator(".katex").count() >= 2
    assert "$" not in statement.inner_text() and "固有値" in statement.inner_text()
    assert page.locator("[data-testid=prompt-1] .katex").count() >= 1

    # a parse error: message and a caret under the position
    page.fill("[data-testid=answer-1]", "[omega_n; omega_n^")
    page.wait_for_selector("[data-testid=preview-1][data-state=error] [data-testid=caret]",
                           timeout=RESULT_TIMEOUT)
    assert "途中で終わ" in page.inner_text("[data-testid=preview-1]")

    # a reading that is a choice is said under the preview, in Japanese (issue 18)
    _type_answer(page, "1", "[1/2wn; wn]")
    notes = page.locator("[data-testid=preview-1] [data-testid=preview-notes]")
    assert "と読みます" in notes.inner_text() and "read as" not in notes.inner_text()

    # wrong answer: the preview renders the column vector, submit → incorrect + feedback
    _type_answer(page, "1", WRONG)
    assert page.locator("[data-testid=preview-1] .katex .mtable").count() == 1  # a matrix
    assert _submit(page, "1", 0) == "incorrect"
    assert "不正解" in page.inner_text("[data-testid=verdict-1]")
    assert page.inner_text("[data-testid=feedback-1]").strip()
    assert page.inner_text("[data-testid=score-1]").startswith("0 /")

    # right answer (row vector, short-hand wn): correct
    _type_answer(page, "1", RIGHT)
    assert _submit(page, "1", 1) == "correct"
    assert "正解" in page.inner_text("[data-testid=verdict-1]")
    assert "正解です" in page.inner_text("[data-testid=feedback-1]")
    rows = page.locator("[data-testid=attempts] tbody tr")
    assert rows.count() == 2
    assert rows.nth(0).get_attribute("data-verdict") == "correct"  # newest first
    assert rows.nth(1).get_attribute("data-verdict") == "incorrect"
    assert page.inner_text("[data-testid=best]").count("1 / 1") == 1

    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    page.locator("[data-testid=answer-1]").blur()
    page.mouse.move(0, 0)
    page.screenshot(path=str(ARTIFACTS / "exercise_ex7_4.png"), full_page=True)

    # English: feedback and badges follow the toggle
    page.click("[data-testid=lang-toggle]")
    assert page.inner_text("[data-testid=verdict-1]").strip() == "correct"
    assert "correct" in page.inner_text("[data-testid=feedback-1]")
    page.click("[data-testid=lang-toggle]")
    assert page.js_errors == []

    # the instructor, in a new context
    prof = _new_page(browser)
    try:
        prof.goto(f"{ex_server}/gradebook.html")
        prof.wait_for_url("**/login.html?next=*")
        login = prof.locator("[data-testid=login-form]")
        login.locator("[data-testid=login-name]").fill(INSTRUCTOR)
        login.locator("[data-testid=login-password]").fill(INSTRUCTOR_PW)
        login.locator("[data-testid=login-submit]").click()
        prof.wait_for_url("**/gradebook.html")
        assert "教員" in prof.inner_text("[data-testid=role]")
        cell = prof.locator(f"[data-testid=gb-cell-{sid}-ex7\\.4]")
        cell.wait_for(timeout=RESULT_TIMEOUT)
        assert cell.inner_text().strip() == "1"
        assert prof.locator("[data-testid=gradebook-table]").is_visible()
        # stats of ex7.4: two answers, one wrong canonical form
        prof.wait_for_selector("[data-testid=stats-table]", timeout=RESULT_TIMEOUT)
        stats = prof.inner_text("[data-testid=stats-1]")
        assert "omega_n" in stats
        assert prof.get_attribute("[data-testid=export-attempts]", "href") == "/api/attempts.csv"
        with prof.expect_download() as dl_info:
            prof.click("[data-testid=export-attempts]")
        text = open(dl_info.value.path(), encoding="utf-8").read()
        mine = [r for r in csv.DictReader(io.StringIO(text))
                if r["student_id"] == sid and r["exercise"] == "ex7.4"]
        assert [r["raw_input"] for r in mine] == [WRONG, RIGHT]
        assert [r["verdict"] for r in mine] == ["incorrect", "correct"]
        book = prof.request.get(f"{ex_server}/api/gradebook.csv")
        assert book.ok and sid in book.text()
        prof.mouse.move(0, 0)
        prof.screenshot(path=str(ARTIFACTS / "gradebook.png"))
        assert prof.js_errors == []
    finally:
        prof.context.close()


def _instructor_page(browser, base: str):
    prof = _new_page(browser)
    prof.goto(f"{base}/gradebook.html")
    prof.wait_for_url("**/login.html?next=*")
    login = prof.locator("[data-testid=login-form]")
    login.locator("[data-testid=login-name]").fill(INSTRUCTOR)
    login.locator("[data-testid=login-password]").fill(INSTRUCTOR_PW)
    login.locator("[data-testid=login-submit]").click()
    prof.wait_for_url("**/gradebook.html")
    return prof


def test_password_change_and_instructor_reset(ex_server, page, browser):
    """The student changes the password from the name in the top bar; the instructor
    issues a temporary password in the gradebook's registration block; the student's
    login with it asks for a new password and then lands on the exercises."""
    sid = f"24r{next(_ids):04d}"
    _register(page, ex_server, sid)
    page.click("[data-testid=whoami-link]")
    page.wait_for_url("**/login.html#password")
    form = page.locator("[data-testid=password-form]")
    form.wait_for(state="visible")
    form.locator("[data-testid=pw-current]").fill(STUDENT_PW)
    form.locator("[data-testid=pw-new]").fill("password2024!")
    form.locator("[data-testid=pw-new2]").fill("password2024!")
    form.locator("[data-testid=pw-submit]").click()
    err = page.locator("[data-testid=pw-error]")
    err.wait_for(state="visible")
    assert "よく使われる" in err.inner_text()  # the rule, named
    new_pw = "a quieter river 7"
    form.locator("[data-testid=pw-new]").fill(new_pw)
    form.locator("[data-testid=pw-new2]").fill(new_pw)
    form.locator("[data-testid=pw-submit]").click()
    page.locator("[data-testid=pw-done]").wait_for(state="visible")

    prof = _instructor_page(browser, ex_server)
    try:
        panel = prof.locator("[data-testid=roster-panel]")
        panel.locator("[data-testid=roster-reset]").wait_for(timeout=RESULT_TIMEOUT)
        assert prof.input_value("[data-testid=roster-mode]") == "open"  # the demo course
        text = panel.inner_text()
        assert "名簿" in text and not re.search(r"\b[A-Za-z]{2,}(?: [A-Za-z]{2,}){2,}", text)
        prof.on("dialog", lambda d: d.accept())
        panel.locator("[data-testid=roster-reset-id]").fill(sid)
        panel.locator("[data-testid=roster-reset-submit]").click()
        done = panel.locator("[data-testid=roster-msg-reset]")
        done.wait_for(timeout=RESULT_TIMEOUT)
        temp = re.search(r"[a-z0-9]{4}(?:-[a-z0-9]{4}){3}", done.inner_text()).group(0)
        prof.mouse.move(0, 0)
        panel.screenshot(path=str(ARTIFACTS / "gradebook_roster.png"))
        assert prof.js_errors == []
    finally:
        prof.context.close()

    # the reset logged the student out; the temporary password asks for a new one
    page.goto(f"{ex_server}/login.html")
    login = page.locator("[data-testid=login-form]")
    login.locator("[data-testid=login-name]").fill(sid)
    login.locator("[data-testid=login-password]").fill(temp)
    login.locator("[data-testid=login-submit]").click()
    form.wait_for(state="visible")
    assert page.locator("[data-testid=pw-current]").is_hidden()
    assert "一時パスワード" in form.inner_text()
    form.locator("[data-testid=pw-new]").fill("my very own secret")
    form.locator("[data-testid=pw-new2]").fill("my very own secret")
    form.locator("[data-testid=pw-submit]").click()
    page.wait_for_url("**/exercises.html")
    assert sid in page.inner_text("[data-testid=whoami]")
    assert [e for e in page.js_errors if "Failed to load resource" not in e] == []
