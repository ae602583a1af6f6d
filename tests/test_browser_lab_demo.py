"""The shared components' demo page (frontend/lab/demo.html at /lab/demo.html) in Chromium:
the s-plane pole editor (lab/poles.js) and the cart-pendulum animation (lab/apparatus.js)
that the state-feedback chapters will use, at a 390×844 phone and a 1440×900 desktop.

Pole editor: a design pole dragged with the mouse (and with a finger on the phone) lands
where the pointer let go, its conjugate mirrored at every step; onChange (shown in
``#pole-output``) reports ``final: false`` while dragging and ``final: true`` on release; a
real pole stays on the real axis; the lecture's poles are drawn and stay put; the arrow
keys move a focused pole and a value typed in the table moves it too.
Animation: a time set through ``labDemo.anim.setTime`` or the time slider moves the cart by
the trajectory's x and swings the pendulum by its θ, and the linked plot's time cursor
follows; hovering the plot moves the animation. No JS error, nothing wider than the screen.
"""

from __future__ import annotations

import json
import math
import re
from typing import Any

import pytest
from browser_layout import VIEWPORTS, no_horizontal_overflow, open_page
from browser_support import ARTIFACTS, BROWSER_MARKS, RESULT_TIMEOUT

pytestmark = BROWSER_MARKS

PATH = "/lab/demo.html"
READY_JS = "() => document.body.dataset.ready === '1' && !!window.labDemo.anim"
# the demo's poles (frontend/lab/demo.js)
DESIGN = [[-2, 2], [-2, -2], [-5, 0]]
LECTURE = [[-2, 1], [-2, -1], [-4, 0]]

# every marker of the plane: testid → [re, im, x, y] (x, y: its centre on the screen)
MARKERS_JS = """() => Object.fromEntries([...document.querySelectorAll('.pole-marker')].map((g) => {
  const r = g.getBoundingClientRect();
  return [g.dataset.testid, [Number(g.dataset.re), Number(g.dataset.im),
                             r.left + r.width / 2, r.top + r.height / 2]];
}))"""
OUTPUT_JS = """() => { const o = document.querySelector('#pole-output');
  return { count: Number(o.dataset.count || 0),
           value: o.textContent ? JSON.parse(o.textContent) : null }; }"""
LECTURE_JS = """() => [...document.querySelectorAll('circle.pole-lecture')].map((c) => {
  const r = c.getBoundingClientRect();
  return [Number(c.dataset.re), Number(c.dataset.im), r.left + r.width / 2, r.top + r.height / 2];
})"""
# the drawing at the animation's current time
ANIM_JS = """() => {
  const a = window.labDemo.anim;
  const cart = document.querySelector('[data-testid=apparatus-cart]');
  const bob = document.querySelector('[data-testid=apparatus-bob]');
  const m = /translate\\(([-\\d.]+) ([-\\d.]+)\\)/.exec(cart.getAttribute('transform'));
  const plot = document.querySelector('[data-testid=anim-plot]');
  const cursor = (plot.layout.shapes || []).filter((s) => s.name === 'time-cursor');
  return { time: a.time, x: Number(cart.dataset.x), theta: Number(a.pend.dataset.theta),
    cartPx: Number(m[1]), bob: [Number(bob.getAttribute('cx')), Number(bob.getAttribute('cy'))],
    slider: Number(document.querySelector('[data-testid=apparatus-time]').value),
    cursor: cursor.map((s) => [s.x0, s.x1]), cursorData: Number(plot.dataset.cursor),
    readout: document.querySelector('[data-testid=apparatus-readout]').textContent };
}"""


def _x(t: float) -> float:
    """The demo's cart trajectory (frontend/lab/demo.js)."""
    return 0.2 * (1 - math.exp(-t) * math.cos(3 * t))


def _theta(t: float) -> float:
    return 0.3 * math.exp(-t) * math.sin(3 * t)


def _open(browser: Any, server: str, screen: str, lang: str = "ja") -> Any:
    page = open_page(browser, server, PATH, screen, lang)
    page.wait_for_function(READY_JS, timeout=RESULT_TIMEOUT)
    return page


def _output(page) -> dict[str, Any]:
    return page.evaluate(OUTPUT_JS)


def _scale(markers: dict[str, list[float]]) -> tuple[float, float]:
    """Pixels per unit of Re and of Im on the screen, from two poles' markers."""
    up, low, real = (markers["pole-design-0-upper"], markers["pole-design-0-lower"],
                     markers["pole-design-1"])
    return ((up[2] - real[2]) / (up[0] - real[0]), (low[3] - up[3]) / (up[1] - low[1]))


def _assert_conjugate(markers: dict[str, list[float]]) -> None:
    up, low = markers["pole-design-0-upper"], markers["pole-design-0-lower"]
    assert up[0] == low[0] and up[1] == -low[1] and up[1] > 0, (up, low)
    assert abs(up[2] - low[2]) < 0.5, (up, low)  # one column on the screen


def _assert_poles_conjugate(poles: list[list[float]]) -> None:
    assert len(poles) == 3
    (re0, im0), (re1, im1), (re2, im2) = poles
    assert re0 == re1 and im0 == -im1 and im0 > 0, poles
    assert im2 == 0, poles


def _close(page) -> None:
    errors = list(page.js_errors)
    over = no_horizontal_overflow(page)
    page.context.close()
    assert errors == [], errors
    assert over == [], over


# ---------------------------------------------------------------- pole editor


@pytest.mark.parametrize("screen", list(VIEWPORTS))
def test_drag_a_pole_moves_its_conjugate(server, browser, screen):
    """Mouse drag of the upper pole of a pair: lands under the pointer, the pair stays
    conjugate while dragging and after, final=false while moving, final=true at release."""
    page = _open(browser, server, screen)
    try:
        m0 = page.evaluate(MARKERS_JS)
        assert [m0["pole-design-0-upper"][:2], m0["pole-design-0-lower"][:2],
                m0["pole-design-1"][:2]] == DESIGN
        sx, sy = _scale(m0)
        assert sx > 5 and sy > 5 and abs(sx - sy) < 0.02 * sx  # equal scales on both axes
        start = _output(page)["count"]
        x, y = m0["pole-design-0-upper"][2:]
        dx, dy = -1.5 * sx, -1.0 * sy  # to about −3.5 + 3j
        page.mouse.move(x, y)
        page.mouse.down()
        for k in range(1, 6):
            page.mouse.move(x + dx * k / 5, y + dy * k / 5)
            moving = page.evaluate(MARKERS_JS)
            _assert_conjugate(moving)
            out = _output(page)
            assert out["value"]["final"] is False and out["value"]["which"] == "design"
            _assert_poles_conjugate(out["value"]["poles"])
        assert _output(page)["count"] >= start + 5
        page.mouse.up()
        out = _output(page)
        assert out["value"]["final"] is True
        poles = out["value"]["poles"]
        _assert_poles_conjugate(poles)
        # where the pointer let go, within the resolution of a pixel or two
        assert poles[0][0] == pytest.approx(-3.5, abs=2.5 / sx)
        assert poles[0][1] == pytest.approx(3.0, abs=2.5 / sy)
        assert poles[2] == [-5, 0]  # the other pole did not move
        m1 = page.evaluate(MARKERS_JS)
        _assert_conjugate(m1)
        assert m1["pole-design-0-upper"][:2] == poles[0]
        assert page.evaluate("() => window.labDemo.editor.poles") == poles
        # the table shows the new values
        assert float(page.input_value("[data-testid=pole-design-0-re]")) == poles[0][0]
        assert float(page.input_value("[data-testid=pole-design-0-im]")) == poles[0][1]

        # a real pole dragged off the axis stays real
        x, y = m1["pole-design-1"][2:]
        sx, sy = _scale(m1)
        page.mouse.move(x, y)
        page.mouse.down()
        page.mouse.move(x + 0.5 * sx, y - 1.5 * sy, steps=4)
        page.mouse.up()
        out = _output(page)["value"]
        assert out["final"] is True and out["poles"][2][1] == 0
        assert out["poles"][2][0] == pytest.approx(-4.5, abs=2.5 / sx)
        assert out["poles"][:2] == poles[:2]

        # the lecture's poles are drawn, faint, where they are, and did not move
        lecture = page.evaluate(LECTURE_JS)
        assert sorted(p[:2] for p in lecture) == sorted(LECTURE)
        assert len({(round(p[2]), round(p[3])) for p in lecture}) == 3
        ARTIFACTS.mkdir(parents=True, exist_ok=True)
        page.screenshot(path=str(ARTIFACTS / f"lab_demo_{screen}.png"), full_page=True)
    finally:
        _close(page)


def test_finger_drag_on_a_phone(server, browser):
    """A touch drag (what a phone sends) moves the pair like the mouse does."""
    page = _open(browser, server, "phone")
    try:
        m0 = page.evaluate(MARKERS_JS)
        sx, sy = _scale(m0)
        x, y = m0["pole-design-0-lower"][2:]  # the lower half: the upper mirrors it
        cdp = page.context.new_cdp_session(page)

        def touch(kind: str, px: float, py: float) -> None:
            points = [] if kind == "touchEnd" else [{"x": px, "y": py, "id": 1}]
            cdp.send("Input.dispatchTouchEvent", {"type": kind, "touchPoints": points})

        touch("touchStart", x, y)
        for k in range(1, 6):
            touch("touchMove", x + 1.0 * sx * k / 5, y + 1.0 * sy * k / 5)
        touch("touchEnd", x + sx, y + sy)
        page.wait_for_function("() => JSON.parse(document.querySelector('#pole-output')"
                               ".textContent || '{}').final === true", timeout=5000)
        poles = _output(page)["value"]["poles"]
        _assert_poles_conjugate(poles)
        assert poles[1][0] == pytest.approx(-1.0, abs=2.5 / sx)
        assert poles[1][1] == pytest.approx(-3.0, abs=2.5 / sy)
        # the page did not scroll instead (touch-action: none on the plane)
        assert page.evaluate("() => scrollY") == 0
        _assert_conjugate(page.evaluate(MARKERS_JS))
    finally:
        _close(page)


@pytest.mark.parametrize("screen", list(VIEWPORTS))
def test_keyboard_and_table_move_poles(server, browser, screen):
    """Arrow keys move a focused pole by a step (its conjugate with it, final=true each
    time, focus kept); a value typed in the table moves the marker."""
    page = _open(browser, server, screen)
    try:
        page.focus("[data-testid=pole-design-0-upper]")
        page.keyboard.press("ArrowLeft")
        out = _output(page)["value"]
        assert out["final"] is True
        re1 = out["poles"][0][0]
        assert -2.5 < re1 < -2
        page.keyboard.press("ArrowUp")
        out = _output(page)["value"]
        _assert_poles_conjugate(out["poles"])
        assert out["poles"][0][0] == re1 and 2 < out["poles"][0][1] < 2.5
        focused = page.evaluate("() => document.activeElement.dataset.testid")
        assert focused == "pole-design-0-upper"
        # on the lower half, up moves the pair towards the axis (the lower pole goes up)
        page.focus("[data-testid=pole-design-0-lower]")
        im_before = out["poles"][0][1]
        page.keyboard.press("ArrowUp")
        out = _output(page)["value"]
        assert out["poles"][0][1] < im_before
        _assert_poles_conjugate(out["poles"])
        # the table: type a real part and an imaginary part
        page.fill("[data-testid=pole-design-0-re]", "-1.25")
        page.press("[data-testid=pole-design-0-re]", "Enter")
        page.fill("[data-testid=pole-design-0-im]", "0.75")
        page.press("[data-testid=pole-design-0-im]", "Tab")
        page.wait_for_function("() => window.labDemo.editor.poles[0][1] === 0.75", timeout=5000)
        out = _output(page)["value"]
        assert out["final"] is True and out["poles"][:2] == [[-1.25, 0.75], [-1.25, -0.75]]
        m = page.evaluate(MARKERS_JS)
        assert m["pole-design-0-upper"][:2] == [-1.25, 0.75]
        _assert_conjugate(m)
        # a real pole: up/down do nothing to its imaginary part
        page.focus("[data-testid=pole-design-1]")
        page.keyboard.press("ArrowUp")
        out = _output(page)["value"]
        assert out["poles"][2] == [-5, 0]
    finally:
        _close(page)


def test_language_switch_keeps_the_poles(server, browser):
    """Switching to English rebuilds the editor in English with the edited poles."""
    page = _open(browser, server, "desktop")
    try:
        page.focus("[data-testid=pole-design-1]")
        page.keyboard.press("ArrowRight")
        poles = page.evaluate("() => window.labDemo.editor.poles")
        assert poles[2][0] > -5
        page.click("[data-testid=lang-toggle]")
        page.wait_for_function("() => document.documentElement.lang === 'en'", timeout=5000)
        assert page.evaluate("() => window.labDemo.editor.poles") == poles
        assert page.inner_text(".pole-side h3") == "Pole values"
        assert page.inner_text("[data-testid=apparatus-play]") == "Play"
    finally:
        _close(page)


# ---------------------------------------------------------------- animation


@pytest.mark.parametrize("screen", list(VIEWPORTS))
def test_animation_follows_the_time(server, browser, screen):
    """setTime and the slider move the cart by x(t) and the pendulum by θ(t); the plot's
    cursor follows; play advances the time."""
    page = _open(browser, server, screen)
    try:
        a0 = page.evaluate(ANIM_JS)
        assert a0["time"] == 0 and a0["x"] == 0 and a0["cursor"] == [[0, 0]]
        samples = {}
        for t in (0.5, 1.0, 2.5):
            page.evaluate("(t) => window.labDemo.anim.setTime(t)", t)
            a = page.evaluate(ANIM_JS)
            assert a["time"] == t and a["slider"] == pytest.approx(t)
            assert a["x"] == pytest.approx(_x(t), abs=1e-3)
            assert a["theta"] == pytest.approx(_theta(t), abs=1e-3)
            assert a["cursor"] == [[t, t]] and a["cursorData"] == t
            shown = re.match(r"t = ([\d.]+) s\s+x = (−?[\d.]+) m", a["readout"])
            assert shown, a["readout"]
            assert float(shown.group(1)) == t
            assert float(shown.group(2).replace("−", "-")) == pytest.approx(_x(t), abs=2e-3)
            samples[t] = a
        # the cart moves by x on one scale; the pendulum leans by θ (bob right of the pivot
        # for θ > 0, its length kept)
        per_m = [(samples[b]["cartPx"] - a0["cartPx"]) / samples[b]["x"] for b in (0.5, 1.0, 2.5)]
        assert max(per_m) - min(per_m) < 0.02 * max(per_m) and per_m[0] > 100, per_m
        for a in samples.values():
            bx, by = a["bob"]
            assert math.copysign(1, bx) == math.copysign(1, a["theta"]) or abs(bx) < 0.5
            assert math.atan2(bx, -(by + 18)) == pytest.approx(a["theta"], abs=0.02)
        lengths = {round(math.hypot(a["bob"][0], a["bob"][1] + 18), 1) for a in samples.values()}
        assert len(lengths) == 1, lengths

        # the slider (a student's way): to the end with the keyboard
        page.focus("[data-testid=apparatus-time]")
        page.keyboard.press("End")
        a = page.evaluate(ANIM_JS)
        assert a["time"] == 5 and a["cursor"] == [[5, 5]]
        assert a["x"] == pytest.approx(_x(5), abs=1e-3)
        page.keyboard.press("Home")
        assert page.evaluate(ANIM_JS)["time"] == 0

        # play: the time runs, the cursor with it; pause stops it
        page.click("[data-testid=apparatus-play]")
        page.wait_for_function("() => window.labDemo.anim.time > 0.3", timeout=10_000)
        page.click("[data-testid=apparatus-play]")
        stopped = page.evaluate(ANIM_JS)
        assert 0.3 < stopped["time"] < 5 and stopped["cursor"] == [[stopped["time"]] * 2]
        page.wait_for_timeout(300)
        assert page.evaluate(ANIM_JS)["time"] == stopped["time"]
    finally:
        _close(page)


def test_hovering_the_plot_moves_the_animation(server, browser):
    """A mouse over the linked plot sets the animation's time to the time under it."""
    page = _open(browser, server, "desktop")
    try:
        page.locator("[data-testid=anim-plot]").scroll_into_view_if_needed()
        box = page.evaluate("""() => { const d = document.querySelector('[data-testid=anim-plot]');
          const r = d.querySelector('.nsewdrag').getBoundingClientRect();
          const xa = d._fullLayout.xaxis;
          return { left: r.left, top: r.top, width: r.width, height: r.height,
                   range: xa.range }; }""")
        t0, t1 = box["range"]
        want = 3.0
        x = box["left"] + (want - t0) / (t1 - t0) * box["width"]
        page.mouse.move(x - 30, box["top"] + box["height"] / 2)
        page.mouse.move(x, box["top"] + box["height"] / 2, steps=3)
        page.wait_for_function("() => Math.abs(window.labDemo.anim.time - 3) < 0.1",
                               timeout=5000)
        a = page.evaluate(ANIM_JS)
        assert a["cursor"] == [[a["time"], a["time"]]]
        assert a["x"] == pytest.approx(_x(a["time"]), abs=1e-3)
    finally:
        _close(page)


def test_demo_output_is_json_of_the_poles(server, browser):
    """#pole-output holds what onChange got, as JSON (the contract a chapter page uses)."""
    page = _open(browser, server, "desktop")
    try:
        page.focus("[data-testid=pole-design-0-upper]")
        page.keyboard.press("ArrowRight")
        text = page.inner_text("[data-testid=pole-output]")
        value = json.loads(text)
        assert set(value) == {"which", "final", "poles"}
        assert value["poles"] == page.evaluate("() => window.labDemo.editor.poles")
    finally:
        _close(page)
