"""Ch. 5's fitted apparatus preset (:mod:`sims.plants.positioning_fit`, issue 16): the committed
Stribeck friction is what the fit gives, and with it the twin reproduces the lecture's
experimental numbers: the motor driven open loop stops below 0.1 V (fig. 4.7), the P loop
stops 1.3 mm short (fig. 5.3) and the saturated IMC does not overshoot (fig. 5.14); the
integral loops' 0.1 mm (figs. 5.6, 5.8) stays a known gap."""

from __future__ import annotations

import pytest

from sims import run
from sims.plants import cart
from sims.plants import positioning_fit as pf

APPARATUS = {"preset": "apparatus"}


def test_the_committed_fit_is_the_fit() -> None:
    computed = pf.compute()
    committed = pf.fitted()
    assert set(computed) == set(committed)
    for key, value in computed.items():
        if isinstance(value, float):
            assert committed[key] == pytest.approx(value, rel=1e-6, abs=1e-9), key
        else:
            assert committed[key] == value, key
        assert pf.apparatus_preset()["dead_zone"] == committed["dead_zone_V"]


def test_the_fit_reproduces_figs_4_7_and_5_3() -> None:
    f = pf.fitted()
    d, d_r, v_s = f["dead_zone_V"], f["running_friction_V"], f["stribeck_speed_m_s"]
    k_true = f["k_true_m_per_s_V"]
    assert cart.open_loop_stop_voltage(d, d_r, v_s, k_true) == pytest.approx(0.1, abs=1e-9)
    # the breakaway is the dead zone of (5.2)'s stop: K_a d T / F_v = 1.3 mm, and it is
    # the 0.12 V the lecture adds to cancel the dead zone (ch. 6, note 2)
    T = 0.5
    assert cart.equivalent_velocity_dead_zone(d, 35.0, 0.083) * T == pytest.approx(
        1.3e-3, abs=2e-6)
    assert d == pytest.approx(0.12, abs=0.005)
    # one speed per command: no stick-slip
    assert cart.closed_loop_is_monotone(d, d_r, v_s, k=k_true)
    assert not cart.closed_loop_is_monotone(d, d_r, 0.5 * v_s, k=k_true)


def test_the_preset_reproduces_the_lecture_experiments() -> None:
    p = run("fig5.3", plant=APPARATUS)
    assert all(abs(abs(s["steady_state_error"]) - 1.3e-3) < 0.05e-3 for s in p.steps)
    assert abs(p.metrics["steady_state_error"]) == pytest.approx(1.3e-3, abs=2e-6)
    imc = run("fig5.14", plant=APPARATUS)
    assert imc.metrics["overshoot_pct"] <= 0.5  # "オーバーシュートも抑えられている"
    assert abs(imc.metrics["steady_state_error"]) < 0.01 * 0.02  # converges
    sat = run("fig5.12", plant=APPARATUS)
    assert abs(sat.metrics["steady_state_error"]) > 1e-3  # does not reach the target
    for fid in ("fig5.6", "fig5.8"):  # "0.1 mm 程度": the twin leaves less (a known gap)
        e = abs(run(fid, plant=APPARATUS).metrics["steady_state_error"])
        assert 0.01e-3 < e < 0.05e-3


def test_a_dead_zone_alone_cannot_give_the_lecture_numbers() -> None:
    """The 0.1 V of fig. 4.7 as a dead zone leaves 1.06 mm; the 0.12 V that leaves 1.3 mm
    makes fig. 5.14 overshoot (the friction must fall once the cart moves)."""
    q = pf.quantization()
    low = run("fig5.3", plant={"dead_zone": 0.1, "quantization": q}).metrics
    assert abs(low["steady_state_error"]) == pytest.approx(1.06e-3, abs=0.01e-3)
    high = run("fig5.14", plant={"dead_zone": 0.12, "quantization": q}).metrics
    assert high["overshoot_pct"] > 3.0


def test_the_friction_is_off_by_default() -> None:
    """No Stribeck speed: the plain dead-zone kernels, bit for bit."""
    plain = cart.velocity_loop(dead_zone_V=0.12)
    off = cart.velocity_loop(dead_zone_V=0.12, running_friction_V=0.05)
    assert off.rhs is plain.rhs and list(off.p) == list(plain.p)
    on = cart.velocity_loop(dead_zone_V=0.12, stribeck_speed=0.005)
    assert on.rhs is cart.friction_loop_rhs and not on.linear
    assert cart.velocity_loop().linear


def test_the_running_speed_solves_the_velocity_loop() -> None:
    """ẏ = k(u − f(ẏ)) with u = F_v(v_0/K_a − ẏ) ((4.1), (4.8)–(4.10), (4.16))."""
    import numpy as np

    pre = pf.apparatus_preset()
    d, v_s = pre["dead_zone"], pre["stribeck_speed"]
    plant = cart.velocity_loop(dead_zone_V=d, stribeck_speed=v_s)
    K_a = cart.velocity_loop_gain(35.0, 0.083)
    y = np.zeros(3)
    for v0 in (0.004, 0.008, 0.015, -0.01):  # above the breakaway K_a d / F_v = 2.6 mm/s
        plant.output(np.zeros(1), np.array([v0]), plant.p, y)
        w, u = y[1], y[2]
        assert u == pytest.approx(35.0 * (v0 / K_a - w), abs=1e-12)
        assert abs(w) == pytest.approx(0.083 * (abs(u) - cart.stribeck_friction(
            abs(w), d, 0.0, v_s)), abs=1e-12)
    plant.output(np.zeros(1), np.array([0.9 * d * K_a / 35.0]), plant.p, y)
    assert y[1] == 0.0  # below the breakaway the cart stays at rest


def test_one_apparatus_for_ch4_and_ch5() -> None:
    """Fig. 4.7 runs on ch. 5's fitted apparatus: its least squares reads the lecture's
    k = 0.083 (4.7) off the friction drive whose running gain is the fitted k_true, and the
    running motor stops near 0.1 V; fig. 5.3's P offset stays 1.3 mm."""
    d = run("fig4.7", plant={"preset": "apparatus"}).design
    assert d["k_identified"] == pytest.approx(0.083, abs=5e-7)  # (4.7)
    assert d["k_true"] == pf.fitted()["k_true_m_per_s_V"] > 0.083
    assert d["dead_zone_identified"] == pytest.approx(0.1, abs=0.01)  # fig. 4.7
    assert d["stop_voltage_true"] == pytest.approx(0.1, abs=1e-9)
    # a plain dead zone of 0.1 V (the old twin) reads a much smaller k: the data decide
    plain = run("fig4.7", plant={"dead_zone": 0.1}).design
    assert plain["k_identified"] < 0.06
