"""The state-feedback scenario page (fig. 7.6) in Chromium against the real server.

* the poles are edited on the s-plane: dragging a pole re-runs the response live and the
  gains F follow the pole; typing a value in the side table does the same;
* a pole in the right half-plane makes the loop unstable: the run stops where the cart
  leaves its rail or the pendulum falls, ``stable: false``, the divergence banner;
* no JSON array of poles is shown anywhere (the values are in words), at 390 and 1440 px,
  in Japanese and in English.
"""

from __future__ import annotations

import re

import pytest
from browser_layout import no_horizontal_overflow, open_page
from browser_support import ARTIFACTS, BROWSER_MARKS, RESULT_TIMEOUT

pytestmark = BROWSER_MARKS

SID = "fig7.6"
READY_JS = ("() => document.querySelector('[data-testid=status]')?.dataset.state === 'ready'"
            " && Number(document.querySelector('[data-testid=plots]')?.dataset.seq) >= 0")
SEQ_JS = "() => Number(document.querySelector('[data-testid=plots]').dataset.seq)"
NEWER_JS = ("(s) => Number(document.querySelector('[data-testid=plots]').dataset.seq) > s"
            " && document.querySelector('[data-testid=status]').dataset.state === 'ready'")
RUN_JS = """() => { const r = window.labScenario.state.result;
  return { poles: r.params.poles, F: r.design.F, stable: r.metrics.stable,
           diverged_at: r.diverged_at, theta: r.signals.theta.slice(-1)[0],
           r_cart: (r.signals.r_cart || r.signals.r_wheel).slice(-1)[0] }; }"""
RAW_ARRAY = re.compile(r"\[\s*\[|\[\s*-?\d+(\.\d+)?\s*,")  # [[-5, 0], … or [-5, …


def _wait_ready(page) -> int:
    page.wait_for_function(READY_JS, timeout=RESULT_TIMEOUT)
    return page.evaluate(SEQ_JS)


def _type_pole(page, k: int, value: float) -> dict:
    seq = page.evaluate(SEQ_JS)
    box = page.locator(f"[data-testid='pole-design-{k}-re']")
    box.scroll_into_view_if_needed()
    box.fill(str(value))
    box.dispatch_event("change")
    page.wait_for_function(NEWER_JS, arg=seq, timeout=RESULT_TIMEOUT)
    return page.evaluate(RUN_JS)


@pytest.mark.parametrize("screen, lang", [("desktop", "ja"), ("phone", "ja"), ("desktop", "en"),
                                          ("phone", "en")])
def test_the_pole_editor_and_the_animation_are_shown_without_raw_arrays(
        browser, server, screen, lang) -> None:
    page = open_page(browser, server, f"/scenario.html?id={SID}", screen, lang)
    _wait_ready(page)
    assert page.locator("[data-testid=pole-plane]").is_visible()
    assert page.locator(".pole-design").count() >= 2  # the double poles share a marker
    assert page.locator("[data-testid=anim-panel]").is_visible()
    text = page.locator("[data-testid=params-panel]").inner_text()
    assert not RAW_ARRAY.search(text), text
    assert "6.22" in text
    assert not no_horizontal_overflow(page)
    page.screenshot(path=str(ARTIFACTS / f"state-feedback-{screen}-{lang}.png"), full_page=True)
    page.context.close()


def test_dragging_a_pole_reruns_the_response(browser, server) -> None:
    page = open_page(browser, server, f"/scenario.html?id={SID}", "desktop", "ja")
    _wait_ready(page)
    before = page.evaluate(RUN_JS)
    marker = page.locator(".pole-design").first
    marker.scroll_into_view_if_needed()
    box = marker.bounding_box()
    assert box is not None
    seq = page.evaluate(SEQ_JS)
    x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    page.mouse.move(x, y)
    page.mouse.down()
    for dx in range(0, 61, 10):  # to the right: a pole nearer the imaginary axis
        page.mouse.move(x + dx, y)
    page.mouse.up()
    page.wait_for_function(NEWER_JS, arg=seq, timeout=RESULT_TIMEOUT)
    after = page.evaluate(RUN_JS)
    assert after["poles"] != before["poles"]
    assert after["F"] != before["F"]
    assert max(p[0] for p in after["poles"]) > max(p[0] for p in before["poles"]) - 1e-9
    assert all(abs(p[1]) < 1e-12 for p in after["poles"])  # a real pole stays real
    page.context.close()


def test_a_typed_pole_sets_the_gains_and_a_right_half_plane_pole_falls(browser, server
                                                                       ) -> None:
    page = open_page(browser, server, f"/scenario.html?id={SID}", "desktop", "ja")
    _wait_ready(page)
    slower = _type_pole(page, 1, -3.0)
    assert sorted(p[0] for p in slower["poles"]) == pytest.approx([-6.22, -6.22, -5.0, -3.0])
    assert slower["stable"] is True
    fallen = _type_pole(page, 1, 0.5)
    assert fallen["stable"] is False
    assert fallen["diverged_at"] is not None
    assert page.locator("[data-testid=diverged]").is_visible()
    # the run stops at the lecture's physical limits: fallen (|θ| > π/2) or off the rail
    assert abs(fallen["theta"]) > 1.0 or abs(fallen["r_cart"]) > 0.45
    page.context.close()


def test_two_real_poles_become_a_pair_and_split_again(browser, server) -> None:
    page = open_page(browser, server, f"/scenario.html?id={SID}", "phone", "ja")
    _wait_ready(page)
    seq = page.evaluate(SEQ_JS)
    button = page.locator("[data-testid='pole-design-0-pair']")
    button.scroll_into_view_if_needed()
    button.click()
    page.wait_for_function(NEWER_JS, arg=seq, timeout=RESULT_TIMEOUT)
    paired = page.evaluate(RUN_JS)
    complex_poles = sorted(p[1] for p in paired["poles"] if abs(p[1]) > 0)
    assert len(complex_poles) == 2 and complex_poles[0] == -complex_poles[1]
    assert paired["stable"] is True
    seq = page.evaluate(SEQ_JS)
    im = page.locator("[data-testid='pole-design-0-im']")
    im.fill("0")
    im.dispatch_event("change")
    page.wait_for_function(NEWER_JS, arg=seq, timeout=RESULT_TIMEOUT)
    split = page.evaluate(RUN_JS)
    assert all(p[1] == 0 for p in split["poles"])
    assert sorted(p[0] for p in split["poles"]) == pytest.approx([-6.22, -6.22, -5.0, -5.0])
    assert not page.js_errors, page.js_errors
    page.context.close()


# ------------------------------------------------------------------ Q/R weights (fig. 8.9)

LQR = "fig8.9"
LQR_RUN_JS = """() => { const r = window.labScenario.state.result;
  return { Q: r.params.Q, poles: r.design.closed_loop_poles, F_a: r.design.F_a,
           stable: r.metrics.stable }; }"""
RESULT_MARKERS_JS = """() => [...document.querySelectorAll('.pole-result')]
  .map((g) => [Number(g.dataset.re), Number(g.dataset.im)])"""


def _close(a, b, tol=1e-9) -> bool:
    return all(abs(x - y) <= tol * max(1.0, abs(y)) for x, y in zip(a, b, strict=True))


def _shown_poles(page) -> list[list[float]]:
    return sorted(page.evaluate(RESULT_MARKERS_JS))


def _run_poles(run) -> list[list[float]]:
    return sorted([re, im] for re, im in run["poles"])


@pytest.mark.parametrize("screen, lang", [("desktop", "ja"), ("phone", "ja"), ("desktop", "en"),
                                          ("phone", "en")])
def test_weights_move_the_lqr_poles_the_editor_shows(browser, server, screen, lang) -> None:
    """Q, R as log sliders; the editor draws the Riccati solution's poles (not draggable)
    and F_a beside it; a new weight moves them to the new run's poles."""
    page = open_page(browser, server, f"/scenario.html?id={LQR}", screen, lang)
    _wait_ready(page)
    first = page.evaluate(LQR_RUN_JS)
    assert first["Q"] == [0, 0, 0, 0, 1]
    assert page.locator("[data-testid^=slider-Q-]").count() == 5
    assert page.locator("[data-testid=pole-gain-F_a]").is_visible()
    assert page.locator("[data-testid=pole-gain-K]").is_visible()
    shown = _shown_poles(page)
    assert len(shown) == 5, page.js_errors
    assert all(_close(a, b) for a, b in zip(shown, _run_poles(first),
                                                                    strict=True))
    assert page.locator(".pole-result[role=button]").count() == 0  # a result: not dragged
    text = page.locator("[data-testid=params-panel]").inner_text()
    assert not RAW_ARRAY.search(text), text
    seq = page.evaluate(SEQ_JS)
    box = page.locator("[data-testid=param-Q-4]")
    box.scroll_into_view_if_needed()
    box.fill("100")
    box.dispatch_event("change")
    page.wait_for_function(NEWER_JS, arg=seq, timeout=RESULT_TIMEOUT)
    heavier = page.evaluate(LQR_RUN_JS)
    assert heavier["Q"] == [0, 0, 0, 0, 100] and heavier["stable"] is True
    assert heavier["F_a"] != first["F_a"]
    page.wait_for_function(
        "(n) => [...document.querySelectorAll('.pole-result')].some((g) =>"
        " Math.abs(Number(g.dataset.re) - n) < 1e-9)",
        arg=min(p[0] for p in heavier["poles"]), timeout=RESULT_TIMEOUT)
    shown = _shown_poles(page)
    assert all(_close(a, b) for a, b in zip(shown, _run_poles(heavier), strict=True))
    assert not no_horizontal_overflow(page)
    assert not page.js_errors, page.js_errors
    page.screenshot(path=str(ARTIFACTS / f"lqr-{screen}-{lang}.png"), full_page=True)
    page.context.close()


def test_weights_without_a_stabilizing_solution_name_q(browser, server) -> None:
    page = open_page(browser, server, f"/scenario.html?id={LQR}", "desktop", "ja")
    _wait_ready(page)
    box = page.locator("[data-testid=param-Q-4]")
    box.scroll_into_view_if_needed()
    box.fill("0")
    box.dispatch_event("change")
    error = page.locator("[data-testid=error-Q]")
    error.wait_for(state="visible", timeout=RESULT_TIMEOUT)
    assert "Q" in error.inner_text() or "リッカチ" in error.inner_text()
    page.context.close()


# ------------------------------------------------------------ two-wheeled pendulum (ch. 16)

WHEELS = "fig16.5"


@pytest.mark.parametrize("screen, lang", [("desktop", "ja"), ("phone", "ja"), ("desktop", "en"),
                                          ("phone", "en")])
def test_the_two_wheeled_robot_is_drawn_and_its_poles_edited(browser, server, screen,
                                                             lang) -> None:
    page = open_page(browser, server, f"/scenario.html?id={WHEELS}", screen, lang)
    _wait_ready(page)
    assert page.locator("[data-testid=pole-plane]").is_visible()
    assert page.locator("[data-testid=anim-panel]").is_visible()
    assert page.locator("[data-testid=apparatus-cart] circle").count() >= 1  # the wheel
    assert page.locator("[data-testid=pole-gain-F]").is_visible()
    text = page.locator("[data-testid=params-panel]").inner_text()
    assert not RAW_ARRAY.search(text), text
    assert not no_horizontal_overflow(page)
    assert not page.js_errors, page.js_errors
    page.screenshot(path=str(ARTIFACTS / f"two-wheel-{screen}-{lang}.png"), full_page=True)
    page.context.close()


def test_the_robot_falls_with_a_right_half_plane_pole(browser, server) -> None:
    page = open_page(browser, server, f"/scenario.html?id={WHEELS}", "phone", "ja")
    _wait_ready(page)
    fallen = _type_pole(page, 2, 0.5)  # the slow pole −ε, moved across the axis
    assert fallen["stable"] is False and fallen["diverged_at"] is not None
    assert page.locator("[data-testid=diverged]").is_visible()
    # stopped at the robot's limits: fallen (|θ| > π/2) or run off (|r| > 1 m)
    assert abs(fallen["theta"]) > 1.0 or abs(fallen["r_cart"]) > 0.9
    page.locator("[data-testid=apparatus-time]").evaluate(
        "(el) => { el.value = el.max; el.dispatchEvent(new Event('input')); }")
    x = float(page.locator("[data-testid=apparatus-cart]").evaluate("(el) => el.dataset.x"))
    assert x == pytest.approx(fallen["r_cart"], abs=0.05)  # drawn where the run stopped
    page.context.close()


# ------------------------------------------------------------ ball & beam (ch. 9)

PUSH = "fig9.17"


@pytest.mark.parametrize("screen, lang", [("desktop", "ja"), ("phone", "en")])
def test_the_ball_rolls_on_the_tilting_beam(browser, server, screen, lang) -> None:
    """The ball drawn where the run has it along the beam, the beam at the run's angle (at
    the time the slider sets), on a phone and a desktop."""
    page = open_page(browser, server, f"/scenario.html?id={PUSH}", screen, lang)
    _wait_ready(page)
    assert page.locator("[data-testid=anim-panel]").is_visible()
    assert page.locator("[data-testid=apparatus-ball]").is_visible()
    page.locator("[data-testid=apparatus-time]").evaluate(
        "(el) => { el.value = '0.6'; el.dispatchEvent(new Event('input')); }")
    drawn = page.locator("[data-testid=apparatus-cart]").evaluate(
        "(el) => [Number(el.dataset.x), Number(el.dataset.theta), el.getAttribute('transform')]")
    readout = page.text_content("[data-testid=apparatus-readout]") or ""
    assert "r = " in readout and "θ = " in readout
    assert 0.0 < drawn[0] < 0.05  # rolling back from the push at r(0) = 0.05 m
    assert drawn[1] != 0.0 and "rotate(" in drawn[2]  # the beam tilts to catch it
    assert not no_horizontal_overflow(page)
    assert not page.js_errors, page.js_errors
    page.screenshot(path=str(ARTIFACTS / f"ball-beam-{screen}-{lang}.png"), full_page=True)
    page.context.close()


# ------------------------------------------------------------ hoisting crane (ch. 15)

CRANE = "fig15.14"


@pytest.mark.parametrize("screen, lang", [("phone", "ja"), ("desktop", "en")])
def test_the_crane_swings_its_lengthening_rope(browser, server, screen, lang) -> None:
    """The trolley drawn at the run's r, the rope at the run's L(t) and θ (the load pushed at
    12 s swings), the rope shorter once hoisted, on a phone and a desktop."""
    page = open_page(browser, server, f"/scenario.html?id={CRANE}", screen, lang)
    _wait_ready(page)
    assert page.locator("[data-testid=anim-panel]").is_visible()
    assert page.locator("[data-testid=apparatus-load]").is_visible()

    def at(time: float) -> list[float]:
        page.locator("[data-testid=apparatus-time]").evaluate(
            "(el, t) => { el.value = String(t); el.dispatchEvent(new Event('input')); }", time)
        return page.locator("[data-testid=apparatus-load]").evaluate(
            "(el) => [Number(el.dataset.rope), Number(el.dataset.theta), "
            "Number(document.querySelector('[data-testid=apparatus-cart]').dataset.x), "
            "Number(document.querySelector('[data-testid=apparatus-rope]').getAttribute('y2'))]")

    start, settled, pushed = at(0.0), at(11.9), at(12.5)
    assert start[0] == pytest.approx(0.72, abs=0.01)  # the load starts low (max L)
    assert settled[0] == pytest.approx(0.22, abs=0.01)  # hoisted to min L as the cart moved
    assert settled[3] < start[3]  # the rope drawn shorter
    assert settled[2] == pytest.approx(0.2, abs=0.01)  # the trolley at r_f = 0.2 m
    assert abs(settled[1]) < 0.005 < abs(pushed[1])  # the push at 12 s swings the load
    readout = page.text_content("[data-testid=apparatus-readout]") or ""
    assert "L = " in readout and "θ = " in readout
    assert not no_horizontal_overflow(page)
    assert not page.js_errors, page.js_errors
    page.screenshot(path=str(ARTIFACTS / f"crane-{screen}-{lang}.png"), full_page=True)
    page.context.close()


def test_a_saturating_law_shows_its_bound_on_the_input_and_angle(browser, server) -> None:
    """Ch. 10: ``|v| ≤ a`` (10.16) and ``|θ| ≤ a`` (10.4) drawn dashed at ±a on the input and
    beam-angle panels (not on the ball's); a moved ``a`` moves them."""
    page = open_page(browser, server, "/scenario.html?id=fig10.12", "phone", "ja")
    _wait_ready(page)
    js = """(key) => { const d = document.querySelector(`[data-testid=plot-${key}]`);
      return ((d && d.layout && d.layout.shapes) || []).filter((s) => s.name === 'signal-bound')
        .map((s) => s.y0).sort((a, b) => a - b); }"""
    assert page.evaluate(js, "input") == pytest.approx([-0.05, 0.05])
    assert page.evaluate(js, "angle") == pytest.approx([-0.05, 0.05])
    assert page.evaluate(js, "main") == []
    seq = page.evaluate(SEQ_JS)
    box = page.locator("[data-testid=param-a]")
    box.fill("0.03")
    box.dispatch_event("change")
    page.wait_for_function(NEWER_JS, arg=seq, timeout=RESULT_TIMEOUT)
    page.wait_for_function(f"() => ({js})('input')[1] === 0.03", timeout=RESULT_TIMEOUT)
    assert not page.js_errors, page.js_errors
    page.context.close()


# ------------------------------------------------- the two papers' rotary pendulums


@pytest.mark.parametrize("sid, screen, lang", [("smc-fig2", "phone", "ja"),
                                               ("parallel-fig11", "desktop", "en"),
                                               ("parallel-fig11", "phone", "ja")])
def test_the_rotary_pendulums_are_drawn_from_the_run(browser, server, sid, screen, lang) -> None:
    """Paper 001's arm and pendulum, paper 000's arm and two pendulums: the arm at the
    run's φ, each pendulum at its θ (10° or 0.082 rad at the start, upright at the end)."""
    page = open_page(browser, server, f"/scenario.html?id={sid}", screen, lang)
    _wait_ready(page)
    assert page.locator("[data-testid=anim-panel]").is_visible()
    twin = sid.startswith("parallel")
    assert page.locator("[data-testid=apparatus-rod2]").count() == int(twin)

    def at(time: float) -> list[float]:
        page.locator("[data-testid=apparatus-time]").evaluate(
            "(el, t) => { el.value = String(t); el.dispatchEvent(new Event('input')); }", time)
        return page.locator("[data-testid=apparatus-pendulum]").evaluate(
            "(el) => [Number(el.dataset.theta), Number(el.dataset.theta2 ?? 'NaN'), "
            "Number(document.querySelector('[data-testid=apparatus-arm]').dataset.phi)]")

    start, moving, end = at(0.0), at(0.5), at(9.9)
    assert start[0] == pytest.approx(0.1745 if twin else 0.082, abs=1e-3)
    if twin:
        assert start[1] == pytest.approx(0.1745, abs=1e-3) and abs(end[1]) < 0.01
    assert abs(end[0]) < 0.01  # upright again
    assert abs(moving[2]) > 0.01  # the arm turned to catch it
    readout = page.text_content("[data-testid=apparatus-readout]") or ""
    assert "φ = " in readout and ("θ₂ = " in readout) == twin
    assert not no_horizontal_overflow(page)
    assert not page.js_errors, page.js_errors
    page.screenshot(path=str(ARTIFACTS / f"rotary-{sid}-{screen}-{lang}.png"), full_page=True)
    page.context.close()


@pytest.mark.parametrize("screen, lang", [("phone", "ja"), ("desktop", "en")])
def test_the_controllability_map_is_a_heatmap(browser, server, screen, lang) -> None:
    """parallel-fig10: σ_min over (l_p1, l_p2) as a heatmap with the computed zero set;
    another reading of the rods redraws it, the zeros leaving the diagonal."""
    page = open_page(browser, server, "/scenario.html?id=parallel-fig10", screen, lang)
    seq = _wait_ready(page)
    plot = "[data-testid=plot-surface]"
    assert page.locator(plot).is_visible()

    def traces() -> dict:
        return page.locator(plot).evaluate(
            "(el) => ({types: el.data.map((t) => t.type), n: el.data[0].z.length,"
            " zx: el.data[1].x, zy: el.data[1].y, bar: el.data[0].colorbar.title.text,"
            " xt: el.layout.xaxis.title.text})")

    first = traces()
    assert first["types"] == ["heatmap", "scatter"] and first["n"] == 31
    assert "log<sub>10</sub> σ<sub>min</sub>" == first["bar"]
    assert ("振子 1" if lang == "ja" else "pendulum 1") in first["xt"]
    assert max(abs(a - b) for a, b in zip(first["zx"], first["zy"], strict=True)) < 0.02
    # the map is drawn, not tabled: no raw rows of numbers on the page
    body = page.inner_text("main") if page.locator("main").count() else page.inner_text("body")
    assert not RAW_ARRAY.search(body)
    page.select_option("[data-testid=param-assumption]", "table5")
    page.wait_for_function(NEWER_JS, arg=seq, timeout=RESULT_TIMEOUT)
    moved = traces()
    assert min(abs(a - b) for a, b in zip(moved["zx"], moved["zy"], strict=True)) > 0.04
    assert not no_horizontal_overflow(page)
    assert not page.js_errors, page.js_errors
    page.screenshot(path=str(ARTIFACTS / f"parallel-fig10-{screen}-{lang}.png"), full_page=True)
    page.context.close()
