"""The scenario page's tools, driven in Chromium against the real server: fig5.14 at a phone
and a desktop, in Japanese (and English for the URL state and the figure exports).

* URL state: parameters and the preset in the query string (frontend/lab/urlstate.js:
  ``?id=fig5.14&T_f=2&T=0.3&plant.preset=apparatus``) set the controls, and the run the
  page draws is the run ``POST /api/scenarios/fig5.14/run`` computes for those values; a
  slider moved writes the URL, a reload keeps the values, back/forward restore them.
* Pins: a pinned run is listed and gets its own column of metrics (its values, not the
  current run's) until it is unpinned.
* CSV: the file holds every trace (current run, lecture, pins) with the API's samples and
  comment lines naming the scenario and the parameters.
* SVG/PNG: one figure with the title, figure number, parameter lines, the key and one plot
  per panel; the PNG is the figure's width in device pixels and shows something.
* The description's equations are typeset by KaTeX, no TeX source is left as text.
"""

from __future__ import annotations

import base64
import json
import math
import re
import urllib.parse
import urllib.request
import xml.etree.ElementTree as ET
from typing import Any

import pytest
from browser_layout import no_horizontal_overflow, open_page
from browser_support import ARTIFACTS, BROWSER_MARKS, RESULT_TIMEOUT

pytestmark = BROWSER_MARKS

SID = "fig5.14"
# parameters different from the lecture's (T = 0.5 s, T_f = 0.5 s) and the apparatus preset
QUERY_PARAMS = {"T_f": 2.0, "T": 0.3}
QUERY_PRESET = "apparatus"
QUERY = "&".join([f"id={SID}", *(f"{k}={v:g}" for k, v in QUERY_PARAMS.items()),
                  f"plant.preset={QUERY_PRESET}"])

READY_JS = ("() => document.querySelector('[data-testid=status]')?.dataset.state === 'ready'"
            " && Number(document.querySelector('[data-testid=plots]')?.dataset.seq) >= 0")
SEQ_JS = "() => Number(document.querySelector('[data-testid=plots]').dataset.seq)"
NEWER_JS = ("(s) => Number(document.querySelector('[data-testid=plots]').dataset.seq) > s"
            " && document.querySelector('[data-testid=status]').dataset.state === 'ready'")
# the drawn run (what the plots and tables show), without the long arrays
RUN_JS = """() => {
  const r = window.labScenario.state.result;
  return { params: r.params, plant: r.plant, metrics: r.metrics, n: r.t.length,
           refMetrics: r.reference ? r.reference.metrics : null };
}"""
# move a slider to a position (0…1000) as a finger does: input events, then change
MOVE_JS = """([sel, pos]) => {
  const s = document.querySelector(sel);
  s.value = String(pos);
  s.dispatchEvent(new Event('input', { bubbles: true }));
  s.dispatchEvent(new Event('change', { bubbles: true }));
}"""
CASES = [("desktop", "ja"), ("phone", "ja"), ("desktop", "en")]
# an element's text with each typeset formula as its TeX source (KaTeX's annotation)
PLAIN_JS = """(sel) => {
  const el = document.querySelector(sel).cloneNode(true);
  for (const k of el.querySelectorAll('.katex')) {
    const tex = k.querySelector('annotation[encoding="application/x-tex"]');
    k.replaceWith(tex ? tex.textContent : '');
  }
  return el.textContent.replace(/\\s+/g, ' ').trim();
}"""


# ---------------------------------------------------------------- helpers


def _post_run(server: str, sid: str, body: dict[str, Any]) -> dict[str, Any]:
    req = urllib.request.Request(f"{server}/api/scenarios/{sid}/run",
                                 data=json.dumps(body).encode(),
                                 headers={"Content-Type": "application/json"})
    with urllib.request.urlopen(req, timeout=60) as r:
        return json.loads(r.read())


def _detail(server: str, sid: str) -> dict[str, Any]:
    with urllib.request.urlopen(f"{server}/api/scenarios/{sid}", timeout=10) as r:
        return json.loads(r.read())


def _wait_ready(page) -> int:
    page.wait_for_function(READY_JS, timeout=RESULT_TIMEOUT)
    return page.evaluate(SEQ_JS)


def _move(page, testid: str, pos: int) -> int:
    """Move slider ``testid`` to ``pos`` and wait until the new run is drawn; its seq."""
    seq = page.evaluate(SEQ_JS)
    page.eval_on_selector(f"[data-testid='{testid}']", "(s) => s.scrollIntoView({block: 'center'})")
    page.evaluate(MOVE_JS, [f"[data-testid='{testid}']", pos])
    page.wait_for_function(NEWER_JS, arg=seq, timeout=RESULT_TIMEOUT)
    return page.evaluate(SEQ_JS)


def _log_pos(v: float, lo: float, hi: float) -> int:
    """The slider position of ``v`` on a log slider (frontend/controls.js, 1000 steps)."""
    return round((math.log(v) - math.log(lo)) / (math.log(hi) - math.log(lo)) * 1000)


def _same(a: Any, b: Any, rel: float = 1e-9) -> bool:
    """Numbers equal within ``rel`` (None/NaN as None), anything else equal."""
    if isinstance(a, bool) or isinstance(b, bool) or a is None or b is None:
        return a == b
    if isinstance(a, int | float) and isinstance(b, int | float):
        return math.isclose(a, b, rel_tol=rel, abs_tol=1e-15)
    return a == b


def _diff_metrics(page_m: dict[str, Any], api_m: dict[str, Any]) -> list[str]:
    keys = set(page_m) | set(api_m)
    return [f"{k}: page {page_m.get(k)!r} vs API {api_m.get(k)!r}" for k in sorted(keys)
            if not _same(page_m.get(k), api_m.get(k))]


def _input_value(page, name: str) -> float:
    return float(page.input_value(f"[data-testid='param-{name}']"))


def _cell_number(text: str) -> float:
    """The number a metrics cell shows: '8.23 s', '−9.60×10⁻⁵ m', '0 %'."""
    sup = str.maketrans("⁻⁰¹²³⁴⁵⁶⁷⁸⁹", "-0123456789")
    s = text.replace("\u2212", "-").strip()
    m = re.match(r"(-?\d+(?:\.\d+)?)(?:×10([⁻⁰¹²³⁴⁵⁶⁷⁸⁹]+))?", s)
    assert m, f"no number in {text!r}"
    return float(m.group(1)) * (10 ** int(m.group(2).translate(sup)) if m.group(2) else 1)


def _query(page) -> dict[str, str]:
    return dict(urllib.parse.parse_qsl(urllib.parse.urlparse(page.url).query))


def _download(page, testid: str) -> tuple[str, bytes]:
    """Press an export button; the suggested file name and the bytes of the download."""
    with page.expect_download(timeout=RESULT_TIMEOUT) as info:
        page.click(f"[data-testid='{testid}']")
    dl = info.value
    path = dl.path()
    assert path, f"{testid}: download failed ({dl.failure()})"
    with open(path, "rb") as f:
        return dl.suggested_filename, f.read()


def _close(page) -> None:
    errors = list(page.js_errors)
    page.context.close()
    assert errors == [], errors


# ---------------------------------------------------------------- URL state


@pytest.mark.parametrize(("screen", "lang"), CASES)
def test_query_string_sets_the_run_and_follows_the_sliders(server, browser, screen, lang):
    """Query → controls and the API's run; slider → URL; back/forward and reload restore."""
    detail = _detail(server, SID)
    specs = {p["name"]: p for p in detail["params"]}
    page = open_page(browser, server, f"/scenario.html?{QUERY}", screen, lang)
    try:
        _wait_ready(page)
        # the controls show the query's values, the slider at their place
        for name, v in QUERY_PARAMS.items():
            assert _input_value(page, name) == v
            pos = int(page.input_value(f"[data-testid='slider-{name}']"))
            assert pos == _log_pos(v, specs[name]["min"], specs[name]["max"]), name
        assert page.input_value("[data-testid=plant-preset]") == QUERY_PRESET
        # the drawn run is the API's run of the same request
        run = page.evaluate(RUN_JS)
        assert run["params"]["T_f"] == 2.0 and run["params"]["T"] == 0.3
        assert run["plant"]["preset"] == QUERY_PRESET
        api = _post_run(server, SID, {"params": QUERY_PARAMS, "plant": {"preset": QUERY_PRESET},
                                      "with_reference": True})
        assert _diff_metrics(run["metrics"], api["metrics"]) == []
        assert _diff_metrics(run["refMetrics"], api["reference"]["metrics"]) == []
        # … and the table shows those numbers (3 significant digits)
        for key in ("settling_time", "rise_time", "iae"):
            shown = _cell_number(page.inner_text(f"[data-testid='metric-{key}-current']"))
            assert shown == pytest.approx(api["metrics"][key], rel=6e-3), key
        # the lecture's run differs (T_f = 2 s is slower): the comparison is not vacuous
        assert api["metrics"]["settling_time"] > 1.1 * api["reference"]["metrics"]["settling_time"]

        # a slider moved: the URL carries the new value (a new history entry)
        spec = specs["T_f"]
        before_len = page.evaluate("() => history.length")
        _move(page, "slider-T_f", 250)
        new_tf = _input_value(page, "T_f")
        assert new_tf != 2.0
        page.wait_for_function("(v) => new URLSearchParams(location.search).get('T_f') === v",
                               arg=f"{new_tf:g}", timeout=5000)
        q = _query(page)
        assert float(q["T_f"]) == new_tf and float(q["T"]) == 0.3
        assert q["plant.preset"] == QUERY_PRESET and q["id"] == SID
        assert page.evaluate("() => history.length") == before_len + 1
        assert page.evaluate(RUN_JS)["params"]["T_f"] == new_tf
        assert spec["min"] <= new_tf <= spec["max"]

        # back: the query's values again, and their run
        seq = page.evaluate(SEQ_JS)
        page.go_back()
        page.wait_for_function(NEWER_JS, arg=seq, timeout=RESULT_TIMEOUT)
        assert _query(page)["T_f"] == "2"
        assert _input_value(page, "T_f") == 2.0
        assert _diff_metrics(page.evaluate(RUN_JS)["metrics"], api["metrics"]) == []
        # forward: the moved value again
        seq = page.evaluate(SEQ_JS)
        page.go_forward()
        page.wait_for_function(NEWER_JS, arg=seq, timeout=RESULT_TIMEOUT)
        assert _input_value(page, "T_f") == new_tf
        moved = page.evaluate(RUN_JS)

        # reload: the same values, the same run
        page.reload()
        _wait_ready(page)
        assert _input_value(page, "T_f") == new_tf and _input_value(page, "T") == 0.3
        assert page.input_value("[data-testid=plant-preset]") == QUERY_PRESET
        assert _diff_metrics(page.evaluate(RUN_JS)["metrics"], moved["metrics"]) == []
        assert no_horizontal_overflow(page) == []
    finally:
        _close(page)


def test_bad_query_values_are_named_and_ignored(server, browser):
    """An out-of-range value in the URL is not used: the lecture's value runs, and the page
    says which value it ignored until the link is written anew."""
    page = open_page(browser, server, f"/scenario.html?id={SID}&T_f=99&T=0.3", "desktop", "ja")
    try:
        _wait_ready(page)
        assert _input_value(page, "T_f") == 0.5  # the lecture's
        assert _input_value(page, "T") == 0.3
        # still said once the run is drawn: which value, by its label and as in the link
        box = page.locator("[data-testid=url-warning]")
        assert box.is_visible()
        text = box.inner_text()
        assert "IMC フィルタ時定数" in text and "T_f=99" in text, text
        assert "T=" not in text
        assert page.evaluate(RUN_JS)["params"]["T_f"] == 0.5
        # a change writes the link anew, without the ignored value: the warning goes
        _move(page, "slider-T", 600)
        page.wait_for_function("() => !new URLSearchParams(location.search).has('T_f')",
                               timeout=5000)
        assert box.is_hidden()
    finally:
        _close(page)


# ---------------------------------------------------------------- pins


@pytest.mark.parametrize("screen", ["desktop", "phone"])
def test_pin_compares_a_run_until_unpinned(server, browser, screen):
    """A pin lists its run's parameters and adds its metrics column; unpin removes both."""
    page = open_page(browser, server, f"/scenario.html?id={SID}&T_f=2", screen, "ja")
    try:
        _wait_ready(page)
        pinned = page.evaluate(RUN_JS)
        assert page.locator("[data-testid=pins]").is_hidden()
        page.click("[data-testid=pin]")
        chip = page.locator("[data-testid=pin-1]")
        chip.wait_for(state="visible", timeout=5000)
        assert page.locator("[data-testid=pins]").is_visible()
        text = page.evaluate(PLAIN_JS, "[data-testid=pin-1] .pin-text")
        assert text.startswith("ピン 1: "), text
        assert re.search(r"T_f = 2\\?,?\s*(\\mathrm\{s\}|s)", text), text  # what was changed
        summary = page.evaluate("() => window.labScenario.state.pins[0].summary")
        assert summary == "T_f = 2 s", summary
        # the pinned run stays while the current one changes
        _move(page, "slider-T_f", 100)
        current = page.evaluate(RUN_JS)
        assert current["params"]["T_f"] != pinned["params"]["T_f"]
        head = page.eval_on_selector_all("[data-testid=metrics-table] thead th",
                                         "(ths) => ths.map((th) => th.textContent.trim())")
        assert len(head) == 4 and head[-1].endswith("ピン 1"), head
        for key in ("settling_time", "rise_time", "iae"):
            cell = page.inner_text(f"[data-testid='metric-{key}-pin1']")
            assert _cell_number(cell) == pytest.approx(pinned["metrics"][key], rel=6e-3), key
            now = page.inner_text(f"[data-testid='metric-{key}-current']")
            assert _cell_number(now) == pytest.approx(current["metrics"][key], rel=6e-3), key
        assert not _same(pinned["metrics"]["iae"], current["metrics"]["iae"], rel=1e-3)
        # the pin is drawn in the output plot
        roles = page.evaluate("() => [...document.querySelector('[data-testid=plot-main]').data]"
                              ".map((t) => t.meta && t.meta.role)")
        assert "pin" in roles
        assert no_horizontal_overflow(page) == []
        # unpin
        page.click("[data-testid=unpin-1]")
        page.wait_for_function("() => !document.querySelector("
                               "'[data-testid=\"metric-iae-pin1\"]')", timeout=5000)
        assert page.locator("[data-testid=pins]").is_hidden()
        roles = page.evaluate("() => [...document.querySelector('[data-testid=plot-main]').data]"
                              ".map((t) => t.meta && t.meta.role)")
        assert "pin" not in roles
    finally:
        _close(page)


# ---------------------------------------------------------------- CSV


def _close_to(a: float | None, b: float | None, scale: float) -> bool:
    """Equal within float32 precision (relative to the value, or to its column's scale)."""
    if a is None or b is None:
        return a is None and b is None
    return abs(a - b) <= 1.2e-7 * max(abs(b), 1e-6 * scale)


def _parse_csv(text: str) -> tuple[dict[str, str], list[str], list[list[float | None]]]:
    meta: dict[str, str] = {}
    header: list[str] = []
    rows: list[list[float | None]] = []
    for line in text.splitlines():
        if line.startswith("# "):
            key, _, value = line[2:].partition(": ")
            meta[key] = value
        elif not header:
            header = line.split(",")
        elif line:
            rows.append([float(c) if c else None for c in line.split(",")])
    return meta, header, rows


@pytest.mark.parametrize("screen", ["desktop", "phone"])
def test_csv_holds_every_trace_of_the_api_runs(server, browser, screen):
    """CSV export: current run, lecture and a pin, each column the API's samples."""
    page = open_page(browser, server, f"/scenario.html?id={SID}&T_f=2", screen, "ja")
    try:
        _wait_ready(page)
        page.click("[data-testid=pin]")
        _move(page, "slider-T_f", 100)
        new_tf = _input_value(page, "T_f")
        n_points = page.evaluate("() => window.labScenario.maxPoints")
        name, data = _download(page, "export-csv")
    finally:
        _close(page)
    assert name.startswith(f"{SID}_") and name.endswith(".csv"), name
    meta, header, rows = _parse_csv(data.decode("utf-8"))

    current = _post_run(server, SID, {"params": {"T_f": new_tf}, "plant": {"preset": "ideal"},
                                      "max_points": n_points, "with_reference": True})
    pin = _post_run(server, SID, {"params": {"T_f": 2.0}, "plant": {"preset": "ideal"},
                                  "max_points": n_points})
    groups = {"": current, "lecture:": current["reference"], "pin1:": pin}
    signals = list(current["signals"])
    assert signals[:3] == ["r", "y", "v"]
    assert header == [f"{g}{c}" for g in groups for c in ["t", *signals]]
    n = max(len(run["t"]) for run in groups.values())
    assert len(current["t"]) == n and 100 < n <= n_points
    assert len(rows) == n and all(len(row) == len(header) for row in rows)
    cols = list(zip(*rows, strict=True))
    bad: list[str] = []
    for prefix, run in groups.items():
        for c in ["t", *signals]:
            want = run["t"] if c == "t" else run["signals"][c]
            got = cols[header.index(f"{prefix}{c}")]
            scale = max((abs(v) for v in want if v is not None), default=1.0)
            wrong = [i for i, (a, b) in enumerate(zip(got, want, strict=False))
                     if not _close_to(a, b, scale)]
            if wrong:
                i = wrong[0]
                bad.append(f"{prefix}{c}: {len(wrong)} cells differ, [{i}] {got[i]} vs {want[i]}")
    assert bad == []
    # the pin is the run before the slider moved: its output differs from the current one
    assert cols[header.index("pin1:y")] != cols[header.index("y")]
    # what was run
    assert meta["scenario"] == SID and meta["figure"] == "5.14"
    assert json.loads(meta["params"]) == current["params"]
    assert json.loads(meta["params"])["T_f"] == new_tf
    assert json.loads(meta["lecture params"]) == current["reference"]["params"]
    assert json.loads(meta["pin1 params"])["T_f"] == 2.0
    assert json.loads(meta["plant"])["preset"] == "ideal"
    units = meta["units"].split(",")
    assert len(units) == len(header)
    assert units[header.index("t")] == "s" and units[header.index("y")] == "m"
    assert units[header.index("pin1:v")] == "m/s"


# ---------------------------------------------------------------- SVG / PNG

SVG_NS = "{http://www.w3.org/2000/svg}"
STRINGS_JS = """async (keys) => {
  const i18n = await import('/i18n.js');
  return keys.map((k) => i18n.t(k));
}"""
# decode a PNG in the page: its size and the share of non-white pixels per horizontal band
PNG_INK_JS = """async ([b64, bands]) => {
  const img = new Image();
  await new Promise((ok, bad) => { img.onload = ok; img.onerror = bad;
    img.src = 'data:image/png;base64,' + b64; });
  const c = document.createElement('canvas');
  c.width = img.naturalWidth; c.height = img.naturalHeight;
  const ctx = c.getContext('2d');
  ctx.drawImage(img, 0, 0);
  const ink = bands.map(([y0, y1]) => {
    const h = Math.max(1, Math.round(y1 - y0));
    const d = ctx.getImageData(0, Math.round(y0), c.width, h).data;
    let n = 0;
    for (let i = 0; i < d.length; i += 4) if (d[i] < 200 || d[i + 1] < 200 || d[i + 2] < 200) n++;
    return n / (d.length / 4);
  });
  return { width: img.naturalWidth, height: img.naturalHeight, ink };
}"""


def _png_size(data: bytes) -> tuple[int, int]:
    assert data[:8] == b"\x89PNG\r\n\x1a\n", data[:8]
    assert data[12:16] == b"IHDR"
    return int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")


def _svg_text(el: ET.Element) -> str:
    """The text of an SVG <text> in plain notation: a subscript tspan as _x, superscript ^x."""
    out = el.text or ""
    for child in el:
        mark = {"sub": "_", "super": "^"}.get(child.get("baseline-shift", ""), "")
        out += mark + _svg_text(child) + (child.tail or "")
    return out


def _header_text(root: ET.Element) -> str:
    """The text of the figure's own header (the <text> elements outside the plots)."""
    return " ".join(_svg_text(el) for el in root if el.tag == f"{SVG_NS}text")


@pytest.mark.parametrize(("screen", "lang"), CASES)
def test_svg_and_png_export_the_figure(server, browser, screen, lang):
    """SVG: title, figure number, name = value lines, key and one plot per panel.
    PNG: the same figure, 1000 px × devicePixelRatio wide, with ink in every plot."""
    detail = _detail(server, SID)
    page = open_page(browser, server, f"/scenario.html?id={SID}&T_f=2", screen, lang)
    try:
        _wait_ready(page)
        page.click("[data-testid=pin]")
        page.wait_for_selector("[data-testid=pin-1]", timeout=5000)
        panels = page.eval_on_selector_all("[data-testid=plots] .js-plotly-plot",
                                           "(ds) => ds.map((d) => d.dataset.testid)")
        assert panels == ["plot-main", "plot-input", "plot-voltage"]
        fig_id = page.inner_text("[data-testid=title] .fig-id")
        keys = page.evaluate(STRINGS_JS, ["plots.key.current", "plots.key.reference",
                                          "plots.key.r", "plant.preset", "pins.label"])
        name, data = _download(page, "export-svg")
        assert name.startswith(f"{SID}_") and name.endswith(".svg"), name
        root = ET.fromstring(data.decode("utf-8"))  # well-formed XML
        assert root.tag == f"{SVG_NS}svg" and root.get("width") == "1000"
        height = int(root.get("height"))
        head = _header_text(root)
        # title with the figure number, in the page's language
        first = _svg_text(next(el for el in root if el.tag == f"{SVG_NS}text"))
        assert first == f"{fig_id} {detail['title'][lang]}"  # "v_0": v with a subscript 0
        assert fig_id == ("図 5.14" if lang == "ja" else "Fig. 5.14")
        # one name = value per parameter (the symbols as subscripts), the changed one marked
        assert "T_f = 2 s *" in head, head
        assert "v_max = 0.015 m/s" in head and "omega = 0.25" not in head, head
        for p in detail["params"]:
            name = {"omega": "ω", "a0": "a0"}.get(p["name"], p["name"])
            assert re.search(rf"(^|[ :,]){re.escape(name)} = ", head), p["name"]
        assert f"?id={SID}&T_f=2" in head  # the link as it is, no subscript in it
        assert f"{keys[3]}: {detail['preset_labels']['ideal'][lang]}" in head
        # the key: line styles, the reference, the pin
        for label in keys[:3]:
            assert label in head, label
        assert keys[4].replace("{n}", "1") in head
        # one plot per panel, stacked below the header, each a plotly figure of its traces
        plots = [el for el in root if el.tag == f"{SVG_NS}svg"]
        assert len(plots) == len(panels)
        ys = [float(el.get("y")) for el in plots]
        assert ys == sorted(ys) and ys[0] > 60
        heights = [float(el.get("height")) for el in plots]
        assert ys[-1] + heights[-1] <= height
        for el in plots:
            assert len(el.findall(f".//{SVG_NS}path")) > 5
        main_text = " ".join(t for el in plots[0].iter() for t in [el.text or ""] if t.strip())
        assert "[m]" in main_text, main_text[:300]

        dpr = page.evaluate("() => window.devicePixelRatio")
        name, png = _download(page, "export-png")
        assert name.endswith(".png"), name
        w, h = _png_size(png)
        assert w == round(1000 * dpr)
        assert h == math.ceil(height * dpr) or abs(h - height * dpr) <= 1
        assert h > max(heights) * dpr
        bands = [[0, ys[0] * dpr]] + [[y * dpr, (y + ph) * dpr] for y, ph in zip(ys, heights,
                                                                              strict=True)]
        decoded = page.evaluate(PNG_INK_JS, [base64.b64encode(png).decode(), bands])
        assert (decoded["width"], decoded["height"]) == (w, h)
        # the header's text and every plot's lines are drawn (not a blank canvas)
        assert all(0.005 < ink < 0.6 for ink in decoded["ink"]), decoded["ink"]
        ARTIFACTS.mkdir(parents=True, exist_ok=True)
        (ARTIFACTS / f"scenario_export_{screen}_{lang}.png").write_bytes(png)
    finally:
        _close(page)


# ---------------------------------------------------------------- equations

# the text a reader sees in an element: KaTeX's MathML copy (screen readers) left out
SEEN_TEXT_JS = """(sel) => {
  const el = document.querySelector(sel).cloneNode(true);
  for (const m of el.querySelectorAll('.katex-mathml')) m.remove();
  return el.textContent;
}"""
TEX_JS = """(sel) => [...document.querySelectorAll(sel + ' .katex annotation')]
  .map((a) => a.textContent)"""


@pytest.mark.parametrize("sid", ["fig5.14", "fig3.4"])
@pytest.mark.parametrize("screen", ["desktop", "phone"])
def test_description_equations_are_typeset(server, browser, screen, sid):
    """The description's formulas are KaTeX: no TeX source and no plain a_b left as text."""
    page = open_page(browser, server, f"/scenario.html?id={sid}", screen, "ja")
    try:
        _wait_ready(page)
        more = page.locator("[data-testid=description-more]")
        if more.is_visible():  # a phone shows the first lines; the rest one tap away
            more.click()
            page.wait_for_function("() => document.querySelector('[data-testid=description]')"
                                   ".classList.contains('expanded')", timeout=5000)
        sel = "[data-testid=description]"
        assert page.locator(f"{sel} .katex-error").count() == 0
        tex = page.evaluate(TEX_JS, sel)
        seen = page.evaluate(SEEN_TEXT_JS, sel)
        assert len(tex) >= 3, tex
        for raw in ("\\frac", "_{", "^{", "\\mathrm", "\\,"):
            assert raw not in seen, f"{raw!r} shown as text: {seen}"
        left = re.findall(r"\b[A-Za-z]_[A-Za-z0-9]+\b", seen)
        assert left == [], f"plain subscripts left as text: {left}"
        if sid == "fig5.14":
            # C_0 = 1/(T_f s + 1) (5.24) as one formula, the number with its unit
            assert "C_0 = 1/(T_f s + 1)" in tex, tex
            assert "T_f = 0.5\\,\\mathrm{s}" in tex, tex
            assert any(t.startswith("P_") for t in tex), tex
            assert page.locator("[data-testid=title] .katex").count() >= 1  # v_0
        else:
            assert any("T_c" in t or "T_{c}" in t for t in tex), tex
        # the typeset formulas are inside the page width, readable (not collapsed)
        boxes = page.eval_on_selector_all(f"{sel} .katex-html", "(ks) => ks.map((k) => {"
                                          " const r = k.getBoundingClientRect();"
                                          " return [r.width, r.height, r.right]; })")
        width = page.evaluate("() => document.documentElement.clientWidth")
        assert all(w > 4 and h > 8 and right <= width + 1 for w, h, right in boxes), boxes
    finally:
        _close(page)


def test_an_unstable_design_says_which_lecture_facts_do_not_apply(server, browser):
    """fig. 5.14 with T = 1e−4 (the sampled loop is unstable, issue 9): the page marks the
    run unstable and the lecture's "converges"/"no overshoot" facts say they do not apply
    instead of "as in the lecture"; at T = 0.5 they are compared again."""
    page = open_page(browser, server, "/scenario.html?id=fig5.14&T=0.0001", "desktop", "ja")
    try:
        _wait_ready(page)
        assert "不安定" in page.inner_text("[data-testid=metric-stable-current]")
        for fid in ("converges", "no_overshoot"):
            why = page.locator(f"[data-testid=fact-{fid}-why]")
            assert why.is_visible(), fid
            assert "不安定" in why.inner_text(), fid
        page.goto(f"{server}/scenario.html?id=fig5.14&T=0.5")
        _wait_ready(page)
        assert page.locator("[data-testid=fact-converges-why]").count() == 0
        assert page.js_errors == []
    finally:
        _close(page)


DRAG_ONLY_JS = """([sel, pos]) => {
  const s = document.querySelector(sel);
  s.value = String(pos);
  s.dispatchEvent(new Event('input', { bubbles: true }));
}"""
RELEASE_JS = ("(sel) => document.querySelector(sel)"
              ".dispatchEvent(new Event('change', { bubbles: true }))")


def test_a_drag_runs_coarse_and_the_release_in_full(server, browser):
    """While a slider is dragged the runs come with 400 points (a class dragging at once
    costs the server a quarter of the bytes); letting go redraws the same values in full."""
    page = open_page(browser, server, f"/scenario.html?id={SID}", "desktop", "en")
    page.wait_for_function(READY_JS, timeout=RESULT_TIMEOUT)
    full = page.evaluate(RUN_JS)["n"]
    assert full > 400
    sel = "[data-testid='slider-T_f']"
    page.eval_on_selector(sel, "(s) => s.scrollIntoView({block: 'center'})")
    seq = page.evaluate(SEQ_JS)
    page.evaluate(DRAG_ONLY_JS, [sel, 300])
    page.wait_for_function(NEWER_JS, arg=seq, timeout=RESULT_TIMEOUT)
    during = page.evaluate(RUN_JS)
    assert during["n"] <= 400 and during["params"]["T_f"] != 0.5
    seq = page.evaluate(SEQ_JS)
    page.evaluate(RELEASE_JS, sel)
    page.wait_for_function(NEWER_JS, arg=seq, timeout=RESULT_TIMEOUT)
    after = page.evaluate(RUN_JS)
    assert after["n"] == full and after["params"]["T_f"] == during["params"]["T_f"]
    assert after["metrics"] == during["metrics"]  # measured on the full run either way
    assert not page.js_errors, page.js_errors
    page.context.close()


TRACE_SIGNALS_JS = """(sel) => { const d = document.querySelector(sel);
  return d && d.data ? [...d.data].map((t) => t.meta && t.meta.signal) : null; }"""


@pytest.mark.parametrize(("screen", "lang"), [("desktop", "ja"), ("phone", "en")])
def test_an_identified_number_shows_the_twins_true_value(server, browser, screen, lang):
    """Issue 16: under the 'apparatus' preset fig. 4.7's identified k and dead zone stand
    beside the lecture's printed number and the simulated drive's true value; fig. 12.5's
    calibration curve draws the twin sensor's true characteristic beside the fit."""
    page = open_page(browser, server, "/scenario.html?id=fig4.7&plant.preset=apparatus",
                     screen, lang)
    try:
        _wait_ready(page)
        truth = page.inner_text("[data-testid=fact-k-truth]")
        word = "双子の装置の真値" if lang == "ja" else "twin apparatus's true value"
        assert word in truth and "0.0843" in truth, truth  # the running gain, fitted once
        assert "0.1" in page.inner_text("[data-testid=fact-dead_zone-truth]")
        assert page.locator("[data-testid=fact-k-now]").is_visible()
        assert no_horizontal_overflow(page) == []
        page.goto(f"{server}/scenario.html?id=fig4.7")  # ideal: the facts are not about it
        _wait_ready(page)
        assert page.locator("[data-testid=fact-k-truth]").count() == 0
        page.goto(f"{server}/scenario.html?id=fig12.5&plant.preset=apparatus")
        _wait_ready(page)
        page.wait_for_selector("[data-testid=plot-calibration].js-plotly-plot")
        signals = page.evaluate(TRACE_SIGNALS_JS, "[data-testid=plot-calibration]")
        assert {"truth", "samples", "calibration"} <= set(signals), signals
        assert no_horizontal_overflow(page) == []
        page.screenshot(path=str(ARTIFACTS / f"fig12_5_apparatus_{screen}_{lang}.png"),
                        full_page=True)
    finally:
        _close(page)
