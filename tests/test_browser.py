"""Browser test of the dashboard: real server, Debian Chromium, Playwright (sync API).

Starts ``python -m app`` on a free port, opens ``scenario.html?id=fig5.14``, moves T_f and
checks that the current-design curve changes while the lecture reference stays, that the
metrics table shows current and lecture values, that the language toggle works, and that
the page logs no JavaScript errors. Saves ``tests/artifacts/fig5_14.png`` and
``docs/screenshot.png`` (the README's screenshot).

Needs ``/usr/bin/chromium`` (``apt-get install chromium``); skipped without it. Japanese
text in the screenshots needs a CJK font (e.g. ``fonts-ipafont-gothic``).
"""

from __future__ import annotations

import os

from browser_support import (
    ARTIFACTS,
    BROWSER_MARKS,
    RESULT_TIMEOUT,
    ROOT,
    VIEWPORT,
)

# the README's screenshot is refreshed only on request (a test run leaves the tree clean):
# CONTROL_LAB_UPDATE_SCREENSHOT=1 make test
DOCS_SCREENSHOT = (ROOT / "docs" / "screenshot.png"
                   if os.environ.get("CONTROL_LAB_UPDATE_SCREENSHOT") == "1"
                   else ARTIFACTS / "readme_screenshot.png")
pytestmark = BROWSER_MARKS


TRACES_JS = """(sel) => {
  const div = document.querySelector(sel);
  const out = {};
  for (const tr of div.data || []) {
    const m = tr.meta || {};
    out[`${m.signal}:${m.role}`] = Array.from(tr.y);
  }
  return out;
}"""


def _wait_ready(pg, after_seq: str | None = None) -> str:
    """Wait until a (new) result is drawn; returns the plot's data-seq."""
    if after_seq is None:
        pg.wait_for_function(
            "() => Number(document.querySelector('[data-testid=plot-main]')?.dataset.seq) >= 0",
            timeout=RESULT_TIMEOUT)
    else:
        pg.wait_for_function(
            "(s) => { const d = document.querySelector('[data-testid=plot-main]');"
            " return d && d.dataset.seq !== s; }",
            arg=after_seq, timeout=RESULT_TIMEOUT)
    pg.wait_for_selector("[data-testid=status][data-state=ready]", timeout=RESULT_TIMEOUT)
    return pg.get_attribute("[data-testid=plot-main]", "data-seq")


def _max_diff(a, b) -> float:
    assert len(a) == len(b)
    return max(abs((x or 0.0) - (y or 0.0)) for x, y in zip(a, b, strict=True))


def test_index_lists_chapters(server, page):
    page.goto(f"{server}/")
    page.wait_for_selector("[data-testid=scenario-link-fig5\\.14]")
    chapter5 = page.inner_text("[data-testid=chapter-5] h2")
    assert "第5章" in chapter5
    page.click("[data-testid=scenario-link-fig5\\.14]")
    page.wait_for_url("**/scenario.html?id=fig5.14")
    _wait_ready(page)
    assert page.js_errors == []


def test_fig5_14_live_tuning(server, page):
    page.goto(f"{server}/scenario.html?id=fig5.14")
    seq0 = _wait_ready(page)
    assert "5.14" in page.inner_text("[data-testid=title]")
    before = page.evaluate(TRACES_JS, "[data-testid=plot-main]")
    assert "y:current" in before and "y:reference" in before, list(before)
    assert _max_diff(before["y:current"], before["y:reference"]) < 1e-12  # lecture values

    # the number input and the slider are kept in sync
    slider_before = page.input_value("[data-testid=slider-T_f]")
    page.fill("[data-testid=param-T_f]", "2.0")
    seq1 = _wait_ready(page, seq0)
    assert int(seq1) > int(seq0)
    assert page.input_value("[data-testid=slider-T_f]") != slider_before

    after = page.evaluate(TRACES_JS, "[data-testid=plot-main]")
    assert _max_diff(after["y:current"], before["y:current"]) > 1e-3, "current curve unchanged"
    assert after["y:reference"] == before["y:reference"], "lecture reference curve changed"

    # metrics: a current and a lecture value, different now
    table = page.locator("[data-testid=metrics-table]")
    assert table.is_visible()
    cur = page.inner_text("[data-testid=metric-settling_time-current]").strip()
    ref = page.inner_text("[data-testid=metric-settling_time-lecture]").strip()
    assert cur and ref and cur != "—" and ref != "—"
    assert cur != ref
    assert "安定" in page.inner_text("[data-testid=metric-stable-current]")
    # the design table follows T_f
    assert page.inner_text("[data-testid=design-T_f-current]").strip() in ("2.00", "2.00 s")

    # an out-of-range value is refused with the allowed range, and not sent
    page.fill("[data-testid=param-T_f]", "50")
    err = page.locator("[data-testid=error-T_f]")
    err.wait_for(state="visible")
    assert "0.01" in err.inner_text() and "10" in err.inner_text()
    page.wait_for_timeout(300)
    assert page.get_attribute("[data-testid=plot-main]", "data-seq") == seq1
    page.fill("[data-testid=param-T_f]", "2.0")
    err.wait_for(state="hidden")
    seq2 = _wait_ready(page, seq1)

    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    DOCS_SCREENSHOT.parent.mkdir(parents=True, exist_ok=True)
    page.locator("[data-testid=param-T_f]").blur()
    page.mouse.move(0, 0)
    page.screenshot(path=str(ARTIFACTS / "fig5_14.png"))  # the laptop screen as a student sees it
    page.screenshot(path=str(ARTIFACTS / "fig5_14_full.png"), full_page=True)
    page.set_viewport_size({"width": 1366, "height": 1000})  # plots and metrics for the README
    page.wait_for_timeout(500)  # plotly's responsive resize
    page.screenshot(path=str(DOCS_SCREENSHOT))
    page.set_viewport_size(VIEWPORT)
    assert page.get_attribute("[data-testid=plot-main]", "data-seq") == seq2

    # language toggle: labels switch to English, the choice survives a reload
    label = page.locator("label[for=num-T_f]")
    ja = label.inner_text()
    assert "フィルタ" in ja
    page.click("[data-testid=lang-toggle]")
    page.wait_for_function("(s) => document.querySelector('label[for=num-T_f]').innerText !== s",
                           arg=ja)
    assert "IMC filter time constant" in label.inner_text()
    assert page.get_attribute("html", "lang") == "en"
    assert "current" in page.inner_text("[data-testid=metrics-table] thead")
    page.reload()
    _wait_ready(page)
    assert "IMC filter time constant" in page.locator("label[for=num-T_f]").inner_text()
    page.screenshot(path=str(ARTIFACTS / "fig5_14_en.png"))
    page.click("[data-testid=lang-toggle]")
    assert "フィルタ" in page.locator("label[for=num-T_f]").inner_text()

    assert page.js_errors == []


def test_http_fallback_without_websocket(server, page):
    """With the websocket refused, results still arrive via POST /api/scenarios/{id}/run."""
    page.route_web_socket("**/ws/tune*", lambda ws: ws.close())
    page.goto(f"{server}/scenario.html?id=fig5.14")
    seq0 = _wait_ready(page)
    page.fill("[data-testid=param-T_f]", "1.5")
    _wait_ready(page, seq0)
    assert page.get_attribute("[data-testid=status]", "data-transport") == "http"
    data = page.evaluate(TRACES_JS, "[data-testid=plot-main]")
    assert _max_diff(data["y:current"], data["y:reference"]) > 1e-3
    errors = [e for e in page.js_errors if "WebSocket" not in e]
    assert errors == []


def test_large_results_arrive_deflated(server, page):
    """The page asks for deflated results (?compress=deflate) and draws them: binary frames
    inflated in the browser (frontend/tune.js), the plot the same as over HTTP."""
    frames: list[bytes] = []
    urls: list[str] = []

    def on_ws(ws):
        urls.append(ws.url)
        ws.on("framereceived", lambda payload: frames.append(payload)
              if isinstance(payload, bytes) else None)

    page.on("websocket", on_ws)
    page.goto(f"{server}/scenario.html?id=fig5.14")
    seq0 = _wait_ready(page)
    page.fill("[data-testid=param-T_f]", "1.5")
    _wait_ready(page, seq0)
    assert page.get_attribute("[data-testid=status]", "data-transport") == "ws"
    assert any(u.endswith("/ws/tune?compress=deflate") for u in urls)
    assert frames and all(f.split(b"\n", 1)[0].startswith(b'{"type":"result"') for f in frames)
    data = page.evaluate(TRACES_JS, "[data-testid=plot-main]")
    assert _max_diff(data["y:current"], data["y:reference"]) > 1e-3
    assert page.js_errors == []


def test_login_next_stays_on_this_site(server, page):
    """``login.html?next=`` follows only paths of this origin (frontend/auth.js safeNext):
    tabs and newlines, which the URL parser drops, cannot smuggle in another host."""
    cases = {
        "/exercises.html?id=ex5.1": "/exercises.html?id=ex5.1",
        "/gradebook.html#top": "/gradebook.html#top",
        "/\t/evil.example/": "FALLBACK",
        "/\n/evil.example/": "FALLBACK",
        "/\r\n/evil.example/": "FALLBACK",
        "//evil.example/": "FALLBACK",
        "/\\evil.example": "FALLBACK",
        "https://evil.example/": "FALLBACK",
        "javascript:alert(1)": "FALLBACK",
        "": "FALLBACK",
    }
    page.goto(f"{server}/login.html")
    got = page.evaluate("""async (cases) => {
        const auth = await import('/auth.js');
        return cases.map((c) => auth.safeNext(c, 'FALLBACK'));
    }""", list(cases))
    assert dict(zip(cases, got, strict=True)) == cases
