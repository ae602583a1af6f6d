"""Scenario pages on a 390×844 phone and a 1440×900 desktop, in Japanese and English.

Every scenario (:func:`browser_layout.scenario_layout_problems`): its result drawn, nothing
wider than the screen, the language button pressable, the top bar's links on one line each,
no plotly toolbar (so nothing covers a legend), and the output plot in view while the first
and the last slider are brought to a finger. The English pages are swept here, the Japanese
ones by the walk of ``test_browser_scenario_ja.py``, which loads every page in Japanese
anyway: one load of each page per screen and language, as the chapters grow. A few
scenarios (the ones the issue names and the two-controller ones): every control pressable
with a finger, the plot in view for every slider, table labels and badges not squashed.
Screenshots go to ``tests/artifacts/scenario_<screen>_<lang>_<id>.png``.
"""

from __future__ import annotations

import json
import urllib.request

import pytest
from browser_layout import (
    LANGS,
    VIEWPORTS,
    no_horizontal_overflow,
    open_page,
    plot_hidden,
    pressable,
    scenario_layout_problems,
)
from browser_support import ARTIFACTS, BROWSER_MARKS, RESULT_TIMEOUT

pytestmark = BROWSER_MARKS

DETAILED = ("fig3.4", "fig5.14", "fig12.5", "fig13.10", "fig14.13")
DESKTOP_DETAILED = ("fig5.14", "fig14.13")

READY_JS = ("() => document.querySelector('[data-testid=status]')?.dataset.state === 'ready'"
            " && Number(document.querySelector('[data-testid=plots]')?.dataset.seq) >= 0")

SQUASH_JS = """() => {
  const out = [];
  for (const th of document.querySelectorAll('.data-table tbody th[scope=row]')) {
    const r = th.getBoundingClientRect();
    const label = th.textContent.trim().slice(0, 30);
    if (r.width && r.width < 90) out.push(`label ${label} is ${Math.round(r.width)} px wide`);
  }
  for (const b of document.querySelectorAll('.badge')) {
    const r = b.getBoundingClientRect();
    const fs = parseFloat(getComputedStyle(b).fontSize);
    const text = b.textContent.trim();
    if (r.width && r.height > 2.6 * fs) {
      out.push(`badge ${text} is ${Math.round(r.height)} px high`);
    }
  }
  return out;
}"""



def _ids(base: str) -> list[str]:
    with urllib.request.urlopen(f"{base}/api/scenarios", timeout=10) as r:
        return [sc["id"] for sc in json.loads(r.read())]


def _wait(page) -> None:
    page.wait_for_function(READY_JS, timeout=RESULT_TIMEOUT)


def _plot_in_view_while(page, slider_sel: str, move: bool = True) -> str | None:
    """Bring a slider to a finger (and move it) and say whether the first plot is in view.

    ``move=False`` checks the layout only (no run): the every-scenario sweep, which has to
    stay cheap as chapters are added; the named scenarios move every slider."""
    why = pressable(page, slider_sel)
    if why:
        return f"{slider_sel}: {why}"
    if not move:
        return plot_hidden(page, slider_sel)
    seq = page.get_attribute("[data-testid=plots]", "data-seq")
    page.eval_on_selector(slider_sel,
                          "(s) => { s.value = String(Math.round(Number(s.max) * 0.37)); "
                          "s.dispatchEvent(new Event('input', { bubbles: true })); }")
    page.wait_for_function("(s) => document.querySelector('[data-testid=plots]').dataset.seq !== s",
                           arg=seq, timeout=RESULT_TIMEOUT)
    _wait(page)  # tables and facts redrawn too: nothing is replaced under the next check
    return plot_hidden(page, slider_sel)


@pytest.mark.parametrize("screen", list(VIEWPORTS))
def test_every_scenario_fits_the_screen(server, browser, screen):
    """Every scenario in English (Japanese: the walk of ``test_browser_scenario_ja.py``)."""
    ids = _ids(server)
    assert len(ids) >= 30
    page = open_page(browser, server, f"/scenario.html?id={ids[0]}", screen, "en")
    failures: list[str] = []
    try:
        for sid in ids:
            page.goto(f"{server}/scenario.html?id={sid}")
            try:
                _wait(page)
            except Exception as exc:  # noqa: BLE001 - report every page
                failures.append(f"{sid}: not ready ({type(exc).__name__})")
                continue
            failures += [f"{sid}: {p}" for p in scenario_layout_problems(page)]
            if page.js_errors:
                failures.append(f"{sid}: {page.js_errors}")
                page.js_errors.clear()
    finally:
        page.context.close()
    assert not failures, "\n".join(failures)


@pytest.mark.parametrize("lang", LANGS)
@pytest.mark.parametrize("screen", list(VIEWPORTS))
def test_every_control_reachable(server, browser, screen, lang):
    """The scenarios the issue names: every control pressable, the plot in view for every slider.

    On a phone all of them; on a desktop (one column of sliders beside the plots, nothing
    stuck) fig5.14 and the two-controller fig14.13, to keep the suite's time in bounds —
    the every-scenario sweep above covers the rest of the desktop layout."""
    chosen = DETAILED if screen == "phone" else DESKTOP_DETAILED
    page = open_page(browser, server, f"/scenario.html?id={chosen[0]}", screen, lang)
    failures: list[str] = []
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    try:
        for sid in chosen:
            page.goto(f"{server}/scenario.html?id={sid}")
            _wait(page)
            page.screenshot(path=str(ARTIFACTS / f"scenario_{screen}_{lang}_{sid}.png"))
            controls = page.eval_on_selector_all(
                "#layout input, #layout select, #layout button",
                "(els) => els.filter((e) => e.getClientRects().length && !e.closest('[hidden]'))"
                ".map((e) => e.dataset.testid ? `[data-testid='${e.dataset.testid}']`"
                " : (e.id ? `#${e.id}` : null))"
                ".filter(Boolean)")
            for sel in controls:
                if "slider-" in sel:
                    why = _plot_in_view_while(page, sel)
                else:
                    why = pressable(page, sel)
                    why = f"{sel}: {why}" if why else None
                if why:
                    failures.append(f"{sid}: {why}")
            squashed = page.evaluate(SQUASH_JS)
            if squashed:
                failures.append(f"{sid}: {squashed[:5]}")
            over = no_horizontal_overflow(page)
            if over:
                failures.append(f"{sid}: overflow {over[:4]}")
            page.evaluate("() => window.scrollTo(0, 0)")
        assert page.js_errors == []
    finally:
        page.context.close()
    assert not failures, "\n".join(failures)
