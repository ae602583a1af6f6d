"""Every text a scenario page shows comes from the server in Japanese and English.

Labels of metrics, design keys, panels, choices and methods (``GET /api/scenarios/{id}``),
and every note a run returns (message ids with ja/en texts), for every scenario driven
through its presets and edge parameters. Japanese texts carry no English words (runs of
four or more ASCII letters) except the symbols and units of :data:`ASCII_OK`; English
texts carry no Japanese.
"""

from __future__ import annotations

import re
from typing import Any

import orjson
import pytest
from fastapi.testclient import TestClient

from sims import facts as facts_mod
from sims.labels import DESIGN_KINDS
from sims.messages import MESSAGES, Message, from_english, message
from sims.runner import preset_param, run
from sims.scenarios import get_scenario, list_scenarios
from sims.scenarios.base import Scenario

#: ASCII words a Japanese text may contain: lecture symbols, abbreviations, units, names
ASCII_OK = frozenset({"SIMC", "Arduino"})
_ASCII_WORD = re.compile(r"[A-Za-z]{4,}")
_JAPANESE = re.compile(r"[\u3040-\u30ff\u3400-\u4dbf\u4e00-\u9fff\uff00-\uffef]")


def english_words(ja: str) -> list[str]:
    """Runs of ≥ 4 ASCII letters in a Japanese text that are not in :data:`ASCII_OK`."""
    return [w for w in _ASCII_WORD.findall(ja) if w not in ASCII_OK]


def assert_texts(where: str, text: Any) -> None:
    """``text`` is ``{"ja", "en"}``, both non-empty, each in its own language."""
    assert isinstance(text, dict) and set(text) >= {"ja", "en"}, (where, text)
    ja, en = text["ja"], text["en"]
    assert isinstance(ja, str) and ja.strip(), (where, text)
    assert isinstance(en, str) and en.strip(), (where, text)
    assert not english_words(ja), (where, ja, english_words(ja))
    assert not _JAPANESE.search(en), (where, en)


# ------------------------------------------------------------------------------- messages


def test_english_word_check() -> None:
    assert english_words("整定時間 (±2 %)") == []
    assert english_words("SIMC 法の K_P") == []
    assert english_words("steps: 最後のステップ") == ["steps"]


@pytest.mark.parametrize("msg_id", sorted(MESSAGES))
def test_every_message_has_both_texts(msg_id: str) -> None:
    spec = MESSAGES[msg_id]
    params = {name: 12.3456 for name in re.findall(r"{(\w+)", spec.en)}
    assert set(params) == set(re.findall(r"{(\w+)", spec.ja)), msg_id
    m = Message(msg_id, params)
    assert_texts(msg_id, m.to_dict())


@pytest.mark.parametrize("msg_id", sorted(k for k, v in MESSAGES.items() if "{" in v.en))
def test_numbers_read_the_same_in_both_languages(msg_id: str) -> None:
    names = re.findall(r"{(\w+)", MESSAGES[msg_id].en)
    m = Message(msg_id, dict.fromkeys(names, 0.00512345))
    shown = re.findall(r"\d[\d.e+-]*", m.en)
    for number in shown:
        assert number in m.ja, (msg_id, number, m.ja)


def test_message_wire_form() -> None:
    m = message("metrics.diverged", t=0.0051234)
    assert m.to_dict() == {"id": "metrics.diverged", "en": "simulation diverged at t=0.005123 s",
                           "ja": "t = 0.005123 s でシミュレーションが発散した",
                           "params": {"t": 0.0051234}}
    assert message("metrics.sampled_loop_unstable").to_dict().keys() == {"id", "ja", "en"}
    with pytest.raises(KeyError):
        message("metrics.no_such_note")
    with pytest.raises(KeyError):
        message("metrics.diverged")  # its parameter is missing


def test_from_english_finds_the_parameterless_message_of_an_area() -> None:
    assert from_english("fewer than two samples", "identification").id == \
        "identification.too_few_samples"
    assert from_english("fewer than two samples", "metrics").id == "metrics.too_few_samples"
    with pytest.raises(KeyError):
        from_english("no such text", "identification")


def test_step_fit_notes_all_have_messages() -> None:
    """The step fit of sims.design.calibration writes English only: each of its reasons
    is the English text of an identification message (ch. 1 and ch. 14 translate it)."""
    import numpy as np

    from sims.design import calibration as cal

    t = np.linspace(0.0, 10.0, 101)
    fits = [cal.step_fit(t[:1], t[:1], 1.0), cal.step_fit(t, np.ones_like(t), 0.0),
            cal.step_fit(t, np.ones_like(t), 1.0),
            cal.step_fit(t, np.concatenate([[0.0], np.full(100, -1.0)]), 1.0, tail=0.0)]
    reasons = {why for fit in fits for why in fit.notes.values()}
    assert len(reasons) >= 3
    for why in reasons:
        assert from_english(why, "identification").en == why


# ----------------------------------------------------------------------- notes of runs

#: (scenario, params, plant, duration): presets and edge parameters that make every note
EDGE_RUNS: list[tuple[str, dict[str, Any], dict[str, Any], float | None]] = [
    ("fig5.14", {"T": 1e-4}, {}, None),  # sampled loop unstable, last step cut short
    ("fig5.3", {"T": 1e-4}, {}, None),  # diverges
    ("fig5.14", {}, {}, 1.0),  # no rise, no settling within the step
    ("fig5.14", {}, {}, 0.02),  # too short to be stepwise
    ("fig5.3", {}, {"preset": "apparatus"}, None),
    ("fig3.7", {"t_d": 0.0}, {}, None),  # disturbance before any step
    ("fig3.7", {"t_d": 100.0}, {}, None),  # the run ends before the disturbance
    ("fig3.7", {"t_d": 30.0, "d": 2.0}, {}, 30.5),  # no recovery before the end
    ("fig13.7", {"t_d": 10.0}, {}, None),
    ("fig14.5", {"du": 0.0}, {}, None),  # no reference step; k, T_63 not identified
    ("fig6.4", {}, {}, 5.0),  # identification: the run ends before 10 s
    ("fig4.7", {}, {}, 0.02),  # identification: too short for a stop
    ("fig14.6", {}, {"preset": "apparatus"}, None),
]


def _notes_of(d: dict[str, Any]) -> list[tuple[str, dict[str, Any]]]:
    out = [(f"metric_notes_i18n.{k}", v) for k, v in d["metric_notes_i18n"].items()]
    out += [(f"design.identification_notes_i18n.{k}", v)
            for k, v in d["design"].get("identification_notes_i18n", {}).items()]
    return out


@pytest.mark.parametrize(("sid", "params", "plant", "duration"), EDGE_RUNS)
def test_every_note_of_a_run_has_an_id_and_both_texts(sid: str, params: dict[str, Any],
                                                       plant: dict[str, Any],
                                                       duration: float | None) -> None:
    r = run(sid, params=params, plant=plant, duration=duration, max_points=20)
    d = orjson.loads(r.to_json())
    assert d.keys() == r.to_dict().keys()  # the same fields in both encodings
    assert set(d["metric_notes_i18n"]) == set(d["metric_notes"]), d["metric_notes"]
    for k, note in d["metric_notes_i18n"].items():
        assert note["en"] == d["metric_notes"][k]  # the documented English is unchanged
    ident = d["design"].get("identification_notes", {})
    ident_i18n = d["design"].get("identification_notes_i18n", {})
    assert set(ident) == set(ident_i18n)
    for k, note in ident_i18n.items():
        assert note["en"] == ident[k]
    for where, note in _notes_of(d):
        assert note["id"] in MESSAGES, (where, note)
        assert_texts(where, note)
        params_ = note.get("params", {})
        assert Message(note["id"], params_).to_dict() == note
    null = [k for k, v in d["metrics"].items() if v is None]
    assert set(null) <= set(d["metric_notes_i18n"])


def test_edge_runs_reach_the_notes_they_are_for() -> None:
    seen: set[str] = set()
    for sid, params, plant, duration in EDGE_RUNS:
        d = run(sid, params=params, plant=plant, duration=duration, max_points=20).to_dict()
        seen |= {note["id"] for _, note in _notes_of(d)}
    # the notes no scenario can produce (guards inside the metrics and the fits)
    unreachable = {"metrics.too_few_samples", "metrics.input_not_finite",
                   "metrics.step_zero_size", "identification.too_few_samples",
                   "identification.never_63", "identification.no_input",
                   "identification.pump_in_dead_zone",
                   # (1.9)'s fit of a record, not of a run (test_sims_identification)
                   "identification.too_few_for_lag2", "identification.no_step_response"}
    assert seen == set(MESSAGES) - unreachable, (set(MESSAGES) - unreachable) ^ seen


# ------------------------------------------------------------------ labels of a detail


def _variants(sc: Scenario) -> list[tuple[dict[str, Any], dict[str, Any], float | None]]:
    """Runs that reach every key: defaults, each preset, each choice, each bool flipped,
    a very short and a short run."""
    out: list[tuple[dict[str, Any], dict[str, Any], float | None]] = [({}, {}, None)]
    out += [({}, {"preset": p}, None) for p in sc.presets]
    for p in sc.params:
        if p.kind == "choice":
            out += [({p.name: c}, {}, None) for c in p.choices if c != p.value]
        elif p.kind == "bool":
            out.append(({p.name: not p.value}, {}, None))
    if sc.kind == "time":
        out += [({}, {}, sc.dt * 10), ({}, {}, 0.2 * sc.duration)]
    out += [(params, plant, duration) for sid, params, plant, duration in EDGE_RUNS
            if sid == sc.id]
    return out


def _walk_texts(x: Any, path: str) -> list[tuple[str, dict[str, str]]]:
    """Every ``{"ja", "en"}`` text inside a JSON value, with where it is."""
    out: list[tuple[str, dict[str, str]]] = []
    if isinstance(x, dict):
        if {"ja", "en"} <= set(x) and isinstance(x["ja"], str):
            out.append((path, x))
        for k, v in x.items():
            out += _walk_texts(v, f"{path}.{k}")
    elif isinstance(x, list):
        for i, v in enumerate(x):
            out += _walk_texts(v, f"{path}[{i}]")
    return out


SCENARIOS = [sc.id for sc in list_scenarios()]


@pytest.fixture(scope="module")
def reached() -> dict[str, dict[str, Any]]:
    """Per scenario: the design keys (and members of dict entries), metrics and note keys
    its runs produce over :func:`_variants`."""
    out: dict[str, dict[str, Any]] = {}
    for sc in list_scenarios():
        design: dict[str, set[str]] = {}
        metrics: set[str] = set()
        notes: set[str] = set()
        for params, plant, duration in _variants(sc):
            d = run(sc.id, params=params, plant=plant, duration=duration,
                    max_points=10).to_dict()
            for k, v in d["design"].items():
                design.setdefault(k, set()).update(v if isinstance(v, dict) else ())
            metrics |= set(d["metrics"])
            notes |= set(d["metric_notes"])
        out[sc.id] = {"design": design, "metrics": metrics, "notes": notes}
    return out


@pytest.mark.parametrize("sid", SCENARIOS)
def test_every_text_of_a_detail_is_in_both_languages(sid: str) -> None:
    d = orjson.loads(orjson.dumps(get_scenario(sid).detail()))
    texts = _walk_texts(d, sid)
    assert len(texts) > 10
    for where, text in texts:
        assert_texts(where, text)


@pytest.mark.parametrize("sid", SCENARIOS)
def test_every_metric_a_run_reports_has_a_label_and_unit(
        sid: str, reached: dict[str, dict[str, Any]]) -> None:
    info = get_scenario(sid).detail()["metric_info"]
    assert reached[sid]["metrics"] <= set(info), reached[sid]["metrics"] - set(info)
    assert reached[sid]["notes"] <= set(info), reached[sid]["notes"] - set(info)
    for key, entry in info.items():
        assert_texts(f"{sid}.metric_info.{key}", entry["label"])
        assert isinstance(entry["unit"], str) and "{" not in entry["unit"], (key, entry)


def test_metric_units_follow_the_scenario_signals() -> None:
    cart = get_scenario("fig5.14").detail()["metric_info"]
    assert cart["steady_state_error"]["unit"] == "m"
    assert cart["max_abs_u"]["unit"] == "m/s"  # the input of ch. 5 is v_0
    assert cart["iae"]["unit"] == "m·s" and cart["ise"]["unit"] == "m²·s"
    assert cart["overshoot_pct"]["unit"] == "%" and cart["settling_time"]["unit"] == "s"
    assert cart["saturated_fraction"]["display"] == {"scale": 100.0, "unit": "%"}
    assert "disturbance_peak" not in cart
    tank = get_scenario("fig14.13").detail()["metric_info"]
    assert tank["disturbance_peak_signed"]["unit"] == "m"
    assert tank["recovery_time"]["unit"] == "s" and tank["max_abs_u"]["unit"] == "V"
    velocity = get_scenario("fig4.12").detail()["metric_info"]
    assert velocity["ise"]["unit"] == "(m/s)²·s"
    freq = get_scenario("fig4.16").detail()
    assert set(freq["metric_info"]) == {"w_gain_crossover", "condition_4_23", "stable"}
    assert freq["metric_info"]["w_gain_crossover"]["unit"] == "rad/s"
    assert set(freq["frequency_info"]) == set(run("fig4.16").frequency["magnitude_db"])


@pytest.mark.parametrize("sid", SCENARIOS)
def test_every_design_key_has_a_label(sid: str, reached: dict[str, dict[str, Any]]) -> None:
    info = get_scenario(sid).detail()["design_info"]
    produced = reached[sid]["design"]
    assert set(produced) <= set(info), set(produced) - set(info)
    # nothing declared that no run produces (the notes appear only when a fit fails; a
    # key may say at which parameters it appears)
    optional = {"identification_notes", "identification_notes_i18n",
                *(k for k, v in info.items() if "present_when" in v)}
    assert set(info) - optional <= set(produced), set(info) - optional - set(produced)
    for key, entry in info.items():
        where = f"{sid}.design_info.{key}"
        assert_texts(where, entry["label"])
        assert isinstance(entry["unit"], str) and isinstance(entry["tex"], str), where
        assert entry["kind"] in DESIGN_KINDS, where
        if entry.get("hidden"):
            assert_texts(where, entry["reason"])
            assert set(entry.get("instead", ())) <= set(info), where
        members = produced.get(key, set())
        if entry["kind"] in ("group", "curve", "surface") and not entry.get("hidden"):
            assert members <= set(entry["fields"]), (where, members)
            for name, sub in entry["fields"].items():
                assert_texts(f"{where}.{name}", sub["label"])


def test_design_labels_cite_the_lecture() -> None:
    info = get_scenario("fig3.4").detail()["design_info"]
    assert info["K_P"]["tex"] == "K_P" and info["phi_M_deg"]["unit"] == "°"
    assert info["phi_M_deg"]["tex"] == "\\phi_M" and "位相余裕" in info["phi_M_deg"]["label"]["ja"]
    assert "(3.18)" in info["omega_P"]["label"]["ja"]
    # the margins are shown once, as the lecture's ω_P, φ_M, ω_Q, G_M
    assert info["margins"]["hidden"] and set(info["margins"]["instead"]) == {
        "omega_P", "phi_M_deg", "omega_Q", "G_M"}
    assert not get_scenario("fig6.8").detail()["design_info"]["margins"].get("hidden")
    # units from the scenario's own parameters: k of the cart, of the tanks
    assert get_scenario("fig4.7").detail()["design_info"]["k"]["unit"] == "m/(s·V)"
    assert get_scenario("fig4.7").detail()["design_info"]["k_identified"]["unit"] == "m/(s·V)"
    assert get_scenario("fig12.6").detail()["design_info"]["k"]["unit"] == "m/(V·s)"
    assert get_scenario("fig14.5").detail()["design_info"]["k"]["unit"] == "m/V"
    # fig. 14.13 compares with the modified IMC, although its key is "imc"
    assert "修正 IMC" in get_scenario("fig14.13").detail()["design_info"]["undershoot_imc"][
        "label"]["ja"]


def test_fig12_5_draws_the_calibration_curve_not_the_samples() -> None:
    info = get_scenario("fig12.5").detail()["design_info"]
    assert info["samples"]["hidden"] and info["samples"]["instead"] == ["calibration_curve"]
    assert info["calibration_coefficients"]["hidden"]
    curve = info["calibration_curve"]
    assert curve["kind"] == "curve" and not curve.get("hidden")
    assert {curve["fields"]["x"]["unit"], curve["fields"]["y"]["unit"]} == {"V", "m"}
    d = run("fig12.5").to_dict()["design"]["calibration_curve"]
    assert len(d["x"]) == len(d["y"]) == 41
    assert len(d["x_fit"]) == len(d["y_fit"]) == len(d["y_lecture"]) > 41
    assert max(abs(a - b) for a, b in zip(d["y_fit"], d["y_lecture"], strict=True)) < 1e-6


@pytest.mark.parametrize("sid", SCENARIOS)
def test_every_panel_choice_method_and_preset_has_a_label(sid: str) -> None:
    sc = get_scenario(sid)
    d = sc.detail()
    assert set(d["panel_info"]) == {s.panel for s in sc.signals}
    for panel, entry in d["panel_info"].items():
        assert_texts(f"{sid}.panel_info.{panel}", entry["label"])
        units = {s.unit for s in sc.signals if s.panel == panel}
        assert entry["unit"] == (units.pop() if len(units) == 1 else "")
    for p in d["params"] + d["plant_params"]:
        if p["kind"] == "choice":
            assert set(p["choice_labels"]) == set(p["choices"]), p["name"]
    assert_texts(f"{sid}.method_label", d["method_label"])
    assert_texts(f"{sid}.plant_label", d["plant_label"])
    assert set(d["preset_labels"]) == {"ideal", *sc.presets}
    preset = preset_param(sc).to_dict()
    assert set(preset["choice_labels"]) == set(preset["choices"])
    summary = sc.summary()
    assert summary["method_label"] == d["method_label"]


def test_panels_name_what_they_plot() -> None:
    assert get_scenario("fig3.4").detail()["panel_info"]["error"] == {
        "label": {"ja": "偏差 e = r_f − y", "en": "error e = r_f − y"}, "unit": "V"}
    assert get_scenario("fig12.5").detail()["panel_info"]["sensor"]["label"]["ja"] == \
        "センサ電圧 x"
    assert get_scenario("fig5.14").detail()["panel_info"]["main"]["label"]["ja"] == \
        "台車の変位 y"


# ------------------------------------------------------------------ facts and presets


def test_facts_say_which_run_they_describe() -> None:
    facts = {f["id"]: f for f in get_scenario("fig5.14").detail()["facts"]}
    assert facts["converges"]["preset"] == "ideal" and facts["converges"]["requires_stable"]
    assert facts["no_overshoot"]["requires_stable"]
    assert not facts["integral"]["requires_stable"]  # a formula, no run
    gains = {f["id"]: f for f in get_scenario("fig3.4").detail()["facts"]}
    assert not gains["K_P"]["requires_stable"] and not gains["phi_M"]["requires_stable"]
    p = {f["id"]: f for f in get_scenario("fig5.3").detail()["facts"]}
    assert p["exp_offset"]["preset"] == "apparatus" and p["exp_offset"]["requires_stable"]
    ident = {f["id"]: f for f in get_scenario("fig12.6").detail()["facts"]}
    assert ident["k"]["requires_stable"]  # identified from the simulated record
    tank = {f["id"]: f for f in get_scenario("fig13.7").detail()["facts"]}
    assert tank["smaller_undershoot"]["requires_stable"]


def test_an_unstable_run_tells_which_facts_do_not_apply() -> None:
    """fig. 5.14 with T = 1e−4: the sampled loop is unstable, so the lecture's
    "converges" and "no overshoot" (facts about a stable response) do not apply."""
    r = run("fig5.14", T=1e-4, max_points=10).to_dict()
    assert r["metrics"]["stable"] is False
    assert r["metric_notes_i18n"]["stable"]["id"] == "metrics.sampled_loop_unstable"
    facts = get_scenario("fig5.14").detail()["facts"]
    inapplicable = {f["id"] for f in facts if f["requires_stable"]}
    assert inapplicable == {"converges", "no_overshoot"}


def _ideal_facts_failing_under(sid: str, preset: str) -> set[str]:
    sc = get_scenario(sid)
    result = run(sid, plant={"preset": preset}, max_points=10)
    failing = set()
    for fact in sc.facts:
        if not fact.key or fact.preset != "ideal" or fact.value is None or fact.known_gap:
            continue
        value = facts_mod._evaluate(sid, fact.key, lambda _p: result)
        if not facts_mod.holds(fact, value):
            failing.add(fact.id)
    return failing


@pytest.mark.parametrize("sid", SCENARIOS)
def test_presets_that_contradict_the_lecture_say_why(sid: str) -> None:
    """Every lecture claim (about the ideal model) that fails under a preset is named by
    that preset's note, and every named claim does fail (the note goes with the cause)."""
    sc = get_scenario(sid)
    notes = sc.detail()["preset_notes"]
    for preset in sc.presets:
        failing = _ideal_facts_failing_under(sid, preset)
        named = set(notes[preset]["facts"]) if preset in notes else set()
        assert failing == named, (sid, preset, failing, named)
        if preset in notes:
            assert_texts(f"{sid}.preset_notes.{preset}", notes[preset])


def test_the_apparatus_notes_name_their_claims() -> None:
    notes = {sid: get_scenario(sid).detail()["preset_notes"] for sid in SCENARIOS}
    named = {sid: n["apparatus"]["facts"] for sid, n in notes.items() if n}
    assert named == {"fig12.6": ["y120"],
                     "fig13.5": ["no_overshoot"], "fig13.10": ["no_overshoot"],
                     "fig14.5": ["k"],
                     "fig14.6": ["no_overshoot", "converges"], "fig14.11": ["converges"],
                     "fig9.13": ["returns"], "fig9.17": ["returns"],
                     "fig10.8": ["returns"], "fig10.12": ["returns"],
                     "smc-fig2": ["stabilized"], "smc-fig3": ["stabilized"]}
    assert "ノイズ" in notes["fig12.6"]["apparatus"]["ja"]
    assert "noise" in notes["fig12.6"]["apparatus"]["en"]
    # fig. 5.14's apparatus (Stribeck friction, fitted once) no longer contradicts the text
    assert "fig5.14" not in named


# ------------------------------------------------------------------------------ the wire


def test_the_api_carries_the_texts(client: TestClient) -> None:
    d = client.get("/api/scenarios/fig5.14").json()
    for key in ("metric_info", "design_info", "panel_info", "step_info", "preset_labels",
                "method_label", "plant_label"):
        assert d[key], key
    assert client.get("/api/scenarios/fig13.5").json()["preset_notes"]["apparatus"]
    assert {"preset", "requires_stable"} <= set(d["facts"][0])
    listed = {s["id"]: s for s in client.get("/api/scenarios").json()}
    assert listed["fig5.14"]["method_label"] == {"ja": "IMC (内部モデル制御)",
                                                 "en": "IMC (internal model control)"}
    r = client.post("/api/scenarios/fig5.14/run",
                    json={"params": {"T": 1e-4}, "max_points": 20}).json()
    assert r["metric_notes_i18n"]["stable"]["id"] == "metrics.sampled_loop_unstable"
    assert r["metric_notes_i18n"]["steps"]["params"] == {"t": pytest.approx(50.266)}


def test_every_message_id_is_documented() -> None:
    from pathlib import Path

    api = (Path(__file__).resolve().parents[1] / "docs" / "api.md").read_text()
    for msg_id in MESSAGES:
        assert f"| `{msg_id}` |" in api, msg_id
    for key in ("metric_info", "design_info", "panel_info", "preset_notes",
                "metric_notes_i18n", "requires_stable", "choice_labels"):
        assert f"`{key}`" in api or f"`facts[].{key}`" in api or f"`params[].{key}`" in api
