"""Every scenario page in Japanese shows Japanese: no internal key, no raw array, no English
sentence — walked in Chromium against the real server, one page reused for all scenarios.

What counts as shown: the text of every visible element (the plots' SVG axis titles and
tick labels included, typeset formulas left out: they are the lecture's symbols), every
option of every select, every ``title`` attribute (a tooltip) and the document title.
Each page is read in the states a student reaches by hand: the first run drawn, the first
slider at its minimum (where designs go unstable and the notes of a run appear) and at
37 % of its range with that run pinned, and every realism preset (実機条件). A phone
reads the first run and the slider's minimum (its layout has texts of its own: the
description's "more" button, the stick button). At the first run, before anything is
pressed, the walk also checks the page's layout on that screen
(``browser_layout.scenario_layout_problems``: drawn, nothing wider than the screen, the
plot in view beside a slider…), so each Japanese page is loaded once per screen.

Fails on
* internal keys: snake_case identifiers (``disturbance_peak``, ``T_I_rule``), the keys of
  the run's ``metrics``/``design``/``steps``, parameter names, choice values (``pade1``)
  and preset names, unless the key is a lecture symbol (``T_f``, ``K_P``, ``a0``);
  untranslated UI string keys (``plots.pin``);
* raw arrays: ``[0.1, 0.2`` or six and more comma-separated numbers;
* TeX source as text (``\\frac``, ``_{``);
* English sentences: two or more English words in a row outside :data:`ASCII_OK`
  (symbols, units, abbreviations and names such as SIMC, Arduino Due, Bode).
"""

from __future__ import annotations

import json
import re
import time
import urllib.request

import pytest
from browser_layout import open_page, scenario_layout_problems
from browser_support import BROWSER_MARKS, RESULT_TIMEOUT

pytestmark = BROWSER_MARKS

#: English words a Japanese page may show: names, abbreviations, units, function names
ASCII_OK = frozenset({
    "Control", "Lab", "English", "SIMC", "IMC", "PID", "PI", "SMC", "Arduino", "Due", "CSV",
    "PNG", "SVG", "JSON", "Bode", "Nyquist", "Padé", "AD", "DA", "RC", "PWM", "USB", "LED",
    "IAE", "ISE", "bit", "rad", "Hz", "dB", "ms", "mm", "mV", "max", "min", "dt", "sin", "cos",
    "exp", "log", "sat", "dz", "Re", "Im", "sgn",
})
_WORD = re.compile(r"\b[A-Za-zÀ-ÿ][A-Za-zÀ-ÿ'’-]*[A-Za-zÀ-ÿ]\b")
_SNAKE = re.compile(r"\b[A-Za-z][A-Za-z0-9]*(?:_[A-Za-z0-9]+)+\b")
_IDENT = re.compile(r"\b[A-Za-z][A-Za-z0-9_]*\b")
_UI_KEY = re.compile(r"\b[a-z]+(?:\.[a-z][A-Za-z0-9_]*)+\b")
_ARRAY = re.compile(r"\[\s*[-−]?\d[\d.eE+−-]*\s*,|(?:[-−]?\d[\d.eE+−-]*\s*,\s*){5,}[-−]?\d")
_TEX = re.compile(r"\\[A-Za-z]+|[_^]\{")
# a lecture symbol: one letter (or a Greek letter) with a short subscript: T_f, K_P, a0, φ_M
_SYMBOL = re.compile(r"^(?:[A-Za-z]|[α-ωΑ-Ω])(?:_[A-Za-z0-9]{1,3}|[0-9]{1,2})?$")

READY_JS = ("() => document.querySelector('[data-testid=status]')?.dataset.state === 'ready'"
            " && Number(document.querySelector('[data-testid=plots]')?.dataset.seq) >= 0")
NEWER_JS = ("(s) => Number(document.querySelector('[data-testid=plots]').dataset.seq) > s"
            " && document.querySelector('[data-testid=status]').dataset.state === 'ready'")
SEQ_JS = "() => Number(document.querySelector('[data-testid=plots]').dataset.seq)"

# what the page shows: visible text nodes (typeset formulas and their MathML copy left
# out), the options of every select, tooltips, the document title
COLLECT_JS = """() => {
  const out = [];
  const where = (el) => {
    const t = el.closest('[data-testid]');
    return t ? t.dataset.testid : el.tagName.toLowerCase();
  };
  const walker = document.createTreeWalker(document.body, NodeFilter.SHOW_TEXT);
  for (let n = walker.nextNode(); n; n = walker.nextNode()) {
    const el = n.parentElement;
    const text = n.textContent.replace(/\\s+/g, ' ').trim();
    if (!text || !el || el.closest('.katex, script, style, template')) continue;
    if (el.closest('select')) { out.push(['option ' + where(el), text]); continue; }
    const box = el instanceof SVGElement ? (el.ownerSVGElement || el) : el;
    if (!box.checkVisibility({ checkVisibilityCSS: true })) continue;
    out.push([where(el), text]);
  }
  for (const el of document.querySelectorAll('[title]')) {
    const v = el.getAttribute('title').trim();
    const shown = el.tagName === 'OPTION' || el.checkVisibility({ checkVisibilityCSS: true });
    if (v && shown) out.push(['@title ' + where(el), v]);
  }
  // a typeset formula shows symbols; its source is read for internal keys only (u_before
  // typeset is still a key)
  for (const k of document.querySelectorAll('.katex')) {
    const tex = k.querySelector('annotation');
    if (tex && k.checkVisibility({ checkVisibilityCSS: true })) {
      out.push(['tex ' + where(k), tex.textContent]);
    }
  }
  out.push(['document.title', document.title]);
  return out;
}"""

# the keys a run and the scenario use internally
KEYS_JS = """() => {
  const s = window.labScenario.state;
  const r = s.result || {};
  const d = s.detail;
  const keys = new Set();
  const add = (o) => { for (const k of Object.keys(o || {})) keys.add(k); };
  add(r.metrics); add(r.design); add(r.metric_notes);
  if (r.reference) { add(r.reference.metrics); add(r.reference.design); }
  for (const v of Object.values(r.design || {})) {
    if (v && typeof v === 'object' && !Array.isArray(v)) add(v);
  }
  for (const st of r.steps || []) add(st);
  for (const p of [...(d.params || []), ...(d.plant_params || [])]) {
    keys.add(p.name);
    for (const c of p.choices || []) keys.add(String(c && typeof c === 'object' ? c.value : c));
  }
  add(d.presets);
  for (const sig of d.signal_info || []) keys.add(sig.name);
  return [...keys];
}"""

# move the first slider to a position (0…1000 of its range) as a finger does
MOVE_JS = """(pos) => {
  const s = document.querySelector('input[type=range][data-testid^=slider-]');
  if (!s) return false;
  const v = Math.round(Number(s.min) + (Number(s.max) - Number(s.min)) * pos / 1000);
  if (String(v) === s.value) return false;
  s.value = String(v);
  s.dispatchEvent(new Event('input', { bubbles: true }));
  s.dispatchEvent(new Event('change', { bubbles: true }));
  return true;
}"""


def english_runs(text: str) -> list[str]:
    """Runs of two or more English words (outside :data:`ASCII_OK`) separated by spaces only."""
    out: list[str] = []
    words = list(_WORD.finditer(text))
    group: list[re.Match[str]] = []
    for m in [*words, None]:
        if m is not None and group and text[group[-1].end():m.start()].strip() == "":
            group.append(m)
            continue
        english = [w.group() for w in group if w.group() not in ASCII_OK]
        if len(english) >= 2:
            out.append(text[group[0].start():group[-1].end()])
        group = [m] if m is not None else []
    return out


def internal_keys(text: str, keys: set[str]) -> list[str]:
    """Internal identifiers in ``text``: snake_case words and the given keys, not symbols."""
    found = {m.group() for m in _SNAKE.finditer(text)}
    found |= {m.group() for m in _IDENT.finditer(text) if m.group() in keys}
    found |= {m.group() for m in _UI_KEY.finditer(text)}
    return sorted(k for k in found if not _SYMBOL.match(k) and k not in ASCII_OK)


def problems(items: list[list[str]], keys: set[str]) -> list[str]:
    """What is wrong with the collected ``[where, text]`` items, one line each."""
    out: list[str] = []
    for where, text in items:
        if where.startswith("tex "):  # TeX commands (\\omega_b) are no identifiers
            bare = re.sub(r"\\[A-Za-z]+", " ", text)
            out += [f"{where}: key {k!r} in {text[:90]!r}" for k in internal_keys(bare, keys)]
            continue
        found = [f"English {r!r}" for r in english_runs(text)]
        found += [f"key {k!r}" for k in internal_keys(text, keys)]
        found += [f"array {m.group()!r}" for m in _ARRAY.finditer(text)]
        found += [f"TeX {m.group()!r}" for m in _TEX.finditer(text)]
        out += [f"{where}: {f} in {text[:90]!r}" for f in found]
    return out


def test_checks_find_what_they_should() -> None:
    """The detectors themselves: what a Japanese page may and may not show."""
    assert english_runs("SIMC 法の K_P、Arduino Due の 12 bit AD") == []
    assert english_runs("Control Lab") == []
    assert english_runs("整定時間 t = 4.1 s (±2 %)") == []
    assert english_runs("偏差: last step cut short") == ["last step cut short"]
    assert english_runs("IMC filter time constant") == ["IMC filter time constant"]
    keys = {"final_error", "pade1", "T_f", "a0", "u_before", "simc"}
    assert internal_keys("T_f = 0.5 s, a0 = 0.02 m, K_P, ω_P", keys) == []
    assert internal_keys("final_error: 0.1, pade1", keys) == ["final_error", "pade1"]
    assert internal_keys("u_before = 0.3, simc, plots.pin", keys) == [
        "plots.pin", "simc", "u_before"]
    assert problems([["x", "現在: [0.00117, 0.00106]"]], set())
    assert problems([["x", "1, 2, 3, 4, 5, 6, 7"]], set())
    assert problems([["x", "\\frac{1}{s}"]], set())
    assert not problems([["x", "極 −0.500, −3.33 (×2)、範囲 [1/s]"]], set())
    assert problems([["tex x", "u_before = 0.3"]], {"u_before"})
    assert not problems([["tex x", "T_f = 0.5\\,\\mathrm{s}, \\omega_P"]], {"T_f"})


# ---------------------------------------------------------------- the walk


def _ids(base: str) -> list[str]:
    with urllib.request.urlopen(f"{base}/api/scenarios", timeout=10) as r:
        return [sc["id"] for sc in json.loads(r.read())]


def _read(page, state: str, keys: set[str]) -> list[str]:
    """Problems of what the page shows now, each prefixed by the state it was read in."""
    keys |= set(page.evaluate(KEYS_JS))
    return [f"[{state}] {p}" for p in problems(page.evaluate(COLLECT_JS), keys)]


def _rerun(page, action) -> bool:
    """Do ``action`` (returns whether it changed anything) and wait for the new run."""
    seq = page.evaluate(SEQ_JS)
    if not action():
        return False
    page.wait_for_function(NEWER_JS, arg=seq, timeout=RESULT_TIMEOUT)
    return True


def _walk(page, base: str, sid: str, full: bool) -> list[str]:
    page.goto(f"{base}/scenario.html?id={sid}")
    page.wait_for_function(READY_JS, timeout=RESULT_TIMEOUT)
    found = [f"[layout] {p}" for p in scenario_layout_problems(page)]
    more = page.locator("[data-testid=description-more]")
    if more.is_visible():
        more.click()
    keys: set[str] = set()
    found += _read(page, "first run", keys)
    if _rerun(page, lambda: page.evaluate(MOVE_JS, 0)):
        found += _read(page, "slider at min", keys)
    if not full:
        return found
    if _rerun(page, lambda: page.evaluate(MOVE_JS, 370)):
        page.click("[data-testid=pin]")  # the pin's chip and its column of metrics
        page.wait_for_selector("[data-testid=pins] .pin-chip", timeout=5000)
        found += _read(page, "slider at 37 %, pinned", keys)
    presets = page.eval_on_selector_all("[data-testid=plant-preset] option",
                                        "(os) => os.map((o) => o.value)")
    for name in presets[1:]:
        if _rerun(page, lambda n=name: bool(page.select_option("[data-testid=plant-preset]", n))):
            found += _read(page, f"preset {name}", keys)
    return found


@pytest.mark.parametrize(("screen", "full"), [("desktop", True), ("phone", False)])
def test_every_scenario_page_is_japanese(server, browser, screen: str, full: bool) -> None:
    """Walk every scenario in Japanese; no key, array, TeX or English sentence shows, and
    the layout holds on this screen."""
    ids = _ids(server)
    assert len(ids) >= 25
    page = open_page(browser, server, f"/scenario.html?id={ids[0]}", screen, "ja")
    failures: list[str] = []
    t0 = time.monotonic()
    try:
        for sid in ids:
            try:
                found = _walk(page, server, sid, full)
            except Exception as exc:  # noqa: BLE001 - report every page
                failures.append(f"{sid}: walk failed ({type(exc).__name__}: {exc})"[:300])
                continue
            failures += [f"{sid} {f}" for f in dict.fromkeys(found)]
            if page.js_errors:
                failures.append(f"{sid}: {page.js_errors}")
                page.js_errors.clear()
    finally:
        page.context.close()
    elapsed = time.monotonic() - t0
    # the walk's time is reported, not asserted (speed is bench/'s business)
    print(f"walked {len(ids)} scenarios ({screen}) in {elapsed:.0f} s")
    assert not failures, f"{len(failures)} problems:\n" + "\n".join(failures)



def test_the_walk_sees_an_english_page(server, browser) -> None:
    """The same reading of an English page finds English sentences in the places the walk
    reads (description, facts, tables, plots, tooltips): the walk can fail."""
    page = open_page(browser, server, "/scenario.html?id=fig5.14", "desktop", "en")
    try:
        page.wait_for_function(READY_JS, timeout=RESULT_TIMEOUT)
        found = problems(page.evaluate(COLLECT_JS), set(page.evaluate(KEYS_JS)))
    finally:
        page.context.close()
    places = {line.split(":")[0].removeprefix("@title ") for line in found}
    assert len(found) > 20, found
    assert {"description", "facts", "metrics-table", "design-table", "params-panel"} <= places, (
        sorted(places))
    assert any(p.startswith("legend-") for p in places), sorted(places)
