"""The index and the hardware page on a 390×844 phone and a 1440×900 desktop, in ja and en.

For every screen × language:

* the index (``/``): nothing sticks out sideways, every link, chip and field is what a
  finger at its centre hits, the top bar's links on one line each, the figure titles not
  squashed into a narrow column, no dictionary key or English sentence on the ja page;
* the hardware page with the server's ``virtual:cart``: connected, fig. 5.14 started, the
  running run listed with its live sample count (not "0 samples"), e-stopped (the fault
  box shows it), re-armed (the fault box is gone) and run to its end (still gone); the top
  bar carries the links to the scenarios and the exercises, the run panel links to the
  scenario and to the chapter's exercises; the same layout checks, the runs list and the
  device info included.

Screenshots: ``tests/artifacts/pages_<page>_<screen>_<lang>.png``.
"""

from __future__ import annotations

import json
import re
import urllib.request
import uuid

import pytest
from browser_layout import (
    LANGS,
    VIEWPORTS,
    no_horizontal_overflow,
    open_page,
    pressable,
    topbar_squashed,
)
from browser_support import ARTIFACTS, BROWSER_MARKS, RESULT_TIMEOUT

pytestmark = BROWSER_MARKS

SCREENS = tuple(VIEWPORTS)
SCENARIO = "fig5.14"
LONG_RUN_S = 4.0   # long enough to see it running (real time), then e-stopped
SHORT_RUN_S = 1.0  # run to its end

# every visible control of the page, tagged with data-probe so that a selector finds it
# again; plotly's hover toolbar is the plot's, not the page's
CONTROLS_JS = """() => {
  const out = [];
  const els = document.querySelectorAll('a[href], button, input, select, textarea, summary');
  els.forEach((el, i) => {
    if (!el.getClientRects().length || el.closest('[hidden], .modebar')) return;
    if (getComputedStyle(el).visibility === 'hidden') return;
    el.dataset.probe = String(i);
    out.push([`[data-probe="${i}"]`, el.dataset.testid || el.id || el.textContent.trim()
      .slice(0, 30)]);
  });
  return out;
}"""

# figure titles of the index narrower than 9 letters or their figure ids on two lines
INDEX_SQUASH_JS = """() => {
  const out = [];
  for (const a of document.querySelectorAll('a.scenario-link')) {
    const title = a.querySelector('.fig-title').getBoundingClientRect();
    const id = a.querySelector('.fig-id');
    const fs = parseFloat(getComputedStyle(a).fontSize);
    const lh = parseFloat(getComputedStyle(id).lineHeight) || 1.5 * fs;
    if (title.width < 9 * fs) out.push(`${a.dataset.testid} title ${Math.round(title.width)} px`);
    if (id.getBoundingClientRect().height > 1.9 * lh) out.push(`${a.dataset.testid} id wraps`);
  }
  return out;
}"""

# what may never show on a Japanese page: a dictionary key, a JS value, an English phrase
KEY_RE = re.compile(r"\b(?:app|nav|index|hw|params|panel|plots|error|auth|lang|chapter|role)"
                    r"\.[A-Za-z]\w*")
RAW_RE = re.compile(r"\[object |undefined|NaN|\[\{|\{\"|\[\"")
# three English words in a row (names such as "Control Lab" or "Arduino Due" are two)
ENGLISH_RE = re.compile(r"\b[A-Za-z]{2,}(?:[ ,]+[A-Za-z]{2,}){2,}\b")
# text a ja page shows as is: the brand, the language button, firmware and port names
ENGLISH_OK = ("Control Lab", "English", "control-lab-fw")


def _text_problems(pg, lang: str) -> list[str]:
    # the visible text plus the options of the selects (innerText skips closed ones)
    text = pg.evaluate("""() => document.body.innerText + '\\n' +
      [...document.querySelectorAll('option')].map((o) => o.textContent).join('\\n')""")
    out = [f"key {m}" for m in KEY_RE.findall(text)] + [f"raw {m}" for m in RAW_RE.findall(text)]
    if lang == "ja":
        for line in text.splitlines():
            for ok in ENGLISH_OK:
                line = line.replace(ok, " ")
            out += [f"English {m!r} in {line.strip()[:80]!r}" for m in ENGLISH_RE.findall(line)]
    return out


def _layout_problems(pg) -> list[str]:
    pg.evaluate("window.scrollTo(0, 0)")
    out = [f"overflow {o}" for o in no_horizontal_overflow(pg)]
    out += [f"top bar: {o}" for o in topbar_squashed(pg)]
    for sel, name in pg.evaluate(CONTROLS_JS):
        why = pressable(pg, sel)
        if why:
            out.append(f"{name}: {why}")
    pg.evaluate("window.scrollTo(0, 0)")
    return out


def _top_nav(pg, here: str) -> None:
    """The top bar links to every page (as on the exercise pages), this one marked."""
    pg.wait_for_selector("[data-testid=nav-login]", timeout=RESULT_TIMEOUT)
    links = pg.eval_on_selector_all(".topbar .top-nav a", "els => els.map(e => "
                                    "[e.dataset.testid, e.getAttribute('href'), "
                                    "e.getAttribute('aria-current')])")
    assert links == [[testid, href, "page" if href == here else None] for testid, href in (
        ("nav-scenarios", "index.html"), ("nav-exercises", "exercises.html"),
        ("nav-hardware-link", "hardware.html"))]


def _shot(pg, name: str, screen: str, lang: str) -> None:
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    pg.mouse.move(0, 0)
    pg.evaluate("window.scrollTo(0, 0)")
    pg.screenshot(path=str(ARTIFACTS / f"pages_{name}_{screen}_{lang}.png"), full_page=True)


# ---------------------------------------------------------------- index


@pytest.mark.parametrize("lang", LANGS)
@pytest.mark.parametrize("screen", SCREENS)
def test_index(server, browser, screen: str, lang: str) -> None:
    pg = open_page(browser, server, "/", screen, lang)
    try:
        pg.wait_for_selector("[data-testid=scenario-link-fig5\\.14]", timeout=RESULT_TIMEOUT)
        _top_nav(pg, "index.html")
        _shot(pg, "index", screen, lang)
        assert pg.evaluate(INDEX_SQUASH_JS) == []
        assert _layout_problems(pg) == []
        assert _text_problems(pg, lang) == []
        # the filter narrows the list on this screen too
        pg.fill("[data-testid=filter]", "5.14")  # fig. 5.14, not also fig. 15.14
        pg.wait_for_function("() => document.querySelectorAll('a.scenario-link').length === 1")
        assert no_horizontal_overflow(pg) == []
        assert pg.js_errors == []
    finally:
        pg.context.close()


# ---------------------------------------------------------------- hardware


def _wait_state(pg, name: str) -> None:
    pg.wait_for_selector(f"[data-testid=device-state][data-state={name}]",
                         timeout=RESULT_TIMEOUT)


def _run_item(pg, run_id: str) -> str:
    return pg.inner_text(f"[data-testid=run-item-{run_id}]")


def _release(pg) -> None:
    """Give the device back (the next test connects it): disconnect with our lease."""
    pg.evaluate("""async () => {
      const saved = JSON.parse(sessionStorage.getItem('controlLab.hwLease') || 'null');
      if (!saved) return;
      const csrf = (document.cookie.match(/(?:^|; )csrf_token=([^;]*)/) || [])[1] || '';
      await fetch(`/api/hardware/${saved.device}/disconnect`, {method: 'POST',
        headers: {'Content-Type': 'application/json', 'X-Lease': saved.lease,
                  'X-CSRF-Token': decodeURIComponent(csrf)}, body: '{}'});
    }""")


def _chapter(base: str, scenario: str) -> int:
    with urllib.request.urlopen(f"{base}/api/scenarios/{scenario}", timeout=10) as r:
        return json.loads(r.read())["chapter"]


@pytest.mark.parametrize("lang", LANGS)
@pytest.mark.parametrize("screen", SCREENS)
def test_hardware(server, browser, screen: str, lang: str) -> None:
    pg = open_page(browser, server, "/hardware.html", screen, lang)
    try:
        pg.wait_for_selector("[data-testid=port-select] option[value='virtual:cart']",
                             state="attached", timeout=RESULT_TIMEOUT)
        _top_nav(pg, "hardware.html")  # logged out: with the login link
        assert _layout_problems(pg) == []
        assert _text_problems(pg, lang) == []
        # control needs a login (issue 14): a student of DEMO may use the virtual devices
        r = pg.request.post(f"{server}/api/auth/register", data={
            "course_code": "DEMO", "student_id": f"lay-{uuid.uuid4().hex[:8]}",
            "password": "layout student pass 3"})
        assert r.status == 201, r.text()
        pg.reload()
        pg.wait_for_selector("[data-testid=port-select] option[value='virtual:cart']",
                             state="attached", timeout=RESULT_TIMEOUT)
        pg.wait_for_function("() => !document.querySelector('[data-testid=connect]')"
                             ".disabled", timeout=RESULT_TIMEOUT)
        assert _layout_problems(pg) == []
        assert _text_problems(pg, lang) == []

        pg.select_option("[data-testid=port-select]", "virtual:cart")
        pg.click("[data-testid=connect]")
        _wait_state(pg, "disarmed")
        pg.wait_for_selector(f"[data-testid=scenario-select] option[value='{SCENARIO}']",
                             state="attached", timeout=RESULT_TIMEOUT)
        pg.select_option("[data-testid=scenario-select]", SCENARIO)
        pg.wait_for_selector("[data-testid=param-T_f]")
        # the run panel links to the scenario's simulation and to its chapter's exercises
        assert pg.get_attribute("[data-testid=open-scenario]", "href") == \
            f"scenario.html?id={SCENARIO}"
        chapter = _chapter(server, SCENARIO)
        assert pg.get_attribute("[data-testid=open-exercises]", "href") == \
            f"exercises.html?chapter={chapter}&from={SCENARIO}"

        # a run in progress: listed with the samples recorded so far, never "0 samples"
        pg.fill("[data-testid=duration]", str(LONG_RUN_S))
        pg.click("[data-testid=start]")
        _wait_state(pg, "running")
        pg.wait_for_function("() => Number(document.querySelector('[data-testid=samples-"
                             "received]').dataset.value) > 300", timeout=RESULT_TIMEOUT)
        first = pg.get_attribute("[data-testid=runs-list] li:first-child button", "data-run")
        live = pg.locator(f"[data-testid=run-samples-{first}]")
        pg.wait_for_function("(el) => Number(el.dataset.value) > 300", arg=live.element_handle(),
                             timeout=RESULT_TIMEOUT)
        item = _run_item(pg, first)
        assert ("記録中" if lang == "ja" else "recording") in item, item
        assert not re.search(r"(^|\D)0 (サンプル|samples)", item), item
        assert pressable(pg, "[data-testid=estop]") is None

        # e-stop: the fault box says so; re-arm: it goes; a run to its end: it stays gone
        pg.click("[data-testid=estop]")
        _wait_state(pg, "estopped")
        pg.wait_for_selector("[data-testid=fault][data-code=estop]", state="visible",
                             timeout=RESULT_TIMEOUT)
        pg.wait_for_function("(id) => document.querySelector('[data-testid=plot-run]')"
                             ".dataset.run === id", arg=first, timeout=RESULT_TIMEOUT)
        assert re.search(r"[1-9]\d* (サンプル|samples)", _run_item(pg, first))
        pg.click("[data-testid=rearm]")
        _wait_state(pg, "armed")
        assert pg.is_hidden("[data-testid=fault]")
        pg.fill("[data-testid=duration]", str(SHORT_RUN_S))
        pg.click("[data-testid=start]")
        pg.wait_for_function("(id) => { const r = document.querySelector('[data-testid=plot-run]')"
                             ".dataset.run; return r && r !== id; }", arg=first,
                             timeout=RESULT_TIMEOUT)
        second = pg.get_attribute("[data-testid=plot-run]", "data-run")
        assert pg.get_attribute(f"[data-testid=run-item-{second}]", "data-status") == "completed"
        assert pg.is_hidden("[data-testid=fault]")
        assert f"{int(SHORT_RUN_S * 1000) + 1}" in _run_item(pg, second)

        assert _layout_problems(pg) == []
        assert _text_problems(pg, lang) == []
        _shot(pg, "hardware", screen, lang)
        pg.click("[data-testid=disconnect]")
        _wait_state(pg, "none")
        assert pg.js_errors == []
    finally:
        _release(pg)
        pg.context.close()
