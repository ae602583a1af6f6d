"""Browser tests of the open-loop frequency view, choice parameters and the scenario index.

Real server (``python -m app`` on a free port, temporary data dir), Debian Chromium through
Playwright. A time-kind scenario whose run returns ``frequency`` (open loop of a PI design)
shows a Bode and a Nyquist plot with the margins marked, and a margins table (current vs
lecture). Screenshots go to ``tests/artifacts/``.

Needs ``/usr/bin/chromium``; skipped without it.
"""

from __future__ import annotations

import json
import math
import re
import urllib.error
import urllib.request

from browser_support import (
    ARTIFACTS,
    BROWSER_MARKS,
    RESULT_TIMEOUT,
)

pytestmark = BROWSER_MARKS


def _get_json(url: str):
    """(status, body) of a GET; 404 and friends are returned, not raised."""
    try:
        with urllib.request.urlopen(url, timeout=10) as r:
            return r.status, json.loads(r.read())
    except urllib.error.HTTPError as e:
        return e.code, None


def _detail(server: str, sid: str) -> dict:
    status, detail = _get_json(f"{server}/api/scenarios/{sid}")
    assert status == 200, f"GET /api/scenarios/{sid} → {status}"
    return detail


TRACES_JS = """(sel) => {
  const div = document.querySelector(sel);
  const out = {};
  for (const tr of (div && div.data) || []) {
    const m = tr.meta || {};
    const key = [m.signal, m.part, m.role].filter((x) => x !== undefined).join(":");
    out[key] = Array.from(tr.y || []);
  }
  return out;
}"""

SEQ_JS = "(sel) => Number(document.querySelector(sel)?.dataset.seq ?? -1)"


def _wait_drawn(pg, sel: str, after: int | None = None) -> int:
    """Wait until ``sel`` shows a result (newer than ``after``) and the status is ready."""
    if after is None:
        pg.wait_for_function(f"(s) => ({SEQ_JS})(s) >= 0", arg=sel, timeout=RESULT_TIMEOUT)
    else:
        pg.wait_for_function(f"([s, a]) => ({SEQ_JS})(s) > a", arg=[sel, after],
                             timeout=RESULT_TIMEOUT)
    pg.wait_for_selector("[data-testid=status][data-state=ready]", timeout=RESULT_TIMEOUT)
    return pg.evaluate(SEQ_JS, sel)


def _num(text: str) -> float:
    """First number in a table cell: '61.9°' → 61.9, '4.00 (12.0 dB)' → 4.0, '∞' → inf."""
    text = text.replace("\u2212", "-").strip()
    if text.startswith("∞"):
        return math.inf
    m = re.search(r"-?\d+(?:\.\d+)?(?:×10[⁻⁰¹²³⁴⁵⁶⁷⁸⁹]+)?", text)
    assert m, f"no number in {text!r}"
    s = m.group(0)
    if "×10" in s:
        mant, exp = s.split("×10")
        exp = exp.translate(str.maketrans("⁻⁰¹²³⁴⁵⁶⁷⁸⁹", "-0123456789"))
        return float(mant) * 10 ** int(exp)
    return float(s)


def _margin(pg, key: str, col: str) -> float:
    return _num(pg.inner_text(f"[data-testid=margin-{key}-{col}]"))


def _max_diff(a, b) -> float:
    if len(a) != len(b):
        return math.inf
    return max((abs((x or 0.0) - (y or 0.0)) for x, y in zip(a, b, strict=True)), default=0.0)


def _shot(pg, name: str) -> None:
    """Screenshot with the frequency section in view (the sticky top bar stays on top)."""
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    pg.mouse.move(0, 0)
    pg.evaluate("""() => {
      const s = document.querySelector('[data-testid=freq-section]');
      if (s && !s.hidden) window.scrollTo(0, s.getBoundingClientRect().top + window.scrollY - 260);
    }""")
    pg.wait_for_timeout(300)
    pg.screenshot(path=str(ARTIFACTS / name))


def _check_frequency_view(pg) -> None:
    """Bode (magnitude + phase, log ω) and Nyquist plots are drawn with the marks."""
    assert pg.locator("[data-testid=freq-section]").is_visible()
    assert pg.locator("[data-testid=margins-table]").is_visible()
    bode = pg.evaluate(TRACES_JS, "[data-testid=plot-bode]")
    for key in ("L:magnitude:current", "L:phase:current", "L:magnitude:reference"):
        assert key in bode, list(bode)
    layout = pg.evaluate("""() => {
      const d = document.querySelector('[data-testid=plot-bode]');
      return {xtype: d.layout.xaxis.type, shapes: d.layout.shapes.length,
              notes: d.layout.annotations.map((a) => a.text)};
    }""")
    assert layout["xtype"] == "log"
    assert any("φ<sub>M</sub>" in n for n in layout["notes"]), layout["notes"]
    assert any("G<sub>M</sub>" in n for n in layout["notes"]), layout["notes"]
    nyq = pg.evaluate("""() => {
      const d = document.querySelector('[data-testid=plot-nyquist]');
      return {roles: d.data.map((t) => (t.meta || {}).role),
              anchor: d.layout.yaxis.scaleanchor};
    }""")
    for role in ("current", "reference", "critical", "unit-circle",
                 "current-w_gain_crossover", "current-w_phase_crossover"):
        assert role in nyq["roles"], nyq["roles"]
    assert nyq["anchor"] == "x"  # equal aspect


def _tune_t_c(pg, value: float, lecture_pm: float | None = None,
              lecture_gm: float | None = None) -> None:
    """Raise T_c: the current φ_M grows, the lecture column and lecture traces stay."""
    seq0 = pg.evaluate(SEQ_JS, "[data-testid=plot-bode]")
    pm0 = _margin(pg, "phase_margin_deg", "current")
    ref_pm0 = _margin(pg, "phase_margin_deg", "lecture")
    ref_gm0 = _margin(pg, "gain_margin", "lecture")
    before = pg.evaluate(TRACES_JS, "[data-testid=plot-bode]")
    pg.fill("[data-testid=param-T_c]", str(value))
    _wait_drawn(pg, "[data-testid=plot-bode]", seq0)
    after = pg.evaluate(TRACES_JS, "[data-testid=plot-bode]")
    pm1 = _margin(pg, "phase_margin_deg", "current")
    assert pm1 > pm0 + 1.0, (pm0, pm1)
    assert _margin(pg, "phase_margin_deg", "lecture") == ref_pm0
    assert _margin(pg, "gain_margin", "lecture") == ref_gm0
    if lecture_pm is not None:
        assert abs(ref_pm0 - lecture_pm) <= 0.1, ref_pm0
    if lecture_gm is not None:
        assert abs(ref_gm0 - lecture_gm) <= 0.1, ref_gm0
    assert _max_diff(after["L:magnitude:current"], before["L:magnitude:current"]) > 1e-3
    assert after["L:magnitude:reference"] == before["L:magnitude:reference"]
    assert "differs" in (pg.get_attribute("[data-margin=phase_margin_deg]", "class") or "")


# ---------------------------------------------------------------- tests


def test_fig3_4_frequency_view(server, page):
    """Test A: RC circuit with SIMC PI; lecture margins (3.18) φ_M = 61.9°, G_M = 4."""
    detail = _detail(server, "fig3.4")
    assert "T_c" in {p["name"] for p in detail.get("params", [])}
    page.goto(f"{server}/scenario.html?id=fig3.4")
    _wait_drawn(page, "[data-testid=plot-bode]")
    _wait_drawn(page, "[data-testid=plot-nyquist]")
    _check_frequency_view(page)
    assert abs(_margin(page, "phase_margin_deg", "lecture") - 61.9) <= 0.1
    assert abs(_margin(page, "gain_margin", "lecture") - 4.0) <= 0.1
    _tune_t_c(page, 4.0, lecture_pm=61.9, lecture_gm=4.0)
    _shot(page, "fig3_4_frequency.png")
    assert page.js_errors == []


def test_fig13_7_modified_imc(server, page):
    """Test B: disturbance response of modified IMC vs plain IMC; a parameter moves it."""
    detail = _detail(server, "fig13.7")
    info = {s["name"]: s for s in detail.get("signal_info", [])}
    out = detail.get("output_signal") or "y"
    assert out in info, list(info)
    panel = info[out].get("panel") or "main"
    ref_sig = detail.get("reference_signal")
    others = [n for n, s in info.items()
              if n not in (out, ref_sig) and (s.get("panel") or "main") == panel]
    compare = [n for n in others if n.startswith(f"{out}_")] or others
    assert compare, f"no comparison signal next to {out} in {list(info)}"
    params = {p["name"]: p for p in detail.get("params", [])}
    assert "e_max" in params, "fig13.7 tunes the modified IMC's feedback saturation"
    name = "e_max"
    spec = params[name]

    sel = f"[data-testid=plot-{panel}]"
    page.goto(f"{server}/scenario.html?id=fig13.7")
    seq0 = _wait_drawn(page, sel)
    before = page.evaluate(TRACES_JS, sel)
    assert f"{out}:current" in before, list(before)
    assert f"{compare[0]}:current" in before, list(before)

    v0 = spec["value"]
    lo = spec.get("min")
    hi = spec.get("max")
    new = v0 * 2 if v0 else 1.0
    if hi is not None and new > hi:
        new = (v0 + lo) / 2 if lo is not None else v0 / 2
    if lo is not None and new < lo:
        new = (v0 + hi) / 2 if hi is not None else lo
    page.fill(f"[data-testid=param-{name}]", f"{new:.6g}")
    _wait_drawn(page, sel, seq0)
    after = page.evaluate(TRACES_JS, sel)
    changed = [k for k in after if k.endswith(":current") and k in before
               and _max_diff(after[k], before[k]) > 1e-9]
    assert changed, f"moving {name} {v0} → {new:.6g} changed no current trace"
    if f"{out}:reference" in before:
        assert after[f"{out}:reference"] == before[f"{out}:reference"]
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    page.mouse.move(0, 0)
    page.screenshot(path=str(ARTIFACTS / "fig13_7.png"))
    assert page.js_errors == []


def test_fig6_8_frequency_and_choice(server, page):
    """Test C: fig6.8 shows the frequency section, finite G_M > 1; choices run live."""
    detail = _detail(server, "fig6.8")
    # the server's labels of the choice values when it sends them, else the page's own
    server_labels = next((p.get("choice_labels") for p in detail.get("params", [])
                          if p["name"] == "dead_time"), None)
    choices = ["true", "pade1", "pade2"]
    want_ja = ([server_labels[c]["ja"] for c in choices] if server_labels else
               ["実際のむだ時間 (Nサンプル遅延)", "1次パデ近似", "2次パデ近似"])
    want_en = ([server_labels[c]["en"] for c in choices] if server_labels else
               ["true N-sample delay", "1st-order Padé", "2nd-order Padé"])
    page.goto(f"{server}/scenario.html?id=fig6.8")
    seq0 = _wait_drawn(page, "[data-testid=plot-bode]")
    _wait_drawn(page, "[data-testid=plot-nyquist]")
    _check_frequency_view(page)
    gm = _margin(page, "gain_margin", "current")
    assert math.isfinite(gm) and gm > 1, gm
    assert "dB" in page.inner_text("[data-testid=margin-gain_margin-current]")
    assert page.inner_text("[data-testid=margin-phase_margin_deg-current]").strip().endswith("°")
    wp = _margin(page, "w_gain_crossover", "current")
    wq = _margin(page, "w_phase_crossover", "current")
    assert 0 < wp < wq
    # margins are in their own table, not repeated in the design table
    assert page.locator("[data-design=margins]").count() == 0

    # a choice parameter: human labels, a live run on change
    sel = "[data-testid=param-dead_time]"
    labels = page.eval_on_selector(sel, "(s) => Array.from(s.options).map((o) => o.text)")
    assert labels == want_ja, labels
    main_seq = page.evaluate(SEQ_JS, "[data-testid=plot-main]")
    page.select_option(sel, "pade1")
    _wait_drawn(page, "[data-testid=plot-main]", main_seq)
    assert "changed" in page.get_attribute("[data-testid=row-dead_time]", "class")
    seq1 = _wait_drawn(page, "[data-testid=plot-bode]", seq0)
    page.select_option(sel, "true")
    _wait_drawn(page, "[data-testid=plot-bode]", seq1)

    # the flow of test A on a scenario that exists now: larger T_c → larger φ_M
    _tune_t_c(page, 3.0)
    _shot(page, "fig6_8_frequency.png")

    # English labels
    page.click("[data-testid=lang-toggle]")
    page.wait_for_function("() => document.querySelector('#freq-heading').innerText"
                           ".includes('Open-loop')")
    assert "phase margin" in page.inner_text("[data-testid=margins-table]")
    labels = page.eval_on_selector(sel, "(s) => Array.from(s.options).map((o) => o.text)")
    assert labels == want_en, labels
    page.click("[data-testid=lang-toggle]")
    assert page.js_errors == []


def test_time_scenario_without_frequency_hides_section(server, page):
    """A time scenario without ``frequency`` (fig5.14) shows no frequency section."""
    page.goto(f"{server}/scenario.html?id=fig5.14")
    _wait_drawn(page, "[data-testid=plot-main]")
    assert page.locator("[data-testid=freq-section]").is_hidden()
    assert page.js_errors == []


def _fake_list() -> list[dict]:
    """~35 scenarios over chapters 1–6 and 12–14 plus a paper, in shuffled order."""
    figs = {1: ["1.3", "1.5"], 2: ["2.4", "2.10", "2.7"], 3: ["3.7", "3.4", "3.10"],
            4: ["4.7", "4.12", "4.14", "4.16"], 5: ["5.3", "5.6", "5.8", "5.10", "5.12", "5.14"],
            6: ["6.4", "6.5", "6.8"], 12: ["12.3", "12.5", "12.8"],
            13: ["13.4", "13.7", "13.10", "13.12"], 14: ["14.3", "14.11", "14.6", "14.9"]}
    out = [{"id": "parallel-fig11", "figures": ["parallel-fig11"], "chapter": None,
            "method": "pi", "kind": "time", "title": {"ja": "論文", "en": "paper"}}]
    for ch in (14, 3, 1, 13, 6, 2, 12, 5, 4):
        for f in figs[ch]:
            out.append({"id": f"fig{f}", "figures": [f], "chapter": ch, "method": "simc_pi",
                        "kind": "frequency" if f == "4.16" else "time",
                        "title": {"ja": f"図 {f} のシナリオ", "en": f"scenario of fig. {f}"},
                        "params": [], "signals": []})
    return out


def test_index_many_chapters(server, page):
    """The index orders chapters and figures numerically and offers a chapter jump list."""
    fake = _fake_list()
    page.route("**/api/scenarios", lambda route: route.fulfill(
        status=200, content_type="application/json", body=json.dumps(fake)))
    page.goto(f"{server}/")
    page.wait_for_selector("[data-testid=scenario-link-fig14\\.11]")
    ids = page.eval_on_selector_all("section.chapter", "(els) => els.map((e) => e.dataset.testid)")
    assert ids == [f"chapter-{n}" for n in (1, 2, 3, 4, 5, 6, 12, 13, 14)] + ["chapter-other"]
    links = page.eval_on_selector_all("[data-testid=chapter-3] a.scenario-link",
                                      "(els) => els.map((e) => e.dataset.testid)")
    assert links == ["scenario-link-fig3.4", "scenario-link-fig3.7", "scenario-link-fig3.10"]
    assert "第13章" in page.inner_text("[data-testid=chapter-13] h2")
    assert page.locator("[data-testid=chapter-nav] a").count() == 10
    assert page.locator("a.scenario-link").count() == len(fake)
    page.click("[data-testid=chapter-chip-13]")
    page.wait_for_function("() => location.hash === '#chapter-13'")
    page.fill("[data-testid=filter]", "13.")
    page.wait_for_function("() => document.querySelectorAll('a.scenario-link').length === 4")
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    page.fill("[data-testid=filter]", "")
    page.wait_for_timeout(100)
    page.evaluate("() => window.scrollTo(0, 0)")
    page.screenshot(path=str(ARTIFACTS / "index_many.png"), full_page=True)
    assert page.js_errors == []
