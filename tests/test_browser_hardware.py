"""Browser test of the hardware page: virtual:cart, fig. 5.14 live, e-stop, recorded overlay.

Logged out, the page says to log in (ja/en) and links to the login page. Logged in as a
student of DEMO, it opens ``hardware.html``, connects ``virtual:cart`` (real time), starts
fig. 5.14 for 8 s,
waits for live telemetry (more than 1000 samples, the live plot drawn with
``extendTraces``), presses the e-stop, checks the state (非常停止中), the output trace down
to 0 and Start disabled, finds the recorded run in the list with its recording (solid)
and simulation (dashed) overlaid and a CSV link, and re-arms; another student finds the
port in use (no device id to watch). An instructor opens and closes the bench and a
student sees it. No JavaScript errors.
Saves ``tests/artifacts/hardware_live.png`` and ``tests/artifacts/hardware_run.png``.
"""

from __future__ import annotations

import uuid
from pathlib import Path

import pytest
from browser_support import ARTIFACTS, BROWSER_MARKS, RESULT_TIMEOUT, VIEWPORT

pytestmark = BROWSER_MARKS

PASSWORD = "hardware pass 1"

LIVE_JS = """() => {
  const div = document.querySelector('[data-testid=plot-live]');
  const out = {};
  for (const tr of div.data || []) out[tr.meta.signal] = {x: Array.from(tr.x), y: Array.from(tr.y)};
  return out;
}"""

RUN_JS = """() => {
  const out = [];
  for (const div of document.querySelectorAll('[data-testid=plot-run] .js-plotly-plot')) {
    for (const tr of div.data || []) {
      out.push({signal: tr.meta.signal, role: tr.meta.role, n: tr.y.length,
                dash: (tr.line || {}).dash || 'solid'});
    }
  }
  return out;
}"""


def _int(page, testid: str) -> int:
    return int(page.get_attribute(f"[data-testid={testid}]", "data-value") or "0")


def _wait_state(page, name: str) -> None:
    page.wait_for_selector(f"[data-testid=device-state][data-state={name}]",
                           timeout=RESULT_TIMEOUT)


def _wait_option(page, testid: str, value: str) -> None:
    page.wait_for_selector(f"[data-testid={testid}] option[value='{value}']", state="attached",
                           timeout=RESULT_TIMEOUT)


def _register(server: str, page) -> str:
    """Register a new student in DEMO from ``page``'s context (its cookies: the session)."""
    sid = f"hwb-{uuid.uuid4().hex[:8]}"
    r = page.request.post(f"{server}/api/auth/register", data={
        "course_code": "DEMO", "student_id": sid, "password": PASSWORD})
    assert r.status == 201, r.text()
    return sid


def _runs(server: str, page, limit: int) -> list:
    r = page.request.get(f"{server}/api/hardware/runs?limit={limit}")
    assert r.status == 200, r.text()
    return r.json()


def _open_on_phone(server: str, browser, page, run_id: str, plot: str):
    """The same student on their phone (390 px): the recorded run opened from the list
    until ``plot`` (a testid) draws it; returns (context, page, page errors)."""
    ctx = browser.new_context(viewport={"width": 390, "height": 844}, locale="ja-JP")
    ctx.add_cookies(page.context.cookies())
    phone = ctx.new_page()
    errors: list[str] = []
    phone.on("pageerror", lambda e: errors.append(str(e)))
    phone.goto(f"{server}/hardware.html")
    phone.wait_for_selector(f"[data-testid=run-item-{run_id}]", timeout=RESULT_TIMEOUT)
    phone.click(f"[data-testid=run-item-{run_id}]")
    phone.wait_for_function(
        f"(id) => document.querySelector('[data-testid={plot}]').dataset.run === id",
        arg=run_id, timeout=RESULT_TIMEOUT)
    assert phone.evaluate("() => document.documentElement.scrollWidth") <= 390
    return ctx, phone, errors


def _open_scenario_on(server: str, page, port: str, scenario: str, param: str) -> None:
    """A new student at 1440 px connects ``port`` and picks ``scenario`` (ready when the
    form shows ``param``)."""
    _register(server, page)
    page.set_viewport_size({"width": 1440, "height": 900})
    page.goto(f"{server}/hardware.html")
    _wait_option(page, "port-select", port)
    page.select_option("[data-testid=port-select]", port)
    page.click("[data-testid=connect]")
    _wait_state(page, "disarmed")
    _wait_option(page, "scenario-select", scenario)
    page.select_option("[data-testid=scenario-select]", scenario)
    page.wait_for_selector(f"[data-testid=param-{param}]")


def _plot_areas(page, plot: str) -> list[float]:
    """The plot area height of each plotly figure under ``plot`` (a testid)."""
    return page.evaluate(f"""() => Array.from(document.querySelectorAll(
        '[data-testid={plot}] .js-plotly-plot')).map(d => d._fullLayout._size.h)""")


def test_hardware_page_asks_to_log_in(server, page):
    page.goto(f"{server}/hardware.html")
    page.wait_for_selector("[data-testid=login-needed]", state="visible", timeout=RESULT_TIMEOUT)
    assert "ログインが必要です" in page.inner_text("[data-testid=login-needed]")
    assert page.get_attribute("[data-testid=hw-login-link]", "href") == \
        "login.html?next=%2Fhardware.html"
    _wait_option(page, "port-select", "virtual:cart")  # the ports are public
    assert page.is_disabled("[data-testid=connect]")
    page.click("[data-testid=lang-toggle]")
    assert "Please log in" in page.inner_text("[data-testid=login-needed]")
    page.click("[data-testid=hw-login-link]")
    page.wait_for_url("**/login.html?next=*")
    assert page.js_errors == []


def test_hardware_live_estop_and_overlay(server, browser, page):
    _register(server, page)
    page.goto(f"{server}/hardware.html")
    _wait_option(page, "port-select", "virtual:cart")
    assert "仮想デバイス" in page.inner_text("[data-testid=port-select]")
    assert "Space" in page.inner_text("[data-testid=estop]")
    assert page.is_disabled("[data-testid=start]")
    assert page.is_hidden("[data-testid=login-needed]")
    page.wait_for_selector("[data-testid=bench-state]", state="visible")
    assert "仮想デバイスは使えます" in page.inner_text("[data-testid=bench-state]")
    assert page.is_hidden("[data-testid=bench-toggle]")  # students cannot open it

    page.select_option("[data-testid=port-select]", "virtual:cart")
    page.click("[data-testid=connect]")
    _wait_state(page, "disarmed")
    assert "control-lab-fw" in page.inner_text("[data-testid=firmware]")
    assert "imc_p" in page.inner_text("[data-testid=controllers]")
    assert page.is_hidden("[data-testid=watch-warning]")

    # another student finds the port in use by someone, not by whom nor as which device
    # (nothing to watch); the e-stop still works for them (by port)
    ctx = browser.new_context(viewport=VIEWPORT, locale="ja-JP")
    other = ctx.new_page()
    other_errors: list[str] = []
    other.on("console", lambda m: other_errors.append(m.text) if m.type == "error" else None)
    other.on("pageerror", lambda e: other_errors.append(str(e)))
    _register(server, other)
    other.goto(f"{server}/hardware.html")
    _wait_option(other, "port-select", "virtual:cart")
    other.select_option("[data-testid=port-select]", "virtual:cart")
    assert "他の利用者が使用中" in other.inner_text("[data-testid=port-note]")
    device = page.inner_text("[data-testid=device-name]").rsplit("· ", 1)[-1]
    assert device and device not in other.inner_text("body")
    other.click("[data-testid=connect]")
    other.wait_for_selector("[data-testid=conn-error]", state="visible")
    assert "他の利用者が使用中" in other.inner_text("[data-testid=conn-error]")
    assert other.is_hidden("[data-testid=watch-warning]")
    assert other.is_disabled("[data-testid=start]") and other.is_enabled("[data-testid=estop]")
    ctx.close()
    assert other_errors == []

    _wait_option(page, "scenario-select", "fig5.14")
    page.select_option("[data-testid=scenario-select]", "fig5.14")
    page.wait_for_selector("[data-testid=param-T_f]")
    page.fill("[data-testid=duration]", "8")
    page.wait_for_function("() => !document.querySelector('[data-testid=start]').disabled")
    page.click("[data-testid=start]")

    _wait_state(page, "running")
    page.wait_for_function(
        "() => Number(document.querySelector('[data-testid=samples-received]').dataset.value)"
        " > 1000 && Number(document.querySelector('[data-testid=plot-live]').dataset.points) > 100",
        timeout=RESULT_TIMEOUT)
    live = page.evaluate(LIVE_JS)
    assert set(live) == {"r", "y", "u"}
    assert len(live["y"]["y"]) > 100 and max(abs(v) for v in live["u"]["y"]) > 0
    assert _int(page, "seq-gaps") == 0
    assert page.is_enabled("[data-testid=stop]") and page.is_disabled("[data-testid=start]")
    page.screenshot(path=str(ARTIFACTS / "hardware_live.png"))

    page.click("[data-testid=estop]")
    _wait_state(page, "estopped")
    assert "非常停止中" in page.inner_text("[data-testid=device-state]")
    assert page.is_disabled("[data-testid=start]") and page.is_enabled("[data-testid=rearm]")
    page.wait_for_selector("[data-testid=fault][data-code=estop]", timeout=RESULT_TIMEOUT)

    # the run ended: the recorded run is opened, the live u trace ends at 0 and no more samples
    page.wait_for_function(
        "() => document.querySelector('[data-testid=plot-run]').dataset.run",
        timeout=RESULT_TIMEOUT)
    run_id = page.get_attribute("[data-testid=plot-run]", "data-run")
    live = page.evaluate(LIVE_JS)
    assert live["u"]["y"][-1] == 0
    assert float(page.get_attribute("[data-testid=output-now]", "data-value")) == 0
    n = _int(page, "samples-received")
    assert 1000 < n < 8001
    page.wait_for_timeout(500)
    assert _int(page, "samples-received") == n
    assert _int(page, "seq-gaps") == 0

    assert page.get_attribute("[data-testid=runs-list] li:first-child button", "data-run") == run_id
    item = page.inner_text(f"[data-testid=run-item-{run_id}]")
    assert "中断" in item and "非常停止" in item

    meta = next(x for x in _runs(server, page, 5) if x["run"] == run_id)
    assert (meta["status"], meta["end_reason"]) == ("aborted", "estop")
    assert meta["n_samples"] == n

    # open it again from the list: recording solid, simulation dashed, both for y
    page.click(f"[data-testid=run-item-{run_id}]")
    page.wait_for_function(
        "(id) => document.querySelector('[data-testid=plot-run]').dataset.run === id",
        arg=run_id, timeout=RESULT_TIMEOUT)
    traces = page.evaluate(RUN_JS)
    rec_y = [tr for tr in traces if (tr["signal"], tr["role"]) == ("y", "recorded")]
    sim_y = [tr for tr in traces if (tr["signal"], tr["role"]) == ("y", "simulation")]
    assert rec_y and sim_y, traces
    assert rec_y[0]["dash"] == "solid" and sim_y[0]["dash"] == "dash"
    # the simulation is the full 8 s: more points, or as many when both reach the page's
    # 4000-point cap (a loaded machine's e-stop may come after 4 s of recording)
    assert rec_y[0]["n"] > 100 and sim_y[0]["n"] >= rec_y[0]["n"]
    assert sim_y[0]["n"] > rec_y[0]["n"] or rec_y[0]["n"] == 4000
    assert any(tr["role"] == "recorded" and tr["signal"] == "v" for tr in traces)
    href = page.get_attribute("[data-testid=run-csv]", "href")
    assert href.endswith(f"/api/hardware/runs/{run_id}.csv")
    page.locator("[data-testid=plot-run]").scroll_into_view_if_needed()
    page.screenshot(path=str(ARTIFACTS / "hardware_run.png"))

    # re-arm: Start is possible again
    page.click("[data-testid=rearm]")
    _wait_state(page, "armed")
    assert page.is_enabled("[data-testid=start]")
    assert page.is_hidden("[data-testid=rearm-hint]")

    # Space is the e-stop shortcut, even with the focus on a button (Stop is not clicked)
    page.click("[data-testid=start]")
    _wait_state(page, "running")
    page.wait_for_function(
        "() => Number(document.querySelector('[data-testid=samples-received]').dataset.value)"
        " > 200", timeout=RESULT_TIMEOUT)
    page.focus("[data-testid=stop]")
    page.keyboard.press("Space")
    _wait_state(page, "estopped")
    page.click("[data-testid=rearm]")
    _wait_state(page, "armed")

    page.click("[data-testid=lang-toggle]")
    assert "EMERGENCY STOP" in page.inner_text("[data-testid=estop]")
    assert "armed" in page.inner_text("[data-testid=device-state]")
    page.click("[data-testid=disconnect]")
    _wait_state(page, "none")
    assert page.js_errors == []


def test_hardware_page_runs_the_pendulum(server, browser, page):
    """virtual:pendulum runs fig. 7.6 from the hardware page: the live plot draws both
    measured signals (r and θ, θ on its own axis), every sample arrives, and the recorded
    run overlays the simulation of r and θ. At a phone's width too."""
    _register(server, page)
    page.goto(f"{server}/hardware.html")
    _wait_option(page, "port-select", "virtual:pendulum")
    page.select_option("[data-testid=port-select]", "virtual:pendulum")
    page.click("[data-testid=connect]")
    _wait_state(page, "disarmed")
    assert "state_feedback" in page.inner_text("[data-testid=controllers]")
    _wait_option(page, "scenario-select", "fig7.6")
    page.select_option("[data-testid=scenario-select]", "fig7.6")
    page.wait_for_selector("[data-testid=param-poles]")
    page.fill("[data-testid=duration]", "4")
    page.wait_for_function("() => !document.querySelector('[data-testid=start]').disabled")
    page.click("[data-testid=start]")
    # samples arriving, or the run over already (then say why it ended)
    page.wait_for_function(
        "() => Number(document.querySelector('[data-testid=samples-received]').dataset.value)"
        " > 1000 || document.querySelector('[data-testid=plot-run]').dataset.run"
        " || !document.querySelector('[data-testid=run-error]').hidden",
        timeout=RESULT_TIMEOUT)
    assert page.is_hidden("[data-testid=run-error]"), page.inner_text(
        "[data-testid=run-error]")
    if _int(page, "samples-received") <= 1000:
        raise AssertionError(f"the run ended early: {_runs(server, page, 1)}")
    live = page.evaluate(LIVE_JS)
    assert set(live) == {"r", "y", "u", "y1"}
    names = page.evaluate("() => document.querySelector('[data-testid=plot-live]').data"
                          ".map(t => t.name)")
    assert any("θ" in n for n in names) and any("台車" in n for n in names), names
    page.wait_for_function(
        "() => document.querySelector('[data-testid=plot-run]').dataset.run",
        timeout=RESULT_TIMEOUT)
    assert _int(page, "samples-received") == 4001 and _int(page, "seq-gaps") == 0
    run_id = page.get_attribute("[data-testid=plot-run]", "data-run")
    page.wait_for_function(
        "(id) => document.querySelector('[data-testid=plot-run]').dataset.run === id",
        arg=run_id, timeout=RESULT_TIMEOUT)
    traces = page.evaluate(RUN_JS)
    for signal in ("r_cart", "theta"):
        roles = {tr["role"] for tr in traces if tr["signal"] == signal}
        assert roles == {"recorded", "simulation"}, (signal, traces)
    page.set_viewport_size({"width": 1440, "height": 900})
    page.screenshot(path=str(ARTIFACTS / "hardware_pendulum.png"), full_page=True)
    # on a phone (the page opened at 390 px): the recorded run from the list
    ctx, phone, phone_errors = _open_on_phone(server, browser, page, run_id, "plot-run")
    # each panel keeps a plot area below its legend (recording + simulation entries)
    areas = _plot_areas(phone, "plot-run")
    assert areas and min(areas) >= 80, areas
    phone.locator("[data-testid=plot-run]").scroll_into_view_if_needed()
    phone.screenshot(path=str(ARTIFACTS / "hardware_pendulum_phone.png"), full_page=True)
    phone.click("[data-testid=lang-toggle]")  # English: the same run, relabelled
    phone.wait_for_timeout(300)
    assert phone.evaluate("() => document.documentElement.scrollWidth") <= 390
    assert "pendulum angle" in phone.inner_text("[data-testid=plot-run]")
    phone.screenshot(path=str(ARTIFACTS / "hardware_pendulum_phone_en.png"), full_page=True)
    ctx.close()
    assert phone_errors == []
    page.click("[data-testid=disconnect]")
    _wait_state(page, "none")
    assert page.js_errors == []


@pytest.fixture
def instructor_page(server, browser, tmp_path_factory):
    """A page logged in as a new instructor of DEMO, created on the server's database (the
    ``server`` fixture's data dir: the one with its log)."""
    from app.db import Database
    from app.services.accounts import create_instructor

    dbs = [p for p in Path(tmp_path_factory.getbasetemp()).glob("data*/control_lab.db")
           if (p.parent / "server.log").exists() and not p.parent.is_symlink()]  # *current
    assert len(dbs) == 1, dbs
    name = f"hwprof-{uuid.uuid4().hex[:6]}"
    db = Database(f"sqlite:///{dbs[0]}")
    try:
        create_instructor(db, name, PASSWORD)
    finally:
        db.close()
    ctx = browser.new_context(viewport=VIEWPORT, locale="ja-JP")
    pg = ctx.new_page()
    pg.js_errors = []
    pg.on("console", lambda m: pg.js_errors.append(m.text) if m.type == "error" else None)
    pg.on("pageerror", lambda e: pg.js_errors.append(str(e)))
    r = pg.request.post(f"{server}/api/auth/login", data={"username": name,
                                                          "password": PASSWORD})
    assert r.status == 200, r.text()
    try:
        yield pg
    finally:
        ctx.close()


def test_instructor_opens_the_bench(server, page, instructor_page):
    """The bench line with its button for an instructor; opened, a student may use the
    real devices (their page's line for a closed bench: the live test above)."""
    prof = instructor_page
    prof.goto(f"{server}/hardware.html")
    prof.wait_for_selector("[data-testid=bench-toggle]", state="visible",
                           timeout=RESULT_TIMEOUT)
    assert "閉じています" in prof.inner_text("[data-testid=bench-state]")
    assert "DEMO" in prof.inner_text("[data-testid=bench-state]")
    prof.click("[data-testid=bench-toggle]")
    prof.wait_for_function("() => document.querySelector('[data-testid=bench]')"
                           ".dataset.open === '1'")
    assert "開いています" in prof.inner_text("[data-testid=bench-state]")
    assert prof.inner_text("[data-testid=bench-toggle]") == "実験台を閉じる"
    try:
        _register(server, page)  # a student of DEMO now may use the real devices
        r = page.request.get(f"{server}/api/hardware/bench")
        assert r.json() == {"benches": [{"course": "DEMO", "open": True}],
                            "instructor": False, "real_devices": True}
    finally:
        prof.click("[data-testid=bench-toggle]")
        prof.wait_for_function("() => document.querySelector('[data-testid=bench]')"
                               ".dataset.open === ''")
    prof.click("[data-testid=lang-toggle]")
    assert "Open the bench" in prof.inner_text("[data-testid=bench-toggle]")
    assert prof.js_errors == []


FREQ_JS = """() => {
  const out = [];
  for (const div of document.querySelectorAll('[data-testid=plot-run-frequency] .js-plotly-plot')) {
    for (const tr of div.data || []) {
      out.push({signal: tr.meta.signal, role: tr.meta.role, name: tr.name,
                n: (tr.y || []).filter((v) => v !== null).length,
                dash: (tr.line || {}).dash || 'solid', xaxis: div.layout.xaxis.type});
    }
  }
  return out;
}"""


def test_hardware_page_measures_fig4_16(server, browser, page):
    """Fig. 4.16 is a Bode plot; on the hardware page it is its sine-sweep experiment: the
    form offers the sweep's parameters (not the PI design's), the recorded run draws y, v_0
    against their simulation, and below them |y/v_0| and its phase read off the record
    (solid) and off the simulation (dashed) beside the 1/s of (4.17) (dotted), on a log ω
    axis; in Japanese and English, at 1440 px and on a phone."""
    _open_scenario_on(server, page, "virtual:cart", "fig4.16", "omega_end")
    assert page.locator("[data-testid=param-omega_b]").count() == 0  # the figure's design
    assert "この実験の既定: 100 s" in page.inner_text("#duration-hint")
    assert "正弦掃引" in page.inner_text("[data-testid=scenario-note]")
    page.fill("[data-testid=param-omega_start]", "2")
    page.fill("[data-testid=param-omega_end]", "20")
    page.fill("[data-testid=duration]", "10")
    page.wait_for_function("() => !document.querySelector('[data-testid=start]').disabled")
    page.click("[data-testid=start]")
    page.wait_for_function(
        "() => document.querySelector('[data-testid=plot-run-frequency]').dataset.run",
        timeout=RESULT_TIMEOUT + 20_000)
    run_id = page.get_attribute("[data-testid=plot-run-frequency]", "data-run")
    meta = next(x for x in _runs(server, page, 5) if x["run"] == run_id)
    assert meta["status"] == "completed" and meta["params"]["omega_end"] == 20.0
    traces = page.evaluate(RUN_JS)
    assert {(tr["signal"], tr["role"]) for tr in traces} >= {
        ("y", "recorded"), ("y", "simulation")}, traces
    freq = page.evaluate(FREQ_JS)
    roles = {(tr["signal"], tr["role"], tr["dash"]) for tr in freq}
    assert roles == {("y_v0", "recorded", "solid"), ("y_v0", "simulation", "dash"),
                     ("ideal", "model", "dot")}, freq
    assert all(tr["xaxis"] == "log" and tr["n"] >= 5 for tr in freq), freq
    assert len(page.query_selector_all(
        "[data-testid=plot-run-frequency] .js-plotly-plot")) == 2  # gain and phase
    head = page.inner_text("[data-testid=run-frequency-head]")
    assert "周波数応答" in head
    names = " ".join(tr["name"] for tr in freq)
    assert "|y/v" in names and "(実験)" in names and "1/s (4.17)" in names
    page.locator("[data-testid=plot-run-frequency]").scroll_into_view_if_needed()
    page.screenshot(path=str(ARTIFACTS / "hardware_fig4_16.png"), full_page=True)
    page.click("[data-testid=lang-toggle]")
    page.wait_for_function(
        "() => document.querySelector('[data-testid=run-frequency-head]').textContent"
        ".includes('Frequency response')")
    assert "(experiment)" in " ".join(tr["name"] for tr in page.evaluate(FREQ_JS))
    page.click("[data-testid=lang-toggle]")
    # on a phone: the same run from the list, nothing wider than the screen
    ctx, phone, phone_errors = _open_on_phone(server, browser, page, run_id,
                                              "plot-run-frequency")
    areas = _plot_areas(phone, "plot-run-frequency")
    assert len(areas) == 2 and min(areas) >= 80, areas  # the phase: no second legend
    phone.locator("[data-testid=plot-run-frequency]").scroll_into_view_if_needed()
    phone.screenshot(path=str(ARTIFACTS / "hardware_fig4_16_phone.png"), full_page=True)
    ctx.close()
    assert phone_errors == []
    page.click("[data-testid=disconnect]")
    _wait_state(page, "none")
    assert page.js_errors == []


def test_hardware_page_identifies_fig6_4_from_the_record(server, browser, page):
    """An experiment figure's run (fig. 6.4 on ``virtual:cart_drive``) shows what the
    lecture's identification (6.24) reads off the record, beside the same reading of the
    simulation and the printed 0.13; in Japanese, in English and on a phone. (At the
    lecture's 0.4 V the cart would cover 0.52 m, beyond the virtual track's ±0.3 m window:
    0.2 V keeps the 10 s the identification reads.) ``virtual:cart_drive`` is ch. 4's drive,
    k = 0.083 (4.7): the record says so while the simulation of ch. 6's cart says 0.13."""
    _open_scenario_on(server, page, "virtual:cart_drive", "fig6.4", "u0")
    page.fill("[data-testid=param-u0]", "0.2")
    page.wait_for_function("() => !document.querySelector('[data-testid=start]').disabled")
    page.click("[data-testid=start]")
    page.wait_for_function(
        "() => document.querySelector('[data-testid=run-identified]').dataset.run",
        timeout=RESULT_TIMEOUT + 20_000)
    run_id = page.get_attribute("[data-testid=run-identified]", "data-run")
    assert "同定" in page.inner_text("[data-testid=run-identified-head]")
    record = page.inner_text("[data-testid=ident-k_identified-record]")
    assert record.startswith("0.083") and "m/(s·V)" in record, record
    assert page.inner_text("[data-testid=ident-k_identified-sim]").startswith("0.13")
    # the lecture's 0.13 and 0.518 m are about its 0.4 V: beside a 0.2 V run, none
    assert page.inner_text("[data-testid=ident-k_identified-lecture]") == "\u2014"
    assert page.inner_text("[data-testid=ident-y_10-record]").startswith("0.166")
    table = page.inner_text("[data-testid=run-identified]")
    assert "k_identified" not in table and "y_10" not in table  # labels, not keys
    page.locator("[data-testid=run-identified]").scroll_into_view_if_needed()
    page.screenshot(path=str(ARTIFACTS / "hardware_fig6_4.png"), full_page=True)
    page.click("[data-testid=lang-toggle]")
    page.wait_for_function(
        "() => document.querySelector('[data-testid=run-identified-head]').textContent"
        ".includes('identification')")
    assert "this record" in page.inner_text("[data-testid=run-identified]")
    page.click("[data-testid=lang-toggle]")
    ctx, phone, phone_errors = _open_on_phone(server, browser, page, run_id,
                                              "run-identified")
    phone.locator("[data-testid=run-identified]").scroll_into_view_if_needed()
    assert phone.evaluate("() => document.documentElement.scrollWidth") <= 390
    phone.screenshot(path=str(ARTIFACTS / "hardware_fig6_4_phone.png"), full_page=True)
    ctx.close()
    assert phone_errors == []
