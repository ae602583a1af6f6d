"""The identification path of the experiment figures (issue 16): the lecture's procedure
(``Scenario.identifies``, :func:`sims.runner.identify_record`) runs on a record — the
simulation's, or any measured one — and its result comes from that data: change the data
or the apparatus and it changes. Facts about identified numbers name the simulated
apparatus's true value (``Fact.truth``) shown beside the printed and the identified one."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from sims import ParamError, get_scenario, list_scenarios, run
from sims.engine import SimResult, simulate
from sims.facts import check
from sims.runner import identify_record, validate_request
from sims.scenarios.base import Fact

IDENTIFYING = sorted(sc.id for sc in list_scenarios() if sc.identifies)


def _record(scenario_id: str, params: dict[str, Any] | None = None,
            plant: dict[str, Any] | None = None) -> SimResult:
    """The raw simulated record of a run (what a device would have measured)."""
    sc = get_scenario(scenario_id)
    values, plant_values, duration, _ = validate_request(sc, params or {}, plant, None, None)
    setup = sc.build(values, plant_values, sc.dt, duration)
    if setup.sim is not None:
        return setup.sim
    return simulate(setup.plant, setup.controller, setup.ref, sc.dt, sensor=setup.sensor,
                    d_in=setup.d_in, d_out=setup.d_out, in_delay=setup.in_delay,
                    out_delay=setup.out_delay)


def _identify(scenario_id: str, rec: SimResult, y: np.ndarray | None = None,
              plant: dict[str, Any] | None = None) -> dict[str, Any]:
    return identify_record(scenario_id, None, plant, None, rec.t,
                           rec.y_meas if y is None else y, rec.u_applied)


def test_the_experiment_figures_identify_from_their_record() -> None:
    assert IDENTIFYING == ["fig1.2", "fig1.4", "fig12.5", "fig12.6", "fig14.5", "fig4.7",
                           "fig6.4"]


@pytest.mark.parametrize("scenario_id", IDENTIFYING)
@pytest.mark.parametrize("preset", ["ideal", "apparatus"])
def test_a_record_identifies_what_the_run_shows(scenario_id: str, preset: str) -> None:
    """The run's identified design values are the procedure applied to its own record."""
    plant = {"preset": preset}
    design = run(scenario_id, plant=plant, max_points=None).design
    found = _identify(scenario_id, _record(scenario_id, plant=plant), plant=plant)
    assert set(get_scenario(scenario_id).identifies) <= set(found) | {
        k for k, v in design.items() if v is None}
    for key in get_scenario(scenario_id).identifies:
        if isinstance(design[key], float):
            assert found[key] == pytest.approx(design[key], rel=1e-12, abs=1e-15), key
        elif isinstance(design[key], dict):  # a curve: the record's part (no twin truth)
            assert found[key] == {k: design[key][k] for k in found[key]}, key
        else:
            assert found[key] == design[key], key


def test_the_identified_gain_follows_the_data() -> None:
    """Scale a record's output and the identified gains scale with it; the simulation's
    parameters do not enter (fig. 6.4 (6.24), fig. 4.7 (4.7), fig. 1.2 (1.2), fig. 14.5
    (14.28))."""
    for sid, key in (("fig6.4", "k_identified"), ("fig4.7", "k_identified"),
                     ("fig1.2", "k_identified"), ("fig1.4", "k_identified")):
        rec = _record(sid)
        base = _identify(sid, rec)[key]
        assert _identify(sid, rec, 1.1 * rec.y_meas)[key] == pytest.approx(1.1 * base,
                                                                            rel=1e-6), sid
    rec = _record("fig14.5")
    y0 = rec.y_meas[0, 0]
    found = _identify("fig14.5", rec, y0 + 2.0 * (rec.y_meas - y0))
    assert found["k"] == pytest.approx(2.0 * run("fig14.5").design["k"], rel=1e-9)
    # a record twice as slow: the 63 % time doubles
    slow = identify_record("fig14.5", None, None, 4000.0, np.arange(len(rec.t)) * 2.0,
                           rec.y_meas, rec.u_applied)
    assert slow["T"] == pytest.approx(2.0 * run("fig14.5").design["T"], rel=1e-3)


def test_the_calibration_cubic_comes_from_the_sensor() -> None:
    """Fig. 12.5: under 'ideal' the sensor is (12.2) itself and the fit returns it; the
    'apparatus' sensor (resistive, fitted once) gives another cubic within 2 mm of the
    lecture's curve; changing the sensor, its noise seed or h_0 changes the coefficients."""
    coeff = ("c0", "c1", "c2", "c3")
    ideal = run("fig12.5").design
    np.testing.assert_allclose([ideal[c] for c in coeff], [0.160, 0.369, -0.664, 0.190],
                               atol=1e-9)  # (12.2), returned (the ideal sensor is it)
    app = run("fig12.5", plant={"preset": "apparatus"}).design
    assert app["lecture_curve_deviation"] <= 0.002
    assert app["sensor_fit_error"] <= 0.005  # the noise's share: the lecture's 5 mm
    others = [
        run("fig12.5", plant={"preset": "apparatus", "noise_seed": 3}).design,
        run("fig12.5", plant={"preset": "apparatus", "sensor_gradient": 2.6}).design,
        run("fig12.5", h0=0.15, plant={"preset": "apparatus"}).design,
    ]
    for other in others:
        assert max(abs(other[c] - app[c]) for c in coeff) > 1e-3
    steeper = others[1]
    assert steeper["lecture_curve_deviation"] > 5 * app["lecture_curve_deviation"]
    # the calibration figure draws the twin sensor's true curve beside the fit and (12.2)
    curve = app["calibration_curve"]
    assert len(curve["y_true"]) == len(curve["x_fit"]) == len(curve["y_fit"])
    # a record's calibration knows nothing of the twin's truth
    rec = _record("fig12.5", plant={"preset": "apparatus"})
    found = _identify("fig12.5", rec, plant={"preset": "apparatus"})
    assert "y_true" not in found["calibration_curve"] and "sensor_fit_error" not in found


def test_a_sensor_that_cannot_read_the_tank_is_refused() -> None:
    with pytest.raises(ParamError, match="plant.sensor_r0.*vanish"):
        run("fig12.5", plant={"preset": "apparatus", "sensor_gradient": 3.5,
                              "sensor_r0": 0.5})
    with pytest.raises(ParamError, match="sensor_gradient.*between 0.0 and 3.5"):
        run("fig12.5", plant={"sensor_gradient": 30.0})
    # one constant moved alone: the others are the fitted ones (a slider a student drags)
    alone = run("fig12.5", plant={"sensor_gradient": 2.0}).design
    assert 0.001 < alone["lecture_curve_deviation"] < 0.05


def test_a_record_too_short_or_a_figure_without_identification_is_refused() -> None:
    with pytest.raises(ValueError, match="1 sample"):
        identify_record("fig6.4", None, None, None, np.zeros(1), np.zeros((1, 1)),
                        np.zeros(1))
    with pytest.raises(ValueError, match="identifies nothing"):
        identify_record("fig5.14", None, None, None, np.arange(3.0), np.zeros((3, 1)),
                        np.zeros(3))


def test_the_level_read_through_the_lecture_cubic_is_not_the_truth() -> None:
    """Fig. 12.6 reads the apparatus's sensor through (12.2): k is identified close to, not
    at, the simulated tank's own k (shown beside it)."""
    d = run("fig12.6", plant={"preset": "apparatus"}).design
    assert d["k_true"] == 0.0012 and d["k"] != d["k_true"]
    assert d["k"] == pytest.approx(0.0012, abs=5e-5)  # (12.4), printed "0.0012"


def _truth_facts() -> list[tuple[str, Fact]]:
    return [(sc.id, f) for sc in list_scenarios() for f in sc.facts if f.truth]


def test_identified_facts_name_the_true_value() -> None:
    named = {(sid, f.id) for sid, f in _truth_facts()}
    assert {("fig1.2", "k_fit"), ("fig1.2", "T_fit"), ("fig1.4", "k_fit"),
            ("fig1.4", "T1_fit"), ("fig1.4", "T2_fit"), ("fig4.7", "k"),
            ("fig4.7", "dead_zone"), ("fig6.4", "k"), ("fig6.4", "k_apparatus"),
            ("fig12.6", "k"), ("fig14.5", "k"),
            ("fig12.6", "k_apparatus")} <= named


@pytest.mark.parametrize("scenario_id", sorted({sid for sid, _ in _truth_facts()}))
def test_every_true_value_is_a_number_of_the_same_run(scenario_id: str) -> None:
    for c in check(scenario_id):
        if c.fact.truth:
            assert isinstance(c.truth, float) and math.isfinite(c.truth), c.fact.id
            assert c.fact.to_dict()["truth"] == c.fact.truth


def test_a_truth_is_one_plain_path() -> None:
    from sims.params import Text

    with pytest.raises(ValueError, match="one plain path"):
        Fact("x", Text("x", "x"), "(1.2)", "design.k", "1", truth="design.k@apparatus")
    with pytest.raises(ValueError, match="needs a number"):
        Fact("x", Text("x", "x"), "(1.2)", "design.k", truth="design.k")


def test_the_second_order_fit_reads_the_record() -> None:
    """Fig. 1.4's (1.9) fitted by least squares to the record: the lecture's own transfer
    function as data gives back its 0.983, 2.21, 2.13; the twin's circuit gives its own."""
    from sims.design.calibration import lag2_step, lag2_step_fit

    rec = _record("fig1.4")
    lecture = lag2_step(rec.t, 0.983, 2.21, 2.13)[:, None]  # (1.9) as a record
    found = _identify("fig1.4", rec, lecture)
    assert (found["k_identified"], found["T1_identified"], found["T2_identified"]) == \
        pytest.approx((0.983, 2.21, 2.13), abs=1e-6)
    d = run("fig1.4", plant={"preset": "apparatus"}).design
    assert d["T1_identified"] == pytest.approx(d["T1_true"], abs=0.01)
    assert d["T2_identified"] == pytest.approx(d["T2_true"], abs=0.01)
    assert math.isnan(lag2_step_fit(rec.t, np.zeros(len(rec.t)), 0.0).k)


def test_a_record_without_a_step_response_says_why() -> None:
    """(1.9)'s fit on a device record that is too short or flat: null values with the
    reason, in both languages."""
    t = np.arange(3) * 0.1
    short = identify_record("fig1.4", None, None, None, t, np.zeros((3, 1)), np.ones(3))
    assert short["k_identified"] is None
    assert short["identification_notes_i18n"]["k_identified"]["id"] == \
        "identification.too_few_for_lag2"
    t = np.arange(100) * 0.1
    flat = identify_record("fig1.4", None, None, None, t, np.zeros((100, 1)), np.ones(100))
    assert flat["identification_notes_i18n"]["T1_identified"]["id"] == \
        "identification.no_step_response"
    assert flat["identification_notes_i18n"]["T1_identified"]["ja"]


def test_a_record_missing_a_signal_is_refused_clearly() -> None:
    """Fig. 12.5 reads the raw sensor x: a level-only record is a named error."""
    t = np.arange(200) * 0.1
    with pytest.raises(ValueError, match="1 measured signal.*fig12.5"):
        identify_record("fig12.5", None, None, None, t, np.zeros((200, 1)), np.ones(200))
