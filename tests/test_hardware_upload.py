"""``hardware/upload.py``: what a run sends, decided without a device.

The reference is the one the scenario declares (``Setup.reference_spec``), never guessed
back from samples; the controller is found by its card; the plant kind gives the limits
and the cascade rule; ``support`` says which devices run each scenario (the ``hardware``
field of ``GET /api/scenarios``), and :func:`firmware_hello` is the shipped firmware's
HELLO_REPLY.
"""

from __future__ import annotations

import ctypes
import dataclasses
import shutil
import struct

import numpy as np
import pytest
from fastapi.testclient import TestClient

from hardware import protocol as pr
from hardware.upload import (
    LimitError,
    UploadError,
    board_hello,
    build_upload,
    device_scenario,
    firmware_hello,
    plan_upload,
    recorded_response,
    reference_generator,
    runnable,
    support,
    virtual_hello,
)
from sims import ParamError, list_scenarios
from sims.controllers.cards import CARDS, for_step
from sims.references import ReferenceSpec, times
from sims.runner import validate_request
from sims.scenarios import get_scenario
from sims.scenarios.base import Setup

#: who runs what at the default parameters (real device with firmware 0.2, virtual kinds)
RUNNABLE = {
    "fig2.4": ["rc"], "fig3.4": ["rc"], "fig3.7": ["rc"],
    **{f"fig5.{n}": ["cart"] for n in (3, 6, 8, 10, 12, 14)},
    "fig6.5": ["cart_delay"], "fig6.8": ["cart_delay"],
    **{f"fig13.{n}": ["tank"] for n in (5, 7, 10, 12)},
    # ch. 14: Δt = 1 s (protocol v4), the leaky tank in deviation variables
    **{f"fig14.{n}": ["tank_leaky"] for n in (6, 8, 11, 13)},
    # the state feedback (protocol v3: several measured signals)
    **{f"fig{n}": ["pendulum"] for n in ("7.6", "7.8", "8.7", "8.9", "8.11")},
    **{f"fig16.{n}": ["two_wheel"] for n in (5, 7, 9, 11)},
    **{f"fig9.{n}": ["ball_beam"] for n in (11, 13, 15, 17)},
    **{f"fig10.{n}": ["ball_beam"] for n in (6, 8, 10, 12)},
    **{f"fig11.{n}": ["ball_beam"] for n in (7, 10, 14, 17, 21)},
    **{f"fig15.{n}": ["crane"] for n in (10, 14, 16, 20, 22, 26)},
    # seed 001's experiment settings (the simulation's figs. 2, 3 feed back true velocities)
    "smc-fig4": ["rotary"], "smc-fig5": ["rotary"],
    # seed 000 with its observer (parallel-fig11 feeds back the true state)
    "parallel-fig13": ["parallel"],
}
#: scenarios that run on their virtual twin only (none since firmware 0.4.1 adds ch. 14's
#: operating point on the device)
VIRTUAL_ONLY: set[str] = set()
#: scenarios a real apparatus runs that no virtual twin stands in for (fig. 14.5: the twin
#: is ch. 14's linear tank; the figure simulates Torricelli's)
REAL_ONLY = {"fig14.5"}


#: the open-loop card (the identification runs, protocol v4): its
#: scenarios are left out of the closed-loop tables below
OPEN_LOOP = {c.step for c in CARDS if c.name == "open_loop"}


def _open_loop(scenario_id: str) -> bool:
    sc = device_scenario(scenario_id)
    values, plant, duration, _ = validate_request(sc, None, None, None, None)
    setup = sc.build(values, plant, sc.dt, duration)
    return isinstance(setup, Setup) and setup.controller.step in OPEN_LOOP


def _setups():
    for sc in list_scenarios():
        values, plant, duration, _ = validate_request(sc, None, None, None, None)
        setup = sc.build(values, plant, sc.dt, duration)
        if isinstance(setup, Setup):
            yield sc, values, setup


def test_declared_references_are_the_samples() -> None:
    """Every declared reference is bit for bit the scenario's ``ref``; every closed loop
    the firmware could run declares one."""
    declared = set()
    for sc, _, setup in _setups():
        spec = setup.reference_spec
        ref = np.asarray(setup.ref, float)
        if spec is None:
            assert ref.ndim == 2 and ref.shape[1] > 1 or for_step(setup.controller.step) \
                is None or setup.controller.step in OPEN_LOOP, \
                f"{sc.id}: a firmware controller without a declared reference"
            continue
        declared.add(sc.id)
        col = ref[:, 0] if ref.ndim == 2 else ref
        assert np.array_equal(spec.samples(times((len(col) - 1) * sc.dt, sc.dt)), col), sc.id
    assert set(RUNNABLE) <= declared


def test_reference_generators() -> None:
    t = times(2.0, 0.01)
    for spec, want in ((ReferenceSpec("square", 0.02, 0.25), (pr.Ref.SQUARE, 0.02, 0.25)),
                       (ReferenceSpec("sine", 0.4, 0.3), (pr.Ref.SINE, 0.4, 0.3)),
                       (ReferenceSpec("constant", 1.5), (pr.Ref.CONSTANT, 1.5, 0.0)),
                       (ReferenceSpec("step", 0.2, 1.0), (pr.Ref.STEP, 0.2, 1.0)),
                       # a step at t = 0 is the constant from START on (same samples)
                       (ReferenceSpec("step", 0.06, 0.0), (pr.Ref.CONSTANT, 0.06, 0.0)),
                       # the sweep's rate d is the upload's reference_cd[1]
                       (ReferenceSpec("sweep", 0.03, 0.5, 0.04), (pr.Ref.SWEEP, 0.03, 0.5))):
        assert reference_generator(spec, spec.samples(t), 0.01) == want
    with pytest.raises(UploadError, match="not a constant, step, square wave, sine or sine "
                                          "sweep"):
        reference_generator(None, t, 0.01)
    with pytest.raises(UploadError, match="differs from the square it declares"):
        reference_generator(ReferenceSpec("square", 0.02, 0.25), np.zeros_like(t), 0.01)
    with pytest.raises(UploadError, match="2 references"):
        reference_generator(ReferenceSpec("constant", 0.0), np.ones((len(t), 2)), 0.01)
    # a second column that stays 0 (a tank's inflow q_d) is no second reference
    two = np.column_stack([np.full(len(t), 0.8), np.zeros(len(t))])
    assert reference_generator(ReferenceSpec("constant", 0.8), two, 0.01) == (
        pr.Ref.CONSTANT, 0.8, 0.0)
    with pytest.raises(ValueError):
        ReferenceSpec("ramp", 1.0)
    with pytest.raises(ValueError, match="b > 0 and d >= 0"):
        ReferenceSpec("sweep", 1.0, 0.0, 0.1)
    with pytest.raises(ValueError, match="for a sweep, not a sine"):
        ReferenceSpec("sine", 1.0, 2.0, 0.1)


def test_uploads_as_before() -> None:
    """The lecture's runs upload what they did when the reference was read off samples."""
    hello = firmware_hello()
    up = build_upload("fig5.14", None, None, None, board_hello("cart"), virtual_kind=None)
    assert (up.controller, up.controller_id) == ("imc_p", pr.Controller.IMC_P)
    assert up.reference == (pr.Ref.SQUARE, 0.02, 0.25)
    assert up.cascade is not None and up.cascade[0] == 35.0
    assert up.limits["u_max"] == 10.0 and up.limits["y_max"] == 0.3
    up = build_upload("fig5.14", {"omega": 1.0}, None, None, hello, virtual_kind="cart")
    assert up.reference == (pr.Ref.SQUARE, 0.02, 1.0) and up.cascade is None
    assert up.limits["u_max"] == 0.1
    up = build_upload("fig6.5", None, None, None, board_hello("cart"), virtual_kind=None)
    assert (up.controller, up.output_delay, up.reference) == ("mode_imc", 100,
                                                             (pr.Ref.CONSTANT, 0.2, 0.0))
    assert up.cascade is None and up.limits["u_max"] == 3.3
    assert up.signal_map == {"y": "y", "u": "v_delayed", "r": "r"}
    up = build_upload("fig13.10", None, None, None, hello, virtual_kind="tank")
    assert up.controller == "pi_aw" and up.reference == (pr.Ref.CONSTANT, 0.06, 0.0)
    assert up.meta()["reference"] == {"kind": "constant", "a": 0.06, "b": 0.0}
    assert up.max_samples == up.n_samples == 3001  # the firmware ends the run itself


def test_velocity_loop_figures_run_on_the_cart() -> None:
    """Figs. 4.12 and 4.14 (issue 15 item 8): the compensated cart v_0 → y is ch. 5's cart.
    On a real cart board the firmware's fig. 4.11 loop (F_v, K_a (4.15)) drives the motor
    and records the driver voltage u; on ``virtual:cart`` (already the compensated cart)
    the actuator is v_0 itself. The open-loop card forwards v_0 (4.20)/(4.21)."""
    from sims.plants.cart import velocity_loop_gain

    for sid, ref in (("fig4.12", (pr.Ref.SINE, 0.035, 0.3)),
                     ("fig4.14", (pr.Ref.CONSTANT, 0.03, 0.0))):
        real = build_upload(sid, {"F_v": 20.0}, None, 5.0, board_hello("cart"),
                            virtual_kind=None)
        assert real.controller == "open_loop" and real.reference == ref, sid
        assert real.cascade == (20.0, velocity_loop_gain(20.0, 0.083)), sid
        assert real.signal_map == {"y": "y", "u": "u", "r": "v0"}, sid
        assert real.limits["u_max"] == 10.0  # the driver voltage behind the loop
        virtual = build_upload(sid, None, None, 5.0, virtual_hello("cart"), virtual_kind="cart")
        assert virtual.cascade is None and virtual.limits["u_max"] == 0.1, sid
        assert virtual.signal_map == {"y": "y", "u": "v0", "r": "v0"}, sid
        assert support(sid) == (True, ["cart"]), sid
        # the drive alone is another apparatus's plant: not a twin of the compensated cart
        with pytest.raises(UploadError, match="this virtual device simulates"):
            build_upload(sid, None, None, 5.0, virtual_hello("cart_drive"),
                         virtual_kind="cart_drive")
    # the open-loop input is the reference: fig. 4.7's r is the voltage u (V), not k·u
    up = build_upload("fig4.7", None, None, None, board_hello("cart"), virtual_kind=None)
    assert up.signal_map == {"y": "y", "u": "u", "r": "u"}


def test_fig4_16_runs_its_sine_sweep() -> None:
    """Fig. 4.16 is a Bode plot; on the apparatus it is measured (issue 15 item 8): the
    firmware's SWEEP generator drives v_0 = a_0 sin((ω_s/d)(e^{dt} − 1)) into the
    compensated cart, the rate d taking the sweep from ω_s to ω_e in the run's duration.
    The upload is the experiment's, not the figure's PI design (the firmware runs the
    constant-F_v loop of fig. 4.11)."""
    import math

    from sims.plants.cart import velocity_loop_gain

    params = {"a0": 0.02, "omega_start": 1.0, "omega_end": 20.0, "F_v": 30.0}
    real = build_upload("fig4.16", params, None, 60.0, board_hello("cart"), virtual_kind=None)
    assert real.controller == "open_loop"
    assert real.reference == (pr.Ref.SWEEP, 0.02, 1.0)
    assert real.reference_cd == (0.0, pytest.approx(math.log(20.0) / 60.0, rel=1e-15))
    assert real.meta()["reference"] == {"kind": "sweep", "a": 0.02, "b": 1.0, "c": 0.0,
                                        "d": real.reference_cd[1]}
    assert real.cascade == (30.0, velocity_loop_gain(30.0, 0.083))
    assert real.n_samples == 60_001 and set(real.values) == {
        "F_v", "k", "a0", "omega_start", "omega_end"}  # not the PI design's ω_b, T_1, T_2
    virtual = build_upload("fig4.16", None, None, None, virtual_hello("cart"),
                           virtual_kind="cart")
    assert virtual.signal_map == {"y": "y", "u": "v0", "r": "v0"}
    assert virtual.duration == 100.0
    # what a record measured: the experiment's estimate, with the sweep the run declared
    from sims.references import sine_sweep

    t = times(60.0, 0.001)
    d = real.reference_cd[1]
    v0 = sine_sweep(t, 0.02, 1.0, d)
    got = recorded_response("fig4.16", real.meta(), t, {"r": v0, "y": 0.5 * v0})
    np.testing.assert_allclose(got["magnitude_db"]["y_v0"], 20 * math.log10(0.5), atol=1e-9)
    assert recorded_response("fig5.14", real.meta(), t, {"r": v0, "y": v0}) is None
    with pytest.raises(ValueError, match="no complete window"):  # a run stopped after 2 s
        recorded_response("fig4.16", real.meta(), t[:2001], {"r": v0[:2001], "y": v0[:2001]})
    with pytest.raises(ParamError, match="omega_end"):
        build_upload("fig4.16", {"omega_start": 5.0, "omega_end": 2.0}, None, None,
                     virtual_hello("cart"), virtual_kind="cart")
    with pytest.raises(ParamError, match="omega_b"):  # the figure's, not the experiment's
        build_upload("fig4.16", {"omega_b": 3.0}, None, None, virtual_hello("cart"),
                     virtual_kind="cart")


def test_ch14_runs_on_the_leaky_tank() -> None:
    """Figs. 14.6–14.13 (Δt = 1 s, L = 50 s) upload to ``virtual:tank_leaky`` (v4's Δt up to
    1 s): the dead time is the firmware's N = 50, the limits the kind's."""
    for sid in ("fig14.6", "fig14.8", "fig14.11", "fig14.13"):
        up = build_upload(sid, None, None, None, virtual_hello("tank_leaky"),
                          virtual_kind="tank_leaky")
        assert (up.dt_us, up.output_delay) == (1_000_000, 50), sid
        assert up.limits["u_max"] == 0.8 and up.windows == [(-0.01, 0.2)]  # the level
        assert up.n_samples == round(up.duration) + 1
        assert up.operating_point == (0.8, 0.07)  # (fig. 14.5's equilibrium)
        assert up.meta()["operating_point"] == {"u": 0.8, "y": 0.07}
        # the real tank board: firmware 0.4.1 adds 0.8 V to the pump's deviation v
        real = build_upload(sid, None, None, None, board_hello("tank"), virtual_kind=None)
        assert real.operating_point == (0.8, 0.07) and real.windows == [(-0.01, 0.2)]
        assert runnable(sid) is None
        # an older firmware would give the pump v itself: refused, saying why
        old = dataclasses.replace(board_hello("tank"), firmware="control-lab-fw 0.4.0")
        with pytest.raises(UploadError, match=r"cannot add it \(0\.4\.1 can\)"):
            build_upload(sid, None, None, None, old, virtual_kind=None)
    # a unipolar pump around the operating point: a deviation v ≥ −0.8 V is a pump voltage
    # ≥ 0 (r_f = −0.01 m: v down to −0.134 V), the pump only refuses what 0.8 + v < 0 needs
    pump = dataclasses.replace(board_hello("tank"), polarity=pr.UNIPOLAR)
    up = build_upload("fig14.6", {"r_f": -0.01}, None, None, pump, virtual_kind=None)
    assert up.operating_point == (0.8, 0.07)
    # r_f = −0.06 m with v_max = 1.2 V, the lecture's plant: v reaches −0.806 V, a pump
    # voltage below 0
    with pytest.raises(UploadError, match="goes down to -0.005997"):
        build_upload("fig14.6", {"r_f": -0.06, "v_max": 1.2}, {}, None, pump,
                     virtual_kind=None, limits={"u_max": 1.2})
    # the closed tank's loops (ch. 13) measure y from the initial level h_init (a plant
    # setting, 0.05 m), the sensor the absolute level (12.2): the firmware subtracts it
    up = build_upload("fig13.10", None, None, None, board_hello("tank"), virtual_kind=None)
    assert up.operating_point == (0.0, 0.05) and up.initial_level == 0.05
    assert up.windows == [(-0.01, 0.2)]  # the absolute level in the tank (H = 0.2 m)
    up = build_upload("fig13.10", None, {"h_init": 0.08}, None, board_hello("tank"),
                      virtual_kind=None)
    assert up.operating_point == (0.0, 0.08) and up.initial_level == 0.08
    payload = pr.set_controller(1, 1000, [1.0], operating_point=(0.8, 0.07))
    assert payload[1] == pr.FLAG_OPERATING_POINT and payload[-16:] == struct.pack(
        "<2d", 0.8, 0.07)


def test_tank_experiments_in_absolute_levels() -> None:
    """Figs. 12.5, 12.6 and 14.5 (issue 15 item 8) draw the tank in absolute variables: the pump
    voltage u and the level as the sensor reads it (12.2). They run without an operating
    point (the firmware passes both through), the open-loop card holding u, and start at
    the level their scenario starts from (fig. 12.6: 0.045 m; fig. 14.5: the equilibrium
    of u = 0.8 V), which a virtual tank homes to."""
    up = build_upload("fig12.6", None, None, None, board_hello("tank"), virtual_kind=None)
    assert (up.controller, up.operating_point, up.reference) == (
        "open_loop", None, (pr.Ref.CONSTANT, 0.8, 0.0))
    assert up.initial_level == pytest.approx(0.045) and up.n_samples == 1201
    virtual = build_upload("fig12.6", {"h_start": 0.03}, None, None, virtual_hello("tank"),
                           virtual_kind="tank")
    assert virtual.initial_level == pytest.approx(0.03)
    # fig. 12.5's calibration drains the tank at a constant rate from h_0 = 0.169 m and
    # records the sensor's raw reading x = A0/500 beside the level (the tank's 2nd sensor)
    cal = build_upload("fig12.5", None, None, None, board_hello("tank"), virtual_kind=None)
    # the sensor's level is (12.2)'s, not fig. 12.5's true level (12.1)
    assert cal.n_y == 2 and cal.signal_map == {"y": "y_lecture", "y1": "x", "u": "u",
                                               "r": "u"}
    assert cal.reference[0] == pr.Ref.CONSTANT and cal.reference[1] < 0.0  # draining
    assert cal.initial_level == pytest.approx(0.169) and cal.operating_point is None
    # the loops of ch. 13 feed back and record the level only
    assert build_upload("fig13.5", None, None, None, board_hello("tank"),
                        virtual_kind=None).n_y == 1
    step = build_upload("fig14.5", None, None, None, board_hello("tank"), virtual_kind=None)
    assert step.operating_point is None and step.reference == (pr.Ref.CONSTANT, 0.8 + 0.15, 0.0)
    # the absolute pump voltage may reach the apparatus's whole 0.8 + 0.8 V
    assert step.limits["u_max"] == 1.6
    assert step.initial_level == pytest.approx(0.07, abs=1e-9)  # fig. 14.5's equilibrium
    with pytest.raises(UploadError, match="Torricelli tank"):
        build_upload("fig14.5", None, None, None, virtual_hello("tank_leaky"),
                     virtual_kind="tank_leaky")


def test_limits_are_finite_and_within_the_ceilings() -> None:
    """Kills «limits students cannot lift»: every limit of a request is a finite number in
    the v4 range and within the device's HELLO ceilings, else a LimitError whose entries
    name the field and the allowed range (the app's 422 shape)."""
    hello = virtual_hello("cart")  # u_max ≤ 0.1, u_fault ≤ 1, y ∈ [−0.3, 0.3]

    def refused(limits: dict) -> dict[str, dict]:
        with pytest.raises(LimitError) as err:
            build_upload("fig5.14", None, None, 1.0, hello, virtual_kind="cart",
                         limits=limits)
        entries = err.value.errors
        assert all(set(e) == {"loc", "field", "value", "msg", "allowed", "type"}
                   for e in entries)
        return {e["field"]: e for e in entries}

    bad = refused({"y_min": -1e300, "y_max": 1e300, "u_max": 1e300, "u_fault": 1e300})
    assert set(bad) == {"y_min", "y_max", "u_max", "u_fault"}
    assert bad["u_max"]["loc"] == ["limits", "u_max"]
    assert bad["u_max"]["allowed"] == {"min": 0.0, "max": 0.1, "exclusive_min": True}
    assert "0.1" in bad["u_max"]["msg"] and bad["u_max"]["msg"].startswith("limits.u_max:")
    assert bad["u_fault"]["allowed"] == {"min": 0.0, "max": pytest.approx(1.0)}
    assert bad["y_max"]["allowed"] == {"min": -0.3, "max": 0.3}
    for inf in (float("inf"), float("-inf"), float("nan"), "inf", "1.0", None, True):
        assert set(refused({"u_max": inf})) == {"u_max"}, inf
    assert set(refused({"u_max": 0.0})) == {"u_max"}
    assert set(refused({"u_fault": -1.0})) == {"u_fault"}
    for wd in (20, 40, 99, 1001, 150.5):  # the watchdog floor: 2 × the 50 ms heartbeat
        e = refused({"watchdog_ms": wd})["watchdog_ms"]
        assert e["allowed"] == {"min": 100.0, "max": 1000.0, "unit": "ms"}, wd
        assert "between 100 and 1000 ms" in e["msg"]
    assert set(refused({"y_min": 0.2, "y_max": 0.1})) == {"y_min"}
    assert set(refused({"y_min": 0.35})) == {"y_min"}  # beyond the ceiling window
    assert set(refused({"v_max": 1.0})) == {"v_max"}
    # narrowing is allowed; u_fault 0 is the ceiling
    up = build_upload("fig5.14", None, None, 1.0, hello, virtual_kind="cart", limits={
        "u_max": 0.05, "u_fault": 0, "y_min": -0.2, "y_max": 0.25, "watchdog_ms": 100})
    assert up.limits == {"u_max": 0.05, "u_fault": 0.0, "y_min": -0.2, "y_max": 0.25,
                         "watchdog_ms": 100.0}
    assert up.windows == [(-0.2, 0.25)]
    up = build_upload("fig5.14", None, None, 1.0, hello, virtual_kind="cart",
                      limits={"watchdog_ms": 1000})
    assert up.limits["watchdog_ms"] == 1000.0


def test_defaults_never_exceed_the_ceilings() -> None:
    """A board whose ceilings are tighter than the kind's defaults gets the ceilings."""
    tight = dataclasses.replace(board_hello("cart"), u_max_ceiling=2.0,
                                windows=((-0.25, 0.2),))
    up = build_upload("fig6.5", None, None, None, tight, virtual_kind=None)
    assert up.limits["u_max"] == 2.0 and up.windows == [(-0.25, 0.2)]


def test_apparatus_and_polarity_refusals() -> None:
    """A real board must name its apparatus; a unipolar apparatus (a pump: u ≥ 0) refuses
    a scenario whose simulated input goes negative; a run longer than max_run_s is
    refused before anything is sent."""
    for anonymous in ("generic", ""):
        hello = dataclasses.replace(firmware_hello(), apparatus=anonymous)
        with pytest.raises(UploadError, match="does not say what it is wired to"):
            build_upload("fig5.14", None, None, None, hello, virtual_kind=None)
    pump = dataclasses.replace(board_hello("tank"), polarity=pr.UNIPOLAR)
    with pytest.raises(UploadError, match=r"u ≥ 0 only .* goes down to -0\.\d+"):
        build_upload("fig13.7", None, None, None, pump, virtual_kind=None)
    assert build_upload("fig13.5", None, {}, None, pump, virtual_kind=None).n_y == 1  # ideal
    short = dataclasses.replace(board_hello("tank"), max_run_s=100.0)
    with pytest.raises(UploadError, match="longer than the apparatus 'tank' allows"):
        build_upload("fig13.5", None, None, None, short, virtual_kind=None)
    assert build_upload("fig13.5", None, None, 99.0, short, virtual_kind=None)


def test_refusals() -> None:
    hello = firmware_hello()
    # a tank board flashed before its sketch reported x = A0/500 (one sensor): no fig. 12.5
    one_sensor = dataclasses.replace(board_hello("tank"), sensors=1)
    with pytest.raises(UploadError, match="fig12.5 measures 2 signals; the device's "
                                          "apparatus 'tank' has 1 sensor"):
        build_upload("fig12.5", None, None, None, one_sensor, virtual_kind=None)
    with pytest.raises(UploadError, match="frequency-response"):  # no experiment declared
        build_upload("smc-fig6", None, None, None, hello, virtual_kind=None)
    v3_range = dataclasses.replace(virtual_hello("tank_leaky"), dt_max_us=100_000)
    with pytest.raises(UploadError, match="1000000 µs"):
        build_upload("fig14.6", None, None, None, v3_range, virtual_kind="tank_leaky")
    with pytest.raises(UploadError, match="plant 'rc2_delay'"):
        build_upload("fig2.4", None, None, None, hello, virtual_kind="cart")
    # a board wired to the cart runs neither pendulum, whatever it is told
    cart_board = dataclasses.replace(hello, apparatus="cart", sensors=1)
    with pytest.raises(UploadError, match="wired to the 'cart' apparatus; fig7.6"):
        build_upload("fig7.6", None, None, None, cart_board, virtual_kind=None)
    assert build_upload("fig5.14", None, None, None, cart_board, virtual_kind=None).n_y == 1
    one_sensor = dataclasses.replace(board_hello("two_wheel"), sensors=1)
    with pytest.raises(UploadError, match="measures 2 signals; .* has 1 sensor"):
        build_upload("fig16.5", None, None, None, one_sensor, virtual_kind=None)
    less = dataclasses.replace(hello, controllers={
        k: v for k, v in hello.controllers.items() if k != "mode_imc"})
    with pytest.raises(UploadError, match="does not offer controller 'mode_imc'"):
        build_upload("fig6.5", None, None, None, less, virtual_kind="cart_delay")
    with pytest.raises(UploadError, match="unknown limit"):
        build_upload("fig5.14", None, None, None, cart_board, virtual_kind=None,
                     limits={"v_max": 1.0})
    sc = get_scenario("fig5.14")
    values, plant, duration, _ = validate_request(sc, None, None, None, None)
    setup = sc.build(values, plant, sc.dt, duration)
    undeclared = dataclasses.replace(setup, reference_spec=None)
    with pytest.raises(UploadError, match="SET_REFERENCE"):
        plan_upload(sc, values, plant, duration, undeclared, hello, virtual_kind="cart")


def test_support_of_every_scenario() -> None:
    """fig6.5/fig6.8 run on a real device too (a board wired to the cart); open loops do
    not; ch. 14's Δt = 1 s does (protocol v4)."""
    got = {}
    for sc in list_scenarios():
        real, kinds = support(sc.id)
        # every runnable scenario has its virtual twin and runs on its real apparatus
        assert real == (bool(kinds) and sc.id not in VIRTUAL_ONLY or sc.id in REAL_ONLY), \
            sc.id
        if kinds and not _open_loop(sc.id):
            got[sc.id] = kinds
    assert got == RUNNABLE


def test_scenario_list_says_which_devices_run_it(client: TestClient) -> None:
    items = {s["id"]: s for s in client.get("/api/scenarios").json()}
    assert items["fig6.5"]["hardware"] == {"runnable": True,
                                           "virtual": ["virtual:cart_delay"]}
    assert items["parallel-fig6"]["hardware"] == {"runnable": False, "virtual": []}
    assert {k for k, s in items.items() if s["hardware"]["runnable"]
            and not _open_loop(k)} == set(RUNNABLE) - VIRTUAL_ONLY
    ports = {p["port"] for p in client.get("/api/hardware/ports").json()}
    for s in items.values():
        assert set(s["hardware"]["virtual"]) <= ports
    d = client.get("/api/scenarios/fig6.8").json()
    assert d["hardware"] == {"runnable": True, "virtual": ["virtual:cart_delay"]}
    # fig. 4.13 is fig4.12's (v_0 into the compensated cart); fig. 4.16's sweep runs on the
    # same compensated cart
    for fig in ("fig4.13", "fig4.16"):
        assert client.get(f"/api/scenarios/{fig}").json()["hardware"] == {
            "runnable": True, "virtual": ["virtual:cart"]}
    assert items["smc-fig6"]["hardware"] == {"runnable": False, "virtual": []}


@pytest.mark.skipif(shutil.which("g++") is None or shutil.which("make") is None,
                    reason="g++ or make missing")
def test_firmware_hello_is_the_cores() -> None:
    """The core's HELLO_REPLY lists the cards; :func:`firmware_hello` is that reply."""
    from hardware.virtual import load_core

    so = load_core()
    dev = so.cl_device_new()
    try:
        wire = pr.encode_frame(pr.Msg.HELLO, 1, pr.hello())
        so.cl_device_feed(dev, wire, len(wire))
        buf = ctypes.create_string_buffer(4096)
        n = so.cl_device_read(dev, buf, len(buf))
        frame = next(iter(pr.FrameParser().feed(buf.raw[:n])))
    finally:
        so.cl_device_free(dev)
    assert frame.type == pr.Msg.HELLO_REPLY
    assert pr.parse_hello_reply(frame.payload) == firmware_hello()
    assert so.cl_firmware_version().decode() == pr.FIRMWARE_VERSION


def test_boards_are_the_sketchs_rigs() -> None:
    """:data:`hardware.plants.BOARDS` (what the app assumes a real board reports) is the
    sketch's ``make_apparatus()``: name, polarity, ceilings and windows of every rig."""
    import ast
    import math
    import re
    from pathlib import Path

    from hardware.plants import BIPOLAR, BOARDS, UNIPOLAR

    src = (Path(__file__).resolve().parents[1] / "hardware" / "firmware" / "control_lab"
           / "control_lab.ino").read_text()
    body = src[src.index("cl::Apparatus make_apparatus()"):]
    body = body[:body.index("return a;")]
    consts = {"kPi": math.pi, "kDriverFullScaleV": 3.3}
    rigs = re.split(r"case Rig::k\w+:", body)[1:]
    assert len(rigs) == len(BOARDS)

    def value(text: str) -> float:
        # the sketch's constant expressions: numbers, the constants above, + - * / only
        def walk(node: ast.AST) -> float:
            if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)):
                return float(node.value)
            if isinstance(node, ast.Name):
                return consts[node.id]
            if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
                return -walk(node.operand)
            if isinstance(node, ast.BinOp) and isinstance(node.op, (ast.Div, ast.Mult)):
                a, b = walk(node.left), walk(node.right)
                return a / b if isinstance(node.op, ast.Div) else a * b
            raise AssertionError(ast.dump(node))

        return walk(ast.parse(text.strip(), mode="eval").body)

    for rig in rigs:
        name = re.search(r'a\.name = "(\w+)"', rig).group(1)
        c = BOARDS[name]
        pol = re.search(r"a\.polarity = cl::kPolarity(\w+)", rig).group(1)
        assert {"Bipolar": BIPOLAR, "Unipolar": UNIPOLAR}[pol] == c.polarity, name
        for key in ("u_max", "u_fault", "max_run_s"):
            assert value(re.search(rf"a\.{key} = ([^;]+);", rig).group(1)) == getattr(
                c, key), (name, key)
        n = int(re.search(r"a\.n_windows = (\d+);", rig).group(1))
        assert n == len(c.windows), name
        for i in range(n):
            lo = value(re.search(rf"a\.y_min\[{i}\] = ([^;]+);", rig).group(1))
            hi = value(re.search(rf"a\.y_max\[{i}\] = ([^;]+);", rig).group(1))
            assert (lo, hi) == c.windows[i], (name, i)
