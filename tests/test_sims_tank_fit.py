"""Fig. 14.5's fitted apparatus preset (:mod:`sims.plants.tank_fit`, issue 16): the committed
flow coefficient is what the fit gives, and with it the twin reproduces the lecture's
experimental numbers k = 0.2267 m/V, T = 230 s (14.28) and the 0.104 m equilibrium, while
the identification reads them off the record (changing the apparatus changes them)."""

from __future__ import annotations

import numpy as np
import pytest

from sims import run
from sims.plants import tank_fit


def test_the_committed_fit_is_the_fit() -> None:
    assert tank_fit.fitted()["f_true"] == pytest.approx(tank_fit.fit_flow_coefficient(),
                                                        abs=1e-6)
    assert tank_fit.apparatus_preset_orifice() == {"f_true": tank_fit.fitted()["f_true"]}


def test_the_preset_reproduces_the_lecture_experiment() -> None:
    d = run("fig14.5", plant={"preset": "apparatus"}).design
    assert d["T"] == pytest.approx(230.0, abs=0.5)  # (14.28), printed "230"
    assert d["h_end"] == pytest.approx(0.104, abs=5e-4)  # fig. 14.5
    # k = Δy(∞)/Δu: the slower tank has not settled at 2000 s (the preset's note says so);
    # a longer record gives the lecture's 0.2267
    assert d["k"] == pytest.approx(0.2266, abs=5e-5)
    longer = run("fig14.5", plant={"preset": "apparatus"}, duration=3000.0).design
    assert longer["k"] == pytest.approx(0.2267, abs=5e-5)  # (14.28)
    assert longer["T"] == pytest.approx(230.0, abs=0.5)
    assert d["f_apparatus"] == tank_fit.fitted()["f_true"]


def test_identification_comes_from_the_record() -> None:
    """T is the 63 % time of the simulated record, not a parameter: exercise 12.1's
    f = 0.9 drains faster (T ≈ 190 s), the parameter T of the dashed linear model does not
    move it, and a still faster orifice shortens it further."""
    ideal = run("fig14.5").design
    assert 185.0 < ideal["T"] < 195.0 and ideal["T"] == ideal["T_63"]
    assert run("fig14.5", T=150.0).design["T"] == ideal["T"]
    assert run("fig14.5", plant={"f_true": 1.0}).design["T"] < ideal["T"]
    assert ideal["k"] == pytest.approx(0.2267, abs=5e-4)  # the pump fits both equilibria


def test_the_committed_level_sensor_is_the_fit() -> None:
    """Fig. 12.5's apparatus sensor: the resistive sensor the lecture's (12.2) calibrates
    best — (12.2) reads it within 0.7 mm over the draining experiment's levels (12.1)."""
    fitted, committed = tank_fit.fit_level_sensor(), tank_fit.apparatus_level_sensor()
    for name in ("supply", "r0", "gradient"):
        assert getattr(committed, name) == pytest.approx(getattr(fitted, name), rel=1e-6)
    error = np.max(np.abs(tank_fit.lecture_reading_error(committed)))
    assert error == pytest.approx(tank_fit.fitted()["level_sensor"]["max_reading_error_m"],
                                  abs=1e-8)
    assert error < 7e-4
    assert committed.check(0.2) is None  # it reads every level of the 0.2 m tank
    h = np.linspace(0.0, 0.2, 11)
    np.testing.assert_allclose(committed.level(committed.voltage(h)), h, atol=1e-12)


def test_the_true_gain_is_the_equilibria_the_record_approaches() -> None:
    """Fig. 14.5's truth: the twin's static gain between its two equilibria is the
    lecture's (0.104 − 0.07)/0.15 = 0.2267; the 2000 s record of the slower 'apparatus'
    tank reads slightly less (its preset note), the truth stays."""
    d = run("fig14.5", plant={"preset": "apparatus"}).design
    assert d["k_true"] == pytest.approx((0.104 - 0.07) / 0.15, abs=1e-9)
    assert d["k"] < d["k_true"]
