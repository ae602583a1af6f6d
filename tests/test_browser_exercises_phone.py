"""Exercise pages on a 390×844 phone and a 1440×900 desktop, in Japanese and English.

One server (with an instructor made by the CLI, as in ``test_browser_exercises.py``) and one
student who has answered a few exercises. For every screen × language:

* the exercise list opened from a scenario (``exercises.html?chapter=3&from=fig3.4``):
  chapter 3 marked and in view, a link back to the scenario, chapter scenario links;
* an exercise (ex3.2): the cited equations (3.2), (3.4), (3.5) typeset under the statement,
  links to its scenarios, the answer boxes, the attempts table scrolling in its box with
  its badges on one line; ex4.1 shows the (4.13) typo feedback;
* the gradebook (the instructor logged in through the login form): part kinds in words,
  the exercise menu with typeset titles (no raw TeX), tables scrolling in their box;
* the login page.

Nothing may stick out sideways (``browser_layout.no_horizontal_overflow``) and every control
named here must be what a finger at its centre hits (``browser_layout.pressable``).
Screenshots: ``tests/artifacts/exercises_<page>_<screen>_<lang>.png``.
"""

from __future__ import annotations

import re
import subprocess
import sys

import pytest
from browser_layout import LANGS, VIEWPORTS, no_horizontal_overflow, open_page, pressable
from browser_support import ARTIFACTS, BROWSER_MARKS, RESULT_TIMEOUT, ROOT, running_server

from exercises.bank import list_exercises

pytestmark = BROWSER_MARKS

INSTRUCTOR = "sensei9"
INSTRUCTOR_PW = "instructor pass 9"
STUDENT = "24p0009"
STUDENT_PW = "student pass 9"
SCREENS = tuple(VIEWPORTS)
ANSWERS = [  # (exercise, answers) the student has submitted
    ("ex3.2", {"a": "(T s + 1)/(k (T_c + L) s)", "b": "T/(k (T_c + L))", "c": "T"}),
    ("ex3.2", {"a": "1/(k s)"}),
    ("ex4.1", {"b": "F_v k/(1 + F_v k s)"}),
    ("ex5.4", {"1": "P 制御: 偏差に比例した操作量"}),
]
KIND_WORDS = {"ja": ("伝達関数 (有理関数)", "式"),
              "en": ("transfer function (rational)", "expression")}


@pytest.fixture(scope="module")
def site(tmp_path_factory, browser):
    """``(base URL, student cookies, instructor cookies)`` of a server with answers in it."""
    data = tmp_path_factory.mktemp("exercise_phone_data")
    pw = data / "instructor.txt"
    pw.write_text(INSTRUCTOR_PW + "\n", encoding="utf-8")
    subprocess.run([sys.executable, "-m", "app.cli", "--data-dir", str(data), "create-instructor",
                    "--username", INSTRUCTOR, "--password-file", str(pw)],
                   cwd=ROOT, check=True, capture_output=True, timeout=120)
    with running_server(data) as base:
        ctx = browser.new_context()
        try:
            r = ctx.request.post(f"{base}/api/auth/register", data={
                "course_code": "DEMO", "student_id": STUDENT, "password": STUDENT_PW,
                "display_name": "山田 花子"})
            assert r.status == 201, r.text()
            csrf = r.json()["csrf_token"]
            for ex, answers in ANSWERS:
                r = ctx.request.post(f"{base}/api/exercises/{ex}/submit",
                                     data={"answers": answers}, headers={"X-CSRF-Token": csrf})
                assert r.ok, r.text()
            student = ctx.cookies()
        finally:
            ctx.close()
        # the instructor logs in through the form, once (the cookies serve every page)
        pg = open_page(browser, base, "/gradebook.html", "desktop", "ja")
        try:
            pg.wait_for_url("**/login.html?next=*")
            _login_form(pg, INSTRUCTOR, INSTRUCTOR_PW)
            pg.wait_for_url("**/gradebook.html")
            instructor = pg.context.cookies()
            # the student answers ex3.2 again on every screen in both languages: more than
            # the three attempts an exercise allows by default (issue 14), so no limit here
            csrf = next(c["value"] for c in instructor if c["name"] == "csrf_token")
            r = pg.request.put(f"{base}/api/exercises/ex3.2/policy",
                               data={"show_after_attempts": None},
                               headers={"X-CSRF-Token": csrf})
            assert r.ok, r.text()
        finally:
            pg.context.close()
        yield base, student, instructor


def _login_form(pg, name: str, password: str) -> None:
    form = pg.locator("[data-testid=login-form]")
    form.locator("[data-testid=login-name]").fill(name)
    form.locator("[data-testid=login-password]").fill(password)
    form.locator("[data-testid=login-submit]").click()


def _open(browser, base: str, path: str, screen: str, lang: str, cookies) -> object:
    """A page at ``screen``/``lang`` with the given session, on ``path``."""
    pg = open_page(browser, base, "/login.html", screen, lang)
    if cookies:
        pg.context.add_cookies(cookies)
    pg.goto(base + path)
    return pg


def _overflow(pg) -> list[str]:
    """``no_horizontal_overflow`` without KaTeX's SVG geometry: a √ or a wide accent is a
    400em-wide SVG path clipped by its ``overflow: hidden`` box (its bounding rect runs far
    past the screen though nothing shows or scrolls); instead, those boxes must fit."""
    out = [o for o in no_horizontal_overflow(pg) if not re.match(r"(path|svg|line) ", o)]
    out += pg.evaluate("""() => [...document.querySelectorAll('.katex .hide-tail')]
      .filter(e => !e.closest('.eq-scroll, .table-scroll, .attempt-tex, .model-tex'))
      .map(e => e.getBoundingClientRect())
      .filter(r => r.width && (r.right > document.documentElement.clientWidth + 1 || r.left < -1))
      .map(r => `katex svg box [${Math.round(r.left)}, ${Math.round(r.right)}]`)""")
    return out


def _check_layout(pg, controls: list[str]) -> None:
    pg.evaluate("window.scrollTo(0, 0)")
    assert _overflow(pg) == []
    for sel in controls:
        assert pressable(pg, sel) is None, (sel, pressable(pg, sel))
    pg.evaluate("window.scrollTo(0, 0)")


def _badges_on_one_line(pg, scope: str) -> None:
    """Every badge in ``scope`` is one line high and wider than high (not squashed)."""
    boxes = pg.eval_on_selector_all(f"{scope} .badge", """els => els.map(e => {
      const r = e.getBoundingClientRect(); const lh = parseFloat(getComputedStyle(e).lineHeight)
        || parseFloat(getComputedStyle(e).fontSize) * 1.5;
      return [e.textContent, r.width, r.height, lh]; })""")
    assert boxes
    for text, w, hgt, lh in boxes:
        assert hgt < 1.9 * lh and w > hgt, (text, w, hgt, lh)


def _first_badge_in_view(pg, scope: str) -> None:
    """The first badge of ``scope`` is inside its scrolling box as the page opens (a table
    may scroll sideways, but not hide its verdicts a screen width away)."""
    r = pg.eval_on_selector(f"{scope} .badge", """el => {
      const box = el.closest('.table-scroll').getBoundingClientRect();
      const b = el.getBoundingClientRect();
      return [b.left, b.right, box.left, box.right]; }""")
    assert r[2] - 1 <= r[0] and r[1] <= r[3] + 1, r


def _scrolls_in_its_box(pg, selector: str) -> dict:
    return pg.eval_on_selector(selector, """el => {
      const box = el.closest('.table-scroll');
      const s = box && getComputedStyle(box);
      return {box: !!box, overflow: s ? s.overflowX : null,
              fits: box ? box.getBoundingClientRect().right <= innerWidth + 1 : false,
              scrolls: box ? box.scrollWidth > box.clientWidth : false};
    }""")


def _topbar_controls(role: str | None) -> list[str]:
    out = ["[data-testid=lang-toggle]", "header .brand-name"]
    if role:
        out += ["[data-testid=nav-scenarios]", "[data-testid=nav-exercises]",
                "[data-testid=logout]"]
    if role == "instructor":
        out.append("[data-testid=nav-gradebook]")
    return out


def _shot(pg, name: str, screen: str, lang: str) -> None:
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    pg.mouse.move(0, 0)
    pg.evaluate("window.scrollTo(0, 0)")
    pg.screenshot(path=str(ARTIFACTS / f"exercises_{name}_{screen}_{lang}.png"), full_page=True)


@pytest.mark.parametrize("lang", LANGS)
@pytest.mark.parametrize("screen", SCREENS)
def test_exercise_page(site, browser, screen: str, lang: str) -> None:
    base, student, _ = site
    pg = _open(browser, base, "/exercise.html?id=ex3.2", screen, lang, student)
    try:
        pg.wait_for_selector("[data-testid=answer-a]", timeout=RESULT_TIMEOUT)
        pg.wait_for_selector("[data-testid=attempts] tbody tr", timeout=RESULT_TIMEOUT)
        # the cited equations, typeset, in the statement panel
        cited = pg.locator("[data-testid=cited-equations]")
        assert [pg.inner_text(f'[data-testid="eq-{n}"] .eq-num') for n in ("3.2", "3.4", "3.5")
                ] == ["(3.2)", "(3.4)", "(3.5)"]
        assert cited.locator(".katex").count() >= 4  # (3.2) with its "where" line, (3.4), (3.5)
        assert "$" not in cited.inner_text() and "\\frac" not in cited.inner_text()
        assert ("ただし" if lang == "ja" else "where") in pg.inner_text('[data-testid="eq-3.2"]')
        # the links to the scenarios, and back to the chapter's exercises
        links = pg.locator("[data-testid=scenario-links] a")
        assert [links.nth(i).get_attribute("href") for i in range(links.count())] == [
            "scenario.html?id=fig3.4", "scenario.html?id=fig3.7"]
        assert ("図 3.4" if lang == "ja" else "Fig. 3.4") in links.first.inner_text()
        back = pg.locator("[data-testid=back]")
        assert back.get_attribute("href").startswith("exercises.html?chapter=3")
        # the attempts: in a box that scrolls sideways on a phone, badges on one line
        assert pg.locator("[data-testid=attempts] tbody tr").count() >= 4
        box = _scrolls_in_its_box(pg, ".attempts-table")
        assert box["box"] and box["overflow"] == "auto" and box["fits"], box
        _badges_on_one_line(pg, "[data-testid=attempts]")
        _first_badge_in_view(pg, "[data-testid=attempts]")
        _check_layout(pg, [*_topbar_controls("student"), "[data-testid=back]",
                           "[data-testid=answer-a]", "[data-testid=answer-b]",
                           "[data-testid=answer-c]", "[data-testid=submit]", "#hints summary",
                           "[data-testid=scenario-fig3\\.4]", "[data-testid=scenario-fig3\\.7]"])
        # a wrong answer typed on this screen: preview, verdict and feedback fit too
        pg.fill("[data-testid=answer-c]", "T_c")
        pg.wait_for_selector("[data-testid=preview-c][data-state=ok] .katex",
                             timeout=RESULT_TIMEOUT)
        pg.click("[data-testid=submit]")
        pg.wait_for_selector("[data-testid=verdict-c]", timeout=RESULT_TIMEOUT)
        assert pg.get_attribute("[data-testid=verdict-c]", "data-verdict") == "incorrect"
        _badges_on_one_line(pg, "[data-testid=result-c]")
        assert _overflow(pg) == []
        _shot(pg, "ex3_2", screen, lang)
        assert pg.js_errors == []
    finally:
        pg.context.close()


@pytest.mark.parametrize("lang", LANGS)
@pytest.mark.parametrize("screen", SCREENS)
def test_typo_feedback_page(site, browser, screen: str, lang: str) -> None:
    base, student, _ = site
    pg = _open(browser, base, "/exercise.html?id=ex4.1", screen, lang, student)
    try:
        pg.wait_for_selector("[data-testid=attempts] tbody tr", timeout=RESULT_TIMEOUT)
        fb = pg.inner_text("[data-testid=attempts] tbody tr .attempt-feedback")
        assert "(4.13)" in fb and ("誤植" if lang == "ja" else "typo") in fb
        assert pg.locator("[data-testid=attempts] .attempt-feedback .katex").count() >= 1
        assert pg.get_attribute("[data-testid=scenario-fig4\\.12]", "href") == \
            "scenario.html?id=fig4.12"
        _check_layout(pg, [*_topbar_controls("student"), "[data-testid=answer-a]",
                           "[data-testid=answer-b]", "[data-testid=submit]"])
        assert pg.js_errors == []
    finally:
        pg.context.close()


@pytest.mark.parametrize("lang", LANGS)
@pytest.mark.parametrize("screen", SCREENS)
def test_exercise_list_from_a_scenario(site, browser, screen: str, lang: str) -> None:
    base, student, _ = site
    pg = _open(browser, base, "/exercises.html?chapter=3&from=fig3.4", screen, lang, student)
    try:
        pg.wait_for_selector("[data-testid=chapter-3][aria-current=true]",
                             timeout=RESULT_TIMEOUT)
        pg.wait_for_function("() => { const r = document.querySelector('[data-testid=chapter-3]')"
                             ".getBoundingClientRect(); return r.top >= 0 && r.top < innerHeight"
                             " / 2; }", timeout=RESULT_TIMEOUT)
        back = pg.locator("[data-testid=back-to-scenario]")
        assert back.get_attribute("href") == "scenario.html?id=fig3.4"
        assert "3.4" in back.inner_text()
        chips = pg.locator("[data-testid=chapter-scenarios-3] a")
        assert [chips.nth(i).get_attribute("href") for i in range(chips.count())] == [
            "scenario.html?id=fig3.4", "scenario.html?id=fig3.7"]
        # the row of an exercise keeps its label on one line
        label = pg.locator("[data-testid=exercise-link-ex3\\.2] .fig-id")
        lh = label.evaluate("e => parseFloat(getComputedStyle(e).lineHeight)")
        assert label.bounding_box()["height"] < 1.9 * lh
        assert pg.inner_text("[data-testid=best-ex3\\.2]").startswith("3 / 3")
        _check_layout(pg, [*_topbar_controls("student"), "[data-testid=back-to-scenario]",
                           "[data-testid=chapter-scenario-fig3\\.4]",
                           "[data-testid=exercise-link-ex3\\.2]",
                           "[data-testid=exercise-link-ex16\\.7]"])
        _shot(pg, "list", screen, lang)
        assert pg.js_errors == []
    finally:
        pg.context.close()


PAPER_TITLES = {"ja": "論文: スライディングモード制御による倒立振子のロバスト制御",
                "en": "Paper: robust control of an inverted pendulum by sliding mode control"}


@pytest.mark.parametrize("lang", LANGS)
@pytest.mark.parametrize("screen", SCREENS)
def test_paper_exercises(site, browser, screen: str, lang: str) -> None:
    """A paper's exercises: their own group after the chapters (titled by the paper), the
    paper's scenarios, an exercise page that leads back to the group."""
    base, student, _ = site
    pg = _open(browser, base, "/exercises.html?paper=smc", screen, lang, student)
    try:
        pg.wait_for_selector("[data-testid=paper-smc][aria-current=true]",
                             timeout=RESULT_TIMEOUT)
        groups = pg.eval_on_selector_all("section.chapter", "els => els.map(e => e.id)")
        assert groups[-2:] == ["paper-parallel", "paper-smc"] and groups[0] == "chapter-1"
        head = pg.inner_text("[data-testid=paper-smc] h2")
        assert head.startswith(PAPER_TITLES[lang])
        chips = pg.locator("[data-testid=paper-scenarios-smc] a")
        assert [chips.nth(i).get_attribute("href") for i in range(chips.count())] == [
            f"scenario.html?id={sid}" for sid in ("smc-fig2", "smc-fig4", "smc-fig6")]
        text = pg.inner_text("[data-testid=paper-smc]")
        assert "smc-fig" not in text and "ex-smc" not in text  # numbers, never the ids
        if lang == "ja":
            assert not re.findall(r"[A-Za-z]{4,}", text), text
        label = pg.locator("[data-testid=exercise-link-ex-smc\\.1] .fig-id")
        lh = label.evaluate("e => parseFloat(getComputedStyle(e).lineHeight)")
        assert label.bounding_box()["height"] < 1.9 * lh
        _check_layout(pg, [*_topbar_controls("student"), "[data-testid=exercise-link-ex-smc\\.1]",
                           "[data-testid=exercise-link-ex-parallel\\.2]"])
        pg.click("[data-testid=exercise-link-ex-smc\\.1]")
        pg.wait_for_selector("[data-testid=statement] .katex", timeout=RESULT_TIMEOUT)
        back = pg.locator("[data-testid=back]")
        assert back.get_attribute("href") == "exercises.html?paper=smc#paper-smc"
        assert pg.locator("[data-testid=scenario-smc-fig2]").count() == 1
        assert pg.locator("[data-testid=cited-equations] [data-testid=eq-18]").count() == 1
        assert _overflow(pg) == []
        assert pg.js_errors == []
    finally:
        pg.context.close()


@pytest.mark.parametrize("lang", LANGS)
@pytest.mark.parametrize("screen", SCREENS)
def test_gradebook(site, browser, screen: str, lang: str) -> None:
    base, _, instructor = site
    pg = _open(browser, base, "/gradebook.html", screen, lang, instructor)
    try:
        pg.wait_for_selector(f"[data-testid=gb-cell-{STUDENT}-ex3\\.2]", timeout=RESULT_TIMEOUT)
        pg.wait_for_selector("[data-testid=stats-table]", timeout=RESULT_TIMEOUT)
        assert pg.inner_text(f"[data-testid=gb-cell-{STUDENT}-ex3\\.2]").strip() == "3"
        # the gradebook and the statistics scroll inside their boxes
        for table in ("[data-testid=gradebook-table]", "[data-testid=stats-table]"):
            box = _scrolls_in_its_box(pg, table)
            assert box["box"] and box["overflow"] == "auto" and box["fits"], (table, box)
        _badges_on_one_line(pg, "[data-testid=stats-table]")
        _first_badge_in_view(pg, "[data-testid=stats-table]")
        # part kinds in words, never the class names
        words = KIND_WORDS[lang]
        kinds = pg.locator("[data-testid=stats-table] .part-kind")
        assert [kinds.nth(i).inner_text() for i in range(kinds.count())] == [
            words[0], words[1], words[1]]
        body = pg.inner_text("body")
        assert not re.search(r"(RationalFunction|Expression|Answer)\b", body)
        # the exercise menu: typeset titles, no raw TeX
        summary = pg.locator("[data-testid=ex-picker-summary]")
        assert "3.2" in summary.inner_text()
        _check_layout(pg, [*_topbar_controls("instructor"), "[data-testid=gb-reload]",
                           "[data-testid=gb-course]", "[data-testid=gb-only-tried]",
                           "[data-testid=export-gradebook]", "[data-testid=export-attempts]",
                           "[data-testid=gb-col-ex3\\.2]", "[data-testid=ex-picker-summary]",
                           "[data-testid=policy-after]", "[data-testid=policy-due]",
                           "[data-testid=policy-save]", "[data-testid=pending] button"])
        summary.click()
        menu = pg.locator(".ex-picker-list")
        menu.wait_for(state="visible")
        text = menu.inner_text()
        assert "$" not in text and "\\" not in text, text[:200]
        item = pg.locator("[data-testid=ex-pick-ex1\\.3]")
        assert item.locator(".katex").count() >= 1  # "$\alpha$ に関する方程式 (1.6)"
        assert _overflow(pg) == []
        assert pressable(pg, "[data-testid=ex-pick-ex4\\.1]") is None
        assert pressable(pg, "[data-testid=ex-pick-ex16\\.7]") is None
        pg.click("[data-testid=ex-pick-ex4\\.1]")
        pg.wait_for_function("() => document.querySelector('[data-testid=stats-table]') && "
                             "document.querySelector('[data-testid=stats]').innerText"
                             ".includes('4.1')", timeout=RESULT_TIMEOUT)
        assert not pg.locator(".ex-picker-list").is_visible()
        assert "4.1" in pg.inner_text("[data-testid=ex-picker-summary]")
        assert _overflow(pg) == []
        _shot(pg, "gradebook", screen, lang)
        assert pg.js_errors == []
    finally:
        pg.context.close()


@pytest.mark.parametrize("lang", LANGS)
@pytest.mark.parametrize("screen", SCREENS)
def test_login_page(site, browser, screen: str, lang: str) -> None:
    base, _, _ = site
    pg = open_page(browser, base, "/login.html", screen, lang)
    try:
        pg.wait_for_selector("[data-testid=login-form]")
        _check_layout(pg, [*_topbar_controls(None), "[data-testid=login-name]",
                           "[data-testid=login-password]", "[data-testid=login-submit]",
                           "[data-testid=register-course]", "[data-testid=register-id]",
                           "[data-testid=register-display]", "[data-testid=register-password]",
                           "[data-testid=register-password2]", "[data-testid=register-submit]"])
        _shot(pg, "login", screen, lang)
        # the instructor logs in on this screen and lands on the gradebook
        _login_form(pg, INSTRUCTOR, INSTRUCTOR_PW)
        pg.wait_for_url("**/gradebook.html")
        pg.wait_for_selector("[data-testid=gradebook-table]", timeout=RESULT_TIMEOUT)
        assert _overflow(pg) == []
        assert pg.js_errors == []
    finally:
        pg.context.close()


@pytest.mark.parametrize("lang", LANGS)
def test_every_exercise_fits_a_phone(site, browser, lang: str) -> None:
    """Every exercise page (the 61 of the lecture, the papers' 5) as the instructor sees them
    (model answers open: the widest)."""
    base, _, instructor = site
    pg = _open(browser, base, "/login.html", "phone", lang, instructor)
    try:
        bad = {}
        for ex in list_exercises():
            pg.goto(f"{base}/exercise.html?id={ex.id}")
            pg.wait_for_selector("[data-testid=statement]", timeout=RESULT_TIMEOUT)
            if ex.equations:
                assert pg.locator("[data-testid=cited-equations] .katex").count() >= len(
                    ex.equations), ex.id
            out = _overflow(pg)
            if out:
                bad[ex.id] = out[:5]
        assert bad == {}
        assert pg.js_errors == []
    finally:
        pg.context.close()
